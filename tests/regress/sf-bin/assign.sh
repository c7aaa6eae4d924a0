# The assignments and error methods from the command line: each is recorded
# in the header; every assignment conserves mass (mean phi over the blocks =
# phi_mean) and the particle count; the default output is the paper's centre
# assignment; one file gets blocking errors with the effective samples stated.
set -e
sf-init -q -b 8,12,8 -p 0.4 --seed 5 --shear-rate 0.25 -o s.sfs
for a in "centre" "paper" "volume" "kernel" "kernel --kernel gauss --kernel-width 3"; do
    sf-bin -q -w 1.5 --assign $a -o p.tsv s.sfs
    case "$a" in paper) want=centre ;; *) want=${a%% *} ;; esac
    grep -q "^# assign $want\$" p.tsv
    awk -F'\t' '/^# phi_mean / {pm = $0; sub(/^# phi_mean /, "", pm)}
        FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next}
        !/^#/ {n++; s += $c["phi"]; N += $c["N"]}
        END {d = s / n - pm; if (d < 0) d = -d; if (n != 8 || d > 1e-13 * pm) exit 1}' p.tsv
done
grep -q '^# kernel gauss$' p.tsv
grep -q '^# kernel_width 3$' p.tsv
sf-bin -q -o c.tsv s.sfs
grep -q '^# assign centre$' c.tsv && grep -q '^# kernel none$' c.tsv && grep -q '^# velocity_weight number$' c.tsv
# the same count of particles in every assignment
n_c=$(awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next} !/^#/ {N += $c["N"]} END {printf "%.9f", N}' c.tsv)
sf-bin -q --assign volume -o v.tsv s.sfs
n_v=$(awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next} !/^#/ {N += $c["N"]} END {printf "%.9f", N}' v.tsv)
[ "$n_c" = "$n_v" ]
# one file of 100 frames (2 strain of overdamped shear): blocking errors, the
# effective samples per table, column and block; a series this short for its
# correlation time reaches no plateau, which is said once, not once per block
sf-run -q --strain 2 --every-strain 0.02 "$SF_TOP/pipelines/scenes/shear-overdamped.scene" < s.sfs > run.sfs
sf-bin run.sfs -o r.tsv 2> err.txt
grep -q '^# frames 100$' r.tsv
grep -q '^# error_method blocking$' r.tsv
grep -q '^# n_eff_min [0-9]' r.tsv && grep -q '^# t_factor_68 [0-9]' r.tsv && grep -q '^# n_eff_columns N=.* phi=' r.tsv
grep -q '^# tau_int_max [0-9]' r.tsv && grep -q '^# frame_strain 0.0' r.tsv
head -n 1 r.tsv | grep -q '	n_eff	tau_int	plateau	u_inf	gamma_dot_inf$'
grep -q '^# blocking_plateau no ([0-9]* of [0-9]* series)$' r.tsv
[ "$(grep -c 'warning: blocking analysis: no plateau for [0-9]* of [0-9]* series' err.txt)" -eq 1 ]
[ "$(grep -c 'warning' err.txt)" -le 2 ]
# the per-block n_eff is the smallest of the n_eff_columns entries of that block: >= n_eff_min
awk -F'\t' '/^# n_eff_min / {m = $0; sub(/^# n_eff_min /, "", m)}
    FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next}
    !/^#/ {if ($c["n_eff"] + 0 < m - 1e-12) exit 1; if ($c["plateau"] != 0 && $c["plateau"] != 1) exit 1}' r.tsv
# batch means on request, with the batch length
sf-bin -q --errors batch --batches 8 -o b.tsv run.sfs
grep -q '^# error_method batch_means$' b.tsv && grep -q '^# batch_frames 16$' b.tsv && grep -q '^# error_samples 6$' b.tsv
sf-bin -q --batches 8 -o b2.tsv run.sfs          # --batches alone: batch means, as before
grep -q '^# error_method batch_means$' b2.tsv
# the central values do not depend on the error method
grep -v '^#' r.tsv | cut -f2,4,6,8 > r.cut
grep -v '^#' b.tsv | cut -f2,4,6,8 > b.cut
cmp r.cut b.cut
# two files: realizations, and a warning that two samples are few
sf-bin run.sfs run.sfs -o two.tsv 2> err2.txt
grep -q '^# error_method realizations$' two.tsv && grep -q '^# n_eff_min 2$' two.tsv
[ "$(grep -c 'rest on fewer than 4 effective samples' err2.txt)" -eq 1 ]
echo ok
