# Same seed: identical bytes (stdout, -o, any number of threads, also for a
# box large enough to use the threaded loops); other seed: different bytes.
set -e
export SF_HISTORY_TIME=2000-01-01T00:00:00Z
sf-init -q --box 16,16,16 --phi 0.6 --seed 11 > a.sf
sf-init -q --box 16,16,16 --phi 0.6 --seed 11 > b.sf
cmp a.sf b.sf
sf-init -q --box 16,16,16 --phi 0.6 --seed 12 > c.sf
if cmp -s a.sf c.sf; then echo "different seeds gave identical frames" >&2; exit 1; fi
sf-init -q --box 16,16,16 --phi 0.6 --seed 11 -o d.sf
"$SF_PYTHON" "$SF_TOP/tests/regress/sf-init/sfcheck.py" a.sf same=d.sf
sf-init -q --box 16,16,16 --phi 0.6 --seed 11 -z > e.sf.gz
gzip -dc e.sf.gz > e.sf
"$SF_PYTHON" "$SF_TOP/tests/regress/sf-init/sfcheck.py" a.sf same=e.sf
# 4285 particles (threaded above 4096)
OMP_NUM_THREADS=1 sf-init -q --box 40,42,40 --phi 0.5 > t1.sf
OMP_NUM_THREADS=2 sf-init -q --box 40,42,40 --phi 0.5 > t2.sf
cmp t1.sf t2.sf
grep -a -q '^n 4285$' t1.sf
# the seed and every knob are in the frame
for key in seed sf.init.phi sf.init.max_overlap sf.init.phi_target sf.init.ratio sf.init.large_fraction \
    sf.init.max_overlap_limit sf.init.phi_start sf.init.growth_step sf.init.max_steps sf.init.flow \
    sf.init.rng sf.init.count sf.init.n_large; do
    grep -a -q "^$key " a.sf || { echo "missing header key $key" >&2; exit 1; }
done
grep -a -q '^seed 11$' a.sf
grep -a -q '^history 2000-01-01T00:00:00Z sf-init -q --box 16,16,16 --phi 0.6 --seed 11$' a.sf
