# Every man page renders without warnings; every tool answers --help (exit 0)
# and --version (with the library versions); every long option a tool lists in
# --help appears in its man page.
set -e
for m in "$SF_TOP"/man/*.[157]; do
    out=$(groff -mdoc -Tutf8 -ww -z "$m" 2>&1)
    [ -z "$out" ] || { echo "$m: $out"; exit 1; }
done
for t in "$SF_TOP"/bin/sf-*; do
    name=${t##*/}
    [ -f "$SF_TOP/man/$name.1" ] || { echo "$name: no man page man/$name.1"; exit 1; }
    "$t" --help > help.txt || { echo "$name --help failed"; exit 1; }
    "$t" --version > version.txt || { echo "$name --version failed"; exit 1; }
    grep -q "GSL" version.txt && grep -q "HDF5" version.txt && grep -q "zlib" version.txt \
        || { echo "$name --version lacks library versions"; exit 1; }
    page=$(groff -mdoc -Tascii -P-cbou "$SF_TOP/man/$name.1" 2>/dev/null)
    for opt in $(grep -o -- '--[a-z][a-z0-9-]*' help.txt | sort -u); do
        echo "$page" | grep -q -- "$opt" || { echo "$name: option $opt is in --help but not in man/$name.1"; exit 1; }
    done
done
echo ok
