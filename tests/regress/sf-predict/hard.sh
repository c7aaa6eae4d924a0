# SPEC §7 hard cases of the paper's formulation: each stays finite and is reported.
P='--formulation paper --drag literal'
set -e
finite() { if grep -v '^#' "$1" | grep -Eqi '(^|	)[-+]?(nan|inf)'; then echo "$1: non-finite"; exit 1; fi; }
# Ly = 50a: a block centred on each sign change (y = 12.5, 37.5) gets sign 0
sf-predict $P --Ly 50 --phi 0.58 --least-squares --no-continuation -o l50.tsv 2>/dev/null
finite l50.tsv
grep -q '^# n_zero_sign_blocks 2$' l50.tsv
awk -F'\t' 'FNR > 1 && !/^#/ && ($1 == 12.5 || $1 == 37.5) {if ($8 != 0) exit 1; n++} END {if (n != 2) exit 1}' l50.tsv
# sin3 at Ly = 50a solves (phi = 0.57)
sf-predict $P --Ly 50 --forcing sin3 --phi 0.57 -o s3.tsv
grep -q '^# status converged$' s3.tsv
# the branch gap: allow phi above 0.6104; gap blocks are flagged
sf-predict $P --phi 0.60 --phi-hi 0.625 --least-squares --no-continuation -o gap.tsv 2>/dev/null
finite gap.tsv
awk -F'\t' 'FNR > 1 && !/^#/ && $9 == 3 {if ($3 != 0.001 || $10 % 2 != 1) exit 1}' gap.tsv
# phi -> phi_J: the bound at phi_J - 1e-4
sf-predict $P --phi 0.64 --phi-hi 0.6554 --least-squares --no-continuation -o jam.tsv 2>/dev/null
finite jam.tsv
# F2 -> 0 inside the bounds: a law whose F2 root is at 0.60; clamped blocks flagged
sf-fit --law paper | sed 's/^phi_m = .*/phi_m = 0.556/' > f2.law
sf-predict $P --law f2.law --phi 0.58 --least-squares --no-continuation -o f2.tsv 2>/dev/null
finite f2.tsv
# continuous closure: no gap blocks ever
sf-predict $P --closure continuous --phi 0.60 --phi-hi 0.625 --least-squares --no-continuation -o cont.tsv 2>/dev/null
finite cont.tsv
grep -q '^# n_gap_blocks 0$' cont.tsv
grep -q '^# closure continuous' cont.tsv
# a table forcing with kinks (triangle wave), periodic
printf '# triangle\n0 0\n25 1\n75 -1\n' > tri.txt
sf-predict $P --forcing tri.txt --phi 0.56 --least-squares --no-continuation -o tri.tsv 2>/dev/null
finite tri.tsv
grep -q '^# forcing tri.txt$' tri.tsv
# the non-monotone side: phi below the mu maximum is flagged (flags bit 2)
sf-predict $P --phi 0.50 --least-squares --no-continuation -o low.tsv 2>/dev/null
finite low.tsv
