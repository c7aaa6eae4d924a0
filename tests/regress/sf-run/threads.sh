# Threads that never spin against other work: unless OMP_WAIT_POLICY is set,
# sf-run runs itself again with it passive (libgomp reads it before main); a
# policy the user sets is kept; with idle cores it adds a bounded spin
# (GOMP_SPINCOUNT), and a spin count the user sets is kept. The thread count is -j, else OMP_NUM_THREADS,
# else the cores other processes leave idle (runnable tasks in /proc/stat,
# not the load average: two CPU-bound loops started just now count, a run
# that just ended does not); it is recorded in the frames, and the results
# do not depend on it.
set -e
sf-init -q -n 200 -p 0.5 --flow kolmogorov --amplitude 0.02 -s 3 -o init.sf
scene="$SF_TOP/pipelines/scenes/kolmogorov-overdamped.scene"
env -u OMP_WAIT_POLICY sf-run -v -j 2 -n 3 -i init.sf "$scene" -o a.sf 2> log1
grep -q 'threads 2 (wait policy passive' log1 || { cat log1; exit 1; }
env -u OMP_WAIT_POLICY GOMP_SPINCOUNT=123 sf-run -v -j 2 -n 3 -i init.sf "$scene" -o e.sf 2> log5
grep -q 'threads 2 (wait policy passive, GOMP_SPINCOUNT 123)' log5 || { cat log5; exit 1; }
OMP_WAIT_POLICY=active sf-run -v -j 2 -n 3 -i init.sf "$scene" -o b.sf 2> log2
grep -q 'threads 2 (wait policy active)' log2 || { cat log2; exit 1; }
env -u OMP_NUM_THREADS sf-run -v -n 3 -i init.sf "$scene" -o c.sf 2> log3
n=$(sed -n 's/.*threads \([0-9]*\) (wait.*/\1/p' log3)
cores=$(nproc)
[ "$n" -ge 1 ] && [ "$n" -le "$cores" ] || { echo "default threads $n on $cores cores"; exit 1; }
# two CPU-bound loops, started a moment ago (the load average has barely
# seen them): the default leaves their cores to them
if [ -r /proc/stat ]; then
    sh -c 'while :; do :; done' & b1=$!
    sh -c 'while :; do :; done' & b2=$!
    sleep 0.3
    env -u OMP_NUM_THREADS sf-run -v -n 3 -i init.sf "$scene" -o f.sf 2> log6 || true
    kill $b1 $b2; wait $b1 $b2 2>/dev/null || true
    n=$(sed -n 's/.*threads \([0-9]*\) (wait.*/\1/p' log6)
    most=$((cores - 2)); [ "$most" -ge 1 ] || most=1
    [ -n "$n" ] && [ "$n" -le "$most" ] || { echo "with two busy loops on $cores cores the default took $n threads (at most $most)"; cat log6; exit 1; }
fi
OMP_NUM_THREADS=1 sf-run -q -n 3 -i init.sf "$scene" -o d.sf
# the same trajectory whatever the threads and the policy
for f in b c d e; do
    sf-bin -q -n 1 a.sf | grep -v '^#' > x.tsv
    sf-bin -q -n 1 $f.sf | grep -v '^#' > y.tsv
    cmp -s x.tsv y.tsv || { echo "$f.sf differs from a.sf"; diff x.tsv y.tsv | head; exit 1; }
done
