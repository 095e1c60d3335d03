# SPDX-License-Identifier: Apache-2.0
# Run inside Blender (blender -b --factory-startup --python-exit-code 1 --python
# check_outputs.py -- OBJ PLY PREVIEW RENDER): imports cpc-bake's OBJ + MTL and
# its PLY as an artist would and checks what they get.  The OBJ: uvs, unit
# normals from the file with smooth shading, a material whose base colour is an
# image texture that loads, in sRGB; a Cycles render of it whose mean colour
# lies within the preview's colours (a material showing raw Q renders near
# white).  The PLY: uvs, colours and unit normals.
import math
import sys

import bpy

obj_path, ply_path, preview_path, render_path = sys.argv[sys.argv.index("--") + 1:]


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def only_mesh():
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    if len(meshes) != 1:
        fail("expected one mesh object, got %d" % len(meshes))
    return meshes[0]


def check_normals(mesh, what):
    for v in mesh.vertices:
        if abs(v.normal.length - 1.0) > 1e-3:
            fail("%s: vertex normal of length %g" % (what, v.normal.length))


def object_pixels(image, alpha_cut):
    """Mean and per-channel range of the pixels the object covers."""
    px = list(image.pixels)
    chosen = []
    for i in range(0, len(px), 4):
        r, g, b, a = px[i:i + 4]
        if alpha_cut is not None and a < alpha_cut:
            continue
        if alpha_cut is None and r > 0.99 and g > 0.99 and b > 0.99:
            continue  # the preview's white background
        chosen.append((r, g, b))
    if not chosen:
        fail("no object pixels in " + image.filepath)
    mean = [sum(c[k] for c in chosen) / len(chosen) for k in range(3)]
    low = [min(c[k] for c in chosen) for k in range(3)]
    high = [max(c[k] for c in chosen) for k in range(3)]
    return mean, low, high, len(chosen)


# --- the OBJ and its material
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.obj_import(filepath=obj_path)
ob = only_mesh()
me = ob.data
if len(me.uv_layers) == 0:
    fail("OBJ: no uv layer")
if not me.has_custom_normals:
    fail("OBJ: the file's normals were not imported")
if not all(p.use_smooth for p in me.polygons):
    fail("OBJ: not all faces shade smooth")
check_normals(me, "OBJ")
mat = ob.active_material
if mat is None or not mat.use_nodes:
    fail("OBJ: no node material")
bsdf = next((n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
if bsdf is None:
    fail("OBJ: no Principled BSDF")
links = bsdf.inputs["Base Color"].links
if not links or links[0].from_node.type != "TEX_IMAGE":
    fail("OBJ: the base colour is not an image texture")
image = links[0].from_node.image
if image is None:
    fail("OBJ: the image texture has no image")
image.reload()
if image.size[0] == 0 or not image.has_data:
    fail("OBJ: the texture image %s does not load" % image.filepath)
if image.colorspace_settings.name != "sRGB":
    fail("OBJ: the colour texture is read as %s, not sRGB" % image.colorspace_settings.name)
print("OBJ: %d vertices, uvs, normals, texture %s %dx%d" % (len(me.vertices), image.filepath, *image.size))

# A render under an even white sky: the surface shows its base colour, no blow-out.
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 16
scene.cycles.use_denoising = False  # Debian builds Blender without OpenImageDenoise
scene.render.resolution_x = scene.render.resolution_y = 96
scene.render.film_transparent = True
scene.view_settings.view_transform = "Standard"
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGBA"
world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (1, 1, 1, 1)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
scene.world = world
radius = max(ob.dimensions) * 0.5
centre = sum((ob.matrix_world @ v.co for v in me.vertices), ob.location * 0) / len(me.vertices)
cam_data = bpy.data.cameras.new("cam")
cam_data.type = "ORTHO"
cam_data.ortho_scale = 2.2 * radius
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
# In front along the imported mesh's forward axis (-y after the importer's z-up turn).
cam.location = (centre.x, centre.y - 4 * radius, centre.z)
cam.rotation_euler = (math.pi / 2, 0, 0)
scene.camera = cam
scene.render.filepath = render_path
bpy.ops.render.render(write_still=True)
render = bpy.data.images.load(render_path)
preview = bpy.data.images.load(preview_path)
r_mean, _, _, r_count = object_pixels(render, 0.5)
p_mean, p_low, p_high, _ = object_pixels(preview, None)
print("render mean colour %s over %d pixels; preview mean %s, range %s .. %s" %
      (["%.3f" % x for x in r_mean], r_count, ["%.3f" % x for x in p_mean], ["%.3f" % x for x in p_low],
       ["%.3f" % x for x in p_high]))
for k in range(3):
    if not (p_low[k] <= r_mean[k] <= p_high[k]):
        fail("render's mean colour %s is outside the preview's range %s .. %s" % (r_mean, p_low, p_high))
if min(r_mean) > 0.9:
    fail("the render is blown out white: mean %s" % r_mean)

# --- the PLY
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_mesh.ply(filepath=ply_path)
ob = only_mesh()
me = ob.data
if len(me.uv_layers) == 0:
    fail("PLY: no uv layer from s, t")
if len(me.color_attributes) == 0 and len(me.vertex_colors) == 0:
    fail("PLY: no vertex colours")
check_normals(me, "PLY")
print("PLY: %d vertices, uvs, colours, normals" % len(me.vertices))
print("OK")
