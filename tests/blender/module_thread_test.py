# SPDX-License-Identifier: LGPL-3.0-or-later
"""The native module's thread contract (docs/BLENDER.md, the Session
docstring), one case per pair of calls a tester found crashing, racing or
ignored: shutdown()/open() during a render, shutdown()/open()/clear()/
add_mesh()/cancel() during its BVH build, shutdown()/render() (and every
other call) from its progress callback, and two threads rendering one session.

Each case runs in a subprocess of its own, so a SIGSEGV or SIGABRT shows as
that case failing by name instead of killing the runner. The scene is a
500k-triangle grid, so the BVH build and the render each take a noticeable
time; the references (single-threaded renders of the same scenes, and how long
the build and the render take) are made once, in a subprocess too, and every
frame a case gets is compared with them array for array.

usage: python3.11 module_thread_test.py ADDON_PACKAGE_DIR [CASE...]
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback

import numpy as np

GRID = 500           # 2 * GRID^2 triangles
WIDTH, HEIGHT, SPP = 160, 120, 16
CASE_TIMEOUT_S = 60


class CaseFailure(AssertionError):
    pass


def check(cond, message):
    if not cond:
        raise CaseFailure(message)
    print("  ok: %s" % message, flush=True)


# ---------------------------------------------------------------- scenes

def load(addon):
    sys.path.insert(0, addon)
    import _rendergirl
    return _rendergirl


def grid(n):
    xs = np.linspace(-1, 1, n + 1, dtype=np.float32)
    x, y = np.meshgrid(xs, xs)
    z = 0.05 * np.sin(x * 20) * np.cos(y * 17)
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], 1).astype(np.float32)
    i = np.arange(n)
    a = (i[None, :] + i[:, None] * (n + 1)).ravel()
    b, c, d = a + 1, a + n + 1, a + n + 2
    tris = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]).astype(np.int32)
    return pos, tris


def add_lights(rg, s):
    sun = rg.Light()
    sun.type, sun.direction, sun.intensity = rg.Light.Type.SUN, [0.3, 0.4, -1.0], 2.0
    s.set_lights([sun])
    s.set_world([0.05, 0.05, 0.08])


def add_grid(rg, s):
    pos, tris = grid(GRID)
    m = s.add_mesh("grid", pos, tris)
    s.add_instance(m, np.eye(4, dtype=np.float32), "grid")
    add_lights(rg, s)


def add_quad(rg, s):
    """A small red quad above the grid, in view of camera A."""
    red = rg.Material()
    red.name, red.kd = "red", [0.8, 0.1, 0.1]
    mi = s.add_material(red)
    pos = np.array([[-0.3, -0.3, 0.3], [0.3, -0.3, 0.3], [0.3, 0.3, 0.3], [-0.3, 0.3, 0.3]], np.float32)
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    m = s.add_mesh("quad", pos, tris, np.array([mi, mi], np.int32))
    s.add_instance(m, np.eye(4, dtype=np.float32), "quad")
    add_lights(rg, s)


def camera(rg, which="A"):
    cam = rg.Camera()
    if which == "A":
        cam.position, cam.target = [0, -1.5, 2], [0, 0, 0]
    else:
        cam.position, cam.target = [0.6, -0.8, 1.6], [0.2, 0.1, 0]
    return cam


def settings(rg, full=True):
    st = rg.RenderSettings()
    if full:
        st.width, st.height, st.spp = WIDTH, HEIGHT, SPP
    else:  # builds the BVH, renders next to nothing
        st.width, st.height, st.spp = 16, 12, 1
    return st


# ---------------------------------------------------------------- helpers for the cases

class Background:
    """One render on a thread of its own, recording its result or error, its
    progress calls and when it ended."""

    def __init__(self, s, cam, st, on_progress=None):
        self.s, self.cam, self.st, self.on_progress = s, cam, st, on_progress
        self.calls = 0
        self.times = []  # of the progress calls
        self.result = self.error = None
        self.started = self.ended = None
        self.thread = threading.Thread(target=self.run)

    def progress(self, fraction):
        self.calls += 1
        self.times.append(time.monotonic())
        if self.on_progress:
            return self.on_progress(self, fraction)
        return False

    def run(self):
        self.started = time.monotonic()
        try:
            self.result = self.s.render(self.cam, self.st, self.progress)
        except Exception as e:  # noqa: BLE001 - recorded, the case asserts on it
            self.error = e
        self.ended = time.monotonic()

    def start(self):
        self.thread.start()
        return self

    def join(self, timeout=30):
        self.thread.join(timeout)
        if self.thread.is_alive():
            raise CaseFailure("the background render did not return within %d s" % timeout)

    def wait_rendering(self, calls=3, timeout=20):
        """Until the render is past its BVH build and has made `calls` launches."""
        end = time.monotonic() + timeout
        while self.calls < calls:
            if not self.thread.is_alive():
                raise CaseFailure("setup: the render ended before it was interrupted (%s)" % (self.error or self.result))
            if time.monotonic() > end:
                raise CaseFailure("setup: the render made no progress in %d s" % timeout)
            time.sleep(0.002)

    def in_build(self, delay=0.15):
        """Waits `delay` into the render (its BVH build) and checks it is still building."""
        time.sleep(delay)
        if not self.thread.is_alive() or self.calls > 0:
            raise CaseFailure("setup: the call would not land during the BVH build (%d progress calls after %.2f s)"
                              % (self.calls, delay))


def timed(fn):
    t = time.monotonic()
    out = fn()
    return out, time.monotonic() - t


def same(frame, ref, what):
    a = np.asarray(frame.rgba)
    check(a.shape == ref.shape and np.array_equal(a, ref),
          "%s equals the single-threaded render (max difference %s)"
          % (what, np.abs(a - ref).max() if a.shape == ref.shape else "shape %s" % (a.shape,)))


def stopped(bg, rg, what):
    """The render `bg` was cancelled: it returned complete == False (the contract:
    the calls that cancel a render wait for it to stop, so it never sees its
    device or scene go)."""
    check(bg.error is None and bg.result is not None and not bg.result.complete,
          "%s: the render returned complete == False (%d progress calls; error: %s)" % (what, bg.calls, bg.error))


def other_spec(rg, s):
    """A spec that names the open CPU device differently, so open() reopens it."""
    return str(s.device["index"])


# ---------------------------------------------------------------- the cases

def fresh(rg, refs, build=True):
    s = rg.Session()
    s.open("cpu")
    add_grid(rg, s)
    if build:
        s.render(camera(rg), settings(rg, False))
    return s


def usable(rg, refs, s, what="afterwards"):
    """The session renders scene A correctly (setting it up again if it was emptied)."""
    if not s.is_open:
        s.open("cpu")
    if s.counts["meshes"] == 0:
        add_grid(rg, s)
    r = s.render(camera(rg), settings(rg))
    check(r.complete, "%s the session renders again, complete" % what)
    same(r, refs["A"], "%s, the frame" % what)


def case_shutdown_during_render(rg, refs):
    s = fresh(rg, refs)
    bg = Background(s, camera(rg), settings(rg)).start()
    bg.wait_rendering()
    _, dt = timed(s.shutdown)
    bg.join()
    check(dt < 0.5 * refs["render_s"], "shutdown() during the render returned in %.3f s (the render takes %.3f s)"
          % (dt, refs["render_s"]))
    stopped(bg, rg, "shutdown() during the render")
    check(bg.calls < 0.5 * refs["launches"], "the render stopped early (%d of %d launches)"
          % (bg.calls, refs["launches"]))
    check(not s.is_open and s.counts["meshes"] == 0, "shutdown() closed the device and emptied the scene")
    usable(rg, refs, s, "after open()")


def case_open_other_during_render(rg, refs):
    s = fresh(rg, refs)
    spec = other_spec(rg, s)
    bg = Background(s, camera(rg), settings(rg)).start()
    bg.wait_rendering()
    _, dt = timed(lambda: s.open(spec))
    bg.join()
    check(dt < 0.5 * refs["render_s"], "open(%r) of the open device by another spec during the render returned in "
          "%.3f s (the render takes %.3f s)" % (spec, dt, refs["render_s"]))
    stopped(bg, rg, "open() of another spec during the render")
    check(bg.calls < 0.5 * refs["launches"], "the render stopped early (%d of %d launches)"
          % (bg.calls, refs["launches"]))
    check(s.is_open and s.counts["meshes"] == 1, "the device is open again and the scene kept")
    usable(rg, refs, s, "on the reopened device")


def case_open_same_during_render(rg, refs):
    s = fresh(rg, refs)
    bg = Background(s, camera(rg), settings(rg)).start()
    bg.wait_rendering()
    _, dt = timed(lambda: s.open("cpu"))
    calls_then = bg.calls
    bg.join()
    check(dt < 0.2 * refs["render_s"] and bg.calls > calls_then,
          "open() of the device already open returned at once (%.3f s) while the render went on" % dt)
    check(bg.error is None and bg.result.complete, "the render was not disturbed (complete)")
    same(bg.result, refs["A"], "the render's frame")


def during_build(rg, refs, call, name):
    """Starts the first render of the grid (its BVH build) and runs `call` during the build."""
    s = fresh(rg, refs, build=False)
    bg = Background(s, camera(rg), settings(rg)).start()
    bg.in_build()
    _, dt = timed(lambda: call(s))
    calls_at_return = bg.calls
    bg.join()
    print("  %s during the BVH build took %.3f s; the render %.3f s with %d progress calls (the build takes %.3f s, "
          "the render %.3f s)" % (name, dt, bg.ended - bg.started, bg.calls, refs["build_s"], refs["render_s"]))
    return s, bg, dt, calls_at_return


def prompt_after_build(refs, bg, dt, name):
    """The call cancelled the render at the end of its build and returned then,
    not after the whole render (the build's time is the render's own, so the
    check holds however loaded the machine is)."""
    check(bg.calls == 0, "%s: the render stopped after its BVH build, before any launch" % name)
    build = bg.ended - bg.started
    check(dt < build + 0.25 * refs["render_s"],
          "%s returned in %.3f s, with the build (%.3f s), not after the render (%.3f s more)"
          % (name, dt, build, refs["render_s"]))


def case_shutdown_during_build(rg, refs):
    s, bg, dt, _ = during_build(rg, refs, lambda s: s.shutdown(), "shutdown()")
    stopped(bg, rg, "shutdown() during the BVH build")
    prompt_after_build(refs, bg, dt, "shutdown()")
    check(not s.is_open and s.counts["meshes"] == 0, "shutdown() closed the device and emptied the scene")
    usable(rg, refs, s, "after open()")


def case_open_other_during_build(rg, refs):
    # device takes the session's lock (it would wait for the render), so the
    # other spec is found before the render starts.
    s0 = rg.Session()
    s0.open("cpu")
    other = other_spec(rg, s0)
    s0.shutdown()
    s, bg, dt, _ = during_build(rg, refs, lambda s: s.open(other), "open(%r)" % other)
    stopped(bg, rg, "open() of another spec during the BVH build")
    prompt_after_build(refs, bg, dt, "open()")
    check(s.is_open and s.counts["meshes"] == 1, "the device is open again and the scene kept")
    usable(rg, refs, s, "on the reopened device")


def case_cancel_during_build(rg, refs):
    s, bg, dt, _ = during_build(rg, refs, lambda s: s.cancel(), "cancel()")
    check(dt < 0.05, "cancel() returned at once (%.4f s)" % dt)
    check(bg.error is None and not bg.result.complete, "render() returned complete == False")
    check(bg.calls == 0 and not np.asarray(bg.result.rgba).any(),
          "the render stopped after its BVH build: no launch, an empty frame")
    # Nothing rendered, so render() took its BVH build's time, not the render's.
    s.cancel()  # nothing in flight: must not stop the next render
    usable(rg, refs, s, "after a cancel() with no render in flight,")


def case_clear_during_build(rg, refs):
    s, bg, dt, _ = during_build(rg, refs, lambda s: s.clear(), "clear()")
    stopped(bg, rg, "clear() during the BVH build")
    prompt_after_build(refs, bg, dt, "clear()")
    check(s.counts["meshes"] == 0 and s.counts["triangles"] == 0, "clear() then emptied the scene")
    add_quad(rg, s)
    r = s.render(camera(rg), settings(rg))
    check(r.complete, "the next render is complete")
    same(r, refs["Q"], "the next render (the new scene: the quad alone)")


def case_add_mesh_during_build(rg, refs):
    s, bg, dt, calls_at_return = during_build(rg, refs, lambda s: add_quad(rg, s), "add_mesh()")
    check(bg.error is None and bg.result.complete, "the render that was building finished (complete)")
    check(calls_at_return == bg.calls and bg.calls > 0,
          "add_mesh() waited for the whole render (it returned after the render's last launch, %d)" % bg.calls)
    same(bg.result, refs["A"], "that render (the old scene, without the quad)")
    check(s.counts["meshes"] == 2, "add_mesh() applied after it")
    r = s.render(camera(rg), settings(rg))
    check(r.complete, "the next render is complete")
    same(r, refs["AQ"], "the next render (the new scene, with the quad)")


def from_callback(rg, refs, call, catch):
    """A render whose progress callback makes `call` at its third launch."""
    s = fresh(rg, refs)
    seen = {}

    def on_progress(bg, fraction):
        if bg.calls == 3:
            if catch:
                try:
                    call(s)
                    seen["error"] = None
                except Exception as e:  # noqa: BLE001
                    seen["error"] = e
            else:
                call(s)
        return False

    bg = Background(s, camera(rg), settings(rg), on_progress).start()
    bg.join()
    return s, bg, seen


def refused(rg, e, name):
    check(isinstance(e, rg.Error) and "progress callback" in str(e) and name in str(e),
          "%s from the progress callback raises rendergirl.Error (%s)" % (name, e))


def case_shutdown_from_callback(rg, refs):
    s, bg, _ = from_callback(rg, refs, lambda s: s.shutdown(), False)
    refused(rg, bg.error, "shutdown")
    check(bg.result is None and bg.calls == 3, "the error left render() and stopped it at once")
    check(s.is_open and s.counts["meshes"] == 1, "the refused shutdown() did nothing: device open, scene kept")
    usable(rg, refs, s)


def case_shutdown_from_callback_caught(rg, refs):
    s, bg, seen = from_callback(rg, refs, lambda s: s.shutdown(), True)
    refused(rg, seen.get("error"), "shutdown")
    check(bg.error is None and bg.result.complete, "with the error caught, the render went on to complete")
    same(bg.result, refs["A"], "its frame (the refused call cancelled nothing)")
    usable(rg, refs, s)


def case_render_from_callback(rg, refs):
    s, bg, _ = from_callback(rg, refs, lambda s: s.render(camera(rg), settings(rg, False)), False)
    refused(rg, bg.error, "render")
    check(bg.result is None and bg.calls == 3, "the error left render() and stopped it at once")
    usable(rg, refs, s)


def case_calls_from_callback(rg, refs):
    """Every other method from the callback raises; cancel() is the one that works."""
    calls = {
        "open": lambda s: s.open("cpu"),
        "clear": lambda s: s.clear(),
        "add_mesh": lambda s: s.add_mesh("t", np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int32)),
        "set_lights": lambda s: s.set_lights([]),
        "counts": lambda s: s.counts,
        "is_open": lambda s: s.is_open,
    }
    s = fresh(rg, refs)
    errors = {}

    def on_progress(bg, fraction):
        if bg.calls == 3:
            for name, call in calls.items():
                try:
                    call(s)
                    errors[name] = None
                except Exception as e:  # noqa: BLE001
                    errors[name] = e
        if bg.calls == 5:
            s.cancel()
        return False

    bg = Background(s, camera(rg), settings(rg), on_progress).start()
    bg.join()
    for name in calls:
        refused(rg, errors.get(name), name)
    check(bg.error is None and not bg.result.complete and bg.calls < 10,
          "cancel() from the callback stopped the render (complete == False after %d launches)" % bg.calls)
    check(s.counts["meshes"] == 1, "the refused calls changed nothing")
    usable(rg, refs, s)


def case_two_threads_render(rg, refs):
    s = fresh(rg, refs)
    for cams in (("A", "A"), ("A", "B")):
        bgs = [Background(s, camera(rg, c), settings(rg)) for c in cams]
        for bg in bgs:
            bg.start()
        for bg in bgs:
            bg.join()
        for i, (bg, c) in enumerate(zip(bgs, cams)):
            check(bg.error is None and bg.result.complete, "thread %d of two (camera %s) rendered completely" % (i, c))
            same(bg.result, refs[c], "thread %d's frame (camera %s)" % (i, c))
        a, b = sorted(bgs, key=lambda bg: bg.times[0])
        check(a.times[-1] < b.times[0], "the renders ran one after the other (the first's launches ended %.3f s "
              "before the second's began)" % (b.times[0] - a.times[-1]))


CASES = {name[len("case_"):]: fn for name, fn in globals().items() if name.startswith("case_")}


# ---------------------------------------------------------------- references and the runner

def make_refs(rg, out):
    """Single-threaded renders and timings every case compares with."""
    s = rg.Session()
    s.open("cpu")
    add_grid(rg, s)
    _, build_s = timed(lambda: s.render(camera(rg), settings(rg, False)))
    calls = []
    ra, render_s = timed(lambda: s.render(camera(rg), settings(rg), lambda f: calls.append(f) and False))
    rb = s.render(camera(rg, "B"), settings(rg))
    add_quad(rg, s)
    raq = s.render(camera(rg), settings(rg))
    s.clear()
    add_quad(rg, s)
    rq = s.render(camera(rg), settings(rg))
    s.shutdown()
    for r in (ra, rb, raq, rq):
        assert r.complete
    imgs = {k: np.asarray(r.rgba) for k, r in (("A", ra), ("B", rb), ("AQ", raq), ("Q", rq))}
    assert not np.array_equal(imgs["A"], imgs["B"]) and not np.array_equal(imgs["A"], imgs["AQ"])
    assert imgs["A"].mean() > 0.01, "scene A renders lit"
    np.savez(os.path.join(out, "refs.npz"), **imgs)
    with open(os.path.join(out, "times.json"), "w") as f:
        json.dump({"build_s": build_s, "render_s": render_s, "launches": len(calls)}, f)
    print("references: %d triangles, BVH build %.3f s, render %.3f s in %d launches (%dx%d, %d spp)"
          % (2 * GRID * GRID, build_s, render_s, len(calls), WIDTH, HEIGHT, SPP))


def read_refs(out):
    refs = dict(np.load(os.path.join(out, "refs.npz")))
    with open(os.path.join(out, "times.json")) as f:
        refs.update(json.load(f))
    return refs


def child(addon, name, out):
    rg = load(addon)
    if name == "refs":
        make_refs(rg, out)
    else:
        CASES[name](rg, read_refs(out))
    print("PASS case %s" % name, flush=True)


def run_child(addon, name, out):
    t = time.monotonic()
    try:
        p = subprocess.run([sys.executable, os.path.abspath(__file__), addon, "--child", name, out],
                           capture_output=True, text=True, timeout=CASE_TIMEOUT_S)
        rc, text = p.returncode, p.stdout + p.stderr
    except subprocess.TimeoutExpired as e:
        parts = [x.decode(errors="replace") if isinstance(x, bytes) else x for x in (e.stdout, e.stderr) if x]
        rc, text = "timeout", "".join(parts)
    dt = time.monotonic() - t
    ok = rc == 0 and ("PASS case %s" % name) in text
    if isinstance(rc, int) and rc < 0:
        why = "died with %s" % signal.Signals(-rc).name
    elif rc == "timeout":
        why = "hung (killed after %d s)" % CASE_TIMEOUT_S
    else:
        why = "exit status %s" % rc
    print("%s %s (%.1f s)%s" % ("ok  " if ok else "FAIL", name, dt, "" if ok else ": " + why))
    for line in text.rstrip().splitlines():
        print("    " + line)
    return ok


def main():
    if len(sys.argv) >= 5 and sys.argv[2] == "--child":
        try:
            child(sys.argv[1], sys.argv[3], sys.argv[4])
        except Exception:  # noqa: BLE001
            traceback.print_exc()
            sys.exit(1)
        return
    addon = os.path.abspath(sys.argv[1])
    names = sys.argv[2:] or list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        sys.exit("unknown case(s) %s; cases: %s" % (", ".join(unknown), ", ".join(CASES)))
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="rg-thread-test-") as out:
        if not run_child(addon, "refs", out):
            print("FAIL module_thread: the references could not be made")
            sys.exit(1)
        failed = [n for n in names if not run_child(addon, n, out)]
    print("%d of %d cases passed in %.1f s" % (len(names) - len(failed), len(names), time.monotonic() - start))
    if failed:
        print("FAIL module_thread: %s" % ", ".join(failed))
        sys.exit(1)
    print("PASS module_thread")


if __name__ == "__main__":
    main()
