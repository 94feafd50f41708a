#!/bin/bash
# bench-parallel-runs.sh BIN N DEST: N `make bench-parallel` runs in a row
# (the matrix harness/matrices/bench-parallel.ini and its report, each into
# a fresh results/bench-parallel), each run's records and paired ratios
# kept in DEST/runs/I, the last run's whole report in DEST, and
# DEST/five-runs.md: the P = 2 paired-by-round medians of every run
# (new over serial, new/old) and the median of the N.
set -u
die() { echo "bench-parallel-runs: $*" >&2; exit 1; }
[ $# -eq 3 ] || die "usage: bench-parallel-runs.sh BIN N DEST"
BIN=$1 N=$2 DEST=$3
[ -x "$BIN" ] || die "$BIN: not an executable"
case $N in ''|*[!0-9]*) die "N '$N': not a number";; esac
[ "$N" -ge 1 ] && [ "$N" -le 20 ] || die "N $N: 1 to 20"
OUT=results/bench-parallel
ver=$("$BIN" --version 2>&1 | head -1)
tmp=$(mktemp -d) || die "cannot make a temporary folder"
trap 'rm -rf "$tmp"' EXIT
for i in $(seq 1 "$N"); do
  echo "bench-parallel-runs: run $i of $N"
  rm -rf "$OUT"
  "$BIN" matrix harness/matrices/bench-parallel.ini --out "$OUT" || die "run $i: the matrix failed"
  "$BIN" report "$OUT/results.jsonl" --out "$OUT/report" >/dev/null || die "run $i: the report failed"
  [ -f "$OUT/report/paired.csv" ] || die "run $i: no $OUT/report/paired.csv"
  mkdir -p "$tmp/runs/$i" && cp "$OUT/report/paired.csv" "$tmp/runs/$i/" &&
    gzip -c "$OUT/results.jsonl" > "$tmp/runs/$i/results.jsonl.gz" || die "run $i: cannot keep its files"
done
python3 - "$tmp" "$N" "$ver" > "$tmp/five-runs.md" <<'PY' || die "cannot write the table"
import csv, statistics, sys
tmp, n, ver = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows = {}
for i in range(1, n + 1):
    for r in csv.DictReader(open(f"{tmp}/runs/{i}/paired.csv")):
        if r["threads"] == "2" and r["row"] in ("new over serial", "new/old"):
            rows.setdefault((r["dataset"], r["row"]), []).append(float(r["paired_median"]))
print(f"{n} `make bench-parallel` runs in a row ({ver}), nothing else running.")
print("P = 2, the paired-by-round median of each run (its `runs/N/paired.csv`; the last run")
print("is the folder's own report), then the median of the runs.\n")
print("| dataset | ratio | " + " | ".join(f"run {i}" for i in range(1, n + 1)) + f" | median of {n} |")
print("|---|---|" + "---:|" * (n + 1))
for (d, row), v in sorted(rows.items()):
    print(f"| {d} | {row} | " + " | ".join(f"{x:.3f}" for x in v) + f" | **{statistics.median(v):.3f}** |")
PY
rm -rf "$DEST/runs" && mkdir -p "$DEST" && cp -r "$tmp/runs" "$DEST/" && cp "$tmp/five-runs.md" "$DEST/" &&
  cp -r "$OUT/report/plots" "$OUT/report/report.md" "$OUT/report/paired.csv" "$OUT/report/speedup.csv" \
    "$OUT/report/breakdown.csv" "$DEST/" && gzip -c "$OUT/results.jsonl" > "$DEST/results.jsonl.gz" ||
  die "cannot write $DEST"
cat "$DEST/five-runs.md"
