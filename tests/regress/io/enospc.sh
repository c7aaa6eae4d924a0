# Write errors (a full disk; here the file size limit, ulimit -f, which fails
# writes the same way, and a private /dev/full) end a run early and cleanly:
# exit 1 (no crash at exit: HDF5 used to segfault in H5F__close_cb), one
# line naming the output and the error, then one naming the part that keeps
# the frames written before, which the tools read and sf-run continues
# from. --help and --version on a full stdout fail with a message.
set -e
export OMP_NUM_THREADS=1
sf-init -q -n 200 -p 0.4 -s 1 --shear-rate 0.05 -o a.sf
cat > s.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect drag
S
for ext in sf h5; do
    if (trap '' XFSZ; ulimit -f 600; exec sf-run -q -j 1 -n 4000 -e 20 s.scene -i a.sf -o run.$ext) 2> err; then
        echo "run.$ext: the write error went unnoticed" >&2; exit 1
    else rc=$?; fi
    [ "$rc" -eq 1 ] || { echo "run.$ext: exit $rc, expected 1" >&2; cat err >&2; exit 1; }
    [ "$(wc -l < err)" -eq 2 ] &&
        grep -q "^sf-run: error: run.$ext: .*File too large" err &&
        grep -q "^sf-run: error: run.$ext.part keeps the frames up to step [0-9]* (sf-run -i run.$ext.part resumes from the last one)$" err ||
        { cat err >&2; exit 1; }
    [ ! -e run.$ext ]
    kept=$(sed -n 's/.*keeps the frames up to step \([0-9]*\) .*/\1/p' err)
    sf-fluct -q -e 1 run.$ext.part > read.sf
    grep -aq "^step $kept$" read.sf
    sf-run -q -j 1 -n 20 -i run.$ext.part -o more.sf
    grep -aq "^step $((kept + 20))$" more.sf
done
# a device that is always full: written in place, the error at the first frame
if mknod full c 1 7 2>/dev/null; then
    if sf-init -q -n 30 -p 0.3 -s 1 -o full 2> err; then echo "sf-init: full device accepted" >&2; exit 1; fi
    [ "$(cat err)" = "sf-init: error: full: write failed: No space left on device" ] || { cat err >&2; exit 1; }
    [ -c full ] || { echo "the device was replaced" >&2; exit 1; }
    for tool in sf-init sf-run sf-fluct sf-bin sf-fit sf-predict; do
        for opt in --help --version; do
            if $tool $opt > full 2> err; then echo "$tool $opt: a full stdout went unnoticed" >&2; exit 1; else rc=$?; fi
            [ "$rc" -eq 1 ] && grep -q "^$tool: error: <stdout>: write failed: No space left on device$" err ||
                { echo "$tool $opt: exit $rc" >&2; cat err >&2; exit 1; }
        done
    done
else
    echo "(not root: no /dev/full test)"
fi
echo ok
