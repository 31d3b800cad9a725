# pinwheel.yaml - the pinwheel pastry (joulutorttu): a 20 x 20 sheet cut
# from each corner towards the centre (patterns/pinwheel.svg), its centre
# held; one tip of each corner, every other one going round, is brought
# over to the centre, 2 above it. Bending stiffer than paper's keeps each
# folded flap a rounded loop, which gives the pastry its volume.
# Run: kiri solve examples/pinwheel.yaml
mesh:
  name: pastry
  generate: [quad, 20, 20]
  patterns:
    - file: ../../patterns/pinwheel.svg
material: paper
constraints:
  - {name: bend, type: bending, weight: 0.1, range: [1, 1], on: all}
  - {name: centre, type: fixed, on: {near: [10, 10], radius: 2.1}}
  # the tip of each flap next to a corner, one per corner, turning anticlockwise
  - {name: tip-sw, type: handle, weight: 30, on: {inside: [0.5, -0.1, 1.5, 0.1]}, move: [9, 10, 2]}
  - {name: tip-se, type: handle, weight: 30, on: {inside: [19.9, 0.5, 20.1, 1.5]}, move: [-10, 9, 2]}
  - {name: tip-ne, type: handle, weight: 30, on: {inside: [18.5, 19.9, 19.5, 20.1]}, move: [-9, -10, 2]}
  - {name: tip-nw, type: handle, weight: 30, on: {inside: [-0.1, 18.5, 0.1, 19.5]}, move: [10, -9, 2]}
export: {obj: pinwheel.obj}
