# tube-unfold.yaml - a paper tube (kiri gen tube 24 12: 24 segments around,
# 12 along, slit along its seam) whose rest shape is the flat strip it was
# rolled from. Its bending wants rest curvature zero, so, held along one lip
# of the slit, the tube unrolls until it lies flat.
# Run: kiri solve examples/tube-unfold.yaml
mesh: {name: tube, generate: [tube, 24, 12]}
material: paper
constraints:
  - {name: bend, type: bending, weight: 10, range: [0, 0], on: all}
  - {name: lip, type: fixed, on: {side: left}}
export: {obj: tube-unfold.obj}
