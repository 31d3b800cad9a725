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
# Cloth now keeps its stretch limit (issue 17), so a pull of 6 on a sheet 20
# long falls short: the top row moves up but not all the way, and the
# report's handle_distance says by how much.
try "slit: the top row moved up towards 26, the shortfall reported"
run info s.obj
assert_eq "$rc" 0 "$(cat err.txt)"
top=$(key bbox out.txt | awk 'NF == 6 { print $5 }')
assert_awk 'y > 20.5 && y < 26.001' -v y="$top"
assert_awk 'd > 26 - y - 1e-6 && d < 6' -v d="$(key handle_distance slit.txt)" -v y="$top"

try "a disc selector"
run solve g.obj -o d.obj --fix-disc 10 10 1.01 --handle right --pull 1 0 0
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key fixed out.txt)" 5
# on the cut sheet the slit doubles (9,10), (10,10) and (11,10): 8
run solve c.obj -o d.obj --fix-disc 10 10 1.01 --handle right --pull 1 0 0
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key fixed out.txt)" 8

# ---- what kiri cut marks travels with the mesh --------------------------------
# A slit, a fold, a fix band along the bottom and a handle band along the top:
# kiri solve with no options uses the sets and creases kiri cut reported.
cat >marks.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <path d="M20 50 L80 50" stroke="red" fill="none"/>
  <path d="M0 25 L100 25" stroke="blue" fill="none"/>
  <rect x="-2" y="92" width="104" height="10" stroke="green" fill="none"/>
  <rect x="-2" y="-2" width="104" height="10" stroke="magenta" fill="none"/>
</svg>
EOF
try "cut marks: kiri solve takes fix, handle and creases from the OBJ"
run cut g.obj marks.svg -o m.obj
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt mcut.txt
assert_awk 'f > 0 && h > 0 && c > 0' -v f="$(key fixed mcut.txt)" -v h="$(key handles mcut.txt)" \
    -v c="$(key creases mcut.txt)"
run solve m.obj -o ms.obj
assert_eq "$rc" 0 "$(cat err.txt)"
for k in fixed handles creases; do
    assert_same "$(key $k out.txt)" "$(key $k mcut.txt)" "$k"
    assert_same "$(key ${k}_from_file out.txt)" "$(key $k mcut.txt)" "${k}_from_file"
done
assert_eq "$(key regularised out.txt)" no
try "cut marks: a pull moves the file's handles; --fix replaces the file's fixed set"
run solve m.obj -o ms.obj --pull 0 4 0 --material rubber
assert_eq "$rc" 0 "$(cat err.txt)"
assert_same "$(key handles_from_file out.txt)" "$(key handles mcut.txt)"
assert_awk 'r < 0.9' -v r="$(key handle_distance_rel out.txt)"
run info ms.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'y > 20.4' -v y="$(key bbox out.txt | awk 'NF == 6 { print $5 }')"
run solve m.obj -o ms.obj --fix left
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key fixed out.txt)" 21
assert_eq "$(key fixed_from_file out.txt)" 0
assert_same "$(key handles_from_file out.txt)" "$(key handles mcut.txt)"
# the solved OBJ records what this solve used: 21 fixed now
run solve ms.obj -o ms2.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key fixed_from_file out.txt)" 21

try "cut marks: the scene that names the marks gives the same result as cut + solve"
cat >marks.yaml <<'EOF'
mesh: {generate: [quad, 20, 20], patterns: [{file: marks.svg}]}
material: rubber
constraints:
  - {name: held, type: fixed, on: {pattern: fix}}
  - {name: pulled, type: handle, on: {pattern: handle}, move: [0, 4, 0]}
export: {obj: mscene.obj}
EOF
run solve m.obj -o ms.obj --pull 0 4 0 --material rubber --threads 1
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt mflags.txt
run solve marks.yaml --threads 1
assert_eq "$rc" 0 "$(cat err.txt)"
for k in vertices faces fixed handles creases iterations; do
    assert_same "$(key $k out.txt)" "$(key $k mflags.txt)" "$k"
