# Frames written as a LAMMPS dump (-o FILE.lammpstrj) and as extended XYZ
# (-o FILE.xyz) open in the readers this machine has: sf's own dump reader
# (every field back, stress as its symmetric part), MDAnalysis (LAMMPSDUMP and
# XYZ), ASE (extxyz: cell, time, radius, velocity, stress) and LAMMPS itself
# (read_dump into a data file sf's frame made, written back by write_dump).
# Readers that are absent are skipped with a note; gzip'd names are gzip'd.
set -e
export OMP_NUM_THREADS=1 SF_HISTORY_TIME=2000-01-01T00:00:00Z
printf '%s\n' 'flow kolmogorov' '  amplitude 0.1' 'integrator overdamped' 'effect contact' '  stiffness 1e4' \
    'effect lubrication' 'effect lubrication_tangential' 'effect drag' > kol.scene
sf-init -q --phi 0.5 --box 7,14,7 --seed 2 --flow kolmogorov --amplitude 0.1 \
  | sf-run -q -j 1 --strain 0.02 --every-strain 0.01 kol.scene | sf-fluct -q > kol.sf
printf '%s\n' 'flow shear' '  shear_rate 0.1' 'integrator verlet' 'effect contact' '  stiffness 1e4' 'effect lubrication' 'effect drag' > le.scene
sf-init -q -b 8,8,8 -p 0.3 --shear-rate 0.1 | sf-run -q -j 1 -n 20 --every 10 le.scene > le.sf
for f in kol le; do
    sf-fluct -q $f.sf > $f-ref.sf
    sf-fluct -q -o $f.lammpstrj $f.sf
    sf-fluct -q -o $f.xyz $f.sf
done
sf-fluct -q -o kol.xyz.gz kol.sf
sf-fluct -q -o kol.dump.gz kol.sf
[ "$(head -c 2 kol.xyz.gz | od -An -tx1 | tr -d ' ')" = 1f8b ]
zcat kol.xyz.gz | cmp - kol.xyz && zcat kol.dump.gz | cmp - kol.lammpstrj
head -n 1 kol.lammpstrj | grep -qx 'ITEM: TIMESTEP'
grep -q 'ITEM: BOX BOUNDS xy xz yz pp pp pp' le.lammpstrj
# sf reads its dumps back
for f in kol le; do sf-fluct -q $f.lammpstrj > $f-back.sf; done
"$SF_PYTHON" - "$SF_TOP/python" <<'PY'
import sys, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, sys.argv[1])
import numpy as np
import sfio
refs = {name: sfio.read_frames(name + "-ref.sf") for name in ("kol", "le")}


def pairs(frames_of):
    """(name, frame the reader saw, sf's frame) for both trajectories, same frame count"""
    for name, ref in refs.items():
        got = list(frames_of(name))
        assert len(got) == len(ref), (name, len(got), len(ref))
        for g, r in zip(got, ref):
            yield name, g, r


for name, ref in refs.items():
    back = sfio.read_frames(name + "-back.sf")
    assert len(ref) == len(back) >= 2, name
    for a, b in zip(ref, back):
        # a tilted box goes through LAMMPS's bounding box (lo + min(0, xy), hi + max(0, xy)): the last bit may go
        assert a.step == b.step and np.allclose(a.box, b.box, rtol=1e-15, atol=0) and a.boundary == b.boundary, name
        assert abs(a.le_offset - b.le_offset) <= 1e-15 * a.box[0], (name, a.le_offset, b.le_offset)
        for k in ("position", "velocity", "radius", "species", "delta_u"):
            assert np.array_equal(a[k], b[k]), (name, k)
        assert np.array_equal(a["id"] + 1, b["id"]), name        # LAMMPS ids start at 1
        if "angular_velocity" in a.fields:
            assert np.array_equal(a["angular_velocity"], b["angular_velocity"]), name
        s = a["stress"].reshape(-1, 3, 3)
        assert np.allclose(b["stress"].reshape(-1, 3, 3), (s + s.transpose(0, 2, 1)) / 2, rtol=1e-15, atol=1e-300), name
print("sf reader ok")
try:
    import MDAnalysis as mda
except ImportError as e:
    print("SKIP MDAnalysis: module absent (%s)" % e)
else:
    for name, ts, r in pairs(lambda n: [ts.copy() for ts in mda.Universe(n + ".lammpstrj", format="LAMMPSDUMP").trajectory]):
        assert np.allclose(ts.positions, r["position"], atol=1e-5), name  # float32
        assert np.allclose(ts.velocities, r["velocity"], atol=1e-6), name
        assert np.allclose(ts.dimensions[:3], r.box) and ts.data["step"] == r.step, name
    for name, ts, r in pairs(lambda n: [ts.copy() for ts in mda.Universe(n + ".xyz", format="XYZ").trajectory]):
        assert np.allclose(ts.positions, r["position"], atol=1e-5), name
    print("MDAnalysis ok")
try:
    import ase.io
except ImportError as e:
    print("SKIP ASE: module absent (%s)" % e)
else:
    for name, at, r in pairs(lambda n: ase.io.read(n + ".xyz", index=":", format="extxyz")):
        assert np.array_equal(at.positions, r["position"]), name
        assert np.array_equal(at.cell.lengths(), r.box) and at.info["Time"] == r.time, name
        assert np.array_equal(at.arrays["radius"], r["radius"]) and np.array_equal(at.arrays["velocity"], r["velocity"])
        assert np.array_equal(at.arrays["stress"], r["stress"]) and np.array_equal(at.arrays["sf_species"], r["species"])
        assert at.info["boundary"] == r.boundary
    print("ASE ok")
PY
# LAMMPS's own reader: a data file of the first Kolmogorov frame, read_dump of the
# last one, write_dump back
if ! command -v lmp > /dev/null 2>&1; then echo "SKIP LAMMPS: lmp absent"; echo ok; exit 0; fi
"$SF_PYTHON" - "$SF_TOP/python" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
import sfio
f = sfio.read_frames("kol-ref.sf")[0]
with open("kol.data", "w") as out:
    out.write("sf frame\n\n%d atoms\n2 atom types\n\n" % f.n)
    out.write("0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n\nAtoms # sphere\n\n" % tuple(f.box))
    for i in range(f.n):
        x = f["position"][i]
        out.write("%d %d %.17g 1 %.17g %.17g %.17g\n" % (f["id"][i] + 1, f["species"][i] + 1, 2 * f["radius"][i], *x))
PY
step=$(awk '/ITEM: TIMESTEP/{getline; s=$1} END{print s}' kol.lammpstrj)
cat > in.read <<EOF2
units lj
atom_style sphere
boundary p p p
read_data kol.data
read_dump kol.lammpstrj $step x y z vx vy vz box yes replace yes
write_dump all custom lmp.dump id x y z vx vy vz modify format float %.17g sort id
EOF2
lmp -in in.read -log none -screen none || { echo "lmp failed"; exit 1; }
"$SF_PYTHON" - "$SF_TOP/python" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import sfio
r = sfio.read_frames("kol-ref.sf")[-1]
rows = [l.split() for l in open("lmp.dump").read().split("ITEM: ATOMS")[1].splitlines()[1:] if l.strip()]
a = np.array(rows, dtype=float)
assert len(a) == r.n
assert np.array_equal(a[:, 0].astype(int), r["id"] + 1)
assert np.allclose(a[:, 1:4], r["position"], rtol=0, atol=1e-12)   # LAMMPS may wrap at the box edge
assert np.array_equal(a[:, 4:7], r["velocity"])
print("LAMMPS read_dump ok")
PY
echo ok
