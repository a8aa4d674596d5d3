//! What can go wrong in a batch, by variant. The messages are the CLI's: printed with their
//! sources after `: `, they are what `saltus batch` and `saltus merge` say.

use std::path::PathBuf;

use crate::shard_source::ShardSource;

/// A failure of a batch or a merge.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BatchError {
    /// A job-array variable that is set does not hold a whole number (a typo would otherwise
    /// run every mission in every task).
    #[error("the environment variable {var} = {value:?} is not a whole number")]
    EnvNotNumber {
        /// The variable.
        var: String,
        /// Its value.
        value: String,
        /// Why it is not a number.
        #[source]
        source: std::num::ParseIntError,
    },
    /// A job-array variable that cannot be read (not Unicode).
    #[error("the environment variable {var}")]
    Env {
        /// The variable.
        var: String,
        /// Why.
        #[source]
        source: std::env::VarError,
    },
    /// `--shard` without a `/`.
    #[error("--shard: expected I/N, got {0:?}")]
    ShardSyntax(String),
    /// A side of `--shard I/N` that is not a whole number.
    #[error("--shard: {text:?} is not a whole number")]
    ShardNumber {
        /// The side.
        text: String,
        /// Why it is not a number.
        #[source]
        source: std::num::ParseIntError,
    },
    /// A Slurm task id off its array's range `min + k * step`.
    #[error(
        "Slurm task {id} is not on the array's range {min} + k * {step}: a sparse array needs --shard I/N"
    )]
    SparseArray {
        /// `SLURM_ARRAY_TASK_ID`.
        id: usize,
        /// `SLURM_ARRAY_TASK_MIN`.
        min: usize,
        /// `SLURM_ARRAY_TASK_STEP`.
        step: usize,
    },
    /// A Kubernetes Indexed Job's index without the count: every pod would run every mission.
    #[error(
        "JOB_COMPLETION_INDEX = {index} is set (a Kubernetes Indexed Job) but SALTUS_SHARDS is \
         not: set SALTUS_SHARDS to the Job's completions, or pass --shard I/N"
    )]
    NoShardCount {
        /// `JOB_COMPLETION_INDEX`.
        index: usize,
    },
    /// A shard `I/N` with `N = 0` or `I >= N`.
    #[error("shard {index}/{count} (from {from}): expected 0 <= I < N")]
    ShardRange {
        /// I.
        index: usize,
        /// N.
        count: usize,
        /// Where they came from.
        from: ShardSource,
    },
    /// The manifest cannot be read or is invalid.
    #[error("invalid manifest {}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// The key or line at fault.
        #[source]
        source: saltus_format::FormatError,
    },
    /// A `[[generate]]` entry of the manifest cannot draw its missions.
    #[error("invalid manifest {}", path.display())]
    Draw {
        /// The manifest.
        path: PathBuf,
        /// The entry and mission.
        #[source]
        source: Box<DrawError>,
    },
    /// Two missions of the manifest have one id.
    #[error(
        "invalid manifest {}: mission id `{id}` appears twice (explicit and generated ids must differ)",
        path.display()
    )]
    DuplicateId {
        /// The manifest.
        path: PathBuf,
        /// The id.
        id: String,
    },
    /// A terrain of the manifest cannot be loaded.
    #[error("terrain `{id}`")]
    Terrain {
        /// Its id in the manifest.
        id: String,
        /// Why.
        #[source]
        source: saltus_terrain::TerrainError,
    },
    /// A file that cannot be read.
    #[error("cannot read {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An output that cannot be written (the CLI's exit 4).
    #[error("cannot write {what}")]
    Io {
        /// What, like `results.jsonl`.
        what: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Another run or merge holds the lock on the output.
    #[error(
        "{} is being written by another saltus batch or merge ({holder}, which holds the lock \
         {}): {then}",
        out.display(),
        lock.display()
    )]
    OutputLocked {
        /// The output.
        out: PathBuf,
        /// Its lock file.
        lock: PathBuf,
        /// Who holds it: `pid N`, or `a process` when the file does not say.
        holder: String,
        /// What to do about it.
        then: &'static str,
    },
    /// A results file that is not UTF-8.
    #[error("{}: the results are not UTF-8", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// Where.
        #[source]
        source: std::str::Utf8Error,
    },
    /// A complete line of a results file that is not a result line.
    #[error("{}: line {line} is not a result line{}", path.display(), at_field(field))]
    NotALine {
        /// The file.
        path: PathBuf,
        /// Its line number, from 1.
        line: usize,
        /// The field that does not fit, like `status`; empty when the line as a whole does not.
        field: String,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// A run that would add to results without `--resume`.
    #[error("{} exists: use --resume to add to it, or another --out", path.display())]
    OutputExists {
        /// The output.
        path: PathBuf,
    },
    /// A batch record that is not one.
    #[error("invalid batch record {}", path.display())]
    InvalidRecord {
        /// The record.
        path: PathBuf,
        /// Why.
        #[source]
        source: saltus_format::FormatError,
    },
    /// The record beside the output was there and then was not.
    #[error("{} vanished", path.display())]
    RecordVanished {
        /// The record.
        path: PathBuf,
    },
    /// The manifest's path cannot be made absolute.
    #[error("cannot resolve {}", path.display())]
    Resolve {
        /// The manifest as given.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A manifest path the record (JSON) cannot hold.
    #[error("{}: a batch's manifest path must be UTF-8 to be recorded", path.display())]
    ManifestNotUtf8 {
        /// The absolute path.
        path: PathBuf,
    },
    /// The record beside the output is of another manifest.
    #[error(
        "{record}: the batch in this folder runs the manifest {recorded}, not {this}: give \
         another batch another output folder"
    )]
    RecordManifest {
        /// The record.
        record: String,
        /// Its manifest.
        recorded: String,
        /// This run's.
        this: String,
    },
    /// The record beside the output has another shard count.
    #[error(
        "{record}: the batch of {manifest} in this folder has {recorded} shards, but this run is \
         shard {index}/{count} (from {from}); {hint}"
    )]
    RecordShards {
        /// The record.
        record: String,
        /// Its manifest.
        manifest: String,
        /// Its shard count.
        recorded: usize,
        /// This run's shard.
        index: usize,
        /// This run's count.
        count: usize,
        /// Where they came from.
        from: ShardSource,
        /// What to run instead.
        hint: String,
    },
    /// The manifest makes another number of missions than when the batch started.
    #[error(
        "{record}: the batch of {manifest} had {recorded} missions, the manifest now makes \
         {now}: it changed since the batch started; give the new batch another output folder"
    )]
    RecordMissions {
        /// The record.
        record: String,
        /// Its manifest.
        manifest: String,
        /// Missions it recorded.
        recorded: usize,
        /// Missions the manifest makes now.
        now: usize,
    },
    /// A mission in two shards given to a merge.
    #[error(
        "mission `{id}` is in both {first} and {second}: a shard was run twice with different \
         shard counts, or one shard's output was given twice; nothing written"
    )]
    Twice {
        /// The mission.
        id: String,
        /// The first shard that holds it.
        first: String,
        /// The second.
        second: String,
    },
    /// A line of a shard that is not a mission of the manifest.
    #[error(
        "{file}: mission `{id}` is not a mission of {manifest}: these are the shards of another \
         batch; nothing written"
    )]
    Unknown {
        /// The shard.
        file: String,
        /// The mission.
        id: String,
        /// The manifest.
        manifest: String,
    },
    /// Missions missing from the shards of a merge: the report names every shard to resume and
    /// the command that resumes it.
    #[error("{report}")]
    Incomplete {
        /// How many missions are missing (at least one: a torn line's).
        missing: usize,
        /// The whole report.
        report: String,
    },
    /// saltus's own fault (the CLI's exit 3).
    #[error("internal error (please report): {0}")]
    Internal(InternalError),
}

