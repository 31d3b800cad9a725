# square-garland.yaml - the square garland: a 20 x 20 paper sheet cut with
# eight nested right-angle cuts whose corners alternate
# (patterns/square-garland.svg), held along its border, its centre pulled 8
# out of the plane: the square rings twist apart and the centre rises.
# Run: kiri solve examples/square-garland.yaml
mesh:
  name: sheet
  generate: [quad, 40, 40]
  size: [20, 20]
  patterns:
    - file: ../patterns/square-garland.svg
material: paper
constraints:
  - name: border
    type: fixed
    on: {any: [{side: left}, {side: right}, {side: bottom}, {side: top}]}
  - {name: centre, type: handle, weight: 20, on: {near: [10, 10], radius: 1.5}, move: [0, 0, 8]}
export: {obj: square-garland.obj}
