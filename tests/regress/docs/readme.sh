# The pipeline shown in README.md works as written, in a new shell: sf is
# installed with `make install PREFIX=$HOME/.local` into a scratch home, and
# the block runs in a clean environment (HOME, PATH=/usr/bin:/bin, nothing
# else) from an empty directory, with the strain cut to 0.2 and frames every
# 0.01 strain (so it takes a second); every stage must make its output.
set -e
home=$PWD/home
make --no-print-directory -s -C "$SF_TOP" install PREFIX="$home/.local" > install.log
awk '/^## A pipeline/{p=1} p&&/^```sh/{c=1;next} c&&/^```/{exit} c' "$SF_TOP/README.md" > pipeline.sh
[ -s pipeline.sh ] || { echo "no pipeline block in README.md"; exit 1; }
grep -q 'sf-run' pipeline.sh && grep -q 'export PATH="$HOME/.local/bin:$PATH"' pipeline.sh
sed -e 's/--strain 10 /--strain 0.2 /' -e 's/--every-strain 0.05/--every-strain 0.01/' -e 's/--skip 100/--skip 5/' \
    pipeline.sh > short.sh
! grep -q "$SF_TOP" short.sh
mkdir work && cd work
env -i HOME="$home" PATH=/usr/bin:/bin sh -e ../short.sh 2> stderr.txt || { cat stderr.txt; exit 1; }
for f in init.sf profile.tsv law.txt predicted.tsv fig1.png; do
    [ -s "$f" ] || { echo "README pipeline made no $f"; cat stderr.txt; exit 1; }
done
head -n 1 profile.tsv | grep -q '^y	N	' && head -n 1 predicted.tsv | grep -q '^y	phi	'
# the scene came from the installed tree
grep -q "^# history .*sf-run .*kolmogorov-overdamped" profile.tsv
# the sfio block of README.md, with the installed module
awk '/^### Frames in Python/{p=1} p&&/^```python/{c=1;next} c&&/^```/{exit} c' "$SF_TOP/README.md" > sfio.py
grep -q 'sys.path.insert(0, os.path.expanduser("~/.local/share/sf/python"))' sfio.py
cp init.sf run.sf
env -i HOME="$home" PATH=/usr/bin:/bin "$SF_PYTHON" sfio.py > sfio.out || { cat sfio.out; exit 1; }
grep -q '^0 0.0 ' sfio.out
echo ok
