# SPDX-License-Identifier: Apache-2.0
"""The Python package against the C API: the same textures bit for bit on the shared meshes,
the library's errors as exceptions, threads, the GIL, progress and cancellation."""

import _thread
import io
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import cpc
from conftest import need, shared_mesh, unavailable

SMALL = dict(sigma=0.5, seed=3)


def icosphere(subdivisions=3):
    return cpc.Mesh.icosphere(1.0, subdivisions)


@pytest.mark.parametrize("name", ["spot.obj", "camelhead.obj"])
def test_field_image_and_colours_are_bit_equal_to_the_c_api(name, reference_program, reference_context, tmp_path):
    path = shared_mesh(name)
    seed, sigma, resolution = 11, 0.45, 256
    out = [str(tmp_path / f) for f in ("field", "image", "colours")]
    subprocess.run([reference_program, path, str(seed), str(sigma), "2", str(resolution)] + out, check=True)
    mesh = cpc.Mesh.load(path, context=reference_context)
    field = cpc.synthesize(mesh, context=reference_context, seed=seed, sigma=sigma)
    c_lnq = np.fromfile(out[0], dtype=np.float64)
    assert field.lnq.dtype == np.float64 and field.lnq.shape == c_lnq.shape
    assert np.array_equal(field.lnq, c_lnq)
    image = cpc.bake(field, cpc.Atlas(mesh, resolution=resolution, context=reference_context),
                     context=reference_context)
    assert image.lnq.shape == (resolution, resolution)
    assert np.array_equal(image.lnq, np.fromfile(out[1], dtype=np.float32).reshape(resolution, resolution))
    assert np.array_equal(image.colors(), np.fromfile(out[2], dtype=np.uint8).reshape(resolution, resolution, 3))


def test_q_is_exp_lnq_and_arrays_are_read_only():
    field = cpc.synthesize(icosphere(), **SMALL)
    assert np.allclose(field.q, np.exp(field.lnq), rtol=1e-12, atol=0)
    with pytest.raises(ValueError):
        field.q[0] = 1.0
    stats = field.stats("lnq")
    assert stats["min"] == field.lnq.min() and stats["max"] == field.lnq.max()


def test_keyword_defaults_are_the_c_defaults():
    d = cpc.default_params()
    assert d["sigma"] == 0.4 and d["c"] == 1.0 and d["seed"] == 1 and d["l"] == 2.0 and d["L"] == 0.25
    assert d["law"] == 0 and d["metric"] == 1 and d["centres"] == 1 and d["orientation_axis"] == (1.0, 0.0, 0.0)
    mesh = icosphere()
    assert np.array_equal(cpc.synthesize(mesh).lnq, cpc.synthesize(mesh, **d).lnq)
    assert np.array_equal(cpc.synthesize(mesh, law="twopoint", pattern="smooth").lnq,
                          cpc.synthesize(mesh, law=4, pattern=2).lnq)


def test_from_arrays_reads_float32_float64_and_strided_arrays_alike():
    base = icosphere(2)
    v64, faces = np.array(base.vertices), np.array(base.faces)
    m64 = cpc.Mesh.from_arrays(v64, faces)
    wide = np.zeros((len(v64), 5))
    wide[:, 1:4] = v64
    m_strided = cpc.Mesh.from_arrays(wide[:, 1:4], faces.astype(np.int64))
    assert np.array_equal(m64.vertices, v64) and np.array_equal(m64.faces, faces)
    assert np.array_equal(m_strided.vertices, v64)
    m32 = cpc.Mesh.from_arrays(v64.astype(np.float32), faces)
    assert np.array_equal(m32.vertices, v64.astype(np.float32).astype(np.float64))
    assert np.array_equal(cpc.synthesize(m64, **SMALL).lnq, cpc.synthesize(base, **SMALL).lnq)


def test_per_vertex_and_per_corner_uvs_give_a_mesh_with_uvs():
    base = cpc.Mesh.grid(1, 1, 8, 8)
    v, f = base.vertices, base.faces
    assert cpc.Mesh.from_arrays(v, f, uvs=v[:, :2]).info["has_uvs"] == 1
    corner = v[:, :2][f]
    assert cpc.Mesh.from_arrays(v, f, uvs=corner).info["has_uvs"] == 1
    with pytest.raises(ValueError, match="uvs must have shape"):
        cpc.Mesh.from_arrays(v, f, uvs=np.zeros((3, 2)))


