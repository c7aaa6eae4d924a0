# Frames sf-run writes carry what it computes (issue 12 item 4): an input from
# sf-fluct loses delta_u, window_count and sf.fluct.* (stale once the
# particles move), and -v says so; an overdamped checkpoint restarted with
# Verlet loses the overdamped keys and fields. A restart frame whose
# metadata is not of its key's type is an error naming the key, not a 0.
set -e
sf-init -q -b 10,20,10 -p 0.5 -s 2 --flow kolmogorov --amplitude 0.05 > init.sf
sf-run -q -n 10 "$SF_TOP/pipelines/scenes/kolmogorov-overdamped.scene" < init.sf > od.sf
sf-fluct -q od.sf > fl.sf
grep -aq '^field delta_u' fl.sf && grep -aq '^sf.fluct.epsilon' fl.sf
sf-run -v -n 5 < fl.sf > out.sf 2> err.txt
grep -q "field delta_u, field window_count, metadata sf.fluct.epsilon" err.txt || { cat err.txt; exit 1; }
if grep -aq '^field delta_u\|^field window_count\|^sf.fluct' out.sf; then echo "stale fields passed through"; exit 1; fi
# on into sf-fluct: its fields again, computed from the new velocities
sf-fluct -q out.sf | grep -aq '^field delta_u'
# another integrator: the overdamped keys and checkpoint fields go
printf 'flow kolmogorov\n  amplitude 0.05\nintegrator verlet\neffect contact\neffect drag\n' > v.scene
sf-run -v -n 5 v.scene < od.sf > v.sf 2> err.txt
grep -q "metadata sf.run.solver_solves" err.txt || { cat err.txt; exit 1; }
if grep -aq '^sf.run.solver\|^sf.run.method' v.sf; then echo "overdamped keys passed through"; exit 1; fi
# a corrupt counter in a restart frame (a valid frame: trailer recomputed):
# exit 1, the key and value named
setmeta() { # KEY VALUE < one-frame stream > stream
    "$SF_PYTHON" -c '
import re, struct, sys, zlib
key, value = sys.argv[1].encode(), sys.argv[2].encode()
d = sys.stdin.buffer.read()
assert d[-16:-12] == b"SFCK"
body = re.sub(rb"\n" + re.escape(key) + rb" [^\n]*\n", b"\n" + key + b" " + value + b"\n", d[:-16], count=1)
sys.stdout.buffer.write(body + b"SFCK" + struct.pack("<IQ", zlib.crc32(body), len(body)))
' "$1" "$2"
}
refused() { # KEY VALUE MESSAGE: the frame with KEY set to VALUE is refused, exit 1, MESSAGE
    setmeta "$1" "$2" < od.sf > bad.sf
    set +e
    sf-run -q -n 5 < bad.sf > /dev/null 2> err.txt
    st=$?
    set -e
    [ "$st" -eq 1 ] || { echo "$1 $2: exit status $st"; cat err.txt; exit 1; }
    grep -q "$3" err.txt || { cat err.txt; exit 1; }
}
refused sf.run.solver_solves many "metadata sf.run.solver_solves: expected an integer.*got 'many'"
refused sf.run.dt_by sometimes "metadata sf.run.dt_by: expected one of disp_max|dt_max|strain_max|fixed|none, got 'sometimes'"
echo ok
