# The documentation ships with sf and needs nothing else: no file that
# `make install` puts down (man pages, scenes, pipeline make files, their
# READMEs and scripts, plot scripts, sfio.py, and the strings compiled into
# the tools), nor README.md, mentions SPEC, ../shared, the developers'
# machine (/work/...), a numbered section (sf has none: the model is
# sf-model(7)) or the project's issue tracker (issue N); the tools' strings
# are really read; every sf page an installed page cites is installed; every
# section of sf-model(7) they point to exists; sf-model(7) describes every
# flow, integrator and effect sf-run lists; every repository path they name
# exists in the repository.
set -e
make --no-print-directory -s -C "$SF_TOP" install DESTDIR="$PWD/inst" PREFIX=/opt/sf > install.log
root=inst/opt/sf
[ -f "$root/share/man/man7/sf-model.7" ] || { echo "sf-model.7 is not installed"; exit 1; }
# one text per installed file: text files as they are; an executable by its
# read-only data (its debug information names the build directory by design)
mkdir text
n=0
find "$root" -type f | sort > files.txt
while IFS= read -r f; do
    t="text/$(echo "${f#"$root"/}" | tr '/' '%')"
    if [ "$(head -c 4 "$f" | od -An -c | tr -d ' ')" = '177ELF' ]; then
        if command -v objcopy > /dev/null 2>&1; then
            objcopy -O binary --only-section=.rodata "$f" "$t.rodata"
            tr -c '[:print:]\n' '\n' < "$t.rodata" > "$t"
            rm "$t.rodata"
        else
            echo "SKIP ${f##*/}: objcopy absent, its strings are not checked"
            continue
        fi
    else
        # the committed results' provenance lines ('# history', the commands
        # that made them, and a law's group.N.file, with the paths they ran on)
        # are data, not text
        grep -vE '^# history |^group\.[0-9]+\.file = ' "$f" > "$t"
    fi
    n=$((n + 1))
done < files.txt
cp "$SF_TOP/README.md" text/README.md
[ "$n" -gt 40 ] || { echo "only $n installed files found"; exit 1; }
# the strings of each tool were extracted: its own usage line is among them
for t in "$root"/bin/sf-*; do
    name=${t##*/}
    [ -f "text/bin%$name" ] || continue # objcopy absent (SKIP above)
    grep -q "usage: $name" "text/bin%$name" || { echo "$name: its strings were not extracted"; exit 1; }
done
bad='(^|[^A-Za-z0-9_])SPEC([^A-Za-z0-9_]|$)|\.\./shared|/shared/|(^|[^A-Za-z0-9_.])/work/|bhowmik-ness-scaling|STYLE\.md|/notes/|§ ?[0-9]|\\\(sc ?[0-9]|(^|[^A-Za-z])[Ii]ssues? #?[0-9]'
# the check itself: each planted reference is caught, the look-alikes are not
printf '%s\n' 'see SPEC' '(SPEC 1.2b)' 'README: ../shared/x' 'cp /work/main/x .' 'paper/bhowmik-ness-scaling.tex' \
    'STYLE.md' '/work/notes/preamble' 'as in §5.2' 'see \(sc7' '(issue 16 item 7)' > planted.txt
printf '%s\n' 'SF_FIELD_SPECIES species' 'shared 2-core host' 'Eq. (2)' 'pipelines/../../bin' \
    'tissue 3' 'no issues: 4 cases' > clean.txt
[ "$(grep -cE "$bad" planted.txt)" -eq 10 ] && ! grep -qE "$bad" clean.txt \
    || { echo "the pattern does not tell planted references from look-alikes"; exit 1; }
if grep -nE "$bad" text/* > found.txt; then
    echo "references outside the repository (file:line: text; % stands for /):"
    sed 's|^text/||' found.txt
    exit 1
fi
# every sf page an installed page cites is installed
for m in "$root"/share/man/man*/*; do
    grep -E '^\.Xr sf[a-z-]* [157]' "$m" | while read -r _ page sec _; do
        [ -f "$root/share/man/man$sec/$page.$sec" ] || echo "${m##*/}: cites $page($sec), which is not installed"
    done
done > xr.txt
[ ! -s xr.txt ] || { cat xr.txt; exit 1; }
# every section of sf-model(7) a page points to exists: in man pages
# ".Sx NAME" next to ".Xr sf-model 7", elsewhere "sf-model(7), NAME"
model="$root/share/man/man7/sf-model.7"
sed -n 's/^\.S[hs] //p' "$model" > sections.txt
grep -qx 'FORCES' sections.txt && grep -qx 'COARSE-GRAINING' sections.txt
for m in "$root"/share/man/man*/*; do
    [ "$m" = "$model" ] && continue
    awk '{ line[NR] = $0 }
         END { for (i = 1; i <= NR; i++) if (line[i] ~ /^\.Xr sf-model 7/)
                   for (j = i - 3; j <= i + 3; j++) if (j > 0 && line[j] ~ /(^\.| )Sx /) print line[j] }' "$m" \
        | sed -E 's/.*Sx //; s/ [,:;)] / | /g; s/ [,:;)]$//' | tr '|' '\n' | sed -E 's/^ +//; s/ +$//' \
        | sed "s|^|${m##*/} |"
done > sx.txt
for f in text/*; do
    tr '\n' ' ' < "$f" | sed 's/#//g' | grep -oE 'sf-model\(7\), +[A-Z][A-Z -]*[A-Z]' \
        | sed -E 's/^sf-model\(7\), +//' | sed "s|^|${f#text/} |"
done >> sx.txt
[ -s sx.txt ] && grep -q ' INTEGRATORS$' sx.txt
while read -r page sec; do
    grep -qxF "$sec" sections.txt || echo "$page: points to section $sec of sf-model(7), which it does not have"
done < sx.txt > sxbad.txt
[ ! -s sxbad.txt ] || { cat sxbad.txt; exit 1; }
# sf-model(7) describes every component sf-run lists (an effect, flow or
# integrator added to the registry needs its model stated there)
"$root/bin/sf-run" --list-effects | sed -n 's/^\(flow\|integrator\|effect\) \([a-z_0-9]*\):.*/\1 \2/p' > components.txt
[ "$(wc -l < components.txt)" -ge 10 ]
while read -r kind name; do
    grep -qE "(^|[( ])$kind $name([ ,)]|$)" "$model" || echo "sf-model(7) does not describe $kind $name"
done < components.txt > undescribed.txt
[ ! -s undescribed.txt ] || { cat undescribed.txt; exit 1; }
# every repository path named exists in the repository (globs allowed)
cat text/* | grep -oE '(^|[^A-Za-z0-9_])(tests|pipelines|common|tools|man|python)/[A-Za-z0-9_./*-]*' \
    | sed -E 's/^[^a-z]//; s/[.,]+$//' | sort -u > paths.txt
[ -s paths.txt ] && grep -qx 'pipelines/ACCURACY.md' paths.txt
while IFS= read -r p; do
    ( cd "$SF_TOP" && set -- $p && [ -e "$1" ] ) || echo "names $p, which is not in the repository"
done < paths.txt > missing.txt
[ ! -s missing.txt ] || { cat missing.txt; exit 1; }
echo ok
