# One thread costs no thread synchronisation: with -j 1, libgomp would still
# make a futex system call at every barrier of every parallel region (about
# 1.7 us each on this VM: 12 per Verlet step, ~370 per overdamped step, 5-9%
# of the CPU). The engine, the effects and the solver run their loops
# without a region when there is one thread (SF_OMP_REGION), so a one-thread
# Verlet step makes none and an overdamped step about 20 (its per-solve
# assembly loops keep their own regions); the trajectory is bitwise that of
# two threads.
set -e
command -v strace > /dev/null 2>&1 && strace -f -o /dev/null true 2> /dev/null ||
    { echo "SKIP strace absent or not permitted"; exit 0; }
sf-init -q -n 400 -p 0.55 -s 2 --shear-rate 0.01 -o init.sf
printf '%s\n' 'flow shear' '  shear_rate 0.01' 'integrator verlet' 'effect contact' '  stiffness 1e4' \
    'effect lubrication' 'effect lubrication_tangential' '  pump on' 'effect drag' > v.scene
sed 's/^integrator verlet/integrator overdamped/' v.scene > o.scene
futexes() { # the futex calls of the command
    strace -f -qq -e trace=futex -o trace.txt "$@"
    grep -c 'futex(' trace.txt || true
}
steps=1000
nv=$(futexes sf-run -q -j 1 -n $steps -i init.sf -o v1.sf v.scene)
[ "$nv" -lt $((steps / 20)) ] || { echo "verlet, one thread: $nv futex calls in $steps steps"; exit 1; }
no=$(futexes sf-run -q -j 1 -n 20 -i init.sf -o o1.sf o.scene)
[ "$no" -lt 600 ] || { echo "overdamped, one thread: $no futex calls in 20 steps"; exit 1; }
# the same trajectory with two threads
sf-run -q -j 2 -n $steps -i init.sf -o v2.sf v.scene
sf-run -q -j 2 -n 20 -i init.sf -o o2.sf o.scene
/usr/bin/python3 - <<'EOF'
import sys
sys.path.insert(0, __import__('os').environ['SF_TOP'] + '/python')
import numpy as np, sfio
for a, b in (('v1.sf', 'v2.sf'), ('o1.sf', 'o2.sf')):
    fa, fb = sfio.read_frames(a)[-1], sfio.read_frames(b)[-1]
    for k in ('position', 'velocity', 'angular_velocity', 'stress'):
        x, y = np.asarray(fa.fields[k]), np.asarray(fb.fields[k])
        assert x.tobytes() == y.tobytes(), (a, b, k)
EOF
echo "ok: one thread, $nv futex calls in $steps Verlet steps, $no in 20 overdamped steps"
