# Corrupt input read by a tool (sf-fluct, which reads any frame source):
# a flipped byte, a wrong magic and a bad LAMMPS line each exit 1 with one
# "prog: error: FILE: frame K: ..." line; a truncated stream (what a killed
# writer leaves) reads as its complete frames with one warning; gzip'd and
# plain inputs give the same output.
set -e
export SF_HISTORY_TIME=2000-01-01T00:00:00Z
sf-init -q --count 30 --phi 0.30 --seed 1 > a.sf
sf-init -q --count 30 --phi 0.30 --seed 2 >> a.sf
size=$(wc -c < a.sf)
one=$(sf-init -q --count 30 --phi 0.30 --seed 1 | wc -c)
expect_fail() { # file pattern
    if sf-fluct -q "$1" > out.sf 2> err; then echo "sf-fluct accepted $1" >&2; exit 1; else rc=$?; fi
    [ "$rc" -eq 1 ] || { echo "$1: exit $rc, expected 1" >&2; cat err >&2; exit 1; }
    [ "$(wc -l < err)" -eq 1 ] || { echo "$1: expected one line on stderr" >&2; cat err >&2; exit 1; }
    grep -q "^sf-fluct: error: .*$2" err || { echo "$1: message lacks '$2'" >&2; cat err >&2; exit 1; }
}
head -c $((size - 100)) a.sf > cut.sf
sf-fluct -e 1 cut.sf > /dev/null 2> err
[ "$(cat err)" = "sf-fluct: warning: cut.sf: frame 1 is incomplete (truncated inside field 'velocity': the writer stopped inside it): ignored, 1 complete frame read" ] ||
    { echo "cut.sf: unexpected messages" >&2; cat err >&2; exit 1; }
sf-fluct -q -e 1 < cut.sf > cut.out
head -c "$one" a.sf | sf-fluct -q -e 1 | cmp - cut.out
head -c $((one / 2)) a.sf > cut0.sf
if sf-fluct -e 1 cut0.sf > out.sf 2> err; then echo "sf-fluct accepted cut0.sf" >&2; exit 1; fi
grep -q "^sf-fluct: warning: cut0.sf: frame 0 is incomplete" err && grep -q "^sf-fluct: error: cut0.sf: no frames" err ||
    { cat err >&2; exit 1; }
# flip one byte in the second frame's data
"$SF_PYTHON" -c "
import sys; b = bytearray(open('a.sf','rb').read()); b[$one + ($size - $one) // 2] ^= 4
open('flip.sf','wb').write(b)"
expect_fail flip.sf "flip.sf: frame 1: CRC-32 mismatch"
"$SF_PYTHON" -c "
b = bytearray(open('a.sf','rb').read()); b[$one] = ord('X'); open('magic.sf','wb').write(b)"
expect_fail magic.sf "magic.sf: frame 1: wrong magic"
printf 'SFFRAMX 1\n' > magic0.sf
expect_fail magic0.sf "magic0.sf: frame 0: not an sf stream"
# LAMMPS dump with a bad value on the third atom line of the second frame (line 45 of the file)
sed '45s/^\([0-9]* [0-9]*\) [^ ]*/\1 oops/' "$SF_FIXTURES/lammps/ortho.dump" > bad.dump
expect_fail bad.dump "bad.dump: frame 1: line 45: column 'radius': expected a finite number, got 'oops'"
# gzip'd input reads the same (through stdin, so the history lines agree)
sf-fluct -q < a.sf > plain.out
gzip -c a.sf > a.sf.gz
sf-fluct -q < a.sf.gz > gz.out
cmp plain.out gz.out
gzip -c "$SF_FIXTURES/lammps/ortho.dump" > o.dump.gz
sf-fluct -q < "$SF_FIXTURES/lammps/ortho.dump" > o1.out
sf-fluct -q < o.dump.gz > o2.out
cmp o1.out o2.out
