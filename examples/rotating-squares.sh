#!/bin/sh
# rotating-squares.sh - the whole kiri pipeline on one classic design: a
# 40 x 40 paper sheet, cut with patterns/rotating-squares.svg, held on its
# left side and pulled 8 units to the right. The squares turn against each
# other and the sheet grows sideways as well (auxetic).
# Usage: sh examples/rotating-squares.sh [OUTDIR]   (kiri on PATH, or KIRI=...)
set -e
here=$(dirname "$0")
K=${KIRI:-kiri}
out=${1:-${TMPDIR:-/tmp}/kiri-rotating-squares}
mkdir -p "$out"
"$K" gen quad 40 40 -o "$out/sheet.obj"
echo "== cut"
"$K" cut "$out/sheet.obj" "$here/../patterns/rotating-squares.svg" -o "$out/cut.obj"
echo "== solve"
"$K" solve "$out/cut.obj" -o "$out/open.obj" --material paper --fix left --handle right --pull 8 0 0
echo "== the opened sheet"
"$K" info "$out/open.obj" | grep -E '^(bbox|rest_bbox|components|valid):'
echo "wrote $out/sheet.obj, $out/cut.obj and $out/open.obj (view: f3d -e $out/open.obj)"
