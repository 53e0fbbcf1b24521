#!/usr/bin/env bash
# End-to-end test of `crownlink-cli frame`: landmarks from a file, --auto, sidecar seeds, --json output;
# bad seeds, degenerate picks, bad files and bad usage exit 2 with one line on stderr and write nothing.
# Env: CROWNLINK_BUILD_DIR (holds crownlink-cli), CROWNLINK_SOURCE_DIR. Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"

CLI="${CROWNLINK_BUILD_DIR:-}/crownlink-cli"
cli_test_need "$CLI"
SRC="${CROWNLINK_SOURCE_DIR:-}"

# An open elliptic dome (12 x 10 mm outline, 6 mm tall), ASCII STL, margin on z = 0, bulk above it.
awk 'BEGIN {
  pi = 3.14159265358979; rings = 16; seg = 48;
  print "solid dome";
  for (i = 0; i < rings; i++) for (j = 0; j < seg; j++) {
    t0 = (pi / 2) * i / rings; t1 = (pi / 2) * (i + 1) / rings;
    p0 = 2 * pi * j / seg; p1 = 2 * pi * (j + 1) / seg;
    # corners: a = (t0,p0) b = (t1,p0) c = (t1,p1) d = (t0,p1); the pole row has a == d
    ax = sprintf("%.6f %.6f %.6f", 6 * sin(t0) * cos(p0), 5 * sin(t0) * sin(p0), 6 * cos(t0));
    bx = sprintf("%.6f %.6f %.6f", 6 * sin(t1) * cos(p0), 5 * sin(t1) * sin(p0), 6 * cos(t1));
    cx = sprintf("%.6f %.6f %.6f", 6 * sin(t1) * cos(p1), 5 * sin(t1) * sin(p1), 6 * cos(t1));
    dx = sprintf("%.6f %.6f %.6f", 6 * sin(t0) * cos(p1), 5 * sin(t0) * sin(p1), 6 * cos(t0));
    if (i == 0) ax = dx = "0.000000 0.000000 6.000000";
    print " facet normal 0 0 0\n  outer loop\n   vertex " ax "\n   vertex " bx "\n   vertex " cx "\n  endloop\n endfacet";
    if (i > 0) print " facet normal 0 0 0\n  outer loop\n   vertex " ax "\n   vertex " cx "\n   vertex " dx "\n  endloop\n endfacet";
  }
  print "endsolid dome";
}' > "$WORK/dome.stl"

