#!/usr/bin/env bash
# make check-slurm: a real one-node Slurm cluster on this machine (munged,
# slurmctld, slurmd from Debian's slurm-wlm and munge, started as root with
# their state in a temporary folder), a matrix run through it, and what a
# user meets on a cluster:
#   1. `matrix FILE --slurm` submits the job array; `--status` follows it;
#   2. one array task is cancelled (scancel) while it runs;
#   3. `--collect` lists its missing cell runs, `--resume --slurm` submits
#      only that task, and the merge then covers exactly the cells of a
#      local run (the matrix's own expansion) times its rounds, once each;
#   4. a controller that does not answer: a clear error, nothing recorded;
# then every daemon it started is stopped by its pid, and nothing is left.
#
#   tests/slurm/check-slurm.sh [BIN] [MATRIX]   (defaults: build/shearbench, quick.ini)
set -euo pipefail

BIN=$(realpath "${1:-build/shearbench}")
MATRIX=$(realpath "${2:-harness/matrices/quick.ini}")
say() { printf 'check-slurm: %s\n' "$*"; }
die() { printf 'check-slurm: FAILED: %s\n' "$*" >&2; exit 1; }

if [ "$(id -u)" != 0 ]; then
  say "skipped: starting munged, slurmctld and slurmd needs root"
  exit 0
fi
for p in munged slurmctld slurmd sbatch squeue scancel sinfo; do
  command -v "$p" >/dev/null || die "'$p' not found: run 'make deps' (packages slurm-wlm, munge)"
done

