#!/usr/bin/env bash
# End-to-end test of the tooth plausibility check through `crownlink-cli design` (the GUI's open runs the
# same DesignSession::load_tooth): the bundled molar written in metres and in inches, stretched to the
# size of an arch, with a hole besides its margin, a closed cube, each exit 2 with its exact one-line
# message on stderr and nothing written; the molar with every face flipped is turned outward by the reader
# and said so (`info`). Env: CROWNLINK_BUILD_DIR, CROWNLINK_SOURCE_DIR. Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"

CLI="${CROWNLINK_BUILD_DIR:-}/crownlink-cli"
cli_test_need "$CLI"
command -v python3 >/dev/null || { echo "skip: python3 missing"; exit 77; }
SRC="${CROWNLINK_SOURCE_DIR:-.}"
molar="$SRC/assets/teeth/molar-16.stl"
[[ -f "$molar" ]] || { echo "FAIL: $molar missing"; exit 1; }

# The variants of the molar, written by a small STL rewriter.
python3 - "$molar" "$WORK" <<'PY' || { echo "FAIL: could not write the test meshes"; exit 1; }
import struct, sys
src, work = sys.argv[1], sys.argv[2]
data = open(src, 'rb').read()
n = struct.unpack_from('<I', data, 80)[0]
tris = [struct.unpack_from('<12f', data, 84 + 50 * i)[3:] for i in range(n)]

def write(path, tris):
    with open(path, 'wb') as f:
        f.write(b'crownlink test'.ljust(80, b' '))
        f.write(struct.pack('<I', len(tris)))
        for t in tris:
            f.write(struct.pack('<12fH', 0, 0, 0, *t, 0))

def scaled(sx, sy, sz):
    return [tuple(c * (sx, sy, sz)[k % 3] for k, c in enumerate(t)) for t in tris]

write(work + '/metres.stl', scaled(0.001, 0.001, 0.001))
write(work + '/inches.stl', scaled(1 / 25.4, 1 / 25.4, 1 / 25.4))
write(work + '/arch.stl', scaled(6, 1, 1))
write(work + '/flipped.stl', [t[0:3] + t[6:9] + t[3:6] for t in tris])
# A hole: the face whose centroid is highest (on the occlusal surface, far from the margin) removed.
top = max(range(n), key=lambda i: tris[i][2] + tris[i][5] + tris[i][8])
write(work + '/hole.stl', [t for i, t in enumerate(tris) if i != top])
# A closed 10 mm cube.
v = [(x, y, z) for x in (0, 10) for y in (0, 10) for z in (0, 10)]
quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
cube = []
for a, b, c, d in quads:
    cube.append(v[a] + v[b] + v[c])
    cube.append(v[a] + v[c] + v[d])
write(work + '/cube.stl', cube)
PY

# expect_refused FILE MESSAGE: design exits 2, stderr is exactly "crownlink-cli design: MESSAGE", no output.
expect_refused() {
  local file="$1" message="$2" rc
  "$CLI" design "$file" --auto --out "$WORK/out" >"$WORK/stdout" 2>"$WORK/stderr"
  rc=$?
  [[ $rc -eq 2 ]] || fail "design $file exited $rc (expected 2)"
  local expected="crownlink-cli design: $message"
  [[ "$(cat "$WORK/stderr")" == "$expected" ]] || fail "design $file said:
  $(cat "$WORK/stderr")
expected:
  $expected"
  [[ ! -e "$WORK/out" ]] || fail "design $file wrote $WORK/out"
  [[ ! -s "$WORK/stdout" ]] || fail "design $file printed on stdout"
}

expect_refused "$WORK/metres.stl" "$WORK/metres.stl: the model is 0.0166 units across (bounding box 0.011 x 0.00997 x 0.00747), but one tooth in millimetres is 4 to 40 mm across: it looks like metres; scale it by 1000 (to 16.6 mm) and load it again"
expect_refused "$WORK/inches.stl" "$WORK/inches.stl: the model is 0.653 units across (bounding box 0.431 x 0.393 x 0.294), but one tooth in millimetres is 4 to 40 mm across: it looks like inches; scale it by 25.4 (to 16.6 mm) and load it again"
expect_refused "$WORK/arch.stl" "$WORK/arch.stl: the model is 66.9 units across (bounding box 65.7 x 9.97 x 7.47), but one tooth in millimetres is 4 to 40 mm across: it looks like a full arch or several teeth (1 boundary loop, 1 component); cut out the one crown to design and load it alone"
expect_refused "$WORK/cube.stl" "$WORK/cube.stl: the mesh is closed (no boundary loop), so it has no margin: CrownLink designs an open crown whose one boundary loop is the margin; cut the tooth at the margin line (remove its base) and load the open crown"
hole_message=$(grep -o 'the surface has 2 boundary loops: the margin (the longest, [0-9.]* mm) and 1 hole ([0-9.]* mm around)' <("$CLI" design "$WORK/hole.stl" --auto --out "$WORK/out" 2>&1))
[[ -n "$hole_message" ]] || fail "the hole in hole.stl was not reported"
expect_refused "$WORK/hole.stl" "$WORK/hole.stl: $hole_message; CrownLink needs one boundary loop, the margin: fill the holes in the scan software and load it again"

# The frame verb checks the size too (a frame needs no margin, so the closed cube passes there).
"$CLI" frame "$WORK/inches.stl" --auto >"$WORK/stdout" 2>"$WORK/stderr"
rc=$?
[[ $rc -eq 2 ]] || fail "frame inches.stl exited $rc (expected 2)"
[[ "$(cat "$WORK/stderr")" == "crownlink-cli frame: $WORK/inches.stl: the model is 0.653 units across (bounding box 0.431 x 0.393 x 0.294), but one tooth in millimetres is 4 to 40 mm across: it looks like inches; scale it by 25.4 (to 16.6 mm) and load it again" ]] ||
  fail "frame inches.stl said: $(cat "$WORK/stderr")"

# Flipped orientation: repaired on reading and said so; the plausibility check then passes.
"$CLI" info "$WORK/flipped.stl" >"$WORK/info" 2>&1 || fail "info flipped.stl failed: $(cat "$WORK/info")"
grep -qF -- "- $WORK/flipped.stl: the open mesh faced inward" "$WORK/info" ||
  fail "info flipped.stl does not say the faces were turned: $(grep -A3 warnings "$WORK/info")"

cli_test_end "PASS"
