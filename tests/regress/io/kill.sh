# Bounded loss on any kill: sf-run -o run.sf and -o run.h5 are SIGKILLed at
# random moments (seed printed; SF_KILL_SEED repeats a run). Every time the
# output (run.X.part, or run.X when the run had finished) is readable by the
# tools up to its last complete frame (a torn last frame is skipped with a
# warning), and sf-run -i run.X.part continues from that frame to the same
# frames, byte for byte but the history, as the run that was never killed.
# The kill moment is drawn over the measured run time, and that estimate
# adapts: a kill that came after the run finished shrinks it, one that came
# before the output existed grows it, so a machine faster or slower than the
# timing run still gives kills mid-run (CI once saw 2 resumes in 10).
set -e
export OMP_NUM_THREADS=1
cmp="/usr/bin/python3 $SF_TOP/tests/regress/io/framecmp.py"
seed=${SF_KILL_SEED:-$(date +%s)}
echo "seed $seed"
every=30
. "$SF_TOP/tests/lib/kill-setup.sh"
kills=0 resumed=0 torn=0 k=0
for ext in sf h5; do
    # how long a run takes, to spread the kills over it
    span=$(run_ms $ext)
    got=0 tries=0
    while [ $got -lt 3 ] && [ $tries -lt 12 ]; do
        tries=$((tries + 1)) k=$((k + 1))
        ms=$(awk -v s="$seed" -v k="$k" -v span="$span" 'BEGIN { srand(s + k); for (i = 0; i < k; i++) x = rand(); print int((0.1 + 0.8 * x) * span) }')
        kill_run $ext $ms
        kills=$((kills + 1))
        out=run.$ext.part
        [ -f run.$ext ] && out=run.$ext
        # killed before the output was opened: kill later next time
        [ -f $out ] || { span=$((span * 3 / 2 + 1)); continue; }
        # readable by every tool: sf-fluct passes on its complete frames
        if sf-fluct -e 1 $out > read.sf 2> err; then :; else
            grep -q "no frames" err || { echo "$out (killed after $ms ms) is unreadable:" >&2; cat err >&2; exit 1; }
            span=$((span * 3 / 2 + 1))
            continue
        fi
        grep -q "incomplete" err && torn=$((torn + 1))
        if grep -v "incomplete\|mean window count" err >&2; then echo "$out: unexpected messages" >&2; exit 1; fi
        last=$($cmp laststep read.sf)
        [ -n "$last" ] || continue
        left=$((steps - last))
        # the run had finished: kill sooner next time
        [ "$left" -gt 0 ] || { span=$((ms * 3 / 4 + 1)); continue; }
        sf-run -q -j 1 -n $left -e $every -i $out -o resumed.sf
        $cmp same ref.sf resumed.sf || { echo "resuming $out (killed after $ms ms) at step $last differs" >&2; exit 1; }
        resumed=$((resumed + 1)) got=$((got + 1))
    done
done
echo "$kills kills, $resumed exact resumes, $torn torn last frames skipped"
[ "$resumed" -ge 4 ] || { echo "too few resumes to mean anything ($resumed in $kills kills)" >&2; exit 1; }
echo ok
