# Sourced by the GUI end-to-end scripts: what every one of them sets up before it drives the program.
#
#   gui_test_init NAME TOOL...   sets build, src (absolute; from CROWNLINK_BUILD_DIR / CROWNLINK_SOURCE_DIR,
#                                which ctest sets), app (the crownlink program), work (a fresh folder
#                                crownlink-NAME.XXXXXX), status ($work/status.txt, the --status-file) and
#                                pid (empty until gui_launch);
#                                traps EXIT to kill $pid (with $GUI_TEST_KILL_SIGNAL, default TERM), stop
#                                Xvfb and remove the work folder (kept with GUI_TEST_KEEP=1); fails without
#                                the program; exits 77 (skip) when a TOOL is missing or no X server starts
#                                (tests/e2e/lib/xvfb.sh, whose helpers are then available)
#   gui_launch LOG ARG...        starts the program with ARG... --status-file $status --size 1280x800, its
#                                output in $work/LOG, sets pid and wid (its window, focused; fails when
#                                none appears); the caller then waits for the state it needs (wait_status)
#   fail MESSAGE                 prints FAIL: MESSAGE and every $work/app*.log, exits 1
gui_test_lib_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=xvfb.sh
. "$gui_test_lib_dir/xvfb.sh"

fail() {
  echo "FAIL: $*" >&2
  local log
  for log in "$work"/app*.log; do [ -f "$log" ] && sed "s|^|  $(basename "$log" .log): |" "$log" >&2; done
  exit 1
}

gui_test_cleanup() {
  [ -n "$pid" ] && kill "-${GUI_TEST_KILL_SIGNAL:-TERM}" "$pid" 2>/dev/null
  xvfb_stop
  if [ "${GUI_TEST_KEEP:-0}" = 1 ]; then echo "work folder kept: $work"; else rm -rf "$work"; fi
}

gui_test_init() {
  local name=$1 tool
  shift
  build=$(cd "${CROWNLINK_BUILD_DIR:-build}" 2>/dev/null && pwd) || { echo "FAIL: no build folder"; exit 1; }
  src=$(cd "${CROWNLINK_SOURCE_DIR:-.}" && pwd)
  app="$build/crownlink"
  work=$(mktemp -d "${TMPDIR:-/tmp}/crownlink-$name.XXXXXX")
  status="$work/status.txt"
  pid=""
  trap gui_test_cleanup EXIT
  [ -x "$app" ] || fail "no program at $app"
  for tool in "$@"; do
    command -v "$tool" >/dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
  done
  xvfb_start "$work" || { echo "SKIP: no X server could be started"; exit 77; }
}

gui_launch() {
  local log=$1
  shift
  "$app" "$@" --status-file "$status" --size 1280x800 >"$work/$log" 2>&1 &
  pid=$!
  wid=$(find_window '^CrownLink$')
  [ -n "$wid" ] || fail "no CrownLink window appeared ($log)"
  xdotool windowfocus "$wid" 2>/dev/null
}
