"""Headless check of the add-on in Blender (run by tests/test_blender.py):
    blender -b --factory-startup --python-exit-code 1 --python test_addon.py -- ADDON.zip MESH.obj OUT_DIR
Installs and enables the add-on from its zip, runs both operators on the mesh, checks the
attributes, the images and the node links, renders the textured mesh and an untextured one
(their pixels must differ), then imports a glTF that libcpc wrote and checks that Blender's
importer connects its image to Base Color.  Renders land in OUT_DIR."""

import os
import sys

import bpy
import numpy as np

zip_path, mesh_path, out_dir = sys.argv[sys.argv.index("--") + 1:]
RES = 256


def check(condition, what):
    if not condition:
        raise AssertionError(what)
    print("ok:", what)


def install():
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    bpy.ops.preferences.addon_enable(module="cpc_blender")
    check(hasattr(bpy.types.Scene, "cpc") and hasattr(bpy.ops.cpc, "bake"), "the add-on registers")
    from cpc_blender import CPC_PT_panel

    check(CPC_PT_panel.bl_space_type == "PROPERTIES", "its panel is in the Properties editor")


def clear():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)


def load(path):
    bpy.ops.wm.obj_import(filepath=path)
    obj = bpy.context.selected_objects[0]
    bpy.context.view_layer.objects.active = obj
    return obj


def stage(obj):
    """Camera and light around the object; Cycles at a small size."""
    for polygon in obj.data.polygons:
        polygon.use_smooth = True
    corners = np.array([obj.matrix_world @ v.co for v in obj.data.vertices])
    centre = (corners.min(0) + corners.max(0)) / 2
    radius = float(np.linalg.norm(corners.max(0) - corners.min(0))) / 2
    cam_data = bpy.data.cameras.new("cam")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = 2.1 * radius
    cam = bpy.data.objects.new("cam", cam_data)
    cam.location = centre + np.array([2.2, -3.0, 1.2]) * radius
    target = bpy.data.objects.new("target", None)
    target.location = centre
    for o in (cam, target):
        bpy.context.scene.collection.objects.link(o)
    track = cam.constraints.new("TRACK_TO")
    track.target = target
    track.track_axis, track.up_axis = "TRACK_NEGATIVE_Z", "UP_Y"
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.rotation_euler = (0.8, 0.2, 0.6)
    sun.data.energy = 3.0
    bpy.context.scene.collection.objects.link(sun)
    scene = bpy.context.scene
    scene.camera = cam
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.render.resolution_x = scene.render.resolution_y = 320
    scene.render.resolution_percentage = 100
    scene.world = scene.world or bpy.data.worlds.new("world")
    scene.world.color = (0.9, 0.9, 0.9)


def render(name):
    path = os.path.join(out_dir, name)
    bpy.context.scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    pixels = np.array(image.pixels[:], dtype=np.float32)
    bpy.data.images.remove(image)
    return pixels


