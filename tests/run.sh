#!/usr/bin/env bash
# Runs every test program given, sums their cmocka results, prints the
# closing line "tests: N passed, N failed" and exits non-zero on any failure.
set -u
passed=0; failed=0; broken=()
for t in "$@"; do
  out=$("$t" 2>&1); rc=$?
  printf '%s\n' "$out"
  line=$(printf '%s\n' "$out" | grep -E '^suite [^:]+: [0-9]+ tests, [0-9]+ failed$' | tail -n1)
  if [ -z "$line" ]; then
    echo "test program $t ended without a summary (exit $rc)"; broken+=("$t"); failed=$((failed+1)); continue
  fi
  n=$(sed -E 's/.*: ([0-9]+) tests, ([0-9]+) failed/\1/' <<<"$line")
  f=$(sed -E 's/.*: ([0-9]+) tests, ([0-9]+) failed/\2/' <<<"$line")
  passed=$((passed + n - f)); failed=$((failed + f))
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then broken+=("$t"); failed=$((failed+1)); fi
done
[ ${#broken[@]} -gt 0 ] && echo "broken test programs: ${broken[*]}"
echo "tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
