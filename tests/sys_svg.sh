#!/bin/sh
# sys_svg.sh - system test of what a pattern's colours mean (kiri cut --color),
# the shapes: line, warnings for shapes left out, and errors that find the
# element in a file of one long line (issue 16).
. "$(dirname "$0")/syslib.sh"
svgs=$root/tests/svg
cp "$svgs/other-tool.svg" "$svgs/one-line-error.svg" . || exit 1
# the column of the first occurrence of $1 on line $2 of file $3
col_of() { awk -v s="$1" -v l="$2" 'NR == l { print index($0, s) }' "$3"; }
# the sum of the counts on a shapes: line ("cut=12 fold=3" gives 15)
shapes_sum() { printf '%s\n' "$1" | awk '{ n = 0; for (i = 1; i <= NF; i++) { split($i, kv, "="); if (kv[2] == "") exit 1; n += kv[2] } if (NF) print n }'; }

try "a sheet to cut"
run gen quad 40 40 -o q.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run info q.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key faces out.txt)" 1600

try "another tool's file cut with its colour mapping"
run cut q.obj other-tool.svg -o c.obj --color red=outline --color 'rgb(0,255,0)=ignore' --color blue=ignore
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key shapes out.txt)" "cut=9 outline=1 ignore=18"
assert_eq "$(cat err.txt)" ""
assert_eq "$(key valid out.txt)" yes
assert_awk 'e > 0' -v e="$(key edges_cut out.txt)"

try "the default colours: open green lines are warned of and left out"
run cut q.obj other-tool.svg -o d.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key shapes out.txt)" "cut=33 fold=9"
assert_eq "$(grep -c ': warning: ' err.txt)" 9
c=$(col_of '<line x1="112" y1="87"' 3 other-tool.svg)
assert_num "$c"
assert_eq "$(sed -n 1p err.txt)" "other-tool.svg:3:$c: warning: <line> #13 (x1=112, y1=87): fix shape (by its colour) is not closed (it runs from (112, 87) to (112, 93)); left out"
assert_eq "$(key valid out.txt)" yes

try "an error in a one-line file names the element, its line and column"
run cut q.obj one-line-error.svg -o e.obj
assert_eq "$rc" 1
c=$(col_of '<line x1="70.7"' 2 one-line-error.svg)
assert_num "$c"
assert_has "$(cat err.txt)" "kiri: one-line-error.svg:2:$c: <line> #212 (x1=70.7, y1=317.3): fix shape is not closed"
assert_eq "$(cat out.txt)" ""
assert_absent e.obj

try "--color takes every CSS colour form"
cat >forms.svg <<'SVG'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
<path d="M10 20 H90" stroke="#123456"/>
<path d="M10 35 H90" stroke="#aabbcc"/>
<path d="M10 50 H90" stroke="rgb(200,100,50)"/>
<path d="M10 65 H90" stroke="#ff8000"/>
<path d="M10 80 H90" stroke="teal"/>
</svg>
SVG
run cut q.obj forms.svg -o f.obj --color '#123456=fold' --color '#abc=fold' \
    --color 'rgb(200,100,50)=fold' --color 'rgb(100%,50%,0%)=fold' --color TEAL=ignore
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key shapes out.txt)" "fold=4 ignore=1"
assert_awk 'c > 0' -v c="$(key creases out.txt)"
assert_eq "$(key edges_cut out.txt)" 0
run cut q.obj forms.svg -o f.obj --color=teal=cut
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key shapes out.txt)" "cut=5"

try "a bad --color is a usage error naming it"
for arg in reddish=cut red=slice red '#ff00000=fold' =cut; do
    rm -f u.obj
    run cut q.obj forms.svg -o u.obj --color "$arg"
    assert_eq "$rc" 2 "--color $arg"
    assert_has "$(cat err.txt)" "kiri cut: --color $arg: "
    assert_has "$(cat err.txt)" "usage: kiri cut"
    assert_absent u.obj
done
run cut q.obj forms.svg -o u.obj --color red=slice
assert_has "$(cat err.txt)" "'slice' is not a mode (cut, clamp, fold, fix, handle, outline or ignore)"
run cut q.obj forms.svg -o u.obj --color reddish=cut
assert_has "$(cat err.txt)" "'reddish' is not a colour"

try "shapes: on every pattern agrees with its comment's Expected figure"
n=0
for f in "$pat"/*.svg; do
    want=$(tr '\n' ' ' <"$f" | sed -n 's/.*Expected: \([0-9][0-9]*\) shape.*/\1/p')
    [ -n "$want" ] || continue
    run cut q.obj "$f" -o p.obj
    assert_eq "$rc" 0 "$(basename "$f"): $(cat err.txt)"
    assert_same "$(shapes_sum "$(key shapes out.txt)")" "$want" "$(basename "$f")"
    n=$((n + 1))
done
assert_awk 'n >= 9' -v n="$n"

sys_finish
