#!/usr/bin/env bash
# End-to-end test of the start-up CPU check (src/startup/simd_guard.cpp) on emulated CPUs (qemu-user).
# An AVX2 build (CROWNLINK_HOST_SIMD=ON on an AVX2 host) on a CPU without AVX2: each program exits 1
# with one line on stderr that names the fix, and nothing on stdout (without the check it died of
# "Illegal instruction", exit 132). On an emulated CPU with AVX2 it runs as natively. A portable build
# ("baseline", CROWNLINK_HOST_SIMD=OFF) runs on the CPU without AVX2 and prints what it prints natively.
# Env: CROWNLINK_BUILD_DIR, CROWNLINK_SOURCE_DIR, CROWNLINK_SIMD ("avx2" | "baseline", the build's
# CROWNLINK_SIMD_NAME), CROWNLINK_SANITIZED (1 = an ASan/UBSan build: skipped). Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"

BUILD="${CROWNLINK_BUILD_DIR:-}"
CLI="$BUILD/crownlink-cli"
cli_test_need "$CLI"
MOLAR="${CROWNLINK_SOURCE_DIR:-}/assets/teeth/molar-16.stl"
[[ -f "$MOLAR" ]] || fail "the bundled molar $MOLAR is missing"
if [[ "$(uname -m)" != x86_64 ]]; then
  echo "skip: the check is for x86-64 builds (this is $(uname -m))"
  exit 77
fi
if [[ "${CROWNLINK_SANITIZED:-0}" == 1 ]]; then
  # AddressSanitizer's shadow memory does not fit in qemu-user's guest address space (qemu is killed).
  echo "skip: a sanitizer build cannot run under qemu-user (the normal build's run checks the start-up check)"
  exit 77
fi
QEMU="$(command -v qemu-x86_64)" || {
  echo "skip: qemu-x86_64 not found (Debian package qemu-user; scripts/test installs it)"
  exit 77
}
ulimit -c 0        # qemu writes a core file for a target that dies of a signal
ulimit -v 8388608  # 8 GB of address space: an emulated program that runs away fails instead of the machine

OLD_CPU=Nehalem  # x86-64 up to SSE4.2: no AVX, no AVX2
NEW_CPU=max      # everything qemu emulates, AVX2 included

# run CPU PROGRAM ARGS...: the program on the emulated CPU; stdout in $WORK/out, stderr in $WORK/err, rc in $rc.
run() {
  local cpu="$1"
  shift
  "$QEMU" -cpu "$cpu" "$@" >"$WORK/out" 2>"$WORK/err"
  rc=$?
}

# The native run first: what every emulated run that runs must print.
"$CLI" info "$MOLAR" >"$WORK/native" 2>&1 || fail "crownlink-cli info exited $? natively"
grep -q "vertices: *12958" "$WORK/native" || fail "crownlink-cli info printed no vertex count: $(head -c 300 "$WORK/native")"

run "$NEW_CPU" "$CLI" info "$MOLAR"
[[ $rc -eq 0 ]] || fail "on the $NEW_CPU CPU crownlink-cli info exited $rc: $(head -c 300 "$WORK/err")"
cmp -s "$WORK/out" "$WORK/native" || fail "on the $NEW_CPU CPU crownlink-cli info printed something else than natively"

# The programs to check: the CLI on a real job; the GUI and the benchmark only print their usage.
programs=("$CLI info $MOLAR")
[[ -x "$BUILD/crownlink" ]] && programs+=("$BUILD/crownlink --help")
[[ -x "$BUILD/tests/crownlink-bench" ]] && programs+=("$BUILD/tests/crownlink-bench --help")

case "${CROWNLINK_SIMD:-}" in
  avx2)
    for p in "${programs[@]}"; do
      read -r -a cmd <<<"$p"
      name="$(basename "${cmd[0]}")"
      run "$OLD_CPU" "${cmd[@]}"
      [[ $rc -eq 1 ]] || fail "$name on the $OLD_CPU CPU exited $rc (expected 1): $(head -c 300 "$WORK/err")"
      [[ ! -s "$WORK/out" ]] || fail "$name on the $OLD_CPU CPU printed on stdout: $(head -c 300 "$WORK/out")"
      [[ $(wc -l <"$WORK/err") -eq 1 ]] || fail "$name on the $OLD_CPU CPU: stderr is not one line: $(cat "$WORK/err")"
      grep -q "^$name: this build of CrownLink uses AVX2 instructions" "$WORK/err" ||
        fail "$name on the $OLD_CPU CPU: stderr does not name the program and AVX2: $(cat "$WORK/err")"
      grep -q -- "-DCROWNLINK_HOST_SIMD=OFF" "$WORK/err" || fail "$name: the message does not name the portable build"
      run "$NEW_CPU" "${cmd[@]}"
      [[ $rc -eq 0 ]] || fail "$name on the $NEW_CPU CPU exited $rc: $(head -c 300 "$WORK/err")"
    done
    ;;
  baseline)
    run "$OLD_CPU" "$CLI" info "$MOLAR"
    [[ $rc -eq 0 ]] || fail "the portable build's crownlink-cli info exited $rc on the $OLD_CPU CPU: $(head -c 300 "$WORK/err")"
    cmp -s "$WORK/out" "$WORK/native" || fail "on the $OLD_CPU CPU crownlink-cli info printed something else than natively"
    ;;
  *)
    fail "CROWNLINK_SIMD is '${CROWNLINK_SIMD:-}' (expected avx2 or baseline: tests/CMakeLists.txt sets it)"
    ;;
esac

cli_test_end "ok: start-up CPU check (${CROWNLINK_SIMD:-?} build, ${#programs[@]} programs)"
