# shear.yaml - a 20 x 20 quad grid of cloth held along its bottom, its top
# pulled 6 sideways: cloth has no shear limit beyond its 5% stretch, so the
# squares shear into parallelograms. shear-rect.yaml is the same pull with
# rectangle constraints on every quad: the corners stay right angles.
# Run: kiri solve examples/shear.yaml
mesh: {name: grid, generate: [quad, 20, 20]}
material: cloth
constraints:
  - {name: base, type: fixed, on: {side: bottom}}
  - {name: pull, type: handle, weight: 100, on: {side: top}, move: [6, 0, 0]}
export: {obj: shear.obj}
