# Error cases: clear one-line messages and the documented exit codes.
set -e
expect() { # status command...
    want=$1; shift
    set +e; "$@" > out.txt 2> err.txt; got=$?; set -e
    [ "$got" -eq "$want" ] || { echo "$*: exit $got, expected $want"; cat err.txt; exit 1; }
    grep -q "error: " err.txt || { echo "$*: no error message"; cat err.txt; exit 1; }
}
sf-init -q -b 6,8,6 -p 0.2 -o s.sfs
expect 2 sf-bin --block-width -1 s.sfs
expect 2 sf-bin --batches 5 s.sfs
expect 2 sf-bin --drag-radius huge s.sfs
expect 2 sf-bin --bogus s.sfs
expect 2 sf-bin -w 3 s.sfs            # 3 does not divide Ly = 8
grep -q 'does not divide' err.txt
expect 2 sf-bin --assign nearest s.sfs
expect 2 sf-bin --assign kernel --kernel cubic s.sfs
expect 2 sf-bin --assign kernel --kernel-width 0 s.sfs
expect 2 sf-bin --kernel-width 2 s.sfs          # a kernel without --assign kernel
grep -q 'only with --assign kernel' err.txt
[ "$(wc -l < err.txt)" -le 2 ]                  # one line and the hint
expect 2 sf-bin --assign kernel --kernel-width 0.2 s.sfs   # does not reach the block centres
grep -q 'half-support' err.txt
expect 2 sf-bin --velocity-weight mass s.sfs
expect 2 sf-bin --errors jackknife s.sfs
expect 2 sf-bin --errors realizations s.sfs     # one file
grep -q 'two or more input files' err.txt
expect 2 sf-bin --errors blocking --batches 8 s.sfs   # batches with another method
grep -q 'only with --errors batch' err.txt
expect 1 sf-bin missing.sfs
: > empty
expect 1 sf-bin empty
expect 1 sf-bin --skip 5 s.sfs        # every frame skipped
grep -q 'no frames' err.txt
# a dump without velocities
printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 4\n0 4\n0 4\nITEM: ATOMS id type radius x y z\n1 1 1 1 1 1\n2 1 1 3 3 3\n' > novel.dump
expect 1 sf-bin novel.dump
grep -q velocity err.txt
expect 1 sf-fluct novel.dump
grep -q velocity err.txt
expect 2 sf-fluct --epsilon 0 s.sfs
expect 2 sf-fluct --components 2 s.sfs
expect 2 sf-fluct --epsilon 5 -o x.sfs s.sfs   # epsilon >= Ly/2: usage
[ ! -f x.sfs ]
expect 1 sf-fluct empty
# no temporary files left behind
! ls .*.tmp.* 2>/dev/null
echo ok
