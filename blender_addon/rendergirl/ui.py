# SPDX-License-Identifier: LGPL-3.0-or-later
"""Render properties, the render panel and the add-on preferences."""
import bpy

from . import devices, native

ADDON = __package__


def _limits():
    """(max samples, max depth) from the native module; when it does not load, the
    same numbers, which mirror core/include/rendergirl/settings.h (RenderSettings::kMaxSpp)
    and the bounce limit rg::ValidateSettings enforces (RG_MAX_DEPTH_LIMIT)."""
    rg = native.load()
    if rg is None:
        return 65536, 8
    return rg.MAX_SPP, rg.MAX_DEPTH


MAX_SPP, MAX_DEPTH = _limits()


class RenderGirlSettings(bpy.types.PropertyGroup):
    samples: bpy.props.IntProperty(name="Samples", description="Stratified samples per pixel",
                                   default=16, min=1, max=MAX_SPP, soft_max=min(1024, MAX_SPP))
    max_depth: bpy.props.IntProperty(name="Max Depth", description="Reflection and refraction bounces",
                                     default=min(4, MAX_DEPTH), min=0, max=MAX_DEPTH)
    bvh: bpy.props.EnumProperty(
        name="BVH", description="How the acceleration structure is built and walked",
        items=[("SAH", "SAH", "Binned SAH at both levels, stackless walk"),
               ("ORDERED", "Ordered", "SAH trees walked nearest child first"),
               ("WIDE", "Wide", "The ordered walk over four-child nodes, four boxes in one step (fast on CPUs)"),
               ("PAPER", "Paper (2016)", "The original method: object leaves, median split")],
        default="SAH")
    spatial_splits: bpy.props.BoolProperty(
        name="Spatial Splits",
        description="Cut triangles that straddle a split (SBVH): faster rays in scenes of large overlapping "
                    "triangles, a slower build, the same image; not used by Paper",
        default=False)
    device: bpy.props.EnumProperty(name="Device", description="OpenCL device that renders",
                                   items=devices.enum_items)


class RENDER_PT_rendergirl(bpy.types.Panel):
    bl_label = "RenderGirl"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {"RENDERGIRL"}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        if native.load() is None:
            draw_error(layout)
            return
        props = context.scene.rendergirl
        layout.prop(props, "device")
        layout.prop(props, "samples")
        layout.prop(props, "max_depth")
        layout.prop(props, "bvh")
        row = layout.row()
        row.active = props.bvh != "PAPER"
        row.prop(props, "spatial_splits")
        col = layout.column(heading="Passes")
        col.prop(context.view_layer, "use_pass_z", text="Depth")
        col.prop(context.view_layer, "use_pass_normal", text="Normal")


def draw_error(layout):
    box = layout.box()
    box.alert = True
    box.label(text="RenderGirl's native module did not load:", icon="ERROR")
    words, line = native.error.split(), ""
    for w in words:  # labels do not wrap
        if len(line) + len(w) > 60:
            box.label(text=line)
            line = ""
        line += w + " "
    if line:
        box.label(text=line)


class RENDERGIRL_OT_refresh_devices(bpy.types.Operator):
    bl_idname = "rendergirl.refresh_devices"
    bl_label = "Refresh Devices"
    bl_description = "Ask OpenCL which devices this computer has"

    def execute(self, context):
        if native.load() is None:
            self.report({"ERROR"}, native.error)
            return {"CANCELLED"}
        found = devices.refresh()
        self.report({"INFO"}, "RenderGirl: %d OpenCL device(s)" % len(found))
        return {"FINISHED"}


class RenderGirlPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    def draw(self, context):
        layout = self.layout
        if native.load() is None:
            draw_error(layout)
            return
        row = layout.row()
        row.operator(RENDERGIRL_OT_refresh_devices.bl_idname, icon="FILE_REFRESH")
        found = devices.listed()
        if found is None:
            layout.label(text="Devices are listed on request (or at the first render).")
            return
        if not found:
            layout.label(text="No OpenCL device found: install an OpenCL driver (e.g. pocl-opencl-icd).",
                         icon="ERROR")
        for d in found:
            layout.label(text="%d: %s (%s, %s, %d units, %d MiB)" % (
                d["index"], d["name"], d["platform"], d["type"], d["compute_units"],
                d["global_memory_bytes"] // (1024 * 1024)))
        layout.label(text="The render properties offer these, plus the default and any CPU.")


preference_classes = (RENDERGIRL_OT_refresh_devices, RenderGirlPreferences)
render_classes = (RenderGirlSettings, RENDER_PT_rendergirl)


def register_preferences():
    for c in preference_classes:
        bpy.utils.register_class(c)


def unregister_preferences():
    for c in reversed(preference_classes):
        bpy.utils.unregister_class(c)


def register_render():
    for c in render_classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.rendergirl = bpy.props.PointerProperty(type=RenderGirlSettings)


def unregister_render():
    del bpy.types.Scene.rendergirl
    for c in reversed(render_classes):
        bpy.utils.unregister_class(c)
