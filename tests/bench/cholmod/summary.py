#!/usr/bin/env python3
"""Markdown tables from tests/bench/cholmod/bench.c outputs (one bench.tsv per
case, its directory named N<n>-phi<phi>): python3 summary.py [-k 1,5,20] DIR/N*/bench.tsv.
Medians with [min, max] over the solves (sf's own timings without solve 0,
whose CPU includes the first allocation of every work array)."""
import os
import statistics
import sys


def read(path):
    rows = {"solve": [], "order": [], "reuse": [], "pattern": []}
    heads = {"pattern": ["idx", "same_pattern"]}
    for line in open(path):
        f = line.rstrip("\n").split("\t")
        if f[0].startswith("#") and f[0][1:] in rows:
            heads[f[0][1:]] = f[1:]
        elif f[0] in rows:
            h = heads[f[0]]
            rows[f[0]].append({k: conv(v) for k, v in zip(h, f[1:])})
    return rows


def conv(v):
    try:
        return float(v)
    except ValueError:
        return v


def fmt(x):
    if isinstance(x, str):
        return x
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1e5 or a < 1e-3:
        return f"{x:.2e}"
    return f"{x:.3g}" if a < 100 else f"{x:.0f}"


def mmm(v):
    v = [x for x in v if x == x]
    if not v:
        return "-"
    return f"{fmt(statistics.median(v))} [{fmt(min(v))}, {fmt(max(v))}]"


