# The pipeline shown in README.md works as written: run its code block with
# the strain cut to 0.2 and frames every 0.01 strain (so it takes a second),
# from the repository root's scenes, and check every stage made its output.
set -e
awk '/^## A pipeline/{p=1} p&&/^```sh/{c=1;next} c&&/^```/{exit} c' "$SF_TOP/README.md" > pipeline.sh
[ -s pipeline.sh ] || { echo "no pipeline block in README.md"; exit 1; }
grep -q 'sf-run' pipeline.sh
sed -e 's/--strain 10 /--strain 0.2 /' -e 's/--every-strain 0.05/--every-strain 0.01/' -e 's/--skip 100/--skip 5/' \
    -e "s|pipelines/|$SF_TOP/pipelines/|g" pipeline.sh > short.sh
sh -e short.sh 2> stderr.txt || { cat stderr.txt; exit 1; }
for f in init.sf profile.tsv law.txt predicted.tsv fig1.png; do
    [ -s "$f" ] || { echo "README pipeline made no $f"; cat stderr.txt; exit 1; }
done
head -n 1 profile.tsv | grep -q '^y	N	' && head -n 1 predicted.tsv | grep -q '^y	phi	'
echo ok