def test_mesh_errors_carry_the_library_code_and_message():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
    with pytest.raises(cpc.MeshError, match="CPC_ERROR_INDEX_OUT_OF_RANGE") as e:
        cpc.Mesh.from_arrays(v, np.array([[0, 1, 7]], dtype=np.uint32))
    assert e.value.code == 6 and e.value.name == "CPC_ERROR_INDEX_OUT_OF_RANGE"
    bad = v.copy()
    bad[1, 0] = np.nan
    with pytest.raises(cpc.MeshError, match="CPC_ERROR_NONFINITE_VALUE"):
        cpc.Mesh.from_arrays(bad, np.array([[0, 1, 2]]))
    with pytest.raises(cpc.MeshError, match="CPC_ERROR_EMPTY_MESH"):
        cpc.Mesh.from_arrays(v, np.zeros((0, 3), dtype=np.uint32))
    with pytest.raises(IndexError):
        cpc.Mesh.from_arrays(v, np.array([[0, 1, -1]]))
    with pytest.raises(ValueError, match="vertices must have shape"):
        cpc.Mesh.from_arrays(v[:, :2], np.array([[0, 1, 2]]))


def test_arrays_of_booleans_complex_numbers_strings_or_objects_are_refused_by_name():
    m = cpc.Mesh.icosphere(1.0, 2)
    v, f = np.array(m.vertices), np.array(m.faces)
    for bad in (v.astype(np.complex128), v.astype(str), v.astype(object), v > 0):
        with pytest.raises(TypeError, match="vertices must hold real numbers .* not " + str(bad.dtype)):
            cpc.Mesh.from_arrays(bad, f)
    with pytest.raises(TypeError, match="uvs must hold real numbers"):
        cpc.Mesh.from_arrays(v, f, uvs=np.zeros((len(f), 3, 2), dtype=np.complex64))
    with pytest.raises(TypeError, match="c_map must hold real numbers"):
        cpc.synthesize(m, c_map=np.array(["1"] * m.vertex_count))
    with pytest.raises(TypeError, match="orientation must hold real numbers"):
        cpc.synthesize(m, anisotropy=2, orientation=np.ones((m.vertex_count, 3), dtype=complex))
    # Integers are real: converted, the same mesh.
    assert np.array_equal(cpc.Mesh.from_arrays(np.round(v * 100).astype(np.int32), f).vertices, np.round(v * 100))


def test_unknown_choice_names_are_refused_naming_the_choices():
    m = cpc.Mesh.icosphere(1.0, 2)
    field = cpc.synthesize(m, seed=1)
    with pytest.raises(ValueError, match="engine must be one of auto, reference, opencl, not 'gpu'"):
        cpc.Context("gpu")
    with pytest.raises(ValueError, match="uv_source must be one of auto, mesh, generate"):
        cpc.Atlas(m, uv_source="charts", resolution=64)
    with pytest.raises(ValueError, match="mode must be one of vertex, texel"):
        cpc.bake(field, cpc.Atlas(m, resolution=64), mode="texels")
    with pytest.raises(ValueError, match="quantity must be one of lnq, q"):
        field.stats("Q")
    with pytest.raises(ValueError, match="quantity must be one of lnq, q"):
        field.displace(0.1, quantity="height")


def test_file_errors_are_os_errors(tmp_path):
    with pytest.raises(cpc.FileError, match="CPC_ERROR_FILE_NOT_FOUND") as e:
        cpc.Mesh.load(tmp_path / "missing.obj")
    assert isinstance(e.value, OSError)
    junk = tmp_path / "junk.xyz"
    junk.write_text("not a mesh")
    with pytest.raises(cpc.FileError, match="CPC_ERROR_FILE_FORMAT"):
        cpc.Mesh.load(junk)
    field = cpc.synthesize(icosphere(2), **SMALL)
    with pytest.raises(cpc.FileError, match="CPC_ERROR_FILE_WRITE"):
        field.write_ply(tmp_path / "no" / "such" / "dir.ply")
    assert not (tmp_path / "no").exists()


