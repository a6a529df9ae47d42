# SPDX-License-Identifier: LGPL-3.0-or-later
"""A small reader for the scanline OpenEXR files the tests write (Blender's
multilayer EXR with no compression, the console's ZIP-compressed EXR), so the
tests need no OpenEXR binding in either Python."""
import struct
import zlib

import numpy as np

_TYPES = {0: np.uint32, 1: np.float16, 2: np.float32}
_LINES = {0: 1, 2: 1, 3: 16}  # NONE, ZIPS, ZIP


def _undo_zip(data, expected):
    raw = bytearray(zlib.decompress(data))
    if len(raw) != expected:
        raise ValueError("EXR block inflates to %d bytes, expected %d" % (len(raw), expected))
    for i in range(1, len(raw)):  # the predictor stores differences
        raw[i] = (raw[i - 1] + raw[i] - 128) & 0xFF
    half = (len(raw) + 1) // 2
    out = bytearray(len(raw))
    out[0::2] = raw[:half]
    out[1::2] = raw[half:]
    return bytes(out)


def read(path):
    """Returns {channel name: float32 or uint32 array (height, width)}, top row first."""
    with open(path, "rb") as f:
        buf = f.read()
    if struct.unpack_from("<I", buf, 0)[0] != 20000630:
        raise ValueError("%s is not an OpenEXR file" % path)
    pos = 8
    header = {}
    while buf[pos] != 0:
        end = buf.index(b"\0", pos)
        name = buf[pos:end].decode()
        pos = end + 1
        end = buf.index(b"\0", pos)
        pos = end + 1
        size = struct.unpack_from("<i", buf, pos)[0]
        pos += 4
        header[name] = buf[pos:pos + size]
        pos += size
    pos += 1
    channels = []
    c = header["channels"]
    i = 0
    while c[i] != 0:
        end = c.index(b"\0", i)
        name = c[i:end].decode()
        ptype = struct.unpack_from("<i", c, end + 1)[0]
        channels.append((name, ptype))
        i = end + 1 + 16
    compression = header["compression"][0]
    if compression not in _LINES:
        raise ValueError("%s: EXR compression %d is not supported here" % (path, compression))
    x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"])
    width, height = x1 - x0 + 1, y1 - y0 + 1
    lines = _LINES[compression]
    blocks = (height + lines - 1) // lines
    offsets = struct.unpack_from("<%dQ" % blocks, buf, pos)
    out = {name: np.zeros((height, width), dtype=np.float32 if t != 0 else np.uint32) for name, t in channels}
    for off in offsets:
        y, size = struct.unpack_from("<ii", buf, off)
        data = buf[off + 8:off + 8 + size]
        n = min(lines, y1 - y + 1)
        row_bytes = sum(width * np.dtype(_TYPES[t]).itemsize for _, t in channels)
        if compression != 0 and size < row_bytes * n:
            data = _undo_zip(data, row_bytes * n)
        p = 0
        for line in range(n):
            for name, t in channels:
                dt = np.dtype(_TYPES[t])
                row = np.frombuffer(data, dtype=dt, count=width, offset=p)
                out[name][y - y0 + line] = row
                p += width * dt.itemsize
    return out
