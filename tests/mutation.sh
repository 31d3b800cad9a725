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
# none); its output in $tmp/out.txt, the calls it made in $tmp/calls.txt
suite() {
    rm -rf "$tmp/log" && mkdir "$tmp/log" || exit 1
    MUT_LOG=$tmp/log MUT_CMD=$2 MUT_RC=$3 MUT_KIRI=$KIRI KIRI=$tmp/kiri \
        sh "tests/$1" >"$tmp/out.txt" 2>&1
    src=$?
    cat "$tmp"/log/call.* 2>/dev/null | sort -u >"$tmp/calls.txt"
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
for s in tests/sys_*.sh; do
    s=${s#tests/}
    # unmutated, through the wrapper: green, or a red below proves nothing
    checks=$((checks + 1))
    if ! suite "$s" "" 0; then
        fail "$s fails through the wrapper before any mutation:"
        sed 's/^/    /' "$tmp/out.txt"
        continue
    fi
    cmds=$(cut -d'|' -f1 "$tmp/calls.txt" | sort -u)
    [ -n "$cmds" ] || { checks=$((checks + 1)); fail "$s never runs kiri"; continue; }
    for c in $cmds; do
        for r in 1 0; do
            checks=$((checks + 1))
            if suite "$s" "$c" "$r"; then
                fail "$s passes when '$c' exits $r without output"
                continue
            fi
            # every block that ran the mutated command reports a failure
            blocks=$(sed -n "s/^$c|//p" "$tmp/calls.txt")
            n=0
            f0=$failed
            while IFS= read -r b; do
                n=$((n + 1))
                checks=$((checks + 1))
                grep -qF "$s: FAILED: $b: " "$tmp/out.txt" ||
                    fail "$s: block '$b' passes when '$c' exits $r without output"
            done <<EOF
$blocks
EOF
            [ "$failed" -eq "$f0" ] &&
                echo "mutation.sh: $s fails when '$c' exits $r without output, in all $n blocks that run it"
        done
    done
done

if [ "$failed" -ne 0 ]; then
    echo "mutation.sh: $failed of $checks checks failed"
    exit 1
fi
echo "mutation.sh: all $checks checks passed"
