#!/bin/sh
# slit.sh - a single central slit in a 20 x 20 cloth sheet, held at the
# bottom and pulled up by 6: the slit opens into an eye.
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
