# SPDX-License-Identifier: LGPL-3.0-or-later
"""The native module on its own, in a plain Python 3.11 (no Blender): core
errors arrive as _rendergirl.Error with the core's message, bad buffers are
refused by name, the GIL is free while rendering, cancel() from another
thread stops a render, images come back in the documented layout, and the
session's counters show what a re-render rebuilt and uploaded.

usage: python3.11 module_test.py ADDON_PACKAGE_DIR
"""
import sys
import threading
import time

import numpy as np

sys.path.insert(0, sys.argv[1])
import _rendergirl as rg  # noqa: E402


def check(cond, message):
    if not cond:
        raise AssertionError(message)
    print("  ok: %s" % message)


def raises(fn, *needles):
    try:
        fn()
    except rg.Error as e:
        text = str(e)
        return all(n in text for n in needles), text
    return False, "no exception"


def quad_scene(s):
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    m = s.add_mesh("quad", pos, tris)
    s.add_instance(m, np.eye(4, dtype=np.float32), "quad")
    shifted = np.eye(4, dtype=np.float32)
    shifted[0, 3] = 3.0
    s.add_instance(m, shifted, "quad2")


def delta(after, before):
    return {k: after[k] - before[k] for k in after}


def counters_test():
    """rg::Session's caches through the module: an unchanged re-render builds and
    uploads nothing, a moved instance rebuilds the top level only, a material
    edit uploads the material table only, a camera change no geometry."""
    s = rg.Session()
    s.open("cpu")
    red = rg.Material()
    red.name, red.kd = "red", [0.8, 0.1, 0.1]
    mi = s.add_material(red)
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    mesh = s.add_mesh("quad", pos, tris, np.array([mi, mi], np.int32))
    s.add_instance(mesh, np.eye(4, dtype=np.float32), "left")
    right = np.eye(4, dtype=np.float32)
    right[0, 3] = 3.0
    s.add_instance(mesh, right, "right")
    c0 = s.counters
    check(set(c0) == {"renders", "bottom_builds", "top_builds", "uploaded_geometry_bytes", "uploaded_top_bytes",
                      "uploaded_material_bytes", "uploaded_light_bytes", "uploaded_bytes", "meshes_exported"},
          "counters has the documented keys")
    check(c0["renders"] == 0 and c0["meshes_exported"] == 1 and c0["uploaded_bytes"] == 0,
          "before any render: one mesh exported, nothing rendered or uploaded (%s)" % c0)
    check(rg.MAX_DIMENSION == 32768 and rg.MAX_SPP == 65536 and rg.MAX_DEPTH == 8,
          "the core's limits are module attributes (%d, %d, %d)" % (rg.MAX_DIMENSION, rg.MAX_SPP, rg.MAX_DEPTH))

    cam = rg.Camera()
    cam.position, cam.target = [0, 0, 4], [0, 0, 0]
    st = rg.RenderSettings()
    st.width, st.height, st.spp = 64, 48, 1
    st.object = True
    r1 = s.render(cam, st)
    c1 = s.counters
    d = delta(c1, c0)
    check(d["renders"] == 1 and d["bottom_builds"] == 1 and d["top_builds"] == 1 and
          d["uploaded_geometry_bytes"] > 0 and d["uploaded_top_bytes"] > 0 and d["uploaded_material_bytes"] > 0,
          "the first render builds one bottom level and the top level and uploads everything (%s)" % d)
    check(d["uploaded_bytes"] == d["uploaded_geometry_bytes"] + d["uploaded_top_bytes"] +
          d["uploaded_material_bytes"] + d["uploaded_light_bytes"], "uploaded_bytes is the sum of its groups")

    r2 = s.render(cam, st)
    d = delta(s.counters, c1)
    check(d["renders"] == 1 and d["meshes_exported"] == 0 and d["bottom_builds"] == 0 and d["top_builds"] == 0 and
          d["uploaded_bytes"] == 0, "an unchanged re-render builds nothing and uploads nothing (%s)" % d)
    check(np.array_equal(np.asarray(r1.rgba), np.asarray(r2.rgba)), "and renders the same pixels")

    moved = np.eye(4, dtype=np.float32)
    moved[0, 3], moved[2, 3] = 1.5, 0.5  # over the left quad, nearer the camera
    c2 = s.counters
    s.set_instance_transform(1, moved)
    r3 = s.render(cam, st)
    d = delta(s.counters, c2)
    check(d["meshes_exported"] == 0 and d["bottom_builds"] == 0 and d["top_builds"] == 1 and
          d["uploaded_geometry_bytes"] == 0 and d["uploaded_top_bytes"] > 0 and d["uploaded_material_bytes"] == 0,
          "set_instance_transform rebuilds and uploads the top level only (%s)" % d)
    o2, o3 = np.asarray(r2.object), np.asarray(r3.object)
    check((o3 == 1).sum() > 2 * (o2 == 1).sum() and o3[24, 40] == 1 and o2[24, 40] == 0,
          "the moved instance covers more of the image, in front of the other (%d -> %d px)"
          % ((o2 == 1).sum(), (o3 == 1).sum()))
    ok, text = raises(lambda: s.set_instance_transform(2, moved), "unknown instance 2")
    check(ok, "moving an instance that does not exist is refused (%s)" % text)

    c3 = s.counters
    blue = rg.Material()
    blue.name, blue.kd = "blue", [0.1, 0.1, 0.8]
    s.set_material(mi, blue)
    r4 = s.render(cam, st)
    d = delta(s.counters, c3)
    check(d["uploaded_material_bytes"] > 0 and d["uploaded_geometry_bytes"] == 0 and d["uploaded_top_bytes"] == 0 and
          d["uploaded_light_bytes"] == 0 and d["bottom_builds"] == 0 and d["top_builds"] == 0 and
          d["meshes_exported"] == 0, "set_material uploads the material table only (%s)" % d)
    a, b = np.asarray(r3.rgba)[24, 32], np.asarray(r4.rgba)[24, 32]
    check(a[0] > a[2] and b[2] > b[0], "the quad turns from red to blue (%s -> %s)" % (a[:3], b[:3]))

    c4 = s.counters
    cam2 = rg.Camera()
    cam2.position, cam2.target = [0.5, 0.3, 5], [0.5, 0, 0]
    s.render(cam2, st)
    d = delta(s.counters, c4)
    check(d["uploaded_geometry_bytes"] == 0 and d["uploaded_top_bytes"] == 0 and d["uploaded_material_bytes"] == 0 and
          d["bottom_builds"] == 0 and d["top_builds"] == 0 and d["meshes_exported"] == 0,
          "a camera change uploads no geometry and builds nothing (%s)" % d)

    c5 = s.counters
    sun = rg.Light()
    sun.type, sun.direction, sun.intensity = rg.Light.Type.SUN, [0, 0, -1], 2.0
    s.set_lights([sun])
    s.render(cam2, st)
    d = delta(s.counters, c5)
    check(d["uploaded_light_bytes"] > 0 and d["uploaded_geometry_bytes"] == 0 and d["uploaded_top_bytes"] == 0,
          "set_lights uploads the light table only (%s)" % d)
    check(s.counts["lights"] == 1, "set_lights replaced the lights")
    s.clear_lights()
    check(s.counts["lights"] == 0, "clear_lights removed them")
    bad = rg.Light()
    bad.intensity = -1.0
    ok, text = raises(lambda: s.set_lights([bad]), "intensity")
    check(ok, "a negative light intensity is refused by the core (%s)" % text)
    # The console's validation, in the core: NaN and infinite values are refused too.
    for value in (float("nan"), float("inf")):
        bad.intensity = value
        ok, text = raises(lambda: s.add_light(bad), "intensity")
        check(ok, "a light intensity of %r is refused by the core (%s)" % (value, text))
    ok, text = raises(lambda: s.set_world([float("nan"), 0.1, 0.1]), "world colour")
    check(ok, "a NaN world colour is refused by the core (%s)" % text)
    ok, text = raises(lambda: s.set_world([-1.0, 0.1, 0.1]), "world colour")
    check(ok, "a negative world colour is refused by the core (%s)" % text)
    check(s.counts["lights"] == 0, "the refused lights were not added")

    c6 = s.counters
    s.replace_mesh(mesh, pos * np.float32(0.5), tris, np.array([mi, mi], np.int32))
    r7 = s.render(cam, st)
    d = delta(s.counters, c6)
    check(d["meshes_exported"] == 1 and d["bottom_builds"] == 1 and d["uploaded_geometry_bytes"] > 0,
          "replace_mesh with new positions exports and builds that mesh again (%s)" % d)
    check(s.counts["unused_vertices"] == 0 and s.counts["vertices"] == 4,
          "vertices of the same count are overwritten in place (%s)" % s.counts)
    check((np.asarray(r7.object) == 0).sum() < (np.asarray(r4.object) == 0).sum(), "the halved quad covers less")
    c7 = s.counters
    s.replace_mesh(mesh, pos * np.float32(0.5), tris, np.array([mi, mi], np.int32))
    d = delta(s.counters, c7)
    check(d["meshes_exported"] == 0, "replace_mesh with the same data writes nothing (%s)" % d)
    ok, text = raises(lambda: s.replace_mesh(mesh, pos, tris[:1]), "2 triangles", "clear()")
    check(ok, "replace_mesh with another triangle count is refused, naming the way out (%s)" % text)

    calls = []

    def reenter(f):
        calls.append(f)
        s.counters
    try:
        s.render(cam, st, progress=reenter)
        check(False, "a session call from inside the progress callback raises")
    except rg.Error as e:
        check("progress callback" in str(e) and len(calls) == 1,
              "a session call from inside the progress callback raises rg.Error (%s)" % e)
    check(s.counters["renders"] > c7["renders"], "and the session still answers afterwards")
    s.shutdown()


