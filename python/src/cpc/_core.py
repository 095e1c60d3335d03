# SPDX-License-Identifier: Apache-2.0
"""Contexts, meshes, fields, atlases and images over the C handles."""

import os
import threading

import numpy as np

from . import _params
from ._native import check, ffi, lib, sized
from .errors import CancelledError

_QUANTITY = {"lnq": 0, "q": 1}
_UV_SOURCE = {"auto": 0, "mesh": 1, "generate": 2}
_BAKE_MODE = {"vertex": 0, "texel": 1}
_F64 = 1
_F32 = 0


def _choice(table, value, what):
    """The number of a named choice (a number passes through for the library to check)."""
    if not isinstance(value, str):
        return value
    if value not in table:
        raise ValueError("%s must be one of %s, not %r" % (what, ", ".join(table), value))
    return table[value]


def _owned(ctype, handle, destroy):
    """The handle, released by `destroy` when Python drops it."""
    return ffi.gc(handle, lambda h: destroy(ffi.new(ctype + "*", h)))


def _path(path):
    return os.fsencode(os.fspath(path))


def _readonly(arr):
    arr.flags.writeable = False
    return arr


def _info(ctype, init, get, handle):
    info = sized(ctype, init)
    check(get(handle, info))
    out = {}
    for name, _ in ffi.typeof(ctype).fields:
        if name == "size":
            continue
        value = getattr(info, name)
        if isinstance(value, ffi.CData):
            t = ffi.typeof(value)
            value = ffi.string(value).decode() if t.kind == "array" and t.item.cname == "char" else list(value)
        out[name] = value
    return out


class _Progress:
    """The C progress callback around a Python one.  `progress` is None, a callable taking the
    fraction done (0..1) that returns True to cancel, or a tqdm bar (advanced to its total).
    An exception raised inside (KeyboardInterrupt included: Ctrl-C is delivered while the
    callback runs) cancels the call and is raised again once the library has returned."""

    def __init__(self, progress):
        self.error = None
        if progress is not None and hasattr(progress, "update") and hasattr(progress, "n"):
            bar = progress
            total = bar.total if bar.total else 1.0

            def advance(fraction):
                bar.update(fraction * total - bar.n)

            self.user = advance
        else:
            self.user = progress
        self.c = ffi.callback("cpc_progress_callback", self._call, error=1, onerror=self._failed)

    def _call(self, _user, fraction):
        if self.user is None:
            return 0  # still Python code: a pending Ctrl-C is raised here and cancels
        return 1 if self.user(fraction) is True else 0

    def _failed(self, _type, value, _traceback):
        self.error = value
        return 1

    def run(self, result, context, release):
        """check(result), raising the callback's own exception first: when it cancelled, and also
        when it came in the last call, after which the library had nothing left to stop (a Ctrl-C
        is never lost).  `release` frees what the call made in that case."""
        if self.error is not None:
            if result == lib.CPC_SUCCESS:
                release()
            raise self.error
        check(result, context)


class Context:
    """What runs the work: ``engine`` "auto" (OpenCL on a GPU, else on the CPU, else the
    reference engine), "reference" or "opencl"; ``threads`` for the reference engine (0 = all);
    ``device_index`` for OpenCL (-1 = automatic).  Shareable between threads."""

    _ENGINES = {"auto": 0, "reference": 1, "opencl": 2}

    def __init__(self, engine="auto", threads=0, device_index=-1):
        options = sized("cpc_context_options", lib.cpc_context_options_init)
        options.engine = _choice(self._ENGINES, engine, "engine")
        options.threads = threads
        options.device_index = device_index
        out = ffi.new("cpc_context*")
        check(lib.cpc_context_create(options, out))
        self._h = _owned("cpc_context", out[0], lib.cpc_context_destroy)

    @property
    def engine(self):
        """"reference" or "opencl"."""
        name = ffi.new("const char**")
        check(lib.cpc_context_get_engine_name(self._h, name), self._h)
        return ffi.string(name[0]).decode()

    def describe(self):
        """A sentence on what runs the work, and why when it fell back."""
        text = ffi.new("const char**")
        check(lib.cpc_context_describe(self._h, text), self._h)
        return ffi.string(text[0]).decode()


