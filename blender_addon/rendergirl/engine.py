# SPDX-License-Identifier: LGPL-3.0-or-later
"""The render engine: F12 and animation renders through the core."""
import time

import bpy
import numpy as np

from . import devices, export, native

# Blender's Depth pass holds this where nothing was hit.
BACKGROUND_DEPTH = 1e10

# True: clear the session and export everything on every render, as the engine
# did before exports became incremental (for timing the difference; see
# tests/blender/rerender_timing.py).
FULL_EXPORT_EVERY_RENDER = False

# What the last render's export did: full (bool), meshes_sent, moved, export_ms,
# and render_ms (session.render), for tests and timing; the session's counters
# tell what the core did.
last_export = {}


def _set_pass(render_pass, pixels, channels):
    """Writes float32 pixels (bottom row first) into a render pass with foreach_set,
    whose sequence is flat in Blender 4.x and one item per pixel in 3.x."""
    flat = np.ascontiguousarray(pixels, dtype=np.float32).reshape(-1)
    try:
        render_pass.rect.foreach_set(flat)
    except (TypeError, RuntimeError):
        render_pass.rect.foreach_set(flat.reshape(-1, channels))


def render_size(scene):
    r = scene.render
    scale = r.resolution_percentage / 100.0
    return max(1, int(r.resolution_x * scale)), max(1, int(r.resolution_y * scale))


class RenderGirlEngine(bpy.types.RenderEngine):
    bl_idname = "RENDERGIRL"
    bl_label = "RenderGirl"
    bl_use_preview = False
    bl_use_shading_nodes_custom = False

    def cancelled(self):
        """True once the user asked to stop (Esc); one place to ask, so tests can press it."""
        return self.test_break()

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", "COLOR")
        if renderlayer.use_pass_z:
            self.register_pass(scene, renderlayer, "Depth", 1, "Z", "VALUE")
        if renderlayer.use_pass_normal:
            self.register_pass(scene, renderlayer, "Normal", 3, "XYZ", "VECTOR")

    def render(self, depsgraph):
        try:
            self._render(depsgraph)
        except Exception as e:
            # An exception leaving render() only reaches the console; a report
            # reaches the user (and makes bpy.ops.render.render raise in scripts).
            self.report({"ERROR"}, "RenderGirl: %s" % e)
            print("RenderGirl: render failed: %s" % e)

    def _render(self, depsgraph):
        rg = native.load()
        if rg is None:
            raise RuntimeError(native.error)
        scene = depsgraph.scene
        props = scene.rendergirl
        width, height = render_size(scene)
        view_layer = depsgraph.view_layer

        if scene.camera is None:
            raise RuntimeError("the scene has no camera")
        cam_eval = scene.camera.evaluated_get(depsgraph)
        frame = export.CameraFrame(rg, scene, cam_eval, width, height)
        if scene.render.pixel_aspect_x != scene.render.pixel_aspect_y:
            self.report({"WARNING"}, "RenderGirl renders square pixels: the pixel aspect ratio is ignored")

        session = native.get_session()
        if devices.listed() is None:
            devices.refresh()
        session.open(devices.spec(props.device))
        self.update_stats("", "RenderGirl: exporting scene")
        # Only what changed since the last render of this session is sent
        # (export.Exporter); the record of what the session holds lives as long
        # as the session does.
        export_start = time.monotonic()
        exporter = export.Exporter(rg, session, native.export_record(), full=FULL_EXPORT_EVERY_RENDER)
        exported = exporter.export(depsgraph, self.cancelled)
        last_export.clear()
        last_export.update(full=exporter.full, meshes_sent=exporter.meshes_sent, moved=exporter.moved,
                           export_ms=(time.monotonic() - export_start) * 1000.0)
        if exported is None or self.cancelled():
            return
        for name in exporter.skipped_lights:
            self.report({"WARNING"}, "RenderGirl: light '%s' has a type the core cannot render" % name)

        settings = rg.RenderSettings()
        settings.width, settings.height = width, height
        settings.spp = props.samples
        settings.max_depth = props.max_depth
        settings.bvh = props.bvh.lower()
        settings.spatial_splits = props.spatial_splits
        want_depth = bool(view_layer.use_pass_z)
        want_normal = bool(view_layer.use_pass_normal)
        settings.depth = want_depth
        settings.normal = want_normal

        device = session.device["name"]
        counts = session.counts
        start = time.monotonic()
        last = [0.0]

        def progress(fraction):
            now = time.monotonic()
            if now - last[0] > 0.1 or fraction >= 1.0:
                last[0] = now
                self.update_progress(fraction)
                self.update_stats("", "RenderGirl on %s | %d triangles | %d%%"
                                  % (device, counts["triangles"], int(fraction * 100)))
            return self.cancelled()

        render_start = time.monotonic()
        result = session.render(frame.camera, settings, progress)
        last_export["render_ms"] = (time.monotonic() - render_start) * 1000.0
        if not result.complete and self.cancelled():
            return
        self.write_result(result, frame, width, height, want_depth, want_normal)
        self.update_stats("", "RenderGirl on %s | %.0f ms" % (device, (time.monotonic() - start) * 1000.0))

    def write_result(self, result, frame, width, height, want_depth, want_normal):
        blender_result = self.begin_result(0, 0, width, height)
        layer = blender_result.layers[0]
        # The core's row 0 is the top; Blender's is the bottom.
        rgba = np.ascontiguousarray(np.flipud(np.asarray(result.rgba)))
        _set_pass(layer.passes["Combined"], rgba, 4)
        if want_depth and result.depth is not None and "Depth" in layer.passes:
            t = np.asarray(result.depth)
            z = np.where(np.isfinite(t), t * frame.z_over_t(), BACKGROUND_DEPTH).astype(np.float32)
            _set_pass(layer.passes["Depth"], np.ascontiguousarray(np.flipud(z)), 1)
        if want_normal and result.normal is not None and "Normal" in layer.passes:
            n = np.ascontiguousarray(np.flipud(np.asarray(result.normal)))
            _set_pass(layer.passes["Normal"], n, 3)
        self.end_result(blender_result)


def compatible_panels():
    """Built-in panels meant for any engine (material, light, camera...), as Blender's
    render engine template picks them."""
    exclude = {"VIEWLAYER_PT_filter", "VIEWLAYER_PT_layer_passes"}
    return [p for p in bpy.types.Panel.__subclasses__()
            if "BLENDER_RENDER" in getattr(p, "COMPAT_ENGINES", ()) and p.__name__ not in exclude]


def register():
    bpy.utils.register_class(RenderGirlEngine)
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.add(RenderGirlEngine.bl_idname)


def unregister():
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.discard(RenderGirlEngine.bl_idname)
    bpy.utils.unregister_class(RenderGirlEngine)
    native.shutdown()
