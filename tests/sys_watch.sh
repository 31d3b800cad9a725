#!/bin/sh
# sys_watch.sh - `kiri watch SCENE.yaml` as a designer uses it: a pattern
# saved in place, renamed over, by vim itself, 50 times within a second,
# deleted and recreated, saved broken and fixed again, a scene save that
# names another pattern, and SIGTERM / SIGINT ending it with exit 0. Every
# wait polls for the line it expects (at most 10 s); "nothing more" is looked
# for during 0.3 s, six debounce windows.
. "$(dirname "$0")/syslib.sh"

wpid=""
trap '[ -n "$wpid" ] && kill "$wpid" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM

# A 10 x 10 paper sheet of unit quads, a horizontal slit along v = 5 from u
# = A to u = B (along the grid's edges: cut_length B - A, and B - A - 1
# inner vertices doubled: 121 + B - A - 1 vertices).
slit() { # A B
    printf '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">\n'
    printf '  <path d="M %s 5 L %s 5" stroke="red" fill="none"/>\n</svg>\n' "$1" "$2"
}
slit 3 7 >p.svg
mkdir pat && slit 1 9 >pat/q.svg
cat >scene.yaml <<EOF
mesh:
  name: sheet
  generate: [quad, 10, 10]
  size: [10, 10]
  patterns: [{file: p.svg, fit: [0, 0, 10, 10]}]
material: paper
constraints:
  - {name: base, type: fixed, on: {side: bottom}}
  - {name: pull, type: handle, on: {side: top}, move: [0, 1, 0]}
solve: {preset: draft}
export: {obj: out.obj}
EOF

# the number of lines kiri watch wrote
lines() { if [ -f watch.txt ]; then wc -l <watch.txt | tr -d ' '; else echo 0; fi; }
# wait_lines N: until watch.txt has N lines (0: it has, 1: not within 10 s or
# kiri exited first)
wait_lines() {
    _i=0
    while [ "$(lines)" -lt "$1" ]; do
        if ! kill -0 "$wpid" 2>/dev/null || [ $_i -ge 200 ]; then
            [ "$(lines)" -ge "$1" ]
            return
        fi
        sleep 0.05
        _i=$((_i + 1))
    done
}
# line N: the N-th line; field NAME [N]: the value after the word NAME in it
line() { sed -n "${1}p" watch.txt; }
field() { line "${2:-$(lines)}" | awk -v k="$1" '{ for (i = 1; i < NF; i++) if ($i == k) { print $(i + 1); exit } }'; }
# expect_one WHAT: exactly one new line after $n0 lines, beginning WHAT
expect_one() {
    wait_lines $((n0 + 1)) || fail "no line within 10 s after $n0 (watch.txt: $(cat watch.txt))"
    sleep 0.3
    assert_eq "$(lines)" $((n0 + 1)) "one line per save: $(sed -n "$((n0 + 1)),\$p" watch.txt)"
    assert_has "$(line $((n0 + 1)))" "$1"
}
obj_vertices() { grep -c '^v ' out.obj; }
# wait_exit: wait for kiri watch ($wpid) to end, at most 10 s (then it is
# killed and that is a failure); its status in $rc
wait_exit() {
    _i=0
    while kill -0 "$wpid" 2>/dev/null && [ $_i -lt 200 ]; do
        sleep 0.05
        _i=$((_i + 1))
    done
    if kill -0 "$wpid" 2>/dev/null; then
        fail "still running 10 s later"
        kill -KILL "$wpid"
    fi
    wait "$wpid"
    rc=$?
    wpid=""
}

# ---- the first solve -------------------------------------------------------------
try "watch: solves, exports and says so in one line"
"$KIRI" watch scene.yaml --debounce 50 >watch.txt 2>watch.err &
wpid=$!
wait_lines 1 || fail "no first line within 10 s ($(cat watch.err))"
assert_eq "$(line 1 | cut -d' ' -f1-2)" "solved scene.yaml"
assert_eq "$(field stages 1 | cut -d= -f1)" mesh
assert_has "$(field stages 1)" ",solve="
assert_has "$(field stages 1)" ",export="
assert_awk 'i > 0' -v i="$(field iterations 1)"
assert_num "$(field energy 1)" "$(field max_violation 1)" "$(field ms 1)"
assert_eq "$(field cut_length 1)" 4
assert_eq "$(field vertices 1)" 124
assert_eq "$(field obj 1)" out.obj
assert_same "$(obj_vertices)" 124
assert_eq "$(cat watch.err)" ""

