#!/bin/sh
# live.sh - the live workflow's latencies (issue 15; part of `make bench`,
# never of `make test`). Two paper sheets at draft quality, `quad 100 100`
# (10k vertices) and `quad 316 316` (100k), size 20 x 20, one slit across the
# middle, the top side fixed, the bottom side a handle pulled 2 down:
#  1. a pattern save to the new OBJ in place, through `kiri watch`: the watch
#     runs in the background with its stdout on a FIFO; each save writes the
#     pattern with the other slit length (60 or 40 of 100, by turns) to a
#     temporary and renames it over; the time runs from just before the mv to
#     the moment the watch's next line arrives (printed after the OBJ is
#     renamed in place; the OBJ's inode is checked to have changed). At 10k
#     with the default debounce (50 ms) and with --debounce 0; the stage
#     milliseconds the `solved` lines print give the breakdown. Beside it, in
#     the same run, one-shot `kiri solve SCENE.yaml` (a fresh process, export
#     included).
#  2. a weight change to the re-solved frame at 10k, library-side:
#     `kiri bench --live` (pipe_set_weight, then pipe_solve, warm), with all
#     cores and with one thread; the stages it prints show which ran.
# Prints a table and writes build/bench/live.csv:
#   case,vertices,runs,median_ms,min_ms,max_ms,target_ms,breakdown
#   KIRI_LIVE_RUNS=K      saves and weight changes per case (default 20)
#   KIRI_LIVE_SIZES="N.." quad sizes (default "100 316")
#   KIRI_LIVE_ONESHOT=K   one-shot solves per size (default 3)
#   KIRI_LIVE_THREADS=T   --threads for every kiri run (default: all cores)
# A shared machine's figures: compare within one run, never across days.
set -u
KIRI=${1:-build/kiri}
case $KIRI in /*) ;; *) KIRI=$(pwd)/$KIRI ;; esac
OUT=$(pwd)/build/bench
DIR=$OUT/live
CSV=$OUT/live.csv
RUNS=${KIRI_LIVE_RUNS:-20}
SIZES=${KIRI_LIVE_SIZES:-"100 316"}
ONESHOT=${KIRI_LIVE_ONESHOT:-3}
THREADS=${KIRI_LIVE_THREADS:-0}
mkdir -p "$DIR"
[ -x "$KIRI" ] || { echo "live.sh: no kiri at $KIRI" >&2; exit 1; }
echo "case,vertices,runs,median_ms,min_ms,max_ms,target_ms,breakdown" >"$CSV"
fail=0
start=$(date +%s)

echo
echo "== live: pattern save to the new OBJ (kiri watch), weight change to the re-solved frame =="
echo "$(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); $RUNS changes per case"

# min median max of a file of numbers, one a line
spread() {
    sort -n "$1" | awk '{ t[NR] = $1 }
        END { if (NR == 0) { print "- - -"; exit }
              printf "%.1f %.1f %.1f\n", t[1], NR % 2 ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2, t[NR] }'
}

# The pattern: one slit along y = 50 of 100 from x = 30 to x = 30 + LEN.
pattern() { # LEN FILE
    cat >"$2" <<EOF
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100" width="100mm" height="100mm">
  <path id="slit" d="M30 50 h$1" fill="none" stroke="#ff0000" stroke-width="0.5"/>
</svg>
EOF
}

scene() { # N FILE
    cat >"$2" <<EOF
# written by bench/live.sh: quad $1 $1, paper, a slit, top fixed, bottom pulled
mesh:
  name: sheet
  generate: [quad, $1, $1]
  size: [20, 20]
  patterns:
    - file: slit_$1.svg
material: paper
constraints:
  - {name: top, type: fixed, on: {side: top}}
  - {name: pull, type: handle, weight: 100, on: {side: bottom}, move: [0, -2, 0]}
solve: {preset: draft}
export: {obj: live_$1.obj}
EOF
}

# One CSV row and the line kept for the table.
row() { # case vertices file-of-ms target breakdown
    set -- "$1" "$2" "$(spread "$3")" "$4" "$5" "$(wc -l <"$3" | tr -d ' ')"
    echo "$3" | awk -v c="$1" -v v="$2" -v t="$4" -v b="$5" -v n="$6" '{
        printf "%s,%s,%s,%s,%s,%s,%s,%s\n", c, v, n, $2, $1, $3, t, b }' >>"$CSV"
}

# Median per stage of the `solved` lines in FILE (one line per save, each
# "NS solved ... stages a=MS,b=MS ... ms TOTAL ..."), and the rest of the
# end-to-end time: what no stage holds (the debounce, reading the events,
# the end-of-solve measures). The solve stage holds analyse and factorize
# (pd_solve runs them), so the work is the other stages plus solve.
breakdown() { # FILE
    awk '
    function med(a, n,    i, j, x) {
        for (i = 2; i <= n; i++) { x = a[i]; for (j = i - 1; j >= 1 && a[j] > x; j--) a[j + 1] = a[j]; a[j + 1] = x }
        return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    {
        n++; e2e[n] = $1 / 1e6; work = 0
        for (i = 2; i < NF; i++) if ($i == "stages") break
        k = split($(i + 1), st, ",")
        for (j = 1; j <= k; j++) {
            split(st[j], kv, "=")
            if (!(kv[1] in seen)) { seen[kv[1]] = 1; order[++ns] = kv[1] }
            ms[kv[1], n] = kv[2] + 0
            if (kv[1] != "analyse" && kv[1] != "factorize") work += kv[2]
        }
        rest[n] = e2e[n] - work
    }
    END {
        if (!n) exit
        out = ""
        for (s = 1; s <= ns; s++) {
            for (j = 1; j <= n; j++) a[j] = ms[order[s], j]
            out = out sprintf("%s%s=%.1f", out == "" ? "" : " ", order[s], med(a, n))
        }
        for (j = 1; j <= n; j++) a[j] = rest[j]
        printf "%s rest=%.1f\n", out, med(a, n)
    }' "$1"
}

# kiri watch SCENE, RUNS saves alternating the slit; $DIR/NAME.lines gets
# "NS line" per save, $DIR/NAME.ms the milliseconds.
watch_case() { # NAME N THREADS [watch options...]
    name=$1 n=$2 wthreads=$3
    shift 3
    obj=$DIR/live_$n.obj
    pattern 60 "$DIR/slit_$n.svg"
    fifo=$DIR/$name.fifo
    rm -f "$fifo" "$DIR/$name.lines" "$DIR/$name.ms"
    mkfifo "$fifo" || return 1
    (cd "$DIR" && exec "$KIRI" watch "scene_$n.yaml" --threads "$wthreads" "$@" >"$fifo" 2>"$DIR/$name.err") &
    wpid=$!
    exec 3<"$fifo"
    ok=1
    if ! read -r line <&3 || [ "${line%% *}" != solved ]; then
        echo "live.sh: $name: kiri watch did not solve: ${line:-nothing} $(head -c 300 "$DIR/$name.err")" >&2
        ok=0
    fi
    k=0
    while [ $ok = 1 ] && [ $k -lt "$RUNS" ]; do
        len=40
        [ $((k % 2)) = 1 ] && len=60
        pattern $len "$DIR/.slit_$n.tmp"
        ino=$(stat -c %i "$obj")
        t0=$(date +%s%N)
        mv "$DIR/.slit_$n.tmp" "$DIR/slit_$n.svg"
        if ! read -r line <&3; then
            echo "live.sh: $name: kiri watch ended at save $k" >&2
            ok=0
            break
        fi
        t1=$(date +%s%N)
        case $line in
        solved*) ;;
        *) echo "live.sh: $name: save $k gave: $line" >&2; ok=0; break ;;
        esac
        [ "$(stat -c %i "$obj")" != "$ino" ] || { echo "live.sh: $name: save $k left the OBJ in place" >&2; ok=0; break; }
        echo "$((t1 - t0)) $line" >>"$DIR/$name.lines"
        k=$((k + 1))
    done
    kill -TERM $wpid 2>/dev/null
    wait $wpid
    exec 3<&-
    rm -f "$fifo"
    [ $ok = 1 ] || return 1
    awk '{ printf "%.3f\n", $1 / 1e6 }' "$DIR/$name.lines" >"$DIR/$name.ms"
}

# The wall milliseconds of one-shot solves of SCENE, one a line.
oneshot() { # N FILE
    : >"$2"
    k=0
    while [ $k -lt "$ONESHOT" ]; do
        t0=$(date +%s%N)
        (cd "$DIR" && "$KIRI" solve "scene_$1.yaml" --threads "$THREADS" >"$DIR/oneshot_$1.txt" 2>"$DIR/oneshot.err") ||
            { echo "live.sh: kiri solve scene_$1.yaml failed: $(head -c 300 "$DIR/oneshot.err")" >&2; return 1; }
        t1=$(date +%s%N)
        echo "$t0 $t1" | awk '{ printf "%.3f\n", ($2 - $1) / 1e6 }' >>"$2"
        k=$((k + 1))
    done
}

for n in $SIZES; do
    target=
    [ "$n" = 100 ] && target=50
    [ "$n" = 316 ] && target=500
    pattern 60 "$DIR/slit_$n.svg"
    scene "$n" "$DIR/scene_$n.yaml"
    if oneshot "$n" "$DIR/oneshot_$n.ms"; then
        v=$(awk '$1 == "vertices:" { print $2 }' "$DIR/oneshot_$n.txt")
        row "oneshot_solve_q$n" "$v" "$DIR/oneshot_$n.ms" "" "kiri solve: a fresh process; export included"
    else
        fail=1
    fi
    if watch_case "save_q$n" "$n" "$THREADS"; then
        v=$(awk '{ for (i = 1; i < NF; i++) if ($i == "vertices") { print $(i + 1); exit } }' "$DIR/save_q$n.lines")
        row "save_q$n" "$v" "$DIR/save_q$n.ms" "$target" "$(breakdown "$DIR/save_q$n.lines") (debounce 50)"
    else
        fail=1
    fi
    # the same without the debounce, where it is a share worth seeing, and
    # on one thread (a loaded machine's second core comes and goes)
    if [ "$n" -le 100 ]; then
        if watch_case "save_q${n}_nodebounce" "$n" "$THREADS" --debounce 0; then
            row "save_q${n}_debounce0" "$v" "$DIR/save_q${n}_nodebounce.ms" "$target" \
                "$(breakdown "$DIR/save_q${n}_nodebounce.lines") (debounce 0)"
        else
            fail=1
        fi
        if [ "$THREADS" != 1 ] && watch_case "save_q${n}_nodebounce_t1" "$n" 1 --debounce 0; then
            row "save_q${n}_debounce0_threads1" "$v" "$DIR/save_q${n}_nodebounce_t1.ms" "$target" \
                "$(breakdown "$DIR/save_q${n}_nodebounce_t1.lines") (debounce 0; 1 thread)"
        elif [ "$THREADS" != 1 ]; then
            fail=1
        fi
    fi
done

# 2. the weight change, library-side, at 10k (quad 100 100)
weight() { # CASE THREADS
    (cd "$DIR" && "$KIRI" bench --live scene_100.yaml --runs "$RUNS" --threads "$2") >"$DIR/$1.txt" 2>&1 ||
        { echo "live.sh: kiri bench --live failed: $(head -c 300 "$DIR/$1.txt")" >&2; return 1; }
    awk -F': ' -v c="$1" '
        { kv[$1] = $2 }
        END {
            gsub(",", "+", kv["weight_stages"])
            printf "%s,%s,%s,%.1f,%.1f,%.1f,20,stages %s (analyse in %s runs); %s; solve: %s; %s iterations; set %s %s\n",
                c, kv["vertices"], kv["weight_runs"], kv["weight_ms_median"], kv["weight_ms_min"],
                kv["weight_ms_max"], kv["weight_stages"], kv["weight_analyse_in_runs"],
                kv["weight_stage_ms_median"], kv["weight_solve_ms_median"], kv["weight_iterations_mean"],
                kv["weight_set"], kv["weight_values"] }' "$DIR/$1.txt" >>"$CSV"
}
case " $SIZES " in *" 100 "*)
    weight weight_q100 "$THREADS" || fail=1
    [ "$THREADS" = 1 ] || weight weight_q100_threads1 1 || fail=1
    ;;
esac

echo
echo "| case | vertices | runs | median ms | min | max | target ms | where the time goes (medians, ms) |"
echo "|---|---|---|---|---|---|---|---|"
awk -F, 'NR > 1 {
    printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7 == "" ? "-" : $7, $8 }' "$CSV"
echo "(CSV: $CSV; the watch lines under $DIR; $(($(date +%s) - start)) s)"
exit $fail
