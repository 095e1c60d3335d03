"""glTF 2.0 output read back with pygltflib and trimesh: positions, normals, uvs, the colour
texture in baseColorTexture, Q as the second texture named in the material's extras, vertex
colours without an atlas, and cpc-bake --gltf."""

import io
import json
import os
import subprocess

import numpy as np
import pytest

import cpc
from conftest import HERE, need, shared_mesh, unavailable

COMPONENTS = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def accessor(gltf, index):
    a = gltf.accessors[index]
    view = gltf.bufferViews[a.bufferView]
    blob = gltf.binary_blob()
    start = view.byteOffset + (a.byteOffset or 0)
    data = np.frombuffer(blob, dtype=COMPONENTS[a.componentType], count=a.count * WIDTH[a.type], offset=start)
    return data.reshape(a.count, WIDTH[a.type]) if WIDTH[a.type] > 1 else data


def png(gltf, image_index):
    from PIL import Image as PILImage

    image = gltf.images[image_index]
    assert image.mimeType == "image/png" and image.bufferView is not None
    view = gltf.bufferViews[image.bufferView]
    data = gltf.binary_blob()[view.byteOffset:view.byteOffset + view.byteLength]
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return PILImage.open(io.BytesIO(data))


@pytest.fixture(scope="module")
def spot():
    mesh = cpc.Mesh.load(shared_mesh("spot.obj"))
    field = cpc.synthesize(mesh, sigma=0.5, seed=5)
    atlas = cpc.Atlas(mesh, resolution=256)
    return mesh, field, atlas, cpc.bake(field, atlas)


def test_textured_glb_holds_the_mesh_uvs_and_both_textures(spot, tmp_path):
    pygltflib = need("pygltflib")
    need("PIL")
    mesh, field, atlas, image = spot
    path = tmp_path / "spot.glb"
    field.write_gltf(path, atlas, image)
    gltf = pygltflib.GLTF2().load(str(path))
    assert gltf.asset.version == "2.0" and len(gltf.meshes) == 1
    prim = gltf.meshes[0].primitives[0]
    positions = accessor(gltf, prim.attributes.POSITION)
    normals = accessor(gltf, prim.attributes.NORMAL)
    uvs = accessor(gltf, prim.attributes.TEXCOORD_0)
    indices = accessor(gltf, prim.indices).reshape(-1, 3)
    assert prim.attributes.COLOR_0 is None
    # Each triangle corner is the mesh's vertex at the atlas's uv (v flipped for glTF).
    assert len(indices) == mesh.info["triangle_count"]
    corners = indices.reshape(-1)
    assert np.array_equal(positions[corners], mesh.vertices[mesh.faces.reshape(-1)].astype(np.float32))
    expect_uv = atlas.uvs.reshape(-1, 2).astype(np.float32)
    assert np.array_equal(uvs[corners, 0], expect_uv[:, 0])
    assert np.array_equal(uvs[corners, 1], np.float32(1) - expect_uv[:, 1])
    assert np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)
    assert len(positions) == len(np.unique(np.column_stack([mesh.faces.reshape(-1), expect_uv]), axis=0))
    assert gltf.accessors[prim.attributes.POSITION].min == pytest.approx(list(positions.min(axis=0)))
    # The colour texture is the image's colours; Q's texture its ln Q over the covered range.
    material = gltf.materials[prim.material]
    base = gltf.textures[material.pbrMetallicRoughness.baseColorTexture.index]
    colour = np.asarray(png(gltf, base.source).convert("RGB"))
    assert np.array_equal(colour, image.colors())
    q = material.extras["cpc_q"]
    grey = np.asarray(png(gltf, gltf.textures[q["index"]].source), dtype=np.float64)
    assert grey.shape == image.shape and grey.max() == 65535 and grey.min() == 0
    info = image.info
    assert q["lnq_min"] == info["log_q_min"] and q["lnq_max"] == info["log_q_max"] and q["texCoord"] == 0
    lnq = q["lnq_min"] + (q["lnq_max"] - q["lnq_min"]) * grey / 65535
    covered = image.coverage == 2
    step = (q["lnq_max"] - q["lnq_min"]) / 65535
    assert np.abs(lnq[covered] - image.lnq[covered]).max() <= step / 2 + 1e-6