def test_parameter_errors_raise_the_library_message():
    mesh = icosphere(2)
    with pytest.raises(cpc.ParameterError, match="sigma") as e:
        cpc.synthesize(mesh, sigma=-1.0)
    assert e.value.code == 3 and isinstance(e.value, ValueError)
    with pytest.raises(cpc.ParameterError, match="CPC_ERROR_INVALID_PARAMETER"):
        cpc.synthesize(mesh, l=1.0, L=0.5, l_unit="absolute", L_unit="absolute")
    with pytest.raises(cpc.ParameterError):
        cpc.synthesize(mesh, c=float("nan"))
    with pytest.raises(cpc.ResourceError, match="CPC_ERROR_TOO_MUCH_WORK"):
        cpc.synthesize(mesh, max_multipliers=1)
    with pytest.raises(TypeError, match="unknown parameter 'sigmaa'"):
        cpc.synthesize(mesh, sigmaa=0.3)
    with pytest.raises(ValueError, match="law must be one of"):
        cpc.synthesize(mesh, law="cauchy")
    with pytest.raises(ValueError, match="c_map must hold one value per vertex"):
        cpc.synthesize(mesh, c_map=np.ones(3))
    with pytest.raises(cpc.ParameterError, match="atlas|resolution"):
        cpc.Atlas(mesh, resolution=3)


def test_maps_as_arrays_or_specs_are_the_same_texture():
    mesh = icosphere()
    by_spec = cpc.synthesize(mesh, c_map="height:y:0.3:2", **SMALL)
    by_array = cpc.synthesize(mesh, c_map=mesh.make_map(source="height", axis=1, low=0.3, high=2.0), **SMALL)
    assert np.array_equal(by_spec.lnq, by_array.lnq)
    assert not np.array_equal(by_spec.lnq, cpc.synthesize(mesh, **SMALL).lnq)


def test_the_texture_is_the_same_for_any_thread_count_and_concurrent_calls():
    mesh = icosphere(4)
    one = cpc.synthesize(mesh, context=cpc.Context("reference", threads=1), **SMALL).lnq
    two = cpc.synthesize(mesh, context=cpc.Context("reference", threads=2), **SMALL).lnq
    assert np.array_equal(one, two)
    shared = cpc.Context("reference", threads=2)
    results = [None] * 4

    def run(i):
        results[i] = cpc.synthesize(mesh, context=shared, **SMALL).lnq

    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(r is not None and np.array_equal(r, one) for r in results)


def test_the_gil_is_released_while_the_library_synthesises():
    # A worker synthesises with no Python callback; the main thread keeps running Python while
    # the worker is inside the library.  With the GIL held it could not run at all meanwhile.
    mesh = icosphere(6)
    ctx = cpc.Context("reference", threads=1)
    inside = threading.Event()
    done = threading.Event()

    def work():
        inside.set()
        cpc.synthesize(mesh, context=ctx, l=1.0, **SMALL)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    inside.wait()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert ticks >= 20, "the main thread ran %d times while the worker synthesised" % ticks


def test_progress_reaches_one_and_returning_true_cancels():
    mesh = icosphere(4)
    seen = []
    cpc.synthesize(mesh, progress=seen.append, **SMALL)
    assert seen and seen[-1] == 1.0 and all(0.0 <= f <= 1.0 for f in seen)
    assert seen == sorted(seen)
    calls = []

    def stop(fraction):
        calls.append(fraction)
        return True

    with pytest.raises(cpc.CancelledError, match="CPC_ERROR_CANCELLED"):
        cpc.synthesize(mesh, progress=stop, **SMALL)
    assert len(calls) == 1


def test_an_exception_in_the_callback_cancels_and_is_raised():
    mesh = icosphere(4)

    def boom(fraction):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        cpc.synthesize(mesh, progress=boom, **SMALL)


