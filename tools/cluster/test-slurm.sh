#!/usr/bin/env bash
# The README's Slurm flow on a real one-node Slurm (issue 16): Debian's slurmctld, slurmd and
# munge, installed with apt-get when missing (CI runs as root), configured in a scratch folder
# on 127.0.0.1, started here and stopped by their pids at the end.
#
#   tools/cluster/test-slurm.sh        # after cargo build --release --locked; builds nothing
#
# On tools/cluster/demo-missions.toml (15 missions): an array of 3 tasks (one cancelled before it runs), the chained merge
# (afterany), which must fail naming that shard; the cancelled task re-run alone with
# `sbatch --array=1`, which must run shard 1 of 3 (not 0 of 1); the chained merge again, which
# must succeed; and its lines against an unsharded run: the same ids, statuses and hop counts,
# in natural order.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$repo"
bin=$repo/target/release/saltus
if [ ! -x "$bin" ]; then
  echo "test-slurm: $bin is missing: build it first (cargo build --release --locked)" >&2
  exit 1
fi
t0=$(date +%s)
step() { echo "== slurm $(($(date +%s) - t0)) s: $*"; }
fail() { echo "test-slurm: FAIL: $*" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
  || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  step "installing Debian's Slurm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null \
    || { apt-get update -q >/dev/null && apt-get install -y -q --no-install-recommends \
      slurmctld slurmd slurm-client munge >/dev/null; }
fi
# The packages' own services (if their install started any) are not ours: ours use their own
# socket, ports and folders.

tmp=$(mktemp -d)
pids=()
stop() {
  local status=$?
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  if [ $status != 0 ]; then
    for f in "$tmp"/*.log "$tmp"/logs/*.log; do
      [ -f "$f" ] && { echo "--- $f"; tail -n 30 "$f"; }
    done
  fi
  rm -rf "$tmp"
  exit $status
}
trap stop EXIT

step "munge and a one-node Slurm in $tmp"
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/logs"
chmod 755 "$tmp/munge"
head -c 1024 /dev/urandom > "$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge/munge.socket
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$socket" \
  --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed" \
  --log-file="$tmp/munged.log" 2>>"$tmp/munged.log" &
pids+=($!)
host=$(hostname -s)
export SLURM_CONF=$tmp/slurm.conf
cat > "$SLURM_CONF" <<EOF
ClusterName=saltus-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,bf_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=600
KillWait=2
NodeName=saltus-node NodeAddr=127.0.0.1 NodeHostname=$host CPUs=2 State=UNKNOWN
PartitionName=ci Nodes=saltus-node Default=YES MaxTime=INFINITE State=UP
EOF
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || fail "munged did not start"
slurmctld -D -c >/dev/null 2>&1 &
pids+=($!)
slurmd -D -N saltus-node >/dev/null 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  state=$(sinfo -h -n saltus-node -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.3
done
[ "$state" = idle ] || fail "the node is not idle but '$state'"

# The job's state once it has ended, and its exit code.
finished() {
  local job=$1 info
  for _ in $(seq 400); do
    info=$(scontrol -o show job "$job" 2>/dev/null || true)
    case $info in
      *JobState=COMPLETED*|*JobState=FAILED*|*JobState=CANCELLED*|*JobState=TIMEOUT*|*JobState=OUT_OF_MEMORY*|*JobState=NODE_FAIL*)
        sed -n 's/.*JobState=\([A-Z_]*\) .* ExitCode=\([0-9:]*\) .*/\1 \2/p' <<< "$info"
        return;;
    esac
    sleep 0.3
  done
  fail "job $job did not end: $info"
}

manifest=tools/cluster/demo-missions.toml
step "the unsharded run of $manifest"
"$bin" batch "$manifest" --out "$tmp/unsharded/all.jsonl" --jobs 2 >/dev/null 2>&1

# The README's flow, from the repository root: the script finds target/release/saltus there.
unset SALTUS SALTUS_SHARDS
command -v saltus >/dev/null && fail "a saltus on PATH would hide the one this test checks"
run=(tools/cluster/slurm-batch.sh "$manifest" "$tmp/results")
step "the array 0-2, held; task 1 cancelled before it runs; then released"
J=$(sbatch --parsable --hold --array=0-2 --cpus-per-task=1 \
  --output="$tmp/logs/saltus-%A_%a.log" "${run[@]}")
J=${J%%;*}
scancel "${J}_1"
scontrol release "$J"
M=$(sbatch --parsable --dependency=afterany:"$J" --export=ALL,MERGE=1 \
  --output="$tmp/logs/merge-%j.log" "${run[@]}")
M=${M%%;*}
for k in 0 2; do
  read -r st code < <(finished "${J}_$k")
  [ "$st $code" = "COMPLETED 0:0" ] || fail "task $k: $st $code"
  grep -q "shard $k/3" "$tmp/logs/saltus-${J}_$k.log" || fail "task $k's log does not say shard $k/3"
  grep -q "sbatch --array=$k tools/cluster/slurm-batch.sh" "$tmp/logs/saltus-${J}_$k.log" \
    || fail "task $k's log does not say how to re-run it"
done
read -r st code < <(finished "$M")
[ "$st $code" = "FAILED 2:0" ] || fail "the merge after a cancelled task: $st $code, expected FAILED 2:0"
grep -q "shard 1/3: 5 of its 5 missions missing" "$tmp/logs/merge-$M.log" \
  || fail "the failed merge does not name shard 1/3 and its 5 missions: $(cat "$tmp/logs/merge-$M.log")"
[ -e "$tmp/results/results.jsonl" ] && fail "an incomplete merge wrote results.jsonl"

step "task 1 re-run alone (sbatch --array=1), and the chained merge again"
K=$(sbatch --parsable --array=1 --cpus-per-task=1 --output="$tmp/logs/saltus-%A_%a.log" "${run[@]}")
K=${K%%;*}
M2=$(sbatch --parsable --dependency=afterany:"$K" --export=ALL,MERGE=1 \
  --output="$tmp/logs/merge-%j.log" "${run[@]}")
M2=${M2%%;*}
read -r st code < <(finished "${K}_1")
[ "$st $code" = "COMPLETED 0:0" ] || fail "the re-run task 1: $st $code"
grep -q "shard 1/3 (N from $tmp/results/saltus-batch.json)" "$tmp/logs/saltus-${K}_1.log" \
  || fail "the re-run task did not take the batch's shard count: $(cat "$tmp/logs/saltus-${K}_1.log")"
read -r st code < <(finished "$M2")
[ "$st $code" = "COMPLETED 0:0" ] || fail "the merge: $st $code: $(cat "$tmp/logs/merge-$M2.log")"
grep -q "15 missions" "$tmp/logs/merge-$M2.log" || fail "the merge printed no summary of 15 missions"
[ -s "$tmp/results/results.svg" ] || fail "the merge wrote no figure"

step "the merged lines against the unsharded run"
python3 - "$tmp/unsharded/all.jsonl" "$tmp/results/results.jsonl" <<'PY'
import json, re, sys
ref = [json.loads(l) for l in open(sys.argv[1])]
got = [json.loads(l) for l in open(sys.argv[2])]
key = lambda i: [int(c) if c.isdigit() else c for c in re.split(r"(\d+)", i)]
ids = [l["id"] for l in got]
assert ids == sorted(ids, key=key), f"not in natural order: {ids}"
assert len(set(ids)) == len(ids) == len(ref) == 15, (len(ids), len(ref))
want = {l["id"]: (l["status"], l["hop_count"]) for l in ref}
have = {l["id"]: (l["status"], l["hop_count"]) for l in got}
assert have == want, {k: (have.get(k), want.get(k)) for k in want if have.get(k) != want.get(k)}
feasible = sum(s == "feasible" for s, _ in have.values())
print(f"test-slurm: the merged batch matches the unsharded run: {len(ids)} missions, "
      f"{feasible} feasible, same statuses and hop counts, in natural order")
PY
step "done; stopping the daemons"
