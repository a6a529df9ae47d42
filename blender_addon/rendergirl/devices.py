# SPDX-License-Identifier: LGPL-3.0-or-later
"""The device list: enumerated only when asked for (the preferences' refresh
button or the first render), never when the add-on loads."""
from . import native

# EnumProperty item callbacks must keep their strings alive.
_items = []
_listed = None


def refresh():
    """Asks OpenCL for its devices; returns the list of dicts (empty without OpenCL)."""
    global _listed
    m = native.load()
    _listed = m.list_devices() if m is not None else []
    return _listed


def listed():
    """Devices found by the last refresh(), or None when never enumerated."""
    return _listed


def enum_items(self, context):
    """Items for the device EnumProperty: the default and any CPU are always offered."""
    _items.clear()
    _items.append(("AUTO", "Default (first GPU, else CPU)", "The first GPU, or the first CPU device without one"))
    _items.append(("CPU", "CPU", "The first CPU device (PoCL or a vendor CPU driver)"))
    for d in _listed or []:
        _items.append((str(d["index"]), "%d: %s" % (d["index"], d["name"]),
                       "%s, %s, %d compute units" % (d["platform"], d["type"], d["compute_units"])))
    return _items


def spec(choice):
    """The core's device spec for an enum value."""
    if choice in ("", "AUTO"):
        return ""
    if choice == "CPU":
        return "cpu"
    return choice
