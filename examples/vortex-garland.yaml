# vortex-garland.yaml - a garland of three vortex pieces (each a 40 x 40
# paper sheet cut with the spiral of patterns/christmas-tree.svg): a and b
# joined base to base (a's right side glued to b's left side), b and c tip
# to tip (the first 1.5 of b's spiral cut glued to the first 1.5 of c's, c
# lying on b). a is held along its other three sides and its tip pulled 12
# up; the joined tips of b and c are pulled 12 down and c's border 24
# down: three cones, up, down, down again, in one piece.
# Run: kiri solve examples/vortex-garland.yaml
meshes:
  - name: a
    generate: [trisquare, 40]
    patterns: [{file: ../patterns/christmas-tree.svg}]
  - name: b
    generate: [trisquare, 40]
    place: {translate: [40, 0, 0]}
    patterns: [{file: ../patterns/christmas-tree.svg}]
  - name: c
    generate: [trisquare, 40]
    place: {translate: [40, 0, 0]}
    patterns: [{file: ../patterns/christmas-tree.svg}]
glue:
  # base to base
  - [{mesh: a, side: right}, {mesh: b, side: left}]
  # tip to tip: the boundary vertices within 1.5 of each spiral's start
  # (b's rest plane lies at [40, 80] x [0, 40] once glued to a)
  - - {mesh: b, not: {any: [interior, {not: {near: [60, 20], radius: 1.5}}]}}
    - {mesh: c, not: {any: [interior, {not: {near: [20, 20], radius: 1.5}}]}}
material: paper
solve: {max_iters: 300}   # the cones stand after a few hundred iterations; 1000 moves them by < 0.1
constraints:
  - name: a-border
    type: fixed
    on: {mesh: a, any: [{side: left}, {side: top}, {side: bottom}]}
  - {name: a-tip, type: handle, weight: 100, on: {mesh: a, near: [20, 20], radius: 1.5}, move: [0, 0, 12]}
  - {name: bc-tip, type: handle, weight: 100, on: {near: [60, 20], radius: 1.5}, move: [0, 0, -12]}
  - name: c-border
    type: handle
    weight: 100
    on: {mesh: c, any: [{side: left}, {side: right}, {side: top}, {side: bottom}]}
    move: [0, 0, -24]
export: {obj: vortex-garland.obj}