# ---- one save, one re-solve, whichever way the editor saves ----------------------
try "watch: a pattern written in place re-solves once"
n0=$(lines)
slit 2 8 >p.svg
expect_one "solved p.svg stages patterns="
assert_eq "$(field cut_length)" 6
assert_eq "$(field vertices)" 126
assert_same "$(obj_vertices)" 126
# a pattern change redoes patterns onward, never the mesh
case $(field stages) in mesh=*) fail "a pattern save rebuilt the mesh: $(field stages)" ;; esac

try "watch: a temporary renamed over the pattern re-solves once"
n0=$(lines)
slit 1 9 >.p.svg.tmp
mv .p.svg.tmp p.svg
expect_one "solved p.svg "
assert_eq "$(field cut_length)" 8
assert_same "$(obj_vertices)" 128

try "watch: a save by vim re-solves once"
n0=$(lines)
if command -v vim >/dev/null 2>&1; then
    vim -u NONE -i NONE -N -es -c '%s/M 1 5 L 9 5/M 3 5 L 8 5/' -c 'wq' p.svg </dev/null >/dev/null 2>&1 ||
        fail "vim failed"
    expect_one "solved p.svg "
    assert_eq "$(field cut_length)" 5
    assert_same "$(obj_vertices)" 125
else
    fail "vim is not installed (make deps installs it)"
fi
assert_eq "$(grep -c 4913 watch.txt)" 0 "vim's probe file is nobody's business"

# ---- a burst --------------------------------------------------------------------------
try "watch: 50 saves within a second end in the last content, in far fewer re-solves"
n0=$(lines)
start=$(date +%s%N)
i=0
while [ $i -lt 49 ]; do
    # in place and renamed over, turn about: slits of length 6 and 8
    if [ $((i % 2)) = 0 ]; then slit 2 8 >p.svg; else slit 1 9 >t.svg && mv t.svg p.svg; fi
    sleep 0.01
    i=$((i + 1))
done
slit 4 7 >p.svg # the 50th: length 3, 2 inner vertices doubled
took=$((($(date +%s%N) - start) / 1000000))
# wait until the last line says the last content, then that nothing more comes
j=0
while [ "$(field cut_length)" != 3 ] && [ $j -lt 200 ] && kill -0 "$wpid" 2>/dev/null; do
    sleep 0.05
    j=$((j + 1))
done
sleep 0.3
assert_eq "$(field cut_length)" 3 "the last line: $(line "$(lines)")"
assert_eq "$(field vertices)" 123
assert_same "$(obj_vertices)" 123
solves=$(($(lines) - n0))
assert_awk 's >= 1 && s <= 10' -v s=$solves
assert_awk 't < 1500' -v t=$took
assert_eq "$(sed -n "$((n0 + 1)),\$p" watch.txt | grep -vc '^solved p.svg \|^cancelled p.svg:')" 0
echo "sys_watch.sh: 50 saves in $took ms gave $solves lines"

# ---- a file that goes and comes back -------------------------------------------------
try "watch: a deleted pattern is reported, the last result kept, and picked up again"
n0=$(lines)
cp out.obj good.obj
rm p.svg
expect_one "error p.svg: gone (keeping the last result)"
cmp -s out.obj good.obj || fail "the export changed when the pattern went"
n0=$(lines)
slit 2 8 >p.svg
expect_one "solved p.svg "
assert_eq "$(field cut_length)" 6
assert_same "$(obj_vertices)" 126

# ---- a broken save -----------------------------------------------------------------------
try "watch: a bad SVG gives an error line with its file and line, the export byte-identical"
n0=$(lines)
cp out.obj good.obj
printf '<svg xmlns="http://www.w3.org/2000/svg">\n  <path d="M 1 5 L 9 5"\n' >p.svg
expect_one "error p.svg:"
assert_awk 'l >= 1' -v l="$(line $((n0 + 1)) | sed -n 's/^error p\.svg:\([0-9]*\):.*/\1/p')"
cmp -s out.obj good.obj || fail "a bad save changed the export"

try "watch: the next good save resumes"
n0=$(lines)
slit 1 9 >p.svg
expect_one "solved p.svg "
assert_eq "$(field cut_length)" 8
assert_same "$(obj_vertices)" 128
cmp -s out.obj good.obj && fail "the export was not written again"

