#!/usr/bin/env bash
# End-to-end test of the application's file handling and window behaviour, under Xvfb with real input:
#   1. quitting with unsaved changes asks (Ctrl+Q keeps the program running with the question on screen;
#      Esc answers Cancel);
#   2. the session dialogs (the ImGui file browser): Ctrl+S, a path typed into its name field, Enter ->
#      the session file is written; Ctrl+Z changes the design; Ctrl+Shift+O, the path, Enter -> the saved
#      design is back (landmarks, unmodified);
#   2b. Flip Z: a click on the workflow panel's button flips the frame, Ctrl+Z takes it back;
#   3. cancelling an engine job: G (generate the abutment), Esc while it runs -> no abutment, the history
#      as before (tried again, up to 8 times, when the job ends before the Esc arrives);
#   3b. step 4's thickness-loop combo: clicking "paper (Eq. 4.7)" ungreys D_axial, G makes the abutment with
#      the paper's loop;
#   4. drag and drop: a real XDND drop of the bundled incisor onto the window (tests/e2e/xdnd_drop.c,
#      compiled here; the drop part is skipped with a message when no C compiler or Xlib is there) -> the
#      incisor is open;
#   5. HiDPI: a second X server whose Xft.dpi is 192 (RESOURCE_MANAGER on the root window, as xrdb sets
#      it) -> GLFW reports a content scale of 2, the panels are twice as wide, a screenshot is kept.
# Checked through --status-file and the files written; screenshots of the quit question and of the HiDPI
# window are left in the work folder (GUI_TEST_KEEP=1) for a look.
#
# Env: CROWNLINK_BUILD_DIR, CROWNLINK_SOURCE_DIR (set by ctest); GUI_TEST_KEEP=1 keeps the work folder.
# Exit 77 (skip) only when no X server can be started or a tool is missing.
set -u

# shellcheck source=lib/gui_test.sh
. "$(dirname "$0")/lib/gui_test.sh"
gui_test_init gui-files Xvfb xdotool xprop import  # paths, work folder, cleanup, fail, an X server
molar="$src/assets/teeth/molar-16.stl"
incisor="$src/assets/teeth/incisor-11.stl"
[ -f "$molar" ] && [ -f "$incisor" ] || fail "the bundled teeth are missing"

key() { xdotool key --clearmodifiers "$@"; sleep 0.5; }
# A key that ImGui itself must see (in a dialog's text field): held for a while, because ImGui 1.86 loses a
# press and release that arrive within one frame (xdotool key sends them microseconds apart).
hold() {
  local k
  for k in "$@"; do xdotool keydown "$k"; done
  sleep 0.25
  for k in "$@"; do xdotool keyup "$k"; done
  sleep 0.4
}
alive() { kill -0 "$pid" 2>/dev/null; }
cd "$work" || fail "no work folder"

gui_launch app.log "$molar"
wait_status 120 busy=0 tooth=1
IFS=, read -r vx vy vw vh <<<"$(status_value view)"
xdotool mousemove "$((vx + vw - 30))" "$((vy + 30))"; sleep 0.3

# ---- 1. quitting with unsaved changes asks -------------------------------------------------------------
key a
wait_status 120 busy=0 landmarks=1 modified=1
key ctrl+q
wait_status 10 quit_confirm=1
sleep 1
alive || fail "Ctrl+Q with unsaved changes quit without asking"
import -window root "$work/quit-question.png" 2>/dev/null
key Escape
wait_status 10 quit_confirm=0
sleep 0.5
alive || fail "Cancel in the quit question quit"
echo "ok: quitting with unsaved changes asks; Cancel keeps the program"

# ---- 2. save and open a session through the file browser -----------------------------------------------
session="$work/saved.session.json"
key ctrl+s
wait_status 10 dialog=3   # DialogPurpose::SaveSession
xdotool type --delay 40 "$session"; sleep 0.3
hold Return
for _ in $(seq 1 100); do [ -s "$session" ] && break; sleep 0.2; done
[ -s "$session" ] || fail "the save dialog wrote no $session"
wait_status 30 busy=0 dialog=0 modified=0
grep -q '"format": *"crownlink-session"' "$session" || fail "$session is not a session file"
grep -q '"landmarks": *{ *"A"' "$session" || grep -q '"A": *{' "$session" || fail "the saved session has no landmarks"
echo "ok: Ctrl+S, typed path, Enter wrote the session ($(wc -c <"$session") bytes)"

