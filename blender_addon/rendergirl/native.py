# SPDX-License-Identifier: LGPL-3.0-or-later
"""Loads the native module once and remembers why it could not be loaded."""
import atexit
import os
import sys

module = None
error = ""
session = None
record = None  # export.SceneRecord: what `session` holds, for incremental exports


def load():
    """Imports _rendergirl from this package; returns it, or None with `error` set."""
    global module, error
    if module is not None or error:
        return module
    try:
        from . import _rendergirl as m
    except ImportError as e:
        here = os.path.dirname(os.path.abspath(__file__))
        found = [f for f in os.listdir(here) if f.startswith("_rendergirl")]
        want = "Python %d.%d" % sys.version_info[:2]
        if not found:
            error = ("The native module _rendergirl is missing from %s (build it with "
                     "scripts/build_addon.sh, which copies it into the add-on). Blender runs %s." % (here, want))
        else:
            tag = "cpython-%d%d" % sys.version_info[:2]
            if not any(tag in f for f in found):
                error = ("The native module %s was built for another Python; Blender runs %s "
                         "(rebuild it for that version)." % (", ".join(found), want))
            else:
                error = "The native module %s could not be loaded into %s: %s" % (", ".join(found), want, e)
        return None
    module = m
    return module


def get_session():
    """The one render session of this Blender process (created on first use)."""
    global session, record
    if session is None:
        record = None
        session = load().Session()
        # OpenCL must be released before the interpreter (and the ICD loader's
        # threads) go away; Blender quitting with the engine registered would not.
        atexit.register(shutdown)
    return session


def export_record():
    """The record of what the session's scene holds (see export.Exporter), made
    with the session and forgotten with it."""
    global record
    if record is None:
        from . import export
        record = export.SceneRecord()
    return record


def shutdown():
    """Releases the device and the scene; safe to call when nothing was opened."""
    global session, record
    record = None
    if session is not None:
        session.shutdown()
        session = None
