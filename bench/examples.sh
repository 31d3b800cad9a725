#!/bin/sh
# examples.sh - the examples' speed against accuracy (part of `make bench`):
# each scene in examples/ solved at draft, normal and exact, plain and
# accelerated, beside a converged reference (exact, accelerated, up to
# KIRI_BENCH_REF_ITERS iterations per solve). Prints one table, and the CSV
# build/bench/examples.csv:
#   example,preset,accel,iterations,seconds,energy,gap,stop,max_edge_error
# gap is (E - E_ref) / (E_start - E_ref): the share of the energy drop the
# preset leaves undone (0: converged; 1: no progress; below 0: it went lower
# than the reference, which then had not converged either).
#   KIRI_BENCH_EXAMPLES="a b"  only these examples (names without .yaml)
#   KIRI_BENCH_REF_ITERS=K     the reference's iteration cap (default 20000)
#   KIRI_BENCH_MAX_SECONDS=S   cap on every solve (default 10; stop then says max_seconds)
set -u
KIRI=${1:-build/kiri}
OUT=build/bench
mkdir -p "$OUT" "$OUT/examples"
CSV="$OUT/examples.csv"
REF_ITERS=${KIRI_BENCH_REF_ITERS:-20000}
MAXS=${KIRI_BENCH_MAX_SECONDS:-10}
names=${KIRI_BENCH_EXAMPLES:-$(for f in examples/*.yaml; do basename "$f" .yaml; done)}
echo "example,preset,accel,iterations,seconds,energy,gap,stop,max_edge_error" > "$CSV"

# key: value report -> "iterations seconds energy stop max_edge_error energy_start"
run() { # example preset accel [extra...]
    ex=$1 preset=$2 accel=$3
    shift 3
    "$KIRI" solve "examples/$ex.yaml" -o "$OUT/examples/$ex.obj" --preset "$preset" \
        --accel "$accel" --max-seconds "$MAXS" "$@" 2>/dev/null |
        awk '/^iterations:/ {i=$2} /^seconds:/ {s=$2} /^energy:/ {e=$2} /^stop:/ {st=$2}
             /^max_edge_error:/ {m=$2} /^energy_start:/ {e0=$2}
             END {if (i == "") exit 1; print i, s, e, st, m, e0}'
}

for ex in $names; do
    [ -f "examples/$ex.yaml" ] || { echo "examples.sh: no examples/$ex.yaml" >&2; continue; }
    ref=$(run "$ex" exact on --iters "$REF_ITERS") || { echo "$ex: the reference failed" >&2; continue; }
    eref=$(echo "$ref" | awk '{print $3}')
    e0=$(echo "$ref" | awk '{print $6}')
    for preset in draft normal exact; do
        for accel in off on; do
            r=$(run "$ex" "$preset" "$accel") || { echo "$ex,$preset,$accel,,,,,error," >> "$CSV"; continue; }
            echo "$r" | awk -v ex="$ex" -v p="$preset" -v a="$accel" -v er="$eref" -v e0="$e0" '{
                drop = e0 - er
                gap = (drop > 0) ? ($3 - er) / drop : 0
                printf "%s,%s,%s,%s,%s,%s,%.3g,%s,%s\n", ex, p, a, $1, $2, $3, gap, $4, $5 }' >> "$CSV"
        done
    done
done

echo
echo "examples: iterations / seconds / energy gap to the converged reference"
awk -F, 'NR > 1 {
    printf "%-22s %-6s accel %-3s %7s it %8s s  gap %-9s %s\n", $1, $2, $3, $4, $5, $7, $8 }' "$CSV"
echo "(CSV: $CSV)"