key ctrl+z
wait_status 30 busy=0 landmarks=0 modified=1
key ctrl+shift+o
wait_status 10 dialog=2   # DialogPurpose::OpenSession
xdotool type --delay 40 "$session"; sleep 0.3
hold Return
wait_status 60 busy=0 dialog=0 landmarks=1 frame=1 modified=0 history=1
echo "ok: Ctrl+Shift+O, typed path, Enter reopened the saved design (landmarks back, unmodified)"

# ---- Flip Z: the workflow panel's button, clicked; Ctrl+Z takes it back -------------------------------
for _ in $(seq 1 15); do   # scroll the workflow panel down until the button is wholly in it
  IFS=, read -r bx by bw bh <<<"$(status_value flip_button)"
  [ "${bw%.*}" -gt 0 ] && [ $(( ${by%.*} + ${bh%.*} )) -lt $((vy + vh - 4)) ] && break
  xdotool mousemove 150 400 click 5; sleep 0.4
done
IFS=, read -r bx by bw bh <<<"$(status_value flip_button)"
[ "${bw%.*}" -gt 0 ] 2>/dev/null || fail "the Flip Z button is not on screen (flip_button=$(status_value flip_button))"
xdotool mousemove "$(( ${bx%.*} + ${bw%.*} / 2 ))" "$(( ${by%.*} + ${bh%.*} / 2 ))"; sleep 0.3
xdotool click 1
wait_status 60 busy=0 flipped=1 frame=1
key ctrl+z
wait_status 60 busy=0 flipped=0 frame=1
xdotool mousemove "$((vx + vw - 30))" "$((vy + 30))"; sleep 0.3
echo "ok: the Flip Z button flipped the frame, Ctrl+Z took it back"

# ---- 3. cancelling an engine job -----------------------------------------------------------------------
# Generating the molar's abutment takes about 0.35 s on a fast idle machine (the bench of 2026-12-22),
# and a job that ends before the Esc arrives is not cancelled. So the Esc goes out as soon as the status
# line shows the job running; when the job won the race anyway (its abutment is there), Ctrl+Z takes it
# back and the test tries again, up to 8 times. A run fails only when no attempt cancelled.
history=$(status_value history)
cancels() { grep -c "cancelled" "$work/app.log" 2>/dev/null || true; }
cancelled=0
for attempt in $(seq 1 8); do
  before=$(cancels)
  xdotool key --clearmodifiers g
  for _ in $(seq 300); do [ "$(status_value busy)" = 1 ] && break; sleep 0.02; done
  [ "$(status_value busy)" = 1 ] || [ "$(status_value abutment)" = 1 ] || fail "G started no job; status: $(cat "$status")"
  xdotool key --clearmodifiers Escape
  wait_status 600 busy=0 cancelling=0
  # The message is logged when the UI thread takes the worker's result, a frame after busy=0.
  for _ in $(seq 20); do [ "$(cancels)" -gt "$before" ] && break; sleep 0.1; done
  if [ "$(cancels)" -gt "$before" ]; then
    cancelled=$attempt
    break
  fi
  [ "$(status_value abutment)" = 1 ] || fail "the job neither finished nor was cancelled; status: $(cat "$status")"
  echo "note: attempt $attempt: the abutment job ended before the Esc; Ctrl+Z and again"
  key ctrl+z
  wait_status 60 busy=0 abutment=0 history="$history"
done
[ "$cancelled" -gt 0 ] || fail "Esc cancelled none of 8 abutment jobs; status: $(cat "$status")"
[ "$(status_value abutment)" = 0 ] || fail "the abutment exists after Cancel"
[ "$(status_value history)" = "$history" ] || fail "the history moved from $history to $(status_value history) after Cancel"
[ "$(status_value landmarks)" = 1 ] || fail "Cancel lost the landmarks"
echo "ok: G then Esc: the abutment job was cancelled (attempt $cancelled) and the design is as it was"

