# A table's header numbers are read checked (sf_table_meta_number): a
# malformed value is one error line naming the file and the key, exit 1, and
# nothing written; sf-fit (phi_mean, Ly) and sf-predict --compare (Lx, Lz,
# Ly) used to read such a value as undefined or as its leading digits. A
# missing optional key (sf-fit's Ly) is still allowed, and 'nan' is undefined.
set -e
F=$SF_FIXTURES/fit
one_error() { # rc err-file pattern
    [ "$1" -eq 1 ] && [ "$(wc -l < "$2")" -eq 1 ] && grep -q "$3" "$2" ||
        { echo "exit $1, expected 1 and one line matching: $3" >&2; cat "$2" >&2; exit 1; }
}
sed 's/^# Ly 50$/# Ly 5O/' "$F/exact-inhom.tsv" > bad-Ly.tsv
if sf-fit -q -o law.txt bad-Ly.tsv 2> err; then echo "sf-fit accepted Ly 5O" >&2; exit 1; else rc=$?; fi
one_error $rc err "^sf-fit: error: bad-Ly.tsv: header 'Ly': expected a number, got '5O'$"
[ ! -e law.txt ] && [ ! -e law.txt.part ]
sed 's/^# phi_mean 0.58$/# phi_mean 0.58.1/' "$F/exact-inhom.tsv" > bad-phi.tsv
if sf-fit -q -o law.txt bad-phi.tsv 2> err; then echo "sf-fit accepted phi_mean 0.58.1" >&2; exit 1; else rc=$?; fi
one_error $rc err "^sf-fit: error: bad-phi.tsv: header 'phi_mean': expected a number, got '0.58.1'$"
# absent (the homogeneous fixture has no Ly) and undefined stay allowed
sed '/^# Ly /d' "$F/exact-inhom.tsv" > no-Ly.tsv
sed 's/^# Ly 50$/# Ly nan/' "$F/exact-inhom.tsv" > nan-Ly.tsv
cp no-Ly.tsv in.tsv && sf-fit -q -o law-no.txt in.tsv
cp nan-Ly.tsv in.tsv && sf-fit -q -o law-nan.txt in.tsv
grep -v '^# history' law-no.txt > a.txt && grep -v '^# history' law-nan.txt > b.txt
cmp a.txt b.txt >/dev/null || { echo "Ly absent and Ly nan fit differently" >&2; exit 1; }

# sf-predict --compare: Lx and Lz are optional, a malformed one is refused
sf-predict -q --phi 0.57 -o p.tsv
printf '# Lx 10\n# Lz ten\n' > extra
awk 'NR == 2 {print; while ((getline l < "extra") > 0) print l; next} {print}' p.tsv > bad-Lz.tsv
if sf-predict -q --compare bad-Lz.tsv -o c.tsv 2> err; then echo "sf-predict accepted Lz ten" >&2; exit 1; else rc=$?; fi
one_error $rc err "^sf-predict: error: --compare: bad-Lz.tsv: header 'Lz': expected a number, got 'ten'$"
[ ! -e c.tsv ] && [ ! -e c.tsv.part ]
sed 's/^# Ly \(.*\)$/# Ly 2x/' p.tsv > bad-Ly2.tsv
if sf-predict -q --compare bad-Ly2.tsv -o c.tsv 2> err; then echo "sf-predict accepted Ly 2x" >&2; exit 1; else rc=$?; fi
one_error $rc err "^sf-predict: error: .*bad-Ly2.tsv: header 'Ly': expected a number, got '2x'$"
[ ! -e c.tsv ]
sf-predict -q --compare p.tsv -o c.tsv
echo ok
