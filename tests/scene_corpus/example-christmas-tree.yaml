# christmas-tree.yaml - the vortex, or christmas tree: a square rounded by
# three levels of Loop subdivision (40 x 40), cut with one spiral from the
# centre outwards (patterns/christmas-tree.svg), held along its straight
# border, its centre pulled 16 up: the turns of the spiral draw out into a
# cone and the tree rises.
# Run: kiri solve examples/christmas-tree.yaml
mesh:
  name: sheet
  generate: [trisquare, 5]
  size: [40, 40]
  subdivide: 3
  patterns:
    - file: ../../patterns/christmas-tree.svg
material: paper
constraints:
  - name: border
    type: fixed
    on: {any: [{side: left}, {side: right}, {side: bottom}, {side: top}]}
  - {name: top, type: handle, weight: 100, on: {near: [20, 20], radius: 1.5}, move: [0, 0, 16]}
export: {obj: christmas-tree.obj}
