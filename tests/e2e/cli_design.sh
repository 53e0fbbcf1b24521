#!/usr/bin/env bash
# crownlink-cli design end to end: bad inputs exit 2 and write nothing; a real design writes the four
# watertight STL files and report.json and exits 0 (in range) or 3 (out of range, reported).
CLI_TEST_FAIL_FAST=1  # later steps read the earlier steps' files
source "$(dirname "$0")/lib/cli_test.sh"
cli="${CROWNLINK_BUILD_DIR:-}/crownlink-cli"
cli_test_need "$cli"
src="${CROWNLINK_SOURCE_DIR:-}"
molar="$src/assets/teeth/molar-16.stl"

expect_bad() {  # expect exit 2, one stderr line, and no output folder
  local what=$1; shift
  "$cli" design "$@" > "$WORK/out.txt" 2> "$WORK/err.txt"
  local rc=$?
  [[ $rc -eq 2 ]] || fail "$what: exit $rc, expected 2 ($(cat "$WORK/err.txt"))"
  [[ $(wc -l < "$WORK/err.txt") -eq 1 ]] || fail "$what: stderr is not one line: $(cat "$WORK/err.txt")"
  [[ ! -e "$WORK/never" ]] || fail "$what: wrote $WORK/never"
  echo "ok: $what -> $(cat "$WORK/err.txt")"
}

echo '{"cement_gap": -0.05}' > "$WORK/neg.json"
echo '{"axial_range": [1.5, 1.0]}' > "$WORK/range.json"
echo '{"local_lattice": 200}' > "$WORK/lattice.json"
echo '{"transition_band": -1}' > "$WORK/band.json"
echo '[{"at": "E", "normal": 0.5}]' > "$WORK/edit.json"
echo '[{"at": "A", "normal": ' > "$WORK/broken.json"
expect_bad "missing file" /nonexistent.stl --auto --out "$WORK/never"
expect_bad "no landmarks option" "$molar" --out "$WORK/never"
expect_bad "no --out" "$molar" --auto
expect_bad "negative cement gap" "$molar" --auto --params "$WORK/neg.json" --out "$WORK/never"
expect_bad "range lo > hi" "$molar" --auto --params "$WORK/range.json" --out "$WORK/never"
expect_bad "lattice 200" "$molar" --auto --params "$WORK/lattice.json" --out "$WORK/never"
expect_bad "negative transition band" "$molar" --auto --params "$WORK/band.json" --out "$WORK/never"
expect_bad "unknown landmark in edits" "$molar" --auto --edits "$WORK/edit.json" --out "$WORK/never"
expect_bad "malformed edits JSON" "$molar" --auto --edits "$WORK/broken.json" --out "$WORK/never"
expect_bad "a missing landmarks file" "$molar" --landmarks "$WORK/absent.json" --out "$WORK/never"
expect_bad "both --auto and --landmarks" "$molar" --auto --landmarks "$WORK/absent.json" --out "$WORK/never"
expect_bad "no FILE" --auto --out "$WORK/never"
expect_bad "two FILEs" "$molar" "$molar" --auto --out "$WORK/never"
expect_bad "an unknown option" "$molar" --auto --out "$WORK/never" --bogus
expect_bad "--report without its value" "$molar" --auto --out "$WORK/never" --report
# The output places are checked before the design (which can take minutes), not when it is done.
expect_message() {  # the message of the last expect_bad must contain $1
  grep -qF -- "$1" "$WORK/err.txt" || fail "expected '$1' in: $(cat "$WORK/err.txt")"
}
touch "$WORK/a-file"
expect_bad "--out under a file" "$molar" --auto --out "$WORK/a-file/never"
expect_message "--out $WORK/a-file/never: $WORK/a-file is not a folder; choose another output folder"
expect_bad "--out a file" "$molar" --auto --out "$WORK/a-file"
expect_message "$WORK/a-file is not a folder"
expect_bad "--report under a file" "$molar" --auto --out "$WORK/never" --report "$WORK/a-file/r.json"
expect_message "--report $WORK/a-file/r.json: $WORK/a-file is not a folder; choose another report path"
expect_bad "--report a folder" "$molar" --auto --out "$WORK/never" --report "$WORK"
expect_message "--report $WORK is a folder; give a file name such as $WORK/report.json"
expect_bad "--session a folder" "$molar" --auto --out "$WORK/never" --session "$WORK"
expect_message "--session $WORK is a folder; give a file name such as $WORK/design.crownlink.json"
expect_bad "--session under a file" "$molar" --auto --out "$WORK/never" --session "$WORK/a-file/s.json"
expect_message "--session $WORK/a-file/s.json: $WORK/a-file is not a folder; choose another session path"
if [[ $(id -u) -eq 0 ]] && command -v runuser > /dev/null && id nobody > /dev/null 2>&1; then
  # A folder the user may not write in (root may write anywhere, so the check runs as nobody).
  mkdir -p "$WORK/as-nobody/locked"
  cp "$cli" "$molar" "$WORK/as-nobody/"
  chmod 755 "$WORK/as-nobody" && chmod 555 "$WORK/as-nobody/locked" && chmod 711 "$WORK"
  runuser -u nobody -- "$WORK/as-nobody/crownlink-cli" design "$WORK/as-nobody/molar-16.stl" --auto \
    --out "$WORK/as-nobody/locked/never" > "$WORK/out.txt" 2> "$WORK/err.txt"
  rc=$?
  chmod 700 "$WORK"
  [[ $rc -eq 2 ]] || fail "a locked --out folder: exit $rc, expected 2 ($(cat "$WORK/err.txt"))"
  expect_message "cannot write in $WORK/as-nobody/locked (Permission denied); choose another output folder"
  [[ ! -e "$WORK/as-nobody/locked/never" ]] || fail "a locked --out folder: something was written"
  echo "ok: a locked --out folder -> $(cat "$WORK/err.txt")"
