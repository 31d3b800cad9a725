#!/bin/sh
# sys_solve.sh - `kiri solve` end to end: gen, cut, solve; key: value output,
# the physics a user sees, exit codes, and that bad input leaves outputs intact.
. "$(dirname "$0")/syslib.sh"

# ---- a central slit pulled open ---------------------------------------------
try "slit: gen + cut + solve"
run gen quad 20 20 -o g.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run cut g.obj "$pat/central-slit.svg" -o c.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run solve c.obj -o s.obj --material cloth --fix bottom --handle top --pull 0 6 0
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt slit.txt
for k in vertices faces material constraints fixed handles mode iterations stop energy \
         energy_start max_violation max_edge_error regularised accel seconds valid; do
    assert_has "$(cat slit.txt)" "$k: "
done
assert_eq "$(key fixed slit.txt)" 21
assert_eq "$(key handles slit.txt)" 21
assert_eq "$(key valid slit.txt)" yes
assert_eq "$(key stop slit.txt)" converged
assert_eq "$(key regularised slit.txt)" no
try "slit: the top row moved up by 6"
run info s.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'y > 25.5 && y < 26.5' -v y="$(key bbox out.txt | awk '{print $5}')"

try "a disc selector"
run solve g.obj -o d.obj --fix-disc 10 10 1.01 --handle right --pull 1 0 0
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key fixed out.txt)" 5
# on the cut sheet the slit doubles (9,10), (10,10) and (11,10): 8
run solve c.obj -o d.obj --fix-disc 10 10 1.01 --handle right --pull 1 0 0
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key fixed out.txt)" 8

# ---- buckling ---------------------------------------------------------------
# A net garland pulled in its plane can lower its energy by twisting out of
# it; the ripple of --perturb lets the solver find that, flat it cannot.
try "net garland: flat and perturbed"
run gen quad 40 20 -o n.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run cut n.obj "$pat/net-garland.svg" -o nc.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run solve nc.obj -o flat.obj --fix left --handle right --pull 15 0 0
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt flat.txt
assert_eq "$(key valid flat.txt)" yes
run solve nc.obj -o bent.obj --fix left --handle right --pull 15 0 0 --perturb 0.01
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt bent.txt
assert_eq "$(key valid bent.txt)" yes
# the depth of the bounding box, z max - z min; six numbers or nothing
depth() { key bbox out.txt | awk 'NF == 6 { print $6 - $3 }'; }
try "net garland: flat stays flat"
run info flat.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'z < 1e-9' -v z="$(depth)"
try "net garland: perturbed buckles, at less than half the energy"
run info bent.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'z > 1' -v z="$(depth)"
assert_awk 'a < 0.5 * b' -v a="$(key energy bent.txt)" -v b="$(key energy flat.txt)"

# ---- bad input --------------------------------------------------------------
try "bad input keeps the old output"
cp s.obj keep.obj
run solve c.obj -o s.obj --material cardboard
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "unknown material cardboard"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' > bad.obj
run solve bad.obj -o s.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "bad.obj:3:"
assert_eq "$(cmp s.obj keep.obj 2>&1 && echo same)" same "s.obj changed"
run solve
assert_eq "$rc" 2
run solve c.obj -o s.obj --fix middle
assert_eq "$rc" 2
run solve --help
assert_eq "$rc" 0
assert_has "$(cat out.txt)" "usage: kiri solve"

# ---- kiri bench: the CSV scripts read ------------------------------------------
try "bench: one case, its CSV columns and values"
run bench --n 12 --iters 20 --csv b.csv
assert_eq "$rc" 0 "$(cat err.txt)"
assert_has "$(cat out.txt)" "case N=12 edges"
assert_has "$(cat out.txt)" "per iteration: "
assert_eq "$(wc -l < b.csv | tr -d ' ')" 2
for c in n vertices constraints bending accel analyse_s factorize_s ms_per_iter local_ms global_ms \
         energy_1 energy_10 energy_100 energy_1000 max_rel_edge_err nnz_factor peak_rss_mb; do
    assert_has ",$(head -1 b.csv)," ",$c,"
done
col() { awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; next } { print $c }' b.csv; }
assert_eq "$(col n)" 12
assert_eq "$(col vertices)" 144
assert_eq "$(col bending)" 0
assert_eq "$(col energy_100)" ""   # past --iters: left empty
assert_eq "$(col energy_1000)" ""
assert_awk 'e1 > e10 && e10 > 0' -v e1="$(col energy_1)" -v e10="$(col energy_10)"
assert_awk 'a >= 0 && f >= 0 && m > 0 && z > 0' -v a="$(col analyse_s)" -v f="$(col factorize_s)" \
    -v m="$(col ms_per_iter)" -v z="$(col nnz_factor)"
try "bench: the geometric ordering on request, bad options refused"
run bench --n 12 --bending --iters 5 --ordering geometric --no-header --csv g.csv
assert_eq "$rc" 0 "$(cat err.txt)"
assert_has "$(cat out.txt)" "ordering geometric"
assert_eq "$(wc -l < g.csv | tr -d ' ')" 1
run bench --n 12 --ordering sideways
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "unknown ordering 'sideways'"

sys_finish
