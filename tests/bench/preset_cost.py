#!/usr/bin/python3
"""The CPU cost of a whole pipelines/ preset, from slices of its runs
(issue 15 item 4). Called by tests/bench/preset-cost.sh, which documents the
knobs; this file does the work:

1. The preset's runs are read from make itself: `make -n` of paper.mk's
   `tables` into an empty OUT prints every sf-init and sf-run command the
   preset would execute (both stages of every realization), with the preset's
   phi, box, seed, strains, frame cadence, threads, RUN_FLAGS and scene; the
   scenes are made for real (`make OUT=... SCENES`, cheap), and ST by a
   variable-printing make file (print.mk). Nothing of the preset is copied here.
2. Runs are grouped into cases (the directory: hom/phi0.55, kol/L100-phi0.60,
   ...; its realizations differ only in the seed), and cases of all presets
   with the same physics (scene text without comments, sf-init options
   without the seed, sampled-stage sf-run options) share one slice.
3. A slice is three runs of the case's sampled-stage sf-run command (same
   scene, threads, flags, frame cadence), from the case's first realization's
   sf-init packing: 0 steps (C0, the start-up), strain a (A) and strain b (B);
   Verlet slices run steps instead of strain (the cost per step does not
   depend on the state). The rate is
       rho = (CPU(B) - CPU(A)) / (N (gamma_B - gamma_A))   [CPU s per particle per strain]
   with gamma the strain reached (time x ST). CPU = user + sys, /usr/bin/time.
4. Extrapolation, per run of a case with total strain S = S_eq + S_run:
       CPU_run = C_A + C0 + rho N (S - gamma_A)
   (C_A = CPU(A): start-up and the first gamma_A of equilibration, measured;
   C0: the second stage's start-up), and
       CPU_total = sum over cases of R_case x CPU_run,case.
   With R repeats (all slices in turn, repeat after repeat) the total is
   computed per repeat: the median and [min, max] over repeats are given.
"""
import os
import re
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
NICE = shlex.split(os.environ.get("SF_PRESET_NICE", "nice -n 5"))
REPEAT = int(os.environ.get("SF_PRESET_REPEAT", "3"))
OD_STRAIN = [float(x) for x in os.environ.get("SF_PRESET_OD_STRAIN", "0.2 0.5").split()]
VERLET_STEPS = [int(x) for x in os.environ.get("SF_PRESET_VERLET_STEPS", "400 2000").split()]
# the window b - a is widened for small N, so that every window is worth about this much work
OD_WORK = float(os.environ.get("SF_PRESET_OD_WORK", "1000"))          # particle x strain
VERLET_WORK = float(os.environ.get("SF_PRESET_VERLET_WORK", "2e6"))   # particle x step
PRESETS = os.environ.get("SF_PRESET_LIST", "paper paper:INTEGRATOR=overdamped production small").split()
ONLY = os.environ.get("SF_PRESET_CASES", "")  # a regular expression on case names (a quick run); "" = all
PRODUCTION_CPU = os.path.join(TOP, "pipelines", "results", "production", "cpu.tsv")
TARGET_CPU_H = 6.0


def log(*a):
    print("preset-cost:", *a, file=sys.stderr, flush=True)


def make_cmd(preset, out):
    name, _, extra = preset.partition(":")
    args = ["make", "-s", "--no-print-directory", "-f", os.path.join(TOP, "pipelines", "paper.mk"),
            "SIZE=" + name, "OUT=" + out, "NICE=", "TIME=/usr/bin/time"]
    if extra:
        args += extra.split(",")
    return args


def make_var(preset, out, var):
    r = subprocess.run(make_cmd(preset, out) + ["-f", os.path.join(TOP, "tests", "bench", "print.mk"), "print-" + var],
                       capture_output=True, text=True, check=True)
    return r.stdout.strip()


def opt(tokens, name):
    for i, t in enumerate(tokens):
        if t == name and i + 1 < len(tokens):
            return tokens[i + 1]
    return None


