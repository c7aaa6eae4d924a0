# Quiet, useful stderr. Into a log: progress lines every SF_PROGRESS seconds
# (percentage, ETA, rate), none with SF_PROGRESS=0; the tools downstream of a
# pipe print none (the upstream one shows the pace). On a terminal: one line
# redrawn in place (carriage return and erase, no newline between updates),
# ended by one newline. The project's own pipeline (SIZE=tiny, tools not
# quiet) prints no warning.
set -e
export OMP_NUM_THREADS=1
printf '%s\n' 'flow kolmogorov' '  amplitude 0.1' 'integrator verlet' 'effect contact' '  stiffness 1e4' \
    'effect lubrication' 'effect drag' > k.scene
sf-init -q --phi 0.5 --box 7,14,7 --seed 2 --flow kolmogorov --amplitude 0.1 -o i.sf
steps=40000   # long enough (about 0.3 s at N = 44) for progress lines every 0.02 s
SF_PROGRESS=0.02 sf-run -n $steps --every 500 -i i.sf k.scene 2> run.err | SF_PROGRESS=0.02 sf-fluct | SF_PROGRESS=0.02 sf-bin -o p.tsv 2> bin.err
grep -q '^sf-run: [0-9]*%, strain [0-9.e+-]*, ETA [0-9]* s, [0-9.e+]* steps/s' run.err || { cat run.err; exit 1; }
! grep -q 'sf-fluct: [0-9]* frames\|sf-bin: [0-9]* frames' run.err bin.err
SF_PROGRESS=0 sf-run -n $steps --every 500 -i i.sf k.scene 2> quiet.err > /dev/null
! grep -q '%, strain' quiet.err
# a terminal: script(1) gives sf-run a pty for stderr
if command -v script > /dev/null 2>&1; then
    SF_PROGRESS=0.02 script -qfec "sf-run -n $steps --every 500 -i i.sf -o t.sf k.scene" tty.txt > /dev/null
    grep -q "$(printf '\r')sf-run: [0-9]*%, strain" tty.txt || { od -c tty.txt | head; exit 1; }
    grep -q "$(printf '\033')\[K" tty.txt
    [ "$(grep -c '%, strain' tty.txt)" -eq 1 ]     # every update on one line: a single newline at the end
else
    echo "SKIP terminal: script(1) absent"
fi
# the pipelines do not warn (tools at their default level) but where a
# warning says what to change: sf-bin's honest-error warnings on a run this
# short (one realization of 3 frames: no blocking plateau, few effective
# samples) name their remedy
make --no-print-directory -C "$SF_TOP" -f pipelines/kolmogorov.mk SIZE=tiny REALIZATIONS=1 KOL_STRAIN=0.03 \
    KOL_SKIP_STRAIN=0 QUIET= OUT="$PWD/o" > make.log 2>&1 || { cat make.log; exit 1; }
grep -i 'warning' make.log | grep -v 'sf-bin: warning: .*\(run longer or give several realizations\|add realizations\)$' > other.txt || true
[ ! -s other.txt ] || { cat make.log; exit 1; }
echo ok
