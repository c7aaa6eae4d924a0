# dt above the stability limit is refused (exit 2) with dt and dt/tau_lub in
# the message; --force runs it.
set -e
sf-init -b 12,12,12 -p 0.3 -s 1 -q > init.sf
printf 'flow shear\n  shear_rate 0.01\nintegrator verlet\neffect contact\neffect lubrication\neffect drag\n' > s.scene
set +e
sf-run -n 5 --dt 1e-3 s.scene < init.sf > out.sf 2> err.txt
st=$?
set -e
[ "$st" -eq 2 ] || { echo "exit status $st, expected 2"; cat err.txt; exit 1; }
grep -q 'dt = 0.001' err.txt && grep -q 'dt/tau_lub = 2.25' err.txt || { cat err.txt; exit 1; }
sf-run -q -n 5 --dt 1e-3 --force s.scene < init.sf > out.sf
grep -aq '^sf.run.dt_over_tau_lub 2.25' out.sf
# scene errors are usage errors too
printf 'flow shear\nintegrator verlet\neffect contact\n  stiffness -1\n' > bad.scene
set +e; sf-run -n 5 bad.scene < init.sf > /dev/null 2> err.txt; st=$?; set -e
[ "$st" -eq 2 ] || { echo "bad scene: exit $st"; exit 1; }
echo ok
