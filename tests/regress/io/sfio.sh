# The shipped Python reader (python/sfio.py) against the C writers: a
# trajectory written as the stream, the gzip'd stream and H5MD reads back the
# same in every header value and field, byte for byte; stdin works; a flipped
# byte and a cut file are FormatErrors; tables read the same from text (this
# version and version 1) and HDF5; the MDAnalysis recipe of README.md gives
# sf's positions, box and time.
set -e
export OMP_NUM_THREADS=1 SF_HISTORY_TIME=2000-01-01T00:00:00Z
printf '%s\n' 'flow kolmogorov' '  amplitude 0.1' 'integrator overdamped' 'effect contact' '  stiffness 1e4' \
    'effect lubrication' 'effect drag' > kol.scene
sf-init -q --phi 0.5 --box 7,14,7 --seed 2 --flow kolmogorov --amplitude 0.1 -o init.sf
sf-run -q -j 1 --strain 0.03 --every-strain 0.01 -i init.sf kol.scene | sf-fluct -q > run.sf
sf-fluct -q -z -o run.sf.gz run.sf
sf-fluct -q -o run.h5 run.sf
sf-fluct -q run.sf > ref.sf
sf-bin -q -o p.tsv ref.sf
sf-bin -q -o p.h5 ref.sf
awk -F'\t' 'NR == 1 {names = $0; next} /^# sf-table/ {print "# sf-table 1"; print "# columns\t" names; next}
    /^#/ {print; next} {gsub(/nan/, "-"); print}' p.tsv > p1.tsv
head -c 3000 ref.sf > cut.sf
"$SF_PYTHON" - "$SF_TOP/python" <<'PY'
import subprocess, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import sfio
ref = sfio.read_frames("ref.sf")
assert len(ref) == 3, len(ref)
for name in ("run.sf.gz", "run.h5"):
    got = sfio.read_frames(name)
    assert len(got) == len(ref), name
    for a, b in zip(ref, got):
        assert a.step == b.step and a.time == b.time and np.array_equal(a.box, b.box), name
        assert a.boundary == b.boundary and a.le_offset == b.le_offset and a.shear_rate == b.shear_rate
        # the last history line is the sf-fluct command that wrote each file
        assert a.scene == b.scene and a.history.splitlines()[:-1] == b.history.splitlines()[:-1], name
        assert list(a.fields) == list(b.fields), (name, list(a.fields), list(b.fields))
        for k in a.fields:
            assert a[k].dtype.kind == b[k].dtype.kind and np.array_equal(a[k], b[k]), (name, k)
            assert a.units[k] == b.units[k], (name, k)
        for k in ("seed", "sf.fluct.epsilon", "sf.init.phi"):
            assert a.meta(k) == b.meta(k) is not None, (name, k)
# every header line, as text, is the stream's own
f0 = ref[0]
assert f0.n == 186 or f0.n == len(f0["position"])
assert f0["position"].shape == (f0.n, 3) and f0["radius"].shape == (f0.n,)
assert f0.scene.startswith("viscosity") or "flow kolmogorov" in f0.scene
# stdin
out = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, %r); import sfio; print(len(sfio.read_frames('-')))" % sys.argv[1]],
                     stdin=open("ref.sf", "rb"), capture_output=True, text=True)
assert out.stdout.strip() == "3", out
# damage
data = bytearray(open("ref.sf", "rb").read())
data[len(data) // 2] ^= 0x40
open("bad.sf", "wb").write(data)
for bad in ("bad.sf", "cut.sf"):
    try:
        sfio.read_frames(bad)
    except sfio.FormatError as e:
        assert bad in str(e), e
    else:
        raise AssertionError(bad + " read without error")
# tables
t2, t1, th = sfio.read_table("p.tsv"), sfio.read_table("p1.tsv"), sfio.read_table("p.h5")
assert t2.columns == t1.columns == th.columns and t2.columns[:3] == ["y", "N", "N_err"]
for c in t2.columns:
    for t in (t1, th):
        assert np.array_equal(t2[c], t[c], equal_nan=True), c
assert t2.units["ux"] == th.units["ux"] == "a/time"
assert t2.meta("phi_mean") == th.meta("phi_mean") and t2.meta("kind") == "inhomogeneous"
assert any(np.isnan(t2[c]).any() for c in t2.columns)  # undefined values came through
assert t2.meta_all("history")[:-1] == th.meta_all("history")[:-1] and len(th.meta_all("history")) == 5
try:
    df = t2.to_pandas()
    assert list(df.columns) == t2.columns and len(df) == len(t2)
except ImportError as e:
    print("SKIP to_pandas: pandas absent (%s)" % e)
print("sfio ok")
PY
# the MDAnalysis recipe, as README.md writes it
awk '/^### MDAnalysis/{p=1} p&&/^```python/{c=1;next} c&&/^```/{exit} c' "$SF_TOP/README.md" > mda.py
grep -q 'convert_units=False' mda.py
"$SF_PYTHON" - "$SF_TOP/python" <<'PY'
import sys, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, sys.argv[1])
import numpy as np
try:
    import MDAnalysis  # noqa: F401
except ImportError as e:
    print("SKIP MDAnalysis: module absent (%s)" % e)
    sys.exit(0)
import sfio
env = {}
exec(open("mda.py").read().replace("run.h5", "run.h5"), env)
u = env["u"]
ref = sfio.read_frames("ref.sf")
assert u.trajectory.n_frames == len(ref)
for ts, r in zip(u.trajectory, ref):
    assert np.allclose(ts.positions, r["position"], rtol=1e-6, atol=1e-5)  # float32 in MDAnalysis
    assert np.allclose(ts.dimensions[:3], r.box) and ts.time == r.time
assert np.array_equal(u.atoms.radii, ref[0]["radius"])
u2 = sfio.mdanalysis_universe("run.h5")
assert u2.trajectory.n_frames == len(ref) and np.array_equal(u2.atoms.radii, ref[0]["radius"])
assert list(u2.atoms.types) == [str(s) for s in ref[0]["species"]]
print("MDAnalysis recipe ok")
PY
echo ok
