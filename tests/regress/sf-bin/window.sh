# --skip-strain and --until-strain select a sampling window of the same run:
# a frame at 0 and one just after every multiple of 0.1 strain (the step that
# crosses it) to 1; the window [0.3, 0.6] keeps those after 0.3, 0.4, 0.5 and
# says so in the header; a window past the end keeps none (an error); a bad
# value is a usage error.
set -e
export OMP_NUM_THREADS=1
printf '%s\n' 'flow shear' '  shear_rate 0.1' 'integrator overdamped' 'effect contact' 'effect lubrication' 'effect drag' > s.scene
sf-init -q --box 8,8,8 --phi 0.3 --seed 4 --shear-rate 0.1 | sf-run -q -j 1 --strain 1 --every-strain 0.1 --initial s.scene > run.sf
sf-bin -q -n 1 --skip-strain 0.3 --until-strain 0.6 -o w.tsv run.sf
grep -q '^# frames 3$' w.tsv && grep -q '^# until_strain 0.59999999999999998$' w.tsv
sf-bin -q -n 1 --until-strain 0.6 -o u.tsv run.sf
grep -q '^# frames 6$' u.tsv
if sf-bin -q -n 1 --skip-strain 2 --until-strain 3 -o x.tsv run.sf 2> err; then exit 1; fi
grep -q 'no frames to bin' err && test ! -e x.tsv
if sf-bin -q --until-strain -1 run.sf 2> err; then exit 1; else test $? -eq 2; fi
grep -q '^sf-bin: error: --until-strain' err
echo ok
