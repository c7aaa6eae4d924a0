# make install honours PREFIX and DESTDIR: every tool and man page lands
# there, and under PREFIX/share/sf the scenes, the pipeline make files with
# their plot scripts, and sfio.py. Then the installed tree works from another
# directory with nothing of the source tree on PATH: a scene by bare name, a
# SF_PATH scene, a pipeline make file (SIZE=tiny, one run), sfio.
set -e
make --no-print-directory -s -C "$SF_TOP" install DESTDIR="$PWD/inst" PREFIX=/opt/sf > install.log
for t in "$SF_TOP"/bin/sf-*; do
    [ -x "inst/opt/sf/bin/${t##*/}" ] || { echo "missing inst/opt/sf/bin/${t##*/}"; exit 1; }
done
for m in "$SF_TOP"/man/*.[157]; do
    s=${m##*.}
    [ -f "inst/opt/sf/share/man/man$s/${m##*/}" ] || { echo "missing man page ${m##*/}"; exit 1; }
done
for f in "$SF_TOP"/pipelines/scenes/*.scene; do [ -f "inst/opt/sf/share/sf/scenes/${f##*/}" ]; done
for f in "$SF_TOP"/pipelines/*.mk; do [ -f "inst/opt/sf/share/sf/pipelines/${f##*/}" ]; done
for f in "$SF_TOP"/pipelines/plots/*.gp; do [ -f "inst/opt/sf/share/sf/pipelines/plots/${f##*/}" ]; done
[ -f inst/opt/sf/share/sf/python/sfio.py ]
inst/opt/sf/bin/sf-init --version | grep -q "sf"
# a real prefix, used from elsewhere
make --no-print-directory -s -C "$SF_TOP" install PREFIX="$PWD/prefix" > install2.log
P=$PWD/prefix
mkdir elsewhere && cd elsewhere
run() { env -i HOME="$PWD" PATH="$P/bin:/usr/bin:/bin" OMP_NUM_THREADS=1 SF_HISTORY_TIME=2000-01-01T00:00:00Z "$@"; }
run sf-init -q --phi 0.5 --box 7,14,7 --flow kolmogorov --amplitude 0.1 -o i.sf
run sf-run -q -n 3 -i i.sf kolmogorov-overdamped -o a.sf          # the installed scene, by name
run sf-run -q -n 3 -i i.sf kolmogorov-overdamped.scene -o b.sf
[ "$(grep -a "^scene " a.sf)" = "$(grep -a "^scene " b.sf)" ] && grep -a -q "^scene .*flow kolmogorov" a.sf
mkdir mine && sed 's/amplitude .*/amplitude 0.05/' "$P/share/sf/scenes/kolmogorov-overdamped.scene" > mine/slow.scene
run env SF_PATH="/nonexistent:$PWD/mine" sf-run -q -n 3 -i i.sf slow -o c.sf
grep -a -q 'amplitude 0.05' c.sf
if run sf-run -q -n 3 -i i.sf no-such-scene -o d.sf 2> err.txt; then exit 1; fi
grep -q "no-such-scene: no such scene file (looked in the working directory, SF_PATH" err.txt
# a pipeline from the installed make files, tools from the installed bin
run make --no-print-directory -f "$P/share/sf/pipelines/kolmogorov.mk" SIZE=tiny REALIZATIONS=1 KOL_STRAIN=0.02 \
    KOL_SKIP_STRAIN=0 QUIET=-q OUT=o > make.log 2>&1 || { cat make.log; exit 1; }
[ -s o/kol/L14-phi0.55.tsv ] && head -n 1 o/kol/L14-phi0.55.tsv | grep -q '^y	N	'
# sfio from its installed place
run "$SF_PYTHON" -c "import sys; sys.path.insert(0, '$P/share/sf/python'); import sfio
t = sfio.read_table('o/kol/L14-phi0.55.tsv'); assert t.columns[0] == 'y' and len(t) == 14
assert len(sfio.read_frames('a.sf')) == 1"
echo ok
