# SPDX-License-Identifier: LGPL-3.0-or-later
"""The device list: enumerated only when asked for (the preferences' refresh
button or the first render), never when the add-on loads."""
from . import native

# Blender keeps pointers into the strings an EnumProperty item callback
# returns, so every list handed out stays alive for the whole session.
_item_lists = []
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


def _make_items(found):
    items = [("AUTO", "Default (first GPU, else CPU)", "The first GPU, or the first CPU device without one"),
             ("CPU", "CPU", "The first CPU device (PoCL or a vendor CPU driver)")]
    for d in found or []:
        items.append((str(d["index"]), "%d: %s" % (d["index"], d["name"]),
                      "%s, %s, %d compute units" % (d["platform"], d["type"], d["compute_units"])))
    found = found or []
    gpus = [str(d["index"]) for d in found if d["type"] == "gpu"]
    if len(gpus) > 1:
        items.append(("GPUS", "All GPUs", "One frame split over every GPU (%s)" % ", ".join(gpus)))
    if len(found) > 1:
        items.append(("ALL", "All devices",
                      "One frame split over every device; a CPU beside a fast GPU can make it slower"))
    return items


def enum_items(self, context):
    """Items for the device EnumProperty: the default and any CPU are always offered."""
    if not _item_lists or _item_lists[-1][0] is not _listed:
        _item_lists.append((_listed, _make_items(_listed)))
    return _item_lists[-1][1]


def spec(choice):
    """The core's device spec for an enum value."""
    if choice in ("", "AUTO"):
        return ""
    if choice == "CPU":
        return "cpu"
    if choice == "ALL":
        return "all"
    if choice == "GPUS":
        return ",".join(str(d["index"]) for d in (_listed or []) if d["type"] == "gpu") or "gpu"
    return choice
