# rubber-sheet.yaml - a 20 x 20 rubber sheet (triangle strain 0.5x to 2x
# plus area kept within 10%) with a lateral slit from its left side to
# beyond the middle. Three corners are held; the fourth, the bottom-left
# one below the slit, is pulled 6 down, across the slit, which opens into
# a wedge as the flap below it swings away.
# Run: kiri solve examples/rubber-sheet.yaml
mesh:
  name: sheet
  generate: [quad, 20, 20]
  patterns:
    - file: ../patterns/lateral-slit.svg
material: rubber
constraints:
  - name: corners
    type: fixed
    on: {any: [{near: [0, 20], radius: 1.1}, {near: [20, 20], radius: 1.1}, {near: [20, 0], radius: 1.1}]}
  - {name: pull, type: handle, weight: 100, on: {near: [0, 0], radius: 1.1}, move: [0, -6, 0]}
export: {obj: rubber-sheet.obj}