@pytest.fixture
def ctrl_c():
    # Python's own SIGINT handler, which _thread.interrupt_main needs: a shell starts background
    # jobs with SIGINT ignored, and Python then keeps it ignored.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_cancels_synthesis_and_bakes(ctrl_c):
    mesh = icosphere(5)
    calls = []

    def interrupt(fraction):
        calls.append(fraction)
        if len(calls) == 2:
            _thread.interrupt_main()  # as Ctrl-C: KeyboardInterrupt in the main thread

    with pytest.raises(KeyboardInterrupt):
        cpc.synthesize(mesh, progress=interrupt, **SMALL)
    assert len(calls) == 2  # the library stopped at the next call
    field = cpc.synthesize(mesh, **SMALL)
    atlas = cpc.Atlas(mesh, resolution=128)
    calls.clear()
    with pytest.raises(KeyboardInterrupt):
        cpc.bake(field, atlas, mode="texel", progress=interrupt)
    assert len(calls) == 2


def test_ctrl_c_in_the_last_progress_call_is_not_lost(ctrl_c):
    # A Ctrl-C that lands in the last call (fraction 1) still cancels: it is raised, and the
    # binding releases whatever the call had made.
    seen = []

    def interrupt_at_the_end(fraction):
        seen.append(fraction)
        if fraction >= 1.0:
            _thread.interrupt_main()
            time.sleep(0.01)  # checks for signals: the KeyboardInterrupt is raised here, in the callback

    with pytest.raises(KeyboardInterrupt):
        cpc.synthesize(icosphere(4), progress=interrupt_at_the_end, **SMALL)
    assert seen[-1] == 1.0


def test_ctrl_c_without_a_callback_still_cancels(ctrl_c):
    # The binding always passes a callback, so a pending KeyboardInterrupt stops the work.  A
    # cancel is heard between launches of some 0.1 s of fronts each: the mesh has several (an
    # icosphere 6 had two, so its cancelled run often took as long as a whole one).
    mesh = icosphere(7)
    cpc.synthesize(icosphere(2), **SMALL)  # the context made (its engines measured) before any clock
    start = time.monotonic()
    cpc.synthesize(mesh, **SMALL)
    full = time.monotonic() - start
    timer = threading.Timer(full / 8, _thread.interrupt_main)
    timer.start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        cpc.synthesize(mesh, **SMALL)
    cancelled_after = time.monotonic() - start
    timer.join()
    assert cancelled_after < full


def test_tqdm_bars_advance_to_their_total():
    tqdm = need("tqdm")
    with tqdm.tqdm(total=100, file=io.StringIO()) as bar:
        cpc.synthesize(icosphere(3), progress=bar, **SMALL)
        assert bar.n == pytest.approx(100)


def test_bakes_and_writers(tmp_path):
    mesh = icosphere(3)
    field = cpc.synthesize(mesh, **SMALL)
    atlas = cpc.Atlas(mesh, resolution=128)
    assert atlas.info["generated"] == 1 and atlas.uvs.shape == (mesh.info["triangle_count"], 3, 2)
    image = cpc.bake(field, atlas)
    texel = cpc.bake(field, atlas, mode="texel")
    assert image.shape == (128, 128) and image.lnq.dtype == np.float32
    covered = image.coverage == 2
    assert covered.sum() == image.info["covered_texels"] > 0
    assert np.allclose(image.q, np.exp(image.lnq), rtol=1e-6)
    assert not np.array_equal(image.lnq, texel.lnq)
    rgb = image.colors(colormap="grey")
    assert rgb.shape == (128, 128, 3) and np.array_equal(rgb[..., 0], rgb[..., 1])
    assert field.colors().shape == (mesh.vertex_count, 3)
    files = {"f.ply": lambda p: field.write_ply(p), "a.ply": lambda p: atlas.write_ply(field, p),
             "a.obj": lambda p: atlas.write_obj(p, "tex.png"), "i.exr": lambda p: image.write_exr(p, ("q", "rgb")),
             "p.png": lambda p: image.write_preview(atlas, p, view_size=64, views=1)}
    for name, write in files.items():
        write(tmp_path / name)
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "a.mtl").read_text().count("map_Kd tex.png") == 1
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image.write_exr(tmp_path / "stored.exr")  # float Q: stored as it is by default
    image.write_exr(tmp_path / "zipped.exr", compression="zip")
    stored, zipped = (tmp_path / "stored.exr").stat().st_size, (tmp_path / "zipped.exr").stat().st_size
    assert stored > 128 * 128 * 4 > zipped
    with pytest.raises(ValueError, match="compression"):
        image.write_exr(tmp_path / "bad.exr", compression="piz")


