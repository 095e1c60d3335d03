"""Between Blender's data and the cpc package: mesh arrays out of Blender, attributes, images
and material nodes back in."""

import json

import bpy
import numpy as np

import cpc

# Panel fields passed to cpc.synthesize as they are.
_DIRECT = ("law", "sigma", "lp_lambda", "lp_beta", "gamma_k", "uniform_a", "tp_w1", "tp_w2", "c", "pattern",
           "metric", "anisotropy", "seed")
# Preset keys the panel does not show (maps, orientation axis, ...), kept and passed through.
EXTRA_KEY = "cpc_preset_extra"


def preset_names():
    return cpc.preset_names()


def apply_preset(settings, name):
    params, output = cpc.load_preset(name)
    extra = {}
    for key, value in params.items():
        if key in _DIRECT:
            setattr(settings, key, value)
        elif key == "l" and params.get("l_unit") == "mean_edge":
            settings.l = value
        elif key == "L" and params.get("L_unit") == "bbox_diagonal":
            settings.L = value
        elif key not in ("l_unit", "L_unit"):
            extra[key] = value
    if "colormap" in output:
        settings.colormap = output["colormap"]
    if "bake" in output:
        settings.bake_mode = output["bake"]
    settings[EXTRA_KEY] = json.dumps(extra)


def params_of(settings):
    params = {name: getattr(settings, name) for name in _DIRECT}
    params.update(l=settings.l, l_unit="mean_edge", L=settings.L, L_unit="bbox_diagonal")
    params.update(json.loads(settings.get(EXTRA_KEY, "{}")))
    return params


def mesh_arrays(obj):
    """(vertices float32 (n, 3), triangles (m, 3), loops (m, 3) of each corner) in the object's
    local coordinates and Blender's vertex order."""
    me = obj.data
    me.calc_loop_triangles()
    vertices = np.empty(3 * len(me.vertices), dtype=np.float32)
    me.vertices.foreach_get("co", vertices)
    triangles = np.empty(3 * len(me.loop_triangles), dtype=np.int32)
    me.loop_triangles.foreach_get("vertices", triangles)
    loops = np.empty(3 * len(me.loop_triangles), dtype=np.int32)
    me.loop_triangles.foreach_get("loops", loops)
    return vertices.reshape(-1, 3), triangles.view(np.uint32).reshape(-1, 3), loops.reshape(-1, 3)


def cpc_mesh(obj, with_uvs):
    vertices, triangles, loops = mesh_arrays(obj)
    uvs = None
    layer = obj.data.uv_layers.active
    if with_uvs:
        if layer is None:
            raise ValueError("the mesh has no UV map: add one, or choose UVs: Generate")
        loop_uv = np.empty(2 * len(obj.data.loops), dtype=np.float32)
        layer.data.foreach_get("uv", loop_uv)
        uvs = loop_uv.reshape(-1, 2)[loops]  # (m, 3, 2): corner uvs, seams kept
    return cpc.Mesh.from_arrays(vertices, triangles, uvs=uvs), loops


def _replace_attribute(me, name, data_type):
    old = me.attributes.get(name)
    if old is not None:
        me.attributes.remove(old)
    return me.attributes.new(name, data_type, "POINT")


def srgb_to_linear(srgb8):
    x = srgb8.astype(np.float32) / 255.0
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def synthesize_attributes(obj, settings):
    """cpc_q, cpc_lnq (float, per vertex) and cpc_color (the colour map, per vertex)."""
    mesh, _ = cpc_mesh(obj, with_uvs=False)
    field = cpc.synthesize(mesh, **params_of(settings))
    me = obj.data
    for name, values in (("cpc_q", field.q), ("cpc_lnq", field.lnq)):
        _replace_attribute(me, name, "FLOAT").data.foreach_set("value", values.astype(np.float32))
    rgba = np.ones((len(field.lnq), 4), dtype=np.float32)
    rgba[:, :3] = srgb_to_linear(field.colors(colormap=settings.colormap or None))
    colour = _replace_attribute(me, "cpc_color", "FLOAT_COLOR")
    colour.data.foreach_set("color", rgba.ravel())
    me.color_attributes.active_color = colour
    me.update()
    return len(field.lnq), float(field.lnq.min()), float(field.lnq.max())