def strip_opts(tokens, names_with_value, names_alone=()):
    res, i = [], 0
    while i < len(tokens):
        if tokens[i] in names_with_value:
            i += 2
            continue
        if tokens[i] not in names_alone:
            res.append(tokens[i])
        i += 1
    return res


def read_preset(preset, work):
    """The preset's runs as make would run them: {case: {...}}."""
    out = os.path.join(work, "dry-" + re.sub(r"[^A-Za-z0-9]+", "_", preset))
    dry = subprocess.run(make_cmd(preset, out) + ["-n", "tables"], capture_output=True, text=True)
    if dry.returncode != 0:
        sys.exit("preset-cost: make -n failed for %s:\n%s" % (preset, dry.stderr))
    runs = {}  # DIR/rSEED -> dict
    for line in dry.stdout.splitlines():
        if "sf-init" not in line and "sf-run" not in line and not line.startswith("cp "):
            continue
        # cut at the first pipe or redirection: the tool's own arguments
        tokens = shlex.split(line.split("|")[0].split(" > ")[0])
        if line.startswith("cp ") and tokens[-1].endswith(".init.sf"):
            key = tokens[-1][: -len(".init.sf")]
            runs.setdefault(key, {})["init_copy"] = tokens[1]
            continue
        tool = next((t for t in tokens if t.endswith("/sf-init") or t.endswith("/sf-run") or t in ("sf-init", "sf-run")), None)
        if tool is None:
            continue
        args = tokens[tokens.index(tool) + 1:]
        if tool.endswith("sf-init"):
            key = opt(args, "-o")[: -len(".init.sf")]
            runs.setdefault(key, {})["init"] = [tool] + strip_opts(args, ("-o",))
        else:
            inp = opt(args, "-i")
            strain = float(opt(args, "--strain"))
            scene = [t for t in args if t.endswith(".scene")][0]
            if "--initial" in args:  # the equilibration stage, from the sf-init packing
                key = inp[: -len(".init.sf")]
                runs.setdefault(key, {}).update(eq_strain=strain, scene=scene)
            else:  # the sampled stage, from the equilibration's last frame
                key = inp[: -len(".eq.sf")]
                runs.setdefault(key, {}).update(run_strain=strain, scene=scene,
                                                 run=[tool] + strip_opts(args, ("-i", "--strain"), ()))
    cases = {}
    for key, r in sorted(runs.items()):
        case = os.path.relpath(os.path.dirname(key), out)
        if "run" not in r or "eq_strain" not in r:
            sys.exit("preset-cost: could not read both stages of %s from make -n" % key)
        c = cases.setdefault(case, {"runs": [], "preset": preset})
        c["runs"].append(key)
        c.setdefault("first", r)
    scenes = sorted({c["first"]["scene"] for c in cases.values()})
    subprocess.run(make_cmd(preset, out) + scenes, check=True, capture_output=True)
    st = float(make_var(preset, out, "ST"))
    for case, c in cases.items():
        r = c["first"]
        c["realizations"] = len(c["runs"])
        c["strain"] = r["eq_strain"] + r["run_strain"]
        c["eq_strain"] = r["eq_strain"]
        text = open(r["scene"]).read()
        c["scene_text"] = "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("#"))
        c["integrator"] = "overdamped" if re.search(r"^integrator\s+overdamped", c["scene_text"], re.M) else "verlet"
        c["flow"] = re.search(r"^flow\s+(\S+)", c["scene_text"], re.M).group(1)
        c["st"] = st
        init = r.get("init")
        if init:
            c["init_key"] = tuple(strip_opts(init[1:], ("--seed", "-s")))
            c["phi"] = opt(init, "--phi")
            c["box"] = opt(init, "--box")
        else:
            c["init_key"] = ("copy", r["init_copy"])
            c["phi"], c["box"] = "(stored)", "(stored)"
        c["slice_key"] = (c["scene_text"], c["init_key"], tuple(t for t in r["run"][1:] if not t.endswith(".scene")))
    return cases


