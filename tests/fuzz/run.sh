#!/usr/bin/env bash
# Runs libFuzzer targets: tests/fuzz/run.sh BINDIR SECONDS NAME...
# Each target first runs its seed corpus (tests/fuzz/corpus/NAME, read only)
# and the inputs it found before (build-fuzz/corpus/NAME, where new ones
# go), then fuzzes for SECONDS (0: until stopped) with its dictionary
# (tests/fuzz/dict/NAME.dict, where there is one). A crash, a leak, a UBSan
# report, a timeout (10 s an input) or running out of memory (2 GB) fails
# the target; the reproducer is build-fuzz/artifacts/NAME-*, and the line to
# replay it is printed. Exits non-zero when any target failed.
set -u
export LSAN_OPTIONS="suppressions=$(pwd)/tests/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export ASAN_OPTIONS="fast_unwind_on_malloc=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"   # leaks inside libraries built without frame pointers get whole stacks, so lsan.supp can name them
bin=$1 secs=$2; shift 2
failed=()
for name in "$@"; do
  t="$bin/fuzz_$name"
  [ -x "$t" ] || { echo "fuzz: no target $t (make fuzz-build)" >&2; failed+=("$name"); continue; }
  work=build-fuzz/corpus/$name art=build-fuzz/artifacts
  mkdir -p "$work" "$art"
  args=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536 -print_final_stats=1
        -artifact_prefix="$art/$name-")
  [ "$secs" -gt 0 ] && args+=(-max_total_time="$secs")
  [ -f "tests/fuzz/dict/$name.dict" ] && args+=(-dict="tests/fuzz/dict/$name.dict")
  log=build-fuzz/fuzz_$name.log
  echo "fuzz: $name for ${secs}s (log $log)"
  before=$(ls "$art" | grep -c "^$name-" || true)
  "$t" "${args[@]}" "$work" "tests/fuzz/corpus/$name" > "$log" 2>&1
  rc=$?
  stats=$(grep -E '^stat::number_of_executed_units|^stat::average_exec_per_sec|^stat::new_units_added' "$log" |
          sed 's/stat:://' | tr '\n' ' ')
  after=$(ls "$art" | grep -c "^$name-" || true)
  # a target that crashed could not remove its private folder (fuzz_common.h)
  for d in /dev/shm/shearbench-fuzz-* "${TMPDIR:-/tmp}"/shearbench-fuzz-*; do
    [ -d "$d" ] && ! kill -0 "${d##*-}" 2>/dev/null && rm -rf "$d"
  done
  if [ $rc -ne 0 ] || [ "$after" -gt "$before" ]; then
    echo "fuzz: $name FAILED (exit $rc): $(grep -m1 -E 'ERROR|runtime error|fuzz invariant|Timeout|out-of-memory' "$log")"
    for a in $(ls -t "$art" | grep "^$name-" | head -n $((after - before > 0 ? after - before : 1))); do
      echo "  reproducer: $art/$a   replay: $t $art/$a"
    done
    failed+=("$name")
  else
    echo "fuzz: $name ok: $stats"
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: ${#failed[@]} target(s) failed: ${failed[*]}"
  exit 1
fi
echo "fuzz: all ${#@} targets ok"
