# hinged-quad.yaml - the hinged quad tessellation (kiri gen hinged-quad 10
# 10: 10 x 10 unit squares joined only at their corners) with edge strain
# (paper) and a rectangle constraint on every square. Its top-left corner
# is held and its bottom-right corner pulled 2 right and 2 down: the
# squares turn against each other and the sheet widens in both directions.
# Run: kiri solve examples/hinged-quad.yaml
mesh: {name: squares, generate: [hinged-quad, 10, 10]}
material: paper
constraints:
  - {name: rectangle, type: rectangle, weight: 10000, on: all}
  - {name: top-left, type: fixed, on: {near: [0, 10], radius: 0.01}}
  - {name: bottom-right, type: handle, weight: 100, on: {near: [10, 0], radius: 0.01}, move: [2, -2, 0]}
export: {obj: hinged-quad.obj}
