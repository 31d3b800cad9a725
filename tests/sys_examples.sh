#!/bin/sh
# sys_examples.sh - every scene in examples/ runs, and its physics is what
# its comment and examples/README.md say: paper edges stay within 2% of
# rest, cloth stretches more than paper under the same pull, the tube
# unrolls flat, rectangle constraints keep quads square where the plain
# grid shears, the hinged sheets widen both ways, the garlands and the
# lantern are glued into one piece of the expected size, the shrinking
# sheet's slit widens step by step, the tree rises, the basket hangs and the
# net opens. Each scene runs on one thread (the figures do not depend on
# it; on a busy machine more threads are slower) and at draft quality where
# its shape is already there at draft.
. "$(dirname "$0")/syslib.sh"

# the scenes write their exports next to themselves: run copies of them
cp -R "$root/examples" "$root/patterns" . || exit 1

# scene NAME [OPTIONS...]: kiri solve examples/NAME.yaml into NAME.obj, the
# report in NAME.txt
scene() {
    _n=$1
    shift
    run solve "examples/$_n.yaml" -o "$_n.obj" --threads 1 "$@"
    assert_eq "$rc" 0 "$(cat err.txt)"
    cp out.txt "$_n.txt"
}
# bbox N FILE: the solved shape's extent along axis N (1 x, 2 y, 3 z)
bbox() { key bbox_size "$2" | awk -v i="$1" 'NF == 3 { print $i }'; }
# meshes_vertices FILE: the vertices of the scene's meshes before gluing
meshes_vertices() {
    awk '$1 ~ /^mesh[.]/ && $2 == "vertices" { s += $3; n++ } END { if (n) print s }' "$1"
}
# lips OBJ: the widest gap a cut opened: the largest distance between two
# vertices at the same rest point (the vt each face corner names)
lips() {
    awk '$1 == "v" { n++; x[n] = $2; y[n] = $3; z[n] = $4 }
        $1 == "vt" { t++; u[t] = $2; w[t] = $3 }
        $1 == "f" { for (i = 2; i <= NF; i++) { split($i, p, "/"); at[p[1]] = sprintf("%.9g %.9g", u[p[2]], w[p[2]]) } }
        END {
            m = -1
            for (v in at) {
                k = at[v]
                if (k in first) {
                    a = first[k]
                    d = sqrt((x[v] - x[a]) ^ 2 + (y[v] - y[a]) ^ 2 + (z[v] - z[a]) ^ 2)
                    if (d > m) m = d
                } else first[k] = v
            }
            if (m >= 0) print m
        }' "$1" 2>/dev/null
}
# zmean OBJ U0 V0 U1 V1: the mean height of the vertices resting in that box
zmean() {
    awk -v u0="$2" -v v0="$3" -v u1="$4" -v v1="$5" '$1 == "v" { n++; z[n] = $4 }
        $1 == "vt" { t++; u[t] = $2; w[t] = $3 }
        $1 == "f" { for (i = 2; i <= NF; i++) { split($i, p, "/"); r = p[2]
            if (u[r] >= u0 && u[r] <= u1 && w[r] >= v0 && w[r] <= v1) in_box[p[1]] = 1 } }
        END { for (v in in_box) { s += z[v]; k++ } if (k) print s / k }' "$1" 2>/dev/null
}

# ---- (1) paper and cloth under one pull --------------------------------------
try "paper-pull: paper held at the top and pulled at a corner does not stretch"
scene paper-pull
assert_awk 'e < 0.02' -v e="$(key max_edge_error paper-pull.txt)"
assert_awk 'd > 0.5' -v d="$(key handle_distance_rel paper-pull.txt)"
try "cloth-pull: cloth under the same pull stretches more than paper"
scene cloth-pull
assert_awk 'c > 2 * p' -v c="$(key max_area_error cloth-pull.txt)" -v p="$(key max_area_error paper-pull.txt)"
assert_awk 'c > 2 * p' -v c="$(key max_edge_error cloth-pull.txt)" -v p="$(key max_edge_error paper-pull.txt)"
assert_awk 'c < p' -v c="$(key handle_distance_rel cloth-pull.txt)" -v p="$(key handle_distance_rel paper-pull.txt)"

# ---- (2) the shrinking sheet: the slit widens with every step -----------------
try "shrinking-sheet: the slit opens wider after each of its four steps"
for k in 0 1 2 3 4; do
    scene shrinking-sheet --steps $k
    assert_eq "$(key steps_run shrinking-sheet.txt)" $k
    lips shrinking-sheet.obj > lips$k.txt
done
assert_awk 'g < 0.01' -v g="$(cat lips0.txt)"
for k in 1 2 3 4; do
    assert_awk 'b > a + 0.3' -v a="$(cat lips$((k - 1)).txt)" -v b="$(cat lips$k.txt)"
done

# ---- (3) rubber: three corners held, the fourth pulled across the slit ---------
try "rubber-sheet: the corner follows its pull, the area stays within 10%"
scene rubber-sheet --preset draft
assert_awk 'd < 0.2' -v d="$(key handle_distance_rel rubber-sheet.txt)"
assert_awk 'a <= 0.11' -v a="$(key max_area_error rubber-sheet.txt)"
assert_awk 'h > 24' -v h="$(bbox 2 rubber-sheet.txt)"

# ---- (4) the tube unrolls flat -----------------------------------------------
try "tube-unfold: the slit tube ends flat"
scene tube-unfold
# tube 24 12: radius 1 / (2 sin(pi / 24)), so 7.66 across
assert_awk 't < 0.05 * 1 / sin(3.14159265 / 24)' -v t="$(key thickness tube-unfold.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error tube-unfold.txt)"
assert_awk 'l > 23.5' -v l="$(bbox 2 tube-unfold.txt)"

