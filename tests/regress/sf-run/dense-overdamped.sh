# Near jamming (phi = 0.64, full model, k = 1e4) the overdamped default step
# (heun, dt_max = 0.85 of the stability limit) stays stable: from one
# pre-sheared state it and a run with a 4x shorter step (dt_max_over_limit 0.2,
# disp_max 0.02) both finish 0.5 strain with bounded overlap (in every frame) and no solver
# failure, and their mean mu and P/(eta gdot) agree to the statistical spread
# of this short window (measured: 7% and 13%; an unstable step gives overlaps
# near overlap_abort and P off by orders of magnitude).
set -e
sf-init -q -n 200 -p 0.64 -s 3 --shear-rate 0.01 > init.sf
cat > d.scene <<'S'
flow shear
  shear_rate 0.01
integrator overdamped
effect contact
  stiffness 1e4
effect lubrication
effect lubrication_tangential
effect drag
S
sed 's/^integrator overdamped$/integrator overdamped\n  dt_max_over_limit 0.2\n  disp_max 0.02/' d.scene > s.scene
sf-run -q --strain 0.5 d.scene < init.sf > pre.sf
for sc in d s; do
    sf-run -q --strain 0.5 --every-strain 0.01 "$sc.scene" < pre.sf > "$sc.sf"
    # the largest overlap over every frame of the window (a stable step: 0.061-0.063
    # here, in a6871f2 too; an unstable one: near overlap_abort 0.2). The last
    # frame's alone is one random draw of that distribution (0.046-0.060).
    ov=$(grep -a '^sf.run.max_overlap ' "$sc.sf" | cut -d' ' -f2 | sort -g | tail -1)
    awk -v o="$ov" 'BEGIN { exit !(o < 0.08) }' || { echo "$sc: max overlap $ov"; exit 1; }
done
grep -aq '^sf.run.dt_by dt_max' d.sf || { echo "the default step is not dt_max-bound"; grep -a '^sf.run.dt_by' d.sf | tail -1; exit 1; }
python3=$SF_PYTHON
set -- $($python3 "$SF_TOP/tests/bench/overdamped_rheo.py" d.sf 0)
dmu=$3 dp=$5
set -- $($python3 "$SF_TOP/tests/bench/overdamped_rheo.py" s.sf 0)
awk -v a="$dmu" -v b="$3" -v p="$dp" -v q="$5" 'BEGIN {
    rm = a / b - 1; rp = p / q - 1
    printf "default/short step - 1: mu %+.3f, P %+.3f\n", rm, rp
    exit !(rm < 0.25 && rm > -0.25 && rp < 0.35 && rp > -0.35) }'
echo ok