def main():
    check(issubclass(rg.Error, RuntimeError), "_rendergirl.Error is a RuntimeError")
    devices = rg.list_devices()
    check(any(d["type"] == "cpu" for d in devices), "list_devices() lists a CPU device")

    s = rg.Session()
    ok, text = raises(lambda: s.open("no-such-device-xyz"), "no-such-device-xyz")
    check(ok, "an unknown device spec raises the core's message naming it (%s)" % text.splitlines()[0])
    s.open("cpu")
    check(s.is_open and s.device["type"] == "cpu", "open('cpu') opens a CPU device")

    pos = np.zeros((3, 3), np.float32)
    ok, text = raises(lambda: s.add_mesh("t", pos, np.array([[0, 1, 7]], np.int32)), "vertex 7 of 3")
    check(ok, "an out-of-range vertex index is refused by value (%s)" % text)
    ok, text = raises(lambda: s.add_mesh("t", pos.astype(np.float64), np.array([[0, 1, 2]], np.int32)), "float32")
    check(ok, "float64 positions are refused by type (%s)" % text)
    ok, text = raises(lambda: s.add_mesh("t", pos, np.array([[0, 1, 2]], np.int32),
                                         corner_normals=np.zeros((2, 3), np.float32)), "corner normals")
    check(ok, "a wrong corner-normal count is refused (%s)" % text)
    ok, text = raises(lambda: s.add_instance(0, np.eye(4, dtype=np.float32)), "unknown mesh 0")
    check(ok, "an instance of a mesh that does not exist is refused by the core (%s)" % text)

    quad_scene(s)
    flat = np.eye(4, dtype=np.float32)
    flat[2, 2] = 0.0  # squashes z: no inverse for the normals
    ok, text = raises(lambda: s.add_instance(0, flat), "singular")
    check(ok, "a singular instance matrix is refused by the core (%s)" % text)
    cam = rg.Camera()
    cam.position, cam.target = [0, 0, 4], [0, 0, 0]
    st = rg.RenderSettings()
    st.width, st.height, st.spp = 64, 48, 1
    st.depth = st.object = True
    r = s.render(cam, st)
    rgba, depth, obj = np.asarray(r.rgba), np.asarray(r.depth), np.asarray(r.object)
    check(rgba.shape == (48, 64, 4) and rgba.dtype == np.float32, "rgba is (height, width, 4) float32")
    check(abs(depth[24, 32] - 4.0) < 1e-3 and obj[24, 32] == 0,
          "the pixel by the centre hits the first quad at t = 4 (%.5f, object %d)" % (depth[24, 32], obj[24, 32]))
    check(np.isinf(depth[0, 0]) and obj[0, 0] == 0xFFFFFFFF, "a corner misses (+inf, 0xFFFFFFFF)")
    check(r.complete and r.normal is None, "complete, and no normal pass when not asked for")
    ok, text = raises(lambda: setattr(st, "bvh", "octree"), "octree")
    check(ok, "an unknown BVH mode is refused by name (%s)" % text)
    check(st.spatial_splits is False, "spatial splits are off by default")
    for bvh in ("sah", "wide"):
        st.bvh, st.spatial_splits = bvh, True
        r2 = s.render(cam, st)
        check(np.array_equal(np.asarray(r2.rgba), rgba) and np.array_equal(np.asarray(r2.depth), depth),
              "the %s mode with spatial splits renders the same pixels and depths" % bvh)
    st.bvh, st.spatial_splits = "sah", False

    # The GIL is free while the core renders: another thread keeps counting.
    st.width, st.height, st.spp = 320, 240, 64
    st.depth = st.object = False
    counter = {"n": 0, "stop": False}

    def count():
        while not counter["stop"]:
            counter["n"] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    before = counter["n"]
    s.render(cam, st)
    during = counter["n"] - before
    counter["stop"] = True
    t.join()
    check(during > 20, "another Python thread ran %d times during a render" % during)

    # cancel() from another thread stops it part way.
    st.spp = 4096
    timer = threading.Timer(0.3, s.cancel)
    timer.start()
    r = s.render(cam, st)
    timer.join()
    check(not r.complete, "cancel() from another thread stops a 4096-sample render part way")
    fractions = []
    r = s.render(cam, st, progress=lambda f: fractions.append(f) or len(fractions) >= 3)
    check(not r.complete and len(fractions) == 3, "a progress callback returning True stops the render at once")

    def boom(f):
        raise ValueError("from the callback")
    try:
        s.render(cam, st, progress=boom)
        check(False, "an exception in the progress callback propagates")
    except ValueError as e:
        check("from the callback" in str(e), "an exception in the progress callback propagates and stops the render")

    s.shutdown()
    check(not s.is_open, "shutdown() closes the device")
    check(s.counts["meshes"] == 0, "shutdown() empties the scene")
    ok, text = raises(lambda: s.render(cam, st), "no device is open")
    check(ok, "rendering after shutdown raises (%s)" % text)
    counters_test()
    print("PASS module")


if __name__ == "__main__":
    main()
