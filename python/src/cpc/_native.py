"""The C library through cffi's ABI mode: the declarations are cpc.h itself, preprocessed when
the package was built, so the binding follows the header without a copy of it."""

import glob
import os
import re

import cffi

from . import errors

_HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_lib")


def _declarations(text):
    # cffi takes `#define NAME <integer>`; the header's other macros (guards, the export
    # attribute, expressions) are dropped.
    keep = []
    for line in text.splitlines():
        if line.startswith("#"):
            if re.match(r"#define CPC_\w+ -?\d+\s*$", line):
                keep.append(line)
            continue
        keep.append(line)
    return "\n".join(keep)


def _load():
    ffi = cffi.FFI()
    with open(os.path.join(_HERE, "cpc_cdef.h"), encoding="utf-8") as f:
        ffi.cdef(_declarations(f.read()))
    # The library installed beside this file under its soname (libcpc.so.0), or CPC_LIBRARY.
    found = sorted(glob.glob(os.path.join(_HERE, "libcpc.so*")))
    path = os.environ.get("CPC_LIBRARY") or (found[0] if found else "libcpc.so.0")
    return ffi, ffi.dlopen(path)


ffi, lib = _load()


def _text(ptr):
    return ffi.string(ptr).decode("utf-8", "replace") if ptr != ffi.NULL else ""


def check(result, context=None):
    """Raises the exception of `result`'s family with the library's message (its last error on
    this thread) unless it is CPC_SUCCESS."""
    if result == lib.CPC_SUCCESS:
        return
    message = _text(lib.cpc_context_last_error(context)) if context is not None else ""
    if not message:
        message = _text(lib.cpc_last_error())
    if not message:
        message = "%s: %s" % (_text(lib.cpc_result_name(result)), _text(lib.cpc_result_message(result)))
    raise errors.error_for(result, _text(lib.cpc_result_name(result)), message)


def sized(ctype, init):
    """A new struct filled by its _init function (defaults, size set)."""
    obj = ffi.new(ctype + "*")
    check(init(obj))
    return obj
