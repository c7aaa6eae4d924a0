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
# compared, J's band is that of J as it is compared (central differences of
# each sample's block velocities): it holds the predicted J it is drawn around
# (the quantiles of the local J did not, where J falls steeply to a plane of
# zero shear)
sf-predict --law law.txt --phi 0.57 --bands 20 --seed 7 --compare p.tsv --comparison cmp.tsv -o b4.tsv 2>err
awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; next} /^#/ {next}
    {n++; j = $c["J_pred"]; if (j >= $c["J_pred_lo"] - 1e-12 && j <= $c["J_pred_hi"] + 1e-12) in_++}
    END {print in_ "/" n " blocks hold the predicted J in its band"; if (n < 50 || in_ < 0.9 * n) exit 1}' cmp.tsv
# --band-level: 90% bands hold the one-sigma ones; --model-error adds the
# law's discrepancy in quadrature (phi absolute, J and mu in the logarithm)
sf-predict --law law.txt --phi 0.57 --bands 20 --seed 7 -o s1.tsv
sf-predict --law law.txt --phi 0.57 --bands 20 --seed 7 --band-level 0.9 -o s9.tsv
sf-predict --law law.txt --phi 0.57 --bands 20 --seed 7 --band-level 0.9 --model-error phi=0.01,mu=0.1 -o sm.tsv
grep -q '^# bands_quantiles 0.05 0.95 (central 0.9)$' s9.tsv
grep -q '^# model_error phi 0.01, ln J 0, ln mu 0.1 ' sm.tsv
for f in s1 s9 sm; do grep -v '^#' $f.tsv > $f.dat; done
paste s1.dat s9.dat sm.dat | awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) if (!c[$i]) c[$i] = i; w = NF / 3; next} /^#/ {next}
    {p = $c["phi"]; l1 = $c["phi_lo"]; h1 = $c["phi_hi"]; l9 = $(c["phi_lo"] + w); h9 = $(c["phi_hi"] + w)
     lm = $(c["phi_lo"] + 2 * w); hm = $(c["phi_hi"] + 2 * w); m = $c["mu"]; mlo = $(c["mu_lo"] + 2 * w)
     if (l9 > l1 + 1e-12 || h9 < h1 - 1e-12) {print "y " $1 ": the 90% band is inside the one-sigma band"; exit 1}
     if (p - lm < 1.6448 * 0.01 - 1e-9 || hm - p < 1.6448 * 0.01 - 1e-9) {print "y " $1 ": phi band narrower than the model error"; exit 1}
     if (log(m / mlo) < 1.6448 * 0.1 - 1e-9) {print "y " $1 ": mu band narrower than the model error"; exit 1}}'
! sf-predict --law law.txt --phi 0.57 --model-error phi=0.01 -o x.tsv 2> err
grep -q 'give --bands' err
! sf-predict --law law.txt --phi 0.57 --bands 4 --model-error theta=1 -o x.tsv 2> err
grep -q "model-error: expected phi=X" err
! sf-predict --law law.txt --phi 0.57 --bands 4 --band-level 1.5 -o x.tsv 2> err
grep -q "band-level" err
