# Sourced by the end-to-end scripts of the command-line programs: the set-up and ending they share.
#
#   cli_test_need PROGRAM   skips the script (exit 77) unless PROGRAM is an executable file
#   WORK                    a temporary folder, removed when the script exits
#   fail MESSAGE            prints "FAIL: MESSAGE" and counts it in $failures; with CLI_TEST_FAIL_FAST=1
#                           set before sourcing, exits 1 at once (for scripts whose later steps need the
#                           earlier ones' files)
#   cli_test_end MESSAGE    exits 1 after any failure (saying how many), else prints MESSAGE and exits 0
#   cli_test_tool_reads TOOL GOOD
#                           runs TOOL GOOD $WORK/missing.stl: exit 2 and one line on stderr naming the
#                           missing file; GOOD's report is left in $WORK/out (for the caller's checks)
#   cli_test_tool_usage TOOL NAME
#                           runs TOOL with no arguments: exit 2, "usage: NAME" on stderr, nothing on stdout
set -u

cli_test_need() {
  if [[ ! -x "$1" ]]; then
    echo "skip: $1 not built"
    exit 77
  fi
}

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
  [[ "${CLI_TEST_FAIL_FAST:-0}" == 1 ]] && exit 1
  return 0
}

cli_test_end() {
  if [[ $failures -gt 0 ]]; then
    echo "$failures failure(s)"
    exit 1
  fi
  echo "$1"
  exit 0
}

cli_test_tool_reads() {
  "$1" "$2" "$WORK/missing.stl" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  [[ $rc -eq 2 ]] || fail "a missing file: exit $rc (expected 2)"
  [[ $(wc -l <"$WORK/err") -eq 1 ]] || fail "a missing file: expected one line on stderr, got: $(cat "$WORK/err")"
  grep -q "missing.stl" "$WORK/err" || fail "the error does not name the file: $(cat "$WORK/err")"
}

cli_test_tool_usage() {
  "$1" >"$WORK/usage.out" 2>"$WORK/usage.err"
  local rc=$?
  [[ $rc -eq 2 ]] || fail "no arguments: exit $rc (expected 2)"
  grep -q "usage: $2" "$WORK/usage.err" || fail "no usage line: $(cat "$WORK/usage.err")"
  [[ ! -s "$WORK/usage.out" ]] || fail "no arguments: something on stdout"
}
