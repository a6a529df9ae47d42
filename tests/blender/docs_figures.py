# SPDX-License-Identifier: LGPL-3.0-or-later
"""Makes the figures of docs/BLENDER.md with Debian's Blender:

  blender -b --factory-startup --python tests/blender/docs_figures.py -- render OUT.png
      a scene rendered by RenderGirl through the add-on
  xvfb-run -a -s "-screen 0 1400x900x24" blender --factory-startup --window-geometry 0 0 1400 900 \
      --python tests/blender/docs_figures.py -- panel OUT.png
      a screenshot of the render properties with RenderGirl chosen
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:]
what, out = argv[0], os.path.abspath(argv[1])
harness.load_addon()


def showcase(sc):
    """The default cube beside a glass ball, a mirror ball and instanced spheres on a floor."""
    bpy.ops.mesh.primitive_plane_add(size=30, location=(0, 0, -1))
    floor = bpy.context.object
    fm = bpy.data.materials.new("Floor")
    fm.diffuse_color = (0.35, 0.32, 0.3, 1)
    fm.roughness = 0.9
    floor.data.materials.append(fm)

    def ball(name, loc, radius, **inputs):
        bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, radius=radius, location=loc)
        ob = bpy.context.object
        bpy.ops.object.shade_smooth()
        mat = bpy.data.materials.new(name)
        mat.use_nodes = True
        p = mat.node_tree.nodes["Principled BSDF"]
        for key, value in inputs.items():
            for socket in key.split("|"):
                if socket in p.inputs:
                    p.inputs[socket].default_value = value
                    break
        ob.data.materials.append(mat)
        return ob

    ball("Glass", (2.4, -1.2, -0.1), 0.9, **{"Transmission Weight|Transmission": 1.0, "Roughness": 0.0,
                                             "IOR": 1.45, "Base Color": (1, 1, 1, 1)})
    ball("Mirror", (-1.0, 2.6, 0.0), 1.0, **{"Metallic": 1.0, "Roughness": 0.05,
                                             "Base Color": (0.9, 0.8, 0.6, 1)})
    red = ball("Red", (-2.6, -1.6, -0.6), 0.4, **{"Base Color": (0.8, 0.1, 0.08, 1), "Roughness": 0.5})
    for i in range(1, 5):  # linked duplicates: one mesh in the core
        dup = red.copy()
        dup.location = (-2.6 + 0.9 * i, -2.4 - 0.3 * i, -0.6)
        sc.collection.objects.link(dup)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 1.5
    sun.rotation_euler = (math.radians(40), math.radians(20), math.radians(30))
    sc.collection.objects.link(sun)
    sc.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.06, 0.08, 0.12, 1)
    sc.camera.data.lens = 32


sc = harness.reset_scene() if what == "render" else bpy.context.scene
sc.render.engine = "RENDERGIRL"
sc.rendergirl.device = "CPU"
if what == "render":
    showcase(sc)
    sc.render.resolution_x, sc.render.resolution_y = 640, 360
    sc.rendergirl.samples = 16
    sc.rendergirl.max_depth = 6
    sc.render.image_settings.file_format = "PNG"
    sc.render.filepath = out
    bpy.ops.render.render(write_still=True)
    print("wrote %s" % out)
elif what == "panel":
    bpy.context.view_layer.use_pass_z = True

    def show_render_tab():
        win = bpy.context.window_manager.windows[0]
        for area in win.screen.areas:
            if area.type == "PROPERTIES":
                area.spaces[0].context = "RENDER"
                break
        return None

    def shoot():
        win = bpy.context.window_manager.windows[0]
        area = next(a for a in win.screen.areas if a.type == "PROPERTIES")
        with bpy.context.temp_override(window=win, area=area):
            bpy.ops.screen.screenshot_area(filepath=out)
        print("wrote %s" % out)
        bpy.ops.wm.quit_blender()
        return None

    bpy.app.timers.register(show_render_tab, first_interval=1.0)
    bpy.app.timers.register(shoot, first_interval=4.0)
