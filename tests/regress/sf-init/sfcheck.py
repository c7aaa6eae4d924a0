"""Independent checks of an sf-init frame (stream format, man sf-frame.5).

usage: sfcheck.py FILE CHECK...
  phi=TARGET,RTOL      phi from the radii (and sf.init.phi) within RTOL of TARGET
  overlap=MAX          every pair overlap (brute force, minimum image) below MAX,
                       and equal to sf.init.max_overlap
  wrapped              positions in [0, L)
  species              radius 1 for species 0, RATIO for 1; ids 0..n-1
  shear=G              u_x = G (y - Ly/2), u_y = u_z = 0, lees-edwards, rate G, offset 0
  sin=K | sin3=K       u_x = K sin(2 pi y/Ly) (or sin^3), periodic
  harmonics=K:N:A:P... u_x = K sum A sin(2 pi N y/Ly + P degrees), periodic (N:A:P repeated)
  rest                 all velocities zero, periodic
  key=NAME:VALUE       header key NAME has exactly VALUE
  same=OTHER           OTHER has the same header (but history) and identical arrays
Exits 1 with a message on the first failed check."""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "python"))
import sfio  # noqa: E402  (the shipped reader, python/sfio.py)



def read_frame(path):
    all_frames = list(sfio.frames(path, raw=True))  # trailers checked there
    if len(all_frames) != 1:
        fail("%d frames, expected one" % len(all_frames))
    header = all_frames[0]
    arrays = header.pop("fields")
    header.pop("order")
    return header, arrays


def fail(msg):
    print("sfcheck: " + msg, file=sys.stderr)
    sys.exit(1)


def max_overlap(r, x, box):
    worst = 0.0
    for i in range(len(r) - 1):
        d = x[i + 1:] - x[i]
        d -= box * np.round(d / box)
        delta = r[i] + r[i + 1:] - np.sqrt((d * d).sum(axis=1))
        if len(delta):
            worst = max(worst, float(delta.max()))
    return worst


def main():
    path, checks = sys.argv[1], sys.argv[2:]
    h, a = read_frame(path)
    box = np.array([float(v) for v in h["box"].split()])
    r, x, u = a["radius"], a["position"], a["velocity"]
    n = len(r)
    for c in checks:
        name, _, arg = c.partition("=")
        if name == "phi":
            target, rtol = (float(v) for v in arg.split(","))
            phi = 4.0 / 3.0 * math.pi * float((r ** 3).sum()) / float(box.prod())
            if abs(phi / target - 1) > rtol:
                fail("phi %.8g is not within %g of %g" % (phi, rtol, target))
            if abs(float(h["sf.init.phi"]) / phi - 1) > 1e-12:
                fail("sf.init.phi %s differs from phi %.17g of the radii" % (h["sf.init.phi"], phi))
        elif name == "overlap":
            worst = max_overlap(r, x, box)
            if not worst < float(arg):
                fail("largest overlap %.6g is not below %s" % (worst, arg))
            if abs(float(h["sf.init.max_overlap"]) - worst) > 1e-9:
                fail("sf.init.max_overlap %s differs from brute force %.17g" % (h["sf.init.max_overlap"], worst))
        elif name == "wrapped":
            if not ((x >= 0).all() and (x < box).all()):
                fail("positions outside [0, L)")
        elif name == "species":
            s, ratio = a["species"], float(h["sf.init.ratio"])
            if not (np.where(s == 1, ratio, 1.0) == r).all() or not ((s == 0) | (s == 1)).all():
                fail("radius does not follow species")
            if not (a["id"] == np.arange(n)).all():
                fail("ids are not 0..n-1")
        elif name == "shear":
            g = float(arg)
            want = g * (x[:, 1] - box[1] / 2)
            if not np.allclose(u[:, 0], want, rtol=0, atol=1e-12 * max(1.0, abs(g) * box[1])) or (u[:, 1:] != 0).any():
                fail("velocity is not the affine shear profile")
            if h["boundary"] != "lees-edwards" or float(h["shear_rate"]) != g or float(h["le_offset"]) != 0:
                fail("boundary is %s, rate %s, offset %s" % (h["boundary"], h["shear_rate"], h["le_offset"]))
        elif name in ("sin", "sin3"):
            k = float(arg)
            s = np.sin(2 * math.pi * x[:, 1] / box[1])
            want = k * (s if name == "sin" else s ** 3)
            if not np.allclose(u[:, 0], want, rtol=0, atol=1e-12 * max(1.0, abs(k))) or (u[:, 1:] != 0).any():
                fail("velocity is not the %s profile" % name)
            if h["boundary"] != "periodic":
                fail("boundary is %s" % h["boundary"])
        elif name == "harmonics":
            parts = [float(v) for v in arg.split(":")]
            k, modes = parts[0], parts[1:]
            want = np.zeros(len(x))
            for j in range(0, len(modes), 3):
                n, amp, ph = modes[j:j + 3]
                want += amp * np.sin(2 * math.pi * n * x[:, 1] / box[1] + math.radians(ph))
            want *= k
            if not np.allclose(u[:, 0], want, rtol=0, atol=1e-12 * max(1.0, abs(k))) or (u[:, 1:] != 0).any():
                fail("velocity is not the harmonics profile")
        elif name == "rest":
            if (u != 0).any() or h["boundary"] != "periodic":
                fail("not at rest in a periodic box")
        elif name == "key":
            key, _, val = arg.partition(":")
            if h.get(key) != val:
                fail("header %s is %r, expected %r" % (key, h.get(key), val))
        elif name == "same":
            h2, a2 = read_frame(arg)
            strip = lambda d: {k: v for k, v in d.items() if k != "history"}
            if strip(h) != strip(h2):
                fail("headers differ")
            if a.keys() != a2.keys() or any(a[k].tobytes() != a2[k].tobytes() for k in a):
                fail("arrays differ")
        else:
            fail("unknown check " + c)


if __name__ == "__main__":
    main()
