# SPDX-License-Identifier: LGPL-3.0-or-later
"""RenderGirl: a Blender render engine over the RenderGirl OpenCL raytracer.

Loads as a legacy add-on (bl_info) and as a Blender 4.2+ extension
(blender_manifest.toml). When the native module cannot load, only the
preferences register, and they say why."""

bl_info = {
    "name": "RenderGirl",
    "author": "RenderGirl contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > Render Engine",
    "description": "Final-frame rendering through the RenderGirl OpenCL raytracer",
    "category": "Render",
}

import bpy

from . import native, ui

_engine_registered = False


def register():
    global _engine_registered
    ui.register_preferences()
    if native.load() is None:
        print("RenderGirl: %s" % native.error)
        return
    from . import engine
    ui.register_render()
    engine.register()
    _engine_registered = True


def unregister():
    global _engine_registered
    if _engine_registered:
        from . import engine
        engine.unregister()
        ui.unregister_render()
        _engine_registered = False
    ui.unregister_preferences()
    native.shutdown()
