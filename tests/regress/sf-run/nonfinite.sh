# A run that blows up (drag with dt far above the limit, --force) stops with
# exit 1 and a message naming the step, the particle and the quantity, after
# writing the last good frame: the frame of the step before, equal (apart from
# the history) to the frame a run of that many steps writes.
set -e
sf-init -b 12,12,12 -p 0.1 -s 1 -q > init.sf
printf 'flow shear\n  shear_rate 0.01\nintegrator verlet\neffect drag\n' > s.scene
set +e
sf-run -n 1000 --dt 22 --force s.scene < init.sf > out.sf 2> err.txt
st=$?
set -e
[ "$st" -eq 1 ] || { echo "exit status $st, expected 1"; cat err.txt; exit 1; }
bad=$(sed -n 's/.*error: step \([0-9]*\): particle [0-9]*: [a-z_]* component [0-2] is .*/\1/p' err.txt)
[ -n "$bad" ] || { echo "no step/particle/quantity in the message"; cat err.txt; exit 1; }
grep -q "wrote the last good frame (step $((bad - 1)))" err.txt || { cat err.txt; exit 1; }
[ "$(grep -ac '^step ' out.sf)" -eq 1 ] && grep -aq "^step $((bad - 1))\$" out.sf || { grep -a '^step' out.sf; exit 1; }
sf-run -q -n $((bad - 1)) --dt 22 --force s.scene < init.sf > good.sf
"$SF_PYTHON" - out.sf good.sf <<'PY'
import re, sys
def norm(p):
    d = open(p, 'rb').read()
    d = re.sub(rb'\nhistory [^\n]*\n', b'\n', d)
    return re.sub(rb'SFCK.{12}', b'SFCK', d, flags=re.S)
sys.exit(0 if norm(sys.argv[1]) == norm(sys.argv[2]) else "last good frame differs from the run that stops there")
PY
# replayed from a checkpoint taken during the run (every 64 steps), not from the start
set +e
SF_RUN_CHECKPOINT_SECONDS=0 sf-run -n 1000 --dt 22 --force s.scene < init.sf > out1.sf 2> err.txt
st=$?
set -e
[ "$st" -eq 1 ] || { echo "checkpoint 0: exit status $st"; exit 1; }
cmp out.sf out1.sf || { echo "checkpoint 0: another last good frame"; exit 1; }
# same with frames along the way (the last good frame is not written twice) and 2 threads
set +e
sf-run -j 2 -n 1000 -e 50 --dt 22 --force s.scene < init.sf > out2.sf 2> err.txt
st=$?
set -e
[ "$st" -eq 1 ] || { echo "with --every: exit status $st"; exit 1; }
[ "$(grep -a '^step ' out2.sf | tr '\n' ' ')" = "step 50 step 100 step 150 step $((bad - 1)) " ] || { grep -a '^step' out2.sf; exit 1; }
echo ok