def test_without_an_atlas_the_colours_are_per_vertex(tmp_path):
    pygltflib = need("pygltflib")
    mesh = cpc.Mesh.icosphere(1.0, 3)
    field = cpc.synthesize(mesh, sigma=0.5)
    path = tmp_path / "sphere.glb"
    field.write_gltf(path, colormap="ice")
    gltf = pygltflib.GLTF2().load(str(path))
    prim = gltf.meshes[0].primitives[0]
    assert prim.attributes.TEXCOORD_0 is None and not gltf.images and not gltf.textures
    colours = accessor(gltf, prim.attributes.COLOR_0)
    srgb = field.colors(colormap="ice") / 255.0
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    assert np.allclose(colours, linear, atol=1e-6)
    assert np.array_equal(accessor(gltf, prim.indices).reshape(-1, 3), mesh.faces)
    assert np.array_equal(accessor(gltf, prim.attributes.POSITION), mesh.vertices.astype(np.float32))


def test_vertices_in_no_triangle_get_unit_normals(tmp_path):
    pygltflib = need("pygltflib")
    grid = cpc.Mesh.grid(1.0, 1.0, 16, 16)
    vertices = np.vstack([grid.vertices, [[5.0, 5.0, 5.0]]])  # one vertex in no triangle
    mesh = cpc.Mesh.from_arrays(vertices, grid.faces)
    path = tmp_path / "isolated.glb"
    cpc.synthesize(mesh, sigma=0.5).write_gltf(path)
    gltf = pygltflib.GLTF2().load(str(path))
    normals = accessor(gltf, gltf.meshes[0].primitives[0].attributes.NORMAL)
    assert len(normals) == len(vertices)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-6)


def test_trimesh_reads_the_textured_glb(spot, tmp_path):
    trimesh = need("trimesh")
    need("PIL")
    mesh, field, atlas, image = spot
    path = tmp_path / "spot.glb"
    field.write_gltf(path, atlas, image)
    scene = trimesh.load(str(path), process=False)
    (geometry,) = scene.geometry.values()
    assert len(geometry.faces) == mesh.info["triangle_count"]
    texture = geometry.visual.material.baseColorTexture
    assert texture.size == (256, 256)
    assert np.array_equal(np.asarray(texture.convert("RGB")), image.colors())


def test_gltf_errors(spot, tmp_path):
    mesh, field, atlas, image = spot
    with pytest.raises(cpc.ParameterError, match="an image without its atlas"):
        field.write_gltf(tmp_path / "a.glb", image=image)
    other = cpc.synthesize(cpc.Mesh.icosphere(1.0, 2))
    with pytest.raises(cpc.ParameterError, match="another mesh"):
        other.write_gltf(tmp_path / "b.glb", atlas, image)
    with pytest.raises(cpc.FileError, match="CPC_ERROR_FILE_WRITE"):
        field.write_gltf(tmp_path / "missing" / "c.glb", atlas, image)
    with pytest.raises(cpc.ParameterError, match="colour map|colormap"):
        field.write_gltf(tmp_path / "d.glb", colormap="no-such-map")
    assert sorted(os.listdir(tmp_path)) == []


def cpc_bake():
    path = os.environ.get("CPC_BAKE") or os.path.join(HERE, "..", "..", "build", "cpc-bake")
    if not os.path.exists(path):
        unavailable("no cpc-bake at %s (build it, or set CPC_BAKE)" % path)
    return path


def test_cpc_bake_writes_textured_and_vertex_coloured_glb(tmp_path):
    pygltflib = need("pygltflib")
    spot_obj = shared_mesh("spot.obj")
    textured, plain = tmp_path / "t.glb", tmp_path / "p.glb"
    out = subprocess.run([cpc_bake(), spot_obj, "-o", str(tmp_path / "t.ply"), "--preview", str(tmp_path / "t.png"),
                          "--atlas-size", "128", "--gltf", str(textured), "--json", "-q"],
                         check=True, capture_output=True, text=True).stdout
    assert json.loads(out)["outputs"]["gltf"] == str(textured)
    subprocess.run([cpc_bake(), spot_obj, "-o", str(tmp_path / "p.ply"), "--gltf", str(plain), "-q"], check=True)
    t = pygltflib.GLTF2().load(str(textured))
    assert t.materials[0].pbrMetallicRoughness.baseColorTexture is not None and len(t.images) == 2
    p = pygltflib.GLTF2().load(str(plain))
    assert p.meshes[0].primitives[0].attributes.COLOR_0 is not None and not p.images
