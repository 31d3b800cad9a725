# shear-rect.yaml - shear.yaml (a 20 x 20 cloth grid held at the bottom, its
# top pulled 6 sideways) with a rectangle constraint on every quad: the
# squares keep their right angles (within 5 degrees), so the sheet resists
# the shear instead of taking it.
# Run: kiri solve examples/shear-rect.yaml
mesh: {name: grid, generate: [quad, 20, 20]}
material: cloth
constraints:
  - {name: rectangle, type: rectangle, weight: 10000, on: all}
  - {name: base, type: fixed, on: {side: bottom}}
  - {name: pull, type: handle, weight: 100, on: {side: top}, move: [6, 0, 0]}
export: {obj: shear-rect.obj}
