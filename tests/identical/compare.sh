#!/bin/sh
# Compare two corpus folders (tests/identical/corpus.sh): every file in
# either, byte for byte; HDF5 files by their h5dump text (the file layout may
# differ while the contents do not). Prints one line per difference and
# exits 1 when there is any.
#   sh tests/identical/compare.sh A B
set -u
a=$1 b=$2
diffs=0
for f in $( (cd "$a" && ls; cd "$b" && ls) | sort -u); do
    if [ ! -e "$a/$f" ] || [ ! -e "$b/$f" ]; then
        echo "only in one: $f"; diffs=$((diffs + 1)); continue
    fi
    case $f in
        *.h5)
            if command -v h5dump > /dev/null 2>&1; then
                h5dump "$a/$f" 2>&1 | sed 1d > "$a/.dump" ; h5dump "$b/$f" 2>&1 | sed 1d > "$b/.dump"
                cmp -s "$a/.dump" "$b/.dump" || { echo "differs: $f (h5dump)"; diffs=$((diffs + 1)); }
                rm -f "$a/.dump" "$b/.dump"
                continue
            fi ;;
    esac
    cmp -s "$a/$f" "$b/$f" || { echo "differs: $f"; diffs=$((diffs + 1)); }
done
echo "$diffs differences"
[ "$diffs" -eq 0 ]
