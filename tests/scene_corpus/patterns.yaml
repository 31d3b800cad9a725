mesh:
  generate: [quad, 40, 40]
  patterns:
    - file: cut.svg
      mode: fold
      fit: [0, 0, 40, 40]
      colors: {"#f00": cut, blue: clamp, "rgb(0,255,0)": fix}
material: rubber
export: {obj: out.obj}
