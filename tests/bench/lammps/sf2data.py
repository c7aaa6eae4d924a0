#!/usr/bin/python3
"""Write a LAMMPS data file (atom_style sphere) from the first frame of an sf
H5MD file, so LAMMPS can run the same configuration as sf-run.
Usage: sf2data.py in.h5 out.data [shear]  (shear: triclinic box with xy = 0)"""
import sys
import h5py

src, dst = sys.argv[1], sys.argv[2]
tri = len(sys.argv) > 3 and sys.argv[3] == "shear"
with h5py.File(src, "r") as f:
    p = f["particles/all"]
    x = p["position/value"][0]
    r = p["radius/value"][0].reshape(-1)
    sp = p["species/value"][0].reshape(-1)
    e = p["box/edges/value"][0]
    L = [e[d][d] for d in range(3)] if e.ndim == 2 else list(e)
with open(dst + ".tmp", "w") as out:
    out.write("sf configuration from %s\n\n%d atoms\n2 atom types\n\n" % (src, len(r)))
    out.write("0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n" % tuple(L))
    if tri:
        out.write("0 0 0 xy xz yz\n")
    out.write("\nAtoms # sphere\n\n")
    for i in range(len(r)):
        out.write("%d %d %.17g 1 %.17g %.17g %.17g\n" % (i + 1, sp[i] + 1, 2 * r[i], x[i][0], x[i][1], x[i][2]))
import os
os.replace(dst + ".tmp", dst)
