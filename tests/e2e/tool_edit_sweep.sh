#!/usr/bin/env bash
# End-to-end test of `crownlink-edit-sweep` (tools/edit_sweep): on the bundled molar it sums 16 states
# (the generated abutment and 15 single edits) with no crown vertex too thin; a file it cannot read
# exits 2 with one line naming it, after the good files' lines; no arguments exit 2 with the usage.
# Env: CROWNLINK_BUILD_DIR (holds crownlink-edit-sweep), CROWNLINK_SOURCE_DIR. Exit 77 = skip.
source "$(dirname "$0")/lib/cli_test.sh"

TOOL="${CROWNLINK_BUILD_DIR:-}/crownlink-edit-sweep"
cli_test_need "$TOOL"
MOLAR="${CROWNLINK_SOURCE_DIR:-}/assets/teeth/molar-16.stl"
if [[ ! -f "$MOLAR" ]]; then
  echo "skip: $MOLAR not generated yet"
  exit 77
fi

cli_test_tool_reads "$TOOL" "$MOLAR"
line="$(grep -F "$MOLAR" "$WORK/out")"
[[ -n "$line" ]] || fail "no line for the molar: $(cat "$WORK/out")"
[[ "$line" == *"16 states"* ]] || fail "the molar's line does not count 16 states: $line"
thin="$(sed -n 's/.*too thin *\([0-9]*\).*/\1/p' <<<"$line")"
thick="$(sed -n 's/.*too thick *\([0-9]*\).*/\1/p' <<<"$line")"
[[ "$thin" == "0" ]] || fail "the molar has crown vertices too thin: '$thin' ($line)"
[[ -n "$thick" && "$thick" -gt 0 ]] || fail "no too-thick count: $line"
grep -q "^total" "$WORK/out" || fail "no total line for two files: $(cat "$WORK/out")"

cli_test_tool_usage "$TOOL" crownlink-edit-sweep

cli_test_end "ok: the molar's 16 states ($thick too thick, none too thin), a missing file and no arguments"
