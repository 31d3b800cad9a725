# shrinking-sheet.yaml - a 20 x 20 sheet with a central slit (8 long),
# held along its four sides, whose area bound is lowered step by step: the
# triangles want 99%, 98%, 97%, then 96% of their rest area. The border
# cannot follow, so the sheet pulls itself apart at the slit, which widens
# into an eye with every step.
# Run: kiri solve examples/shrinking-sheet.yaml   (--steps K: the first K steps)
mesh:
  name: sheet
  generate: [quad, 20, 20]
  patterns:
    - file: ../patterns/central-slit.svg
constraints:
  - {name: strain, type: triangle-strain, weight: 100, range: [0.7, 1.0], on: all}
  - {name: area, type: area, weight: 10000, range: [1, 1], on: all}
  - {name: bend, type: bending, weight: 0.01, range: [1, 1], on: all}
  - name: border
    type: fixed
    on: {any: [{side: left}, {side: right}, {side: bottom}, {side: top}]}
steps:
  - {set: {area: {range: [0.99, 0.99]}}}
  - {set: {area: {range: [0.98, 0.98]}}}
  - {set: {area: {range: [0.97, 0.97]}}}
  - {set: {area: {range: [0.96, 0.96]}}}
export: {obj: shrinking-sheet.obj}
