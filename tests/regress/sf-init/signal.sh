# SIGINT during a long packing: exit 130, a message, and no output file.
set -e
sf-init -n 20000 --phi 0.64 -o big.sf 2> err.txt &
pid=$!
sleep 0.5
kill -INT $pid
if wait $pid; then st=0; else st=$?; fi
[ "$st" -eq 130 ] || { echo "exit $st, expected 130" >&2; cat err.txt >&2; exit 1; }
grep -q '^sf-init: error: interrupted' err.txt
[ ! -e big.sf ] && [ -z "$(ls -A | grep '^\.big')" ]
