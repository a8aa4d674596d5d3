#!/usr/bin/env bash
# A sharded `saltus batch` on a Slurm job array, then the merge.
#
#   sbatch --array=0-15 tools/cluster/slurm-batch.sh missions.toml results
#   # when every task is done (or chain it: sbatch --dependency=afterok:<jobid> ...):
#   MERGE=1 bash tools/cluster/slurm-batch.sh missions.toml results
#
# Each array task runs shard SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of
# SLURM_ARRAY_TASK_COUNT (saltus reads them itself) into results/shard-<id>.jsonl, with
# --resume so that a requeued or preempted task picks up where it was killed.
#SBATCH --job-name=saltus-batch
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=saltus-%A_%a.log
set -euo pipefail
manifest=${1:?usage: slurm-batch.sh MANIFEST.toml OUT_DIR}
out=${2:?usage: slurm-batch.sh MANIFEST.toml OUT_DIR}
saltus=${SALTUS:-saltus}
mkdir -p "$out"
if [ "${MERGE:-0}" = 1 ]; then
  exec "$saltus" merge "$out/results.jsonl" "$out"/shard-*.jsonl
fi
: "${SLURM_ARRAY_TASK_ID:?run this through sbatch --array}"
exec "$saltus" batch "$manifest" --out "$out/shard-${SLURM_ARRAY_TASK_ID}.jsonl" \
  --jobs "${SLURM_CPUS_PER_TASK:-2}" --resume