T=$(mktemp -d /tmp/shearbench-slurm.XXXXXX)
chmod 755 "$T"
PIDFILES=("$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/munged.pid")
stop_daemons() {
  local f pid
  for f in "${PIDFILES[@]}"; do
    [ -s "$f" ] || continue
    pid=$(cat "$f")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -9 "$pid" 2>/dev/null || true
    rm -f "$f"
  done
}
cleanup() {
  local rc=$?
  stop_daemons
  if [ $rc -ne 0 ]; then
    for l in "$T"/log/*.log; do [ -f "$l" ] && { echo "--- $l (last lines)"; tail -n 15 "$l"; }; done
  fi
  rm -rf "$T"
  exit $rc
}
trap cleanup EXIT

# free TCP ports for the two daemons
port_busy() { grep -qi ":$(printf '%04X' "$1") " /proc/net/tcp /proc/net/tcp6 2>/dev/null; }
pick_port() {
  local p
  for _ in $(seq 200); do
    p=$((20000 + RANDOM % 20000))
    port_busy "$p" || port_busy $((p + 1)) || { echo "$p"; return; }
  done
  die "no free TCP port pair in 20000-40000"
}
PORT=$(pick_port)

mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log"
chmod 700 "$T/munge"
head -c 1024 /dev/urandom > "$T/munge/munge.key"
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.sock" \
  --pid-file="$T/munge/munged.pid" --log-file="$T/log/munged.log" --seed-file="$T/munge/munged.seed" \
  || die "munged did not start (see above)"

HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(awk '/^MemTotal:/ {printf "%d", $2 / 1024 * 0.8}' /proc/meminfo)
export SLURM_CONF="$T/slurm.conf"
cat > "$SLURM_CONF" <<EOF
# written by tests/slurm/check-slurm.sh: one node, this machine
ClusterName=shearbench-check
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.sock
CredType=cred/munge
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=3600
KillWait=5
MessageTimeout=5
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=check Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || die "slurmctld did not start"
slurmd -f "$SLURM_CONF" -N "$HOST" || die "slurmd did not start"
for _ in $(seq 60); do
  st=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
  [ "$st" = idle ] && break
  sleep 0.5
done
[ "$st" = idle ] || die "node $HOST is '${st:-unknown}', not idle, after 30 s"
say "cluster up: node $HOST ($CPUS CPUs, $MEM MB), ports $PORT/$((PORT + 1))"

OUT="$T/results"
wait_job() {   # job id, timeout s: until no task of the job is pending or running
  local left=$2
  while [ "$left" -gt 0 ]; do
    [ -z "$(squeue -h -j "$1" -t PENDING,RUNNING,CONFIGURING,COMPLETING 2>/dev/null)" ] && return 0
    sleep 1; left=$((left - 1))
  done
  die "job $1 still running after $2 s"
}
records() { cat "$OUT"/shards/*.jsonl 2>/dev/null | grep -c '' || true; }

# 1. submit
sub=$("$BIN" matrix "$MATRIX" --slurm --out "$OUT" --time 00:30:00) || die "submission failed: $sub"
echo "$sub"
JOB=$(sed -n 's/^slurm: submitted job \([0-9]*\):.*/\1/p' <<<"$sub")
[ -n "$JOB" ] || die "no job id in the submission's output"
[ -x "$OUT/slurm/matrix.sbatch" ] || die "no job script kept in $OUT/slurm"
NTASKS=$(grep -c '' <("$BIN" matrix "$MATRIX" --dry-run | sed -n 's/^  //p'))
ROUNDS=$(sed -n 's/.* x \([0-9]*\) rounds\{0,1\} (.*/\1/p' <("$BIN" matrix "$MATRIX" --dry-run))
[ -n "$ROUNDS" ] || ROUNDS=1

# 2. cancel an array task while it runs: catch the first task process that
# starts, freeze it (SIGSTOP, so it cannot finish first), then scancel it
CANCELLED=
for _ in $(seq 1200); do
  pids=$(pgrep -f -- "--out $OUT --task [0-9]" || true)
  if [ -n "$pids" ]; then
    kill -STOP $pids 2>/dev/null || true
    CANCELLED=$(pgrep -a -f -- "--out $OUT --task [0-9]" | sed -n 's/.*--task \([0-9]*\).*/\1/p' | head -n1)
    [ -n "$CANCELLED" ] && break
  fi
  sleep 0.05
done
[ -n "$CANCELLED" ] || die "no array task started within 60 s"
scancel "${JOB}_$CANCELLED"
say "cancelled array task ${JOB}_$CANCELLED while it ran ($(cat "$OUT/shards/$CANCELLED.jsonl" 2>/dev/null | grep -c '' || true) record(s) written)"
"$BIN" matrix --status "$OUT" || die "--status failed"
wait_job "$JOB" 900
"$BIN" matrix --status "$OUT" | tee "$T/status1"
grep -q 'CANCELLED' "$T/status1" || die "--status does not show the cancelled task"

# 3. collect (incomplete), resume, collect (complete)
"$BIN" matrix "$MATRIX" --collect "$OUT" | tee "$T/collect1" || die "--collect failed"
grep -q '^collect: missing ' "$T/collect1" || die "--collect lists no missing cell run after the cancel"
sub2=$("$BIN" matrix "$MATRIX" --slurm --resume --out "$OUT") || die "resubmission failed: $sub2"
echo "$sub2"
grep -q "array tasks $CANCELLED (1 task" <<<"$sub2" || die "--resume --slurm should submit task $CANCELLED alone"
JOB2=$(sed -n 's/^slurm: submitted job \([0-9]*\):.*/\1/p' <<<"$sub2")
wait_job "$JOB2" 900
"$BIN" matrix "$MATRIX" --collect "$OUT" | tee "$T/collect2" || die "--collect failed"
grep -q ' 0 of [0-9]* cell runs missing' "$T/collect2" || die "cell runs still missing after --resume --slurm"

# exactly the cells of a local run, each round once, each with its slurm fields
"$BIN" matrix "$MATRIX" --dry-run | sed -n 's/^  //p' | while read -r id; do
  for r in $(seq "$ROUNDS"); do printf '%s %s\n' "$id" "$r"; done
done | sort > "$T/want"
sed -e 's/.*"cell":"\([^"]*\)".*"round":\([0-9]*\).*/\1 \2/' "$OUT/results.jsonl" | sort > "$T/got"
diff "$T/want" "$T/got" > "$T/diff" || { cat "$T/diff"; die "collected cell runs differ from the matrix's"; }
n=$(grep -c '"slurm":{"job_id":[0-9]*,"array_task_id":[0-9]*,"node":"'"$HOST"'"' "$OUT/results.jsonl" || true)
[ "$n" = "$(grep -c '' "$OUT/results.jsonl")" ] || die "records without their slurm job, task and node"
say "merged $(grep -c '' "$OUT/results.jsonl") records = $NTASKS cells x $ROUNDS rounds, after one cancelled task"

# 4. a submission Slurm refuses (no such partition): its message, nothing recorded
set +e
msg=$("$BIN" matrix "$MATRIX" --slurm --out "$T/results-p" --partition no-such-partition 2>&1); rc=$?
set -e
[ $rc -ne 0 ] || die "a submission to an unknown partition exited 0"
grep -q 'sbatch refused the array: .*[Pp]artition' <<<"$msg" || die "unclear error for an unknown partition: $msg"
grep -q '"jobs": \[\]' "$T/results-p/slurm/manifest.json" || die "a refused submission was recorded as a job"
say "unknown partition: $msg"

# 5. a controller that does not answer
kill "$(cat "$T/slurmctld.pid")"; rm -f "$T/slurmctld.pid"
set +e
msg=$("$BIN" matrix "$MATRIX" --slurm --out "$T/results-2" 2>&1); rc=$?
set -e
[ $rc -ne 0 ] || die "a submission without a controller exited 0"
grep -q 'sbatch refused the array\|sbatch did not answer' <<<"$msg" || die "unclear error without a controller: $msg"
[ ! -e "$T/results-2/shards" ] || [ -z "$(ls -A "$T/results-2/shards")" ] || die "records written without a job"
say "no controller: $msg"

stop_daemons
for f in "${PIDFILES[@]}"; do [ ! -e "$f" ] || die "$f still there"; done
left=$(pgrep -f "$T" || true)
[ -z "$left" ] || die "processes left running: $left"
say "ok: daemons stopped, nothing left running"