done
assert_awk 'a > 0 && (a - b < 0 ? b - a : a - b) <= 1e-9 * a' -v a="$(key energy mflags.txt)" \
    -v b="$(key energy out.txt)"
# the two OBJs' positions, vertex by vertex
assert_awk 'd <= 1e-9' -v d="$(awk '$1 == "v" { if (FNR == NR) { n++; x[n] = $2; y[n] = $3; z[n] = $4 }
    else { m++; e = (x[m] - $2) ^ 2 + (y[m] - $3) ^ 2 + (z[m] - $4) ^ 2; if (e > w) w = e } }
    END { if (!n || n != m) print 1; else print sqrt(w) }' ms.obj mscene.obj)"

# ---- honest reports -------------------------------------------------------------
# max |l/L - 1| over the faces' edges of an OBJ written by kiri (f a/a b/b ...)
edge_error() {
    awk '$1 == "v" { n++; x[n] = $2; y[n] = $3; z[n] = $4 }
         $1 == "vt" { m++; u[m] = $2; w[m] = $3 }
         $1 == "f" { for (i = 2; i <= NF; i++) {
                         a = $i; b = (i < NF ? $(i + 1) : $2); sub("/.*", "", a); sub("/.*", "", b)
                         L = sqrt((u[a] - u[b]) ^ 2 + (w[a] - w[b]) ^ 2)
                         l = sqrt((x[a] - x[b]) ^ 2 + (y[a] - y[b]) ^ 2 + (z[a] - z[b]) ^ 2)
                         e = l / L - 1; if (e < 0) e = -e; if (e > worst) worst = e } }
         END { if (n) printf "%.9g\n", worst }' "$1"
}
try "cloth pulled: max_edge_error is every edge's, as the OBJ shows"
run solve g.obj -o cl.obj --material cloth --fix bottom --handle top --pull 0 10 0
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt cl.txt
# once 0 (cloth had no edge constraints) while its edges stretched 50%; the
# figure is the written OBJ's, whatever the material holds
assert_awk 'e > 0.01' -v e="$(key max_edge_error cl.txt)"
assert_awk 'e - o < 1e-5 && o - e < 1e-5' -v e="$(key max_edge_error cl.txt)" -v o="$(edge_error cl.obj)"
assert_awk 's > 0.01' -v s="$(key max_strain cl.txt)"
run solve g.obj -o ru.obj --material rubber --fix bottom --handle top --pull 0 10 0
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'e > 0.3' -v e="$(key max_edge_error out.txt)"
assert_awk 'e - o < 1e-5 && o - e < 1e-5' -v e="$(key max_edge_error out.txt)" -v o="$(edge_error ru.obj)"
for k in max_area_error handle_distance handle_distance_rel degenerate; do
    assert_num "$(key $k cl.txt)"
done
assert_awk 'd >= 0 && r >= 0 && r < 1' -v d="$(key handle_distance cl.txt)" \
    -v r="$(key handle_distance_rel cl.txt)"

try "stop: the words --help lists"
run solve --help
assert_eq "$rc" 0
# help's "stop (a, b, c ...)" list, lines joined
tr '\n' ' ' <out.txt | sed -n 's/.*stop (\([^)]*\)).*/\1/p' | tr -d ',;' >words.txt
for w in converged max_iters max_seconds cancelled error; do
    assert_has " $(cat words.txt) " " $w "
done
run solve g.obj -o st.obj --fix bottom --handle top --pull 0 3 0 --iters 1
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key stop out.txt)" max_iters # once "iteration limit"
assert_has " $(cat words.txt) " " $(key stop out.txt) "
run solve g.obj -o st.obj --fix bottom --handle top --pull 0 3 0 --max-seconds 1e-6
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key stop out.txt)" max_seconds
assert_has " $(cat words.txt) " " $(key stop out.txt) "
assert_num "$(key max_seconds out.txt)"