# ---- (5) shear with and without rectangle constraints -------------------------
try "shear: the plain cloth grid shears"
scene shear
assert_awk 'a > 10' -v a="$(key max_right_angle_error shear.txt)"
try "shear-rect: rectangle constraints keep every corner within 5 degrees of square"
scene shear-rect
assert_awk 'r < 5 && r < a / 4' -v r="$(key max_right_angle_error shear-rect.txt)" \
    -v a="$(key max_right_angle_error shear.txt)"

# ---- (6) the square garland rises ---------------------------------------------
try "square-garland: the centre rises, paper within 2%"
scene square-garland
assert_awk 'e < 0.02' -v e="$(key max_edge_error square-garland.txt)"
assert_awk 'z > 1.5' -v z="$(bbox 3 square-garland.txt)"

# ---- (7) the christmas tree rises ---------------------------------------------
try "christmas-tree: the vortex rises into a tree, paper within 2%"
scene christmas-tree --preset draft
assert_awk 'z > 12' -v z="$(bbox 3 christmas-tree.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error christmas-tree.txt)"
assert_eq "$(key components christmas-tree.txt)" 1

# ---- (8) the net garland opens ------------------------------------------------
try "net-garland: the strip opens into a net across its slits, paper within 2%"
scene net-garland
assert_eq "$(key steps_run net-garland.txt)" 2
assert_awk 'x > 46' -v x="$(bbox 1 net-garland.txt)"
assert_awk 'z > 1' -v z="$(bbox 3 net-garland.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error net-garland.txt)"

# ---- (9) the pinwheel folds up -----------------------------------------------
try "pinwheel: the tips folded over the centre give it volume, paper within 2%"
scene pinwheel
assert_awk 'z > 2' -v z="$(bbox 3 pinwheel.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error pinwheel.txt)"

# ---- (10) the basket hangs ----------------------------------------------------
try "basket: the centre hangs below the held sides, paper within 2%"
scene basket --preset draft
assert_awk 'e < 0.02' -v e="$(key max_edge_error basket.txt)"
assert_awk 'c < s - 2' -v c="$(zmean basket.obj 18 18 22 22)" -v s="$(zmean basket.obj -1 -1 0.01 41)"

# ---- (11, 12) the hinged tessellations widen both ways ------------------------
try "hinged-quad: the squares stay square and the sheet grows in both directions"
scene hinged-quad
assert_awk 'x > 11 && y > 11' -v x="$(bbox 1 hinged-quad.txt)" -v y="$(bbox 2 hinged-quad.txt)"
assert_awk 'a < 5' -v a="$(key max_right_angle_error hinged-quad.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error hinged-quad.txt)"
try "hinged-hex: the hexagon widens across the pull as well as along it"
scene hinged-hex
# rest: 8 across, 4 sqrt(3) = 6.93 up
assert_awk 'x > 9 && y > 7.5' -v x="$(bbox 1 hinged-hex.txt)" -v y="$(bbox 2 hinged-hex.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error hinged-hex.txt)"

# ---- (13) garlands of several parts -------------------------------------------
try "vortex-garland: three vortex pieces glued base to base and tip to tip are one piece"
scene vortex-garland --preset draft
assert_eq "$(key components vortex-garland.txt)" 1
# glued: a side of 41 vertices base to base, and the 5 boundary vertices of
# each tip
assert_same "$(key vertices vortex-garland.txt)" "$(($(meshes_vertices vortex-garland.txt) - 41 - 5))"
assert_awk 'z > 30' -v z="$(bbox 3 vortex-garland.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error vortex-garland.txt)"
try "square-garland-chain: three square garlands glued side to side are one piece"
scene square-garland-chain --preset draft
assert_eq "$(key components square-garland-chain.txt)" 1
assert_same "$(key vertices square-garland-chain.txt)" "$(($(meshes_vertices square-garland-chain.txt) - 2 * 21))"
assert_awk 'z > 2' -v z="$(bbox 3 square-garland-chain.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error square-garland-chain.txt)"

# ---- (14) the lantern ---------------------------------------------------------
try "lantern: two baskets glued along both sides are one piece that opens"
scene lantern --preset draft
assert_eq "$(key components lantern.txt)" 1
# each seam: the boundary within 3 of a side, 45 vertices
assert_same "$(key vertices lantern.txt)" "$(($(meshes_vertices lantern.txt) - 2 * 45))"
assert_awk 'z > 5' -v z="$(bbox 3 lantern.txt)"
assert_awk 'e < 0.02' -v e="$(key max_edge_error lantern.txt)"

# ---- the layout SVG read back -------------------------------------------------
try "square-garland's layout SVG, cut into a fresh sheet, gives back the cut length"
sed 's|export: {obj: square-garland.obj}|export: {obj: square-garland.obj, layout: layout.svg}|' \
    examples/square-garland.yaml > examples/laid-out.yaml
scene laid-out --preset draft
assert_eq "$(key layout laid-out.txt)" examples/layout.svg
run gen quad 40 40 --size 20 20 -o fresh.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run cut fresh.obj examples/layout.svg -o recut.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'b > 0 && b > a * 0.995 && b < a * 1.005' \
    -v a="$(key mesh.sheet laid-out.txt | awk '$9 == "cut_length" { print $10 }')" \
    -v b="$(key cut_length out.txt)"

sys_finish
