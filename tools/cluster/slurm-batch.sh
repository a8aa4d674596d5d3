#!/usr/bin/env bash
# A sharded `saltus batch` on a Slurm job array, and its merge. From the repository root
# (README, "Slurm"):
#
#   J=$(sbatch --parsable --array=0-3 tools/cluster/slurm-batch.sh missions.toml results)
#   sbatch --dependency=afterany:${J%%;*} --export=ALL,MERGE=1 --output=saltus-merge-%j.log \
#     tools/cluster/slurm-batch.sh missions.toml results
#
# Task K of the array runs shard K/N of the batch into results/shard-K.jsonl with --resume, N
# being the batch's shard count: $SALTUS_SHARDS if set, else the count recorded in
# results/saltus-batch.json by the batch's first task, else (the first submission) the array's
# size. So a failed or cancelled task re-run alone, `sbatch --array=2 tools/cluster/slurm-batch.sh
# missions.toml results`, runs shard 2 of the batch's N, and picks up where it stopped; so does
# `scontrol requeue <job>_2`. Array ids must be 0 to N-1 (a `%limit` is fine).
#
# The merge (MERGE=1) checks that every mission of the manifest is in the shards exactly once:
# it exits 2 naming each shard to re-run when one is missing, so a dependency of `afterany`
# (run whatever happened to the tasks) never leaves it pending forever.
#
# The binary: $SALTUS if set, else `saltus` on PATH, else target/release/saltus of the folder
# the job was submitted from (the repository root after `cargo build --release --locked`).
#SBATCH --job-name=saltus-batch
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=saltus-%A_%a.log
set -euo pipefail
usage="usage: sbatch --array=0-(N-1) slurm-batch.sh MANIFEST.toml OUT_DIR (MERGE=1 to merge)"
manifest=${1:?$usage}
out=${2:?$usage}
submit_dir=${SLURM_SUBMIT_DIR:-$PWD}

if [ -n "${SALTUS:-}" ]; then
  saltus=$SALTUS
elif command -v saltus >/dev/null 2>&1; then
  saltus=$(command -v saltus)
elif [ -x "$submit_dir/target/release/saltus" ]; then
  saltus=$submit_dir/target/release/saltus
else
  echo "slurm-batch: no saltus binary: not \$SALTUS, not on PATH, not $submit_dir/target/release/saltus" \
    "(build it there with cargo build --release --locked, or set SALTUS=/path/to/saltus)" >&2
  exit 2
fi

if [ "${MERGE:-0}" = 1 ]; then
  shopt -s nullglob
  shards=("$out"/shard-*.jsonl)
  if [ ${#shards[@]} = 0 ]; then
    echo "slurm-batch: merge: no $out/shard-*.jsonl: no task of the batch has run" >&2
    exit 2
  fi
  echo "slurm-batch: merging ${#shards[@]} shard files of $manifest with $saltus"
  status=0
  "$saltus" merge --manifest "$manifest" "$out/results.jsonl" "${shards[@]}" || status=$?
  if [ $status != 0 ]; then
    echo "slurm-batch: merge failed (exit $status). Re-run each shard named above alone," \
      "sbatch --array=K tools/cluster/slurm-batch.sh $manifest $out, then merge again." >&2
  fi
  exit $status
fi

task=${SLURM_ARRAY_TASK_ID:?run this through sbatch --array=0-(N-1), or with MERGE=1 to merge}
record=$out/saltus-batch.json
if [ -n "${SALTUS_SHARDS:-}" ]; then
  shards=$SALTUS_SHARDS from="SALTUS_SHARDS"
elif [ -f "$record" ]; then
  shards=$(sed -n 's/^ *"shards": *\([0-9][0-9]*\).*/\1/p' "$record")
  from="$record"
  if [ -z "$shards" ]; then
    echo "slurm-batch: $record holds no \"shards\": set SALTUS_SHARDS" >&2
    exit 2
  fi
else
  shards=${SLURM_ARRAY_TASK_COUNT:?not a job array}
  from="the array's size, the first submission"
fi
echo "slurm-batch: task $task of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname): shard $task/$shards" \
  "(N from $from) of $manifest into $out/shard-$task.jsonl, with $saltus"
echo "slurm-batch: to re-run this task alone: sbatch --array=$task tools/cluster/slurm-batch.sh" \
  "$manifest $out (from $submit_dir), or scontrol requeue ${SLURM_ARRAY_JOB_ID:-<job>}_$task"
exec "$saltus" batch "$manifest" --out "$out/shard-$task.jsonl" --shard "$task/$shards" \
  --jobs "${SLURM_CPUS_PER_TASK:-2}" --resume
