# Run lengths sf-run cannot count are refused before step 0, with one clear
# line and exit 2 (they used to overflow the step count and exit 0 with an
# empty output): --time 1e300, --strain 1e30, Verlet --dt 1e-300, an
# overdamped run whose dt_max is 1e-300 (viscosity 1e-300); a frame whose
# step leaves no room for the run. An adaptive step too short to advance the
# time (a frame at time 1e20) stops with an error instead of running forever.
set -e
edit="/usr/bin/python3 $SF_TOP/tests/lib/sfedit.py"
sf-init -q -n 30 -p 0.3 -s 1 --shear-rate 0.05 -o init.sf
cat > v.scene <<'S'
flow shear
  shear_rate 0.05
integrator verlet
effect contact
effect drag
S
expect() { # status pattern command...
    st=$1 pat=$2; shift 2
    if timeout 60 "$@" > out 2> err; then rc=0; else rc=$?; fi
    [ "$rc" -eq "$st" ] || { echo "$*: exit $rc, expected $st" >&2; cat err >&2; exit 1; }
    [ "$(wc -l < err)" -eq 1 ] || { echo "$*: expected one line on stderr" >&2; cat err >&2; exit 1; }
    grep -q "$pat" err || { echo "$*: message lacks '$pat'" >&2; cat err >&2; exit 1; }
}
expect 2 "^sf-run: error: --time: 1e+300 / dt = .* steps (dt = .*), more than 2^62$" sf-run -q --time 1e300 v.scene -i init.sf
expect 2 "^sf-run: error: --strain: 1e+30 / dt = .*, more than 2^62$" sf-run -q --strain 1e30 v.scene -i init.sf
expect 2 "^sf-run: error: --time: 1 / dt = 1e+300 steps" sf-run -q --time 1 --dt 1e-300 --force v.scene -i init.sf
{ echo 'viscosity 1e-300'; sed 's/verlet/overdamped/' v.scene; } > od.scene
expect 2 "^sf-run: error: --time: 1 / dt = .*more than 2^62" sf-run -q --time 1 od.scene -i init.sf
$edit init.sf late.sf step=9223372036854775000
expect 2 "^sf-run: error: late.sf: step 9223372036854775000 + 1000 steps overflows the step counter$" sf-run -q -n 1000 v.scene -i late.sf
sed 's/verlet/overdamped/' v.scene > od1.scene
$edit init.sf old.sf time=1e20
expect 1 "^sf-run: error: step 0: the adaptive dt .* too short to advance the time 1e+20" sf-run -q --time 1 od1.scene -i old.sf
echo ok
