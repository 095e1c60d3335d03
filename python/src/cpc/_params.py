# SPDX-License-Identifier: Apache-2.0
"""Keyword arguments to cpc_params: names are the struct's fields, defaults its _init's; enum
fields also take their names ("lognormal", "smooth", "mean_edge").  The library validates the
values and its message becomes the exception."""

import numpy as np

from ._native import ffi, lib, sized

ENUMS = {
    "law": {"lognormal": 0, "logpoisson": 1, "gamma": 2, "uniform": 3, "twopoint": 4},
    "pattern": {"disk": 0, "cone": 1, "smooth": 2, "gaussian": 3},
    "metric": {"graph": 0, "fmm": 1, "euclidean": 2},
    "centres": {"vertex": 0, "surface": 1},
    "l_unit": {"absolute": 0, "mean_edge": 1, "bbox_diagonal": 2},
    "L_unit": {"absolute": 0, "mean_edge": 1, "bbox_diagonal": 2},
}
MAPS = ("c_map", "sigma_map", "l_map", "L_map")
# Set by the binding itself, not by keywords.
_INTERNAL = {"size", "progress", "progress_user", "map_length", "orientation"} | set(MAPS)


def scalar_fields():
    return [name for name, _ in ffi.typeof("cpc_params").fields if name not in _INTERNAL]


def defaults():
    """The C defaults of every keyword parameter, enums as numbers."""
    p = sized("cpc_params", lib.cpc_params_init)
    out = {}
    for name in scalar_fields():
        value = getattr(p, name)
        out[name] = tuple(value) if name == "orientation_axis" else value
    return out


def enum_value(field, value):
    if isinstance(value, str):
        table = ENUMS.get(field, {})
        if value.lower() not in table:
            raise ValueError("%s must be one of %s, not %r" % (field, ", ".join(table), value))
        return table[value.lower()]
    return value


def real_array(value, name, dtype=None):
    """``value`` as a numpy array of real numbers (floats or integers; converted to ``dtype`` when
    given).  Booleans, complex numbers, strings and objects are refused by name rather than cast:
    numpy's cast would drop imaginary parts or parse text silently."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise TypeError("%s must hold real numbers (a float or integer array), not %s" % (name, arr.dtype))
    return arr if dtype is None else np.ascontiguousarray(arr, dtype=dtype)


def build(mesh, keywords):
    """(cpc_params*, keep-alive list) from keyword arguments; maps may be arrays or map specs
    ("height:y:0.3:2", see Mesh.make_map)."""
    params = sized("cpc_params", lib.cpc_params_init)
    keep = []
    known = set(scalar_fields())
    n = mesh.vertex_count
    for name, value in keywords.items():
        if name in MAPS:
            if value is None:
                continue
            arr = mesh.make_map(value) if isinstance(value, str) else real_array(value, name, np.float64)
            if arr.shape != (n,):
                raise ValueError("%s must hold one value per vertex (%d), not shape %s" % (name, n, arr.shape))
            keep.append(arr)
            setattr(params, name, ffi.cast("const double*", ffi.from_buffer(arr)))
            params.map_length = n
        elif name == "orientation":
            if value is None:
                continue
            arr = real_array(value, "orientation", np.float64)
            if arr.shape != (n, 3):
                raise ValueError("orientation must be (vertex count, 3) = (%d, 3), not %s" % (n, arr.shape))
            keep.append(arr)
            params.orientation = ffi.cast("const double*", ffi.from_buffer(arr))
            params.map_length = n
        elif name == "orientation_axis":
            axis = [float(x) for x in (value.split(",") if isinstance(value, str) else value)]
            if len(axis) != 3:
                raise ValueError("orientation_axis must have 3 components, not %d" % len(axis))
            params.orientation_axis = axis
        elif name in known:
            try:
                setattr(params, name, enum_value(name, value))
            except (TypeError, OverflowError) as e:
                raise TypeError("%s: %s" % (name, e)) from None
        else:
            raise TypeError("unknown parameter %r (known: %s)" % (name, ", ".join(sorted(known | set(MAPS) | {"orientation"}))))
    return params, keep