else
  echo "note: not root (or no runuser/nobody): the locked-folder check is not run"
fi

# --landmarks: the bundled molar's seeds given as a landmarks file design exactly what --auto designs
# from them (they are its sidecar's), and --report puts the report where it says instead of in --out.
python3 -c 'import json, sys; json.dump(json.load(open(sys.argv[1]))["landmarks"], sys.stdout)' \
  "${molar%.stl}.json" > "$WORK/molar-landmarks.json"
"$cli" design "$molar" --auto --out "$WORK/auto" > /dev/null 2>&1
rc=$?
[[ $rc -eq 0 || $rc -eq 3 ]] || fail "design --auto (no edits) exit $rc"
"$cli" design "$molar" --landmarks "$WORK/molar-landmarks.json" --out "$WORK/picked" \
  --report "$WORK/reports/picked.json" > /dev/null 2> "$WORK/err.txt"
rc=$?
[[ $rc -eq 0 || $rc -eq 3 ]] || fail "design --landmarks exit $rc: $(cat "$WORK/err.txt")"
for f in crown abutment inner_crown crown_solid; do
  cmp -s "$WORK/auto/$f.stl" "$WORK/picked/$f.stl" || fail "$f.stl differs between --auto and --landmarks"
done
[[ ! -e "$WORK/picked/report.json" ]] || fail "--report R.json also wrote report.json into --out"
python3 - "$WORK/molar-landmarks.json" "$WORK/reports/picked.json" "$WORK/auto/report.json" <<'PY2' || fail "--landmarks' report is wrong"
import json, sys
seeds, picked, auto = (json.load(open(p)) for p in sys.argv[1:])
for k in "ABCD":
    assert picked["landmarks"][k]["seed"] == seeds[k], (k, picked["landmarks"][k], seeds[k])
    assert picked["landmarks"][k]["vertex"] == auto["landmarks"][k]["vertex"], k
assert picked["thickness"] == auto["thickness"]
print("ok: --landmarks designs what --auto designs; --report wrote", sys.argv[2])
PY2

"$cli" design "$molar" --auto --edits "$src/assets/edits/standard.json" --out "$WORK/design" > "$WORK/log.txt" 2>&1
rc=$?
cat "$WORK/log.txt"
[[ $rc -eq 0 || $rc -eq 3 ]] || fail "design exit $rc"
for f in crown abutment inner_crown crown_solid; do
  [[ -s "$WORK/design/$f.stl" ]] || fail "missing $f.stl"
