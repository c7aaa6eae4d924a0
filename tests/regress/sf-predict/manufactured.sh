# The paper's formulation. Manufactured solution: choose phi(y), derive the forcing that balances it
# (Lambda = 1), solve back: phi and Lambda are recovered to solver tolerance.
set -e
awk 'BEGIN {printf "# sf-table 1\n# columns\ty\tphi\n# units\ta\t-\n";
  for (k = 0; k < 100; k++) { y = k + 0.5; printf "%.17g\t%.17g\n", y, 0.565 - 0.03*cos(4*3.141592653589793*y/100) } }' > phi.tsv
sf-predict --formulation paper --drag literal --derive-forcing phi.tsv -o forcing.txt
test "$(grep -vc '^#' forcing.txt)" = 100
sf-predict --formulation paper --drag literal --forcing forcing.txt --phi 0.565 -o back.tsv
grep -q '^# status converged$' back.tsv
awk '/^# Lambda /{d = $3 - 1; if (d*d > 1e-18) {print "Lambda", $3; exit 1}}' back.tsv
awk -F'\t' 'FNR == 1 || /^#/{next} NR == FNR {want[++n] = $2; next} {d = $2 - want[++m]; if (d*d > 1e-18) {print "phi", $1, $2; exit 1}}
  END {if (m != 100) {print "rows", m; exit 1}}' phi.tsv back.tsv
# sin3 with the bidisperse drag factor
awk 'BEGIN {printf "# sf-table 1\n# columns\ty\tphi\n# units\ta\t-\n";
  for (k = 0; k < 100; k++) { y = k + 0.5; printf "%.17g\t%.17g\n", y, 0.575 + 0.01*cos(8*3.141592653589793*y/100) } }' > phi3.tsv
sf-predict --formulation paper --derive-forcing phi3.tsv --forcing sin3 --drag bidisperse -o f3.txt
sf-predict --formulation paper --forcing f3.txt --phi 0.575 --drag bidisperse -o back3.tsv
grep -q '^# status converged$' back3.tsv
awk '/^# Lambda /{d = $3 - 1; if (d*d > 1e-18) {print "Lambda", $3; exit 1}}' back3.tsv
awk -F'\t' 'FNR == 1 || /^#/{next} NR == FNR {want[++n] = $2; next} {d = $2 - want[++m]; if (d*d > 1e-18) {print "phi", $1, $2; exit 1}}
  END {if (m != 100) {print "rows", m; exit 1}}' phi3.tsv back3.tsv
