#!/usr/bin/env bash
# Runs libFuzzer targets: tests/fuzz/run.sh BINDIR SECONDS NAME...
# Each target first runs its seed corpus (tests/fuzz/corpus/NAME, read only)
# and the inputs it found before (build-fuzz/corpus/NAME, where new ones
# go), then fuzzes for SECONDS (0: until stopped) with its dictionary
# (tests/fuzz/dict/NAME.dict, where there is one). A crash, a leak, a UBSan
# report, a timeout (25 s an input: one input takes under a second here) or running out of memory (2 GB) fails
# the target; the reproducer is build-fuzz/artifacts/NAME-*, and the line to
# replay it is printed. Targets run FUZZ_JOBS at a time (default: the CPUs).
# Exits non-zero when any target failed.
set -u
export LSAN_OPTIONS="suppressions=$(pwd)/tests/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# targets that call into OpenImageIO (built without frame pointers) unwind
# allocations the slow way, so a leak inside it has a whole stack for
# lsan.supp to name (and their inputs are slower)
slow_unwind="stack"
bin=$1 secs=$2; shift 2
jobs=${FUZZ_JOBS:-$(nproc)}
art=build-fuzz/artifacts
mkdir -p "$art" build-fuzz/status

one() {   # one target; its verdict goes to build-fuzz/status/NAME
  local name=$1 t="$bin/fuzz_$1" work=build-fuzz/corpus/$1 log=build-fuzz/fuzz_$1.log st=build-fuzz/status/$1
  if [ ! -x "$t" ]; then
    echo "fuzz: $name FAILED: no target $t (make fuzz-build)" > "$st"
    return
  fi
  mkdir -p "$work"
  local args=(-timeout=25 -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536 -print_final_stats=1
              -artifact_prefix="$art/$name-")
  [ "$secs" -gt 0 ] && args+=(-max_total_time="$secs")
  [ -f "tests/fuzz/dict/$name.dict" ] && args+=(-dict="tests/fuzz/dict/$name.dict")
  local before after rc stats
  # findings: crash-, leak-, timeout-, oom- artifacts (slow-unit- ones are notes)
  local found="^$name-(crash|leak|timeout|oom)-"
  before=$(ls "$art" | grep -cE "$found" || true)
  local asan=${ASAN_OPTIONS:-}
  case " $slow_unwind " in *" $name "*) asan="fast_unwind_on_malloc=0${asan:+:$asan}" ;; esac
  ASAN_OPTIONS=$asan "$t" "${args[@]}" "$work" "tests/fuzz/corpus/$name" > "$log" 2>&1
  rc=$?
  after=$(ls "$art" | grep -cE "$found" || true)
  stats=$(grep -E '^stat::number_of_executed_units|^stat::average_exec_per_sec|^stat::new_units_added' "$log" |
          sed 's/stat:://' | tr -s ' ' | tr '\n' ' ')
  if [ $rc -ne 0 ] || [ "$after" -gt "$before" ]; then
    {
      echo "fuzz: $name FAILED (exit $rc, log $log): $(grep -m1 -E 'ERROR|runtime error|fuzz invariant|Timeout|out-of-memory' "$log")"
      for a in $(ls -t "$art" | grep -E "$found" | head -n $((after - before > 0 ? after - before : 1))); do
        echo "  reproducer: $art/$a   replay: $t $art/$a"
      done
    } > "$st"
  else
    echo "fuzz: $name ok: $stats" > "$st"
  fi
}

for name in "$@"; do
  rm -f "build-fuzz/status/$name"
  echo "fuzz: $name for ${secs}s (log build-fuzz/fuzz_$name.log)"
  one "$name" &
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
done
wait
# a target that crashed could not remove its private folder (fuzz_common.h)
for d in /dev/shm/shearbench-fuzz-* "${TMPDIR:-/tmp}"/shearbench-fuzz-*; do
  [ -d "$d" ] && ! kill -0 "${d##*-}" 2>/dev/null && rm -rf "$d"
done
failed=()
for name in "$@"; do
  cat "build-fuzz/status/$name" 2>/dev/null || echo "fuzz: $name FAILED: no verdict"
  grep -q "^fuzz: $name ok:" "build-fuzz/status/$name" 2>/dev/null || failed+=("$name")
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: ${#failed[@]} target(s) failed: ${failed[*]}"
  exit 1
fi
echo "fuzz: all $# targets ok"
