#!/bin/sh
# sys_extremes.sh - `kiri solve` at the numerical extremes (issue 17): a
# sliver vertex, a cut 1e-9 off a grid line, a free piece under static
# gravity, and the same input writing the same bytes run after run.
. "$(dirname "$0")/syslib.sh"

# energy of a solve's out.txt, and whether it fell well below its start
energy() { key energy out.txt; }

try "gen: the 10 x 10 sheet"
run gen quad 10 10 -o clean.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(grep -c '^v ' clean.obj 2>/dev/null)" 121

# ---- a sliver: vertex (1, 1) moved to 1e-9 from (0, 1), in v and vt ---------
# It used to make one huge diagonal entry, the sheet count as unanchored, the
# regularisation swamp the anchors, and the solve stop "converged" at its
# start energy (14300 when the clean sheet reached 204, before the weights
# became relative to the rest measures).
awk '/^v /{n++; if (n == 13) { print "v", 1e-9, 1, 0; next } }
     /^vt /{m++; if (m == 13) { print "vt", 1e-9, 1; next } } { print }' clean.obj >sliver.obj
try "sliver: the clean sheet"
run solve clean.obj -o c.obj --material paper --fix bottom --handle top --pull 0 3 2
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key stop out.txt)" converged
e_clean=$(energy)
assert_awk 'e > 0 && e < 0.9 * s' -v e="$e_clean" -v s="$(key energy_start out.txt)"
try "sliver: the sheet with a 1e-9 sliver ends within 5% of the clean energy"
run solve sliver.obj -o s.obj --material paper --fix bottom --handle top --pull 0 3 2
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key stop out.txt)" converged
assert_eq "$(key regularised out.txt)" no
assert_awk 'e > 0.95 * c && e < 1.05 * c' -v e="$(energy)" -v c="$e_clean"

# ---- a sheet scaled to 1e-6 ---------------------------------------------------
# Every v and vt times 1e-6, the pull alike: the same shape to 1e-6 of the
# sheet's size, the same energy (weights are relative to the rest measures),
# and no false convergence from tolerances that were absolute.
awk '/^v /{ print "v", $2 * 1e-6, $3 * 1e-6, $4 * 1e-6; next }
     /^vt /{ print "vt", $2 * 1e-6, $3 * 1e-6; next } { print }' clean.obj >tiny.obj
try "tiny: the sheet at 1e-6 gives the unit sheet's shape and energy"
run solve tiny.obj -o t.obj --material paper --fix bottom --handle top --pull 0 3e-6 2e-6
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key stop out.txt)" converged
assert_awk 'e > 0.999999 * c && e < 1.000001 * c' -v e="$(energy)" -v c="$e_clean"
# the largest coordinate difference, rescaled, over the sheet's diagonal (14.1)
d=$(awk '/^v /{ if (FNR == NR) { n++; a[n] = $2 " " $3 " " $4 } else { m++; split(a[m], p, " ");
        for (k = 1; k <= 3; k++) { x = $(k + 1) / 1e-6 - p[k]; if (x < 0) x = -x; if (x > mx) mx = x } } }
        END { if (m == 0 || m != n) print "none"; else printf "%.3g\n", mx / 14.1 }' c.obj t.obj)
assert_awk 'd < 1e-6' -v d="$d"

# ---- kiri cut --snap 0 with a line 1e-9 off a grid line ----------------------
cat >near.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10" width="10" height="10">
<path d="M 2.5 4.999999999 L 7.5 4.999999999" stroke="red" fill="none"/>
</svg>
EOF
cat >exact.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10" width="10" height="10">
<path d="M 2.5 5 L 7.5 5" stroke="red" fill="none"/>
</svg>
EOF
try "near cut: the slit on the grid line"
run cut clean.obj exact.svg -o ex.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run solve ex.obj -o exs.obj --material paper --fix bottom --handle top --pull 0 3 2
assert_eq "$rc" 0 "$(cat err.txt)"
e_exact=$(energy)
assert_awk 'e > 0' -v e="$e_exact"
try "near cut: 1e-9 off the line with --snap 0, no false convergence"
run cut clean.obj near.svg --snap 0 -o near.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run solve near.obj -o ns.obj --material paper --fix bottom --handle top --pull 0 3 2
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key regularised out.txt)" no
# (the slivers the cut makes are dropped: the same sheet within 5%)
assert_awk 'e < 0.9 * s && e > 0.95 * x && e < 1.05 * x' -v e="$(energy)" \
    -v s="$(key energy_start out.txt)" -v x="$e_exact"

