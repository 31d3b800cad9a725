# basket.yaml - the basket: a square rounded by three levels of Loop
# subdivision (40 x 40), cut along four rings of gill slits
# (patterns/basket.svg), held along its left and right sides, its centre
# pulled 8 down: the rings draw out into the walls of a hanging basket, the
# centre below the sides.
# Run: kiri solve examples/basket.yaml
mesh:
  name: sheet
  generate: [trisquare, 5]
  size: [40, 40]
  subdivide: 3
  patterns:
    - file: ../../patterns/basket.svg
material: paper
constraints:
  - {name: sides, type: fixed, on: {any: [{side: left}, {side: right}]}}
  - {name: centre, type: handle, weight: 30, on: {near: [20, 20], radius: 2}, move: [0, 0, -8]}
export: {obj: basket.obj}
