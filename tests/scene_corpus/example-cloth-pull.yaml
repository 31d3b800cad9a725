# cloth-pull.yaml - paper-pull.yaml's sheet and pull (held along the top,
# the bottom-right corner pulled 3 right and 3 down) on cloth, whose
# triangles may stretch 5% each way: the corner gives, and the faces
# stretch further than paper's under the same pull.
# Run: kiri solve examples/cloth-pull.yaml
mesh: {name: sheet, generate: [quad, 20, 20]}
material: cloth
constraints:
  - {name: top, type: fixed, on: {side: top}}
  - {name: corner, type: handle, weight: 100, on: {near: [20, 0], radius: 1.1}, move: [3, -3, 0]}
export: {obj: cloth-pull.obj}
