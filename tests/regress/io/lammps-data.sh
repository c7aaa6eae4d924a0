# LAMMPS data files (atom_style sphere) written by Debian's lmp (write_data;
# tests/fixtures/lammps/in.data, and again here when lmp is present) read as
# one frame equal to lmp's own dump of the same state: ids, species, radii,
# velocities, angular velocities exactly, positions to the last bits (a tilted
# box wraps), the xy tilt as the Lees-Edwards offset, the step from the title.
# --dt gives dumps without ITEM: TIME their time; --skip-strain refuses them
# without it. A data file of another atom_style is refused by name.
set -e
export OMP_NUM_THREADS=1
F=$SF_FIXTURES/lammps
cp "$F"/ortho.data "$F"/tri.data "$F"/ortho-data.dump "$F"/tri-data.dump .
if command -v lmp > /dev/null 2>&1; then
    mkdir live && (cd live && lmp -in "$F/in.data" -log none -screen none) || { echo "lmp failed"; exit 1; }
    sets="ortho tri live/ortho live/tri"
else
    echo "SKIP lmp absent: the fixtures only"
    sets="ortho tri"
fi
for s in $sets; do
    sf-fluct -q $s.data -o $s-data.sf
    sf-fluct -q $s-data.dump -o $s-dump.sf
done
"$SF_PYTHON" - "$SF_TOP/python" $sets <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import sfio
for s in sys.argv[2:]:
    (a,), (b,) = sfio.read_frames(s + "-data.sf"), sfio.read_frames(s + "-dump.sf")
    assert a.step == b.step > 0 and np.array_equal(a.box, b.box) and a.boundary == b.boundary, s
    assert a.le_offset == b.le_offset and (a.boundary == "lees-edwards") == s.endswith("tri"), s
    for k in ("id", "species", "radius", "velocity", "angular_velocity"):
        assert np.array_equal(a[k], b[k]), (s, k)
    d = np.abs(a["position"] - b["position"])
    d = np.minimum(d, a.box - d)          # the same point across the periodic edge
    assert d.max() < 1e-13, (s, d.max())
    assert a.meta("sf.lammps_data") == "atom_style sphere"
print("data files ok")
PY
# --dt: time = step x dt for dumps without ITEM: TIME; --skip-strain needs it
sf-fluct -q --dt 0.0005 ortho-data.dump -o dt.sf
"$SF_PYTHON" -c "import sys; sys.path.insert(0, '$SF_TOP/python'); import sfio
f = sfio.read_frames('dt.sf')[0]; assert f.time == f.step * 0.0005 and float(f.meta('sf.lammps_dt')) == 0.0005, f.time"
printf '%s\n' 'flow shear' '  shear_rate 2' 'integrator verlet' 'effect contact' 'effect drag' > shear.scene
if sf-bin -q --scene shear.scene --skip-strain 0.01 -n 1 ortho-data.dump -o x.tsv 2> err.txt; then exit 1; else st=$?; fi
[ "$st" -eq 2 ] && grep -q 'skip-strain: .*without ITEM: TIME; give --dt' err.txt
sf-bin -q --scene shear.scene --skip-strain 0.01 --dt 0.0005 -n 1 "$F/ortho.dump" -o kept.tsv
grep -q '^# frames 3$' kept.tsv        # steps 250, 500, 750 at dt 0.0005 and rate 2: strains 0.25, 0.5, 0.75
if sf-bin -q --scene shear.scene --skip-strain 0.3 --dt 0.0005 -n 1 "$F/ortho.dump" -o k2.tsv; then
    grep -q '^# frames 2$' k2.tsv
fi
# another atom_style, a short Atoms section
sed 's/^Atoms # sphere/Atoms # atomic/' ortho.data > atomic.data
if sf-fluct -q atomic.data -o a.sf 2> err.txt; then exit 1; fi
grep -q "atomic.data:.*Atoms section of style 'atomic': sf reads atom_style sphere only" err.txt
sed 's/^24 atoms/25 atoms/' ortho.data > short.data
if sf-fluct -q short.data -o a.sf 2> err.txt; then exit 1; fi
grep -q "short.data: the header says 25 atoms, the Atoms section has 24" err.txt
echo ok
