#!/bin/sh
# bench.sh - `make bench` (about 3 minutes on 2 cores; 5 with N=1000): issue 4's comparison sheet, each case plain and
# accelerated, set beside ShapeOp 0.1's figures on this machine; CSV under
# build/bench/; then the speed-versus-accuracy tables.
#   KIRI_BENCH_BIG=1     also N=1000 (1M points; minutes, about 2.5 GB with bending)
#   KIRI_BENCH_ITERS=K   iterations per case (default 1000; N=1000: KIRI_BENCH_BIG_ITERS, 100)
#   KIRI_BENCH_THREADS=T threads (default: all cores)
#   KIRI_BENCH_QUICK=1   N=100 only, no accuracy tables (a smoke run)
#   KIRI_BENCH_INIT_RUNS=K fresh processes for the initialisation table (default 9)
#   KIRI_BENCH_REF_RUNS=K fresh processes of the Eigen reference at N=316 (default 3)
# The second argument is the same-run reference (bench/eigen_ref.cpp,
# built by `make bench` when Eigen is installed): ShapeOp 0.1's scheme with
# the same Eigen calls, measured in this run beside kiri.
set -u
KIRI=${1:-build/kiri}
REF=${2:-}
[ -n "$REF" ] && [ ! -x "$REF" ] && REF=""
# The reference once with glibc's allocator as ShapeOp gets it, once with its
# heap on huge pages and padded (what kiri_huge_alloc gives kiri's large
# arrays): a first touch of a fresh 4 KB page is costly on a virtual machine
# (docs/performance.md), and it is most of Eigen's initialisation at N=100.
REF_TUNED="glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864"
REF_RUNS=${KIRI_BENCH_REF_RUNS:-3}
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
rm -f "$OUT"/case_*.csv "$OUT"/ref_n*.txt "$ALL"
fail=0

echo "kiri solver benchmark: issue 4's sheet, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
# One initialisation per process is at the mercy of this shared machine
# (a run at a slow moment is 35% slower in every stage, and now and then
# one stalls for 10 ms): the same initialisation in several fresh
# processes, its spread and its median against ShapeOp's figure (first:
# the whole run takes minutes, and the machine's pace drifts).
INIT_RUNS=${KIRI_BENCH_INIT_RUNS:-9}
# min, median and max of a file of numbers, one a line
spread() {
    sort -n "$1" | awk '{ t[NR] = $1 }
        END { if (NR == 0) { print "- - -"; exit }
              printf "%.4f %.4f %.4f\n", t[1], NR % 2 ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2, t[NR] }'
}
# one fresh process of the reference (N, bending, glibc tunables or ""):
# its init_s, or nothing
ref_init() {
    GLIBC_TUNABLES=$3 "$REF" "$1" "$2" 0 "$THREADS" 2>/dev/null | awk -F': ' '$1 == "init_s" { print $2 }'
}
echo "== initialisation in $INIT_RUNS fresh processes (plain; analyse + factorize) =="
if [ -n "$REF" ]; then
    echo "kiri, then in the same rounds the Eigen restatement of ShapeOp (stock allocator / huge-page heap;"
    echo "$INIT_RUNS processes each at N=100, $REF_RUNS at N=316); ratios at the medians"
    echo "| case | min s | median s | max s | ShapeOp s (issue) | ratio | Eigen ref s, stock / huge-page | ratio now, stock / huge-page |"
    echo "|---|---|---|---|---|---|---|---|"
else
    echo "(no same-run reference: install g++ and libeigen3-dev, then make bench)"
    echo "| case | min s | median s | max s | ShapeOp s (issue) | ratio |"
    echo "|---|---|---|---|---|---|"
