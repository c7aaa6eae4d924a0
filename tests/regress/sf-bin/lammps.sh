# A LAMMPS dump and the equivalent sf stream bin to identical tables (all but
# the input and history lines), with and without sf-fluct in between, for an
# orthogonal box and a triclinic (Lees-Edwards) one. The dumps have no TIME
# item, so their time is the step (sf_lammps_set_timestep): frame_interval
# and frame_strain differ and are left out too.
set -e
F=$SF_FIXTURES/lammps
for c in ortho tri; do
    sf-bin -q -n 4 "$F/$c.dump" > dump.tsv
    sf-bin -q -n 4 "$F/$c.sfs" > sfs.tsv
    grep -v -e '^# input' -e '^# history' -e '^# frame_interval' -e '^# frame_strain' dump.tsv > a
    grep -v -e '^# input' -e '^# history' -e '^# frame_interval' -e '^# frame_strain' sfs.tsv > b
    cmp a b || { diff a b | head; exit 1; }
    sf-fluct -q -e 0.5 "$F/$c.dump" | sf-bin -q -n 4 > dump.tsv
    sf-fluct -q -e 0.5 "$F/$c.sfs" | sf-bin -q -n 4 > sfs.tsv
    grep -v -e '^# input' -e '^# history' -e '^# frame_interval' -e '^# frame_strain' dump.tsv > a
    grep -v -e '^# input' -e '^# history' -e '^# frame_interval' -e '^# frame_strain' sfs.tsv > b
    cmp a b || { diff a b | head; exit 1; }
    grep -q '^# fluct_epsilon 0.5$' a
    # delta_u is defined in every non-empty block
    awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next} !/^#/ && $c["N"] > 0 && $c["delta_u"] == "nan" {exit 1}' a
    grep -q "^# frames 4$" a
done
grep -q '^# boundary lees_edwards$' a
grep -q '^# kind homogeneous$' a
echo ok
