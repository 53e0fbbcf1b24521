# Sourced by the GUI end-to-end scripts and scripts/frame-figures: an X server of our own under Xvfb (so
# no other window steals the pointer), software OpenGL, and helpers to drive the program.
#
#   xvfb_start WORK [SCREEN]   starts Xvfb on a free display (SCREEN default 1400x900x24), exports DISPLAY,
#                              LIBGL_ALWAYS_SOFTWARE=1, XDG_CONFIG_HOME=WORK/config and
#                              CROWNLINK_STATE_DIR=WORK/state (no recovery offer from elsewhere); returns 77 when no
#                              server could be started (the caller exits 77: skip)
#   xvfb_stop                  stops it (call from the caller's EXIT trap)
#   find_window NAME           prints the id of the visible window named NAME (waits up to 20 s)
#   wait_status T K=V...       waits up to T s until the --status-file line "$status" has every K=V; needs
#                              $status and $pid (the program), calls the caller's fail() on timeout
#   status_value K             the value of K in "$status"
xvfb_pid=""

xvfb_start() {
  local work=$1 screen=${2:-1400x900x24} n
  local ours
  for n in $(seq 91 140); do
    [ -e "/tmp/.X$n-lock" ] && continue
    # -noreset: root window properties (e.g. RESOURCE_MANAGER for HiDPI) survive the clients that set them
    Xvfb ":$n" -screen 0 "$screen" -nolisten tcp -noreset >"$work/xvfb.log" 2>&1 &
    xvfb_pid=$!
    # The display is ours only when the lock file names our server: two tests started together can both
    # find :n free, and the loser's server lives a moment before it gives up (it then shared the
    # winner's display, and died with it: "X connection broken").
    ours=0
    for _ in $(seq 1 50); do
      kill -0 "$xvfb_pid" 2>/dev/null || break
      if [ "$(tr -d ' \n' <"/tmp/.X$n-lock" 2>/dev/null)" = "$xvfb_pid" ] &&
        { xdpyinfo -display ":$n" >/dev/null 2>&1 || [ -e "/tmp/.X11-unix/X$n" ]; }; then
        ours=1
        break
      fi
      sleep 0.1
    done
    if [ $ours = 1 ]; then
      export DISPLAY=":$n"
      break
    fi
    kill "$xvfb_pid" 2>/dev/null
    xvfb_pid=""
  done
  [ -n "$xvfb_pid" ] || return 77
  sleep 0.5
  export LIBGL_ALWAYS_SOFTWARE=1
  export XDG_CONFIG_HOME="$work/config"
  export CROWNLINK_STATE_DIR="$work/state"  # autosave/recovery files of this run only (src/app/recovery.h)
  return 0
}

xvfb_stop() {
  [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null
  xvfb_pid=""
}

find_window() {
  local wid=""
  for _ in $(seq 1 100); do
    wid=$(xdotool search --onlyvisible --name "$1" 2>/dev/null | head -1)
    [ -n "$wid" ] && break
    sleep 0.2
  done
  echo "$wid"
}

wait_status() {
  local timeout=$1; shift
  local deadline=$((SECONDS + timeout))
  while [ $SECONDS -lt $deadline ]; do
    kill -0 "$pid" 2>/dev/null || fail "the program exited early"
    if [ -f "$status" ]; then
      local line ok=1
      line=$(cat "$status")
      for kv in "$@"; do case " $line " in *" $kv "*) ;; *) ok=0 ;; esac; done
      [ $ok = 1 ] && return 0
    fi
    sleep 0.2
  done
  fail "timed out waiting for [$*]; status: $(cat "$status" 2>/dev/null)"
}

status_value() { tr ' ' '\n' <"$status" | sed -n "s/^$1=//p"; }
