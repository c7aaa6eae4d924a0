# The run tests/regress/io/kill.sh and kill-long.sh kill: sourced after
# `every` (frame cadence, steps) is set. Writes init.sf and s.scene, sets
# steps, and the reference ref.sf: the same run never killed.
sf-init -q -n 150 -p 0.45 -s 4 --shear-rate 0.05 -o init.sf
cat > s.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect lubrication
effect drag
S
steps=1500
sf-run -q -j 1 -n $steps -e $every s.scene -i init.sf -o ref.sf
