meshes:
  - {name: sheet, generate: [hex, 3], size: [10, 10], subdivide: 1}
  - {name: tube, generate: [tube, 8, 4], place: {rotate: [90, 0, 0], scale: 2}}
glue:
  - [{mesh: tube, side: left}, {mesh: tube, side: right}]
constraints:
  - {name: f, type: fixed, on: {any: [{near: [0, 0], radius: 1}, {inside: [0, 0, 1, 1]}]}}
  - {name: h, type: handle, on: {not: {polygon: [[0, 0], [1, 0], [1, 1]]}}, to: [0, 0, 1]}
  - {name: p, type: handle, on: {pattern: handle, id: corner, mesh: sheet}}
  - {type: bending, range: [0, 0], on: &sel {component: 0}}
  - {type: rectangle, on: *sel}
  - {type: triangle-strain, weight: 2, on: creases}
forces: {gravity: [0, 0, -9.81]}
solve: {mode: dynamic, preset: draft, accel: off, steps: 10, dt: 0.01, damping: 0.5, max_iters: 50, tolerance: 1e-4}
steps:
  - {repeat: 2, move: {h: [0, 0, 1], p: [1, 1, 0]}}
  - {set: {f: {weight: 10}, set3: {range: [0.5, 1]}}}
