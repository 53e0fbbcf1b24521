# Sourced by the GUI end-to-end scripts: what every one of them sets up before it drives the program.
#
#   gui_test_init NAME TOOL...   sets build, src (absolute; from CROWNLINK_BUILD_DIR / CROWNLINK_SOURCE_DIR,
#                                which ctest sets), app (the crownlink program), work (a fresh folder
#                                crownlink-NAME.XXXXXX) and pid (empty: the caller stores the program's);
#                                traps EXIT to kill $pid (with $GUI_TEST_KILL_SIGNAL, default TERM), stop
#                                Xvfb and remove the work folder (kept with GUI_TEST_KEEP=1); fails without
#                                the program; exits 77 (skip) when a TOOL is missing or no X server starts
#                                (tests/e2e/lib/xvfb.sh, whose helpers are then available)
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
  pid=""
  trap gui_test_cleanup EXIT
  [ -x "$app" ] || fail "no program at $app"
  for tool in "$@"; do
    command -v "$tool" >/dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
  done
  xvfb_start "$work" || { echo "SKIP: no X server could be started"; exit 77; }
}
