#!/bin/sh
# mutation.sh - the system tests must notice a kiri that does nothing: each
# command in turn exits 1, then 0, without a word, and every tests/sys_*.sh
# that runs it must fail, in every block (try) that runs it.
# First the assertion helpers of tests/syslib.sh are shown values they must
# refuse. Run from the top of the tree with KIRI set, as tests/run.sh does.
KIRI=${KIRI:-build/kiri}
case $KIRI in /*) ;; *) KIRI=$PWD/$KIRI ;; esac
[ -x "$KIRI" ] || { echo "mutation.sh: no kiri at $KIRI"; exit 1; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/kiri_mutation.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM

# The wrapper notes each call's command and block in a file of its own
# (sys_cli.sh runs kiri under `ulimit -f 1`: no shared, growing log), then
# either does nothing, with status MUT_RC, or runs the real kiri.
cat >"$tmp/kiri" <<'EOF'
#!/bin/sh
note=$(mktemp "$MUT_LOG/call.XXXXXX") && printf '%s|%s\n' "$1" "$SYS_TRY" >"$note"
[ -n "$MUT_CMD" ] && [ "$1" = "$MUT_CMD" ] && exit "$MUT_RC"
exec "$MUT_KIRI" "$@"
EOF
chmod +x "$tmp/kiri"

checks=0
failed=0
fail() {
    failed=$((failed + 1))
    printf 'mutation.sh: FAILED: %s\n' "$1"
}
# suite cmd rc: run tests/suite through the wrapper with cmd mutated ("" for
# none); its output in $dir/out.txt, the calls it made in $dir/calls.txt
# ($dir: the lane's own scratch directory, so two lanes never share a file)
suite() {
    rm -rf "$dir/log" && mkdir "$dir/log" || exit 1
    MUT_LOG=$dir/log MUT_CMD=$2 MUT_RC=$3 MUT_KIRI=$KIRI KIRI=$tmp/kiri \
        sh "tests/$1" >"$dir/out.txt" 2>&1
    src=$?
    cat "$dir"/log/call.* 2>/dev/null | sort -u >"$dir/calls.txt"
    return $src
}

# ---- the helpers themselves: no number, no pass ------------------------------
# Before this check an awk condition on an empty value passed ("" < 1e-9), so
# "flat stays flat" passed when the solve had failed and printed nothing.
cat >"$tmp/helpers_fail.sh" <<'EOF'
. "$PWD/tests/syslib.sh"
try "each one fails"
assert_awk 'z < 1e-9' -v z=""
assert_awk 'a < 0.5 * b' -v a="" -v b=""
assert_awk 'z < 1e-9' -v z="$(printf '' | awk '{ print $6 - $3 }')"
assert_awk 'z < 1e-9' -v z="zero"
assert_awk 'z < 1e-9' -v z="nan"
assert_awk 'z < 1e-9' -v z="$(printf '0\n0')"
assert_awk 'z < 1e-9' -v z=0 -v
assert_awk 'z < 1e-9' z=0
assert_awk 'z < 1e-9' -v z=1
assert_num ""
assert_num 3 "3 4"
assert_same "" ""
touch written
assert_absent written
sys_finish
EOF
cat >"$tmp/helpers_pass.sh" <<'EOF'
. "$PWD/tests/syslib.sh"
try "each one passes"
assert_awk 'z < 1e-9' -v z=0
assert_awk 'z < 1e-9 && y > 25.5' -v z=-2.5e-12 -v y=26
assert_num 3 -4 .5 1. +7e3
assert_same 124 124
assert_absent nothing.obj
sys_finish
EOF
checks=$((checks + 1))
sh "$tmp/helpers_fail.sh" >"$tmp/out.txt" 2>&1
want=$(grep -c '^assert_' "$tmp/helpers_fail.sh")
grep -q "^helpers_fail.sh: $want of $want checks failed$" "$tmp/out.txt" ||
    { fail "an assertion helper passes a value it should refuse:"; sed 's/^/    /' "$tmp/out.txt"; }
checks=$((checks + 1))
sh "$tmp/helpers_pass.sh" >"$tmp/out.txt" 2>&1 ||
    { fail "an assertion helper refuses a good value:"; sed 's/^/    /' "$tmp/out.txt"; }

# ---- each command doing nothing turns its suites red ---------------------------
# mutate_suites LANE: suites taken one at a time from the queue ($tmp/queue,
# a file per suite, taken by renaming it away: one lane gets each), counts
# and messages into the lane's directory. Two lanes run at once (a machine
# has two cores; each suite is mostly one process at a time), the slowest
# suites queued first.
mutate_suites() {
    dir=$tmp/lane$1
    mkdir -p "$dir/taken"
    checks=0
    failed=0
    while :; do
        s=""
        for q in "$tmp"/queue/*; do
            [ -e "$q" ] || break
            if mv "$q" "$dir/taken/" 2>/dev/null; then
                s=${q##*/}
                s=${s#*-}
                break
            fi
        done
        [ -n "$s" ] || break
        # unmutated, through the wrapper: green, or a red below proves nothing
        checks=$((checks + 1))
        if ! suite "$s" "" 0; then
            fail "$s fails through the wrapper before any mutation:"
            sed 's/^/    /' "$dir/out.txt"
            continue
        fi
        cmds=$(cut -d'|' -f1 "$dir/calls.txt" | sort -u)
        [ -n "$cmds" ] || { checks=$((checks + 1)); fail "$s never runs kiri"; continue; }
        for c in $cmds; do
            for r in 1 0; do
                checks=$((checks + 1))
                if suite "$s" "$c" "$r"; then
                    fail "$s passes when '$c' exits $r without output"
                    continue
                fi
                # every block that ran the mutated command reports a failure
                blocks=$(sed -n "s/^$c|//p" "$dir/calls.txt")
                n=0
                f0=$failed
                while IFS= read -r b; do
                    n=$((n + 1))
                    checks=$((checks + 1))
                    grep -qF "$s: FAILED: $b: " "$dir/out.txt" ||
                        fail "$s: block '$b' passes when '$c' exits $r without output"
                done <<EOF
$blocks
EOF
                [ "$failed" -eq "$f0" ] &&
                    echo "mutation.sh: $s fails when '$c' exits $r without output, in all $n blocks that run it"
            done
        done
    done
    echo "$checks $failed" >"$dir/counts"
}

mkdir "$tmp/queue" || exit 1
for s in tests/sys_*.sh; do
    s=${s#tests/}
    case $s in # the slowest first, so the lanes end together
    sys_examples.sh | sys_watch.sh | sys_refine.sh | sys_solve.sh) k=1 ;;
    *) k=2 ;;
    esac
    : >"$tmp/queue/$k-$s"
done
mutate_suites 1 >"$tmp/lane1.txt" 2>&1 &
pid1=$!
mutate_suites 2 >"$tmp/lane2.txt" 2>&1 &
pid2=$!
wait $pid1
wait $pid2
cat "$tmp/lane1.txt" "$tmp/lane2.txt"
for l in 1 2; do
    if [ -f "$tmp/lane$l/counts" ]; then
        read -r c f <"$tmp/lane$l/counts"
        checks=$((checks + c))
        failed=$((failed + f))
    else
        fail "lane $l did not finish"
    fi
done

if [ "$failed" -ne 0 ]; then
    echo "mutation.sh: $failed of $checks checks failed"
    exit 1
fi
echo "mutation.sh: all $checks checks passed"
