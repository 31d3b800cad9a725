# net-garland.yaml - the net garland: a 40 x 20 paper strip cut with
# nineteen columns of staggered slits (patterns/net-garland.svg). Its three
# left vertex columns are held and its three right ones pushed along the
# strip, 4 at first, then 4 more twice, each push solved from the last
# shape (a paper strip pulled 12 at once stays flat and stretches instead).
# Gravity lets the strips leave the plane: they twist open into a net
# about 51 long and 5 deep, the strip growing across its slits, its edges
# within 1% of their rest length.
# Run: kiri solve examples/net-garland.yaml
mesh:
  name: strip
  generate: [quad, 40, 20]
  patterns:
    - file: ../patterns/net-garland.svg
material: paper
forces: {gravity: 1}
constraints:
  - {name: left, type: fixed, on: {inside: [-0.1, -0.1, 2.1, 20.1]}}
  - {name: right, type: handle, weight: 100, on: {inside: [37.9, -0.1, 40.1, 20.1]}, move: [4, 0, 0]}
steps:
  - {repeat: 2, move: {right: [4, 0, 0]}}
export: {obj: net-garland.obj}
