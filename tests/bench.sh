#!/bin/sh
# bench.sh - `make bench` (about 2 minutes on 2 cores): issue 4's comparison sheet, each case plain and
# accelerated, set beside ShapeOp 0.1's figures on this machine; CSV under
# build/bench/; then the speed-versus-accuracy tables.
#   KIRI_BENCH_BIG=1     also N=1000 (1M points; minutes, about 2.5 GB with bending)
#   KIRI_BENCH_ITERS=K   iterations per case (default 1000; N=1000: KIRI_BENCH_BIG_ITERS, 100)
#   KIRI_BENCH_THREADS=T threads (default: all cores)
#   KIRI_BENCH_QUICK=1   N=100 only, no accuracy tables (a smoke run)
#   KIRI_BENCH_INIT_RUNS=K fresh processes for the initialisation table (default 9)
set -u
KIRI=${1:-build/kiri}
OUT=build/bench
mkdir -p "$OUT"
ITERS=${KIRI_BENCH_ITERS:-1000}
BIG_ITERS=${KIRI_BENCH_BIG_ITERS:-100}
THREADS=${KIRI_BENCH_THREADS:-0}
sizes="100 316"
[ -n "${KIRI_BENCH_QUICK:-}" ] && sizes="100"
[ -n "${KIRI_BENCH_BIG:-}" ] && sizes="$sizes 1000"
ALL="$OUT/bench.csv"
# ShapeOp 0.1's figures on this machine (issue 4), as an awk rule:
# ref[n "," bending] = "init_s ms_omp peak_mb" (ms: the lower end of its range)
SHAPEOP_REF='BEGIN {
    ref["100,0"] = "0.018 1.6 27";  ref["100,1"] = "0.066 4.5 58";
    ref["316,0"] = "0.41 27 269";   ref["316,1"] = "3.2 130 753";
    ref["1000,0"] = "15 605 1960";  ref["1000,1"] = "210 1900 5600";
}'
rm -f "$OUT"/case_*.csv "$ALL"
fail=0

echo "kiri solver benchmark: issue 4's sheet, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
# One initialisation per process is at the mercy of this shared machine
# (a run at a slow moment is 35% slower in every stage, and now and then
# one stalls for 10 ms): the same initialisation in several fresh
# processes, its spread and its median against ShapeOp's figure (first:
# the whole run takes minutes, and the machine's pace drifts).
INIT_RUNS=${KIRI_BENCH_INIT_RUNS:-9}
echo "== initialisation in $INIT_RUNS fresh processes (plain; analyse + factorize) =="
echo "| case | min s | median s | max s | ShapeOp s | ratio at the median |"
echo "|---|---|---|---|---|---|"
for n in $sizes; do
    [ "$n" -ge 1000 ] && continue
    for b in 0 1; do
        bend=""
        [ "$b" = 1 ] && bend="--bending"
        : >"$OUT/init_runs.txt"
        k=0
        while [ $k -lt "$INIT_RUNS" ]; do
            if "$KIRI" bench --n "$n" $bend --accel off --threads "$THREADS" --iters 1 --csv "$OUT/init_run.csv" >/dev/null; then
                awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
                         { printf "%.4f\n", $col["analyse_s"] + $col["factorize_s"] }' "$OUT/init_run.csv" >>"$OUT/init_runs.txt"
            else
                fail=1
            fi
            k=$((k + 1))
        done
        sort -n "$OUT/init_runs.txt" | awk -v n="$n" -v b="$b" "$SHAPEOP_REF"'
            { t[NR] = $1 }
            END {
                if (NR == 0) exit;
                split(ref[n "," b], r, " ");
                init = r[1];
                med = NR % 2 ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2;
                printf "| N=%d %s | %.4f | %.4f | %.4f | %s | %.1fx |\n", n, b ? "edges+bending" : "edges",
                       t[1], med, t[NR], init, init / med;
            }'
    done
done
rm -f "$OUT/init_runs.txt" "$OUT/init_run.csv"
echo
for n in $sizes; do
    it=$ITERS
    [ "$n" -ge 1000 ] && it=$BIG_ITERS
    for b in 0 1; do
        for a in off on; do
            f="$OUT/case_n${n}_b${b}_${a}.csv"
            bend=""
            [ "$b" = 1 ] && bend="--bending"
            if ! "$KIRI" bench --n "$n" $bend --accel "$a" --threads "$THREADS" --iters "$it" --csv "$f"; then
                echo "bench: case N=$n bending=$b accel=$a failed" >&2
                fail=1
                continue
            fi
            echo
            if [ -f "$ALL" ]; then tail -n +2 "$f" >>"$ALL"; else cat "$f" >"$ALL"; fi
        done
    done
done
[ -f "$ALL" ] || { echo "bench: no case ran" >&2; exit 1; }

echo "== against ShapeOp 0.1 (Eigen SimplicialLDLT, OpenMP 2 threads; issue 4's figures) =="
echo "| case | init s (ShapeOp) | ratio | init again | ms/iter (ShapeOp) | ratio | bound ms | local / global ms | peak MB (ShapeOp) | E after 1 / 10 / 100 / 1000 |"
echo "|---|---|---|---|---|---|---|---|---|---|"
awk -F, "$SHAPEOP_REF"'
NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
{
    key = $col["n"] "," $col["bending"];
    split(ref[key], r, " ");
    init = $col["analyse_s"] + $col["factorize_s"];
    ms = $col["ms_per_iter"];
    name = "N=" $col["n"] ($col["bending"] == 1 ? " edges+bending" : " edges") ($col["accel"] == 1 ? ", accel" : ", plain");
    e = "";
    split("energy_1 energy_10 energy_100 energy_1000", ek, " ");
    for (k = 1; k <= 4; k++) { v = $col[ek[k]]; e = e (k > 1 ? " / " : "") (v == "" ? "-" : sprintf("%.5g", v)); }
    again = $col["init_again_s"];
    printf "| %s | %.3f (%s) | %.1fx | %s | %.2f (%s) | %.1fx | %.2f | %.2f / %.2f | %.0f (%s) | %s |\n",
        name, init, r[1], (init > 0 ? r[1] / init : 0), (again == "" ? "-" : sprintf("%.3f", again)),
        ms, r[2], (ms > 0 ? r[2] / ms : 0),
        $col["bound_ms"], $col["local_ms"], $col["global_ms"], $col["peak_rss_mb"], r[3], e;
}' "$ALL"
echo
echo "CSV: $ALL (one row per case; per-case files $OUT/case_*.csv)"


if [ -z "${KIRI_BENCH_QUICK:-}" ]; then
    echo
    echo "== speed vs accuracy (energy gap to a converged reference) =="
    "$KIRI" bench --n 32 --bending --accuracy --threads "$THREADS" --seconds 30 | tee "$OUT/accuracy_n32.md" || fail=1
    echo
    "$KIRI" bench --n 100 --bending --accuracy --threads "$THREADS" --seconds 20 | tee "$OUT/accuracy_n100.md" || fail=1
    echo
    echo "== energy within equal wall-clock budgets =="
    "$KIRI" bench --n 100 --bending --budgets 0.01,0.03,0.1,0.3,1,3 --threads "$THREADS" | tee "$OUT/budgets_n100.md" || fail=1
    echo
    "$KIRI" bench --n 316 --budgets 0.1,0.3,1,3 --threads "$THREADS" | tee "$OUT/budgets_n316.md" || fail=1
fi
exit $fail
