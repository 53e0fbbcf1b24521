#!/usr/bin/env bash
# `crownlink FILE --screenshot PNG` (DESIGN.md's GUI interface) under Xvfb: it designs the tooth, renders the
# design view and exits 0 with the PNG written; --show and --view choose what it shows (here the heatmap,
# and a figure with the section's outline and the abutment's undercut colours); --params sets the design
# parameters (a path of insertion: the same figure keeps next to no undercut colour); --until frame stops
# at the frame; --session opens a design saved by crownlink-cli design --session; a bad --show item,
# --view, params file or other mistake of the command line exits 2 with its message and writes nothing.
# Checked through the exit codes and the pictures.
#
# Env: CROWNLINK_BUILD_DIR, CROWNLINK_SOURCE_DIR (set by ctest); GUI_TEST_KEEP=1 keeps the work folder.
# Exit 77 (skip) only when no X server can be started.
set -u

# shellcheck source=lib/gui_test.sh
. "$(dirname "$0")/lib/gui_test.sh"
gui_test_init gui-cli-shot Xvfb convert identify python3
tooth="$src/assets/teeth/molar-16.stl"
[ -f "$tooth" ] || fail "the bundled tooth $tooth is missing"

# Counts the pixels of a picture's middle (the 3D view) that are heatmap-green, section-cyan, or undercut
# orange/magenta: "green cyan undercut".
colours() {
  python3 - "$1" <<'PY'
import subprocess, sys
png = sys.argv[1]
w, h = (int(v) for v in subprocess.run(['identify', '-format', '%w %h', png], capture_output=True, text=True,
                                        check=True).stdout.split())
raw = subprocess.run(['convert', png, '-depth', '8', 'rgb:-'], capture_output=True, check=True).stdout
green = cyan = undercut = 0
for y in range(int(0.05 * h), int(0.95 * h)):
    for x in range(int(0.27 * w), int(0.73 * w)):
        r, g, b = raw[3 * (y * w + x):3 * (y * w + x) + 3]
        green += g > 90 and g > r + 30 and g > b + 20
        cyan += r < 90 and g > 180 and b > 180
        undercut += (r > 110 and b > 100 and g < 0.75 * min(r, b)) or (r > 150 and g > 0.45 * r and b < 0.5 * g and r > g + 30)
print(w, h, green, cyan, undercut)
PY
}

# The default: the design view with the heatmap and the panels.
"$app" "$tooth" --auto --screenshot "$work/design.png" >"$work/app-design.log" 2>&1
rc=$?
[ $rc = 0 ] || fail "--screenshot exited $rc"
[ -s "$work/design.png" ] || fail "--screenshot wrote no picture"
read -r w h green cyan undercut <<<"$(colours "$work/design.png")"
echo "design.png ${w}x$h: green $green, cyan $cyan, undercut $undercut"
[ "$w" -ge 1280 ] && [ "$h" -ge 800 ] || fail "the window is ${w}x$h, smaller than 1280x800"
[ "$green" -gt 2000 ] || fail "no in-range (green) heatmap in the design view"
# (The view's orange warning text counts as "undercut" here; the figure below has no panels or messages.)
[ "$cyan" = 0 ] || fail "a section outline without being asked for"

# A figure: a bucco-lingual section seen from mesial, the abutment coloured by undercut depth.
"$app" "$tooth" --auto --view mesial --view-only --show heatmap,abutment,section,undercuts \
  --screenshot "$work/figure.png" >"$work/app-figure.log" 2>&1
rc=$?
[ $rc = 0 ] || fail "--screenshot with --show exited $rc"
read -r w h green cyan undercut <<<"$(colours "$work/figure.png")"
echo "figure.png ${w}x$h: green $green, cyan $cyan, undercut $undercut"
[ "$cyan" -gt 500 ] || fail "no section outline (cyan) in the figure"
[ "$undercut" -gt 500 ] || fail "no undercut colours in the figure"
free_undercut=$undercut

# --params: the same figure with a path of insertion along Z (a 3 degree taper): the abutment keeps next
# to no undercut to colour.
echo '{"path_of_insertion": true, "insertion_taper": 3}' >"$work/seated.json"
"$app" "$tooth" --auto --params "$work/seated.json" --view mesial --view-only \
  --show heatmap,abutment,section,undercuts --screenshot "$work/seated.png" >"$work/app-seated.log" 2>&1
rc=$?
[ $rc = 0 ] || fail "--screenshot with --params exited $rc"
read -r w h green cyan undercut <<<"$(colours "$work/seated.png")"
echo "seated.png ${w}x$h: green $green, cyan $cyan, undercut $undercut"
[ "$cyan" -gt 500 ] || fail "no section outline (cyan) in the seated figure"
[ $((undercut * 10)) -lt "$free_undercut" ] || fail "the seated abutment shows $undercut undercut pixels ($free_undercut without)"

