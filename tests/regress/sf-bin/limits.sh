# sf-bin on inputs at the edge: a box so tall (Ly = 1e20) that Ly / block
# width does not fit the block count is refused with one line (it used to
# overflow the heap); an interrupted sf-bin writes a table that says it is
# partial, and exits 130.
set -e
edit="/usr/bin/python3 $SF_TOP/tests/lib/sfedit.py"
sf-init -q -n 30 -p 0.3 -s 1 -o init.sf
$edit init.sf tall.sf "box=10 1e20 10"
if sf-bin -q tall.sf > out 2> err; then echo "sf-bin accepted Ly = 1e20" >&2; exit 1; else rc=$?; fi
[ "$rc" -eq 2 ] && [ "$(wc -l < err)" -eq 1 ] && grep -q "^sf-bin: error: tall.sf: frame 0: Ly / block width = 1e+20 / 1 = 1e+20 blocks, more than 1e+08$" err ||
    { echo "exit $rc" >&2; cat err >&2; exit 1; }
# interrupted: a pipe that delivers two frames and then waits
mkfifo slow
( cat init.sf init.sf; sleep 30 ) > slow &
feeder=$!
trap 'kill $feeder 2>/dev/null || true' EXIT
sf-bin -n 2 -o partial.tsv slow 2> err &
bin=$!
for i in 1 2 3 4 5 6 7 8 9 10; do sleep 0.2; done
kill -INT $bin
if wait $bin; then rc=0; else rc=$?; fi
kill $feeder 2>/dev/null || true
[ "$rc" -eq 130 ] || { echo "interrupted sf-bin: exit $rc, expected 130" >&2; cat err >&2; exit 1; }
grep -q "^# partial interrupted after 2 frames, in input 1 of 1 (slow): averages over those frames only$" partial.tsv ||
    { echo "the interrupted table does not say it is partial" >&2; head -20 partial.tsv >&2; exit 1; }
grep -q "^sf-bin: warning: interrupted after 2 frames" err
echo ok
