#!/usr/bin/env bash
# End-to-end test of crash recovery in the technician's application, under Xvfb with real input:
#   1. the bundled molar opens; A (automatic landmarks), G (abutment), 2, F, D and a mouse drag on the
#      crown; once the status line says the last step is autosaved, Ctrl+E exports the design (export A);
#   2. kill -9 (no chance to clean up);
#   3. a second start finds the recovery file and asks "Restore the unsaved design from <time>?"
#      (screenshot of the dialog kept in the work folder); a mouse click on Restore brings the design back;
#      Ctrl+E exports it again (export B) and the crown, abutment and inner crown of B equal those of A
#      byte for byte; the restored design counts as unsaved (modified=1);
#   4. kill -9 again; beside its recovery file lies a newer one of a process still running (another
#      instance's); a third start asks about the dead one, Esc discards it: that file is gone, the
#      running instance's is untouched, and the program shows the plain tooth (no abutment); Ctrl+Q quits
#      cleanly and leaves no recovery file.
# Env: CROWNLINK_BUILD_DIR, CROWNLINK_SOURCE_DIR (set by ctest); GUI_TEST_KEEP=1 keeps the work folder.
# Exit 77 (skip) only when no X server can be started.
set -u

# shellcheck source=lib/gui_test.sh
. "$(dirname "$0")/lib/gui_test.sh"
GUI_TEST_KILL_SIGNAL=KILL  # the cleanup kills the program as a crash would
# Paths, work folder, cleanup, fail, an X server (xvfb.sh also points CROWNLINK_STATE_DIR at $work/state,
# the recovery folder of this test alone).
gui_test_init gui-recovery Xvfb xdotool import convert python3
tooth="$src/assets/teeth/molar-16.stl"
[ -f "$tooth" ] || fail "the bundled tooth $tooth is missing"

# start N EXPORT_DIR [FILE...]: starts the program (log app-N.log)
start() {
  local n=$1 out=$2; shift 2
  rm -f "$status"
  gui_launch "app-$n.log" "$@" --export-dir "$out"
}
kill9() {
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  pid=""
  sleep 0.5
}
key() { xdotool key --clearmodifiers "$@"; sleep 0.3; }
wait_files() {
  for f in "$@"; do
    for _ in $(seq 1 100); do [ -s "$f" ] && break; sleep 0.2; done
    [ -s "$f" ] || fail "$f was not written"
  done
}
recovery_files() { find "$work/state" -maxdepth 1 -name '*.json' 2>/dev/null | sort; }

# ---- 1. a design ---------------------------------------------------------------------------------------------
start 1 "$work/export-a" "$tooth"
wait_status 120 busy=0 tooth=1 recovery=0
[ -z "$(recovery_files)" ] || fail "a freshly opened tooth left a recovery file: $(recovery_files)"
IFS=, read -r vx vy vw vh <<<"$(status_value view)"
cx=$((vx + vw / 2)); cy=$((vy + vh / 2))
xdotool mousemove --window "$wid" "$cx" $((vy + 40)); sleep 0.3
key a
wait_status 180 busy=0 landmarks=1 frame=1
key g
wait_status 400 busy=0 abutment=1
key 2
key f
key d
xdotool mousemove --window "$wid" "$cx" "$cy"; sleep 0.4
xdotool mousedown 1; sleep 0.3
for i in $(seq 1 30); do xdotool mousemove --window "$wid" $((cx + i)) $((cy - i / 2)); sleep 0.05; done
sleep 0.5
xdotool mouseup 1
wait_status 400 busy=0 dragging=0 modified=1
revision=$(status_value revision)
wait_status 60 "autosaved=$revision"   # the committed drag is in the recovery file
echo "designed and autosaved: $(cat "$status")"
[ "$(recovery_files | wc -l)" = 1 ] || fail "expected one recovery file, found: $(recovery_files)"
key ctrl+e
wait_status 120 busy=0 exports=1
wait_files "$work/export-a/crown.stl" "$work/export-a/abutment.stl" "$work/export-a/inner_crown.stl" \
  "$work/export-a/report.json"
sleep 0.5

# ---- 2. killed in the middle of the design --------------------------------------------------------------------
kill9
[ "$(recovery_files | wc -l)" = 1 ] || fail "after kill -9 expected one recovery file, found: $(recovery_files)"

# ---- 3. restart: the dialog, a click on Restore ---------------------------------------------------------------
start 2 "$work/export-b"
wait_status 120 busy=0 tooth=1 recovery=1
sleep 1
import -display "$DISPLAY" -window root "$work/restore-dialog.png" || fail "cannot take the dialog screenshot"
IFS=, read -r bx by bw bh <<<"$(status_value restore_button)"
python3 - "$bw" "$bh" <<'PY' || fail "the Restore button was not drawn (restore_button=$bx,$by,$bw,$bh)"
import sys
assert float(sys.argv[1]) > 20 and float(sys.argv[2]) > 5
PY
bx=${bx%.*}; by=${by%.*}; bw=${bw%.*}; bh=${bh%.*}
echo "dialog shown; Restore button at $bx,$by ${bw}x$bh"
xdotool mousemove --window "$wid" $((bx + bw / 2)) $((by + bh / 2)); sleep 0.4
xdotool mousedown 1; sleep 0.3; xdotool mouseup 1
wait_status 300 busy=0 recovery=0 abutment=1 modified=1
echo "restored: $(cat "$status")"
key ctrl+e
wait_status 120 busy=0 exports=1
wait_files "$work/export-b/crown.stl" "$work/export-b/abutment.stl" "$work/export-b/inner_crown.stl"
sleep 0.5
for f in crown.stl abutment.stl inner_crown.stl; do
  cmp -s "$work/export-a/$f" "$work/export-b/$f" || fail "the restored design differs from the one before the kill ($f)"
done
echo "the restored crown, abutment and inner crown equal the ones exported before the kill"
[ "$(recovery_files | wc -l)" = 1 ] || fail "after the restore expected one (the new) recovery file, found: $(recovery_files)"
case "$(recovery_files)" in *"autosave-$pid.json") ;; *) fail "the recovery file is not the new process's: $(recovery_files)" ;; esac

# ---- 4. killed again; this time Esc discards ------------------------------------------------------------------
kill9
# Another instance still running (this script's shell stands for it) has a newer autosave: it is that
# program's, not to be offered, claimed or discarded by this one.
live="$work/state/autosave-$$.json"
cp "$(recovery_files)" "$live"
touch "$live"
start 3 "$work/export-c"
wait_status 120 busy=0 tooth=1 recovery=1
key Escape
wait_status 60 busy=0 recovery=0
sleep 0.5
[ "$(recovery_files)" = "$live" ] || fail "Discard should leave only the running instance's autosave: $(recovery_files)"
rm -f "$live"
[ "$(status_value abutment)" = 0 ] || fail "after Discard the design should be the plain tooth: $(cat "$status")"
key ctrl+q
for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
kill -0 "$pid" 2>/dev/null && fail "the program did not quit on Ctrl+Q"
wait "$pid"; rc=$?
pid=""
[ $rc = 0 ] || fail "the program exited with $rc"
[ -z "$(recovery_files)" ] || fail "a clean quit left a recovery file: $(recovery_files)"
echo "discarded; clean quit left no recovery file"
echo "PASS"
