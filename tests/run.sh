#!/bin/sh
# run.sh - run every cmocka test binary given, then the shell system tests and
# their mutation test, and close with one line a CI reader understands:
# "N passed, N failed".
# KIRI_TESTS picks how much: all (the default), nomutation (the mutation test
# checks the scripts, not the binary: once per change is enough, so the
# sanitizer build skips it), unit (the cmocka binaries alone).
what=${KIRI_TESTS:-all}
case $what in all | nomutation | unit) ;; *) echo "run.sh: KIRI_TESTS=$what: all, nomutation or unit" >&2; exit 2 ;; esac
passed=0; failed=0; broken=""
for t in "$@"; do
    out=$("$t" 2>&1); rc=$?
    printf '%s\n' "$out"
    p=$(printf '%s\n' "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | tail -1)
    f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | tail -1)
    passed=$((passed + ${p:-0})); failed=$((failed + ${f:-0}))
    if [ $rc -ne 0 ] && [ -z "$f" ]; then failed=$((failed + 1)); broken="$broken $t"; fi
done
# The system tests in two lanes at once (two cores; each is mostly one
# process at a time), taken from one queue, the slowest first; each lane's
# output kept apart and printed in order once both are done.
if [ "$what" != unit ]; then
    q=$(mktemp -d "${TMPDIR:-/tmp}/kiri_run.XXXXXX") || exit 1
    mkdir "$q/queue"
    for s in tests/sys_*.sh; do
        [ -f "$s" ] || continue
        case $s in
        */sys_examples.sh | */sys_watch.sh | */sys_refine.sh | */sys_solve.sh | */sys_extremes.sh) k=1 ;;
        *) k=2 ;;
        esac
        : >"$q/queue/$k-${s#tests/}"
    done
    lane() {
        : >"$q/results$1"
        while :; do
            s=""
            for f in "$q"/queue/*; do
                [ -e "$f" ] || break
                if mv "$f" "$q/taken$1-${f##*/}" 2>/dev/null; then
                    s=tests/${f##*/}
                    s=tests/${s#tests/*-}
                    break
                fi
            done
            [ -n "$s" ] || break
            if KIRI="${KIRI:-build/kiri}" sh "$s" >"$q/out-${s#tests/}" 2>&1; then
                echo "ok $s" >>"$q/results$1"
            else
                echo "failed $s" >>"$q/results$1"
            fi
        done
    }
    lane 1 &
    l1=$!
    lane 2 &
    l2=$!
    wait $l1
    wait $l2
    for s in tests/sys_*.sh; do
        [ -f "$q/out-${s#tests/}" ] || continue
        cat "$q/out-${s#tests/}"
        if cat "$q/results1" "$q/results2" | grep -qx "ok $s"; then
            passed=$((passed + 1)); echo "[       OK ] $s"
        else
            failed=$((failed + 1)); echo "[  FAILED  ] $s"
        fi
    done
    rm -rf "$q"
fi
# the system tests must fail when a command does nothing (tests/mutation.sh)
if [ "$what" = all ] && [ -f tests/mutation.sh ]; then
    if KIRI="${KIRI:-build/kiri}" sh tests/mutation.sh; then passed=$((passed + 1)); echo "[       OK ] tests/mutation.sh"
    else failed=$((failed + 1)); echo "[  FAILED  ] tests/mutation.sh"; fi
fi
[ -n "$broken" ] && echo "crashed or failed without a cmocka summary:$broken"
echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
