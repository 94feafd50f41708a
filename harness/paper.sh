#!/bin/bash
# harness/paper.sh — what `make paper` runs: every paper-scale recipe
# (harness/matrices/paper-*.ini) into one results folder, then the report
# with the findings table (reports/paper.md lists the findings), published
# under reports/paper/.
#
#   harness/paper.sh BIN OUT PUBLISH JOBS
#
# One folder for all recipes: a cell that two recipes share (the same id)
# and a chunk tuning that two need (tuning.jsonl) are measured once. Every
# matrix runs with --resume and --jobs JOBS (simulated cells are
# deterministic: running two at once changes no number). An interrupted
# run continues where it stopped when run again with the same build (the
# build id in OUT/BUILD); a finished one (OUT/DONE), or one of another
# build, is moved to OUT.prev and started afresh.
#
# Time: the wall clock and the CPU time (user + system, children included)
# of each recipe and of the whole go to OUT/timing.txt and the terminal.
set -u
BIN=${1:?binary}
OUT=${2:?results folder}
PUB=${3:?publish folder}
JOBS=${4:-2}
# the order shares the most: the old/new cells of 12-14 are 4-6's, 7's,
# 16's and 4.4's; the sweeps (9-18) come last and take the tuned chunks
RECIPES="fig12-14 fig4-6 fig7 fig16 fig8-17 s44-steal fig19 fig20-22 fig15 s42-profiling s43-partition fig9-18
  fig9-18-heads"

die() { echo "paper: $*" >&2; exit 1; }
[ -x "$BIN" ] || die "no binary '$BIN' (make first)"
# "shearbench: commit C (dirty H), gcc ..., flags; build ID"
ver=$("$BIN" --version) || die "'$BIN --version' failed"
id=${ver##*; build }
commit=$(echo "$ver" | sed -n 's/^shearbench: commit \([^ ,]*\).*/\1/p')
case $ver in *"(dirty"*) dirty=1 ;; *) dirty=0 ;; esac
[ -n "$id" ] && [ "$id" != "$ver" ] || die "cannot read the build id from '$ver'"

if [ -d "$OUT" ] && { [ -f "$OUT/DONE" ] || [ "$(cat "$OUT/BUILD" 2>/dev/null)" != "$id" ]; }; then
  echo "paper: $OUT holds a finished run or another build's: moved to $OUT.prev"
  rm -rf "$OUT.prev" && mv "$OUT" "$OUT.prev" || die "cannot move $OUT aside"
fi
mkdir -p "$OUT" || die "cannot create $OUT"
if [ -f "$OUT/BUILD" ]; then
  echo "paper: resuming the run in $OUT (build $id)"
else
  echo "$id" > "$OUT/BUILD"
  : > "$OUT/timing.txt"
fi
[ "$dirty" = 0 ] || echo "paper: note: build $id is of a tree that differs from commit $commit (dirty)"

# CPU: user and system seconds of the finished children so far (bash
# `times`, run in this shell: in a pipe or $(...) it would count a
# subshell's children, none)
child_cpu() { times > "$OUT/.times" || return
  CPU=$(tail -n 1 "$OUT/.times" | awk '{ n = split($0, f, " "); s = 0
  for (i = 1; i <= n; i++) { split(f[i], a, "m"); s += a[1] * 60 + a[2] } printf "%.2f", s }'); }
for r in $RECIPES; do
  f=harness/matrices/paper-$r.ini
  [ -f "$f" ] || die "missing recipe $f"
  echo "== paper-$r"
  t0=$(date +%s.%N); child_cpu; c0=$CPU
  "$BIN" matrix "$f" --out "$OUT" --resume --jobs "$JOBS"
  rc=$?
  t1=$(date +%s.%N); child_cpu; c1=$CPU
  awk -v r="$r" -v w="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" -v c="$(awk -v a="$c0" -v b="$c1" 'BEGIN { print b - a }')" \
    'BEGIN { printf "paper-%s: wall %.0f s CPU %.0f s (user + system)\n", r, w, c }' | tee -a "$OUT/timing.txt"
  [ $rc = 0 ] || die "paper-$r stopped (exit $rc): run \`make paper\` again to resume"
done
touch "$OUT/DONE"

echo "== report"
"$BIN" report "$OUT/results.jsonl" --out "$OUT/report" > "$OUT/report.txt" || die "report failed"
awk '/^Findings of the paper/,0' "$OUT/report.txt"
awk '/^paper-/ { w += $3; c += $6 } END { printf "paper: all recipes: wall %.0f s, CPU %.0f s (user + system; with any interrupted runs of this build)\n", w, c }' \
  "$OUT/timing.txt" | tee -a "$OUT/timing.txt"

# what is published (small): the Markdown report, its CSV files and SVG
# plots, the timing, and the records without their per-frame, per-size and
# host detail (harness/paper-slim.jq; the evaluator needs none of it)
rm -rf "$PUB.tmp" && mkdir -p "$PUB.tmp/plots" || die "cannot create $PUB.tmp"
cp "$OUT/report/report.md" "$OUT"/report/*.csv "$OUT/timing.txt" "$PUB.tmp/" || die "cannot copy the report"
cp "$OUT"/report/plots/*.svg "$PUB.tmp/plots/" 2>/dev/null
echo "$ver" > "$PUB.tmp/BUILD"
jq -c -f harness/paper-slim.jq "$OUT/results.jsonl" | gzip -9n > "$PUB.tmp/results-slim.jsonl.gz" ||
  die "cannot write the slim records"
rm -rf "$PUB" && mv "$PUB.tmp" "$PUB" || die "cannot publish into $PUB"
echo "paper: report in $OUT/report/report.html; published in $PUB/ ($(du -sh "$PUB" | cut -f1))"