try "dynamic: how many steps hit their limit"
run solve g.obj -o dy.obj --fix bottom --handle top --pull 0 3 0 --dynamic 3 --iters 1
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key steps out.txt)" 3
assert_eq "$(key steps_done out.txt)" 3
assert_eq "$(key steps_at_limit out.txt)" 3

try "--threads: 1 and 2 threads, the same bytes"
run solve c.obj -o t1.obj --fix bottom --handle top --pull 0 3 0 --threads 1
assert_eq "$rc" 0 "$(cat err.txt)"
run solve c.obj -o t2.obj --fix bottom --handle top --pull 0 3 0 --threads 2
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(cmp t1.obj t2.obj 2>&1 && echo same)" same
run solve c.obj -o t3.obj --threads many
assert_eq "$rc" 2
assert_absent t3.obj

try "-o -: the OBJ on stdout, the report on stderr"
run solve g.obj -o - --fix bottom --handle top --pull 0 1 0
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(head -1 out.txt)" "# kiri mesh: 441 vertices, 400 faces, 1 component"
assert_eq "$(key valid err.txt)" yes
assert_eq "$(key fixed err.txt)" 21

# ---- buckling ---------------------------------------------------------------
# A net garland pulled in its plane can lower its energy by twisting out of
# it; the ripple of --perturb lets the solver find that, flat it cannot.
try "net garland: flat and perturbed"
run gen quad 40 20 -o n.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run cut n.obj "$pat/net-garland.svg" -o nc.obj
assert_eq "$rc" 0 "$(cat err.txt)"
# --perturb 0: no ripple at all (a flat sheet gets a tiny one by default)
run solve nc.obj -o flat.obj --fix left --handle right --pull 15 0 0 --perturb 0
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

try "an unwritable -o: only the error, exit 1, the old file intact"
cp s.obj keep.obj
# a file size limit makes the write fail part way (as root a read-only
# directory would not); the report once came first, valid: yes and all
(
    trap '' XFSZ
    ulimit -f 1
    exec "$KIRI" solve c.obj -o s.obj --fix bottom --handle top --pull 0 2 0
) >out.txt 2>err.txt
rc=$?
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: s.obj: cannot write"
assert_eq "$(cat out.txt)" ""
assert_eq "$(cmp s.obj keep.obj 2>&1 && echo same)" same "s.obj changed"
run solve c.obj -o no/such/dir/s.obj --fix bottom
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: no/such/dir/s.obj: cannot create a temporary file here"
assert_eq "$(cat out.txt)" ""

try "a PNG as the mesh: not an OBJ file, at its first line"
printf '\211PNG\r\n\032\n\000\000\000\rIHDR' >x.png
run solve x.png -o s.obj --fix bottom
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: x.png:1: not an OBJ file: a line starts with '\\x89PNG'"
assert_eq "$(cmp s.obj keep.obj 2>&1 && echo same)" same "s.obj changed"

try "--pull with no handle: a usage error"
run solve g.obj -o p.obj --fix bottom --pull 0 1 0
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "--pull moves handles"
assert_absent p.obj
# the file's handles count: the same pull on the marked sheet is fine
run solve m.obj -o p.obj --pull 0 1 0
assert_eq "$rc" 0 "$(cat err.txt)"

try "a selection that selects nothing: exit 1, naming the option"
run solve g.obj -o e.obj --fix-disc 100 100 1 --handle top
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "--fix-disc 100 100 1"
assert_eq "$(cat out.txt)" ""
assert_absent e.obj
run solve g.obj -o e.obj --fix bottom --handle-disc -5 -5 0.5 --pull 1 0 0
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "--handle-disc -5 -5 0.5"
assert_absent e.obj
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
