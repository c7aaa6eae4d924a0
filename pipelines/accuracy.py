#!/usr/bin/python3
"""Collect the accuracy study (pipelines/accuracy.mk) into one table.

Every variant changes one knob from the base setting. Its error is measured
against the reference of the same knob (its most accurate value), together
with the statistical noise of that comparison (the two standard errors
combined) and the wall and CPU seconds its runs cost (sum of the .time files
sf-run wrote). Post-processing knobs (frames, realizations, bin width) re-bin
the base runs; their cost is the base cost scaled to the strain or the number
of runs they use.
"""
import argparse, glob, math, os, sys

# knob -> which value is the reference: 'min' (smaller is more accurate) or 'max'
REF = {"dt": "min", "st": "min", "k": "max", "hc": "min", "box": "max", "od": "min",
       "frames": "max", "real": "max", "width": "base"}


def read_table(path):
    """an sf table (names on the first line, or a '# columns' line in version 1);
    undefined values ('nan', or '-' in version 1) become None"""
    head, cols, rows = {}, None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("# columns\t"):
                cols = line.split("\t")[1:]
            elif line.startswith("#"):
                parts = line[1:].split(None, 1)
                if parts and parts[0] not in head:
                    head[parts[0]] = parts[1] if len(parts) > 1 else ""
            elif line and cols is None:
                cols = line.split("\t")
            elif line:
                vals = []
                for v in line.split("\t"):
                    try:
                        x = float(v)
                        vals.append(None if math.isnan(x) else x)
                    except ValueError:
                        vals.append(None)
                rows.append(dict(zip(cols, vals)))
    return head, rows


def times(d):
    w = c = 0.0
    n = 0
    for t in glob.glob(os.path.join(d, "**", "*.sf.time"), recursive=True):
        with open(t) as f:
            p = f.read().split()
        w += float(p[0]); c += float(p[1]) + float(p[2]); n += 1
    return (w, c) if n else (None, None)


def status(d):
    try:
        with open(os.path.join(d, "status")) as f:
            return f.read().strip().replace("\t", " ")
    except OSError:
        return "not run"


def relerr(v, r):
    return None if v is None or r in (None, 0) else abs(v / r - 1)


def relnoise(v, e, r, er):
    if None in (v, e, r, er) or v == 0 or r == 0:
        return None
    return math.hypot(e / v, er / r)


def fmt(x):
    if x is None:
        return "nan"
    if isinstance(x, float):
        return "%.4g" % x
    return str(x)


def phi_compare(a, b):
    """rms difference of two phi(y) profiles (and of their errors) on the coarser grid"""
    def coarse(rows, w):
        acc = {}
        for r in rows:
            if r.get("phi") is None:
                continue
            k = int(math.floor(r["y"] / w))
            s = acc.setdefault(k, [0.0, 0.0, 0])
            s[0] += r["phi"]; s[1] += (r.get("phi_err") or 0.0) ** 2; s[2] += 1
        return {k: (s[0] / s[2], math.sqrt(s[1]) / s[2]) for k, s in acc.items()}
    wa = float(a[0].get("block_width", 1)); wb = float(b[0].get("block_width", 1))
    w = max(wa, wb)
    ca, cb = coarse(a[1], w), coarse(b[1], w)
    keys = sorted(set(ca) & set(cb))
    if not keys:
        return None, None
    d2 = sum((ca[k][0] - cb[k][0]) ** 2 for k in keys) / len(keys)
    n2 = sum(ca[k][1] ** 2 + cb[k][1] ** 2 for k in keys) / len(keys)
    return math.sqrt(d2), math.sqrt(n2)


