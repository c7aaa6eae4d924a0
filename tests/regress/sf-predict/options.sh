# Usage errors exit 2 with a one-line message; --help lists the options;
# the Lorentzian solver runs and labels its fit; mass is exact by construction.
set -e
sf-predict --help | grep -q -- '--least-squares'
for bad in "--phi 0.7" "--phi x" "--Ly 100 --block-width 3" "--solver nope" "--closure x" "--drag -1" "--bogus" "extra" \
           "--formulation x" "--domain x" "--starts 0" "--domain quarter --forcing 1:1,2:0.3" "--comparison c.tsv" \
           "--forcing cos" "--forcing 1:1,1:2" "--law papr" "--formulation paper --domain quarter" "--derive-forcing x.tsv"; do
    set +e; sf-predict $bad -o out.tsv 2>err; rc=$?; set -e
    [ "$rc" = 2 ] || { echo "$bad: exit $rc"; exit 1; }
    grep -q '^sf-predict: error: ' err || { echo "$bad: message"; cat err; exit 1; }
done
printf '# sf-law 1\nalpha = 4.1\n' > bad.law
set +e; sf-predict --law bad.law 2>err; rc=$?; set -e
[ "$rc" = 1 ] && grep -q "bad.law:2: missing required parameter 'phi_J'" err
sf-predict --formulation paper --drag literal --solver lorentzian --phi 0.55 --least-squares -o lz.tsv 2>/dev/null
grep -q '^# solver lorentzian' lz.tsv
grep -q '^# lorentzian_peaks 2$' lz.tsv
awk '/^# mass_error/{m = $3 < 0 ? -$3 : $3; if (!(m < 1e-12)) exit 1}' lz.tsv
