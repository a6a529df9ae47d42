# SPDX-License-Identifier: LGPL-3.0-or-later
"""The add-on's device menu and the core device specs it maps to, without
Blender: devices.py is loaded with a stand-in for the native module."""
import importlib.util
import os
import sys
import types

addon = sys.argv[1]
pkg = types.ModuleType("rgaddon")
pkg.__path__ = [addon]
sys.modules["rgaddon"] = pkg
listed = []
native = types.ModuleType("rgaddon.native")
native.load = lambda: types.SimpleNamespace(list_devices=lambda: list(listed))
sys.modules["rgaddon.native"] = native
pkg.native = native
spec = importlib.util.spec_from_file_location("rgaddon.devices", os.path.join(addon, "devices.py"))
devices = importlib.util.module_from_spec(spec)
spec.loader.exec_module(devices)


def device(index, kind):
    return {"index": index, "name": "dev%d" % index, "platform": "p", "type": kind, "compute_units": 4}


def keys():
    return [item[0] for item in devices.enum_items(None, None)]


# One device: the default, the CPU and the device itself; no "all".
listed[:] = [device(0, "cpu")]
devices.refresh()
assert keys() == ["AUTO", "CPU", "0"], keys()
# Two GPUs beside a CPU: "All GPUs" lists exactly the GPUs, "All devices" is "all".
listed[:] = [device(0, "gpu"), device(1, "cpu"), device(2, "gpu")]
devices.refresh()
assert keys() == ["AUTO", "CPU", "0", "1", "2", "GPUS", "ALL"], keys()
assert devices.spec("GPUS") == "0,2", devices.spec("GPUS")
assert devices.spec("ALL") == "all"
assert devices.spec("AUTO") == "" and devices.spec("CPU") == "cpu" and devices.spec("2") == "2"
# One GPU and a CPU: no "All GPUs", but "All devices".
listed[:] = [device(0, "gpu"), device(1, "cpu")]
devices.refresh()
assert keys() == ["AUTO", "CPU", "0", "1", "ALL"], keys()
print("PASS devices_menu")
