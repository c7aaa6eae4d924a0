"""Box-averaged rheology of an sf-run trajectory (stream format, man sf-frame.5).

usage: overdamped_rheo.py FILE [SKIP [REFERENCE]]
Prints: frames  strain_span  mu  mu_err  P/(eta gdot)  P_err  J  J_err
over the frames after the first SKIP, with sigma_xy = -(Pi_xy + Pi_yx)/2 / V,
P = tr(Pi)/(3V) summed over the box (SPEC §1.5), mu = |sigma_xy|/P,
J = eta gdot / P; errors from 4 contiguous blocks of frames (std/sqrt(4)).
With REFERENCE (a run of the same window from the same checkpoint) it also
prints the paired relative differences of mu and P from the reference, and
their errors: the reference's sigma_xy(t), P(t) are interpolated to this run's
frame times, and the error is that of the frame-by-frame difference (4 blocks).
While the two trajectories stay correlated this error is far below the
statistical error of either average, so a systematic difference is resolved."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import sfio  # noqa: E402  (the shipped reader, python/sfio.py)



def frames(path):
    for h in sfio.frames(path, raw=True):  # trailers checked there
        yield h, h["fields"]


def series(path, skip):
    """(rows of time, sigma_xy, P after the first skip frames; |shear_rate| of the
    first of them, None when its header has none)"""
    rows = []
    gdot = None
    for k, (h, a) in enumerate(frames(path)):
        if k < skip:
            continue
        box = [float(v) for v in h["box"].split()]
        V = box[0] * box[1] * box[2]
        S = a["stress"].sum(axis=0).reshape(3, 3)
        if not rows and "shear_rate" in h:
            gdot = abs(float(h["shear_rate"].split()[0]))
        rows.append((float(h["time"]), -(S[0, 1] + S[1, 0]) / 2 / V, np.trace(S) / 3 / V))
    return np.array(rows), gdot


def block_err(n, f):
    """standard error of f over 4 contiguous blocks of the indices 0..n-1"""
    vals = [f(p) for p in np.array_split(np.arange(n), 4) if len(p)]
    return np.std(vals, ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else float("nan")


def paired(path, skip, ref):
    r, q = series(path, skip)[0], series(ref, skip)[0]
    sxy_ref = np.interp(r[:, 0], q[:, 0], q[:, 1])
    p_ref = np.interp(r[:, 0], q[:, 0], q[:, 2])
    ok = (r[:, 0] >= q[0, 0]) & (r[:, 0] <= q[-1, 0])
    r, sxy_ref, p_ref = r[ok], sxy_ref[ok], p_ref[ok]
    mu_ref, P_ref = abs(sxy_ref.mean()) / p_ref.mean(), p_ref.mean()
    dmu = (abs(r[:, 1].mean()) / r[:, 2].mean()) / mu_ref - 1
    dP = r[:, 2].mean() / P_ref - 1
    emu = block_err(len(r), lambda p: (abs(r[p, 1].mean()) / r[p, 2].mean())
                    / (abs(sxy_ref[p].mean()) / p_ref[p].mean()) - 1)
    eP = block_err(len(r), lambda p: r[p, 2].mean() / p_ref[p].mean() - 1)
    return dmu, emu, dP, eP


def main():
    path = sys.argv[1]
    skip = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    if len(sys.argv) > 3:
        print("%.4g\t%.2g\t%.4g\t%.2g" % paired(path, skip, sys.argv[3]))
        return
    r, gdot = series(path, skip)
    if not len(r):
        raise SystemExit("no frames after %d" % skip)
    if gdot is None:
        gdot = 1.0
    sxy, P = r[:, 1].mean(), r[:, 2].mean()

    def blocks(f):
        return block_err(len(r), lambda p: f(r[p]))

    mu = abs(sxy) / P
    J = gdot / P
    print("%d\t%.6g\t%.6g\t%.3g\t%.6g\t%.3g\t%.6g\t%.3g" % (
        len(r), (r[-1, 0] - r[0, 0]) * gdot, mu, blocks(lambda q: abs(q[:, 1].mean()) / q[:, 2].mean()),
        P / gdot, blocks(lambda q: q[:, 2].mean() / gdot), J, blocks(lambda q: gdot / q[:, 2].mean())))


if __name__ == "__main__":
    main()
