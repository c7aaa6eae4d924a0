# Every figure script draws a PNG of non-trivial size from the fixture tables
# alone (tests/fixtures/pipelines: a Kolmogorov sin and sin^3 profile, a
# homogeneous profile, a collapse table, a law with sigmas, a banded prediction).
set -eu
F=$SF_FIXTURES/pipelines
P=$SF_TOP/pipelines/plots
command -v gnuplot >/dev/null || { echo "gnuplot missing"; exit 1; }
check_png() { # file
    [ -f "$1" ] || { echo "no $1"; exit 1; }
    size=$(wc -c < "$1")
    [ "$size" -gt 20000 ] || { echo "$1: only $size bytes"; exit 1; }
    head -c 8 "$1" | od -An -c | grep -q 'P   N   G' || { echo "$1: not a PNG"; exit 1; }
    echo "$1 $size bytes"
}
here=$(pwd)
cd "$P"
gnuplot -e "file='$F/kol-L14-phi0.55.tsv'; out='$here/fig1.png'" fig1.gp
gnuplot -e "file='$F/val-L14-phi0.55.tsv'; out='$here/fig1-sin3.png'" fig1.gp
gnuplot -e "hom='$F/hom-phi0.58.tsv'; inh='$F/kol-L14-phi0.55.tsv $F/val-L14-phi0.55.tsv'; collapse='$F/collapse.tsv'; law='$F/law.txt'; out='$here/fig2.png'" fig2.gp
gnuplot -e "hom=''; inh='$F/kol-L14-phi0.55.tsv'; collapse='$F/collapse.tsv'; law='$F/law.txt'; out='$here/fig2-inh.png'" fig2.gp 2>> err.txt
gnuplot -e "sim='$F/val-L14-phi0.55.tsv'; pred='$F/pred-L14-phi0.55.tsv'; out='$here/fig3.png'" fig3.gp 2> err.txt
cd "$here"
for f in fig1.png fig1-sin3.png fig2.png fig2-inh.png fig3.png; do check_png $f; done
# gnuplot reports plotting problems on stderr without failing: none expected
! grep -i 'warning\|error' err.txt
# a missing argument is a usage error, not an empty picture
cd "$P"
if gnuplot -e "out='$here/x.png'" fig1.gp 2>/dev/null; then echo "fig1.gp without file= succeeded"; exit 1; fi
echo ok
