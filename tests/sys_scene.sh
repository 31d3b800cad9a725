#!/bin/sh
# sys_scene.sh - `kiri solve SCENE.yaml` end to end: the report a user reads
# (per mesh, per set, the stages of each step), --json, -o, --preset,
# --steps, the exports and the layout read back by kiri cut, and bad scenes
# and usage errors with their exit codes, leaving old exports byte for byte.
. "$(dirname "$0")/syslib.sh"

# A 20 x 20 paper sheet with the central slit, its bottom held, its top
# pulled up 1 and then twice more by 0.5.
cat >scene.yaml <<EOF
mesh:
  name: sheet
  generate: [quad, 20, 20]
  size: [20, 20]
  patterns: [{file: $pat/central-slit.svg}]
material: paper
constraints:
  - {name: base, type: fixed, on: {side: bottom}}
  - {name: pull, type: handle, on: {side: top}, move: [0, 1, 0]}
steps:
  - {repeat: 2, move: {pull: [0, 0.5, 0]}}
export: {obj: open.obj, layout: layout.svg}
EOF

# ---- the report ----------------------------------------------------------------
try "scene: the report says what was built and run"
run solve scene.yaml
assert_eq "$rc" 0 "$(cat err.txt)"
cp out.txt rep.txt
for k in scene material mesh.sheet vertices faces components set.base set.pull set.stretch \
         constraints fixed handles creases mode stages step.1 step.2 steps_run iterations stop \
         energy max_violation max_edge_error seconds obj layout layout_cut_length valid; do
    assert_has "$(cat rep.txt)" "$k: "
done
assert_eq "$(key scene rep.txt)" scene.yaml
assert_eq "$(key material rep.txt)" paper
# 21 x 21 vertices, the slit's 7 inner vertices doubled
assert_eq "$(key vertices rep.txt)" 448
assert_same "$(key mesh.sheet rep.txt | awk '$1 == "vertices" { print $2 }')" "$(key vertices rep.txt)"
assert_eq "$(key mesh.sheet rep.txt | awk '{ print $3, $4, $5, $6 }')" "faces 400 components 1"
assert_eq "$(key components rep.txt)" 1
assert_eq "$(key set.base rep.txt)" "fixed elements 21 weight 1e+06"
assert_eq "$(key set.pull rep.txt | awk '{ print $1, $2, $3 }')" "handle elements 21"
assert_has "$(key set.stretch rep.txt)" "(material)"
assert_eq "$(key fixed rep.txt)" 21
assert_eq "$(key handles rep.txt)" 21
assert_eq "$(key steps_run rep.txt)" 2
# the first solve built everything; a move only iterates
assert_eq "$(key stages rep.txt)" "mesh,patterns,cut,select,constraints,analyse,factorize,solve"
assert_eq "$(key step.1 rep.txt | awk '{ print $1, $2 }')" "stages solve"
assert_eq "$(key step.2 rep.txt | awk '{ print $1, $2 }')" "stages solve"
assert_awk 'i > 0' -v i="$(key iterations rep.txt)"
assert_num "$(key energy rep.txt)" "$(key max_violation rep.txt)"
assert_awk 'e >= 0 && e < 0.2' -v e="$(key max_edge_error rep.txt)"
assert_eq "$(key obj rep.txt)" open.obj
assert_eq "$(key layout rep.txt)" layout.svg
assert_eq "$(key valid rep.txt)" yes
assert_eq "$(grep -c '^v ' open.obj)" 448
assert_has "$(head -c 200 layout.svg)" "<svg"

# ---- --json ----------------------------------------------------------------------
try "scene: --json prints the report as one JSON object"
run solve scene.yaml --json
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(wc -l <out.txt | tr -d ' ')" 1
assert_eq "$(head -c 1 out.txt)" "{"
assert_eq "$(awk '{ print substr($0, length($0)) }' out.txt)" "}"
assert_has "$(cat out.txt)" '"vertices": 448'
assert_has "$(cat out.txt)" '"set.base": {"type": "fixed", "elements": 21'
assert_has "$(cat out.txt)" '"valid": "yes"'
if command -v python3 >/dev/null 2>&1; then
    assert_eq "$(python3 -c 'import json, sys; d = json.load(sys.stdin); print(d["vertices"], d["components"], d["step.1"]["stages"])' <out.txt)" \
        "448 1 solve"
fi

# ---- -o, --preset, --steps ----------------------------------------------------
try "scene: -o writes the OBJ there instead of export.obj"
rm -f open.obj layout.svg
run solve scene.yaml -o other.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key obj out.txt)" other.obj
assert_eq "$(grep -c '^v ' other.obj)" 448
assert_absent open.obj
assert_eq "$(key layout out.txt)" layout.svg
assert_has "$(head -c 200 layout.svg)" "<svg"

try "scene: --steps 1 runs only the first step run"
run solve scene.yaml --steps 1 -o s1.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key steps_run out.txt)" 1
assert_eq "$(key step.1 out.txt | awk '{ print $1, $2 }')" "stages solve"
assert_eq "$(grep -c '^step.2: ' out.txt)" 0
run solve scene.yaml --steps 0 -o s0.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key steps_run out.txt)" 0

