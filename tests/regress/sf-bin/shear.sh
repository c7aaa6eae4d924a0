# An affine shear frame from sf-init (Lees-Edwards, u_x = G (y - Ly/2)):
# the periodic central differences, continued across the boundary with the
# jump G*Ly, average to G exactly (sum over blocks telescopes); the
# metadata name the flow, and the output (table and HDF5) is written atomically.
set -e
sf-init -q -b 8,12,8 -p 0.3 --shear-rate 0.25 -o s.sfs
sf-bin -w 2 -o prof.tsv --h5 prof.h5 s.sfs s.sfs 2> err.txt
grep -q 'steady state: P mean' err.txt
grep -q '^# kind homogeneous$' prof.tsv
grep -q '^# flow shear$' prof.tsv
grep -q '^# shear_rate 0.25$' prof.tsv
grep -q '^# realizations 2$' prof.tsv
grep -q '^# error_method realizations$' prof.tsv
grep -q '^# block_width 2$' prof.tsv
grep -q '^# history .*sf-init' prof.tsv
grep -q '^# history .*sf-bin -w 2' prof.tsv
grep -q '^# input s.sfs$' prof.tsv
! grep -qi nan prof.tsv
awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$i] = i; nc = NF; next}
    !/^#/ { n++; if (NF != nc) bad = 1; g += $c["gamma_dot"]; if ($c["gamma_dot_err"] != 0) bad = 1 }
    END { d = g / n - 0.25; if (d < 0) d = -d; if (bad || n != 6 || d > 1e-12) exit 1 }' prof.tsv
[ -f prof.h5 ] && ! ls .*.tmp.* 2>/dev/null
"$SF_PYTHON" - <<'PY'
import h5py
f = h5py.File("prof.h5", "r")
g = f["profile"]
assert len(g["y"]) == 6 and abs(g["gamma_dot"][:].mean() - 0.25) < 1e-12
kind = g.attrs["kind"]
assert (kind.decode() if isinstance(kind, bytes) else kind) == "homogeneous"
assert g["gamma_dot"].attrs["unit"] in (b"1/time", "1/time")
PY
echo ok
