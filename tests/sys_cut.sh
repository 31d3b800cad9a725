#!/bin/sh
# sys_cut.sh - system test of `kiri cut`: the report's keys agree with `kiri info`
# on the output, patterns cut as expected, bad input exits 1 and writes nothing.
. "$(dirname "$0")/syslib.sh"

# ---- the central slit on a 10 x 10 grid -------------------------------------
try "gen + cut central-slit"
run gen quad 10 10 -o g.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run cut g.obj "$pat/central-slit.svg" -o c.obj
assert_eq "$rc" 0 "$(cat err.txt)"
for k in crossings edges_cut cut_length components valid vertices faces creases fixed handles snapped; do
    assert_has "$(cat out.txt)" "$k: "
done
# the slit runs along y = 5 from x = 3 to x = 7: 4 edges, no new vertex
assert_eq "$(key crossings out.txt)" 0
assert_eq "$(key edges_cut out.txt)" 4
assert_eq "$(key cut_length out.txt)" 4
assert_eq "$(key components out.txt)" 1
assert_eq "$(key valid out.txt)" yes
cp out.txt cut.txt

try "kiri info agrees with kiri cut"
run info c.obj
assert_eq "$rc" 0 "$(cat err.txt)"
for k in vertices edges faces components boundary_loops; do
    assert_same "$(key $k out.txt)" "$(key $k cut.txt)" "$k"
done
assert_eq "$(key valid out.txt)" yes
assert_eq "$(key boundary_loops out.txt)" 2
assert_eq "$(key vertices out.txt)" 124 # 121 + the 3 interior slit vertices doubled
assert_eq "$(key rest_from out.txt)" vt

try "a cut through the faces of a triangle mesh, two patterns at once"
run gen trisquare 20 -o t.obj
assert_eq "$rc" 0 "$(cat err.txt)"
cat >diag.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <path d="M13 27 L88 61" stroke="red" fill="none"/>
  <path d="M10 90 Q50 10 90 90" stroke="blue" fill="none"/>
  <rect x="-1" y="-1" width="4" height="102" stroke="green" fill="none"/>
</svg>
EOF
run cut t.obj diag.svg "$pat/lateral-slit.svg" -o t2.obj --snap 0.02 --tolerance 0.1
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key components out.txt)" 1
assert_eq "$(key valid out.txt)" yes
# the left column (21 vertices), (0,10) split in two where the lateral slit leaves the border
assert_eq "$(key fixed out.txt)" 22
assert_awk 'c > 10' -v c="$(key crossings out.txt)" # crossings
assert_awk 'cr > 10' -v cr="$(key creases out.txt)" # creases
cp out.txt cut.txt
run info t2.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_same "$(key vertices out.txt)" "$(key vertices cut.txt)" vertices
assert_eq "$(key components out.txt)" 1

try "a clamp curve and the options in both spellings"
cat >clamp.svg <<'EOF2'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <path class="kiri-clamp" d="M0 100 L100 0" stroke="black" fill="none"/>
</svg>
EOF2
run cut g.obj clamp.svg -o cl.obj --clamp-weight 2 --snap=0.1 --tolerance=0.2
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key crossings out.txt)" 0
assert_eq "$(key components out.txt)" 2
assert_eq "$(key valid out.txt)" yes

try "the fix, handle and fold marks travel in the OBJ's # kiri: lines"
run cut t.obj diag.svg -o marks.obj --snap 0.02 --tolerance 0.1
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt marks.txt
# one number per vertex (fixed), two per edge (crease) after the keyword
count() { awk -v k="$1" '$1 == "#" && $2 == "kiri:" && $3 == k { n += NF - 3 } END { print n + 0 }' marks.obj; }
assert_same "$(count fixed)" "$(key fixed marks.txt)" fixed
assert_eq "$(count handle)" "$(key handles marks.txt)" handles
assert_same "$(( $(count crease) / 2 ))" "$(key creases marks.txt)" creases
assert_awk 'c > 10' -v c="$(key creases marks.txt)"
run info marks.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key valid out.txt)" yes
for k in fixed handles creases; do
    assert_same "$(key $k out.txt)" "$(key $k marks.txt)" "info's $k"
