# Bad options exit 2 with a message naming the option; --help and --version
# exit 0; every option is in --help and in the man page.
set -e
expect2() { # pattern args...
    pat=$1; shift
    if sf-init "$@" > out.sf 2> err.txt; then echo "sf-init $* succeeded" >&2; exit 1
    else st=$?; fi
    [ "$st" -eq 2 ] || { echo "sf-init $*: exit $st, expected 2" >&2; cat err.txt >&2; exit 1; }
    grep -q -- "$pat" err.txt || { echo "sf-init $*: no '$pat' in:" >&2; cat err.txt >&2; exit 1; }
    [ ! -s out.sf ] || { echo "sf-init $*: wrote a frame" >&2; exit 1; }
}
expect2 "^sf-init: error: --phi: .*'-0.5'" --phi -0.5
expect2 "^sf-init: error: --phi: .*'0.74'" --phi 0.74
expect2 "^sf-init: error: --phi: .*'0.8'" -p 0.8
expect2 "^sf-init: error: --phi: .*'abc'" --phi abc
expect2 '^sf-init: error: --frobnicate: unknown option' --frobnicate
expect2 '^sf-init: error: -X: unknown option' -X
expect2 "^sf-init: error: --box: .*'x'" --box 20,x,20
expect2 "^sf-init: error: --box: .*'20,50'" --box 20,50
expect2 "^sf-init: error: --box: .*'-3'" --box 20,-3,20
expect2 '^sf-init: error: --box: edge y' --box 20,5,20
expect2 '^sf-init: error: --ratio:' --ratio 0.5
expect2 '^sf-init: error: --large-fraction:' --large-fraction 1.5
expect2 '^sf-init: error: --count:' -n 0
expect2 '^sf-init: error: --count: 10000 particles give volume fraction' --box 10,10,10 -n 10000
expect2 '^sf-init: error: --seed:' --seed -1
expect2 '^sf-init: error: --max-overlap:' --max-overlap 0
expect2 '^sf-init: error: --max-steps:' --max-steps 1.5
expect2 '^sf-init: error: --phi: missing value' --phi
expect2 '^sf-init: error: extra: unexpected operand' extra
# all problems at once, one line each, and nothing after them
expect2 '^sf-init: error: --bogus: unknown option' --phi -1 --box 1,2 --bogus
grep -q -- '--phi' err.txt && grep -q -- '--box' err.txt && grep -q -- '--bogus' err.txt
test "$(grep -c '^sf-init: error: ' err.txt)" = 3 && test "$(wc -l < err.txt)" = 3

sf-init --help > help.txt
page=$(groff -mdoc -Tascii -P-cbou "$SF_TOP/man/sf-init.1" 2>/dev/null)
for opt in --box --phi --count --ratio --large-fraction --seed --max-overlap --phi-start --growth-step \
    --max-steps --flow --shear-rate --amplitude --output --gzip --quiet --verbose --help --version; do
    grep -q -- "$opt" help.txt || { echo "--help lacks $opt" >&2; exit 1; }
    echo "$page" | grep -q -- "$opt" || { echo "man page lacks $opt" >&2; exit 1; }
done
sf-init --version > version.txt
grep -q '^sf-init (sf) ' version.txt
grep -q 'GSL [0-9]' version.txt && grep -q 'HDF5 [0-9]' version.txt && grep -q 'zlib [0-9]' version.txt
# a jammed target is a runtime failure (exit 1) naming the cause, and leaves no file
if sf-init --box 10,10,10 --phi 0.71 --phi-start 0.70 --max-steps 300 -o jam.sf 2> err.txt; then exit 1; else st=$?; fi
[ "$st" -eq 1 ] && grep -q 'jammed' err.txt && [ ! -e jam.sf ] && [ -z "$(ls -A | grep '^\.jam')" ]
# a typo or an ambiguous abbreviation names the option meant
expect2 '^sf-init: error: --ph: ambiguous option; did you mean --phi?$' --ph 0.56
expect2 '^sf-init: error: --ouptut: unknown option; did you mean --output?$' --ouptut x.sf
expect2 '^sf-init: error: --gzip: takes no value' --gzip=3
