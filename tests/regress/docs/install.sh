# make install honours PREFIX and DESTDIR: every tool and man page lands there.
set -e
make --no-print-directory -s -C "$SF_TOP" install DESTDIR="$PWD/inst" PREFIX=/opt/sf > install.log
for t in "$SF_TOP"/bin/sf-*; do
    [ -x "inst/opt/sf/bin/${t##*/}" ] || { echo "missing inst/opt/sf/bin/${t##*/}"; exit 1; }
done
for m in "$SF_TOP"/man/*.[157]; do
    s=${m##*.}
    [ -f "inst/opt/sf/share/man/man$s/${m##*/}" ] || { echo "missing man page ${m##*/}"; exit 1; }
done
inst/opt/sf/bin/sf-init --version | grep -q "sf"
echo ok
