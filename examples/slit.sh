#!/bin/sh
# slit.sh - a single central slit in a 20 x 20 cloth sheet, held at the
# bottom and pulled up by 6: the slit opens into an eye. Cloth stretches at
# most 5% (max_edge_error ~0.06), so the sheet resists the pull (the handle
# stops ~4.9 short, handle_distance_rel ~0.82) and the eye is a thin one:
# about 0.34 wide at the middle of the slit's 8 units.
# Usage: sh examples/slit.sh [OUTDIR]   (kiri on PATH, or KIRI=...)
set -e
here=$(dirname "$0")
K=${KIRI:-kiri}
out=${1:-${TMPDIR:-/tmp}/kiri-slit}
mkdir -p "$out"
"$K" gen quad 20 20 -o "$out/sheet.obj"
"$K" cut "$out/sheet.obj" "$here/../patterns/central-slit.svg" -o "$out/cut.obj"
"$K" solve "$out/cut.obj" -o "$out/open.obj" --material cloth --fix bottom --handle top --pull 0 6 0
echo "wrote $out/open.obj (view: f3d -e $out/open.obj)"