def test_trimesh_round_trip():
    trimesh = need("trimesh")
    tm = trimesh.creation.icosphere(subdivisions=2)
    mesh = cpc.Mesh.from_trimesh(tm)
    assert np.array_equal(mesh.vertices, tm.vertices) and np.array_equal(mesh.faces, tm.faces)
    field = cpc.synthesize(mesh, **SMALL)
    back = mesh.to_trimesh(field)
    assert np.array_equal(back.vertices, tm.vertices) and np.array_equal(back.faces, tm.faces)
    assert np.array_equal(back.visual.vertex_colors[:, :3], field.colors())
    assert np.array_equal(back.vertex_attributes["lnq"], field.lnq)


def test_presets_load_and_synthesise():
    names = cpc.preset_names()
    assert {"lichen", "marble", "terrain"} <= set(names)
    mesh = cpc.Mesh.grid(1.0, 1.0, 128, 128)  # fine enough for every preset's l < L
    for name in names:
        params, output = cpc.load_preset(name)
        assert "colormap" in output
        field = cpc.synthesize(mesh, **params)
        assert np.isfinite(field.lnq).all()
    params, _ = cpc.load_preset("marble")
    assert params["anisotropy"] == 14 and params["L_unit"] == "bbox_diagonal"


def test_context_engines():
    ref = cpc.Context("reference", threads=1)
    assert ref.engine == "reference" and "reference" in ref.describe()
    assert cpc.default_context().engine in ("reference", "opencl")


def test_the_c_accessors_refuse_buffers_too_small():
    from cpc._native import ffi, lib

    mesh = icosphere(2)
    n = mesh.vertex_count
    small = ffi.new("double[]", 3 * n - 1)
    assert lib.cpc_mesh_get_positions(mesh._h, 1, small, 3 * n - 1) == lib.CPC_ERROR_BUFFER_TOO_SMALL
    assert "buffer holds" in ffi.string(lib.cpc_last_error()).decode()
    tri = ffi.new("uint32_t[]", 2)
    assert lib.cpc_mesh_get_triangles(mesh._h, tri, 2) == lib.CPC_ERROR_BUFFER_TOO_SMALL
    field = cpc.synthesize(mesh, **SMALL)
    rgb = ffi.new("uint8_t[]", 3 * n)
    assert lib.cpc_field_get_colors(field._h, ffi.NULL, rgb, 3 * n - 1) == lib.CPC_ERROR_BUFFER_TOO_SMALL
    assert lib.cpc_field_get_colors(field._h, ffi.NULL, rgb, 3 * n) == lib.CPC_SUCCESS
    with pytest.raises(cpc.ParameterError, match="percentiles"):
        field.colors(low_percentile=50, high_percentile=50)


def test_field_colours_are_the_ply_colours(tmp_path):
    trimesh = need("trimesh")
    mesh = icosphere(3)
    field = cpc.synthesize(mesh, **SMALL)
    field.write_ply(tmp_path / "f.ply", colormap="sea")
    back = trimesh.load(str(tmp_path / "f.ply"), process=False)
    assert np.array_equal(back.visual.vertex_colors[:, :3], field.colors(colormap="sea"))


def test_opencl_and_reference_contexts_give_the_same_texture():
    from cpc._native import ffi, lib

    count = ffi.new("size_t*")
    assert lib.cpc_device_get_count(count) == lib.CPC_SUCCESS
    if count[0] == 0:
        unavailable("no OpenCL device")
    mesh = icosphere(4)
    opencl = cpc.Context("opencl")
    assert opencl.engine == "opencl"
    on_device = cpc.synthesize(mesh, context=opencl, metric="graph", **SMALL)
    on_cpu = cpc.synthesize(mesh, context=cpc.Context("reference", threads=2), metric="graph", **SMALL)
    assert on_device.report["engine"] == "opencl"
    assert np.array_equal(on_device.lnq, on_cpu.lnq)
