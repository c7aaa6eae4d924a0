# kill.sh's H5MD half, many times (a long check: runs only with SF_LONG=1;
# about 1 s a kill). sf-run -o run.h5 is SIGKILLed at SF_KILLS (200)
# random moments (seed printed; SF_KILL_SEED repeats); every read of the
# left file runs under `timeout -s KILL 10`, so a reader that never returns
# (HDF5 1.10 spinning on a torn global heap, which per-frame text stored as
# variable-length strings could leave) is counted as a hang, not waited for.
# Then sf-run -i continues from the last frame read to the reference
# frames, as in kill.sh.
# SF_BIN=DIR takes the tools from DIR (another build, to count its hangs);
# SF_ALSO_READ=DIR reads every file with DIR/sf-fluct too (another build's
# reader: a count of its hangs, and whether it reads to the same last frame);
# SF_KEEP=DIR copies each file that hung or was unreadable there;
# SF_KILL_EVERY=K writes a frame every K steps (30; fewer: more of the run
# is spent writing, so more kills land inside a flush); SF_KILL_SPAN=MS
# spreads the kills over MS ms instead of the length of a timed run (which
# depends on the load: give two builds the same span to compare them).
# Prints one line per kill that was not clean and the counts; exits 1 on any
# hang, unreadable file or resume that differs.
[ "${SF_LONG:-0}" = 1 ] || { echo "SKIP long check: set SF_LONG=1"; exit 77; }
set -e
export OMP_NUM_THREADS=1
[ -n "${SF_BIN:-}" ] && export PATH="$SF_BIN:$PATH"
cmp="/usr/bin/python3 $SF_TOP/tests/regress/io/framecmp.py"
seed=${SF_KILL_SEED:-$(date +%s)} n_kills=${SF_KILLS:-200}
echo "seed $seed, $n_kills kills, a frame every ${SF_KILL_EVERY:-30} steps, sf-run from $(command -v sf-run)"
t="timeout -s KILL 10"
every=${SF_KILL_EVERY:-30}
. "$SF_TOP/tests/lib/kill-setup.sh"
span=${SF_KILL_SPAN:-$(run_ms h5)}
kills=0 finished=0 read=0 empty=0 torn=0 resumed=0 hangs=0 bad=0 also_hangs=0 also_bad=0
note() { # what happened to kill k
    echo "kill $k (after $ms ms): $1"
    if [ -n "${SF_KEEP:-}" ] && [ -f "$out" ]; then mkdir -p "$SF_KEEP"; cp "$out" "$SF_KEEP/seed$seed-kill$k.h5.part"; fi
}
echo "kills spread over $span ms"
k=0
while [ $k -lt "$n_kills" ]; do
    k=$((k + 1))
    ms=$(awk -v s="$seed" -v k="$k" -v span="$span" 'BEGIN { srand(s + k); x = rand(); print int(x * span) }')
    kill_run h5 $ms
    kills=$((kills + 1))
    [ $((kills % 50)) -ne 0 ] || echo "... $kills kills: $hangs hangs, $bad unreadable or different so far"
    out=run.h5.part
    [ -f run.h5 ] && out=run.h5 && finished=$((finished + 1))
    [ -f $out ] || continue # killed before the output was opened
    if [ -n "${SF_ALSO_READ:-}" ]; then
        rc=0
        $t "$SF_ALSO_READ/sf-fluct" -e 1 $out > also.sf 2> also.err || rc=$?
        if [ $rc -eq 137 ]; then also_hangs=$((also_hangs + 1)); note "$SF_ALSO_READ/sf-fluct hangs"
        elif [ $rc -ne 0 ] && ! grep -q "no frames" also.err; then also_bad=$((also_bad + 1)); note "$SF_ALSO_READ/sf-fluct: $(head -n 1 also.err)"; fi
    fi
    rc=0
    $t sf-fluct -e 1 $out > read.sf 2> err || rc=$?
    if [ -n "${SF_ALSO_READ:-}" ] && [ $rc -eq 0 ] && [ -s also.sf ] && [ "$($cmp laststep read.sf)" != "$($cmp laststep also.sf)" ]; then
        also_bad=$((also_bad + 1)); note "$SF_ALSO_READ/sf-fluct reads to step $($cmp laststep also.sf), sf-fluct to $($cmp laststep read.sf)"
    fi
    if [ $rc -eq 137 ]; then hangs=$((hangs + 1)); note "sf-fluct hangs"; continue; fi
    if [ $rc -ne 0 ]; then
        if grep -q "no frames" err; then empty=$((empty + 1)); continue; fi
        bad=$((bad + 1)); note "unreadable: $(head -n 1 err)"; continue
    fi
    read=$((read + 1))
    grep -q "incomplete" err && torn=$((torn + 1))
    if grep -v "incomplete\|mean window count" err > other; then bad=$((bad + 1)); note "unexpected messages: $(head -n 1 other)"; continue; fi
    last=$($cmp laststep read.sf)
    [ -n "$last" ] || continue
    left=$((steps - last))
    [ "$left" -gt 0 ] || continue
    rc=0
    $t sf-run -q -j 1 -n $left -e $every -i $out -o resumed.sf 2> err || rc=$?
    if [ $rc -eq 137 ]; then hangs=$((hangs + 1)); note "sf-run -i hangs"; continue; fi
    if [ $rc -ne 0 ]; then bad=$((bad + 1)); note "resume fails: $(head -n 1 err)"; continue; fi
    if $cmp same ref.sf resumed.sf; then resumed=$((resumed + 1)); else bad=$((bad + 1)); note "resuming at step $last differs"; fi
done
echo "$kills kills ($finished after the run had finished): $read files read ($torn with a torn last frame skipped), $empty with no frame yet, $resumed exact resumes, $hangs hangs, $bad unreadable or different"
[ -z "${SF_ALSO_READ:-}" ] || echo "read by $SF_ALSO_READ/sf-fluct too: $also_hangs hangs, $also_bad unreadable or to another frame"
[ "$hangs" -eq 0 ] && [ "$bad" -eq 0 ]
