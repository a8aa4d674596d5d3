//! Shards: a deterministic 1/N of a batch's missions, mission i in shard i mod N, from
//! `--shard I/N` or the environment of a Slurm or Kubernetes job array.

use crate::BatchError;
use crate::shard_source::ShardSource;

/// The shard a run does: `index` of `count` (`index < count`), and where that came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// I, from 0.
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
    /// `--shard`, or the environment variables it was read from.
    pub source: ShardSource,
}

impl Shard {
    /// Shard `index` of `count` given as `--shard`.
    ///
    /// # Errors
    /// [`BatchError::ShardRange`] unless `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Self, BatchError> {
        Self::checked(index, count, ShardSource::Argument)
    }

    fn checked(index: usize, count: usize, source: ShardSource) -> Result<Self, BatchError> {
        if count == 0 || index >= count {
            return Err(BatchError::ShardRange { index, count, from: source });
        }
        Ok(Self { index, count, source })
    }

    /// The shard from `--shard I/N` or else the process's environment (see [`Shard::from_vars`]).
    ///
    /// # Errors
    /// As [`Shard::from_vars`].
    pub fn from_env(arg: Option<&str>) -> Result<Option<Self>, BatchError> {
        Self::from_vars(arg, &|k| std::env::var(k))
    }

    /// The shard from `--shard I/N`, else from the job array's variables as `var` reads them
    /// (`SLURM_ARRAY_TASK_ID`/`_COUNT`/`_MIN`/`_STEP`, or `JOB_COMPLETION_INDEX` with
    /// `SALTUS_SHARDS`); `None` for a run of the whole batch.
    ///
    /// # Errors
    /// [`BatchError::ShardSyntax`], [`BatchError::ShardNumber`], [`BatchError::EnvNotNumber`],
    /// [`BatchError::Env`], [`BatchError::SparseArray`], [`BatchError::NoShardCount`],
    /// [`BatchError::ShardRange`].
    pub fn from_vars(
        arg: Option<&str>,
        var: &dyn Fn(&str) -> Result<String, std::env::VarError>,
    ) -> Result<Option<Self>, BatchError> {
        // A variable that is set must hold a whole number: a typo would otherwise run every
        // mission in every task.
        let env = |k: &str| -> Result<Option<usize>, BatchError> {
            match var(k) {
                Ok(v) => v.trim().parse::<usize>().map(Some).map_err(|source| {
                    BatchError::EnvNotNumber { var: k.to_owned(), value: v, source }
                }),
                Err(std::env::VarError::NotPresent) => Ok(None),
                Err(source) => Err(BatchError::Env { var: k.to_owned(), source }),
            }
        };
        let (index, count, source) = if let Some(a) = arg {
            let (i, n) = a.split_once('/').ok_or_else(|| BatchError::ShardSyntax(a.to_owned()))?;
            let parse = |s: &str| {
                s.trim()
                    .parse::<usize>()
                    .map_err(|source| BatchError::ShardNumber { text: s.to_owned(), source })
            };
            (parse(i)?, parse(n)?, ShardSource::Argument)
        } else if let (Some(id), Some(count)) =
            (env("SLURM_ARRAY_TASK_ID")?, env("SLURM_ARRAY_TASK_COUNT")?)
        {
            let min = env("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = env("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            if id < min || (id - min) % step != 0 {
                return Err(BatchError::SparseArray { id, min, step });
            }
            ((id - min) / step, count, ShardSource::Slurm)
        } else if let Some(index) = env("JOB_COMPLETION_INDEX")? {
            // Without the count every pod would run every mission.
            let count = env("SALTUS_SHARDS")?.ok_or(BatchError::NoShardCount { index })?;
            (index, count, ShardSource::Kubernetes)
        } else {
            return Ok(None);
        };
        Self::checked(index, count, source).map(Some)
    }

    /// Whether mission `i` (in the batch's order, from 0) is this shard's.
    #[must_use]
    pub fn holds(&self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// How many of a batch of `total` missions are this shard's.
    #[must_use]
    pub fn size(&self, total: usize) -> usize {
        (total + self.count - 1 - self.index) / self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars<'a>(
        set: &'a [(&'a str, &'a str)],
    ) -> impl Fn(&str) -> Result<String, std::env::VarError> + 'a {
        move |k| {
            set.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| (*v).to_owned())
                .ok_or(std::env::VarError::NotPresent)
        }
    }

    #[test]
    fn every_mission_is_in_exactly_one_shard_and_sizes_add_up() {
        for count in 1..7 {
            for total in 0..30 {
                let shards: Vec<Shard> =
                    (0..count).map(|i| Shard::new(i, count).expect("a shard")).collect();
                for m in 0..total {
                    assert_eq!(shards.iter().filter(|s| s.holds(m)).count(), 1, "{m} of {count}");
                }
                for s in &shards {
                    assert_eq!(s.size(total), (0..total).filter(|&m| s.holds(m)).count());
                }
            }
        }
    }

    #[test]
    fn the_argument_wins_over_the_environment() {
        let env = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "4")];
        let s = Shard::from_vars(Some(" 2 / 5"), &vars(&env)).expect("valid").expect("a shard");
        assert_eq!((s.index, s.count, s.source), (2, 5, ShardSource::Argument));
        assert_eq!(Shard::from_vars(None, &vars(&[])).expect("valid"), None);
    }

    #[test]
    fn a_slurm_array_with_an_offset_and_a_step_numbers_its_shards_from_zero() {
        let env = [
            ("SLURM_ARRAY_TASK_ID", "14"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "8"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ];
        let s = Shard::from_vars(None, &vars(&env)).expect("valid").expect("a shard");
        assert_eq!((s.index, s.count, s.source), (3, 4, ShardSource::Slurm));
        let mut off = env;
        off[0].1 = "13";
        assert!(matches!(
            Shard::from_vars(None, &vars(&off)),
            Err(BatchError::SparseArray { id: 13, min: 8, step: 2 })
        ));
    }

    #[test]
    fn bad_shards_are_refused_by_kind() {
        let none = vars(&[]);
        assert!(matches!(Shard::from_vars(Some("1"), &none), Err(BatchError::ShardSyntax(_))));
        assert!(matches!(
            Shard::from_vars(Some("a/3"), &none),
            Err(BatchError::ShardNumber { .. })
        ));
        assert!(matches!(
            Shard::from_vars(Some("3/3"), &none),
            Err(BatchError::ShardRange { index: 3, count: 3, from: ShardSource::Argument })
        ));
        assert!(matches!(Shard::from_vars(Some("0/0"), &none), Err(BatchError::ShardRange { .. })));
        let k8s = [("JOB_COMPLETION_INDEX", "2")];
        assert!(matches!(
            Shard::from_vars(None, &vars(&k8s)),
            Err(BatchError::NoShardCount { index: 2 })
        ));
        let typo = [("SLURM_ARRAY_TASK_ID", "x1"), ("SLURM_ARRAY_TASK_COUNT", "3")];
        assert!(matches!(
            Shard::from_vars(None, &vars(&typo)),
            Err(BatchError::EnvNotNumber { ref var, .. }) if var == "SLURM_ARRAY_TASK_ID"
        ));
        let k8s = [("JOB_COMPLETION_INDEX", "2"), ("SALTUS_SHARDS", "3")];
        let s = Shard::from_vars(None, &vars(&k8s)).expect("valid").expect("a shard");
        assert_eq!((s.index, s.count, s.source), (2, 3, ShardSource::Kubernetes));
    }
}