done
[[ -s "$WORK/design/report.json" ]] || fail "missing report.json"
grep -q '"all_in_range"' "$WORK/design/report.json" || fail "report has no all_in_range"
if [[ $rc -eq 0 ]]; then grep -q '"all_in_range": true' "$WORK/design/report.json" || fail "exit 0 but not all in range"; fi
if [[ $rc -eq 3 ]]; then grep -q '"all_in_range": false' "$WORK/design/report.json" || fail "exit 3 but all in range"; fi
grep -q '"abutment": "closed, outward' "$WORK/design/report.json" || fail "abutment not watertight and outward"
grep -q '"crown_solid": "closed, outward' "$WORK/design/report.json" || fail "crown solid not watertight and outward"
"$cli" info "$WORK/design/crown_solid.stl" > /dev/null || fail "crown_solid.stl does not read back"
# The minimum half of the requirement: after the standard edits no judged vertex is thinner than its
# region's minimum (the erosion loop keeps the abutment out of every minimum ball); and the report's
# count of too-thick vertices no abutment could fix is consistent with its too-thick counts.
no_thin() {  # report.json, label
  python3 - "$1" "$2" <<'PY2'
import json, sys
t = json.load(open(sys.argv[1]))["thickness"]
for region in ("axial", "occlusal"):
    r = t[region]
    print(f"{sys.argv[2]} {region}: {r['below']} thin, {r['above']} thick, min {r['min']:.3f} mm")
    assert r["below"] == 0, region
    f = t["forced_too_thick"]
    assert 0 <= f[region] <= f[region + "_checked"] == r["above"], region
PY2
}
# No exported surface passes through itself (report.json's self_intersections), and the report agrees
# with `crownlink-cli info` on the written abutment.
no_crossings() {  # output dir, label
  python3 - "$1/report.json" "$2" <<'PY2' || return 1
import json, sys
s = json.load(open(sys.argv[1]))["self_intersections"]
for part in ("abutment", "inner_crown", "crown_solid"):
    print(f"{sys.argv[2]} {part}: {s[part]['crossing_face_pairs']} crossing face pairs, {s[part]['folded_edges']} folded edges")
    assert s[part]["crossing_face_pairs"] == 0 and s[part]["folded_edges"] == 0, part
PY2
  "$cli" info --json "$1/abutment.stl" | python3 -c '
import json, sys
s = json.load(sys.stdin)["self_intersections"]
assert s["crossing_face_pairs"] == 0 and s["folded_edges"] == 0, s'
}
# Floors, not targets: the shares in range each standard design reached when measured (2026-12-25:
# molar 98.15 / 99.45 %, incisor 95.41 / 58.41 %, scan 93.94 / 98.50 %, axial / occlusal) less about
# 0.3 points. A change to the loop that loses more is a regression to look into, or a floor to lower
# with its reason. (The mutation pass found rules of the loop whose loss only showed here.)
at_least() {  # report.json, label, axial %, occlusal %
  python3 - "$@" <<'PY2'
import json, sys
t = json.load(open(sys.argv[1]))["thickness"]
for region, floor in (("axial", float(sys.argv[3])), ("occlusal", float(sys.argv[4]))):
    share = 100 * t[region]["in_range_fraction"]
    assert share >= floor, f"{sys.argv[2]} {region}: {share:.2f} % in range, below its floor {floor} %"
    print(f"{sys.argv[2]} {region}: {share:.2f} % in range (floor {floor} %)")
PY2
}
no_thin "$WORK/design/report.json" molar || fail "thickness below the minimum after the standard edits"
no_crossings "$WORK/design" molar || fail "an exported surface passes through itself"
at_least "$WORK/design/report.json" molar 97.9 99.2 || fail "the molar's design lost quality"
# The abutment's undercuts along the frame's z (measurement only): consistent with the report's frame and
# with the summary line.
python3 - "$WORK/design/report.json" "$WORK/log.txt" <<'PY2' || fail "the undercuts section is wrong"
import json, sys
r = json.load(open(sys.argv[1]))
u, z = r["undercuts"], r["frame"]["z"]
assert all(abs(a - b) < 1e-12 for a, b in zip(u["axis"], z)), (u["axis"], z)
assert 0 < u["undercut_area"] < u["area"], u
d = u["vertices_deeper_than"]
assert d["0"] >= d["0.1"] >= d["0.25"] >= d["0.5"] >= 0 and d["0"] > 0, d
assert u["max_depth"] > 0 and len(u["deepest_point"]) == 3, u
b = u["least_undercut_axis"]
assert b["undercut_area"] <= u["undercut_area"] and 0 <= b["tilt_deg"] <= b["searched_within_deg"] == 20, b
line = [l for l in open(sys.argv[2]) if l.strip().startswith("undercuts:")]
assert len(line) == 1 and f"{u['undercut_area']:.1f} of {u['area']:.1f} mm2" in line[0], line
print(f"ok: undercuts {u['undercut_area']:.1f} of {u['area']:.1f} mm2, deepest {u['max_depth']:.2f} mm")
PY2
echo "ok: design exit $rc with four STL files and report.json"

# A transition band (beyond the paper, off by default) changes the report only: the same four files, its
# vertices in a row of their own, none of them thin.
echo '{"transition_band": 1.0}' > "$WORK/band1.json"
"$cli" design "$molar" --auto --edits "$src/assets/edits/standard.json" --params "$WORK/band1.json" \
  --out "$WORK/banded" > "$WORK/banded.txt" 2>&1
rc=$?
[[ $rc -eq 0 || $rc -eq 3 ]] || { cat "$WORK/banded.txt"; fail "banded design exit $rc"; }
for f in crown abutment inner_crown crown_solid; do
  cmp -s "$WORK/design/$f.stl" "$WORK/banded/$f.stl" || fail "the transition band changed $f.stl"
