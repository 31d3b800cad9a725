# syslib.sh - shared by the tests/sys_*.sh system tests (entr's try/assert
# style): source it first; it makes $KIRI absolute, moves into a scratch
# directory removed on exit, and gives try/fail/assert_eq/assert_has/key/run
# and sys_finish, which prints the summary and sets the exit code.
KIRI=${KIRI:-build/kiri}
case $KIRI in /*) ;; *) KIRI=$PWD/$KIRI ;; esac
root=$PWD
pat=$root/patterns
sys_name=$(basename "$0")
tmp=$(mktemp -d "${TMPDIR:-/tmp}/kiri_${sys_name%.sh}.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM
cd "$tmp" || exit 1

checks=0
failed=0
what=""

try() { what=$1; }
fail() {
    failed=$((failed + 1))
    printf '%s: FAILED: %s: %s\n' "$sys_name" "$what" "$1"
}
assert_eq() { # got want [detail]
    checks=$((checks + 1))
    [ "$1" = "$2" ] || fail "expected '$2', got '$1'${3:+ ($3)}"
}
assert_has() { # text needle
    checks=$((checks + 1))
    case $1 in *"$2"*) ;; *) fail "'$1' does not contain '$2'" ;; esac
}
assert_awk() { # condition var=value... : an awk condition on the values
    checks=$((checks + 1))
    cond=$1
    shift
    awk "$@" "BEGIN { exit !($cond) }" || fail "not true: $cond ($*)"
}
# the value of "key: value" in file $2
key() { sed -n "s/^$1: //p" "$2"; }
# run kiri with stdout in out.txt and stderr in err.txt; the exit code in $rc
run() {
    "$KIRI" "$@" >out.txt 2>err.txt
    rc=$?
}
sys_finish() {
    if [ "$failed" -ne 0 ]; then
        echo "$sys_name: $failed of $checks checks failed"
        exit 1
    fi
    echo "$sys_name: all $checks checks passed"
    exit 0
}