/// What went wrong in saltus itself ([`BatchError::Internal`]).
#[derive(Debug, thiserror::Error)]
pub enum InternalError {
    /// A result line could not be encoded as JSON.
    #[error("cannot encode a result: {0}")]
    Encode(serde_json::Error),
    /// A thread writing the results panicked while it held the file.
    #[error("a writer thread failed")]
    WriterThread,
}

/// " (at `field`)", or nothing when `field` is empty.
fn at_field(field: &str) -> String {
    if field.is_empty() { String::new() } else { format!(" (at {field})") }
}

impl BatchError {
    /// Whether this is saltus's own fault, not the input's.
    #[must_use]
    pub fn is_internal(&self) -> bool {
        matches!(self, Self::Internal(_))
    }

    /// Whether an output could not be written (neither the input's fault nor saltus's).
    #[must_use]
    pub fn is_output(&self) -> bool {
        matches!(self, Self::Io { .. })
    }
}

/// A `[[generate]]` entry that found no start and goal both on its terrain, or could not read
/// the heights of a DEM read by its corridors at a drawn point.
#[derive(Debug, Clone)]
pub struct DrawError {
    /// The entry's index among the manifest's `[[generate]]`.
    pub entry: usize,
    /// Its terrain's id.
    pub terrain: String,
    /// The mission of the entry.
    pub n: usize,
    /// The entry's least distance, m.
    pub min_distance: f64,
    /// Its largest, m.
    pub max_distance: f64,
    /// The terrain's extent (x0, x1, y0, y1), m; on a geographic DEM (longitude min, max,
    /// latitude min, max), deg.
    pub extent: (f64, f64, f64, f64),
    /// Whether the terrain is a DEM in longitude and latitude.
    pub geographic: bool,
    /// The read that failed, when one did (the terrain's file is named in it); `None` when the
    /// 1000 draws found no place.
    pub read: Option<std::sync::Arc<saltus_terrain::TerrainError>>,
}

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Self { entry, terrain, n, min_distance, max_distance, extent, geographic, read } = self;
        write!(f, "generate[{entry}] (terrain `{terrain}`): mission {n} ")?;
        if read.is_some() {
            return write!(f, "could not read the terrain's heights at a drawn point");
        }
        let (x, y, unit) =
            if *geographic { ("longitude", "latitude", "deg") } else { ("x", "y", "m") };
        write!(
            f,
            "found no start and goal {min_distance} to {max_distance} m apart both on the terrain \
             in 1000 draws (it spans {x} {} to {} {unit}, {y} {} to {} {unit}): shorten the \
             distances or use a larger terrain",
            extent.0, extent.1, extent.2, extent.3
        )
    }
}

impl std::error::Error for DrawError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.read.as_deref().map(|e| e as &(dyn std::error::Error + 'static))
    }
}
