# The run tests/regress/io/kill.sh and kill-long.sh kill: sourced after
# `every` (frame cadence, steps) is set. Writes init.sf and s.scene, sets
# steps, and the reference ref.sf: the same run never killed; defines
# run_ms and kill_run, below.
sf-init -q -n 150 -p 0.45 -s 4 --shear-rate 0.05 -o init.sf
cat > s.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect lubrication
effect drag
S
steps=1500
sf-run -q -j 1 -n $steps -e $every s.scene -i init.sf -o ref.sf
# run_ms EXT: how many milliseconds one run writing timing.EXT takes
run_ms() {
    t0=$(date +%s%N)
    sf-run -q -j 1 -n $steps -e $every --checkpoint 0 s.scene -i init.sf -o timing.$1
    echo $(( ($(date +%s%N) - t0) / 1000000 ))
}
# kill_run EXT MS: the run writing run.EXT afresh, SIGKILLed after MS milliseconds
kill_run() {
    rm -f run.$1 run.$1.part
    sf-run -q -j 1 -n $steps -e $every --checkpoint 0 s.scene -i init.sf -o run.$1 &
    pid=$!
    sleep "$(awk -v ms="$2" 'BEGIN { printf "%.3f", ms / 1000 }')"
    kill -9 $pid 2>/dev/null || true
    wait $pid 2>/dev/null || true
}
