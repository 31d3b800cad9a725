#!/bin/sh
# net-garland.sh - the net garland: a 40 x 20 paper strip cut with rows of
# staggered slits (patterns/net-garland.svg), held at the left and pulled 15
# units to the right. Its strips twist out of the plane as real paper does;
# the small --perturb ripple lets the solver leave the flat symmetric state.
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
