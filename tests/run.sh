#!/usr/bin/env bash
# tests/run.sh PROGRAM... — runs the test programs one by one and prints the
# closing line "tests: N passed, N failed, N skipped"; exits non-zero on any
# failure.
#
# Each program runs
#   - in a folder of its own: HOME, XDG_CONFIG_HOME and XDG_CACHE_HOME point
#     into a fresh temporary folder (removed afterwards), so no test reads or
#     writes the user's configuration (calibrations, tuned chunks, probes) or
#     caches (no test needs a cached dataset: those that cache make their own);
#   - under a timeout: SW_TEST_TIMEOUT seconds (default 300), then killed
#     and counted as failed;
#   - watched: a program that writes into the user's own folders
#     ($XDG_CONFIG_HOME or ~/.config, $XDG_CACHE_HOME or ~/.cache) fails the
#     suite. As root (CI, containers) each program runs in a private mount
#     namespace where those folders are empty tmpfs mounts: what a program
#     writes there is caught exactly and never reaches the user. Otherwise
#     (or for a folder that holds the suite itself) their shearbench
#     subfolders are compared before and after each program (then another
#     process writing them at the same time would be blamed too);
#     SW_TEST_NO_NAMESPACE=1 asks for that fallback.
# Per program it prints its cmocka output, then one line: passed, failed,
# skipped, seconds. A skip is counted apart from passes and printed with its
# reason (SW_SKIP in tests/sw_test.h prints "sw-skip TEST: reason"; a bare
# cmocka skip() shows "no reason given").
set -u
timeout_s=${SW_TEST_TIMEOUT:-300}
real_home=${HOME:-/nonexistent}
real_cfg=${XDG_CONFIG_HOME:-$real_home/.config}
real_cache=${XDG_CACHE_HOME:-$real_home/.cache}
root=$(mktemp -d "${TMPDIR:-/tmp}/shearbench-tests.XXXXXX") || exit 1
trap 'rm -rf "$root"' EXIT

# microseconds since the epoch (bash's own clock: no bc, no awk)
now_us() { local t=${EPOCHREALTIME/./}; echo "${t/,/}"; }
secs_since() { local d=$(( $(now_us) - $1 )); printf '%d.%d' $((d / 1000000)) $(((d / 100000) % 10)); }

use_ns=0
if [ "$(id -u)" = 0 ] && command -v unshare >/dev/null && command -v mount >/dev/null &&
   unshare -m --propagation private true 2>/dev/null; then
  use_ns=1
fi
[ "${SW_TEST_NO_NAMESPACE:-}" = 1 ] && use_ns=0   # the fallback, on purpose (tests/test_runner.c)
# The user's folders a program must not touch (those that exist): hidden
# behind a tmpfs in the namespace, unless that would also hide what the
# suite itself needs (this folder, the temporary folders, the programs).
inside() { case "$(realpath -m -- "$1")/" in "$(realpath -m -- "$2")"/*) return 0 ;; esac; return 1; }
hidden=(); watched=()
for d in "$real_cfg" "$real_cache"; do
  [ -d "$d" ] || continue
  ok=$use_ns
  for x in "$root" "$PWD" "$@"; do inside "$x" "$d" && ok=0; done
  if [ $ok = 1 ]; then hidden+=("$d"); else watched+=("$d"); fi
done

# Runs "$@" (a program under timeout) with the watched folders hidden behind
# empty tmpfs mounts; prints "sw-userdir-write: PATH" for anything written
# into them, and exits with the program's status.
ns_body='
  n=$1; dirs=("${@:2:$n}"); shift $((n + 1))
  declare -A skels
  for d in "${dirs[@]}"; do
    # the same folders (three levels), none of their files: a program that
    # writes there finds the folder it expects, and is caught
    skel=$(cd "$d" && find . -mindepth 1 -maxdepth 3 -type d 2>/dev/null | sort)
    mount -t tmpfs -o size=64m,mode=755 sw-test-guard "$d" || exit 97
    (cd "$d" && printf "%s\n" "$skel" | sed "/^$/d" | xargs -r -d "\n" mkdir -p)
    skels[$d]=$skel
  done
  "$@"; rc=$?
  for d in "${dirs[@]}"; do
    skel=${skels[$d]}
    { (cd "$d" && find . -mindepth 1 ! -type d | sort)
      comm -13 <(printf "%s\n" "$skel" | sed "/^$/d") <(cd "$d" && find . -mindepth 1 -maxdepth 3 -type d | sort)
    } 2>/dev/null | head -n 5 | sed "s|^\.|sw-userdir-write: $d|"
  done
  exit $rc'

snapshot() {
  [ ${#watched[@]} -gt 0 ] || return 0
  # only the suite's own subfolders: other programs write the rest anytime
  find "${watched[@]}" -path '*/shearbench*' -printf '%p %s %T@\n' 2>/dev/null | sort
}

