# H5MD files of older sf, whose per-frame text (sf_boundary, sf_meta, scene,
# history) is variable-length strings in the HDF5 global heap
# (tests/fixtures/h5md, written by sf at 262af09), read as before: the same
# frames as that run's stream, in C and in sfio.py, and the same as those
# frames written now (text as rows of bytes; written by sf-fluct from the
# stream, as a new sf-run would stamp its own knobs, such as sort_every). Then the file torn the way a
# writer killed inside a flush left one we found: the collection that the
# last frames' strings are in, its free-space object reading 0 bytes, on
# which HDF5 1.10 spins for ever. sf reads the frames before it, warns, and
# continues from the last; every read runs under timeout.
set -e
export OMP_NUM_THREADS=1
fx="$SF_FIXTURES/h5md"
cmp="$SF_PYTHON $SF_TOP/tests/regress/io/framecmp.py"
t="timeout -s KILL 10"
gzip -dc "$fx/vlen-262af09.h5.gz" > old.h5
printf 'flow shear\n  shear_rate 0.05\nintegrator verlet\neffect contact\neffect lubrication\neffect drag\n' > s.scene
sf-fluct -q -e 1 "$fx/vlen-262af09.sf.gz" -o new.h5
# the text is rows of bytes now, marked as such
h5dump -H -d /observables/sf_meta/value new.h5 | grep -q 'H5T_STD_U8LE'
h5dump -A -d /observables/sf_meta/value new.h5 | grep -q 'sf_text'
h5dump -H -d /observables/sf_meta/value old.h5 | grep -q 'H5T_VARIABLE'
# C: the old file, the new one and the stream give the same frames
$t sf-fluct -q -e 1 "$fx/vlen-262af09.sf.gz" > ref.sf
$t sf-fluct -q -e 1 old.h5 > old.sf
$t sf-fluct -q -e 1 new.h5 > new.sf
[ "$($cmp laststep old.sf)" = 40 ] && [ "$($cmp laststep new.sf)" = 40 ]
$cmp same ref.sf old.sf
$cmp same ref.sf new.sf
$cmp same old.sf ref.sf
# sfio.py: both layouts alike (the history aside): the old file as the
# stream it was written beside, the new one as the frames it was written from
# (new.h5 adds sf-fluct's field and keys: the rest must agree)
"$SF_PYTHON" - <<'PY'
import os, sys
import numpy as np
sys.path.insert(0, os.path.join(os.environ["SF_TOP"], "python"))
import sfio
old, new = list(sfio.frames("old.h5", raw=True)), list(sfio.frames("new.h5", raw=True))
assert len(old) == len(new) > 1, (len(old), len(new))
for a, b in zip(old, new):
    keys = [k for k in a if k not in ("history", "fields", "order", "units") and not k.startswith("sf.fluct")]
    assert all(a[k] == b.get(k) for k in keys), [k for k in keys if a[k] != b.get(k)]
    assert a["scene"] and "flow shear" in a["scene"]
    for f in a["fields"]:
        assert np.array_equal(np.asarray(a["fields"][f]), np.asarray(b["fields"][f])), f
PY
# the torn heap
"$SF_PYTHON" - <<'PY'
import h5py, struct, shutil
shutil.copy("old.h5", "torn.h5")
with h5py.File("torn.h5", "r") as f:
    d = f["observables/sf_meta/value"]
    raw = d.id.read_direct_chunk((0,))[1]
    addr = struct.unpack_from("<IQI", raw, 16 * (d.shape[0] - 1))[1]  # the last frame's heap ID: length, address, index
b = bytearray(open("torn.h5", "rb").read())
assert b[addr:addr + 4] == b"GCOL"
end = addr + struct.unpack_from("<Q", b, addr + 8)[0]
p = addr + 16
while p + 16 <= end:
    idx, size = struct.unpack_from("<H", b, p)[0], struct.unpack_from("<Q", b, p + 8)[0]
    if idx == 0:
        break
    p += 16 + (size + 7) // 8 * 8
assert idx == 0, "no free space in the collection"
struct.pack_into("<Q", b, p + 8, 0)
open("torn.h5", "wb").write(bytes(b))
PY
rc=0
timeout -s KILL 5 h5dump -d /observables/sf_meta/value torn.h5 > /dev/null 2>&1 || rc=$?
[ $rc -eq 137 ] || echo "SKIP h5dump does not hang on the torn heap (exit $rc): this HDF5 may not have the bug"
rc=0
$t sf-fluct -e 1 torn.h5 > torn.sf 2> err || rc=$?
[ $rc -ne 137 ] || { echo "sf-fluct hangs on the torn heap" >&2; exit 1; }
[ $rc -eq 0 ] || { cat err >&2; exit 1; }
grep -q "frames 1 to 3 are incomplete" err || { cat err >&2; exit 1; }
[ "$($cmp laststep torn.sf)" = 10 ]
$cmp same ref.sf torn.sf
$t sf-run -q -j 1 -n 30 -e 10 -i torn.h5 -o resumed.sf 2> err || { cat err >&2; exit 1; }
# to the same step; not bit for bit: the frames predate sort_every, so their
# scene is not the resolved scene of today's sf-run, which then recomputes the
# forces instead of taking the frame's
[ "$($cmp laststep resumed.sf)" = 40 ]
echo ok
