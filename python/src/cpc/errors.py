"""Exceptions: one class per family of cpc_result codes, each carrying the code, its name
("CPC_ERROR_EMPTY_MESH") and the library's message."""


class CpcError(Exception):
    """A libcpc call failed.  ``code`` is the cpc_result, ``name`` its name."""

    def __init__(self, code, name, message):
        super().__init__(message)
        self.code = code
        self.name = name


class ParameterError(CpcError, ValueError):
    """An argument the library refused: NULL, struct size, a parameter out of range, a buffer
    too small (codes 1, 2, 3, 14)."""


class MeshError(CpcError, ValueError):
    """Mesh data the library cannot use: empty, non-finite, indices out of range (4, 5, 6)."""


class FileError(CpcError, OSError):
    """A file not found, unreadable, malformed or not written (7, 8, 9, 10)."""


class ResourceError(CpcError, MemoryError):
    """Out of memory, or more expected multipliers than the limit allows (11, 15)."""


class CancelledError(CpcError):
    """The progress callback asked to stop (12)."""


class DeviceError(CpcError, RuntimeError):
    """Unsupported by this build or device, no OpenCL device, an OpenCL failure (13, 16, 17)."""


class InternalError(CpcError, RuntimeError):
    """A bug in libcpc (18, or a code this binding does not know)."""


_FAMILIES = {
    1: ParameterError, 2: ParameterError, 3: ParameterError, 14: ParameterError,
    4: MeshError, 5: MeshError, 6: MeshError,
    7: FileError, 8: FileError, 9: FileError, 10: FileError,
    11: ResourceError, 15: ResourceError,
    12: CancelledError,
    13: DeviceError, 16: DeviceError, 17: DeviceError,
}


def error_for(code, name, message):
    return _FAMILIES.get(code, InternalError)(code, name, message)
