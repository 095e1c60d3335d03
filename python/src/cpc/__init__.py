"""libcpc for Python: compound Poisson cascade multifractal textures on triangle meshes.

    import cpc
    mesh = cpc.Mesh.load("bunny.obj")            # or cpc.Mesh.from_arrays(vertices, faces)
    field = cpc.synthesize(mesh, sigma=0.5, pattern="smooth", seed=7)
    field.q, field.lnq                           # numpy arrays, one value per vertex
    atlas = cpc.Atlas(mesh, resolution=1024)
    image = cpc.bake(field, atlas)               # image.q, image.lnq, image.colors()
    field.write_gltf("bunny.glb", atlas, image)

Errors raise the library's message as one of the classes in :mod:`cpc.errors`.
"""

from ._core import (Atlas, Context, Field, Image, Mesh, bake, default_context, default_params, synthesize,
                    synthesize_channels)
from ._native import ffi as _ffi, lib as _lib
from ._presets import load_preset, preset_names
from .errors import (CancelledError, CpcError, DeviceError, FileError, InternalError, MeshError, ParameterError,
                     ResourceError)

__version__ = _ffi.string(_lib.cpc_version_string()).decode()

__all__ = ["Atlas", "Context", "Field", "Image", "Mesh", "bake", "default_context", "default_params", "synthesize",
           "synthesize_channels", "load_preset", "preset_names", "CpcError", "ParameterError", "MeshError",
           "FileError", "ResourceError", "CancelledError", "DeviceError", "InternalError"]
