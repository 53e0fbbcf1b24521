#!/usr/bin/env bash
# End-to-end test of `crownlink-requirement-feasibility` (tools/requirement_feasibility), the source of
# docs/open-decisions.md's tables: on the bundled incisor it prints every rule's rows and the seated ones;
# a path of insertion never forces less than none, nor a taper less than parallel walls (every point an
# insertable abutment may reach is one any abutment may; a cone holds the ray); the incisor's occlusal
# region is forced above 1 % under the paper's box (the reason #4 is blocked). A file it cannot read exits
# 2 with one line naming it; no arguments exit 2 with the usage.
# Env: CROWNLINK_BUILD_DIR (holds the tool), CROWNLINK_SOURCE_DIR. Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"

TOOL="${CROWNLINK_BUILD_DIR:-}/crownlink-requirement-feasibility"
cli_test_need "$TOOL"
INCISOR="${CROWNLINK_SOURCE_DIR:-}/assets/teeth/incisor-11.stl"
if [[ ! -f "$INCISOR" ]]; then
  echo "skip: $INCISOR not generated yet"
  exit 77
fi

cli_test_tool_reads "$TOOL" "$INCISOR"
cat "$WORK/out"
python3 - "$WORK/out" <<'PY' || fail "the incisor's rows do not hold (above)"
import re, sys
rows = {}
for line in open(sys.argv[1]):
    m = re.match(r"\s+(box\S*)\s+(all|band [0-9.]+ apart|seated, \d+ deg)\s+([0-9.]+) %.*?\s([0-9.]+) %", line)
    if m:
        rows[(m.group(1), m.group(2))] = (float(m.group(3)), float(m.group(4)))
expected = [(rule, judged) for rule in ("box", "box+n60", "box+n45")
            for judged in ("all", "band 0.5 apart", "band 1.0 apart")]
expected += [("box", f"seated, {t} deg") for t in (0, 3, 6)]
missing = [k for k in expected if k not in rows]
assert not missing, f"rows missing: {missing}"
order = [rows[("box", "all")]] + [rows[("box", f"seated, {t} deg")] for t in (0, 3, 6)]
for region, name in ((0, "axial"), (1, "occlusal")):
    shares = [r[region] for r in order]
    assert shares == sorted(shares), f"{name}: no path, then 0, 3, 6 deg, should not fall: {shares}"
assert rows[("box", "all")][1] > 1.0, "the incisor's occlusal region under the box is forced above 1 %"
print("ok: every row, the seated shares grow with the taper, the box forces the incisal third")
PY

cli_test_tool_usage "$TOOL" crownlink-requirement-feasibility

cli_test_end "ok: the incisor's rows, a missing file and no arguments"
