#!/bin/sh
# sf-run with the overdamped integrator: 40 steps == 20 | 20 (byte-identical
# arrays and headers but the history), for Heun and Euler, on a small dense
# sheared box with every effect; the solver metadata is there.
set -e
export OMP_NUM_THREADS=1
check="$SF_PYTHON $SF_TOP/tests/regress/sf-init/sfcheck.py"
sf-init -q -n 100 -p 0.55 -s 3 --shear-rate 0.01 -o init.sf
for method in heun euler; do
    cat > od.scene <<EOS
flow shear
  shear_rate 0.01
integrator overdamped
  method $method
effect contact
  stiffness 1e4
effect lubrication
effect lubrication_tangential
effect drag
EOS
    sf-run -q -n 40 od.scene < init.sf > a.sf
    sf-run -q -n 20 od.scene < init.sf | sf-run -q -n 20 > b.sf
    $check a.sf same=b.sf key=sf.run.integrator:overdamped key=sf.run.method:$method key=step:40
    for k in solver_iterations solver_residual solver_iterations_total solver_solves dt_by; do
        grep -a -q "^sf.run.$k " a.sf || { echo "missing sf.run.$k"; exit 1; }
    done
done
