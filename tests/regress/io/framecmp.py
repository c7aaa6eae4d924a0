"""Compare sf streams frame by frame (man sf-frame.5), for the durability tests.

usage: framecmp.py laststep FILE         print the step of FILE's last frame (nothing when none)
       framecmp.py same REF OUT          every frame of OUT equals REF's frame of the same step:
                                         the header (but the history) and every array byte for byte
Exits 1 with a message on a difference."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "python"))
import sfio  # noqa: E402


def main():
    if sys.argv[1] == "laststep":
        last = None
        for f in sfio.frames(sys.argv[2], raw=True):
            last = f["step"]
        if last is not None:
            print(last)
        return
    ref = {f["step"]: f for f in sfio.frames(sys.argv[2], raw=True)}
    n = 0
    for f in sfio.frames(sys.argv[3], raw=True):
        r = ref.get(f["step"])
        if r is None:
            sys.exit("framecmp: %s: step %s is not in %s" % (sys.argv[3], f["step"], sys.argv[2]))
        strip = lambda d: {k: v for k, v in d.items() if k not in ("history", "fields")}
        if strip(f) != strip(r):
            diff = sorted(k for k in set(strip(f)) | set(strip(r)) if f.get(k) != r.get(k))
            sys.exit("framecmp: step %s: headers differ in %s" % (f["step"], diff))
        a, b = f["fields"], r["fields"]
        if a.keys() != b.keys() or any(a[k].tobytes() != b[k].tobytes() for k in a):
            sys.exit("framecmp: step %s: arrays differ" % f["step"])
        n += 1
    if n == 0:
        sys.exit("framecmp: %s has no frames" % sys.argv[3])


if __name__ == "__main__":
    main()
