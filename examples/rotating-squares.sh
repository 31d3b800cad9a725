#!/bin/sh
# rotating-squares.sh - the whole kiri pipeline on one classic design, and
# the mechanism it stands for.
#  1. A 40 x 40 paper sheet cut with patterns/rotating-squares.svg, held on
#     its left side and pulled 8 units to the right. Its hinges are one cell
#     wide, and paper does not stretch, so they lock: the sheet resists, the
#     handle stops about 7.7 short (handle_distance_rel ~0.96) and the slits
#     barely open. That is what stiff paper with wide hinges does.
#  2. The same design with point hinges (kiri gen hinged-quad 20 20 --size
#     40 40: 2 x 2 squares joined only at their corners), pinned at one
#     hinge on the left and pulled 8 at one hinge on the right. The squares
#     turn against each other and the sheet widens by about 9 in both
#     directions (auxetic), its edges within 0.1% of their rest length.
#     A mechanism has no unique resting shape to converge to, so this solve
#     runs its 1000 iterations (stop: max_iters) in under a second.
# Usage: sh examples/rotating-squares.sh [OUTDIR]   (kiri on PATH, or KIRI=...)
set -e
here=$(dirname "$0")
K=${KIRI:-kiri}
out=${1:-${TMPDIR:-/tmp}/kiri-rotating-squares}
mkdir -p "$out"

# the growth of a mesh's bbox over its rest_bbox, in x and in y
growth() {
    "$K" info "$1" | awk '$1 == "bbox:" { w = $5 - $2; h = $6 - $3 }
        $1 == "rest_bbox:" { rw = $4 - $2; rh = $5 - $3 }
        END { printf "%.2f %.2f\n", w - rw, h - rh }'
}
# one key of a saved report
key() { awk -v k="$1:" '$1 == k { print $2 }' "$2"; }

"$K" gen quad 40 40 -o "$out/sheet.obj"
echo "== cut"
"$K" cut "$out/sheet.obj" "$here/../patterns/rotating-squares.svg" -o "$out/cut.obj"
echo "== solve"
"$K" solve "$out/cut.obj" -o "$out/open.obj" --material paper --fix left --handle right \
    --pull 8 0 0 > "$out/solve.txt"
cat "$out/solve.txt"
echo "== the opened sheet"
"$K" info "$out/open.obj" | grep -E '^(bbox|rest_bbox|components|valid):'

echo "== the mechanism: point hinges (kiri gen hinged-quad)"
"$K" gen hinged-quad 20 20 --size 40 40 -o "$out/hinged.obj"
"$K" solve "$out/hinged.obj" -o "$out/hinged-open.obj" --material paper \
    --fix-disc 0 20 0.1 --handle-disc 40 20 0.1 --pull 8 0 0 > "$out/hinged-solve.txt"
grep -E '^(fixed|handles|iterations|stop|max_edge_error|handle_distance_rel|seconds):' \
    "$out/hinged-solve.txt"

echo "== what to look at (pull 8 to the right on a 40 x 40 sheet)"
set -- $(growth "$out/open.obj")
echo "cut sheet:    grows $1 across, $2 up; handle_distance_rel $(key handle_distance_rel "$out/solve.txt"), max_edge_error $(key max_edge_error "$out/solve.txt") (one-cell hinges lock)"
set -- $(growth "$out/hinged-open.obj")
echo "point hinges: grows $1 across, $2 up; handle_distance_rel $(key handle_distance_rel "$out/hinged-solve.txt"), max_edge_error $(key max_edge_error "$out/hinged-solve.txt") (the squares turn)"
echo "wrote $out/sheet.obj, $out/cut.obj and $out/open.obj (view: f3d -e $out/open.obj)"
echo "wrote $out/hinged.obj and $out/hinged-open.obj (view: f3d -e $out/hinged-open.obj)"
