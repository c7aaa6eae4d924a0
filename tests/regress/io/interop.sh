# H5MD files sf writes open in real readers: h5dump, h5py and MDAnalysis's
# H5MD reader see the positions, box and time that the stream holds.
# Frames: three sf-init boxes (same N, different box) and the four frames
# of the LAMMPS triclinic fixture (time and Lees–Edwards offset vary).
set -e
export SF_HISTORY_TIME=2000-01-01T00:00:00Z
for phi in 0.30 0.35 0.40; do sf-init -q --count 60 --phi $phi --seed 3; done > three.sf
sf-fluct -q three.sf > three-ref.sf
sf-fluct -q -o three.h5 three.sf
sf-fluct -q "$SF_FIXTURES/lammps/tri.dump" > tri-ref.sf
sf-fluct -q -o tri.h5 "$SF_FIXTURES/lammps/tri.dump"
for f in three tri; do
    h5dump -H $f.h5 > $f.h5dump
    grep -q 'GROUP "h5md"' $f.h5dump
    grep -q 'DATASET "value"' $f.h5dump
done
h5dump -a /h5md/version three.h5 | grep -q '(0): 1, 1'
cat > check.py <<'PY'
import sys, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, sys.argv[1])
import numpy as np
import h5py
import sfio
for name in ("three", "tri"):
    ref = list(sfio.frames(name + "-ref.sf"))
    with h5py.File(name + ".h5", "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["h5md/creator"].attrs["name"] in (b"sf", "sf")
        pos = f["particles/all/position/value"]
        assert pos.shape == (len(ref), len(ref[0]["fields"]["position"]), 3), pos.shape
        assert pos.chunks == (1,) + pos.shape[1:], pos.chunks
        edges = f["particles/all/box/edges/value"]
        for k, r in enumerate(ref):
            assert np.array_equal(pos[k], r["fields"]["position"])
            assert np.array_equal(np.diag(edges[k]), r["box"])
            assert f["particles/all/position/time"][k] == r["time"]
            assert f["particles/all/position/step"][k] == r["step"]
            assert np.array_equal(f["particles/all/delta_u/value"][k], r["fields"]["delta_u"])
            assert float(f["observables/sf_le_offset/value"][k]) == float(r["le_offset"])
    print("h5py ok:", name, len(ref), "frames")
try:
    from MDAnalysis.coordinates.H5MD import H5MDReader
except ImportError as e:
    print("SKIP MDAnalysis: module absent (%s)" % e)
    sys.exit(0)
for name in ("three", "tri"):
    ref = list(sfio.frames(name + "-ref.sf"))
    rd = H5MDReader(name + ".h5", convert_units=False)
    assert rd.n_frames == len(ref)
    for k, ts in enumerate(rd):
        r = ref[k]
        assert np.allclose(ts.positions, r["fields"]["position"], rtol=1e-6, atol=1e-5)  # float32 in MDAnalysis
        assert np.allclose(ts.dimensions[:3], r["box"], rtol=1e-6) and np.allclose(ts.dimensions[3:], 90)
        assert ts.time == r["time"], (ts.time, r["time"])
        assert ts.data["step"] == r["step"]
    rd.close()
    print("MDAnalysis ok:", name)
PY
"$SF_PYTHON" check.py "$SF_TOP/python"
