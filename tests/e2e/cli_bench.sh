#!/usr/bin/env bash
# crownlink-cli bench --json --quick --plot: runs and prints the JSON of DESIGN.md ("machine", "teeth" with
# every row key for both bundled teeth, "scaling") and writes the scaling plot (a 960 x 600 PNG); without
# --json the same rows as a table. Skips (77) without the CLI or python3, or when a quick run takes longer
# than 110 s (a loaded machine).
CLI_TEST_FAIL_FAST=1
source "$(dirname "$0")/lib/cli_test.sh"
cli="${CROWNLINK_BUILD_DIR:-}/crownlink-cli"
cli_test_need "$cli"
command -v python3 > /dev/null || { echo "SKIP: no python3"; exit 77; }

# A --plot that cannot be written is refused before any measuring (exit 2, one line naming what is in the
# way); a missing folder is made (the JSON run below writes into one).
touch "$WORK/a-file"
"$cli" bench --quick --plot "$WORK/a-file/plot.png" > /dev/null 2> "$WORK/err0.txt"
rc=$?
[[ $rc -eq 2 && "$(cat "$WORK/err0.txt")" == "crownlink-cli bench: --plot $WORK/a-file/plot.png: $WORK/a-file is not a folder; choose another plot path" ]] ||
  fail "--plot under a file: exit $rc: $(cat "$WORK/err0.txt")"

timeout 110 "$cli" bench --json --quick --plot "$WORK/plots/new/plot.png" > "$WORK/bench.json" 2> "$WORK/err.txt"
rc=$?
[[ $rc -eq 124 ]] && { echo "SKIP: bench --quick took longer than 110 s"; exit 77; }
[[ $rc -eq 0 ]] || fail "exit $rc: $(cat "$WORK/err.txt")"

python3 - "$WORK/bench.json" "$WORK/plots/new/plot.png" <<'PY' || fail "the JSON or the plot is wrong"
import json, math, struct, sys
png = open(sys.argv[2], "rb").read()
assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR", "the scaling plot is not a PNG"
assert struct.unpack(">II", png[16:24]) == (960, 600), struct.unpack(">II", png[16:24])
import zlib
at, idat = 8, b""
while at < len(png):  # every chunk's CRC, then the pixels inflate to 600 rows of 1 + 960 x 3 bytes
    n, = struct.unpack(">I", png[at:at + 4])
    assert zlib.crc32(png[at + 4:at + 8 + n]) == struct.unpack(">I", png[at + 8 + n:at + 12 + n])[0], "bad CRC"
    if png[at + 4:at + 8] == b"IDAT":
        idat += png[at + 8:at + 8 + n]
    at += 12 + n
assert len(zlib.decompress(idat)) == 600 * (1 + 960 * 3), "the plot's pixels do not inflate"
j = json.load(open(sys.argv[1]))
for k in ("machine", "teeth", "scaling"):
    assert k in j, f"missing {k}"
assert "nproc" in j["machine"] and "cpu_model" in j["machine"], j["machine"]
assert j["machine"].get("simd") in ("avx2", "baseline"), j["machine"]
keys = ["name", "vertices", "triangles", "dmffd_crown_ms", "dmffd_crown_brush_ms", "dmffd_abutment_ms",
        "thickness_ms", "thickness_nearest_ms", "smoothing_ms", "iterations", "lffd_update_ms",
        "baseline_dmffd_crown_ms", "speedup"]
names = [t["name"] for t in j["teeth"]]
assert "incisor-11" in names and "molar-16" in names, names
for t in j["teeth"]:
    for k in keys:
        assert k in t, f"{t.get('name')}: missing {k}"
    for k in keys[3:]:
        assert isinstance(t[k], (int, float)) and math.isfinite(t[k]) and t[k] >= 0, f"{t['name']}.{k} = {t[k]}"
    assert t["vertices"] > 1000 and t["dmffd_crown_ms"] > 0 and t["speedup"] > 1, t
    for k in ("paper_loop_update_ms", "paper_loop_iterations", "paper_loop_converged", "paper_loop_iteration_ms"):
        assert k in t and t[k] is None, f"{t['name']}.{k} = {t.get(k)}: the paper's loop is not run in quick runs"
assert len(j["scaling"]) >= 2, j["scaling"]
for s in j["scaling"]:
    for k in ("vertices", "dmffd_crown_ms", "thickness_ms"):
        assert k in s, f"scaling: missing {k}"
v = [s["vertices"] for s in j["scaling"]]
assert all(b > 3 * a for a, b in zip(v, v[1:])), v
print("ok:", ", ".join(f"{t['name']} {t['dmffd_crown_ms']:.3f} ms ({t['speedup']:.0f}x)" for t in j["teeth"]))
PY

# Without --json: the same rows as a table, the way a person reads them.
timeout 110 "$cli" bench --quick > "$WORK/bench.txt" 2> "$WORK/err2.txt"
rc=$?
[[ $rc -eq 124 ]] && { echo "SKIP: bench --quick took longer than 110 s"; exit 77; }
[[ $rc -eq 0 ]] || fail "bench --quick exit $rc: $(cat "$WORK/err2.txt")"
python3 - "$WORK/bench.txt" <<'PY' || fail "the table is wrong"
import re, sys
text = open(sys.argv[1]).read()
assert re.search(r"^machine: .*, \d+ logical CPUs, built for (avx2|baseline)", text, re.M), text[:300]
labels = ("crown DMFFD, one vertex:", "crown DMFFD, 1.5 mm brush:", "abutment DMFFD, 5x5x5:",
          "thickness, point-to-surface:", "thickness, nearest vertex:", "smoothing, one pass:",
          "L-FFD update after one drag:")
for tooth in ("incisor-11", "molar-16"):
    block = re.search(rf"^{tooth} \(\d+ vertices, \d+ triangles\)\n((?:  .*\n)+)", text, re.M)
    assert block, f"no rows for {tooth}"
    for label in labels:
        m = re.search(re.escape(label) + r"\s+([0-9.]+)", block.group(1))
        assert m and float(m.group(1)) > 0, f"{tooth}: no time for '{label}'"
    assert re.search(r"\(dense baseline [0-9.]+, speedup \d+x\)", block.group(1)), f"{tooth}: no speedup"
assert not re.search(r"\b(nan|inf)\b", text), "a row is not a number"
scaling = re.search(r"^scaling \(refined molar\).*\n((?:  \d+ .*\n)+)", text, re.M)
assert scaling and len(scaling.group(1).splitlines()) >= 2, "no scaling rows"
print(f"ok: the table has every row for both teeth and {len(scaling.group(1).splitlines())} scaling rows")
PY
