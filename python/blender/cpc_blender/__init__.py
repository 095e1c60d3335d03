"""libcpc in Blender: compound Poisson cascade textures on the active mesh.

Properties editor > Object > CPC texture: the model's parameters and the presets, an operator
that synthesises into a colour attribute and the float attributes cpc_q and cpc_lnq, and one
that bakes into image textures (the mesh's UV map or one the library generates) wired into the
active material: colour to Base Color, Q (non-colour) to Roughness through a Map Range."""

import os
import sys

bl_info = {
    "name": "CPC texture",
    "author": "libcpc",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Object > CPC texture",
    "description": "Compound Poisson cascade multifractal textures (libcpc)",
    "category": "Material",
}

# The cpc package travels inside the add-on (vendor/, made by make_addon.py) unless Blender's
# Python already has it.
_VENDOR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "vendor")
if os.path.isdir(_VENDOR) and _VENDOR not in sys.path:
    sys.path.insert(0, _VENDOR)

import bpy  # noqa: E402

from . import bridge  # noqa: E402


def _preset_items(self, context):
    return [("NONE", "None", "The parameters below")] + [
        (name, name.capitalize(), "cpc-bake's %s preset" % name) for name in bridge.preset_names()]


def _apply_preset(self, context):
    if self.preset != "NONE":
        bridge.apply_preset(self, self.preset)


class CpcSettings(bpy.types.PropertyGroup):
    preset: bpy.props.EnumProperty(name="Preset", items=_preset_items, update=_apply_preset)
    law: bpy.props.EnumProperty(name="Law", default="lognormal", items=[
        (k, k.capitalize(), "") for k in ("lognormal", "logpoisson", "gamma", "uniform", "twopoint")])
    sigma: bpy.props.FloatProperty(name="Sigma", default=0.4, min=1e-6, description="Log-normal sigma")
    lp_lambda: bpy.props.FloatProperty(name="Lambda", default=1.0, min=1e-6)
    lp_beta: bpy.props.FloatProperty(name="Beta", default=0.7, min=1e-6, max=0.999999)
    gamma_k: bpy.props.FloatProperty(name="Gamma k", default=4.0, min=1e-6)
    uniform_a: bpy.props.FloatProperty(name="Uniform a", default=0.5, min=1e-6, max=0.999999)
    tp_w1: bpy.props.FloatProperty(name="w1", default=0.5, min=1e-6, max=0.999999)
    tp_w2: bpy.props.FloatProperty(name="w2", default=1.5, min=1.000001)
    c: bpy.props.FloatProperty(name="Intensity c", default=1.0, min=1e-6)
    l: bpy.props.FloatProperty(name="Smallest scale l", default=2.0, min=1e-6, description="In mean edge lengths")
    L: bpy.props.FloatProperty(name="Largest scale L", default=0.25, min=1e-6,
                               description="In bounding-box diagonals")
    pattern: bpy.props.EnumProperty(name="Pattern", default="disk", items=[
        (k, k.capitalize(), "") for k in ("disk", "cone", "smooth", "gaussian")])
    metric: bpy.props.EnumProperty(name="Metric", default="fmm", items=[
        ("fmm", "Geodesic", ""), ("graph", "Graph", ""), ("euclidean", "Euclidean", "")])
    anisotropy: bpy.props.FloatProperty(name="Anisotropy", default=1.0, min=1.0)
    seed: bpy.props.IntProperty(name="Seed", default=1, min=0)
    colormap: bpy.props.StringProperty(name="Colour map", default="flame",
                                       description="flame, sea, earth, ice, grey or #rrggbb,#rrggbb,...")
    uv_source: bpy.props.EnumProperty(name="UVs", default="MESH", items=[
        ("MESH", "Mesh UV map", "The active UV map"),
        ("GENERATE", "Generate", "Charts made by libcpc, stored as the UV map cpc_uv")])
    resolution: bpy.props.IntProperty(name="Resolution", default=1024, min=16, max=16384)
    bake_mode: bpy.props.EnumProperty(name="Bake", default="vertex", items=[
        ("vertex", "Vertex", "Interpolate the vertex texture"),
        ("texel", "Texel", "Evaluate each texel's own surface point")])


class _MeshOperator:
    """Runs `work` on the active mesh; the library's message is shown on failure."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        try:
            message = self.work(context.active_object, context.scene.cpc)
        except Exception as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, message)
        return {"FINISHED"}


class CPC_OT_synthesize(_MeshOperator, bpy.types.Operator):
    """Synthesise a CPC texture on the active mesh into attributes cpc_color, cpc_q, cpc_lnq"""

    bl_idname = "cpc.synthesize"
    bl_label = "Synthesise"

    def work(self, obj, settings):
        return "CPC: %d vertices, ln Q %.3f..%.3f" % bridge.synthesize_attributes(obj, settings)


class CPC_OT_bake(_MeshOperator, bpy.types.Operator):
    """Bake a CPC texture into images and wire them into the active material"""

    bl_idname = "cpc.bake"
    bl_label = "Bake to image"

    def work(self, obj, settings):
        colour, q = bridge.bake_material(obj, settings)
        return "CPC: baked %s and %s" % (colour.name, q.name)


class CPC_PT_panel(bpy.types.Panel):
    bl_label = "CPC texture"
    bl_idname = "CPC_PT_panel"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    def draw(self, context):
        s = context.scene.cpc
        layout = self.layout
        layout.prop(s, "preset")
        col = layout.column(align=True)
        col.prop(s, "law")
        law_fields = {"lognormal": ["sigma"], "logpoisson": ["lp_lambda", "lp_beta"], "gamma": ["gamma_k"],
                      "uniform": ["uniform_a"], "twopoint": ["tp_w1", "tp_w2"]}
        for name in law_fields[s.law]:
            col.prop(s, name)
        for name in ("c", "l", "L", "pattern", "metric", "anisotropy", "seed", "colormap"):
            col.prop(s, name)
        layout.operator("cpc.synthesize", icon="SHADERFX")
        box = layout.box()
        for name in ("uv_source", "resolution", "bake_mode"):
            box.prop(s, name)
        box.operator("cpc.bake", icon="TEXTURE")


_CLASSES = (CpcSettings, CPC_OT_synthesize, CPC_OT_bake, CPC_PT_panel)


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.cpc = bpy.props.PointerProperty(type=CpcSettings)


def unregister():
    del bpy.types.Scene.cpc
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
