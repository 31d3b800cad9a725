#!/bin/sh
# fuzz.sh - run each libFuzzer binary for a bounded time: `sh tests/fuzz.sh SECONDS build/fuzz/fuzz_<x> ...`.
# Seeds: patterns/*.<x>, examples/*.<x>, tests/<x>_corpus/* and tests/regress/<x>/*, copied into
# build/fuzz/corpus_<x> (which keeps what earlier runs found);
# crashes land in build/fuzz/crash_<x>/ (keep them in tests/regress/<x>/ once fixed).
secs=${1:?usage: fuzz.sh SECONDS FUZZER...}
shift
status=0
# UBSan findings stop the run like ASan ones (the fuzz build lets them recover)
UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export UBSAN_OPTIONS
for bin in "$@"; do
    name=$(basename "$bin"); name=${name#fuzz_}
    corpus=build/fuzz/corpus_$name
    crash=build/fuzz/crash_$name
    mkdir -p "$corpus" "$crash"
    for f in patterns/*."$name" examples/*."$name" tests/"$name"_corpus/* tests/regress/"$name"/*; do
        [ -f "$f" ] && cp "$f" "$corpus/"
    done
    dict=""
    [ -f "tests/fuzz_$name.dict" ] && dict="-dict=tests/fuzz_$name.dict"
    echo "fuzz $name: $secs s, $(ls "$corpus" | wc -l) inputs in $corpus"
    if ! "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$crash/" $dict "$corpus" 2>"build/fuzz/$name.log"; then
        status=1
        echo "fuzz $name: FAILED, see build/fuzz/$name.log and $crash/"
        tail -40 "build/fuzz/$name.log"
    else
        grep -E '^stat::(number_of_executed_units|peak_rss_mb)' "build/fuzz/$name.log"
        echo "fuzz $name: ok"
    fi
done
exit $status
