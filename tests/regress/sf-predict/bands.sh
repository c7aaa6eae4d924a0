# --bands: seeded, reproducible, bands bracket the nominal profile; --compare
# against the prediction itself gives zero error, against a shifted copy the shift.
set -e
sf-predict --phi 0.57 -o p.tsv
# the paper's law with uncertainties on alpha and phi_J
sf-fit --law paper | sed -e 's/^alpha = .*/alpha = 4.1 +- 0.01/' -e 's/^phi_J = .*/phi_J = 0.6555 +- 0.0002/' > law.txt
sf-predict --law law.txt --phi 0.57 --bands 6 --seed 7 -o b1.tsv
sf-predict --law law.txt --phi 0.57 --bands 6 --seed 7 -o b2.tsv
grep -v "^# history" b1.tsv > x1; grep -v "^# history" b2.tsv > x2; cmp x1 x2
grep -q '^# bands_seed 7$' b1.tsv
head -n 1 b1.tsv | grep -q 'phi_lo	phi_hi	J_lo	J_hi'
awk -F'\t' 'FNR > 1 && !/^#/{if (!($11 <= $2 + 1e-12 || $12 >= $2 - 1e-12)) exit 1; if ($11 > $12) exit 1}' b1.tsv
sf-predict --compare p.tsv -o c.tsv 2>err
grep -q '^# compare_phi rms 0 max 0 n 100 nrms 0$' c.tsv
awk -F'\t' -v OFS='\t' -v OFMT='%.17g' -v CONVFMT='%.17g' 'FNR == 1 || /^#/{print; next} {$2 = $2 + 0.001; print}' p.tsv > shifted.tsv
sf-predict --compare shifted.tsv -o c2.tsv 2>err
awk '/^# compare_phi/{d = $4 - 0.001; if (d*d > 1e-24) exit 1; n = 1} END {if (!n) exit 1}' c2.tsv
grep -q 'compare phi: rms' err
# the paper's formulation makes bands too
sf-predict --formulation paper --drag literal --law law.txt --phi 0.55 --bands 4 --seed 7 -o b3.tsv
grep -q '^# bands_solved 4$' b3.tsv
