# hinged-hex.yaml - the hinged hexagon (kiri gen hinged-hex 4: a hexagon of
# unit triangles joined only at their corners), paper, held at its left
# corner and pulled 2 to the right at its right corner: the triangles turn
# and the sheet widens across the pull as well as along it.
# Run: kiri solve examples/hinged-hex.yaml
mesh: {name: triangles, generate: [hinged-hex, 4]}
material: paper
constraints:
  - {name: left, type: fixed, on: {near: [-4, 0], radius: 0.01}}
  - {name: right, type: handle, weight: 100, on: {near: [4, 0], radius: 0.01}, move: [2, 0, 0]}
export: {obj: hinged-hex.obj}