_default = None
_default_lock = threading.Lock()


def default_context():
    """The context used when none is given (engine "auto"), made on first use."""
    global _default
    with _default_lock:
        if _default is None:
            _default = Context()
        return _default


def _ctx(context):
    return (context or default_context())._h


def _scalar_type(arr):
    if arr.dtype == np.float32:
        return _F32
    if arr.dtype == np.float64:
        return _F64
    raise TypeError("coordinates must be float32 or float64, not %s" % arr.dtype)


def _rows(array, width, name):
    """A float32/float64 array of shape (n, width) and its row stride in bytes: read in place when
    each row's values are packed (rows may be apart, as in a column slice of a wider array),
    else copied once into C order."""
    arr = _params.real_array(array, name)
    if arr.dtype not in (np.float32, np.float64):
        arr = arr.astype(np.float64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError("%s must have shape (n, %d), not %s" % (name, width, arr.shape))
    if arr.strides[1] != arr.itemsize or arr.strides[0] < width * arr.itemsize:
        arr = np.ascontiguousarray(arr)
    return arr, arr.strides[0]


def _address(arr):
    """The array's first element as a C pointer (the caller keeps the array alive)."""
    return ffi.cast("const void*", arr.__array_interface__["data"][0])


class Mesh:
    """A validated triangle mesh (immutable).  Build it with :meth:`from_arrays`, :meth:`load`,
    :meth:`icosphere`, :meth:`torus`, :meth:`grid` or :meth:`from_trimesh`."""

    def __init__(self, handle):
        self._h = handle

    @classmethod
    def _made(cls, call, *args, context=None):
        out = ffi.new("cpc_mesh*")
        ctx = _ctx(context)
        check(call(ctx, *args, out), ctx)
        return cls(_owned("cpc_mesh", out[0], lib.cpc_mesh_destroy))

    @classmethod
    def from_arrays(cls, vertices, faces, uvs=None, context=None):
        """A mesh from numpy arrays: ``vertices`` (n, 3) float32 or float64, ``faces`` (m, 3)
        integer vertex indices, ``uvs`` None, per vertex (n, 2) or per face corner (m, 3, 2)
        (seams).  The library copies them once, straight from the arrays' memory: float rows
        whose values are packed (any row stride, e.g. a column slice) and C-order uint32 faces
        are read in place, anything else is converted first."""
        v, v_stride = _rows(vertices, 3, "vertices")
        f = np.asarray(faces)
        if f.ndim != 2 or f.shape[1] != 3:
            raise ValueError("faces must have shape (m, 3), not %s" % (f.shape,))
        if not np.issubdtype(f.dtype, np.integer):
            raise TypeError("faces must be integers, not %s" % f.dtype)
        if f.dtype != np.uint32:
            if f.size and (f.min() < 0 or f.max() > 0xFFFFFFFF):
                raise IndexError("a face names vertex %d, outside 0..%d" % (f.min() if f.min() < 0 else f.max(), len(v) - 1))
            f = f.astype(np.uint32)
        f = np.ascontiguousarray(f)
        desc = sized("cpc_mesh_desc", lib.cpc_mesh_desc_init)
        desc.positions = _address(v)
        desc.position_type = _scalar_type(v)
        desc.position_stride = v_stride
        desc.vertex_count = len(v)
        desc.triangles = ffi.cast("const uint32_t*", ffi.from_buffer(f))
        desc.triangle_count = len(f)
        keep = [v, f]
        if uvs is not None:
            u = _params.real_array(uvs, "uvs")
            if u.shape == (len(v), 2):
                u, desc.uv_stride = _rows(u, 2, "uvs")
                desc.uvs, desc.uv_type = _address(u), _scalar_type(u)
            elif u.shape == (len(f), 3, 2):
                u = np.ascontiguousarray(u, dtype=u.dtype if u.dtype in (np.float32, np.float64) else np.float64)
                desc.corner_uvs, desc.corner_uv_type = ffi.from_buffer(u), _scalar_type(u)
            else:
                raise ValueError("uvs must have shape (n, 2) per vertex or (m, 3, 2) per corner, not %s" % (u.shape,))
            keep.append(u)
        mesh = cls._made(lib.cpc_mesh_create, desc, context=context)
        del keep
        return mesh

    @classmethod
    def load(cls, path, context=None):
        """OBJ, PLY, OFF or STL (polygons fan-triangulated, vertex order kept, uvs read)."""
        return cls._made(lib.cpc_mesh_load, _path(path), context=context)

    @classmethod
    def icosphere(cls, radius=1.0, subdivisions=4, context=None):
        return cls._made(lib.cpc_mesh_create_icosphere, radius, subdivisions, context=context)

    @classmethod
    def torus(cls, major_radius=1.0, minor_radius=0.35, segments_u=96, segments_v=48, context=None):
        return cls._made(lib.cpc_mesh_create_torus, major_radius, minor_radius, segments_u, segments_v,
                         context=context)

    @classmethod
    def grid(cls, width=1.0, height=1.0, nx=64, ny=64, jitter=0.0, random_diagonals=False, seed=1,
             context=None):
        return cls._made(lib.cpc_mesh_create_grid, width, height, nx, ny, jitter, int(random_diagonals), seed,
                         context=context)

    @property
    def info(self):
        """cpc_mesh_info as a dict (counts, area, bounding box, has_uvs)."""
        return _info("cpc_mesh_info", lib.cpc_mesh_info_init, lib.cpc_mesh_get_info, self._h)

    @property
    def vertex_count(self):
        return self.info["vertex_count"]

    @property
    def vertices(self):
        """(n, 3) float64 positions, in the mesh's order."""
        n = self.vertex_count
        out = np.empty((n, 3), dtype=np.float64)
        check(lib.cpc_mesh_get_positions(self._h, _F64, ffi.from_buffer(out), out.size))
        return _readonly(out)

    @property
    def faces(self):
        """(m, 3) uint32 vertex indices."""
        out = np.empty((self.info["triangle_count"], 3), dtype=np.uint32)
        check(lib.cpc_mesh_get_triangles(self._h, ffi.cast("uint32_t*", ffi.from_buffer(out)), out.size))
        return _readonly(out)

    def make_map(self, spec=None, source="height", axis=1, point=(0, 0, 0), property=None, low=1.0, high=1.0):
        """A per-vertex parameter map (float64, one per vertex): low + (high - low) t with t the
        source normalised to 0..1.  ``spec`` is the CLI's form instead: "height:y:0.3:2",
        "distance:0,0,1:1:3", "property:quality:0.5:2", "curvature::0.5:2"."""
        if spec is not None:
            parts = spec.split(":")
            if len(parts) != 4:
                raise ValueError("map spec %r: expected SOURCE:ARGUMENT:LOW:HIGH" % spec)
            source, arg, low, high = parts[0], parts[1], float(parts[2]), float(parts[3])
            if source == "height":
                axis = {"x": 0, "y": 1, "z": 2}.get(arg, arg)
            elif source == "distance":
                point = [float(x) for x in arg.split(",")]
            elif source == "property":
                property = arg
        desc = sized("cpc_map_desc", lib.cpc_map_desc_init)
        names = {"height": 0, "distance": 1, "property": 2, "curvature": 3}
        desc.source = names[source] if isinstance(source, str) else source
        desc.axis = int(axis)
        desc.point = list(point)
        keep = ffi.new("char[]", property.encode()) if property else ffi.NULL
        desc.property = keep
        desc.low, desc.high = low, high
        out = np.empty(self.vertex_count, dtype=np.float64)
        check(lib.cpc_mesh_make_map(self._h, desc, ffi.cast("double*", ffi.from_buffer(out)), out.size))
        return out

    @classmethod
    def from_trimesh(cls, tm, context=None):
        """A mesh from a trimesh.Trimesh (its vertices, faces and, when it has them, uvs)."""
        uv = getattr(getattr(tm, "visual", None), "uv", None)
        return cls.from_arrays(tm.vertices, tm.faces, uvs=uv, context=context)

    def to_trimesh(self, field=None, colormap=None):
        """A trimesh.Trimesh of this mesh (vertex order kept, nothing merged); with a field, its
        colours as vertex colours and q, lnq as vertex attributes."""
        import trimesh

        tm = trimesh.Trimesh(vertices=np.array(self.vertices), faces=np.array(self.faces), process=False)
        if field is not None:
            rgb = field.colors(colormap=colormap)
            tm.visual = trimesh.visual.ColorVisuals(tm, vertex_colors=np.column_stack([rgb, np.full(len(rgb), 255, np.uint8)]))
            tm.vertex_attributes["q"] = np.array(field.q)
            tm.vertex_attributes["lnq"] = np.array(field.lnq)
        return tm


def _color_options(colormap, low_percentile, high_percentile):
    o = sized("cpc_color_options", lib.cpc_color_options_init)
    o.low_percentile, o.high_percentile = low_percentile, high_percentile
    keep = ffi.new("char[]", colormap.encode()) if colormap else ffi.NULL
    o.colormap = keep
    return o, keep


class _Quantities:
    """ln Q and Q as read-only arrays, fetched once (``_get`` says how)."""

    @property
    def lnq(self):
        return self._get("lnq")

    @property
    def q(self):
        return self._get("q")


class Field(_Quantities):
    """A texture synthesised on a mesh (immutable): ``q`` and ``lnq`` per vertex as read-only
    float64 arrays, in the mesh's vertex order."""

    def __init__(self, handle):
        self._h = handle
        self._cache = {}

    def _get(self, quantity):
        if quantity not in self._cache:
            n = ffi.new("size_t*")
            check(lib.cpc_field_get_vertex_count(self._h, n))
            out = np.empty(n[0], dtype=np.float64)
            check(lib.cpc_field_get(self._h, _QUANTITY[quantity], _F64, ffi.from_buffer(out), out.size))
            self._cache[quantity] = _readonly(out)
        return self._cache[quantity]

    @property
    def mesh(self):
        out = ffi.new("cpc_mesh*")
        check(lib.cpc_field_get_mesh(self._h, out))
        return Mesh(_owned("cpc_mesh", out[0], lib.cpc_mesh_destroy))

    def stats(self, quantity="lnq"):
        """min, max, mean, stddev over the used vertices."""
        s = sized("cpc_field_stats", lib.cpc_field_stats_init)
        check(lib.cpc_field_get_stats(self._h, _choice(_QUANTITY, quantity, "quantity"), s))
        return {"min": s.min, "max": s.max, "mean": s.mean, "stddev": s.stddev}

    def percentile(self, p, quantity="lnq"):
        value = ffi.new("double*")
        check(lib.cpc_field_get_percentile(self._h, _choice(_QUANTITY, quantity, "quantity"), p, value))
        return value[0]

    @property
    def report(self):
        """cpc_field_report as a dict (scales, K, multipliers, engine, timings)."""
        r = sized("cpc_field_report", lib.cpc_field_report_init)
        check(lib.cpc_field_get_report(self._h, r))
        out = {name: getattr(r, name) for name, _ in ffi.typeof("cpc_field_report").fields if name != "size"}
        out["engine"] = ffi.string(r.engine).decode() if r.engine != ffi.NULL else ""
        return out

    def colors(self, colormap=None, low_percentile=1.0, high_percentile=99.0):
        """(n, 3) uint8 sRGB: the colour map of ln Q from its low to its high percentile."""
        o, _keep = _color_options(colormap, low_percentile, high_percentile)
        out = np.empty((len(self.lnq), 3), dtype=np.uint8)
        check(lib.cpc_field_get_colors(self._h, o, ffi.cast("uint8_t*", ffi.from_buffer(out)), out.size))
        return out

    def displace(self, amount, quantity="lnq"):
        """A field with the same values on the mesh moved along its normals by amount * t."""
        o = sized("cpc_displace_options", lib.cpc_displace_options_init)
        o.amount, o.quantity = amount, _choice(_QUANTITY, quantity, "quantity")
        out = ffi.new("cpc_field*")
        check(lib.cpc_field_displace(self._h, o, out))
        return Field(_owned("cpc_field", out[0], lib.cpc_field_destroy))

    def write_ply(self, path, ascii=False, colors=True, colormap=None, low_percentile=1.0, high_percentile=99.0):
        """The mesh with per-vertex q, lnq and colours (atomic)."""
        o = sized("cpc_ply_options", lib.cpc_ply_options_init)
        o.ascii, o.colors = int(ascii), int(colors)
        o.low_percentile, o.high_percentile = low_percentile, high_percentile
        keep = ffi.new("char[]", colormap.encode()) if colormap else ffi.NULL
        o.colormap = keep
        check(lib.cpc_field_write_ply(self._h, _path(path), o))

    def write_gltf(self, path, atlas=None, image=None, colormap=None, low_percentile=1.0, high_percentile=99.0):
        """Binary glTF 2.0 (.glb): with an atlas and its image, the colour texture as
        baseColorTexture and Q as a second texture; without, vertex colours (COLOR_0)."""
        o = sized("cpc_gltf_options", lib.cpc_gltf_options_init)
        o.low_percentile, o.high_percentile = low_percentile, high_percentile
        keep = ffi.new("char[]", colormap.encode()) if colormap else ffi.NULL
        o.colormap = keep
        check(lib.cpc_field_write_gltf(self._h, atlas._h if atlas else ffi.NULL, image._h if image else ffi.NULL,
                                       _path(path), o))


def synthesize(mesh, context=None, progress=None, **params):
    """Synthesises a texture on ``mesh``; ``params`` are cpc_params' fields with their C
    defaults (see :func:`default_params`), enums by name, maps as arrays or specs.  The GIL is
    released while the library works; ``progress`` as in :class:`_Progress`."""
    p, keep = _params.build(mesh, params)
    watch = _Progress(progress)
    p.progress = watch.c
    out = ffi.new("cpc_field*")
    ctx = _ctx(context)
    watch.run(lib.cpc_field_synthesize(ctx, mesh._h, p, out), ctx, lambda: lib.cpc_field_destroy(out))
    del keep
    return Field(_owned("cpc_field", out[0], lib.cpc_field_destroy))


def synthesize_channels(mesh, count=3, correlation=0.5, context=None, **params):
    """``count`` correlated fields (for colour), Corr(ln Q_i, ln Q_j) = correlation."""
    p, keep = _params.build(mesh, params)
    out = ffi.new("cpc_field[]", count)
    ctx = _ctx(context)
    check(lib.cpc_field_synthesize_channels(ctx, mesh._h, p, correlation, count, out), ctx)
    del keep
    return [Field(_owned("cpc_field", out[i], lib.cpc_field_destroy)) for i in range(count)]


def default_params():
    """Every keyword :func:`synthesize` takes, with the C default (enums as numbers)."""
    return _params.defaults()


class Atlas:
    """The mesh's uvs or generated charts at a resolution (``uv_source`` "auto", "mesh" or
    "generate")."""

    def __init__(self, mesh, uv_source="auto", resolution=2048, padding=4, gutter=16, context=None):
        o = sized("cpc_atlas_options", lib.cpc_atlas_options_init)
        o.uv_source = _choice(_UV_SOURCE, uv_source, "uv_source")
        o.resolution, o.padding, o.gutter = resolution, padding, gutter
        out = ffi.new("cpc_atlas*")
        ctx = _ctx(context)
        check(lib.cpc_atlas_create(ctx, mesh._h, o, out), ctx)
        self._h = _owned("cpc_atlas", out[0], lib.cpc_atlas_destroy)

    @property
    def info(self):
        return _info("cpc_atlas_info", lib.cpc_atlas_info_init, lib.cpc_atlas_get_info, self._h)

    @property
    def uvs(self):
        """(triangles, 3, 2) float64: corner k of triangle t; v = 0 is the image's bottom row."""
        out = np.empty((self.info["triangle_count"], 3, 2), dtype=np.float64)
        check(lib.cpc_atlas_get_uvs(self._h, _F64, ffi.from_buffer(out), out.size))
        return _readonly(out)

    def write_obj(self, path, texture_name=None):
        """OBJ with the atlas's uvs and, with texture_name, an MTL whose map_Kd names it."""
        name = texture_name.encode() if texture_name else ffi.NULL
        check(lib.cpc_atlas_write_obj(self._h, _path(path), name))

    def write_ply(self, field, path, ascii=False, colormap=None):
        o = sized("cpc_ply_options", lib.cpc_ply_options_init)
        o.ascii = int(ascii)
        keep = ffi.new("char[]", colormap.encode()) if colormap else ffi.NULL
        o.colormap = keep
        check(lib.cpc_atlas_write_ply(self._h, field._h, _path(path), o))


class Image(_Quantities):
    """A texture baked into an atlas: ``lnq``, ``q`` (height, width) float32 arrays, row 0 at
    the top; ``coverage`` uint8 (2 covered, 1 gutter, 0 background)."""

    def __init__(self, handle):
        self._h = handle
        self._cache = {}

    @property
    def info(self):
        return _info("cpc_image_info", lib.cpc_image_info_init, lib.cpc_image_get_info, self._h)

    @property
    def shape(self):
        i = self.info
        return i["height"], i["width"]

    def _get(self, quantity):
        if quantity not in self._cache:
            out = np.empty(self.shape, dtype=np.float32)
            check(lib.cpc_image_get(self._h, _QUANTITY[quantity], _F32, ffi.from_buffer(out), out.size))
            self._cache[quantity] = _readonly(out)
        return self._cache[quantity]

    @property
    def coverage(self):
        out = np.empty(self.shape, dtype=np.uint8)
        check(lib.cpc_image_get_coverage(self._h, ffi.cast("uint8_t*", ffi.from_buffer(out)), out.size))
        return _readonly(out)

    def colors(self, colormap=None, low_percentile=1.0, high_percentile=99.0):
        """(height, width, 3) uint8 sRGB: the colour map of ln Q over its covered texels'
        low to high percentile, row 0 at the top."""
        o, _keep = _color_options(colormap, low_percentile, high_percentile)
        out = np.empty(self.shape + (3,), dtype=np.uint8)
        check(lib.cpc_image_get_colors(self._h, o, ffi.cast("uint8_t*", ffi.from_buffer(out)), out.size))
        return out

    def write_exr(self, path, channels=("q",), half=False, colormap=None, compression="auto"):
        """EXR with channels among "q" (Y), "lnq" and "rgb"; compression "auto" (zip for half
        floats or rgb, else none), "none" or "zip"."""
        bits = {"q": 1, "lnq": 2, "rgb": 4}
        kinds = {"auto": 0, "none": 1, "zip": 2}
        if compression not in kinds:
            raise ValueError(f"compression must be one of auto, none, zip, not {compression!r}")
        o = sized("cpc_exr_options", lib.cpc_exr_options_init)
        o.channels = sum(bits[c] for c in channels)
        o.half = int(half)
        o.compression = kinds[compression]
        keep = ffi.new("char[]", colormap.encode()) if colormap else ffi.NULL
        o.colormap = keep
        check(lib.cpc_image_write_exr(self._h, _path(path), o))

    def write_preview(self, atlas, path, view_size=512, views=3, colormap=None):
        """A PNG render of the mesh textured through the atlas."""
        o = sized("cpc_preview_options", lib.cpc_preview_options_init)
        o.view_size, o.views = view_size, views
        keep = ffi.new("char[]", colormap.encode()) if colormap else ffi.NULL
        o.colormap = keep
        check(lib.cpc_image_write_preview(self._h, atlas._h, _path(path), o))


def bake(field, atlas, mode="vertex", context=None, progress=None):
    """Bakes the field into the atlas ("vertex" or "texel" mode); the GIL is released."""
    o = sized("cpc_bake_options", lib.cpc_bake_options_init)
    o.mode = _choice(_BAKE_MODE, mode, "mode")
    watch = _Progress(progress)
    o.progress = watch.c
    out = ffi.new("cpc_image*")
    ctx = _ctx(context)
    watch.run(lib.cpc_image_bake(ctx, field._h, atlas._h, o, out), ctx, lambda: lib.cpc_image_destroy(out))
    return Image(_owned("cpc_image", out[0], lib.cpc_image_destroy))


__all__ = ["Context", "Mesh", "Field", "Atlas", "Image", "synthesize", "synthesize_channels", "bake",
           "default_params", "default_context", "CancelledError"]
