# A frame written by sf-run is a checkpoint: -n 200 equals -n 100 | -n 100
# (same thread count) byte for byte, apart from the history line (and the
# frame's CRC trailer, which covers the history too).
set -e
sf-init -b 14,14,14 -p 0.5 -s 2 -q > init.sf
cat > full.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect lubrication
effect lubrication_tangential
effect drag
S
sf-run -q -j 2 -n 200 full.scene < init.sf > a.sf
sf-run -q -j 2 -n 100 full.scene < init.sf | sf-run -q -j 2 -n 100 > b.sf
grep -av '^history ' a.sf | head -c -16 > a.nohist
grep -av '^history ' b.sf | head -c -16 > b.nohist
cmp a.nohist b.nohist
grep -aq '^step 200$' b.sf
grep -aq '^sf.run.dt 8.8888888888888' a.sf
echo ok
