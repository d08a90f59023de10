# SPDX-License-Identifier: GPL-3.0-or-later
"""Just enough of OpenEXR to read Blender's uncompressed (codec NONE) scanline files, single- or
multi-part, so the tests can read Cycles' passes without an OpenEXR package."""
import struct

import numpy as np

PIXEL_TYPES = {0: np.uint32, 1: np.float16, 2: np.float32}
TILED, MULTIPART = 0x200, 0x1000


def _header(data, pos):
    header = {}
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        pos = end + 1
        end = data.index(b"\0", pos)
        kind = data[pos:end].decode()
        pos = end + 1
        size = struct.unpack_from("<i", data, pos)[0]
        pos += 4
        header[name] = (kind, data[pos:pos + size])
        pos += size
    return header, pos + 1


def _channels(raw):
    out, p = [], 0
    while raw[p] != 0:
        end = raw.index(b"\0", p)
        out.append((raw[p:end].decode(), PIXEL_TYPES[struct.unpack_from("<i", raw, end + 1)[0]]))
        p = end + 1 + 16
    return out


def read(path):
    """{channel name: (H, W) float32 array}, row 0 at the top as stored in the file; in a
    multi-part file channel names are prefixed with their part's name when they lack it."""
    data = open(path, "rb").read()
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError(f"{path} is not an OpenEXR file")
    flags = struct.unpack_from("<I", data, 4)[0]
    if flags & TILED:
        raise ValueError("tiled EXR is not supported")
    pos, headers = 8, []
    while True:
        header, pos = _header(data, pos)
        headers.append(header)
        if not flags & MULTIPART or data[pos] == 0:
            break
    if flags & MULTIPART:
        pos += 1  # the empty header that ends the list
    parts = []
    for header in headers:
        if header["compression"][1][0] != 0:
            raise ValueError("only uncompressed EXR (codec NONE) is supported")
        x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"][1])
        chunks = struct.unpack("<i", header["chunkCount"][1])[0] if "chunkCount" in header else y1 - y0 + 1
        name = header["name"][1].rstrip(b"\0").decode() if "name" in header else ""
        parts.append((x1 - x0 + 1, y1 - y0 + 1, y0, _channels(header["channels"][1]), chunks, name))
    offsets = []
    for part in parts:
        offsets.append(struct.unpack_from(f"<{part[4]}Q", data, pos))
        pos += 8 * part[4]
    out = {}
    for index, (w, h, y0, channels, _, name) in enumerate(parts):
        planes = {c: np.empty((h, w), np.float32) for c, _ in channels}
        for offset in offsets[index]:
            p = offset + (4 if flags & MULTIPART else 0)  # multi-part chunks start with the part number
            y = struct.unpack_from("<i", data, p)[0]
            p += 8
            for c, dtype in channels:
                planes[c][y - y0] = np.frombuffer(data, dtype, w, p)
                p += np.dtype(dtype).itemsize * w
        for c, plane in planes.items():
            out[c if (not name or c.startswith(name)) else f"{name}.{c}"] = plane
    return out
