# man/sf-effects.7 matches `sf-run --list-effects`: every component and every
# parameter of the catalogue (`make man` regenerates the page body with effects-man.py).
set -e
sf-run --list-effects > list.txt
page="$SF_TOP/man/sf-effects.7"
python3=$SF_PYTHON
$python3 "$(dirname "$0")/effects-man.py" < list.txt > body.txt 2>/dev/null \
    || $python3 "$SF_TOP/tests/regress/sf-run/effects-man.py" < list.txt > body.txt
# the generated body must appear verbatim in the page
while IFS= read -r line; do
    grep -qxF -- "$line" "$page" || { echo "man/sf-effects.7 lacks: $line (make man regenerates it)"; exit 1; }
done < body.txt
n=$(grep -c '^\.Ss ' "$page"); m=$(grep -c '^[a-z]' list.txt)
[ "$n" -eq "$m" ] || { echo "man page has $n components, catalogue $m"; exit 1; }
echo ok