cat > "$WORK/good.json" <<'J'
{"A": [5.5, 0, 2], "B": [-5.5, 0, 2], "C": [0, -4.6, 2], "D": [0, 4.6, 2]}
J
cat > "$WORK/far.json" <<'J'
{"A": [5.5, 0, 2], "B": [-5.5, 0, 2], "C": [0, -4.6, 2], "D": [0, 4.6, 12]}
J
cat > "$WORK/same.json" <<'J'
{"A": [5.5, 0, 2], "B": [5.5, 0, 2], "C": [0, -4.6, 2], "D": [0, 4.6, 2]}
J
cat > "$WORK/parallel.json" <<'J'
{"A": [5.5, 0, 2], "B": [-5.5, 0, 2], "C": [5.5, 0.5, 1.5], "D": [-5.5, 0.5, 1.5]}
J
cat > "$WORK/broken.json" <<'J'
{"A": [5.5, 0, 2], "B": [-5.5, 0, 2],
J
echo "solid nothing" > "$WORK/bad.stl"

# expect_ok ARGS...: exit 0, a summary on stdout, nothing on stderr.
expect_ok() {
  local rc
  "$CLI" frame "$@" >"$WORK/out" 2>"$WORK/err"
  rc=$?
  [[ $rc -eq 0 ]] || fail "frame $* exited $rc (expected 0): $(head -c 300 "$WORK/err")"
  grep -q "origin O" "$WORK/out" || fail "frame $* printed no frame"
  [[ ! -s "$WORK/err" ]] || fail "frame $* wrote to stderr: $(head -c 300 "$WORK/err")"
}

# expect_bad KEYWORD ARGS...: exit 2, one stderr line containing KEYWORD, nothing on stdout, no JSON.
expect_bad() {
  local keyword="$1" rc lines
  shift
  rm -f "$WORK/never.json"
  "$CLI" frame "$@" --json "$WORK/never.json" >"$WORK/out" 2>"$WORK/err"
  rc=$?
  [[ $rc -eq 2 ]] || fail "frame $* exited $rc (expected 2): $(head -c 300 "$WORK/err")"
  lines=$(wc -l <"$WORK/err")
  [[ $lines -eq 1 ]] || fail "frame $*: $lines stderr lines (expected 1)"
  grep -q -- "$keyword" "$WORK/err" || fail "frame $*: stderr lacks '$keyword': $(cat "$WORK/err")"
  [[ ! -s "$WORK/out" ]] || fail "frame $* printed to stdout"
  [[ ! -e "$WORK/never.json" ]] || fail "frame $* wrote its JSON despite the error"
}

# Good runs.
expect_ok "$WORK/dome.stl" --landmarks "$WORK/good.json" --json "$WORK/good-out.json"
for key in '"landmarks"' '"frame"' '"regions"' '"notes"' '"gaussian_curvature"' '"bbox_min"' '"occlusal"' '"margin"'; do
  grep -q "$key" "$WORK/good-out.json" || fail "frame JSON lacks $key"
done
# Z points up (away from the margin at z = 0): the z component of "z" is close to 1.
tr -d ' \n' <"$WORK/good-out.json" | grep -Eq '"z":\[[^],]*,[^],]*,(1|0\.9[0-9e-]*)\]' || fail "Z does not point away from the margin"
expect_ok "$WORK/dome.stl" --auto --json "$WORK/auto-out.json"
grep -q '"seeds_from": "automatic"' "$WORK/auto-out.json" || fail "--auto did not report automatic seeds"
expect_ok "$WORK/dome.stl" --landmarks "$WORK/good.json" --flip-z --criterion raw-gaussian --radius 1.5
grep -q "reversed" "$WORK/out" || fail "--flip-z did not reverse Z"
expect_ok "$WORK/dome.stl" --landmarks "$WORK/good.json" --criterion normal-peak
expect_ok "$WORK/dome.stl" --landmarks "$WORK/good.json" --criterion smoothed-gaussian
# --no-refine is the default (kept for older scripts); --refine moves the automatic seeds by SEF.
expect_ok "$WORK/dome.stl" --auto --no-refine --json "$WORK/no-refine.json"
cmp -s "$WORK/auto-out.json" "$WORK/no-refine.json" || fail "--no-refine is not the default"
expect_ok "$WORK/dome.stl" --auto --refine --json "$WORK/refine.json"
grep -q '"seeds_from": "automatic"' "$WORK/refine.json" || fail "--auto --refine did not report automatic seeds"

# Sidecar seeds beside the mesh are used by --auto.
mkdir -p "$WORK/side"
cp "$WORK/dome.stl" "$WORK/side/tooth.stl"
printf '{"landmarks": %s, "axes": {"occlusal": [0, 0, 1]}}\n' "$(cat "$WORK/good.json")" >"$WORK/side/tooth.json"
expect_ok "$WORK/side/tooth.stl" --auto
grep -q "sidecar" "$WORK/out" || fail "--auto ignored the sidecar seeds"

# Bad input: exit 2, one line.
expect_bad "seed for D is" "$WORK/dome.stl" --landmarks "$WORK/far.json"
expect_bad "coincide" "$WORK/dome.stl" --landmarks "$WORK/same.json"
expect_bad "parallel" "$WORK/dome.stl" --landmarks "$WORK/parallel.json"
expect_bad "broken.json" "$WORK/dome.stl" --landmarks "$WORK/broken.json"
expect_bad "absent.json" "$WORK/dome.stl" --landmarks "$WORK/absent.json"
expect_bad "nothing.stl" "$WORK/nothing.stl" --auto
expect_bad "bad.stl" "$WORK/bad.stl" --auto
expect_bad "exactly one of" "$WORK/dome.stl"
expect_bad "exactly one of" "$WORK/dome.stl" --auto --landmarks "$WORK/good.json"
expect_bad "unknown option" "$WORK/dome.stl" --auto --bogus
expect_bad "unknown criterion" "$WORK/dome.stl" --auto --criterion best
expect_bad "radius" "$WORK/dome.stl" --auto --radius -1
expect_bad "radius must be a positive number of mm, got 'abc'" "$WORK/dome.stl" --auto --radius abc
expect_bad "more than one FILE" "$WORK/dome.stl" "$WORK/good.json" --auto
touch "$WORK/a-file"
"$CLI" frame "$WORK/dome.stl" --auto --json "$WORK/a-file/out.json" >"$WORK/out" 2>"$WORK/err"
rc=$?
[[ $rc -eq 2 ]] && grep -q "a-file is not a folder; choose another output path" "$WORK/err" ||
  fail "--json under a file: exit $rc: $(cat "$WORK/err")"
expect_ok "$WORK/dome.stl" --auto --json "$WORK/new/folder/frame.json"
[[ -s "$WORK/new/folder/frame.json" ]] || fail "--json into a missing folder wrote nothing"
expect_bad "no FILE" --auto

# Real crowns, when the shared folder is there.
TEETH="$SRC/../shared/teeth"
if [[ -n "$SRC" && -d "$TEETH" ]]; then
  for f in "$TEETH"/*.stl "$TEETH"/*.ply; do
    [[ -e "$f" ]] || continue
    expect_ok "$f" --auto --json "$WORK/real.json"
    grep -q '"regions"' "$WORK/real.json" || fail "no regions for $f"
  done
else
  echo "note: $TEETH absent, real crowns not run"
fi

cli_test_end "cli_frame: all checks passed"
