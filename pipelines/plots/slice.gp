# pipelines/plots/slice.gp — a quick look at one configuration: the spheres cut
# by the plane z = z0 (discs of radius sqrt(r^2 - (z - z0)^2)), x across, y up,
# coloured by u_x (color='vx', default), by the volume fraction of the y-block
# of width 1 a each centre lies in, over the whole frame (color='phi'), by
# delta_u (color='delta_u') or by size (color='type').
# Reads a LAMMPS dump written by sf (any tool's -o FILE.lammpstrj); the last
# frame unless frame=K (0-based) is given.
#   sf-run -n 0 --initial -i run.sf -o last.lammpstrj
#   gnuplot -e "file='last.lammpstrj'; out='slice.png'; color='phi'" slice.gp
if (!exists("file")) { print "slice.gp: set file='frame.lammpstrj'"; exit status 2 }
if (!exists("out")) { out = "slice.png" }
if (!exists("color")) { color = "vx" }
if (!exists("frame")) { frame = -1 }
# one frame's particles with the columns it has, as "x y r_cut value" for the
# cut discs, and the box on a line "# box Lx Ly Lz"; z0 defaults to Lz/2
awk_prog = "awk -v want=" . frame . " -v what=" . color . " -v z0=" . (exists("z0") ? sprintf("%.17g", z0) : "-1") . " '\
  /^ITEM: TIMESTEP/ {k++; st=1; next} \
  /^ITEM: BOX BOUNDS/ {st=2; nb=0; next} \
  st==2 {nb++; lo[nb]=$1; hi[nb]=$2; L[nb]=$2-$1; if (NF==3 && nb==1) {hi[1]=$2-($3>0?$3:0); lo[1]=$1-($3<0?$3:0); L[1]=hi[1]-lo[1]} if (nb==3) st=0; next} \
  /^ITEM: ATOMS/ {for (i=3; i<=NF; i++) c[$i]=i-2; n=0; st=3; next} \
  /^ITEM:/ {st=0; next} \
  st==3 && (want < 0 || k-1 == want) {n++; X[n]=$c[\"x\"]; Y[n]=$c[\"y\"]; Z[n]=$c[\"z\"]; R[n]=(\"radius\" in c) ? $c[\"radius\"] : 1; \
     V[n]=(what in c) ? $c[what] : 0; lx=L[1]; ly=L[2]; lz=L[3]; last=k} \
  END {if (z0 < 0) z0=lz/2; nbk=int(ly+0.5); if (nbk<1) nbk=1; \
     for (i=1; i<=n; i++) {b=int(Y[i]/ly*nbk); if (b>=nbk) b=nbk-1; vol[b]+=4/3*3.141592653589793*R[i]^3} \
     printf \"# box %.17g %.17g %.17g %.17g\\n\", lx, ly, lz, z0; \
     for (i=1; i<=n; i++) {d=Z[i]-z0; if (d > lz/2) d-=lz; if (d < -lz/2) d+=lz; if (d*d < R[i]^2) { \
       b=int(Y[i]/ly*nbk); if (b>=nbk) b=nbk-1; v=(what==\"phi\") ? vol[b]/(lx*lz*ly/nbk) : V[i]; \
       printf \"%.17g %.17g %.17g %.17g\\n\", X[i], Y[i], sqrt(R[i]^2-d*d), v}}}' '" . file . "'"
box = system(awk_prog . " | head -n 1")
cut = "< " . awk_prog
Lx = real(word(box, 3)); Ly = real(word(box, 4)); Lz = real(word(box, 5)); zc = real(word(box, 6))
if (Lx <= 0 || Ly <= 0) { print "slice.gp: " . file . ": no frame with particles (a LAMMPS dump written by sf?)"; exit status 1 }
W = 600; H = int(W * Ly / Lx) + 60; H = (H > 1400) ? 1400 : (H < 300 ? 300 : H)
load system("dirname '" . ARG0 . "'") . "/common.gp"  # beside this script, whatever the working directory
set datafile separator whitespace
unset key; set size ratio -1
set xrange [0:Lx]; set yrange [0:Ly]; set xlabel "x / a"; set ylabel "y / a"
set cblabel (color eq "phi" ? "{/Symbol f} of the y-block" : color eq "vx" ? "u_x" : color)
set palette defined (0 "#3b4cc0", 1 "#dddddd", 2 "#b40426")
if (color eq "vx") { stats cut u 4 nooutput; m = (abs(STATS_min) > abs(STATS_max)) ? abs(STATS_min) : abs(STATS_max); set cbrange [-m:m] }
set title sprintf("cut at z = %.3g a through %s (%s)", zc, system("basename '" . file . "'"), color) font ",10"
set style fill solid 1.0 noborder
plot cut u 1:2:3:4 w circles lc palette
