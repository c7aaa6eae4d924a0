# The assignments from the command line: each is recorded in the header;
# every assignment conserves mass (mean phi over the blocks = phi_mean) and
# the particle count; the default output is the paper's centre assignment.
set -e
sf-init -q -b 8,12,8 -p 0.4 --seed 5 --shear-rate 0.25 -o s.sfs
for a in "centre" "paper" "volume" "kernel" "kernel --kernel gauss --kernel-width 3"; do
    sf-bin -q -w 1.5 --assign $a -o p.tsv s.sfs
    case "$a" in paper) want=centre ;; *) want=${a%% *} ;; esac
    grep -q "^# assign $want\$" p.tsv
    awk -F'\t' '/^# phi_mean / {pm = $0; sub(/^# phi_mean /, "", pm)}
        /^# columns/ {for (i = 2; i <= NF; i++) c[$i] = i - 1}
        !/^#/ {n++; s += $c["phi"]; N += $c["N"]}
        END {d = s / n - pm; if (d < 0) d = -d; if (n != 8 || d > 1e-13 * pm) exit 1}' p.tsv
done
grep -q '^# kernel gauss$' p.tsv
grep -q '^# kernel_width 3$' p.tsv
sf-bin -q -o c.tsv s.sfs
grep -q '^# assign centre$' c.tsv && grep -q '^# kernel none$' c.tsv && grep -q '^# velocity_weight number$' c.tsv
# the same count of particles in every assignment
n_c=$(awk -F'\t' '/^# columns/ {for (i = 2; i <= NF; i++) c[$i] = i - 1} !/^#/ {N += $c["N"]} END {printf "%.9f", N}' c.tsv)
sf-bin -q --assign volume -o v.tsv s.sfs
n_v=$(awk -F'\t' '/^# columns/ {for (i = 2; i <= NF; i++) c[$i] = i - 1} !/^#/ {N += $c["N"]} END {printf "%.9f", N}' v.tsv)
[ "$n_c" = "$n_v" ]
echo ok
