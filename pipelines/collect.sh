#!/bin/sh
# pipelines/collect.sh OUT DEST: copy what a study under OUT delivered into
# DEST (to commit): the tables (homogeneous, Kolmogorov, validation), the
# law and collapse, every prediction directory (val*/: predictions,
# block-by-block comparisons, comparison.tsv), the figures, and cpu.tsv: per
# case the realizations and the wall and CPU seconds of their runs (from the
# *.sf.time files, equilibration included). Trajectories stay under OUT.
# Every table already carries the commands that made it ('# history').
set -eu
[ $# -eq 2 ] || { echo "usage: pipelines/collect.sh OUT DEST" >&2; exit 2; }
out=$1 dest=$2
[ -d "$out" ] || { echo "collect.sh: $out: no such directory" >&2; exit 1; }
mkdir -p "$dest"
copy() { # SUBDIR GLOB...: copy matching files, keeping SUBDIR
    sub=$1; shift
    for g in "$@"; do
        for f in "$out"/$sub/$g; do
            [ -f "$f" ] || continue
            mkdir -p "$dest/$sub" && cp "$f" "$dest/$sub/"
        done
    done
}
copy hom 'phi*.tsv'
copy kol 'L*-phi*.tsv'
for d in "$out"/val*; do
    [ -d "$d" ] || continue
    copy "$(basename "$d")" '*.tsv'
done
copy fit law.txt collapse.tsv model-error.txt FALLBACK
copy figures '*.png'
{
    printf 'case\trealizations\twall_s\tcpu_s\n'
    for d in "$out"/hom/phi* "$out"/kol/L*-phi* "$out"/val/*-phi*; do
        [ -d "$d" ] || continue
        # rSEED.sf.time holds both stages (rSEED.eq.sf.time is the first alone)
        set --
        for t in "$d"/r*.sf.time; do
            case ${t##*/} in *.eq.sf.time) ;; r*.sf.time) [ -f "$t" ] && set -- "$@" "$t" ;; esac
        done
        [ $# -gt 0 ] || continue
        case=${d#"$out"/}
        cat "$@" | awk -v c="$case" -v n=$# '{w += $1; u += $2 + $3} END {printf "%s\t%d\t%.0f\t%.0f\n", c, n, w, u}'
    done
} > "$dest/cpu.tsv.tmp" && mv "$dest/cpu.tsv.tmp" "$dest/cpu.tsv"
awk -F'\t' 'NR > 1 {n += $2; w += $3; c += $4} END {printf "collect.sh: %d runs, %.1f CPU hours (%.1f wall hours summed over runs)\n", n, c/3600, w/3600}' "$dest/cpu.tsv" >&2
