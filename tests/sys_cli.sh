#!/bin/sh
# sys_cli.sh - system test of the kiri command line (gen, info): counts through a
# gen+info round trip, exit codes, file:line errors, atomic writes. entr-style try/assert.
. "$(dirname "$0")/syslib.sh"

# ---- gen + info round trips -------------------------------------------------
# kind params... : vertices edges faces boundary_loops components euler
while IFS='|' read -r spec counts; do
    try "gen $spec + info"
    # shellcheck disable=SC2086
    run gen $spec -o mesh.obj
    assert_eq "$rc" 0 "$(cat err.txt)"
    run info mesh.obj
    assert_eq "$rc" 0 "$(cat err.txt)"
    got="$(key vertices out.txt) $(key edges out.txt) $(key faces out.txt) $(key boundary_loops out.txt) $(key components out.txt) $(key euler out.txt)"
    assert_eq "$got" "$counts"
    assert_eq "$(key valid out.txt)" yes
done <<'EOF'
quad 10 10|121 220 100 1 1 1
quad 3 1|8 10 3 1 1 1
hex 0|3 3 1 1 1 1
hex 3|37 90 54 1 1 1
trisquare 4|25 56 32 1 1 1
trirect 3 2|13 26 14 1 1 1
tube 6 2|21 44 24 1 1 1
hinged-quad 10 10|220 400 100 82 1 -80
hinged-hex 3|90 162 54 20 1 -18
EOF

try "info keys"
run gen quad 10 10 -o grid.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run info grid.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key bbox out.txt)" "0 0 0 10 10 0"
assert_eq "$(key rest_bbox out.txt)" "0 0 10 10"
assert_eq "$(key total_area out.txt)" 100
assert_eq "$(key face_degrees out.txt)" "4:100"
assert_eq "$(key hinge_vertices out.txt)" 0
assert_eq "$(key rest_from out.txt)" vt
assert_eq "$(key fixed out.txt)" 0 # a generated sheet marks nothing
assert_eq "$(key creases out.txt)" 0
run gen hinged-quad 10 10 -o hinged.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run info hinged.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key hinge_vertices out.txt)" 180
assert_eq "$(key boundary_edges out.txt)" 400

try "gen to stdout, info from stdin"
{
    "$KIRI" gen hex 2 -o - 2>err.txt
    echo $? >gen_rc.txt
} | "$KIRI" info - >out.txt 2>info_err.txt
rc=$?
assert_eq "$(cat gen_rc.txt)" 0 "gen: $(cat err.txt)"
assert_eq "$rc" 0 "info: $(cat info_err.txt)"
assert_eq "$(key vertices out.txt) $(key faces out.txt) $(key file out.txt)" "19 24 <stdin>"

try "gen -v"
run gen trisquare 2 -o ts.obj -v
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key vertices out.txt) $(key edges out.txt) $(key faces out.txt)" "9 16 8"

try "help"
run gen --help
assert_eq "$rc" 0
for k in quad hex trisquare trirect tube hinged-quad hinged-hex; do
    assert_has "$(cat out.txt)" "  $k "
done
run info --help
assert_eq "$rc" 0
assert_has "$(cat out.txt)" "boundary_loops"

# ---- usage errors: exit 2, a usage line on stderr, nothing written -----------
for args in "gen" "gen nosuch 1 -o u.obj" "gen quad 1 -o u.obj" "gen quad a 2 -o u.obj" \
    "gen quad 2 2" "gen quad 2 2 -o" "gen --bogus quad 2 2 -o u.obj" "gen hex 1.5 -o u.obj" \
    "info" "info a.obj b.obj" "info --bogus"; do
    try "kiri $args"
    # shellcheck disable=SC2086
    run $args
    assert_eq "$rc" 2
    assert_has "$(cat err.txt)" "usage: kiri "
    assert_absent u.obj
done

# ---- bad input: exit 1 with kiri: file:line: message --------------------------
try "parameter out of range"
run gen quad 0 3 -o r.obj
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: quad: W must be at least 1 (got 0)"
assert_absent r.obj
run gen hex 100000 -o r.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: hex: R gives 60000000000 faces, more than the limit"
assert_absent r.obj

try "bad OBJ: index out of range"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n' >bad.obj
run info bad.obj
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: bad.obj:4: vertex index 7 out of range (3 vertices)"
assert_eq "$(cat out.txt)" ""

try "bad OBJ: malformed number, CRLF"
printf '# x\r\nv 0 0 0\r\nv 1 zero 0\r\n' >bad2.obj
run info bad2.obj
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: bad2.obj:3: malformed number 'zero'"

try "bad OBJ: non-manifold edge"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 1 1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n' >bad3.obj
run info bad3.obj
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: bad3.obj:8: edge 1-2 is shared by more than two faces (non-manifold edge)"

try "not an OBJ: a PNG, a text file, a malformed # kiri: line"
printf '\211PNG\r\n\032\n\000\000\000\rIHDR' >x.png
run info x.png
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: x.png:1: not an OBJ file: a line starts with '\\x89PNG'"
assert_eq "$(cat out.txt)" ""
printf '# notes\nhello there\n' >notes.txt
run info notes.txt
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: notes.txt:2: not an OBJ file: 'hello' is no OBJ keyword, and no line is v, vt or f"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n# kiri: fixed 1 4\n' >marks.obj
run info marks.obj
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: marks.obj:5: vertex 4 of a '# kiri:' line is out of range (3 vertices)"

try "missing file"
run info nope.obj
assert_eq "$rc" 1
assert_eq "$(cat err.txt)" "kiri: nope.obj: cannot open: No such file or directory"

# ---- writes are atomic: a failed write leaves the old file ---------------------
try "failed write keeps the old file"
echo precious >keep.obj
# A file size limit makes the write itself fail (EFBIG) part way; as root a
# read-only directory would not stop us, this does.
(
    trap '' XFSZ
    ulimit -f 1
    exec "$KIRI" gen quad 30 30 -o keep.obj
) >out.txt 2>err.txt
rc=$?
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: keep.obj: cannot write: File too large"
assert_eq "$(cat keep.obj)" precious
assert_eq "$(ls -a | grep -c 'keep.obj.tmp')" 0 "temporary left behind"
run gen quad -1 1 -o keep.obj
assert_eq "$rc" 1
assert_eq "$(cat keep.obj)" precious
run gen quad 2 2 -o no/such/dir/x.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: no/such/dir/x.obj: cannot create a temporary file here"
run gen quad 2 2 -o keep.obj
assert_eq "$rc" 0
assert_eq "$(head -1 keep.obj)" "# kiri mesh: 9 vertices, 4 faces, 1 component"

sys_finish
