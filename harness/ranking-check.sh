#!/usr/bin/env bash
# ranking-check.sh [RUNS [WAIT_QUIET_S [MATRIX]]] — runs `make run`'s matrix
# (harness/matrices/quick.ini) RUNS times in a row (default 10), each with
# `--wait-quiet WAIT_QUIET_S` (default 30; 0: no waiting), reports each, and
# prints per run the ratios paired by round and whether it gives the
# expected ranking:
#   - at P = 1, old and new within 10% of serial (the report's sanity margin),
#   - new at P = 2 faster than serial (serial / new > 1),
#   - new at P = 2 faster than old at P = 2 (new / old < 1),
# with the number of runs the busy-host guard flagged and the rounds left
# out of the pairing. Exits 1 unless every run gives that ranking.
# Results go to results/ranking/RUN/. Needs build/shearbench (make).
# RANKING_REPORT_ONLY=1: no matrix, only the reports and the verdicts over
# the records already in results/ranking/RUN/ (e.g. after a report change).
set -uo pipefail
runs=${1:-10}
wait_s=${2:-30}
matrix=${3:-harness/matrices/quick.ini}
bin=${SHEARBENCH:-build/shearbench}
[ -x "$bin" ] || { echo "ranking-check: no $bin (run make first)" >&2; exit 2; }
same=0
for i in $(seq 1 "$runs"); do
  out=results/ranking/$i
  mkdir -p "$out"
  wq=()
  [ "$wait_s" != 0 ] && wq=(--wait-quiet "$wait_s")
  if [ "${RANKING_REPORT_ONLY:-0}" = 1 ]; then
    [ -s "$out/results.jsonl" ] || { echo "run $i: no records in $out (run without RANKING_REPORT_ONLY)"; continue; }
  else
    "$bin" matrix "$matrix" --out "$out" "${wq[@]}" > "$out/matrix.log" 2>&1 ||
      { echo "run $i: the matrix failed (see $out/matrix.log)"; continue; }
  fi
  "$bin" report "$out/results.jsonl" --out "$out/report" --no-plots > "$out/report.txt" 2>&1 ||
    { echo "run $i: the report failed (see $out/report.txt)"; continue; }
  busy=$(grep -c '"contended":true' "$out/results.jsonl")
  cells=$(grep -c '"status":"ok"' "$out/results.jsonl")
  # paired.csv: dataset,row,threads,rounds,pooled,paired,min,max,left_out,no_clean
  if awk -F, -v run="$i" -v busy="$busy" -v cells="$cells" '
      NR > 1 { r[$2 " P" $3] = $6; n[$2 " P" $3] = $4; lo[$2 " P" $3] = $9 }
      END {
        o1 = r["old over serial P1"] ? 1 / r["old over serial P1"] : 0
        n1 = r["new over serial P1"] ? 1 / r["new over serial P1"] : 0
        s2 = r["new over serial P2"]; no = r["new/old P2"]
        ok = o1 > 0.9 && o1 < 1.1 && n1 > 0.9 && n1 < 1.1 && s2 > 1 && no > 0 && no < 1
        printf "run %d: P=1 old/serial %.3f, new/serial %.3f; P=2 serial/new %.3f, new/old %.3f " \
               "(%d rounds paired, %d left out; %d of %d cell runs busy): %s\n", run, o1, n1, s2, no,
               n["new over serial P2"], lo["new over serial P2"], busy, cells, ok ? "expected ranking" : "OTHER RANKING"
        exit ok ? 0 : 1
      }' "$out/report/paired.csv"; then
    same=$((same + 1))
  fi
  grep -h 'P = 1 variants disagree\|sanity check' "$out/report.txt" | sed 's/^/  /'
done
echo "ranking-check: $same of $runs runs gave the expected ranking"
[ "$same" -eq "$runs" ]
