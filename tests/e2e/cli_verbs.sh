#!/usr/bin/env bash
# crownlink-cli's verbs: help on stdout (exit 0), no verb or an unknown one on stderr (exit 2, nothing on
# stdout); every verb the help lists answers (its own usage errors are the per-verb scripts').
# Env: CROWNLINK_BUILD_DIR (holds crownlink-cli). Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"
cli="${CROWNLINK_BUILD_DIR:-}/crownlink-cli"
cli_test_need "$cli"

verbs="bench design frame info"
for arg in help --help -h; do
  "$cli" "$arg" > "$WORK/out" 2> "$WORK/err"
  rc=$?
  [[ $rc -eq 0 ]] || fail "crownlink-cli $arg: exit $rc, expected 0"
  [[ ! -s "$WORK/err" ]] || fail "crownlink-cli $arg wrote to stderr: $(cat "$WORK/err")"
  head -1 "$WORK/out" | grep -qx "usage: crownlink-cli VERB \[ARGS\]" || fail "crownlink-cli $arg: no usage line"
  listed=$(grep -E '^  [a-z]+ ' "$WORK/out" | awk '{print $1}' | tr '\n' ' ')
  [[ "$listed" == "$verbs " ]] || fail "crownlink-cli $arg lists '$listed', expected '$verbs ' (sorted)"
  grep -q "exit codes: 0 ok, 2 bad input or parameters, 3 thickness out of range, 1 anything else" "$WORK/out" ||
    fail "crownlink-cli $arg does not give the exit codes"
done
cp "$WORK/out" "$WORK/help"

"$cli" > "$WORK/out" 2> "$WORK/err"
rc=$?
[[ $rc -eq 2 ]] || fail "no verb: exit $rc, expected 2"
[[ ! -s "$WORK/out" ]] || fail "no verb: something on stdout"
cmp -s "$WORK/err" "$WORK/help" || fail "no verb: stderr is not the help"

"$cli" desing x.stl > "$WORK/out" 2> "$WORK/err"
rc=$?
[[ $rc -eq 2 ]] || fail "an unknown verb: exit $rc, expected 2"
[[ ! -s "$WORK/out" ]] || fail "an unknown verb: something on stdout"
[[ "$(cat "$WORK/err")" == "crownlink-cli: unknown verb 'desing' (try crownlink-cli help)" ]] ||
  fail "an unknown verb: $(cat "$WORK/err")"

# Each listed verb runs: without arguments the three that need a FILE say so (exit 2, one line that
# names the verb); bench needs none, so it is asked for an option it does not have.
for verb in design frame info; do
  "$cli" "$verb" > "$WORK/out" 2> "$WORK/err"
  rc=$?
  [[ $rc -eq 2 ]] || fail "$verb without arguments: exit $rc, expected 2"
  [[ $(wc -l < "$WORK/err") -eq 1 ]] || fail "$verb without arguments: not one line: $(cat "$WORK/err")"
  grep -q "^crownlink-cli $verb: " "$WORK/err" || fail "$verb without arguments: $(cat "$WORK/err")"
  [[ ! -s "$WORK/out" ]] || fail "$verb without arguments: something on stdout"
done
"$cli" bench --no-such-option > "$WORK/out" 2> "$WORK/err"
rc=$?
[[ $rc -eq 2 ]] || fail "bench --no-such-option: exit $rc, expected 2"
grep -q "^crownlink-cli bench: " "$WORK/err" || fail "bench --no-such-option: $(cat "$WORK/err")"

cli_test_end "cli_verbs: all checks passed"
