# Output paths behave like the tools users trust: a regular file is written to
# NAME.part and renamed (no part left); a device or FIFO is written in place
# (it stays a device or FIFO); a symbolic link is followed (the link stays, its
# target gets the data, a dangling one is created); a second writer of the same
# path is refused with one line while the first finishes; a part that is also
# an input is refused; an unfinished part of an earlier run is replaced with a
# warning. Tables (sf-bin -o, --h5) go the same way.
set -e
export OMP_NUM_THREADS=1
first=
trap '[ -z "$first" ] || kill $first 2>/dev/null || true' EXIT # no writer outlives a failed test
same="/usr/bin/python3 $SF_TOP/tests/regress/io/framecmp.py same ref.sf" # but the history (the command line)
sf-init -q -n 30 -p 0.3 -s 1 -o a.sf
[ -f a.sf ] && [ ! -e a.sf.part ]
sf-init -q -n 30 -p 0.3 -s 1 > ref.sf
$same a.sf
# a FIFO: written in place, read by the other end
mkfifo pipe
timeout 60 cat pipe > got.sf &
reader=$!
timeout 60 sf-init -q -n 30 -p 0.3 -s 1 -o pipe || { echo "writing the FIFO failed" >&2; exit 1; }
wait $reader
$same got.sf
[ -p pipe ] && [ ! -e pipe.part ]
# a character device (a private /dev/null) stays one
if mknod null c 1 3 2>/dev/null; then
    sf-init -q -n 30 -p 0.3 -s 1 -o null
    [ -c null ] || { echo "the device was replaced" >&2; exit 1; }
    sf-bin -q -n 2 a.sf -o null
    [ -c null ] || { echo "the device was replaced by a table" >&2; exit 1; }
else
    echo "(not root: no device node test)"
fi
# symbolic links are followed
ln -s target.sf link.sf
sf-init -q -n 30 -p 0.3 -s 1 -o link.sf
[ -L link.sf ] && $same target.sf
sf-bin -q -n 2 a.sf -o table.tsv
ln -s table.tsv tlink.tsv
sf-bin -q -n 2 a.sf -o tlink.tsv
[ -L tlink.tsv ] && grep -q "^# history .* -o tlink.tsv a.sf$" table.tsv
mkdir sub
ln -s sub/deep.sf dangling.sf
sf-init -q -n 30 -p 0.3 -s 1 -o dangling.sf
[ -L dangling.sf ] && $same sub/deep.sf
# two writers of one path: the second is refused, the first finishes (a
# long run, interrupted once the second has tried)
cat > s.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect drag
S
sf-run -q -j 1 -n 100000000 -e 40 s.scene -i a.sf -o run.sf &
first=$!
for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20; do [ -s run.sf.part ] && break; sleep 0.1; done
[ -s run.sf.part ] || { echo "the first writer made no part" >&2; exit 1; }
if sf-run -q -j 1 -n 10 s.scene -i a.sf -o run.sf 2> err; then echo "the second writer was let through" >&2; exit 1; else rc=$?; fi
kill -INT $first
if wait $first; then st=0; else st=$?; fi
[ "$st" -eq 130 ] || { echo "the first writer: exit $st, expected 130" >&2; exit 1; }
[ "$rc" -eq 1 ] && [ "$(wc -l < err)" -eq 1 ] &&
    grep -q "^sf-run: error: run.sf: another process is writing it (run.sf.part is locked)$" err || { echo "exit $rc" >&2; cat err >&2; exit 1; }
[ -f run.sf ] && [ ! -e run.sf.part ]
# the same for HDF5 outputs and tables
sf-run -q -j 1 -n 100000000 -e 40 s.scene -i a.sf -o run.h5 &
first=$!
for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20; do [ -e run.h5.part ] && break; sleep 0.1; done
if sf-fluct -q -e 1 a.sf -o run.h5 2> err; then echo "the second HDF5 writer was let through" >&2; exit 1; fi
kill -INT $first
wait $first || true
grep -q "^sf-fluct: error: run.h5: another process is writing it (run.h5.part is locked)$" err || { cat err >&2; exit 1; }
[ -f run.h5 ] && [ ! -e run.h5.part ]
# a part that is an input of the same command
cp a.sf x.sf.part
if sf-fluct -q -e 1 x.sf.part -o x.sf 2> err; then echo "an input was overwritten" >&2; exit 1; fi
grep -q "^sf-fluct: error: x.sf: x.sf.part is also an input of this command: write to another name$" err || { cat err >&2; exit 1; }
cmp x.sf.part a.sf
# an unfinished part left by a killed run is replaced, with a warning
sf-init -n 30 -p 0.3 -s 1 -o x.sf 2> err
grep -q "^sf-init: warning: x.sf.part: replacing the unfinished output of an earlier run" err && $same x.sf && [ ! -e x.sf.part ]
# a directory is not a file
mkdir d.sf
if sf-init -q -n 30 -p 0.3 -s 1 -o d.sf 2> err; then exit 1; fi
grep -q "^sf-init: error: d.sf: is a directory$" err
echo ok
