#!/bin/sh
# sys_tui.sh - `kiri tui SCENE.yaml` driven as a person would: tmux runs it
# on a small scene, send-keys types, capture-pane reads the screen. The
# panes name the meshes, patterns and sets; + changes a weight and solves
# again; a pattern saved from outside re-cuts it; a broken one shows its
# error and keeps the last result; w writes the tuned weights into the scene
# file and nothing else; q quits with status 0, the terminal restored.
. "$(dirname "$0")/syslib.sh"

command -v tmux >/dev/null 2>&1 || { echo "sys_tui.sh: FAILED: tmux is missing (make deps)"; exit 1; }
sock=kiri_tui_$$
tm() { tmux -L "$sock" -f /dev/null "$@"; }
trap 'tmux -L "$sock" kill-server >/dev/null 2>&1; rm -rf "$tmp"' EXIT INT TERM

# one slit across the middle (the second save adds a crossing one)
cat >slit.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100" width="100mm" height="100mm">
  <path d="M30 50 H70" fill="none" stroke="#ff0000" stroke-width="0.5"/>
</svg>
EOF
cat >scene.yaml <<'EOF'
# a 12 x 12 sheet with one slit, held at the bottom, pulled at the top
mesh:
  name: sheet
  generate: [quad, 12, 12]
  size: [12, 12]
  patterns: [{file: slit.svg}]   # the slit

constraints:
  - {name: edges, type: edge-strain, weight: 1, range: [0.98, 1.02]}
  - {name: base, type: fixed, on: {side: bottom}}
  # a block map without a weight: w adds one
  - name: pull
    type: handle
    on: {side: top}
    move: [0, 1, 0]
solve: {preset: draft}
EOF
cp scene.yaml scene.orig

# The pane runs this: the front end, then its exit status and the terminal
# state it left; the pane stays so that the screen can be read after q.
# env.sh hands it this shell's variables (tmux's server has its own).
cat >run.sh <<'EOF'
. ./env.sh
LANG=C.UTF-8 LC_ALL=C.UTF-8; export LANG LC_ALL
"$KIRI" tui scene.yaml
echo "EXIT=$?" >exit.txt
stty -a >stty.txt 2>&1
echo "shell: restored"
exec sleep 60
EOF

screen() { tm capture-pane -p -t kiri >screen.txt 2>/dev/null || : >screen.txt; }
# wait_for TEXT: poll the screen (up to 10 s: sanitizer builds on a loaded machine are slow) until it shows TEXT; 1 if it
# never does or the front end has ended
wait_for() {
    _i=0
    while [ $_i -lt 100 ]; do
        screen
        grep -qF -- "$1" screen.txt && return 0
        [ -s exit.txt ] && [ "$2" != after ] && return 1
        tm has-session -t kiri 2>/dev/null || return 1
        sleep 0.1
        _i=$((_i + 1))
    done
    return 1
}
# the mesh row's vertex count, the solve counter and a set's row
mesh_vertices() { screen; awk '$1 == "sheet" && $3 == "v" { print $2; exit }' screen.txt; }
solves() { screen; sed -n 's/.*| solve \([0-9][0-9]*\) .*/\1/p' screen.txt | head -1; }
set_row() { screen; grep -m1 "^ *$1 " screen.txt; }
# weight_of SET: the weight its row shows (name type on|off w WEIGHT elements ...)
weight_of() { set_row "$1" | awk '$4 == "w" { print $5 }'; }
# wait_change CMD OLD: poll (up to 10 s) until CMD prints something other than OLD
wait_change() {
    _i=0
    while [ $_i -lt 100 ]; do
        _now=$($1)
        [ -n "$_now" ] && [ "$_now" != "$2" ] && { echo "$_now"; return 0; }
        [ -s exit.txt ] && break
        tm has-session -t kiri 2>/dev/null || break
        sleep 0.1
        _i=$((_i + 1))
    done
    echo "$_now"
}
start() {
    : >env.sh
    for v in KIRI SYS_TRY MUT_LOG MUT_CMD MUT_RC MUT_KIRI; do
        eval "val=\${$v-}"
        printf "%s='%s'; export %s\n" "$v" "$(printf '%s' "$val" | sed "s/'/'\\\\''/g")" "$v" >>env.sh
    done
    tm new-session -d -s kiri -x 100 -y 30 "sh $tmp/run.sh" 2>/dev/null && return 0
    # a tmux that cannot become a daemon (no /dev/null device): its server in the foreground
    tm -D >/dev/null 2>&1 &
    for _i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20; do
        tm new-session -d -s kiri -x 100 -y 30 "sh $tmp/run.sh" 2>/dev/null && return 0
        sleep 0.1
    done
    return 1
}

