# The drag columns describe a force that acted: with the scene's drag effect
# they are numbers; a scene without one (contact and lubrication only) gives
# NaN drag and sigma_xy_drag and drag_radius none in the header, not the drag
# a Stokes term would have had.
set -e
sf-init -q -n 120 -p 0.45 -s 3 --flow kolmogorov --amplitude 0.05 -o init.sf
printf 'flow kolmogorov\n  amplitude 0.05\nintegrator verlet\neffect contact\neffect lubrication\n%s' "" > nodrag.scene
printf 'flow kolmogorov\n  amplitude 0.05\nintegrator verlet\neffect contact\neffect lubrication\neffect drag\n' > drag.scene
for s in nodrag drag; do
    sf-run -q -n 20 -e 10 $s.scene -i init.sf -o $s.sf
    sf-bin -q -n 4 $s.sf > $s.tsv
done
col() { # TABLE NAME: the column's values, one per line
    awk -F'\t' -v c="$2" '/^#/ {next} !h {for (i = 1; i <= NF; i++) if ($i == c) k = i; h = 1; next} {print $k}' "$1"
}
[ "$(col nodrag.tsv drag | sort -u)" = nan ] || { echo "drag without a drag effect:"; col nodrag.tsv drag; exit 1; }
[ "$(col nodrag.tsv sigma_xy_drag | sort -u)" = nan ] || { echo "sigma_xy_drag without a drag effect"; exit 1; }
grep -q '^# drag_radius none$' nodrag.tsv || { grep drag_radius nodrag.tsv; exit 1; }
if col drag.tsv drag | grep -qi nan; then echo "NaN drag with the drag effect"; exit 1; fi
grep -q '^# drag_radius own$' drag.tsv
echo ok
