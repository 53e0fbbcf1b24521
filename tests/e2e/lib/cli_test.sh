# Sourced by the end-to-end scripts of the command-line programs: the set-up and ending they share.
#
#   cli_test_need PROGRAM   skips the script (exit 77) unless PROGRAM is an executable file
#   WORK                    a temporary folder, removed when the script exits
#   fail MESSAGE            prints "FAIL: MESSAGE" and counts it in $failures; with CLI_TEST_FAIL_FAST=1
#                           set before sourcing, exits 1 at once (for scripts whose later steps need the
#                           earlier ones' files)
#   cli_test_end MESSAGE    exits 1 after any failure (saying how many), else prints MESSAGE and exits 0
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