fi
for n in $sizes; do
    [ "$n" -ge 1000 ] && continue
    for b in 0 1; do
        bend=""
        [ "$b" = 1 ] && bend="--bending"
        : >"$OUT/init_runs.txt"
        : >"$OUT/ref_stock.txt"
        : >"$OUT/ref_tuned.txt"
        refk=$INIT_RUNS
        [ "$n" -gt 100 ] && refk=$REF_RUNS
        k=0
        while [ $k -lt "$INIT_RUNS" ]; do
            if "$KIRI" bench --n "$n" $bend --accel off --threads "$THREADS" --iters 1 --csv "$OUT/init_run.csv" >/dev/null; then
                awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
                         { printf "%.4f\n", $col["analyse_s"] + $col["factorize_s"] }' "$OUT/init_run.csv" >>"$OUT/init_runs.txt"
            else
                fail=1
            fi
            if [ -n "$REF" ] && [ $k -lt "$refk" ]; then
                ref_init "$n" "$b" "" >>"$OUT/ref_stock.txt"
                ref_init "$n" "$b" "$REF_TUNED" >>"$OUT/ref_tuned.txt"
            fi
            k=$((k + 1))
        done
        echo "$(spread "$OUT/init_runs.txt") $(spread "$OUT/ref_stock.txt") $(spread "$OUT/ref_tuned.txt")" |
            awk -v n="$n" -v b="$b" -v same_run="$REF" "$SHAPEOP_REF"'
            {
                if ($1 == "-") exit;
                split(ref[n "," b], r, " ");
                init = r[1]; med = $2;
                line = sprintf("| N=%d %s | %.4f | %.4f | %.4f | %s | %.1fx |", n, b ? "edges+bending" : "edges",
                               $1, med, $3, init, init / med);
                if (same_run != "")
                    line = line ($5 == "-" ? " - | - |" : sprintf(" %.4f / %.4f | %.1fx / %.1fx |", $5, $8, $5 / med, $8 / med));
                print line;
            }'
    done
done
rm -f "$OUT/ref_stock.txt" "$OUT/ref_tuned.txt"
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
            # the reference right after kiri's plain case, so the two are
            # minutes closer than a table at the end would make them
            if [ -n "$REF" ] && [ "$a" = off ] && { [ "$n" -lt 1000 ] || [ "$b" = 0 ]; }; then
                rit=100
                [ "$n" -ge 1000 ] && rit=10 # N=1000 with bending: 210 s to factorize, left out
                "$REF" "$n" "$b" "$rit" "$THREADS" >"$OUT/ref_n${n}_b${b}.txt" 2>&1 ||
                    { echo "bench: reference N=$n bending=$b failed" >&2; fail=1; rm -f "$OUT/ref_n${n}_b${b}.txt"; }
            fi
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

if [ -n "$REF" ]; then
    echo
    echo "== per iteration, the Eigen restatement of ShapeOp, run right after kiri's plain case (100 iterations, N=1000: 10, edges only) =="
    echo "| case | kiri ms/iter | Eigen ref ms/iter | ref local / global ms | ratio | ref init s | ref peak MB | energies vs kiri's, largest relative difference |"
    echo "|---|---|---|---|---|---|---|---|"
    for n in $sizes; do
        for b in 0 1; do
            [ -f "$OUT/ref_n${n}_b${b}.txt" ] || continue
            awk -F, -v n="$n" -v b="$b" '
                FNR == NR { split($0, kv, ": "); ref[kv[1]] = kv[2]; next }
                FNR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
                $col["n"] == n && $col["bending"] == b && $col["accel"] == 0 {
                    d = 0; m = "";
                    split("1 10 100", ks, " ");
                    for (k = 1; k <= 3; k++) {
                        e = $col["energy_" ks[k]]; r = ref["energy_" ks[k]];
                        if (e == "" || r == "") continue;
                        rel = (e - r) / r; if (rel < 0) rel = -rel;
                        if (rel > d) d = rel;
                        m = m (m == "" ? "" : ", ") ks[k];
                    }
                    ms = $col["ms_per_iter"];
                    printf "| N=%d %s | %.2f | %.2f | %.2f / %.2f | %.1fx | %.3f | %.0f | %s |\n", n,
                        b ? "edges+bending" : "edges", ms, ref["ms_per_iter"], ref["local_ms"], ref["global_ms"],
                        (ms > 0 ? ref["ms_per_iter"] / ms : 0), ref["init_s"], ref["peak_rss_mb"],
                        m == "" ? "-" : sprintf("%.1e (after %s)", d, m);
                }' "$OUT/ref_n${n}_b${b}.txt" "$ALL"
        done
    done
fi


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