# ---- glue ---------------------------------------------------------------------------
try "scene: two sheets glued side by side are one"
cat >glue.yaml <<'EOF'
meshes:
  - {name: a, generate: [quad, 4, 4], size: [4, 4]}
  - {name: b, generate: [quad, 4, 4], size: [4, 4], place: {translate: [4, 0, 0]}}
glue:
  - [{mesh: a, side: right}, {mesh: b, side: left}]
material: paper
constraints:
  - {name: base, type: fixed, on: {mesh: a, side: left}}
  - {name: pull, type: handle, on: {mesh: b, side: right}, move: [0, 0, 1]}
EOF
run solve glue.yaml
assert_eq "$rc" 0 "$(cat err.txt)"
assert_eq "$(key components out.txt)" 1
assert_eq "$(key vertices out.txt)" 45
assert_eq "$(key mesh.a out.txt | awk '{ print $1, $2 }')" "vertices 25"
assert_eq "$(key obj out.txt)" none
assert_awk 'e < 0.02' -v e="$(key max_edge_error out.txt)"

# (on the small glued pair: exact on the paper slit sheet converges too slowly for make test)
try "scene: --preset draft takes no more iterations than exact"
run solve glue.yaml --preset draft
assert_eq "$rc" 0 "$(cat err.txt)"
draft=$(key iterations out.txt)
run solve glue.yaml --preset exact
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'd > 0 && d <= e' -v d="$draft" -v e="$(key iterations out.txt)"

# ---- the layout read back -------------------------------------------------------------
try "scene: the layout SVG read back by kiri cut gives the same cut length"
run solve scene.yaml --steps 0
assert_eq "$rc" 0 "$(cat err.txt)"
cl=$(key mesh.sheet out.txt | awk '$9 == "cut_length" { print $10 }')
assert_awk 'c > 7.9 && c < 8.1' -v c="$cl"
# the layout is drawn in the pattern's units: its viewBox is 100 wide on a sheet 20 wide
assert_awk 'l > 0.995 * 5 * c && l < 1.005 * 5 * c' -v l="$(key layout_cut_length out.txt)" -v c="$cl"
assert_eq "$(grep -c 'data-kiri="cut"' layout.svg)" 1
run gen quad 20 20 -o fresh.obj
assert_eq "$rc" 0 "$(cat err.txt)"
run cut fresh.obj layout.svg -o back.obj
assert_eq "$rc" 0 "$(cat err.txt)"
assert_awk 'l > 0.995 * c && l < 1.005 * c' -v l="$(key cut_length out.txt)" -v c="$cl"
assert_eq "$(key vertices out.txt)" 448
assert_eq "$(key components out.txt)" 1

# ---- bad scenes leave the old exports --------------------------------------------------
# the same scene from a folder of its own, writing the same exports
mkdir -p bad
sed "s|export: .*|export: {obj: ../open.obj, layout: ../layout.svg}|" scene.yaml >bad/good.yaml
try "scene: a bad scene exits 1 at its line and column, old exports byte for byte"
run solve scene.yaml --steps 0
assert_eq "$rc" 0 "$(cat err.txt)"
cp open.obj open.keep
cp layout.svg layout.keep
# a misspelt key (the loader)
sed 's/^material: paper/materail: paper/' bad/good.yaml >bad/scene.yaml
run solve bad/scene.yaml
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "bad/scene.yaml:6:1: "
assert_has "$(cat err.txt)" "did you mean 'material'"
assert_eq "$(wc -c <out.txt | tr -d ' ')" 0
cmp -s open.obj open.keep || fail "open.obj changed"
cmp -s layout.svg layout.keep || fail "layout.svg changed"
# an empty selection (the pipeline): at its on:
sed 's/on: {side: bottom}/on: {near: [50, 50], radius: 1}/' bad/good.yaml >bad/scene.yaml
run solve bad/scene.yaml
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "bad/scene.yaml:8:36: constraints[0] 'base': "
cmp -s open.obj open.keep || fail "open.obj changed"
cmp -s layout.svg layout.keep || fail "layout.svg changed"
# runs of different lengths: at the glue
sed 's/{mesh: b, side: left}/{mesh: b, side: left, inside: [-1, -1, 1, 2.5]}/' glue.yaml |
    sed 's|^constraints:|export: {obj: ../open.obj}\nconstraints:|' >bad/scene.yaml
run solve bad/scene.yaml
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "bad/scene.yaml:5:5: glue[0]: the runs have 5 and 3 vertices"
cmp -s open.obj open.keep || fail "open.obj changed"
# a missing scene
run solve bad/none.yaml
assert_eq "$rc" 1
assert_has "$(cat err.txt)" "bad/none.yaml"

try "scene: a usage error exits 2"
run solve scene.yaml --bogus
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "usage: kiri solve SCENE.yaml"
run solve scene.yaml --preset fast
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "fast"
run solve scene.yaml other.yaml
assert_eq "$rc" 2
assert_has "$(cat err.txt)" "usage: kiri solve SCENE.yaml"
cmp -s open.obj open.keep || fail "open.obj changed"

sys_finish
