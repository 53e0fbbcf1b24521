#!/usr/bin/env bash
# The user guide's screenshots, made by the real program: runs `crownlink` under Xvfb, walks the six steps
# with xdotool and presses F12 at each (the program writes the PNG itself). As a test it checks that every
# picture was written and that they differ; with GUI_DOCS_DIR=docs/images it also copies them there as
# gui-load.png, gui-landmarks.png, gui-classes.png, gui-design.png, gui-drag.png, gui-thickness.png.
#
# Env: CROWNLINK_BUILD_DIR, CROWNLINK_SOURCE_DIR (set by ctest); GUI_TEST_TOOTH overrides the tooth;
# GUI_TEST_KEEP=1 keeps the work folder. Exit 77 (skip) only when no X server can be started.
set -u

# shellcheck source=lib/gui_test.sh
. "$(dirname "$0")/lib/gui_test.sh"
gui_test_init gui-shots Xvfb xdotool convert python3  # paths, work folder, cleanup, fail, an X server
tooth=${GUI_TEST_TOOTH:-"$src/assets/teeth/molar-16.stl"}
[ -f "$tooth" ] || fail "the bundled tooth $tooth is missing"

out="$work/export"
gui_launch app.log "$tooth" --export-dir "$out"
wait_status 120 busy=0 tooth=1
echo "loaded: $(cat "$status")"

key() { xdotool key --clearmodifiers "$@"; sleep 0.4; }
view=$(status_value view)
IFS=, read -r vx vy vw vh <<<"$view"
cx=$((vx + vw / 2)); cy=$((vy + vh / 2))
shots=0
# F12, then wait for the program to write crownlink-screenshot-N.png; renames it to $1.
shot() {
  shots=$((shots + 1))
  key F12
  local f="$out/crownlink-screenshot-$shots.png"
  for _ in $(seq 1 100); do [ -s "$f" ] && break; sleep 0.2; done
  [ -s "$f" ] || fail "F12 wrote no $f"
  sleep 0.3
  mv "$f" "$work/$1"
  echo "shot: $1"
}
mkdir -p "$out"
xdotool mousemove "$((vx + vw - 30))" "$((vy + 30))"; sleep 0.3   # pointer over the view's corner

shot gui-load.png
key a
wait_status 300 busy=0 landmarks=1 frame=1
sleep 1
key r   # the frame turned the classes colouring on: plain for the landmarks
sleep 0.5
shot gui-landmarks.png
key r
sleep 0.5
shot gui-classes.png
key g
wait_status 600 busy=0 abutment=1
sleep 1
# The pointer over the crown shows the thickness under the cursor.
xdotool mousemove "$cx" "$cy"; sleep 1
shot gui-design.png

key 2
key f
key d
key t
xdotool mousemove "$cx" "$cy"; sleep 0.5
xdotool mousedown 1; sleep 0.3
for i in $(seq 1 20); do xdotool mousemove $((cx + i)) $((cy - i)); sleep 0.08; done
# Hold still until the engine has shown the live deformation (the status serial moves on), then shoot.
serial0=$(status_value serial)
for _ in $(seq 1 150); do [ "$(status_value serial)" != "$serial0" ] && break; sleep 0.2; done
sleep 1
shot gui-drag.png
xdotool mouseup 1
wait_status 600 busy=0 dragging=0
key t
sleep 1
shot gui-window.png
convert "$work/gui-window.png" -crop "$((1280 - vx - vw))x$((vh))+$((vx + vw))+$vy" +repage "$work/gui-thickness.png" \
  || fail "cannot crop the thickness panel"

key ctrl+q
sleep 0.5
kill -0 "$pid" 2>/dev/null && key ctrl+q
for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
kill -0 "$pid" 2>/dev/null && fail "the program did not quit"
pid=""

names="gui-load.png gui-landmarks.png gui-classes.png gui-design.png gui-drag.png gui-thickness.png"
sums=$(for n in $names; do md5sum <"$work/$n"; done | sort -u | wc -l)
[ "$sums" = 6 ] || fail "some screenshots are identical"
for n in $names; do
  size=$(identify -format '%wx%h' "$work/$n") || fail "$n is not a picture"
  echo "$n $size"
done
if [ -n "${GUI_DOCS_DIR:-}" ]; then
  mkdir -p "$GUI_DOCS_DIR"
  for n in $names; do cp "$work/$n" "$GUI_DOCS_DIR/$n"; done
  echo "copied to $GUI_DOCS_DIR"
fi
echo "PASS: gui_screenshots"
