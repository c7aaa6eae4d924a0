# The paper's Fig. 1 case (sin, phi = 0.60, Ly = 100a) has no solution of the
# paper-literal model: exit 1 with a message and no output; --least-squares
# gives the best fit, labelled, finite, with its residual and mass error.
set -e
if sf-predict --formulation paper --drag literal --phi 0.60 --no-continuation -o p.tsv 2>err; then echo "expected failure"; exit 1; fi
grep -q 'sf-predict: error: no solution within tolerance' err
test ! -e p.tsv
sf-predict --formulation paper --drag literal --phi 0.60 --least-squares -o p.tsv 2>err
grep -q '^# status best-fit' p.tsv
grep -q 'best fit only' err
if grep -v '^#' p.tsv | grep -Eqi '(^|	)[-+]?(nan|inf)'; then exit 1; fi
awk '/^# residual_norm/{if (!($3 > 1e-6)) exit 1} /^# mass_error/{if (!($3 < -1e-3)) exit 1}' p.tsv
# the flow formulation (the default) has the solution the paper's lacks
sf-predict --phi 0.60 -o f.tsv 2>err
grep -q '^# status converged$' f.tsv
grep -q '^# admissible yes$' f.tsv
# and where no admissible solution exists (the forcing needs a stress above the
# law's largest mu) it says why, exits 1 and writes nothing
if sf-predict --phi 0.55 -o g.tsv 2>err; then echo "expected failure"; exit 1; fi
grep -q "sf-predict: error: no admissible solution for sin at phi = 0.55, Ly = 100: the forcing needs |sigma_xy|/P above the law's largest mu = 2.4" err
test ! -e g.tsv
