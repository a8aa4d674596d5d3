//! Where a run's shard came from: what a [`crate::Shard`] and the errors about shards name.

/// Where a run's shard came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardSource {
    /// `--shard I/N`.
    Argument,
    /// `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` (with `_MIN` and `_STEP`).
    Slurm,
    /// `JOB_COMPLETION_INDEX` and `SALTUS_SHARDS`.
    Kubernetes,
}

impl std::fmt::Display for ShardSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Argument => "--shard",
            Self::Slurm => "SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT",
            Self::Kubernetes => "JOB_COMPLETION_INDEX and SALTUS_SHARDS",
        })
    }
}