def cpu(cmd, stdout_path):
    """user + sys seconds of cmd (under NICE), its stdout to stdout_path."""
    tfile = stdout_path + ".time"
    with open(stdout_path, "wb") as f:
        p = subprocess.run(["/usr/bin/time", "-f", "%U %S", "-o", tfile] + NICE + cmd, stdout=f, stderr=subprocess.PIPE)
    if p.returncode != 0:
        sys.exit("preset-cost: failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stderr.decode(errors="replace")[-2000:]))
    u, s = open(tfile).read().split()[-2:]
    return float(u) + float(s)


sys.path.insert(0, os.path.join(TOP, "python"))
import sfio  # noqa: E402


def frame_last(path, key):
    """a header value of the last frame of an sf stream (text)"""
    last = None
    for f in sfio.frames(path, raw=True):
        last = f
    return None if last is None else last.get(key)


def main():
    work = tempfile.mkdtemp(prefix="sf-preset-cost.")
    out_md = os.environ.get("SF_PRESET_OUT", os.path.join(TOP, "tests", "bench", "RESULTS-preset-cost.md"))
    load0 = open("/proc/loadavg").read().split()[:3]
    t_start = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    presets = {}
    for p in PRESETS:
        log("reading", p)
        presets[p] = read_preset(p, work)
    # the slices: one per distinct physics
    slices = {}
    for p, cases in presets.items():
        for case, c in cases.items():
            if ONLY and not re.search(ONLY, case):
                continue
            s = slices.setdefault(c["slice_key"], {"cases": [], "first": c, "res": []})
            s["cases"].append((p, case))
    log("%d slices for %s" % (len(slices), ", ".join(PRESETS)))
    # packings (one per distinct sf-init command)
    inits, fails = {}, {}
    for i, (k, s) in enumerate(sorted(slices.items(), key=lambda kv: kv[1]["cases"][0][1])):
        c = s["first"]
        s["id"] = i
        d = os.path.join(work, "slice%d" % i)
        os.makedirs(d)
        s["init"] = os.path.join(d, "init.sf")
        r = c["first"]
        if "init" in r and c["init_key"] in inits:  # the same packing as another slice's
            s["init"] = inits[c["init_key"]]
            if s["init"] is None:
                s["failed"] = fails[c["init_key"]]
                s["cmd"], s["dir"] = r["run"], d
                continue
        elif "init" in r:
            p = subprocess.run(NICE + r["init"] + ["-o", s["init"]], stderr=subprocess.PIPE, text=True)
            if p.returncode != 0:  # the preset's own sf-init fails: no slice (write() says so)
                s["failed"] = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "sf-init failed"
                inits[c["init_key"]], fails[c["init_key"]] = None, s["failed"]
                log("no packing for %s: %s" % (s["cases"][0][1], s["failed"]))
                s["cmd"], s["dir"] = r["run"], d
                continue
            inits[c["init_key"]] = s["init"]
        else:
            s["init"] = r["init_copy"]
        n = int(frame_last(s["init"], "n")) if "init" in r else 3000
        if c["integrator"] == "verlet":
            b = max(VERLET_STEPS[1], int(VERLET_STEPS[0] + VERLET_WORK / n + 0.5))
            s["lengths"] = (["-n", str(VERLET_STEPS[0])], ["-n", str(b)])
        else:
            b = min(max(OD_STRAIN[1], OD_STRAIN[0] + OD_WORK / n), min(x["strain"] for x in
                    (presets[p][case] for p, case in s["cases"])))
            s["lengths"] = (["--strain", repr(OD_STRAIN[0])], ["--strain", "%.4g" % b])
        s["cmd"] = r["run"]
        s["dir"] = d
    order = sorted(slices.values(), key=lambda s: s["id"])
    for rep in range(REPEAT):
        for s in order:
            if "failed" in s:
                continue
            c = s["first"]
            d = s["dir"]
            base = s["cmd"] + ["-i", s["init"]]
            la, lb = s["lengths"]
            c0 = cpu(base + ["-n", "0"], os.path.join(d, "c0.sf"))
            ca = cpu(base + la, os.path.join(d, "a.sf"))
            cb = cpu(base + lb, os.path.join(d, "b.sf"))
            n = int(frame_last(os.path.join(d, "a.sf"), "n"))
            ga = float(frame_last(os.path.join(d, "a.sf"), "time")) * c["st"]
            gb = float(frame_last(os.path.join(d, "b.sf"), "time")) * c["st"]
            sa = int(frame_last(os.path.join(d, "a.sf"), "step"))
            sb = int(frame_last(os.path.join(d, "b.sf"), "step"))
            it = None
            if c["integrator"] == "overdamped":
                ia = frame_last(os.path.join(d, "a.sf"), "sf.run.solver_iterations_total")
                ib = frame_last(os.path.join(d, "b.sf"), "sf.run.solver_iterations_total")
                va = frame_last(os.path.join(d, "a.sf"), "sf.run.solver_solves")
                vb = frame_last(os.path.join(d, "b.sf"), "sf.run.solver_solves")
                if ia and ib and int(vb) > int(va):
                    it = (int(ib) - int(ia)) / (int(vb) - int(va))
            rho = (cb - ca) / (n * (gb - ga)) if cb > ca and gb > ga else float("nan")
            s["n"] = n
            s["res"].append({"c0": c0, "ca": ca, "cb": cb, "ga": ga, "gb": gb, "rho": rho, "it": it,
                             "steps_per_strain": (sb - sa) / (gb - ga)})
            log("repeat %d %s: N %d, C0 %.2f s, A %.2f s (strain %.4g), B %.2f s (strain %.4g), rho %.4g s/particle/strain"
                % (rep + 1, s["cases"][0][1], n, c0, ca, ga, cb, gb, rho))
        # the table after every repeat, so that a run stopped early leaves the repeats it finished
        load1 = open("/proc/loadavg").read().split()[:3]
        t_end = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        write(out_md, presets, slices, work, load0, load1, t_start, t_end, rep + 1)
    subprocess.run(["rm", "-rf", work])


def med(xs):
    xs = [x for x in xs if x == x]
    return statistics.median(xs) if xs else float("nan")


def run_cpu(c, res):
    """CPU s of one run of case c from one repeat's slice."""
    return res["ca"] + res["c0"] + res["rho"] * c["n"] * (c["strain"] - res["ga"])


def write(path, presets, slices, work, load0, load1, t_start, t_end, done):
    by_case = {}
    for s in slices.values():
        for p, case in s["cases"]:
            by_case[(p, case)] = s
    L = []
    w = L.append
    knobs = " ".join("%s=%s" % (k, shlex.quote(v)) for k, v in sorted(os.environ.items()) if k.startswith("SF_PRESET_"))
    w("# What a whole preset costs, extrapolated from slices")
    w("")
    w("Command: `%ssh tests/bench/preset-cost.sh` (`make bench-preset`), %s to %s;" % (knobs + " " if knobs else "", t_start, t_end))
    desc = subprocess.run(["git", "-C", TOP, "describe", "--always", "--dirty"], capture_output=True, text=True).stdout.strip()
    model = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    w("build %s. Machine: %s, %d cores (%s), shared with other users: load average %s before, %s after (1, 5, 15 min)."
      % (desc or "unknown", os.uname().nodename, os.cpu_count(), model, " ".join(load0), " ".join(load1)))
    w("Every slice under `%s`, one thread as the presets run (THREADS=1), CPU = user + sys (/usr/bin/time); %d repeats%s, all"
      % (" ".join(NICE), done, "" if done == REPEAT else " (of %d asked for: stopped early)" % REPEAT))
    w("slices in turn in each repeat; totals per repeat, median [min, max] over the repeats.")
    w("")
    w("How (tests/bench/preset_cost.py): the runs are what `make -n -f pipelines/paper.mk SIZE=... tables` prints (both stages")
    w("of every realization, with the preset's phi, box, strains, frame cadence, scene); the scenes are the ones make writes.")
    w("A *case* is one directory of realizations (hom/phi0.55, kol/L100-phi0.60, ...). Each case's slice runs its sampled-stage")
    w("sf-run command from its first realization's sf-init packing three times: 0 steps (C0), then strain a and b (overdamped:")
    w("a = %g, b = max(%g, a + %g / N), at most the case's strain; Verlet: a = %d steps, b = max(%d, a + %g / N) steps, its cost"
      % (OD_STRAIN[0], OD_STRAIN[1], OD_WORK, VERLET_STEPS[0], VERLET_STEPS[1], VERLET_WORK))
    w("per step being state-independent; the column 'slice' gives a and b):")
    w("")
    w("    rho_case  = (CPU(b) - CPU(a)) / (N (gamma_b - gamma_a))              [CPU s per particle per unit strain]")
    w("    CPU_run   = CPU(a) + C0 + rho_case N_case (S_case - gamma_a)          (S_case = equilibration + sampled strain)")
    w("    CPU_total = sum over cases of R_case CPU_run,case                     (R_case realizations)")
    w("")
    w("CPU(a) holds the start-up and the first gamma_a of equilibration from the packing, C0 the second stage's start-up;")
    w("gamma is the strain reached (time x ST). sf-init, sf-fluct, sf-bin, the fit and the figures are not counted (the .time")
    w("files of the pipelines, and so cpu.tsv, hold sf-run alone). Wall time on this machine = CPU / 2 at best (make -j2), and")
    w("never less than the longest single run.")
    w("")
    summary = []
    rows_of = {}
    for p, cases in presets.items():
        rows, totals = [], [0.0] * done
        ok = True
        notes = []
        for case, c in sorted(cases.items()):
            s = by_case.get((p, case))
            if s is None:
                ok = False
                continue
            if "failed" in s:
                # no packing for this case: the rates of the nearest phi of the same flow and box, N scaled with phi
                near = [(abs(float(x["phi"]) - float(c["phi"])), k, x) for k, x in cases.items()
                        if x["flow"] == c["flow"] and x["box"] == c["box"] and "failed" not in by_case.get((p, k), {"failed": 1})]
                if not near:
                    ok = False
                    continue
                _, k, x = min(near)
                s = dict(by_case[(p, k)])
                s["n"] = int(round(s["n"] * float(c["phi"]) / float(x["phi"])))
                s["note"] = "no packing (%s): the rates of %s, N scaled with phi" % (by_case[(p, case)]["failed"], k)
                notes.append("%s: %s." % (case, s["note"]))
            c["n"] = s["n"]
            per = [run_cpu(c, r) for r in s["res"]]
            for i, x in enumerate(per):
                totals[i] += c["realizations"] * x
            rows.append((case, c, s, per))
        tot = med(totals)
        w("## %s%s" % ("SIZE=" + p.replace(":", ", "), "" if ok else " (only the cases of SF_PRESET_CASES: a partial total)"))
        w("")
        ints = sorted({c["integrator"] for c in cases.values()})
        w("Integrator %s, ST %s; %d cases, %d runs." % (", ".join(ints), next(iter(cases.values()))["st"], len(cases),
                                                     sum(c["realizations"] for c in cases.values())))
        w("")
        w("| case | flow | phi | box [a] | N | R | strain (eq + run) | slice a, b | rho ms/particle/strain [min, max] | steps/strain | CG it/solve | CPU(a), C0 [s] | CPU per run [s] | case total [CPU h] | share |")
        w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for case, c, s, per in rows:
            rhos = [r["rho"] for r in s["res"]]
            its = [r["it"] for r in s["res"] if r["it"] is not None]
            sps = med([r["steps_per_strain"] for r in s["res"]])
            ctot = c["realizations"] * med(per) / 3600
            w("| %s%s | %s | %s | %s | %d | %d | %g + %g | %s | %.4g [%.4g, %.4g] | %.4g | %s | %.2f, %.2f | %.4g | %.3g | %.1f%% |"
              % (case, " (*)" if "note" in s else "", c["flow"], c["phi"], c["box"], c["n"], c["realizations"], c["eq_strain"], c["strain"] - c["eq_strain"],
                 "%s, %s%s" % (s["lengths"][0][1], s["lengths"][1][1], " steps" if s["lengths"][0][0] == "-n" else ""),
                 1e3 * med(rhos), 1e3 * min(rhos), 1e3 * max(rhos), sps, ("%.1f" % med(its)) if its else "-",
                 med([r["ca"] for r in s["res"]]), med([r["c0"] for r in s["res"]]), med(per), ctot,
                 100 * c["realizations"] * med(per) / tot if tot > 0 else float("nan")))
        longest = max(med(per) for _, _, _, per in rows) if rows else float("nan")
        w("")
        for note in notes:
            w("(*) " + note)
            w("")
        w("**Total: %.3g CPU h [%.3g, %.3g]** over the repeats; at best %.3g h of wall time on 2 cores (make -j2); the longest single"
          " run is %.3g CPU h." % (tot / 3600, min(totals) / 3600, max(totals) / 3600, tot / 7200, longest / 3600))
        w("")
        summary.append((p, tot, min(totals), max(totals), ok, ints))
        rows_of[p] = rows
    # the target
    w("## Target (issue 15 item 4): SIZE=paper with the default integrator, <= %g CPU h (<= %g h wall on 2 cores)" % (TARGET_CPU_H, TARGET_CPU_H / 2))
    w("")
    for p, tot, lo, hi, ok, ints in summary:
        if p.startswith("paper"):
            w("- SIZE=%s (%s): %.3g CPU h [%.3g, %.3g]: %s%s." % (
                p.replace(":", ", "), "/".join(ints), tot / 3600, lo / 3600, hi / 3600,
                "**met**" if hi / 3600 <= TARGET_CPU_H else "**not met**",
                "" if hi / 3600 <= TARGET_CPU_H else " (%.3gx over)" % (tot / 3600 / TARGET_CPU_H)))
    w("")
    # the cross-check against the real production study
    prod = [p for p in presets if p.split(":")[0] == "production"]
    if prod and os.path.exists(PRODUCTION_CPU):
        p = prod[0]
        rows = {case: (c, per) for case, c, s, per in rows_of[p]}
        w("## Cross-check: the real production study (pipelines/results/production/cpu.tsv)")
        w("")
        w("cpu.tsv holds the measured sf-run CPU (user + sys, both stages) of the 86 runs of the committed study (tools of commit")
        w("2b9beeb, run in 2026-12 on this machine under its load then); the study ran L_y 50 and 100 only (no L_y 200 case), L_y 50")
        w("with 2 realizations. Extrapolated here: this build's rate for each of those cases times cpu.tsv's realizations.")
        w("")
        w("| case | R | measured CPU s | extrapolated CPU s [min, max] | extrapolated / measured |")
        w("|---|---|---|---|---|")
        tm, te = 0.0, [0.0] * done
        missing = []
        for line in open(PRODUCTION_CPU):
            f = line.rstrip("\n").split("\t")
            if f[0] == "case" or len(f) < 4:
                continue
            case, R, cpu_s = f[0], int(f[1]), float(f[3])
            if case not in rows:
                missing.append(case)
                continue
            c, per = rows[case]
            ex = [R * x for x in per]
            tm += cpu_s
            for i, x in enumerate(ex):
                te[i] += x
            w("| %s | %d | %.0f | %.0f [%.0f, %.0f] | %.2f |" % (case, R, cpu_s, med(ex), min(ex), max(ex), med(ex) / cpu_s))
        w("")
        if missing:
            w("Not extrapolated (not in the preset's cases here): %s." % ", ".join(missing))
            w("")
        w("**Measured %.2f CPU h; extrapolated %.2f CPU h [%.2f, %.2f]: ratio %.2f [%.2f, %.2f].**"
          % (tm / 3600, med(te) / 3600, min(te) / 3600, max(te) / 3600, med(te) / tm, min(te) / tm, max(te) / tm))
        w("")
    tmp = path + ".tmp.%d" % os.getpid()
    with open(tmp, "w") as f:
        f.write("\n".join(L) + "\n")
    os.replace(tmp, path)
    log("wrote", path)


if __name__ == "__main__":
    main()
