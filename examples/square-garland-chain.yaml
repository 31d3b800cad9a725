# square-garland-chain.yaml - a garland of three parts: three square-garland
# pieces (each a 20 x 20 paper sheet cut with patterns/square-garland.svg)
# side by side, glued right side to left side into one 60 x 20 strip. The
# top and bottom borders and the two ends are held, the three centres
# pulled 6 up, down and up: the rings of each piece draw out in turn.
# Run: kiri solve examples/square-garland-chain.yaml
meshes:
  - name: a
    generate: [quad, 20, 20]
    patterns: [{file: ../patterns/square-garland.svg}]
  - name: b
    generate: [quad, 20, 20]
    place: {translate: [20, 0, 0]}
    patterns: [{file: ../patterns/square-garland.svg}]
  - name: c
    generate: [quad, 20, 20]
    place: {translate: [40, 0, 0]}
    patterns: [{file: ../patterns/square-garland.svg}]
glue:
  - [{mesh: a, side: right}, {mesh: b, side: left}]
  # b's rest lies at [20, 40] x [0, 20] once glued to a (and a's right
  # side, glued onto b, counts as b's too: inside picks b's right alone)
  - [{mesh: b, inside: [39.9, -0.1, 40.1, 20.1]}, {mesh: c, side: left}]
material: paper
constraints:
  - name: border
    type: fixed
    on: {any: [{side: top}, {side: bottom}, {mesh: a, side: left}, {mesh: c, side: right}]}
  - {name: up-a, type: handle, weight: 30, on: {near: [10, 10], radius: 1.5}, move: [0, 0, 6]}
  - {name: down-b, type: handle, weight: 30, on: {near: [30, 10], radius: 1.5}, move: [0, 0, -6]}
  - {name: up-c, type: handle, weight: 30, on: {near: [50, 10], radius: 1.5}, move: [0, 0, 6]}
export: {obj: square-garland-chain.obj}