done
python3 - "$WORK/design/report.json" "$WORK/banded/report.json" <<'PY2' || fail "the banded report is wrong"
import json, sys
plain, banded = (json.load(open(f)) for f in sys.argv[1:3])
t, regions = banded["thickness"], banded["regions"]
assert banded["params"]["transition_band"] == 1.0 and "transition" not in plain["thickness"]
assert "transition" not in plain["regions"]
assert t["transition"]["count"] == regions["transition"] > 0, (t["transition"]["count"], regions)
assert t["transition"]["below"] == 0
assert t["axial"]["count"] + t["occlusal"]["count"] + t["transition"]["count"] == \
    plain["thickness"]["axial"]["count"] + plain["thickness"]["occlusal"]["count"]
print(f"ok: transition band 1.0 mm: {regions['transition']} vertices apart, axial "
      f"{100 * plain['thickness']['axial']['in_range_fraction']:.1f} -> {100 * t['axial']['in_range_fraction']:.1f} % in range, same files")
PY2

# A path of insertion (beyond the paper, off by default): on the bundled incisor with a 3 degree taper the
# abutment has no overhang a crown seated along the frame's z could catch on (a surveyor's depth under
# 0.1 mm: the balls' scallops), none of its minima is lost, it does not cross itself, and the crown is
# thicker than the paper's abutment makes it (docs/open-decisions.md section 3).
incisor="$src/assets/teeth/incisor-11.stl"
echo '{"path_of_insertion": true, "insertion_taper": 3}' > "$WORK/seated.json"
"$cli" design "$incisor" --auto --edits "$src/assets/edits/standard.json" --out "$WORK/free" > "$WORK/free.txt" 2>&1
rc=$?
[[ $rc -eq 0 || $rc -eq 3 ]] || { cat "$WORK/free.txt"; fail "incisor design exit $rc"; }
at_least "$WORK/free/report.json" incisor 95.1 58.0 || fail "the incisor's design lost quality"
"$cli" design "$incisor" --auto --edits "$src/assets/edits/standard.json" --params "$WORK/seated.json" \
  --out "$WORK/seated" > "$WORK/seated.txt" 2>&1
rc=$?
[[ $rc -eq 3 ]] || { cat "$WORK/seated.txt"; fail "seated incisor design exit $rc (expected 3: too thick below the contour)"; }
no_thin "$WORK/seated/report.json" "seated incisor" || fail "a seated design lost a minimum"
no_crossings "$WORK/seated" "seated incisor" || fail "a seated design's export passes through itself"
python3 - "$WORK/free/report.json" "$WORK/seated/report.json" <<'PY2' || fail "the seated report is wrong"
import json, sys
free, seated = (json.load(open(f)) for f in sys.argv[1:3])
assert seated["params"]["path_of_insertion"] is True and seated["params"]["insertion_taper"] == 3
assert free["params"]["path_of_insertion"] is False
uf, us = free["undercuts"], seated["undercuts"]
assert uf["max_depth"] > 0.5, uf["max_depth"]
assert us["max_depth"] < 0.1 and us["vertices_deeper_than"]["0.1"] == 0, (us["max_depth"], us["vertices_deeper_than"])
assert us["undercut_area"] < uf["undercut_area"] / 10, (us["undercut_area"], uf["undercut_area"])
assert seated["thickness"]["axial"]["max"] > free["thickness"]["axial"]["max"], "seated, the crown thickens"
print(f"ok: seated along z with 3 deg: deepest undercut {uf['max_depth']:.2f} -> {us['max_depth']:.3f} mm, "
      f"undercut {uf['undercut_area']:.1f} -> {us['undercut_area']:.1f} mm2, axial in range "
      f"{100 * free['thickness']['axial']['in_range_fraction']:.1f} -> {100 * seated['thickness']['axial']['in_range_fraction']:.1f} %")
PY2

# The same on a real crown (an intraoral scan), when ../shared is beside the source tree.
scan="$src/../shared/teeth/scan-molar-26.ply"
if [[ -f "$scan" ]]; then
  "$cli" design "$scan" --auto --edits "$src/assets/edits/standard.json" --out "$WORK/scan" > "$WORK/scan.txt" 2>&1
  rc=$?
  [[ $rc -eq 0 || $rc -eq 3 ]] || { cat "$WORK/scan.txt"; fail "design of the scan exit $rc"; }
  no_thin "$WORK/scan/report.json" scan || fail "thickness below the minimum on the scan after the standard edits"
  at_least "$WORK/scan/report.json" scan 93.6 98.2 || fail "the scan's design lost quality"
  # Not asserted on the scan: its jagged gum line crosses (docs/algorithms/lffd.md, "Self-intersections").
  no_crossings "$WORK/scan" scan || echo "known: the scan's exports cross themselves next to its jagged margin"
else
  echo "skipped the real crown: $scan is absent (../shared is not beside the source tree)"
fi

cli_test_end "ok: crownlink-cli design"
