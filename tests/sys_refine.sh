#!/bin/sh
# sys_refine.sh - what needs the command line of issue 17's "same physics at
# any resolution": kiri gen --size, and the rotating-squares design cut and
# solved at three resolutions over one 40 x 40 sheet (test_refine.c holds
# the scenes that need no cutting: the paper strip, the hanging cloth, units).
. "$(dirname "$0")/syslib.sh"

# ---- kiri gen --size ----------------------------------------------------------
try "gen --size: the resolution and the size apart"
run gen quad 100 50 --size 40 20 -o f.obj -v
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key vertices out.txt)" 5151
assert_eq "$(key faces out.txt)" 5000
run info f.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key rest_bbox out.txt)" "0 0 40 20"
assert_eq "$(key bbox out.txt)" "0 0 0 40 20 0"
try "gen --size: without it, the natural size in edge units"
run gen hex 3 -o h.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run info h.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key rest_bbox out.txt)" "-3 -2.59807621135 3 2.59807621135"
run gen hex 3 --size 12 3 -o hs.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run info hs.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key rest_bbox out.txt)" "-6 -1.5 6 1.5"
try "gen --size: bad sizes are usage errors, and --help says so"
run gen quad 4 4 --size 0 1 -o z.obj
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "--size needs two sizes > 0"
assert_absent z.obj
run gen quad 4 4 --size 3 -o z.obj
assert_eq "$rc" 2
assert_absent z.obj
run gen --help
assert_eq "$rc" 0
assert_has "$(cat out.txt)" "--size SX SY"

# ---- rotating squares at 20 x 20, 40 x 40 and 80 x 80 over 40 x 40 ------------
# open_squares N MATERIAL TAG: the rotating-squares design on an N x N sheet
# of 40 x 40, held at the left and pulled 8 to the right; the report goes to
# TAGsolveN.txt and the growth across and along the pull to TAGgrowN.txt.
open_squares() {
    run gen quad $1 $1 --size 40 40 -o $3s$1.obj
    assert_eq "$rc" 0 "$(cat err.txt)"
    run cut $3s$1.obj "$pat/rotating-squares.svg" -o $3c$1.obj
    assert_eq "$rc" 0 "$(cat err.txt)"
    run solve $3c$1.obj -o $3o$1.obj --material $2 --fix left --handle right --pull 8 0 0
    assert_eq "$rc" 0 "$(cat err.txt)"
    cp out.txt $3solve$1.txt
    assert_eq "$(key stop $3solve$1.txt)" converged
    run info $3o$1.obj
    assert_eq "$rc" 0 "$(cat err.txt)"
    key bbox out.txt | awk 'NF == 6 { print $4 - $1 - 40, $5 - $2 - 40 }' > $3grow$1.txt
}

# Paper held at the left and pulled 8 to the right. Its one-cell hinges
# (at 40 x 40) cannot turn without stretching, so paper resists: the
# handle falls short, the edges stay within 2% of rest (before issue 17 the
# example's edges ended 15% off), and the sheet still opens a little in
# both directions (auxetic).
for n in 20 40 80; do
    try "rotating squares $n x $n over 40 x 40: paper resists, the sheet opens a little"
    open_squares $n paper ""
    assert_awk 'e <= 0.02' -v e="$(key max_edge_error solve$n.txt)"
    assert_awk 'd > 0.5' -v d="$(key handle_distance_rel solve$n.txt)"
    assert_awk 'gx > 0.2 && gx < 8' -v gx="$(awk '{ print $1 }' grow$n.txt)"
    assert_awk 'gy > 0.1 && gy < gx' -v gy="$(awk '{ print $2 }' grow$n.txt)" \
        -v gx="$(awk '{ print $1 }' grow$n.txt)"
done
# Growth across the pull at the two finer resolutions: 0.25 and 0.40 of a
# unit (0.52 at 160 x 160). The hinges' give converges slowly as the mesh
# resolves the slit tips, so this is a guard against a factor, not yet the
# issue's 10%.
try "rotating squares: the growth across the pull at 40 and 80 within a factor 2"
assert_awk 'b / a > 1 / 2 && b / a < 2' -v a="$(awk '{ print $2 }' grow40.txt)" \
    -v b="$(awk '{ print $2 }' grow80.txt)"

# ---- rotating squares in cloth at 40 x 40, 80 x 80 and 120 x 120 ---------------
# Cloth may stretch its 5%, so its hinges give and the squares turn: the
# sheet grows across the pull and, auxetic, along it too. The growth is a
# property of the design, not of the mesh: at the two finer resolutions it
# agrees within 10% (measured: 4.67 and 4.77 across, 2.22 and 2.31 along;
# 4.42 and 1.94 at 40 x 40). (These resolutions put every slit end on a
# grid vertex: the pattern's hinges are 2.5 of its 100 units.)
for n in 40 80 120; do
    try "rotating squares in cloth, $n x $n over 40 x 40: the sheet opens both ways"
    open_squares $n cloth c
    # cloth's limit is 5%; at the slit tips, where the stress concentrates,
    # finer meshes see up to 1.7% more (0.051, 0.061, 0.067 measured)
    assert_awk 'e <= 0.08' -v e="$(key max_edge_error csolve$n.txt)"
    assert_awk 'gx > 3 && gx < 8' -v gx="$(awk '{ print $1 }' cgrow$n.txt)"
    assert_awk 'gy > 1 && gy < gx' -v gy="$(awk '{ print $2 }' cgrow$n.txt)" \
        -v gx="$(awk '{ print $1 }' cgrow$n.txt)"
done
try "rotating squares in cloth: the growth across and along the pull at 80 and 120 within 10%"
assert_awk 'b / a > 0.9 && b / a < 1 / 0.9' -v a="$(awk '{ print $1 }' cgrow80.txt)" \
    -v b="$(awk '{ print $1 }' cgrow120.txt)"
assert_awk 'b / a > 0.9 && b / a < 1 / 0.9' -v a="$(awk '{ print $2 }' cgrow80.txt)" \
    -v b="$(awk '{ print $2 }' cgrow120.txt)"

sys_finish
