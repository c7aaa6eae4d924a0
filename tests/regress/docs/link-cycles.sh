# No object of libsf needs an object that needs it back (issue 12 item 2):
# from `nm` of build/common/**/*.o (objects whose source still exists), the
# graph "A uses a symbol B defines" has no cycle (the last, sf_table <->
# sf_table_h5, went with sf_table_core: the table in memory and its header).
# Prints the strongly connected components it finds.
set -e
top=${SF_TOP:?}
cd "$top"
[ -d build/common ] || { echo "SKIP no build/common"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
objs=""
for o in $(find build/common -name '*.o' | sort); do
    s=${o#build/}; s=${s%.o}.c
    [ -f "$s" ] && objs="$objs $o"
done
# "build/common/X.o:ADDR T sym" / "build/common/X.o:  U sym" -> "sym<TAB>X"
nm -A --defined-only $objs | awk '$(NF-1) ~ /^[TDBRVW]$/ { split($1, p, ":"); b = p[1]; sub("^build/common/", "", b); sub("[.]o$", "", b); print $NF "\t" b }' > "$tmp/def"
nm -A -u $objs | awk '{ split($1, p, ":"); b = p[1]; sub("^build/common/", "", b); sub("[.]o$", "", b); print $NF "\t" b }' > "$tmp/use"
sort -u "$tmp/def" > "$tmp/def.s"
sort -u "$tmp/use" > "$tmp/use.s"
join -t "$(printf '\t')" "$tmp/use.s" "$tmp/def.s" | awk -F'\t' '$2 != $3 { print $2, $3 }' | sort -u > "$tmp/edges"
"$SF_PYTHON" - "$tmp/edges" <<'PY'
import collections, sys
allowed = []  # none left
g = collections.defaultdict(set)
for line in open(sys.argv[1]):
    a, b = line.split()
    g[a].add(b)
nodes = set(g) | {b for s in g.values() for b in s}
def reach(s):
    seen, todo = set(), [s]
    while todo:
        for y in g[todo.pop()]:
            if y not in seen:
                seen.add(y)
                todo.append(y)
    return seen
R = {n: reach(n) for n in nodes}
bad, done = [], set()
for n in sorted(nodes):
    if n in done or n not in R[n]:
        continue
    c = {n} | {m for m in R[n] if n in R[m]}
    done |= c
    if c not in allowed:
        bad.append(sorted(c))
for c in bad:
    print("link cycle:", " <-> ".join(c))
sys.exit(1 if bad else 0)
PY
echo ok
