# The issue's version-1 example, with two meshes so that its glue names both.
version: 1
meshes:
  - name: a
    generate: [quad, 40, 40]
    subdivide: 0
    place: {translate: [0, 0, 0], rotate: [0, 0, 90], scale: 1}
    patterns:
      - file: ../scenes/cut.svg
        mode: cut
        fit: [0, 0, 40, 40]
        colors: {"#ff0000": fold, blue: cut}
  - name: b
    obj: sheet.obj
    place: {translate: [40, 0, 0]}
glue:
  - [{mesh: a, side: right}, {mesh: b, side: left}]
material: paper
constraints:
  - {name: stretch, type: edge-strain, weight: 10, range: [1, 1], on: all}
  - {name: base, type: fixed, weight: 1000, on: {side: left}}
  - {name: pull, type: handle, weight: 100, on: {side: right}, move: [8, 0, 0]}
forces: {gravity: 0}
solve: {mode: static, preset: normal, accel: on}
steps:
  - {repeat: 5, move: {pull: [1.6, 0, 0]}}
  - {set: {stretch: {weight: 20, range: [0.9, 1.0]}}}
export: {obj: out/open.obj, layout: out/layout.svg}
