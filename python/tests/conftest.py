"""Shared meshes, the C reference program, and the rule that a test which cannot run its subject
fails where CPC_REQUIRE_ALL is set (as .ci/run sets it) instead of skipping."""

import glob
import os
import shutil
import subprocess

import pytest

import cpc

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.normpath(os.path.join(HERE, "..", "..", "..", "shared", "meshes"))
LIB = os.path.join(os.path.dirname(cpc.__file__), "_lib")


def unavailable(reason):
    if os.environ.get("CPC_REQUIRE_ALL"):
        pytest.fail("cannot run (CPC_REQUIRE_ALL is set): " + reason)
    pytest.skip(reason)


def need(module):
    """The module, or unavailable() (the test extra installs them all)."""
    try:
        return __import__(module)
    except ImportError:
        unavailable("no " + module + " (pip install ./python[test])")


def shared_mesh(name):
    path = os.path.join(SHARED, name)
    if not os.path.exists(path):
        unavailable("no shared mesh " + path)
    return path


@pytest.fixture(scope="session")
def reference_program(tmp_path_factory):
    """The C API's answer: tests/reference.c built against the package's header and library."""
    cc = shutil.which(os.environ.get("CC", "cc"))
    if not cc:
        unavailable("no C compiler for the reference program")
    exe = str(tmp_path_factory.mktemp("reference") / "reference")
    subprocess.run([cc, "-std=c99", "-O1", "-I", LIB, os.path.join(HERE, "reference.c"), "-o", exe,
                    glob.glob(os.path.join(LIB, "libcpc.so*"))[0], "-Wl,-rpath," + LIB], check=True)
    return exe


@pytest.fixture(scope="session")
def reference_context():
    return cpc.Context(engine="reference", threads=2)
