# A kill can stop sf-run's rewrite of the last step/time chunk between two
# pages, leaving the rows of the last complete flush as they were and the
# chunk's Fletcher32 checksum stale (seen in tests/regress/io/kill-long.sh).
# In a file sf wrote, such a chunk is read without the check, with a
# warning, and the file reads to the same frames; in a file sf did not write
# a checksum failure stays an error.
set -e
export OMP_NUM_THREADS=1
sf-init -q -n 60 -p 0.4 -s 2 --shear-rate 0.05 -o init.sf
printf 'flow shear\n  shear_rate 0.05\nintegrator verlet\neffect contact\neffect drag\n' > s.scene
sf-run -q -n 200 -e 10 s.scene -i init.sf -o run.h5
sf-fluct -e 1 run.h5 > good.sf
# flip the stored checksum (the chunk's last 4 bytes) of /particles/all/position/step's last chunk
"$SF_PYTHON" - run.h5 <<'PY'
import sys, h5py
path = sys.argv[1]
with h5py.File(path, "r") as f:
    d = f["/particles/all/position/step"]
    info = d.id.get_chunk_info(d.id.get_num_chunks() - 1)
    off, size = info.byte_offset, info.size
with open(path, "r+b") as g:
    g.seek(off + size - 4)
    b = bytearray(g.read(4))
    g.seek(off + size - 4)
    g.write(bytes(x ^ 0xFF for x in b))
PY
sf-fluct -e 1 run.h5 > torn.sf 2> err
grep -q "position fails its checksum (a write torn by a kill): read without the check" err || { cat err; exit 1; }
cmp good.sf torn.sf || { echo "the frames differ after the checksum failure"; exit 1; }
# not sf's file: the creator renamed, the failure is an error
"$SF_PYTHON" -c '
import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    f["/h5md/creator"].attrs["name"] = "other"
' run.h5
if sf-fluct -q -e 1 run.h5 > /dev/null 2> err2; then echo "a foreign file with a bad checksum was read"; exit 1; fi
echo ok
