#!/usr/bin/env bash
# End-to-end test of `crownlink-cli info`: good files exit 0 and print the facts (human and --json);
# bad files and bad usage exit 2 with exactly one line on stderr and nothing on stdout.
# Env: CROWNLINK_BUILD_DIR (holds crownlink-cli), CROWNLINK_SOURCE_DIR. Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"

CLI="${CROWNLINK_BUILD_DIR:-}/crownlink-cli"
cli_test_need "$CLI"
SRC="${CROWNLINK_SOURCE_DIR:-}"

# expect_ok FILE [ARGS...]: exit 0, something on stdout, nothing on stderr.
expect_ok() {
  local out="$WORK/out" err="$WORK/err" rc
  "$CLI" info "$@" >"$out" 2>"$err"
  rc=$?
  [[ $rc -eq 0 ]] || fail "info $* exited $rc (expected 0): $(head -c 300 "$err")"
  [[ -s "$out" ]] || fail "info $* printed nothing"
  [[ ! -s "$err" ]] || fail "info $* wrote to stderr: $(head -c 300 "$err")"
}

# expect_bad KEYWORD ARGS...: exit 2, exactly one line on stderr containing KEYWORD, nothing on stdout.
expect_bad() {
  local keyword="$1"
  shift
  local out="$WORK/out" err="$WORK/err" rc lines
  "$CLI" info "$@" >"$out" 2>"$err"
  rc=$?
  [[ $rc -eq 2 ]] || fail "info $* exited $rc (expected 2)"
  lines=$(wc -l <"$err")
  [[ $lines -eq 1 ]] || fail "info $*: stderr has $lines lines (expected 1): $(cat "$err")"
  grep -q -- "$keyword" "$err" || fail "info $*: stderr lacks '$keyword': $(cat "$err")"
  [[ ! -s "$out" ]] || fail "info $*: wrote to stdout on bad input"
}

# ---- good files written here: a closed tetrahedron in ASCII STL and OBJ, an open square in PLY ------------
cat >"$WORK/tetra.stl" <<'EOF'
solid tetra
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 10 0
  vertex 10 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 10 0 0
  vertex 0 0 10
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 10
  vertex 0 10 0
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 10 0 0
  vertex 0 10 0
  vertex 0 0 10
 endloop
endfacet
endsolid tetra
EOF
printf 'v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' >"$WORK/tetra.obj"
printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n10 0 0\n10 10 0\n0 10 0\n4 0 1 2 3\n' >"$WORK/square.ply"

expect_ok "$WORK/tetra.stl"
grep -q "stl-ascii" "$WORK/out" || fail "tetra.stl: format not reported as stl-ascii"
grep -q "watertight: yes" "$WORK/out" || fail "tetra.stl: not reported watertight: $(cat "$WORK/out")"
grep -q "volume:       166.67 mm^3" "$WORK/out" || fail "tetra.stl: volume 1000/6 not reported"
expect_ok "$WORK/tetra.obj"
grep -q "vertices:     4" "$WORK/out" || fail "tetra.obj: vertex count"
expect_ok "$WORK/square.ply"
grep -q "loop 1:     4 edges, 40.00 mm" "$WORK/out" || fail "square.ply: boundary loop not reported: $(cat "$WORK/out")"

expect_ok "$WORK/tetra.stl" --json
if command -v python3 >/dev/null; then
  python3 - "$WORK/out" "$WORK/tetra.stl" <<'EOF' || fail "--json output is not the documented JSON"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["file"] == sys.argv[2], j["file"]
assert j["format"] == "stl-ascii"
f = j["facts"]
assert f["vertices"] == 4 and f["faces"] == 4 and f["edges"] == 6, f
assert f["watertight"] is True and abs(f["volume_mm3"] - 1000 / 6) < 1e-9
assert isinstance(j["warnings"], list)
EOF
fi
# Two components: still exit 0, the warning is printed.
cat "$WORK/tetra.stl" >"$WORK/two.stl"
sed 's/vertex \([0-9]*\) /vertex 5\1 /' "$WORK/tetra.stl" >>"$WORK/two.stl"
expect_ok "$WORK/two.stl"
grep -q "2 separate components" "$WORK/out" || fail "two.stl: component warning not printed: $(cat "$WORK/out")"

# ---- bad files and bad usage --------------------------------------------------------------------------------
expect_bad "no such file" "$WORK/missing.stl"
mkdir "$WORK/folder.stl"
expect_bad "folder" "$WORK/folder.stl"
echo hello >"$WORK/mesh.txt"
expect_bad "unknown extension" "$WORK/mesh.txt"
: >"$WORK/empty.stl"
expect_bad "empty" "$WORK/empty.stl"
# Binary STL: 80-byte header, count 1000, but only one triangle of data.
{ printf 'binary%74s' ''; printf '\xe8\x03\x00\x00'; head -c 50 /dev/zero; } >"$WORK/cut.stl"
expect_bad "header says 1000 triangles" "$WORK/cut.stl"
# Count 2^32-1 in an 84-byte file.
{ printf 'binary%74s' ''; printf '\xff\xff\xff\xff'; } >"$WORK/huge.stl"
expect_bad "4294967295 triangles" "$WORK/huge.stl"
head -n 12 "$WORK/tetra.stl" >"$WORK/short.stl"
expect_bad "ends early" "$WORK/short.stl"
sed 's/vertex 0 10 0/vertex 0 1O 0/' "$WORK/tetra.stl" >"$WORK/typo.stl"
expect_bad "not a number" "$WORK/typo.stl"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n' >"$WORK/giant.ply"
expect_bad "promises" "$WORK/giant.ply"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n' >"$WORK/oob.obj"
expect_bad "refers to vertex 9" "$WORK/oob.obj"
printf 'v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n' >"$WORK/nan.obj"
expect_bad "non-finite" "$WORK/nan.obj"
expect_bad "missing FILE"
expect_bad "unknown option" "$WORK/tetra.stl" --frobnicate
expect_bad "more than one FILE" "$WORK/tetra.stl" "$WORK/tetra.obj"

# ---- the project's own teeth, when present ------------------------------------------------------------------
if [[ -n "$SRC" ]]; then
  shopt -s nullglob
  for tooth in "$SRC"/assets/teeth/*.stl "$SRC"/assets/teeth/*.ply; do
    expect_ok "$tooth"
    expect_ok "$tooth" --json
  done
fi

cli_test_end "cli_info: all checks passed"