# ---- a free piece under static gravity ---------------------------------------
# A sheet cut in two across: --fix bottom holds one half, nothing the other,
# and gravity pulls it; a static solve has no minimum (it used to end at
# energy -2e22 with exit 0). Refused, naming the piece; nothing written.
cat >across.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10" width="10" height="10">
<path d="M -1 5 L 11 5" stroke="red" fill="none"/>
</svg>
EOF
try "free piece: the sheet cut in two"
run cut clean.obj across.svg -o halves.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key components out.txt)" 2
try "free piece: a static solve under gravity is refused, the piece named"
run solve halves.obj -o hs.obj --fix bottom --gravity 9.81
assert_eq "$rc" 1 "$(cat out.txt) $(cat err.txt)"
assert_has "$(cat err.txt)" "component 1 (point "
assert_has "$(cat err.txt)" "nothing holds it"
assert_absent hs.obj
try "free piece: held at both ends it solves"
run solve halves.obj -o hs.obj --fix bottom --fix top --gravity 9.81
assert_eq "$rc" 0 "$(cat err.txt)"
assert_num "$(energy)"

# ---- the same input, the same bytes -------------------------------------------
# The automatic thread choice once followed measured stage times, so three
# runs of one solve wrote three different files.
cat >slits.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100" width="100" height="100">
<path d="M 20.3 30.3 L 80.3 30.3" stroke="red" fill="none"/>
<path d="M 20.3 50.3 L 80.3 50.3" stroke="red" fill="none"/>
<path d="M 20.3 70.3 L 80.3 70.3" stroke="red" fill="none"/>
</svg>
EOF
try "same bytes: a 100 x 100 sheet with three slits"
run gen quad 100 100 -o big.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(grep -c '^v ' big.obj 2>/dev/null)" 10201
run cut big.obj slits.svg -o slits.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'e > 100' -v e="$(key edges_cut out.txt)"
try "same bytes: three runs write identical files"
for i in 1 2 3; do
    run solve slits.obj -o run$i.obj --fix bottom --handle top --pull 0 30 10 --iters 40
    assert_eq "$rc" 0 "$(cat err.txt)"
    assert_eq "$(key iterations out.txt)" 40
done
assert_eq "$(cksum <run2.obj)" "$(cksum <run1.obj)"
assert_eq "$(cksum <run3.obj)" "$(cksum <run1.obj)"
# An asked thread count gives the same bytes run after run too; one thread
# and two sum a point's residual in different shares, so they agree to
# rounding only (a difference that the 40 accelerated iterations grow).
try "same bytes: --threads 1 and 2, each twice"
for t in 1 2; do
    for i in 1 2; do
        run solve slits.obj -o t$t.$i.obj --fix bottom --handle top --pull 0 30 10 --iters 40 --threads $t
        assert_eq "$rc" 0 "$(cat err.txt)"
        assert_eq "$(key iterations out.txt)" 40
    done
    assert_eq "$(cksum <t$t.2.obj)" "$(cksum <t$t.1.obj)"
done
d=$(awk '/^v /{ if (FNR == NR) { n++; a[n] = $2 " " $3 " " $4 } else { m++; split(a[m], p, " ");
        for (k = 1; k <= 3; k++) { x = $(k + 1) - p[k]; if (x < 0) x = -x; if (x > mx) mx = x } } }
        END { if (m == 0 || m != n) print "none"; else printf "%.3g\n", mx }' t1.1.obj t2.1.obj)
assert_awk 'd < 1e-4' -v d="$d"

sys_finish