# A bad params file: exit 2, the parameter named, nothing written.
echo '{"insertion_taper": 40}' >"$work/bad-params.json"
"$app" "$tooth" --auto --params "$work/bad-params.json" --screenshot "$work/never.png" >"$work/out.txt" 2>"$work/err.txt"
rc=$?
[ $rc = 2 ] || fail "a bad params file exited $rc, expected 2"
grep -q 'insertion_taper must be between 0 and 15' "$work/err.txt" || fail "the message does not name the parameter: $(cat "$work/err.txt")"
[ ! -e "$work/never.png" ] || fail "a bad params file wrote a picture"
echo "ok: $(grep insertion_taper "$work/err.txt" | head -1)"

# A bad --show item: exit 2, the items named, nothing written.
"$app" "$tooth" --show heatmap,bogus --screenshot "$work/never.png" >"$work/out.txt" 2>"$work/err.txt"
rc=$?
[ $rc = 2 ] || fail "a bad --show item exited $rc, expected 2"
grep -q 'unknown item "bogus"' "$work/err.txt" || fail "the message does not name the bad item: $(head -1 "$work/err.txt")"
grep -q 'undercuts, section' "$work/err.txt" || fail "the message does not list the items: $(head -1 "$work/err.txt")"
[ ! -e "$work/never.png" ] || fail "a bad command line wrote a picture"
echo "ok: $(head -1 "$work/err.txt")"

# A bad --view: exit 2, the views named, nothing written.
"$app" "$tooth" --view palatal --screenshot "$work/never.png" >"$work/out.txt" 2>"$work/err.txt"
rc=$?
[ $rc = 2 ] || fail "a bad --view exited $rc, expected 2"
grep -q 'distal or oblique, not "palatal"' "$work/err.txt" || fail "the message does not name the views: $(head -1 "$work/err.txt")"
[ ! -e "$work/never.png" ] || fail "a bad --view wrote a picture"
echo "ok: $(head -1 "$work/err.txt")"

# The rest of the command line's mistakes: exit 2 with the message (first line of stderr), nothing written.
bad_cli() {  # MESSAGE ARG...
  local message=$1
  shift
  "$app" "$@" --screenshot "$work/never.png" >"$work/out.txt" 2>"$work/err.txt"
  rc=$?
  [ $rc = 2 ] || fail "$* exited $rc, expected 2"
  [ "$(head -1 "$work/err.txt")" = "crownlink: $message" ] || fail "$*: $(head -1 "$work/err.txt")"
  [ ! -e "$work/never.png" ] || fail "$* wrote a picture"
  echo "ok: $*: $message"
}
bad_cli '--until must be frame or abutment, not "both"' "$tooth" --until both
bad_cli '--size must be WxH with W >= 640 and H >= 480, not "320x200"' "$tooth" --size 320x200
bad_cli '--size must be WxH with W >= 640 and H >= 480, not "1280x800px"' "$tooth" --size 1280x800px
bad_cli 'unknown option --bogus' "$tooth" --bogus
bad_cli "more than one FILE given ($tooth, $tooth)" "$tooth" "$tooth"
bad_cli 'give either --landmarks or --auto, not both' "$tooth" --auto --landmarks "$work/l.json"
bad_cli 'give either FILE or --session, not both' "$tooth" --session "$work/s.json"
"$app" "$tooth" --export-dir >"$work/out.txt" 2>"$work/err.txt"
[ $? = 2 ] && [ "$(head -1 "$work/err.txt")" = "crownlink: --export-dir needs a value" ] ||
  fail "an option without its value: $(head -1 "$work/err.txt")"

# --until frame: the picture of step 3 (frame and classes), no abutment designed.
"$app" "$tooth" --auto --until frame --screenshot "$work/frame.png" >"$work/app-frame.log" 2>&1
rc=$?
[ $rc = 0 ] || fail "--screenshot --until frame exited $rc"
[ -s "$work/frame.png" ] || fail "--until frame wrote no picture"

# --session: a design made by crownlink-cli (saved with --session) opens as it was designed.
"$build/crownlink-cli" design "$tooth" --auto --out "$work/cli-design" --session "$work/cli.crownlink.json" \
  >"$work/cli-design.log" 2>&1
rc=$?
[ $rc = 0 ] || [ $rc = 3 ] || fail "crownlink-cli design --session exited $rc: $(tail -3 "$work/cli-design.log")"
[ -s "$work/cli.crownlink.json" ] || fail "crownlink-cli design --session wrote no session"
"$app" --session "$work/cli.crownlink.json" --screenshot "$work/session.png" >"$work/app-session.log" 2>&1
rc=$?
[ $rc = 0 ] || fail "--session --screenshot exited $rc: $(tail -3 "$work/app-session.log")"
read -r w h green cyan undercut <<<"$(colours "$work/session.png")"
echo "session.png ${w}x$h: green $green"
[ "$green" -gt 2000 ] || fail "the opened session shows no in-range (green) heatmap"
echo "PASS: gui_cli_screenshot"
