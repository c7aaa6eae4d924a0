# --every-time T / --every-strain S write a frame whenever the engine time
# (strain) crosses a multiple of T (S), plus the last frame; with Verlet's
# fixed dt the steps are predictable. The overdamped integrator (adaptive dt)
# writes one frame per multiple too. Frames written this way carry the stress.
set -e
sf-init -b 12,12,12 -p 0.3 -s 1 -q > init.sf
printf 'flow shear\n  shear_rate 0.01\nintegrator verlet\neffect contact\neffect lubrication\neffect drag\n' > s.scene
sf-run -q -n 100 --dt 1e-4 --every-time 0.001 s.scene < init.sf > out.sf
want=$(awk 'BEGIN { for (s = 1; s <= 100; s++) if (int(s * 1e-4 / 0.001 + 1e-9) > int((s - 1) * 1e-4 / 0.001 + 1e-9) || s == 100) printf "%d ", s }')
got=$(grep -a '^step ' out.sf | sed 's/step //' | tr '\n' ' ')
[ "$got" = "$want" ] || { echo "every-time steps: got '$got', want '$want'"; exit 1; }
# strain: shear rate 0.01, so strain 1e-5 = time 1e-3: the same frames
sf-run -q -n 100 --dt 1e-4 --every-strain 1e-5 s.scene < init.sf > out2.sf
[ "$(grep -a '^step ' out2.sf | sed 's/step //' | tr '\n' ' ')" = "$want" ] || { echo "every-strain differs"; exit 1; }
# a second run continuing from the first keeps to the same multiples of the time
sf-run -q -n 30 --dt 1e-4 --every-time 0.001 < out.sf > out3.sf
got=$(grep -a '^step ' out3.sf | sed 's/step //' | tr '\n' ' ')
[ "$got" = "110 120 130 " ] || { echo "continued run: got '$got'"; exit 1; }
# only one of the frame options
set +e; sf-run -n 5 -e 2 --every-time 0.1 s.scene < init.sf > /dev/null 2> err.txt; st=$?; set -e
[ "$st" -eq 2 ] && grep -q 'give only one' err.txt || { echo "two frame options: exit $st"; cat err.txt; exit 1; }
# overdamped: adaptive dt, frames by time
printf 'flow shear\n  shear_rate 0.01\nintegrator overdamped\neffect contact\neffect lubrication\neffect drag\n' > o.scene
sf-run -q --strain 0.02 --every-strain 0.005 o.scene < init.sf > od.sf
n=$(grep -ac '^step ' od.sf)
[ "$n" -ge 4 ] && [ "$n" -le 5 ] || { echo "overdamped: $n frames"; grep -a '^time' od.sf; exit 1; }
echo ok
