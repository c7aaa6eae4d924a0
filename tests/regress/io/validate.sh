# One validation of every frame every tool reads: hostile frames in any
# format (well-formed streams with valid trailers, LAMMPS dumps, H5MD files)
# are refused by sf-fluct and sf-bin alike, with one line naming the file,
# the frame and the particle, and exit 1; nothing reaches a table. They used
# to pass through at exit 0 (phi_mean 2.4e300 from box 1e-300, phi < 0 from
# radius -1, NaN delta_u from one NaN y, duplicate ids kept).
set -e
edit="/usr/bin/python3 $SF_TOP/tests/lib/sfedit.py"
py=/usr/bin/python3
sf-init -q -n 30 -p 0.3 -s 1 -o one.sf
cat one.sf one.sf > a.sf
refuse() { # file pattern
    for tool in sf-fluct sf-bin; do
        if [ $tool = sf-bin ]; then set -- "$1" "$2" -n 2; else set -- "$1" "$2" -e 1; fi
        if $tool -q "$3" "$4" "$1" > out 2> err; then echo "$tool accepted $1" >&2; exit 1; else rc=$?; fi
        [ "$rc" -eq 1 ] && [ "$(wc -l < err)" -eq 1 ] && grep -q "^$tool: error: $2" err ||
            { echo "$tool $1: exit $rc" >&2; cat err >&2; exit 1; }
        [ ! -s out ] || [ $tool = sf-fluct ] || { echo "$tool $1: a table came out" >&2; exit 1; }
        set -- "$1" "$2"
    done
}
$edit one.sf nan.sf "position[3,1]=nan"
cat one.sf nan.sf > nan2.sf
refuse nan2.sf "nan2.sf: frame 1: particle 3: field 'position' component 1 is nan, expected a finite number$"
$edit a.sf inf.sf "velocity[7,0]=inf"
refuse inf.sf "inf.sf: frame 0: particle 7: field 'velocity' component 0 is inf"
$edit a.sf neg.sf "radius[2]=-1"
refuse neg.sf "neg.sf: frame 0: particle 2 has radius -1, expected > 0$"
$edit a.sf flat.sf "box=1 1e-300 1"
refuse flat.sf "flat.sf: frame 0: volume fraction .* is not plausible (expected at most 1: radii or box in other units?)$"
$edit a.sf dup.sf "id[5]=0"
refuse dup.sf "dup.sf: frame 0: particles 0 and 5 have the same id 0$"
$edit a.sf step.sf step=99999999999999999999
refuse step.sf "step.sf: frame 0: bad 'step' (expected an integer within +-9.2e18)$"
$edit a.sf time.sf time=nan
refuse time.sf "time.sf: frame 0: bad 'time'$"
# LAMMPS dumps
head=$(printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\n')
printf '%s\nITEM: ATOMS id type radius x y z vx vy vz\n1 1 -1 1 1 1 0 0 0\n2 1 1 5 5 5 0 0 0\n' "$head" > neg.dump
refuse neg.dump "neg.dump: frame 0: particle 0 has radius -1, expected > 0$"
printf '%s\nITEM: ATOMS id type radius xs ys zs vx vy vz\n1 1 1 1e308 0.1 0.1 0 0 0\n2 1 1 0.5 0.5 0.5 0 0 0\n' "$head" > big.dump
refuse big.dump "big.dump: frame 0: atom id 1: its coordinates give a non-finite position$"
printf '%s\nITEM: ATOMS id type radius x y z vx vy vz\n4 1 1 1 1 1 0 0 0\n4 1 1 5 5 5 0 0 0\n' "$head" > dup.dump
refuse dup.dump "dup.dump: frame 0: particles 0 and 1 have the same id 4$"
# a LAMMPS data file that declares more atoms than it holds: refused for
# the count, nothing allocated for the atoms it does not have (it used to
# allocate the declared count first)
printf 'LAMMPS data file\n\n1000000000 atoms\n1 atom types\n\n0 10 xlo xhi\n0 10 ylo yhi\n0 10 zlo zhi\n\nAtoms # sphere\n\n1 1 1 1 1 1 1\n2 1 1 1 5 5 5\n' > huge.data
(ulimit -v 1000000; refuse huge.data "huge.data: the header says 1000000000 atoms, the Atoms section has 2$")
# H5MD: what the stream cannot carry, a count the file cannot hold, a checksum
cat > s.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect drag
S
sf-run -q -n 20 -e 10 s.scene -i one.sf -o good.h5
sf-bin -q -n 2 good.h5 > /dev/null
$py - <<'P'
import shutil, h5py, numpy as np
def variant(name, change):
    shutil.copy("good.h5", name)
    with h5py.File(name, "r+") as f:
        change(f)
variant("time.h5", lambda f: f["particles/all/box/edges/time"].__setitem__(1, np.nan))
def blank(f):
    g = f["particles/all"].create_group("two words")
    g["step"] = f["particles/all/position/step"][:]
    g["time"] = f["particles/all/position/time"][:]
    g["value"] = np.zeros((2, 30))
variant("blank.h5", blank)
def wide(f):
    g = f["particles/all"].create_group("wide")
    g["step"] = f["particles/all/position/step"][:]
    g["time"] = f["particles/all/position/time"][:]
    g["value"] = np.zeros((2, 30, 65))
variant("wide.h5", wide)
# 200 million particles declared in a small file: nothing written
with h5py.File("huge.h5", "w") as f:
    e = f.create_group("particles/all/box/edges")
    e["step"] = np.array([0])
    e["time"] = np.array([0.0])
    e["value"] = np.array([[10.0, 10.0, 10.0]])
    p = f.create_group("particles/all/position")
    p["step"] = np.array([0])
    p["time"] = np.array([0.0])
    p.create_dataset("value", shape=(1, 200000000, 3), maxshape=(None, 200000000, 3), chunks=(1, 1000, 3), dtype="f8")
# sf's own file whose position has one row less than the other elements (a
# writer stopped inside its last frame): read as its first frame
def short(f):
    for k in ("step", "time", "value"):
        f["particles/all/position/" + k].resize(1, axis=0)
variant("short.h5", short)
# the placeholder an H5MD output starts with until its first frame is on disk
open("placeholder.h5", "wb").write(b"SFH5PART" + open("good.h5", "rb").read()[8:])
# one flipped byte inside the data of a position chunk
shutil.copy("good.h5", "flip.h5")
with h5py.File("flip.h5", "r") as f:
    where = f["particles/all/position/value"].id.get_chunk_info(1).byte_offset + 100
b = bytearray(open("flip.h5", "rb").read())
b[where] ^= 0x10
open("flip.h5", "wb").write(b)
P
refuse time.h5 "time.h5: frame 1: time, offset or shear rate is not finite$"
refuse blank.h5 "blank.h5: element '/particles/all/two words' has a name that is not one word"
refuse wide.h5 "wide.h5: element '/particles/all/wide' has a name that is not one word of at most 63 characters, or more than 64 components$"
[ "$(wc -c < huge.h5)" -lt 100000 ]
(ulimit -v 1000000; refuse huge.h5 "huge.h5: '/particles/all/position' declares 4.8e+09 bytes of data but the file holds 0 bytes of it: refused$")
refuse flip.h5 "flip.h5: frame 1: cannot read field 'position'"
sf-fluct -q -e 1 good.h5 | grep -ac "^end$" | grep -qx 2
sf-fluct -e 1 short.h5 2> err | grep -ac "^end$" | grep -qx 1
[ "$(cat err)" = "sf-fluct: warning: short.h5: frame 1 is incomplete (not every element has it: the writer stopped while writing): ignored, 1 complete frame read" ] ||
    { cat err >&2; exit 1; }
if sf-fluct -e 1 placeholder.h5 > out 2> err; then exit 1; fi
[ "$(cat err)" = "sf-fluct: warning: placeholder.h5: an H5MD output whose writer stopped before its first frame was on disk: no frames
sf-fluct: error: placeholder.h5: no frames" ] || { cat err >&2; exit 1; }
echo ok
