#!/bin/sh
# pipelines/accuracy-loop.sh LOOP OUT VARIANTS CASES SEEDS HOM_PHI_LIST HOM_STRAIN HOM_SKIP
# The table of accuracy-loop.mk: one row per variant, with the knob, the CPU
# time of the homogeneous runs its law rests on (user + sys, from the .time
# files; a sampling window counts only the strain it needs), the law's
# constants and their change from the base law, and its predictions' errors
# against the production simulations (mean and largest over the cases), and
# how many cases meet the loop's targets (rms phi <= 0.005, max phi <= 0.015,
# rms log10 J <= 0.1, mu nrms <= 0.1; the bands are not part of this table).
set -eu
LOOP=$1 OUT=$2 VARIANTS=$3 CASES=$4 SEEDS=$5 PHIS=$6 HSTRAIN=$7 HSKIP=$8
cpu() { # FILES...: the sum of user + sys seconds
    cat "$@" 2>/dev/null | awk '{c += $2 + $3} END {printf "%.1f", c}'
}
lawv() { awk -v k="$2" '$1 == k && $2 == "=" {print $3; exit}' "$1"; }
keys="phi_power.phi_J phi_power.c phi_power.x mu_J.mu_J mu_J.c mu_J.x Theta_power.c Theta_power.x"
base=$LOOP/law/base.law
printf 'variant\tknob\tvalue\tseeds\tcpu_s'
for k in $keys; do printf '\t%s' "$k"; done
printf '\td_phi_J\td_mu_J\tcases\tphi_rms_mean\tphi_rms_max\tphi_max_max\tlog10_J_rms_mean\tlog10_J_rms_max\tmu_nrms_mean\tmu_nrms_max\tP_rel_err_mean\tcases_met\n'
printf '# sf-table 2\n# kind accuracy-loop\n'
printf '# units\t-\t-\t-\t-\ts'
for k in $keys; do printf '\t-'; done
printf '\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\n'
printf '# cases %s\n' "$CASES"
printf '# reference law %s (the homogeneous laws of all seeds, strain %s-%s); the predictions are compared on the production profiles\n' "$base" "$HSKIP" "$HSTRAIN"
for v in $VARIANTS; do
    knob=; value=; seeds=$SEEDS; law=$base; frac=1; dir=$OUT
    case $v in
        law-base) knob=base; value=-;;
        law-real*) knob=realizations; value=${v#law-real}; seeds=$(seq 1 "$value" | tr '\n' ' ');;
        law-window*) knob=window; value="$HSKIP-${v#law-window}"; frac=$(awk -v u=${v#law-window} -v s=$HSTRAIN 'BEGIN {print u/s}');;
        law-fine) knob=integrator; value="disp_max 0.01, dt_max 0.1";;
        law-pumpoff) knob=pump; value=off;;
        law-box*) knob=box; value="${v#law-box}^3";;
        law-floor*) knob=phi_floor; value=${v#law-floor};;
        law-upto*) knob=hom_phi_max; value=${v#law-upto};;
        bin-*) knob=blocks; value=${v#bin-};;
    esac
    case $v in law-*) law=$LOOP/law/${v#law-}.law;; esac
    case $v in law-fine|law-pumpoff|law-box*) dir=$LOOP/runs/${v#law-}; seeds=$(ls "$dir"/hom/phi*/r*.sf.time 2>/dev/null | grep -v '\.eq\.sf\.time$' | sed 's|.*/r\([0-9]*\)\.sf\.time|\1|' | sort -nu | tr '\n' ' ');; esac
    files=; for p in $PHIS; do for s in $seeds; do files="$files $dir/hom/phi$p/r$s.sf.time"; done; done
    c=$(cpu $files); c=$(awk -v c="$c" -v f="$frac" 'BEGIN {printf "%.1f", c*f}')
    printf '%s\t%s\t%s\t%s\t%s' "$v" "$knob" "$value" "$(echo $seeds | wc -w)" "$c"
    for k in $keys; do printf '\t%s' "$(lawv "$law" "$k")"; done
    printf '\t%s\t%s' "$(awk -v a="$(lawv "$law" phi_power.phi_J)" -v b="$(lawv "$base" phi_power.phi_J)" 'BEGIN {printf "%.3g", a-b}')" \
        "$(awk -v a="$(lawv "$law" mu_J.mu_J)" -v b="$(lawv "$base" mu_J.mu_J)" 'BEGIN {printf "%.3g", a-b}')"
    for cs in $CASES; do f=$LOOP/pred/$v/$cs.tsv; [ -f "$f" ] && echo "$f"; done | xargs awk '
        FNR == 1 {n++}
        $1 == "#" && $2 == "compare_phi" {pr[n] = $4; pm[n] = $6}
        $1 == "#" && $2 == "compare_log10_J" {lj[n] = $4}
        $1 == "#" && $2 == "compare_mu" {for (i = 3; i < NF; i++) if ($i == "nrms") mn[n] = $(i+1)}
        $1 == "#" && $2 == "compare_P_predicted" {Pp[n] = $3}
        $1 == "#" && $2 == "compare_P_measured" {Pm[n] = $3}
        END {
            for (i = 1; i <= n; i++) {
                s1 += pr[i]; m1 = pr[i] > m1 ? pr[i] : m1; m2 = pm[i] > m2 ? pm[i] : m2
                s3 += lj[i]; m3 = lj[i] > m3 ? lj[i] : m3; s4 += mn[i]; m4 = mn[i] > m4 ? mn[i] : m4
                if (Pm[i] > 0) {d = Pp[i]/Pm[i] - 1; s5 += d < 0 ? -d : d; k5++}
                met += pr[i] <= 0.005 && pm[i] <= 0.015 && lj[i] <= 0.1 && mn[i] <= 0.1
            }
            printf "\t%d\t%.4g\t%.4g\t%.4g\t%.4g\t%.4g\t%.4g\t%.4g\t%.4g\t%d\n", n, s1/n, m1, m2, s3/n, m3, s4/n, m4, k5 ? s5/k5 : 0, met
        }'
done