done

try "the rest plane from x and y when the OBJ has no vt"
grep -v '^vt' g.obj | sed 's#/[0-9]*##g' >novt.obj
run cut novt.obj "$pat/central-slit.svg" -o n.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key edges_cut out.txt)" 4

# ---- bad input: exit 1, nothing written --------------------------------------
try "a bad SVG leaves an existing output untouched"
printf 'keep me\n' >c.obj
printf '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">\n<path d="M0 0 L5 5 X 3"/>\n</svg>\n' >bad.svg
run cut g.obj bad.svg -o c.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: bad.svg:2:"
assert_eq "$(cat c.obj)" "keep me"
assert_eq "$(cat out.txt)" ""

try "not well-formed XML"
printf '<svg>\n<path d="M0 0 L1 1"\n' >broken.svg
run cut g.obj broken.svg -o new.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: broken.svg:"
assert_absent new.obj

try "an open fix shape"
cat >openfix.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">
<path d="M0 5 H10" stroke="red"/>
<path id="anchor" d="M1 1 L2 1 L2 2" data-kiri="fix"/>
</svg>
EOF
run cut g.obj openfix.svg -o new.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: openfix.svg:3:"
assert_has "$(cat err.txt)" "anchor"
assert_has "$(cat err.txt)" "is not closed"
assert_absent new.obj

try "a clamp curve jumping between pieces"
cat >jump.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
<path id="j" d="M0 0 L100 100" data-kiri="clamp"/>
</svg>
EOF
cat >two.obj <<'EOF'
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 3 0 0
v 4 0 0
v 4 1 0
v 3 1 0
f 1 2 3 4
f 5 6 7 8
EOF
run cut two.obj jump.svg -o new.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: jump.svg:2: clamp path 'j': leg 1:"
assert_absent new.obj

try "a pattern off the sheet"
printf '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><path d="M200 200 L300 300"/></svg>\n' >off.svg
run cut g.obj off.svg -o new.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "misses the sheet"
assert_absent new.obj

try "an unwritable -o: only the error, exit 1, the old file intact"
printf 'keep me\n' >c.obj
# a file size limit makes the write fail part way (as root a read-only
# directory would not); the report, valid: yes included, once came first
(
    trap '' XFSZ
    ulimit -f 1
    exec "$KIRI" cut g.obj "$pat/central-slit.svg" -o c.obj
) >out.txt 2>err.txt
rc=$?
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: c.obj: cannot write"
assert_eq "$(cat out.txt)" ""
assert_eq "$(cat c.obj)" "keep me"
run cut g.obj "$pat/central-slit.svg" -o no/such/dir/c.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: no/such/dir/c.obj: cannot create a temporary file here"
assert_eq "$(cat out.txt)" ""

try "a PNG as the mesh: not an OBJ file, at its first line"
printf '\211PNG\r\n\032\n\000\000\000\rIHDR' >x.png
run cut x.png "$pat/central-slit.svg" -o new.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: x.png:1: not an OBJ file"
assert_absent new.obj

try "a missing mesh"
run cut nothere.obj "$pat/central-slit.svg" -o new.obj
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "kiri: "
assert_absent new.obj

# ---- usage: exit 2 ------------------------------------------------------------
try "usage errors"
run cut g.obj "$pat/central-slit.svg"
assert_eq "$rc" 2
run cut g.obj -o x.obj
assert_eq "$rc" 2
run cut g.obj "$pat/central-slit.svg" -o x.obj --snap -1
assert_eq "$rc" 2
run cut g.obj "$pat/central-slit.svg" -o x.obj --tolerance 0
assert_eq "$rc" 2
run cut g.obj "$pat/central-slit.svg" -o x.obj --frobnicate
assert_eq "$rc" 2
run cut --help
assert_eq "$rc" 0
assert_has "$(cat out.txt)" "usage: kiri cut"
assert_absent x.obj

sys_finish