# ---- the scene itself ------------------------------------------------------------------
try "watch: a scene save that names another pattern watches that one"
n0=$(lines)
sed 's|file: p.svg|file: pat/q.svg|' scene.yaml >s.tmp && mv s.tmp scene.yaml
expect_one "solved scene.yaml "
assert_eq "$(field cut_length)" 8
n0=$(lines)
slit 3 8 >pat/q.svg
expect_one "solved pat/q.svg "
assert_eq "$(field cut_length)" 5
assert_same "$(obj_vertices)" 125
# the old pattern is not the scene's any more
n0=$(lines)
slit 2 8 >p.svg
sleep 0.3
assert_eq "$(lines)" "$n0" "p.svg is no longer watched: $(sed -n "$((n0 + 1)),\$p" watch.txt)"

try "watch: a broken scene gives its file:line:column, then a fixed one resumes"
n0=$(lines)
cp out.obj good.obj
cp scene.yaml good.yaml
sed 's|solve: {preset: draft}|solve: {preset: drafty}|' good.yaml >scene.yaml
expect_one "error scene.yaml:"
assert_has "$(line $((n0 + 1)))" "scene.yaml:10:"
cmp -s out.obj good.obj || fail "a bad scene changed the export"
n0=$(lines)
cp good.yaml scene.yaml
expect_one "solved scene.yaml "

# ---- ending --------------------------------------------------------------------------------
try "watch: SIGTERM ends it with exit 0, the export whole"
kill -0 "$wpid" 2>/dev/null || fail "kiri watch is not running"
kill -TERM "$wpid"
wait_exit
assert_eq "$rc" 0
assert_same "$(obj_vertices)" 125
assert_eq "$(ls -a | grep -c 'out\.obj\.tmp')" 0 "no temporary left"
assert_eq "$(cat watch.err)" ""

try "watch: a save while it solves cancels that solve; SIGINT then ends it with exit 0"
# a larger sheet solved exactly (many seconds), so the save and the signal
# both come while it works
sed -e 's/quad, 10, 10/quad, 60, 60/' -e 's/preset: draft/preset: exact/' \
    -e 's|obj: out.obj|obj: big.obj|' scene.yaml >big.yaml
"$KIRI" watch big.yaml >big.txt 2>big.err &
wpid=$!
sleep 0.3
kill -0 "$wpid" 2>/dev/null || fail "kiri watch exited by itself ($(cat big.err))"
slit 2 8 >pat/q.svg
j=0
while ! grep -q '^cancelled' big.txt && [ $j -lt 200 ] && kill -0 "$wpid" 2>/dev/null; do
    sleep 0.05
    j=$((j + 1))
done
assert_eq "$(sed -n 1p big.txt)" "cancelled big.yaml: a newer save came"
sleep 0.2 # into the solve of the new content
t0=$(date +%s%N)
kill -INT "$wpid"
wait_exit
ms=$((($(date +%s%N) - t0) / 1000000))
assert_eq "$rc" 0
assert_awk 'ms < 2000' -v ms=$ms
assert_eq "$(wc -l <big.txt | tr -d ' ')" 1 "no solve finished: $(cat big.txt)"
assert_absent big.obj
assert_eq "$(ls -a | grep -c 'big\.obj\.tmp')" 0 "no temporary left"
assert_eq "$(cat big.err)" ""
echo "sys_watch.sh: SIGINT during a solve took $ms ms to end it"

try "watch: usage errors exit 2, a missing scene 1"
run watch
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "usage: kiri watch"
run watch scene.yaml --debounce soon
assert_eq "$rc" 2
run watch scene.yaml -o -
assert_eq "$rc" 2
run watch nowhere.yaml
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "nowhere.yaml"
run watch --help
assert_eq "$rc" 0
assert_has "$(cat out.txt)" "--once-after N"

try "watch: --once-after N exits 0 after N lines following the first"
"$KIRI" watch scene.yaml --once-after 1 --debounce 0 >once.txt 2>once.err &
wpid=$!
j=0
while [ "$(grep -c '^solved' once.txt)" -lt 1 ] && [ $j -lt 200 ] && kill -0 "$wpid" 2>/dev/null; do
    sleep 0.05
    j=$((j + 1))
done
slit 2 8 >pat/q.svg
wait_exit
assert_eq "$rc" 0 "stdout: $(cat once.txt) stderr: $(cat once.err)"
assert_eq "$(grep -c '^solved' once.txt)" 2 "stdout: $(cat once.txt)"
assert_has "$(sed -n 2p once.txt)" "solved pat/q.svg "
sys_finish
