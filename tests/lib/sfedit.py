"""Rewrite sf stream frames (man sf-frame.5) with valid trailers, to make
inputs that are well-formed streams but hostile frames (tests only).

usage: sfedit.py IN OUT EDIT...
  KEY=VALUE            set header line KEY (added before the fields if absent)
  FIELD[I,C]=VALUE     set component C of particle I of f64 field FIELD
  FIELD[I]=VALUE       the same for a one-component field (i64/i32 fields take integers)
Every frame of IN gets the edits."""
import re
import struct
import sys
import zlib

DTYPES = {"f64": ("<d", 8), "i32": ("<i", 4), "i64": ("<q", 8)}


def frames(data):
    pos = 0
    while pos < len(data):
        lines = []
        while True:
            nl = data.index(b"\n", pos)
            lines.append(data[pos:nl])
            pos = nl + 1
            if lines[-1] == b"end":
                break
        n = int([l for l in lines if l.startswith(b"n ")][0].split()[1])
        fields = []
        for l in lines:
            if l.startswith(b"field "):
                name, dt, nc, _unit = l.split()[1:]
                size = n * int(nc) * DTYPES[dt.decode()][1]
                fields.append([name.decode(), dt.decode(), int(nc), bytearray(data[pos:pos + size])])
                pos += size
        pos += 16
        yield lines, fields


def main():
    src, dst, edits = sys.argv[1], sys.argv[2], sys.argv[3:]
    out = bytearray()
    for lines, fields in frames(open(src, "rb").read()):
        for e in edits:
            key, _, val = e.partition("=")
            m = re.fullmatch(r"(\w+)\[(\d+)(?:,(\d+))?\]", key)
            if m:
                fl = [f for f in fields if f[0] == m.group(1)][0]
                fmt, width = DTYPES[fl[1]]
                k = int(m.group(2)) * fl[2] + int(m.group(3) or 0)
                struct.pack_into(fmt, fl[3], k * width, float(val) if fl[1] == "f64" else int(val))
                continue
            new = (key + " " + val).encode()
            hit = [i for i, l in enumerate(lines) if l.split(b" ")[0] == key.encode()]
            if hit:
                lines[hit[0]] = new
            else:
                lines.insert(next(i for i, l in enumerate(lines) if l.startswith(b"field ") or l == b"end"), new)
        frame = b"\n".join(lines) + b"\n" + b"".join(bytes(f[3]) for f in fields)
        out += frame + b"SFCK" + struct.pack("<IQ", zlib.crc32(frame), len(frame))
    open(dst, "wb").write(out)


if __name__ == "__main__":
    main()