passed=0; failed=0; skipped=0; broken=(); wrote=()
t_all=$(now_us)
for t in "$@"; do
  name=$(basename "$t")
  home="$root/$name"
  mkdir -p "$home/config" "$home/cache" "$home/tmp"
  envs=(HOME="$home" XDG_CONFIG_HOME="$home/config" XDG_CACHE_HOME="$home/cache" TMPDIR="$home/tmp")
  before=$(snapshot)
  t0=$(now_us)
  if [ ${#hidden[@]} -gt 0 ]; then
    out=$(env "${envs[@]}" unshare -m --propagation private bash -c "$ns_body" sw-test ${#hidden[@]} \
          "${hidden[@]}" timeout -k 5 "$timeout_s" "$t" 2>&1); rc=$?
  else
    out=$(env "${envs[@]}" timeout -k 5 "$timeout_s" "$t" 2>&1); rc=$?
  fi
  secs=$(secs_since "$t0")
  userdir=$(printf '%s\n' "$out" | sed -n 's/^sw-userdir-write: //p')
  after=$(snapshot)
  [ "$before" = "$after" ] || userdir+=$'\n'$(diff <(printf '%s\n' "$before") <(printf '%s\n' "$after") \
                                             | sed -n 's/^[<>] \([^ ]*\) .*/\1/p' | sort -u | head -n 5)
  printf '%s\n' "$out" | grep -v '^sw-userdir-write: '
  line=$(printf '%s\n' "$out" | grep -E '^suite [^:]+: [0-9]+ tests, [0-9]+ failed$' | tail -n1)
  # cmocka prints "[  SKIPPED ] NAME" when a test skips and again in its
  # closing list (after "[  SKIPPED ] N test(s), listed below:")
  skips=$(printf '%s\n' "$out" | sed -n 's/^\[  SKIPPED \] \([A-Za-z_][A-Za-z0-9_]*\)$/\1/p' | sort -u)
  s=0
  for k in $skips; do
    s=$((s + 1))
    why=$(printf '%s\n' "$out" | sed -n "s/^sw-skip $k: //p" | head -n1)
    echo "  skipped: $name $k: ${why:-no reason given}"
  done
  if [ -n "$userdir" ]; then
    echo "  FAILED: $name wrote into the user's folders (tests must use their own HOME / XDG folders):"
    printf '%s\n' "$userdir" | sed '/^$/d; s/^/    /'
    wrote+=("$name")
    failed=$((failed + 1))
  fi
  if [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; then
    echo "  FAILED: $name timed out after $timeout_s s (SW_TEST_TIMEOUT)"
    broken+=("$name"); failed=$((failed + 1))
    continue
  fi
  if [ -z "$line" ]; then
    echo "test program $t ended without a summary (exit $rc)"
    broken+=("$name"); failed=$((failed + 1)); continue
  fi
  n=$(sed -E 's/.*: ([0-9]+) tests, ([0-9]+) failed/\1/' <<<"$line")
  f=$(sed -E 's/.*: ([0-9]+) tests, ([0-9]+) failed/\2/' <<<"$line")
  p=$((n - f - s)); [ $p -lt 0 ] && p=0
  passed=$((passed + p)); failed=$((failed + f)); skipped=$((skipped + s))
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then broken+=("$name"); failed=$((failed + 1)); fi
  printf '  %s: %d passed, %d failed, %d skipped, %s s\n' "$name" "$p" "$f" "$s" "$secs"
done
[ ${#broken[@]} -gt 0 ] && echo "broken test programs: ${broken[*]}"
[ ${#wrote[@]} -gt 0 ] && echo "test programs that wrote into the user's folders: ${wrote[*]}"
echo "all test programs: $(secs_since "$t_all") s"
echo "tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
