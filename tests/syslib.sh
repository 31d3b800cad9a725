# syslib.sh - shared by the tests/sys_*.sh system tests (entr's try/assert
# style): source it first; it makes $KIRI absolute, moves into a scratch
# directory removed on exit, and gives try/fail/assert_*/key/run and
# sys_finish, which prints the summary and sets the exit code. A check that
# wants a number fails on an empty or non-numeric value: a command that
# printed nothing never passes one (tests/mutation.sh makes sure).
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

# SYS_TRY names the block for tests/mutation.sh's wrapper kiri
try() {
    what=$1
    SYS_TRY=$1
    export SYS_TRY
}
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
# is_num value: a decimal number, one line, nothing else (not inf or nan)
is_num() {
    _num=$1 awk 'BEGIN { exit !(ENVIRON["_num"] ~ /^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?$/) }'
}
assert_num() { # value... : each one a number
    checks=$((checks + 1))
    for _v in "$@"; do
        is_num "$_v" || fail "'$_v' is not a number"
    done
}
assert_awk() { # condition -v var=value... : an awk condition on the values, each a number
    checks=$((checks + 1))
    _cond=$1
    shift
    _bad=""
    _next=flag
    for _a in "$@"; do
        if [ $_next = flag ]; then
            [ "$_a" = -v ] || _bad=${_bad:-"'$_a' is not -v"}
            _next=pair
        else
            case $_a in
            [A-Za-z_]*=*) is_num "${_a#*=}" || _bad=${_bad:-"${_a%%=*} '${_a#*=}' is not a number"} ;;
            *) _bad=${_bad:-"'$_a' is not var=value"} ;;
            esac
            _next=flag
        fi
    done
    [ $_next = pair ] && _bad=${_bad:-"-v without var=value"}
    if [ -n "$_bad" ]; then
        fail "$_bad: $_cond ($*)"
    else
        awk "$@" "BEGIN { exit !($_cond) }" || fail "not true: $_cond ($*)"
    fi
}
assert_same() { # got want [detail]: equal and not empty
    checks=$((checks + 1))
    if [ -z "$2" ]; then
        fail "expected a value, got nothing${3:+ ($3)}"
    elif [ "$1" != "$2" ]; then
        fail "expected '$2', got '$1'${3:+ ($3)}"
    fi
}
assert_absent() { # file: not written
    checks=$((checks + 1))
    if [ -e "$1" ]; then fail "$1 was written"; fi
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