def _image(name, rows_top_first, float_buffer):
    """A Blender image (rows bottom first) of (h, w, 4) float pixels given top first."""
    h, w = rows_top_first.shape[:2]
    old = bpy.data.images.get(name)
    if old is not None:
        bpy.data.images.remove(old)
    image = bpy.data.images.new(name, width=w, height=h, alpha=False, float_buffer=float_buffer)
    image.pixels.foreach_set(np.ascontiguousarray(rows_top_first[::-1], dtype=np.float32).ravel())
    try:
        image.pack()  # kept in the .blend
    except RuntimeError:
        pass
    return image


def _node(tree, name, kind, location):
    node = tree.nodes.get(name)
    if node is None or node.bl_idname != kind:
        if node is not None:
            tree.nodes.remove(node)
        node = tree.nodes.new(kind)
        node.name = name
    node.label = name
    node.location = location
    return node


def wire_material(obj, colour, q, uv_map, q_low, q_high):
    """The active material (made if none): colour to Base Color, Q (non-colour) to Roughness."""
    mat = obj.active_material
    if mat is None:
        mat = bpy.data.materials.new("cpc")
        obj.data.materials.append(mat)
        obj.active_material_index = len(obj.data.materials) - 1
    mat.use_nodes = True
    tree = mat.node_tree
    bsdf = next((n for n in tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is None:
        bsdf = tree.nodes.new("ShaderNodeBsdfPrincipled")
        out = next((n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"), None) or tree.nodes.new(
            "ShaderNodeOutputMaterial")
        tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    x, y = bsdf.location
    uv = _node(tree, "cpc_uv", "ShaderNodeUVMap", (x - 900, y))
    uv.uv_map = uv_map
    tex = _node(tree, "cpc_color", "ShaderNodeTexImage", (x - 600, y + 100))
    tex.image = colour
    qtex = _node(tree, "cpc_q", "ShaderNodeTexImage", (x - 600, y - 250))
    qtex.image = q
    ranged = _node(tree, "cpc_q_roughness", "ShaderNodeMapRange", (x - 300, y - 250))
    ranged.inputs["From Min"].default_value = q_low
    ranged.inputs["From Max"].default_value = q_high
    ranged.inputs["To Min"].default_value = 0.3
    ranged.inputs["To Max"].default_value = 0.9
    for a, b in ((uv.outputs["UV"], tex.inputs["Vector"]), (uv.outputs["UV"], qtex.inputs["Vector"]),
                 (tex.outputs["Color"], bsdf.inputs["Base Color"]), (qtex.outputs["Color"], ranged.inputs["Value"]),
                 (ranged.outputs["Result"], bsdf.inputs["Roughness"])):
        tree.links.new(a, b)
    return mat


def bake_material(obj, settings):
    """Bakes into images cpc_color_<object> (sRGB) and cpc_q_<object> (Q, non-colour) on the
    mesh's UV map or a generated one (UV map cpc_uv), and wires them into the material."""
    me = obj.data
    generate = settings.uv_source == "GENERATE"
    mesh, loops = cpc_mesh(obj, with_uvs=not generate)
    field = cpc.synthesize(mesh, **params_of(settings))
    atlas = cpc.Atlas(mesh, uv_source="generate" if generate else "mesh", resolution=settings.resolution)
    if generate:
        layer = me.uv_layers.get("cpc_uv") or me.uv_layers.new(name="cpc_uv")
        loop_uv = np.zeros((len(me.loops), 2), dtype=np.float32)
        loop_uv[loops.ravel()] = atlas.uvs.reshape(-1, 2)
        layer.data.foreach_set("uv", loop_uv.ravel())
        me.uv_layers.active = layer
    uv_map = me.uv_layers.active.name
    image = cpc.bake(field, atlas, mode=settings.bake_mode)
    h, w = image.shape
    rgba = np.ones((h, w, 4), dtype=np.float32)
    rgba[..., :3] = image.colors(colormap=settings.colormap or None) / 255.0
    colour = _image("cpc_color_" + obj.name, rgba, float_buffer=False)
    qpix = np.ones((h, w, 4), dtype=np.float32)
    qpix[..., :3] = image.q[..., None]
    q = _image("cpc_q_" + obj.name, qpix, float_buffer=True)
    q.colorspace_settings.name = "Non-Color"
    covered = image.q[image.coverage == 2]
    wire_material(obj, colour, q, uv_map, float(np.percentile(covered, 1)), float(np.percentile(covered, 99)))
    return colour, q
