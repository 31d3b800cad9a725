# paper-pull.yaml - a 20 x 20 paper sheet held along its top and pulled 3
# right and 3 down at its bottom-right corner. Paper does not stretch: its
# edges stay within 2% of their rest length and the corner falls well short
# of its target (cloth-pull.yaml is the same pull on cloth, which gives).
# Run: kiri solve examples/paper-pull.yaml
mesh: {name: sheet, generate: [quad, 20, 20]}
material: paper
constraints:
  - {name: top, type: fixed, on: {side: top}}
  - {name: corner, type: handle, weight: 100, on: {near: [20, 0], radius: 1.1}, move: [3, -3, 0]}
export: {obj: paper-pull.obj}
