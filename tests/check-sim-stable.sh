#!/usr/bin/env bash
# tests/check-sim-stable.sh [--update] [--keep DIR] [--jobs N] BIN —
# `make check-sim-stable`: the simulator's numbers are exactly those stored.
#
# Runs `BIN sim` on a fixed set of cases (every machine description, old and
# new, P = 1, 4 and 32, mri-brain-128 and -256 over a few frames, one-pass
# working-set sweeps, a cache override) and compares, per case, the SHA-256
# of its text output and of its JSON record with those in
# tests/sim-stable.sums. What describes the host and the build, not the
# simulation, is taken out first: the `build:` line, the host timing and
# state part of the `host:` line (its image checksum stays), the record's
# temporary path, and in the record
# host, host_load, time and sim.host_s / host_cpu_s / refs_per_cpu_s.
# Everything else (references, misses by class, where they were served,
# simulated times, protocol counts, the sweep, per-thread counts, the image)
# must be byte-for-byte the same.
#
# The sums are those of the default build (`make`: -O2 -march=native) on the
# development VM's CPU: the traced kernels' references depend on the
# instruction set the renderer was compiled for (an ARCH= build counts
# 25.8 M references where the default counts 29.7 M for sim-dsm, old, P = 32,
# 10 mri-brain-256 frames; the images are the same), so another build or
# another host's -march=native may need its own --update from a trusted
# commit first.
#
# It fails (exit 1) naming each case whose output differs (or that failed to
# run); --keep DIR leaves the normalized outputs there to diff against a
# build that still matches. --update rewrites the sums: only for a change
# that is meant to change the simulated numbers (say so in the commit).
set -u
here=$(cd "$(dirname "$0")" && pwd)
sums=$here/sim-stable.sums
update=0 keep= jobs=2
while [ $# -gt 1 ]; do
  case $1 in
    --update) update=1; shift ;;
    --keep) keep=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    *) break ;;
  esac
done
[ $# -eq 1 ] || { echo "usage: tests/check-sim-stable.sh [--update] [--keep DIR] [--jobs N] BIN" >&2; exit 2; }
bin=$1
[ -x "$bin" ] || { echo "check-sim-stable: '$bin' is not an executable" >&2; exit 2; }
command -v jq >/dev/null || { echo "check-sim-stable: needs jq" >&2; exit 2; }

# One case a line: a name, then the sim arguments.
cases() {
  local m v p
  for m in sim-dsm dash challenge origin2000 svm; do
    for v in old new; do
      for p in 1 4 32; do
        echo "$m-$v-p$p-128 --machine $m --variant $v --procs $p --dataset mri-brain-128 --frames 3"
      done
      for p in 4 32; do
        echo "$m-$v-p$p-256 --machine $m --variant $v --procs $p --dataset mri-brain-256 --frames 2"
      done
    done
  done
  echo "sweep-sim-dsm-new-p32-256 --machine sim-dsm --variant new --procs 32 --dataset mri-brain-256 --frames 3 --sweep-cache 1K..16M"
  echo "sweep-sim-dsm-old-p4-128 --machine sim-dsm --variant old --procs 4 --dataset mri-brain-128 --frames 3 --sweep-cache 1K..16M"
  echo "sweep-svm-new-p32-128 --machine svm --variant new --procs 32 --dataset mri-brain-128 --frames 3 --sweep-cache 1K..4M"
  echo "sweep-dash-old-p1-128 --machine dash --variant old --procs 1 --dataset mri-brain-128 --frames 2 --sweep-cache 1K..1M --sweep-assoc 2"
  echo "override-origin2000-new-p4-128 --machine origin2000 --variant new --procs 4 --dataset mri-brain-128 --frames 2 --cache-size 64K --assoc 2 --line 32 --quantum 500"
}

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

# run_case NAME ARGS...: NAME.txt and NAME.json (normalized), or NAME.fail
run_case() {
  local name=$1; shift
  local o=$out/$name
  if ! "$bin" sim "$@" --json "$o.raw.json" > "$o.raw.txt" 2> "$o.err"; then
    echo "exit $?" > "$o.fail"; return
  fi
  grep -v '^build: ' "$o.raw.txt" | sed -E -e 's/^host: .*; (image checksum [0-9a-f]+)$/host: \1/' -e 's|^record: .*|record: (path)|' > "$o.txt"
  jq -S 'del(.host, .host_load, .time, .sim.host_s, .sim.host_cpu_s, .sim.refs_per_cpu_s)' \
    "$o.raw.json" > "$o.json" || echo "bad JSON" > "$o.fail"
  rm -f "$o.raw.txt" "$o.raw.json"
}
export -f run_case
export bin out
cases | xargs -P "$jobs" -L 1 bash -c 'run_case "$@"' _

got=$out/sums
status=0
while read -r name _; do
  if [ -e "$out/$name.fail" ]; then
    echo "check-sim-stable: $name: sim failed ($(cat "$out/$name.fail")): $(head -c 300 "$out/$name.err")"
    status=1; continue
  fi
  echo "$name $(sha256sum < "$out/$name.txt" | cut -c1-64) $(sha256sum < "$out/$name.json" | cut -c1-64)"
done < <(cases) > "$got"
[ -n "$keep" ] && { mkdir -p "$keep" && cp "$out"/*.txt "$out"/*.json "$got" "$keep"/; }
[ $status -eq 0 ] || exit 1
n=$(wc -l < "$got")
if [ $update -eq 1 ]; then
  cp "$got" "$sums"; echo "check-sim-stable: $n cases written to $sums"; exit 0
fi
[ -e "$sums" ] || { echo "check-sim-stable: no $sums (run with --update on a build you trust)" >&2; exit 2; }
bad=0
while read -r name txt json; do
  want=$(grep "^$name " "$sums") || { echo "check-sim-stable: $name: no stored sums"; bad=$((bad + 1)); continue; }
  read -r _ wtxt wjson <<< "$want"
  [ "$txt" = "$wtxt" ] || { echo "check-sim-stable: $name: text output differs"; bad=$((bad + 1)); }
  [ "$json" = "$wjson" ] || { echo "check-sim-stable: $name: JSON record differs"; bad=$((bad + 1)); }
done < "$got"
[ "$(wc -l < "$sums")" -eq "$n" ] || { echo "check-sim-stable: $sums holds $(wc -l < "$sums") cases, the script runs $n"; bad=$((bad + 1)); }
if [ $bad -gt 0 ]; then echo "check-sim-stable: $bad differences in $n cases"; exit 1; fi
echo "check-sim-stable: $n cases, text and JSON identical to the stored sums"
