# lantern.yaml - the lantern: two baskets (each basket.yaml's rounded 40 x
# 40 paper square cut with patterns/basket.svg) laid on each other, b
# flipped over, and glued along their left and right borders (the boundary
# within 3 of each side, so the rounded corners fix which way b lies).
# a's centre is held and b's pulled 10 down: the two sheets part between
# the seams and their gill rings open into a lantern.
# Run: kiri solve examples/lantern.yaml
meshes:
  - name: a
    generate: [trisquare, 5]
    size: [40, 40]
    subdivide: 3
    patterns: [{file: ../patterns/basket.svg}]
  - name: b
    generate: [trisquare, 5]
    size: [40, 40]
    subdivide: 3
    place: {rotate: [180, 0, 0], translate: [0, 40, 0]}
    patterns: [{file: ../patterns/basket.svg}]
glue:
  - - {mesh: a, not: {any: [interior, {not: {inside: [-1, -1, 3, 41]}}]}}
    - {mesh: b, not: {any: [interior, {not: {inside: [-1, -1, 3, 41]}}]}}
  - - {mesh: a, not: {any: [interior, {not: {inside: [37, -1, 41, 41]}}]}}
    - {mesh: b, not: {any: [interior, {not: {inside: [37, -1, 41, 41]}}]}}
material: paper
solve: {max_iters: 400}   # the lantern stands after a few hundred iterations
constraints:
  - {name: a-centre, type: fixed, on: {mesh: a, near: [20, 20], radius: 2}}
  - {name: b-centre, type: handle, weight: 100, on: {mesh: b, near: [20, 20], radius: 2}, move: [0, 0, -10]}
export: {obj: lantern.obj}
