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
for s in tests/sys_*.sh; do
    [ "$what" = unit ] && break
    [ -f "$s" ] || continue
    if KIRI="${KIRI:-build/kiri}" sh "$s"; then passed=$((passed + 1)); echo "[       OK ] $s"
    else failed=$((failed + 1)); echo "[  FAILED  ] $s"; fi
done
# the system tests must fail when a command does nothing (tests/mutation.sh)
if [ "$what" = all ] && [ -f tests/mutation.sh ]; then
    if KIRI="${KIRI:-build/kiri}" sh tests/mutation.sh; then passed=$((passed + 1)); echo "[       OK ] tests/mutation.sh"
    else failed=$((failed + 1)); echo "[  FAILED  ] tests/mutation.sh"; fi
fi
[ -n "$broken" ] && echo "crashed or failed without a cmocka summary:$broken"
echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
