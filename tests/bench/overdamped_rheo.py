"""Box-averaged rheology of an sf-run trajectory (stream format, man sf-frame.5).

usage: overdamped_rheo.py FILE [SKIP]
Prints: frames  strain_span  mu  mu_err  P/(eta gdot)  P_err  J  J_err
over the frames after the first SKIP, with sigma_xy = -(Pi_xy + Pi_yx)/2 / V,
P = tr(Pi)/(3V) summed over the box (SPEC §1.5), mu = |sigma_xy|/P,
J = eta gdot / P; errors from 4 contiguous blocks of frames (std/sqrt(4))."""
import struct
import sys
import zlib

import numpy as np

DT = {"f64": "<f8", "i32": "<i4", "i64": "<i8"}


def frames(path):
    data = open(path, "rb").read()
    if data[:2] == b"\x1f\x8b":
        data = zlib.decompress(data, 16 + zlib.MAX_WBITS)
    pos = 0
    while pos < len(data):
        start, header, fields = pos, {}, []
        while True:
            end = data.index(b"\n", pos)
            line = data[pos:end].decode()
            pos = end + 1
            if line == "end":
                break
            key, _, val = line.partition(" ")
            if key == "field":
                name, dtype, comps, _unit = val.split()
                fields.append((name, dtype, int(comps)))
            else:
                header[key] = val
        n = int(header["n"])
        arr = {}
        for name, dtype, comps in fields:
            size = n * comps * np.dtype(DT[dtype]).itemsize
            arr[name] = np.frombuffer(data[pos:pos + size], dtype=DT[dtype]).reshape(n, comps)
            pos += size
        magic, crc, length = struct.unpack("<4sIQ", data[pos:pos + 16])
        if magic != b"SFCK" or length != pos - start:
            # length may count from the frame start or the file start; accept either
            if length != pos:
                raise SystemExit("bad trailer in %s" % path)
        pos += 16
        yield header, arr


def main():
    path = sys.argv[1]
    skip = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    rows = []
    gdot = None
    for k, (h, a) in enumerate(frames(path)):
        if k < skip:
            continue
        box = [float(v) for v in h["box"].split()]
        V = box[0] * box[1] * box[2]
        S = a["stress"].sum(axis=0).reshape(3, 3)
        sxy = -(S[0, 1] + S[1, 0]) / 2 / V
        P = np.trace(S) / 3 / V
        t = float(h["time"])
        if gdot is None:
            gdot = abs(float(h.get("shear_rate", "nan").split()[0])) if "shear_rate" in h else None
        rows.append((t, sxy, P))
    if not rows:
        raise SystemExit("no frames after %d" % skip)
    r = np.array(rows)
    if gdot is None:
        gdot = 1.0
    sxy, P = r[:, 1].mean(), r[:, 2].mean()

    def blocks(f):
        parts = np.array_split(np.arange(len(r)), 4)
        vals = [f(r[p]) for p in parts if len(p)]
        return np.std(vals, ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else float("nan")

    mu = abs(sxy) / P
    J = gdot / P
    print("%d\t%.6g\t%.6g\t%.3g\t%.6g\t%.3g\t%.6g\t%.3g" % (
        len(r), (r[-1, 0] - r[0, 0]) * gdot, mu, blocks(lambda q: abs(q[:, 1].mean()) / q[:, 2].mean()),
        P / gdot, blocks(lambda q: q[:, 2].mean() / gdot), J, blocks(lambda q: gdot / q[:, 2].mean())))


main()