def p_mean(tab):
    ps = [(r["P"], r.get("P_err") or 0.0) for r in tab[1] if r.get("P") is not None]
    if not ps:
        return None, None
    # in units of eta kappa / a, so that runs at different St compare
    kappa = float(tab[0].get("amplitude", 1) or 1)
    m = sum(p for p, _ in ps) / len(ps) / kappa
    e = math.sqrt(sum(e * e for _, e in ps)) / len(ps) / kappa
    return m, e


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--phi", required=True)
    ap.add_argument("--kphi", required=True)
    ap.add_argument("--ly", required=True)
    ap.add_argument("--base", required=True, help="knob=value,... of the base setting")
    ap.add_argument("--strain", required=True, help="shear STRAIN,SKIP")
    ap.add_argument("--kstrain", required=True, help="Kolmogorov STRAIN,SKIP")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    base = dict(kv.split("=") for kv in a.base.split(","))
    strain = [float(x) for x in a.strain.split(",")]
    kstrain = [float(x) for x in a.kstrain.split(",")]

    # gather variants: (flow, knob, value) -> dict(status, wall, cpu, data)
    var = {}
    for flow in ("shear", "kol"):
        for d in sorted(glob.glob(os.path.join(a.dir, flow, "*"))):
            name = os.path.basename(d)
            knob, value = ("base", "") if name == "base" else name.split("-", 1)
            st = status(d)
            w, c = times(d)
            data = None
            if st == "ok":
                if flow == "shear":
                    p = os.path.join(d, "summary.tsv")
                    t = read_table(p) if os.path.exists(p) else ({}, [])
                    data = t[1][0] if t[1] else None
                else:
                    p = os.path.join(d, "kol", "L%s-phi%s.tsv" % (a.ly, a.kphi))
                    data = read_table(p) if os.path.exists(p) else None
            var[(flow, knob, value)] = dict(status=st, wall=w, cpu=c, data=data)
    for flow in ("shear", "kol"):
        b = var.get((flow, "base", ""))
        if not b:
            continue
        for d in sorted(glob.glob(os.path.join(a.dir, "post", "*"))):
            knob, value = os.path.basename(d).split("-", 1)
            p = os.path.join(d, flow + ".tsv")
            if not os.path.exists(p):
                continue
            t = read_table(p)
            s, sk = (strain, strain[1]) if flow == "shear" else (kstrain, kstrain[1])
            if knob == "frames":
                scale = (sk + float(value) * (s[0] - sk)) / s[0]
            elif knob == "real":
                scale = float(value) / float(base["real"])
            else:
                scale = 1.0
            data = (t[1][0] if t[1] else None) if flow == "shear" else t
            var[(flow, knob, value)] = dict(
                status="ok (re-binned base runs)",
                wall=None if b["wall"] is None else b["wall"] * scale,
                cpu=None if b["cpu"] is None else b["cpu"] * scale, data=data)

    # the base run stands for every knob at its base value
    knobs = sorted({k for (_, k, _) in var if k != "base"} | {"frames", "real", "width"})
    rows = []
    for flow in ("shear", "kol"):
        if (flow, "base", "") not in var:
            continue
        for knob in knobs:
            entries = {v: e for (f, k, v), e in var.items() if f == flow and k == knob}
            if knob in base:
                entries.setdefault(base[knob], var[(flow, "base", "")])
            elif knob == "od":
                pass
            ok = {v: e for v, e in entries.items() if e["data"] is not None}
            if REF[knob] == "base":
                ref = base.get(knob)
            elif ok:
                pick = min if REF[knob] == "min" else max
                ref = pick(ok, key=float)
            else:
                ref = None
            if knob == "od":      # the integrator: Verlet base against the overdamped reference
                entries.setdefault("verlet", var[(flow, "base", "")])
            r = ok.get(ref) if ref is not None else None
            for v in sorted(entries, key=lambda x: (x == "verlet", float(x) if x != "verlet" else 0)):
                e = entries[v]
                row = dict(flow=flow, knob="integrator" if knob == "od" else knob,
                           value=("overdamped disp_max " + v) if knob == "od" and v != "verlet" else
                           ("verlet dt/tau_lub %s" % base["dt"] if v == "verlet" else v),
                           ref="yes" if v == ref else "-", status=e["status"],
                           wall=e["wall"], cpu=e["cpu"])
                dd = e["data"]
                if flow == "shear" and dd is not None:
                    for q in ("mu", "J", "Theta"):
                        row[q] = dd.get(q)
                        if r is not None:
                            rd = r["data"]
                            row["err_" + q] = relerr(dd.get(q), rd.get(q))
                            row["noise_" + q] = relnoise(dd.get(q), dd.get(q + "_err"), rd.get(q), rd.get(q + "_err"))
                    errs = [row.get("err_" + q) for q in ("mu", "J", "Theta")]
                    row["err_max"] = max(errs) if None not in errs and r is not None else None
                if flow == "kol" and dd is not None:
                    P, Pe = p_mean(dd)
                    row["P"] = P
                    if r is not None:
                        rP, rPe = p_mean(r["data"])
                        row["err_P"] = relerr(P, rP)
                        row["noise_P"] = relnoise(P, Pe, rP, rPe)
                        row["err_phi"], row["noise_phi"] = phi_compare(dd, r["data"])
                        if row["err_phi"] is not None and row["err_P"] is not None:
                            row["err_max"] = max(row["err_phi"] / float(a.kphi), row["err_P"])
                if row.get("err_max") is not None and v != ref:
                    n = [row.get(k) for k in ("noise_mu", "noise_J", "noise_Theta", "noise_P")]
                    n = [x for x in n if x is not None]
                    if flow == "kol" and row.get("noise_phi") is not None:
                        n.append(row["noise_phi"] / float(a.kphi))
                    row["resolved"] = "yes" if n and row["err_max"] > 2 * max(n) else "no"
                rows.append(row)

    cols = ["flow", "knob", "value", "ref", "wall", "cpu", "mu", "J", "Theta",
            "err_mu", "err_J", "err_Theta", "noise_mu", "noise_J", "noise_Theta",
            "P", "err_P", "noise_P", "err_phi", "noise_phi", "err_max", "resolved", "status"]
    units = ["-", "-", "-", "-", "s", "s", "-", "-", "-", "rel", "rel", "rel", "rel", "rel", "rel",
             "eta*kappa/a", "rel", "rel", "abs", "abs", "rel", "-", "-"]
    with open(a.output, "w") as f:
        f.write("\t".join(cols) + "\n# sf-table 2\n# kind accuracy\n")
        f.write("# shear phi %s; kolmogorov sin phi_mean %s Ly %s\n" % (a.phi, a.kphi, a.ly))
        f.write("# base %s\n" % a.base)
        f.write("# err_*: |x/x_ref - 1| (err_phi: rms |phi - phi_ref| on the coarser grid), the reference being the knob's most accurate value (ref = yes)\n")
        f.write("# noise_*: the two standard errors combined (relative); resolved = yes when err_max > 2 x the largest noise\n")
        f.write("# err_max: shear max(err_mu, err_J, err_Theta); kol max(err_phi/phi_mean, err_P)\n")
        f.write("# wall, cpu: seconds summed over the runs (post-processing knobs: the base cost scaled)\n")
        f.write("# units\t" + "\t".join(units) + "\n")
        for r in rows:
            f.write("\t".join(fmt(r.get(c)) for c in cols) + "\n")


if __name__ == "__main__":
    sys.exit(main())
