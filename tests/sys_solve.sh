#!/bin/sh
# sys_solve.sh - `kiri solve` end to end: gen, cut, solve; key: value output,
# exit codes, and that a failed solve leaves an existing output intact.
K=${KIRI:-build/kiri}
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
fails=0; checks=0
check() { # check NAME COMMAND...
    name=$1; shift; checks=$((checks + 1))
    if ! "$@"; then echo "sys_solve.sh: FAILED: $name"; fails=$((fails + 1)); fi
}
key() { sed -n "s/^$1: //p" "$2"; }

$K gen quad 20 20 -o "$t/g.obj"
$K cut "$t/g.obj" patterns/central-slit.svg -o "$t/c.obj" > /dev/null
$K solve "$t/c.obj" -o "$t/s.obj" --material cloth --fix bottom --handle top --pull 0 6 0 > "$t/out" 2> "$t/err"
check "solve exits 0" test $? -eq 0
for k in vertices faces material constraints fixed handles mode iterations stop energy \
         energy_start max_violation max_edge_error regularised seconds valid; do
    check "key $k" grep -q "^$k: " "$t/out"
done
check "fixed bottom row" test "$(key fixed "$t/out")" = 21
check "handles top row" test "$(key handles "$t/out")" = 21
check "valid" test "$(key valid "$t/out")" = yes
check "converged" test "$(key stop "$t/out")" = converged
check "not regularised" test "$(key regularised "$t/out")" = no
# The sheet got taller: the top row moved up by about 6.
$K info "$t/s.obj" > "$t/info"
ymax=$(key bbox "$t/info" | awk '{print $5}')
check "pulled to y=26 (got $ymax)" awk -v y="$ymax" 'BEGIN { exit !(y > 25.5 && y < 26.5) }'

# Buckling: a net garland pulled flat can lower its energy by twisting out
# of the plane; the ripple of --perturb lets the solver find that.
$K gen quad 40 20 -o "$t/n.obj"
$K cut "$t/n.obj" patterns/net-garland.svg -o "$t/nc.obj" > /dev/null
$K solve "$t/nc.obj" -o "$t/flat.obj" --fix left --handle right --pull 15 0 0 > "$t/flat"
$K solve "$t/nc.obj" -o "$t/bent.obj" --fix left --handle right --pull 15 0 0 --perturb 0.01 > "$t/bent"
$K info "$t/flat.obj" > "$t/iflat"
$K info "$t/bent.obj" > "$t/ibent"
zflat=$(key bbox "$t/iflat" | awk '{print $6 - $3}')
zbent=$(key bbox "$t/ibent" | awk '{print $6 - $3}')
check "flat stays flat (z range $zflat)" awk -v z="$zflat" 'BEGIN { exit !(z < 1e-9) }'
check "perturbed buckles (z range $zbent)" awk -v z="$zbent" 'BEGIN { exit !(z > 1) }'
check "buckling lowers the energy" awk -v a="$(key energy "$t/bent")" -v b="$(key energy "$t/flat")" \
    'BEGIN { exit !(a < 0.5 * b) }'

# Bad input: an unknown material is a usage error; a bad OBJ is exit 1 and
# leaves the previous output as it was.
cp "$t/s.obj" "$t/keep.obj"
$K solve "$t/c.obj" -o "$t/s.obj" --material cardboard 2> "$t/err"
check "unknown material exits 2" test $? -eq 2
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' > "$t/bad.obj"
$K solve "$t/bad.obj" -o "$t/s.obj" 2> "$t/err"
check "bad obj exits 1" test $? -eq 1
check "error names file and line" grep -q "bad.obj:3:" "$t/err"
check "output untouched" cmp -s "$t/s.obj" "$t/keep.obj"
$K solve 2> /dev/null
check "no args exits 2" test $? -eq 2

if [ $fails -ne 0 ]; then echo "sys_solve.sh: $fails of $checks checks failed"; exit 1; fi
echo "sys_solve.sh: $checks checks passed"
