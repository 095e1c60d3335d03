"""The Blender add-on headless in Debian's Blender: installed from its zip, both operators on a
shared mesh, attributes, images, node links, a render that differs from an untextured one, and
Blender's glTF importer on libcpc's glb (python/blender/test_addon.py holds the checks)."""

import os
import shutil
import subprocess
import sys

from conftest import HERE, shared_mesh, unavailable

BLENDER_DIR = os.path.join(HERE, "..", "blender")


def test_addon_operators_render_and_gltf_import_in_blender(tmp_path):
    blender = shutil.which(os.environ.get("BLENDER", "blender"))
    if not blender:
        unavailable("no blender (apt-get install blender)")
    mesh = shared_mesh("spot.obj")
    addon = tmp_path / "cpc_blender.zip"
    subprocess.run([sys.executable, os.path.join(BLENDER_DIR, "make_addon.py"), str(addon)], check=True)
    out = tmp_path / "out"
    out.mkdir()
    env = dict(os.environ, BLENDER_USER_CONFIG=str(tmp_path / "config"), BLENDER_USER_SCRIPTS=str(tmp_path / "scripts"))
    run = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                          os.path.join(BLENDER_DIR, "test_addon.py"), "--", str(addon), mesh, str(out)],
                         env=env, capture_output=True, text=True, timeout=1200)
    print(run.stdout[-4000:], run.stderr[-4000:])
    assert run.returncode == 0 and "ALL BLENDER CHECKS PASSED" in run.stdout
    for name in ("blender-textured.png", "blender-untextured.png", "gltf-blender.png"):
        assert (out / name).stat().st_size > 0
    figures = os.environ.get("CPC_FIGURES_DIR")
    if figures:
        for name in os.listdir(out):
            shutil.copy(out / name, figures)
