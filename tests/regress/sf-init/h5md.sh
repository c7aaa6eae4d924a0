# -o run.h5 writes H5MD that h5py reads back: positions, radii, velocities,
# box and the sf-init metadata equal the stream output of the same command.
set -e
sf-init -q --box 12,14,12 --phi 0.5 --seed 4 --shear-rate 0.2 -o run.h5
sf-init -q --box 12,14,12 --phi 0.5 --seed 4 --shear-rate 0.2 > run.sf
[ -z "$(ls -A | grep '^\.run')" ] || { echo "temporary left behind" >&2; exit 1; }
"$SF_PYTHON" -c "
import sys, h5py, numpy as np
sys.path.insert(0, '$SF_TOP/tests/regress/sf-init')
from sfcheck import read_frame
h, a = read_frame('run.sf')
f = h5py.File('run.h5', 'r')
p = f['particles/all']
for name in ('position', 'velocity', 'radius', 'species', 'id'):
    v = p[name + '/value'][0]
    if not np.array_equal(v.reshape(a[name].shape), a[name]):
        sys.exit('h5md ' + name + ' differs from the stream')
edges = np.diag(p['box/edges/value'][0]) if p['box/edges/value'].ndim == 3 else p['box/edges/value'][0]
if not np.array_equal(edges, [float(x) for x in h['box'].split()]):
    sys.exit('box differs')
meta = f['observables/sf_meta/value'][0].tobytes().split(b'\\0', 1)[0].decode()  # a NUL-padded row of bytes
if 'sf.init.phi ' + h['sf.init.phi'] not in meta or 'seed 4' not in meta:
    sys.exit('metadata missing from the h5md file')
"
