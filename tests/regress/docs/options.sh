# Every tool answers a typo'd or ambiguous option with one error line naming
# the option meant, and exits 2; options whose value is a name or a file say
# which names there are when given neither.
set -e
expect2() { # pattern tool args...
    pat=$1; shift
    if "$@" < /dev/null > out.txt 2> err.txt; then echo "$* succeeded" >&2; exit 1; else st=$?; fi
    [ "$st" -eq 2 ] || { echo "$*: exit $st, expected 2" >&2; cat err.txt >&2; exit 1; }
    grep -q -- "$pat" err.txt || { echo "$*: no '$pat' in:" >&2; cat err.txt >&2; exit 1; }
}
expect2 '^sf-init: error: --ph: ambiguous option; did you mean --phi?$' sf-init --ph 0.56
expect2 '^sf-run: error: --stran: unknown option; did you mean --strain?$' sf-run --stran 3
expect2 '^sf-fluct: error: --epsilno: unknown option; did you mean --epsilon?$' sf-fluct --epsilno 0.2
expect2 '^sf-bin: error: --bl: ambiguous option; did you mean --block-width or --blocks?$' sf-bin --bl 2
expect2 '^sf-bin: error: --skip-stain: unknown option; did you mean --skip-strain?$' sf-bin --skip-stain 2
expect2 '^sf-fit: error: --lwa: unknown option; did you mean --law?$' sf-fit --lwa paper
expect2 '^sf-predict: error: --phii: unknown option; did you mean --phi?$' sf-predict --phii 0.5
expect2 '^sf-predict: error: --frobnicate: unknown option; see --help$' sf-predict --frobnicate
expect2 '^sf-fluct: error: --epsilon: missing value$' sf-fluct --epsilon
expect2 "^sf-predict: error: --forcing: expected sin, sin3, harmonics N:A\\[:P\\],... or a file of two columns y u, got 'cos' (no such name or file)$" \
    sf-predict --forcing cos
expect2 "^sf-predict: error: --law: expected paper or a law file (man sf-law.5), got 'papr' (no such name or file)$" \
    sf-predict --law papr
expect2 "^sf-fit: error: --law: expected paper or a law file (man sf-law.5), got 'papr'" sf-fit --law papr
echo ok