# ---- the panes ---------------------------------------------------------------
try "tui: the panes list the scene's meshes, patterns and sets by name"
start || fail "tmux would not start"
wait_for "constraint sets (3)" || fail "no sets pane: $(cat screen.txt)"
wait_for "| solve 1 " || fail "no first solve: $(cat screen.txt)"
assert_has "$(cat screen.txt)" "meshes (1)"
assert_has "$(cat screen.txt)" "patterns (1)"
assert_has "$(set_row slit.svg)" "applied"
assert_has "$(set_row edges)" "edge-strain"
assert_has "$(set_row base)" "fixed"
assert_has "$(set_row pull)" "handle"
v1=$(mesh_vertices)
assert_awk 'v > 144' -v v="$v1"
assert_has "$(cat screen.txt)" "last change ran mesh,patterns,cut"

# ---- a weight -------------------------------------------------------------------
try "tui: + on a set changes its displayed weight and solves again"
assert_eq "$(weight_of edges)" 1
s1=$(solves)
tm send-keys -t kiri +
assert_eq "$(wait_change 'weight_of edges' 1)" 2
s2=$(wait_change solves "$s1")
assert_awk 'b == a + 1' -v a="$s1" -v b="$s2"
wait_for "last change ran factorize" || fail "the weight change ran: $(grep 'last change' screen.txt)"

# ---- a pattern saved from outside -----------------------------------------------
try "tui: a pattern saved from outside changes the counts on screen"
sed 's/M30 50 H70/M20 50 H80 M50 20 V40/' slit.svg >slit.tmp && mv slit.tmp slit.svg
v2=$(wait_change mesh_vertices "$v1")
assert_awk 'b > a' -v a="$v1" -v b="$v2"
wait_for "last change ran patterns,cut" || fail "the save ran: $(grep 'last change' screen.txt)"
assert_has "$(set_row slit.svg)" "applied"

# ---- a broken pattern -------------------------------------------------------------
try "tui: a broken pattern shows its error line, the last result stays"
printf '<svg xmlns="http://www.w3.org/2000/svg">\n<path d="M0 0 L\n' >slit.tmp && mv slit.tmp slit.svg
wait_for "error: " || fail "no error line: $(cat screen.txt)"
assert_has "$(grep 'error: ' screen.txt | tail -1)" "slit.svg:"
assert_eq "$(mesh_vertices)" "$v2" "the last result stays"
case $(set_row slit.svg) in *applied*) fail "the broken pattern still reads applied" ;; esac

# ---- w ------------------------------------------------------------------------------
try "tui: w writes the changed weights into the scene file, every other line as it was"
assert_eq "$(weight_of pull)" 100
tm send-keys -t kiri j j +
assert_eq "$(wait_change 'weight_of pull' 100)" 200
tm send-keys -t kiri w
wait_for "wrote 2 values" || fail "no note of the write: $(head -1 screen.txt)"
sed -e '/name: edges/s/weight: 1,/weight: 2,/' -e 's/^    move: \[0, 1, 0\]$/&\
    weight: 200/' scene.orig >want.yaml
assert_eq "$(diff want.yaml scene.yaml && echo same)" same
assert_eq "$(diff scene.orig scene.yaml | grep -c '^[<>]')" 3

# ---- q ------------------------------------------------------------------------------
try "tui: q quits with exit status 0 and the terminal restored"
tm send-keys -t kiri q
wait_for "shell: restored" after || fail "the front end did not end: $(cat screen.txt)"
assert_eq "$(cat exit.txt 2>/dev/null)" "EXIT=0"
assert_has " $(tr '\n;' '  ' <stty.txt) " " icanon "
assert_has " $(tr '\n;' '  ' <stty.txt) " " echo "
case $(cat screen.txt) in *"constraint sets"*) fail "the panes are still on the screen" ;; esac

sys_finish
