# SPDX-License-Identifier: LGPL-3.0-or-later
"""The native module on its own, in a plain Python 3.11 (no Blender): core
errors arrive as _rendergirl.Error with the core's message, bad buffers are
refused by name, the GIL is free while rendering, cancel() from another
thread stops a render, and images come back in the documented layout.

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
    ok, text = raises(lambda: s.render(cam, st), "no device is open")
    check(ok, "rendering after shutdown raises (%s)" % text)
    print("PASS module")


if __name__ == "__main__":
    main()
