"""Minimal independent reader of the sf stream (man sf-frame.5), shared by the
test and benchmark scripts (interoperability checks, sf-init checks, the
overdamped benchmark): frames(path) yields one dict per frame with the header
values and, under "fields", the arrays as numpy arrays ((n,) for one
component, (n, c) otherwise). The length and CRC-32 trailer of every frame is
checked. raw=True keeps every header value as its text (box, time and step
are otherwise parsed)."""
import gzip
import struct
import zlib

import numpy as np

DTYPES = {"f64": "<f8", "i32": "<i4", "i64": "<i8"}


def frames(path, raw=False):
    data = open(path, "rb").read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    pos = 0
    while pos < len(data):
        start = pos
        head = {"fields": {}, "order": []}
        while True:
            nl = data.index(b"\n", pos)
            line = data[pos:nl].decode()
            pos = nl + 1
            if line == "end":
                break
            key, _, val = line.partition(" ")
            if key == "field":
                name, dt, nc, unit = val.split()
                head["order"].append((name, dt, int(nc)))
            else:
                head[key] = val
        n = int(head["n"])
        for name, dt, nc in head["order"]:
            size = n * nc * np.dtype(DTYPES[dt]).itemsize
            a = np.frombuffer(data[pos:pos + size], dtype=DTYPES[dt])
            head["fields"][name] = a.reshape(n, nc) if nc > 1 else a
            pos += size
        magic, crc, length = struct.unpack("<4sIQ", data[pos:pos + 16])
        assert magic == b"SFCK" and length == pos - start and crc == zlib.crc32(data[start:pos])
        pos += 16
        if not raw:
            head["box"] = [float(v) for v in head["box"].split()]
            head["time"] = float(head["time"])
            head["step"] = int(head["step"])
        yield head