# ---- 3b. the thickness loop: step 4's combo, clicked ------------------------------------------------------
# With the CrownLink loop D_axial / D_occlusion are greyed out (it does not read them); choosing the paper's
# loop in the combo enables them, and G then makes the abutment with the paper's loop.
[ "$(status_value loop)" = crownlink ] || fail "the design's loop is $(status_value loop), expected crownlink"
[ "$(status_value paper_controls)" = 0 ] || fail "D_axial is enabled with the CrownLink loop"
for _ in $(seq 1 15); do   # scroll the workflow panel until the combo is wholly in it
  IFS=, read -r lx ly lw lh <<<"$(status_value loop_combo)"
  [ "${lw%.*}" -gt 0 ] && [ "${ly%.*}" -gt 30 ] && [ $(( ${ly%.*} + ${lh%.*} )) -lt $((vy + vh - 4)) ] && break
  if [ "${lw%.*}" -gt 0 ] && [ "${ly%.*}" -le 30 ]; then xdotool mousemove 150 400 click 4; else xdotool mousemove 150 400 click 5; fi
  sleep 0.4
done
IFS=, read -r lx ly lw lh <<<"$(status_value loop_combo)"
[ "${lw%.*}" -gt 0 ] 2>/dev/null || fail "the thickness loop combo is not on screen (loop_combo=$(status_value loop_combo))"
xdotool mousemove "$(( ${lx%.*} + ${lw%.*} / 2 ))" "$(( ${ly%.*} + ${lh%.*} / 2 ))"; sleep 0.3
xdotool click 1; sleep 0.5
for _ in $(seq 1 50); do IFS=, read -r px py pw ph <<<"$(status_value paper_loop_item)"; [ "${pw%.*}" -gt 0 ] && break; sleep 0.1; done
[ "${pw%.*}" -gt 0 ] 2>/dev/null || fail "the combo did not open (paper_loop_item=$(status_value paper_loop_item))"
xdotool mousemove "$(( ${px%.*} + ${pw%.*} / 2 ))" "$(( ${py%.*} + ${ph%.*} / 2 ))"; sleep 0.3
xdotool click 1
wait_status 30 paper_controls=1
[ "$(status_value loop)" = crownlink ] || fail "choosing the loop changed the design before G"
xdotool mousemove "$((vx + vw - 30))" "$((vy + 30))"; sleep 0.3   # off the panel: G goes to the app
key g
wait_status 900 busy=0 abutment=1 loop=paper
echo "ok: the paper's loop chosen in step 4's combo ungreys D_axial; G made the abutment with it"

# ---- 4. drag and drop (XDND) ---------------------------------------------------------------------------
if cc -O1 -o "$work/xdnd_drop" "$src/tests/e2e/xdnd_drop.c" -lX11 2>"$work/cc.log"; then
  eval "$(xdotool getwindowgeometry --shell "$wid")"
  "$work/xdnd_drop" "$wid" "$((X + vx + vw / 2))" "$((Y + vy + vh / 2))" "$incisor" \
    || fail "the XDND drop was not completed"
  incisor_vertices=9026
  wait_status 60 busy=0 tooth=1 vertices=$incisor_vertices landmarks=0
  echo "ok: a real XDND drop of incisor-11.stl opened it ($incisor_vertices vertices)"
else
  echo "SKIPPED PART: drag and drop (cannot compile xdnd_drop.c with Xlib: $(head -1 "$work/cc.log"))"
fi

key ctrl+q   # nothing unsaved since the drop: quits at once
for _ in $(seq 1 50); do alive || break; sleep 0.2; done
alive && fail "Ctrl+Q with nothing unsaved did not quit"
pid=""
xvfb_stop

# ---- 5. HiDPI ------------------------------------------------------------------------------------------
xvfb_start "$work" 2600x1700x24 || { echo "SKIP: no second X server"; exit 77; }
xprop -root -f RESOURCE_MANAGER 8s -set RESOURCE_MANAGER "Xft.dpi:	192" || fail "cannot set Xft.dpi"
"$app" "$molar" --status-file "$status" --size 1280x800 >"$work/app.log" 2>&1 &
pid=$!
rm -f "$status"
wait_status 120 busy=0 tooth=1
[ "$(status_value scale)" = 2 ] || fail "content scale $(status_value scale) under Xft.dpi 192, expected 2"
IFS=, read -r vx vy vw vh <<<"$(status_value view)"
# The workflow panel is 340 px wide at scale 1: the 3D view starts at 680 px at scale 2.
[ "$vx" = 680 ] || fail "the 3D view starts at x=$vx, expected 680 (the panels did not scale)"
sleep 1
import -window root "$work/hidpi.png" 2>/dev/null
echo "ok: Xft.dpi 192 gives content scale 2, the panels twice as wide (view at x=$vx, ${vw}x$vh)"
kill "$pid"; pid=""
echo "PASS: gui_files"
