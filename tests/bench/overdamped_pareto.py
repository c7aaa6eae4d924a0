"""Accuracy against cost of the overdamped integrator, from the tables that
tests/bench/overdamped.sh writes: one TSV row per setting with
    N  phi  setting  steps_per_strain  cpu_s_per_strain  err  err_pm
where err = max(|err mu|, |err P|) in percent and err_pm the +- of that one.
Rows: every setting of the *-default.md tables, and the heun rows of the
*-heun.md step study (their euler and Verlet rows come from another build).
The reference and Verlet rows are left out (Verlet's difference is inertia,
not an integration error).
usage: overdamped_pareto.py TABLE.md ... > rows.tsv"""
import re
import sys

NUM = r"([-+]?[0-9.]+(?:e[-+]?[0-9]+)?)"


def rows(path):
    text = open(path).read()
    m = re.search(r"N = (\d+), phi = ([0-9.]+)", text)
    if not m:
        return
    n, phi = m.group(1), m.group(2)
    study = path.endswith("-heun.md")
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("| setting") or "verlet" in line:
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        setting = cells[0]
        if "ref" in cells[-1] or (study and not setting.startswith("heun")):
            continue
        em = re.match(NUM + r" ± " + NUM, cells[-2])
        ep = re.match(NUM + r" ± " + NUM, cells[-1])
        cpu = re.match(NUM, cells[3])
        if not (em and ep and cpu):
            continue
        a, b = abs(float(em.group(1))), abs(float(ep.group(1)))
        err, pm = (a, em.group(2)) if a >= b else (b, ep.group(2))
        yield n, phi, setting.replace(" ", ":"), cells[2], cpu.group(1), "%.3g" % err, pm


def main():
    print("N\tphi\tsetting\tsteps_per_strain\tcpu_s_per_strain\terr_percent\terr_pm")
    for path in sys.argv[1:]:
        for r in rows(path):
            print("\t".join(r))


main()
