#!/bin/sh
# net-garland.sh - the net garland: a 40 x 20 paper strip cut with rows of
# staggered slits (patterns/net-garland.svg), held at the left and pulled 15
# units to the right. Its strips twist out of the plane as real paper does,
# into a net: about 54 long and 4 deep, edges within 1% (max_edge_error
# ~0.01), the handle ~2 short of its target. --perturb 0.01 lifts the start
# by up to 1% of the sheet's size so the solver leaves the flat symmetric
# state (the default ripple, 1e-4 of it, leaves the strip flat and locked).
# Paper this stiff does not settle within the 1000 iterations (stop:
# max_iters, under a second); the shape is already the net.
# Usage: sh examples/net-garland.sh [OUTDIR]   (kiri on PATH, or KIRI=...)
set -e
here=$(dirname "$0")
K=${KIRI:-kiri}
out=${1:-${TMPDIR:-/tmp}/kiri-net-garland}
mkdir -p "$out"
"$K" gen quad 40 20 -o "$out/sheet.obj"
"$K" cut "$out/sheet.obj" "$here/../patterns/net-garland.svg" -o "$out/cut.obj"
"$K" solve "$out/cut.obj" -o "$out/open.obj" --material paper --fix left --handle right \
    --pull 15 0 0 --perturb 0.01
echo "wrote $out/open.obj (view: f3d -e --up +Z $out/open.obj)"