def test_operators():
    obj = load(mesh_path)
    settings = bpy.context.scene.cpc
    settings.preset = "terrain"
    check(settings.law == "lognormal" and abs(settings.sigma - 0.5) < 1e-6 and settings.colormap == "earth",
          "the terrain preset fills the panel")
    settings.preset = "NONE"
    settings.sigma, settings.seed = 0.55, 4
    check(bpy.ops.cpc.synthesize() == {"FINISHED"}, "synthesise runs")
    me = obj.data
    n = len(me.vertices)
    q = np.empty(n, dtype=np.float32)
    lnq = np.empty(n, dtype=np.float32)
    me.attributes["cpc_q"].data.foreach_get("value", q)
    me.attributes["cpc_lnq"].data.foreach_get("value", lnq)
    check(me.attributes["cpc_q"].domain == "POINT" and me.attributes["cpc_lnq"].data_type == "FLOAT",
          "cpc_q and cpc_lnq are float point attributes")
    import cpc
    from cpc_blender import bridge

    vertices, triangles, _ = bridge.mesh_arrays(obj)
    field = cpc.synthesize(cpc.Mesh.from_arrays(vertices, triangles), **bridge.params_of(settings))
    check(np.array_equal(lnq, field.lnq.astype(np.float32)) and np.array_equal(q, field.q.astype(np.float32)),
          "the attributes are the library's field, vertex for vertex")
    colour = me.color_attributes["cpc_color"]
    rgba = np.empty(4 * n, dtype=np.float32)
    colour.data.foreach_get("color", rgba)
    check(colour.domain == "POINT" and np.ptp(rgba.reshape(-1, 4)[:, :3]) > 0.2, "cpc_color holds varied colours")

    stage(obj)
    plain = render("blender-untextured.png")
    settings.resolution = RES
    settings.uv_source = "GENERATE"
    check(bpy.ops.cpc.bake() == {"FINISHED"}, "bake (generated uvs) runs")
    check("cpc_uv" in me.uv_layers, "generated uvs are the UV map cpc_uv")
    settings.uv_source = "MESH"
    me.uv_layers.active = me.uv_layers[0]
    check(bpy.ops.cpc.bake() == {"FINISHED"}, "bake (the mesh's uvs) runs")
    colour_img = bpy.data.images["cpc_color_" + obj.name]
    q_img = bpy.data.images["cpc_q_" + obj.name]
    check(tuple(colour_img.size) == (RES, RES) and tuple(q_img.size) == (RES, RES), "images of the resolution")
    check(q_img.colorspace_settings.name == "Non-Color" and q_img.is_float, "Q is a non-colour float image")
    qpix = np.array(q_img.pixels[:], dtype=np.float32).reshape(RES, RES, 4)[..., 0]
    check(abs(float(np.median(qpix)) - 1.0) < 0.6 and qpix.max() > 1.5, "Q texels spread around 1")
    tree = obj.active_material.node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    base = bsdf.inputs["Base Color"].links
    check(len(base) == 1 and base[0].from_node.type == "TEX_IMAGE" and base[0].from_node.image == colour_img,
          "the colour image drives Base Color")
    rough = bsdf.inputs["Roughness"].links
    check(len(rough) == 1 and rough[0].from_node.inputs["Value"].links[0].from_node.image == q_img,
          "the Q image drives Roughness")
    textured = render("blender-textured.png")
    diff = float(np.abs(textured - plain).mean())
    check(diff > 0.02, "the textured render differs from the untextured one (mean |difference| %.3f)" % diff)
    return obj, field


def test_gltf_import(obj):
    import cpc

    mesh = cpc.Mesh.load(mesh_path)
    field = cpc.synthesize(mesh, sigma=0.55, seed=4)
    atlas = cpc.Atlas(mesh, resolution=RES)
    path = os.path.join(out_dir, "spot.glb")
    field.write_gltf(path, atlas, cpc.bake(field, atlas), colormap="earth")
    obj.hide_render = True
    # Debian bookworm's Blender 3.4 glTF importer still says np.bool, which its numpy (1.24) no
    # longer has: the alias it meant, for the importer's sake.
    if not hasattr(np, "bool"):
        np.bool = bool
    bpy.ops.import_scene.gltf(filepath=path)
    imported = bpy.context.selected_objects[0]
    check(len(imported.data.polygons) == mesh.info["triangle_count"], "Blender imports every triangle of the glb")
    tree = imported.active_material.node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    links = bsdf.inputs["Base Color"].links
    check(len(links) == 1 and links[0].from_node.type == "TEX_IMAGE"
          and tuple(links[0].from_node.image.size) == (RES, RES),
          "Blender's glTF importer connects the embedded image to Base Color")
    render("gltf-blender.png")


clear()
install()
obj, _ = test_operators()
test_gltf_import(obj)
print("ALL BLENDER CHECKS PASSED")
