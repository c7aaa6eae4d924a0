# The paper's Fig. 1 case (sin, phi = 0.60, Ly = 100a) has no solution of the
# paper-literal model: exit 1 with a message and no output; --least-squares
# gives the best fit, labelled, finite, with its residual and mass error.
set -e
if sf-predict --phi 0.60 --no-continuation -o p.tsv 2>err; then echo "expected failure"; exit 1; fi
grep -q 'sf-predict: error: no solution within tolerance' err
test ! -e p.tsv
sf-predict --phi 0.60 --least-squares -o p.tsv 2>err
grep -q '^# status best-fit' p.tsv
grep -q 'best fit only' err
if grep -v '^#' p.tsv | grep -Eqi '(^|	)[-+]?(nan|inf)'; then exit 1; fi
awk '/^# residual_norm/{if (!($3 > 1e-6)) exit 1} /^# mass_error/{if (!($3 < -1e-3)) exit 1}' p.tsv
