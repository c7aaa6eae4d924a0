"""Table of tests/bench/jamming.mk: the overdamped default against its
reference near jamming, from independent long runs.

Each run gives one mean of sigma_xy and P over its frames after the first
SKIP strain (box sums, as overdamped_rheo.py); mu = |<sigma_xy>| / <P>. Over
the R realizations: the mean of the per-run values and its standard error
(spread between realizations / sqrt(R)); the difference default - reference
relative to the reference, with the error of the two means combined
(independent), and the same from the per-realization differences (the runs
of one realization share a start, long past). CPU: user + sys of each run.
The reference's convergence: ref2 (half the reference's disp_max) paired
against the reference over a short window (overdamped_rheo.paired)."""
import argparse
import os
import subprocess
import sys
import time

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
import overdamped_rheo as rheo  # noqa: E402


def run_means(path, skip_strain, every):
    r, gdot = rheo.series(path, 0)
    if gdot is None:
        gdot = 1.0
    t0 = r[0, 0]
    keep = (r[:, 0] - t0) * gdot >= skip_strain - 0.5 * every
    r = r[keep]
    sxy, P = abs(r[:, 1].mean()), r[:, 2].mean()
    span = (r[-1, 0] - r[0, 0]) * gdot
    return sxy / P, P / gdot, span, len(r)


def cpu(path):
    with open(path + ".time") as f:
        u, s = f.read().split()[-2:]
    return float(u) + float(s)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--phis", required=True)
    ap.add_argument("--R", type=int, required=True)
    ap.add_argument("--skip", type=float, default=1)
    ap.add_argument("--every", type=float, default=0.05)
    ap.add_argument("--strain", type=float, required=True)
    ap.add_argument("--cmd", default="")
    ap.add_argument("--settings", default="")
    a = ap.parse_args()
    rev = subprocess.run(["git", "-C", here, "describe", "--always", "--dirty"], capture_output=True, text=True).stdout.strip()
    load = open("/proc/loadavg").read().split()[:3]
    print("# Near jamming: the overdamped default against a converged reference, independent runs\n")
    print("Command: `%s` (tests/bench/jamming.mk); table by tests/bench/jamming.py at %s, sf %s." % (
        a.cmd, time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), rev))
    print("Machine: %s, %d cores; load average %s when the table was made (the runs were under nice, one thread each)." % (
        os.uname().nodename, os.cpu_count(), " ".join(load)))
    print("Settings: %s.\n" % a.settings)
    print("Per realization: one mean over its frames after the first %g strain. mean ± standard error over the realizations;" % a.skip)
    print("'diff' = default / reference - 1 from the two means (errors combined as independent), 'paired diff' the mean and")
    print("standard error of the per-realization ratios - 1.\n")
    print("| phi | setting | R | strain averaged per run | mu | P/(eta gdot) | CPU s per run (median) | CPU s per strain |")
    print("|---|---|---|---|---|---|---|---|")
    summary = []
    for phi in a.phis.split():
        vals = {}
        for s in ("default", "reference"):
            rows = []
            for r in range(1, a.R + 1):
                p = os.path.join(a.out, "phi%s" % phi, "r%d" % r, s + ".sf")
                mu, P, span, nf = run_means(p, a.skip, a.every)
                rows.append((mu, P, span, cpu(p)))
            x = np.array(rows)
            vals[s] = x
            m, e = x.mean(axis=0), x.std(axis=0, ddof=1) / np.sqrt(len(x))
            print("| %s | %s | %d | %.2f | %.4f ± %.4f | %.1f ± %.1f | %.0f | %.1f |" % (
                phi, s, len(x), m[2], m[0], e[0], m[1], e[1], np.median(x[:, 3]), np.median(x[:, 3]) / a.strain))
        d, ref = vals["default"], vals["reference"]
        out = [phi]
        for k in (0, 1):
            md, mr = d[:, k].mean(), ref[:, k].mean()
            ed, er = d[:, k].std(ddof=1) / np.sqrt(len(d)), ref[:, k].std(ddof=1) / np.sqrt(len(ref))
            diff = md / mr - 1
            err = np.hypot(ed / mr, md * er / mr ** 2)
            ratio = d[:, k] / ref[:, k] - 1
            out += [diff, err, ratio.mean(), ratio.std(ddof=1) / np.sqrt(len(ratio))]
        out.append(np.median(ref[:, 3]) / np.median(d[:, 3]))
        summary.append(out)
    print("\n| phi | mu: diff | mu: paired diff | P: diff | P: paired diff | reference CPU / default CPU | within 2%? |")
    print("|---|---|---|---|---|---|---|")
    for phi, dm, em, pm, pe, dp, ep, pp, ppe, c in summary:
        ok = max(abs(dm) + 2 * em, abs(dp) + 2 * ep) <= 0.02
        verdict = "yes (|diff| + 2 se <= 2%)" if ok else ("no: |diff| > 2%" if max(abs(dm), abs(dp)) > 0.02 else "not resolved (2 se reach past 2%)")
        print("| %s | %+.2f ± %.2f%% | %+.2f ± %.2f%% | %+.2f ± %.2f%% | %+.2f ± %.2f%% | %.1f | %s |" % (
            phi, 100 * dm, 100 * em, 100 * pm, 100 * pe, 100 * dp, 100 * ep, 100 * pp, 100 * ppe, c, verdict))
    print("\nThe reference's own convergence (ref2 = half its disp_max, paired over a short window from realization 1's pre-shear):\n")
    print("| phi | ref2 vs reference: mu | P | CPU ref2 / reference |")
    print("|---|---|---|---|")
    for phi in a.phis.split():
        base = os.path.join(a.out, "phi%s" % phi, "r1")
        dmu, emu, dP, eP = rheo.paired(os.path.join(base, "ref2.sf"), 0, os.path.join(base, "ref1.sf"))
        c = cpu(os.path.join(base, "ref2.sf")) / cpu(os.path.join(base, "ref1.sf"))
        print("| %s | %+.2f ± %.2f%% | %+.2f ± %.2f%% | %.1f |" % (phi, 100 * dmu, 100 * emu, 100 * dP, 100 * eP, c))


if __name__ == "__main__":
    main()