def case(path):
    """the tables of one bench output"""
    name = os.path.basename(os.path.dirname(os.path.abspath(path)))
    r = read(path)
    S = r["solve"]
    S1 = [s for s in S if s["idx"] > 0]  # sf timings without the first solve
    nall = len(S) + len(r["pattern"])
    out = [f"### {name}: {nall} solves" + (f", the direct factorisations on {len(S)} of them" if len(S) < nall else ""), ""]
    s0 = S[0]
    out.append(f"n = {int(s0['n'])}, unknowns m = {int(s0['m'])}; CHOLMOD's default ordering choice picked "
               + ", ".join(sorted({s['sup_order'] for s in S})) + " (supernodal analysis), "
               + ", ".join(sorted({s['sim_order'] for s in S})) + " (simplicial); "
               + f"the pattern (by particle identity) equals the previous solve's in {sum(int(s['same_pattern']) for s in S + r['pattern'])} of {len(S) + len(r['pattern']) - 1} solves.")
    out.append("")
    out.append("| quantity | median [min, max] over the solves |")
    out.append("|---|---|")
    sfc = [s["sf_ic_ms"] + s["sf_cg_ms"] for s in S1]
    sup = [s["sup_analyze_ms"] + s["sup_factor_ms"] + s["sup_solve_ms"] for s in S]
    sim = [s["sim_analyze_ms"] + s["sim_factor_ms"] + s["sim_solve_ms"] for s in S]
    best = [min(a, b) for a, b in zip(sup, sim)]
    rows = [
        ("blocks (w x w) of R", [s["blocks"] for s in S]),
        ("nnz(R), both triangles", [s["nnzR"] for s in S]),
        ("nnz(R), lower triangle (CHOLMOD's input)", [s["nnzRlow"] for s in S]),
        ("nnz(L) (supernodal analysis, Common->lnz)", [s["sup_lnz"] for s in S]),
        ("fill nnz(L) / nnz(R lower)", [s["sup_fill"] for s in S]),
        ("flops of the factorisation (Common->fl)", [s["sup_fl"] for s in S]),
        ("BSR -> CSC conversion ms", [s["conv_ms"] for s in S]),
        ("supernodal: analyze ms", [s["sup_analyze_ms"] for s in S]),
        ("supernodal: factorize ms", [s["sup_factor_ms"] for s in S]),
        ("supernodal: solve ms", [s["sup_solve_ms"] for s in S]),
        ("simplicial: analyze ms", [s["sim_analyze_ms"] for s in S]),
        ("simplicial: factorize ms", [s["sim_factor_ms"] for s in S]),
        ("simplicial: solve ms", [s["sim_solve_ms"] for s in S]),
        ("direct |b - R x| / |b| (supernodal)", [s["sup_res"] for s in S]),
        ("direct |b - R x| / |b| (simplicial)", [s["sim_res"] for s in S]),
        ("direct |x - x_sf| / |x_sf|", [s["sup_diff"] for s in S]),
        ("sf's |b - R x_sf| / |b| recomputed from the dump", [s.get("sf_res_check", float("nan")) for s in S]),
        ("asymmetry max |R_kc - R_ck^T| / max |R|", [s.get("asym", float("nan")) for s in S]),
        ("**CHOLMOD per solve ms: analyze + factor + solve, supernodal**", sup),
        ("**the same, simplicial**", sim),
        ("sf IC(0)-CG: iterations", [s["sf_it"] for s in S]),
        ("sf: build_preconditioner ms (assembly + IC(0))", [s["sf_build_ms"] for s in S1]),
        ("sf: IC(0) factor + transpose ms", [s["sf_ic_ms"] for s in S1]),
        ("sf: CG ms", [s["sf_cg_ms"] for s in S1]),
        ("sf: CG ms per iteration", [s["sf_cg_ms"] / s["sf_it"] for s in S1 if s["sf_it"] > 0]),
        ("reused-factor PCG (this bench): ms per iteration", [x["cpu_ms"] / x["it"] for x in r["reuse"] if x["it"] > 0]),
        ("**sf: IC(0) + CG ms per solve**", sfc),
        ("**CHOLMOD (faster of the two) / sf IC(0)+CG, per-solve ratio**",
         [b / (s["sf_ic_ms"] + s["sf_cg_ms"]) for b, s in zip(best, S) if s["idx"] > 0]),
    ]
    for k, v in rows:
        out.append(f"| {k} | {mmm(v)} |")
    if r["order"]:
        out.append("")
        out.append("Solve 0 with the ordering forced (supernodal, one run each):")
        out.append("")
        out.append("| ordering | nnz(L) | fill | flops | analyze ms | factorize ms | solve ms |")
        out.append("|---|---|---|---|---|---|---|")
        for o in r["order"]:
            if "lnz" in o and not isinstance(o["lnz"], str):
                out.append(f"| {o['ordering']} | {fmt(o['lnz'])} | {fmt(o['fill'])} | {fmt(o['fl'])} | "
                           f"{fmt(o['analyze_ms'])} | {fmt(o['factor_ms'])} | {fmt(o['solve_ms'])} |")
            else:
                out.append(f"| {o['ordering']} | failed | | | | | |")
    R = r["reuse"]
    if R:
        bases = sorted({int(x["base"]) for x in R})
        out.append("")
        out.append(f"Reused factor: the supernodal factor of solve j (j = {', '.join(map(str, bases))}) as the "
                   "preconditioner of PCG on solve j + K, from its own warm start to its own tolerance (1e-3); "
                   "beside it sf's IC(0)-CG on the same solve. Medians [min, max] over the bases. Odd K land on "
                   "the other half of the Heun step than j (the bases are predictor solves: even K are predictors, "
                   "warm-started from the last step's U'; odd K correctors, warm-started from the predictor's U*).")
        out.append("")
        out.append("| K | PCG it, reused factor | PCG ms, reused factor | sf IC(0) it | sf IC(0)+CG ms | amortised ms/solve over j..j+K: (analyze + factor + solve at j + PCG at j+1..j+K) / (K + 1) | sf IC(0)+CG ms/solve over the same solves |")
        out.append("|---|---|---|---|---|---|---|")
        Sby = {int(s["idx"]): s for s in S}
        sfby = {int(s["idx"]): s["sf_ic_ms"] + s["sf_cg_ms"] for s in S1}  # sf's CPU per solve, also from the reuse lines
        sfby.update({int(x["base"] + x["K"]): x["sf_ic_ms"] + x["sf_cg_ms"] for x in R})
        for K in sorted({int(x["K"]) for x in R}):
            if KSHOW and K not in KSHOW:
                continue
            rk = [x for x in R if int(x["K"]) == K]
            am, sfm = [], []
            for b in bases:
                xs = [x for x in R if int(x["base"]) == b and int(x["K"]) <= K]
                if len(xs) < K or b not in Sby:
                    continue
                s = Sby[b]
                am.append((s["sup_analyze_ms"] + s["sup_factor_ms"] + s["sup_solve_ms"] + sum(x["cpu_ms"] for x in xs)) / (K + 1))
                sfs = [sfby[i] for i in range(b, b + K + 1) if i in sfby]
                sfm.append(sum(sfs) / len(sfs))
            out.append(f"| {K} | {mmm([x['it'] for x in rk])} | {mmm([x['cpu_ms'] for x in rk])} | "
                       f"{mmm([x['sf_it'] for x in rk])} | {mmm([x['sf_ic_ms'] + x['sf_cg_ms'] for x in rk])} | "
                       f"{mmm(am)} | {mmm(sfm)} |")
    out.append("")
    return "\n".join(out)


KSHOW = set()
if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["-k"]:  # -k 1,5,20: only these K in the reused-factor tables
        KSHOW = {int(k) for k in args[1].split(",")}
        args = args[2:]
    print("\n".join(case(p) for p in args))
