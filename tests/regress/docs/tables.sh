# Every kind of table (homogeneous and Kolmogorov profiles, the collapse
# table, predictions with and without bands) loads with the one line of
# README.md for pandas.read_csv and for numpy.genfromtxt exactly as written
# there, giving the column names of the first line and every value the C
# writer wrote (nan where undefined); the .h5 form holds the same numbers;
# the tools read version-1 tables ('# columns', '-') as before.
set -e
export OMP_NUM_THREADS=1
F=$SF_FIXTURES/fit
sf-init -q -b 8,12,8 -p 0.3 --shear-rate 0.25 -o s.sf
sf-bin -q -w 2 -o hom.tsv s.sf s.sf
sf-bin -q -w 2 -o hom.h5 s.sf s.sf
printf '%s\n' 'flow kolmogorov' '  amplitude 0.1' 'integrator overdamped' 'effect contact' '  stiffness 1e4' \
    'effect lubrication' 'effect drag' > kol.scene
sf-init -q --phi 0.57 --box 7,14,7 --seed 2 --flow kolmogorov --amplitude 0.1 \
  | sf-run -q -j 1 --strain 0.05 --every-strain 0.01 kol.scene | sf-fluct -q > kol.sf
sf-bin -q -o kol.tsv kol.sf
grep -q '	nan' kol.tsv || { echo "the Kolmogorov profile has no undefined value to test"; exit 1; }
sf-fit -q --fit 1,2,3 -o law.txt -c collapse.tsv "$F/exact-hom.tsv" "$F/exact-inhom.tsv"
sf-fit -q --fit 1,2,3 -o /dev/null -c collapse.h5 "$F/exact-hom.tsv" "$F/exact-inhom.tsv"
sf-predict -q --Ly 20 --phi 0.57 --least-squares -o pred.tsv
sf-predict -q --Ly 20 --phi 0.57 --least-squares -o pred.h5
sf-predict -q --Ly 20 --phi 0.57 --least-squares --law law.txt --bands 4 -o bands.tsv
head -n 1 bands.tsv | grep -q 'phi_lo'
# the two loading lines, as README.md has them
awk '/^## Loading the results/{p=1} p&&/^```python/{c=1;next} c&&/^```/{exit} c' "$SF_TOP/README.md" > load.py
grep -q 'pandas.read_csv("profile.tsv", sep="\\t", comment="#", float_precision="round_trip")' load.py
grep -q 'numpy.genfromtxt("profile.tsv", delimiter="\\t", names=True)' load.py
"$SF_PYTHON" - hom kol collapse pred bands <<'PY'
import math, sys
import h5py
src = open("load.py").read()
imports = [l for l in src.splitlines() if l.startswith("import")]
try:
    import pandas  # noqa: F401
except ImportError as e:
    print("SKIP pandas: module absent (%s); numpy only" % e)
    imports = [l.replace("pandas, ", "") for l in imports]
    pandas = None
pd_line = [l for l in src.splitlines() if "read_csv" in l][0]
np_line = [l for l in src.splitlines() if "genfromtxt" in l][0]
for kind in sys.argv[1:]:
    path = kind + ".tsv"
    lines = open(path).read().splitlines()
    names = lines[0].split("\t")
    rows = [[float(v) for v in l.split("\t")] for l in lines[1:] if not l.startswith("#")]
    assert rows and all(len(r) == len(names) for r in rows), kind
    env = {}
    exec("\n".join(imports), env)
    if pandas:
        exec(pd_line.replace("profile.tsv", path), env)
        df = env["profile"]
        assert list(df.columns) == names, (kind, list(df.columns)[:3], names[:3])
        assert df.shape == (len(rows), len(names)), (kind, df.shape)
    exec(np_line.replace("profile.tsv", path), env)
    a = env["profile"]
    assert a.dtype.names == tuple(names), kind
    assert len(a) == len(rows), kind
    nan = 0
    for i, r in enumerate(rows):
        for j, (n, v) in enumerate(zip(names, r)):
            q = a[n][i]
            p = df[n].iloc[i] if pandas else q
            if math.isnan(v):
                assert math.isnan(p) and math.isnan(q), (kind, n, i)
                nan += 1
            else:
                assert p == v and q == v, (kind, n, i, v, p, q)
    if kind == "kol":
        assert nan > 0
    # the HDF5 form holds the same numbers, columns in the same order
    try:
        f = h5py.File(kind + ".h5", "r")
    except OSError:
        continue
    g = f[{"hom": "profile", "collapse": "collapse", "pred": "prediction"}[kind]]
    cols = [c.decode() if isinstance(c, bytes) else c for c in g.attrs["columns"]]
    assert cols == names, (kind, cols[:3])
    for j, n in enumerate(names):
        h = g[n][:]
        for i, r in enumerate(rows):
            assert (math.isnan(r[j]) and math.isnan(h[i])) or h[i] == r[j], (kind, n, i)
    u = g[names[0]].attrs["unit"]
    assert (u.decode() if isinstance(u, bytes) else u) == [l for l in lines if l.startswith("# units\t")][0].split("\t")[1]
print("python ok")
PY
# version 1 of the same profile (a '# columns' line, '-' undefined) reads the same,
# and so does the HDF5 form: the comparison sf-predict makes is identical
awk -F'\t' 'NR == 1 {names = $0; next} /^# sf-table/ {print "# sf-table 1"; print "# columns\t" names; next}
    /^#/ {print; next} {gsub(/nan/, "-"); print}' kol.tsv > kol-v1.tsv
grep -q '^# columns	y	N	' kol-v1.tsv && grep -q '	-	' kol-v1.tsv
sf-bin -q -o kol.h5 kol.sf
for t in kol.tsv kol-v1.tsv kol.h5; do
    sf-predict -q --least-squares --compare $t -o c-$t.tsv
    grep '^# compare_' c-$t.tsv > cmp-$t.txt
done
cmp cmp-kol.tsv.txt cmp-kol-v1.tsv.txt && cmp cmp-kol.tsv.txt cmp-kol.h5.txt
# -o x.h5 really is HDF5, and --derive-forcing (a two-column text file) refuses it
[ "$(head -c 4 pred.h5 | od -An -c | tr -d ' ')" = '211HDF' ]
if sf-predict -q --formulation paper --Ly 14 --derive-forcing kol.tsv -o f.h5 2> err.txt; then exit 1; fi
grep -q 'derive-forcing: writes a two-column text file' err.txt && [ ! -e f.h5 ]
echo ok
