//! Batches of missions, the way `saltus batch` and `saltus merge` run them: the missions of a
//! manifest (explicit ones, then each `[[generate]]`, drawn from its seed), a deterministic
//! share of them per shard, one JSON [`Line`] per mission, results files that a killed run
//! leaves whole but for at most one torn last line (cut off on resume), the batch record beside
//! a sharded output, the summary added up line by line, and the merge of shards into the lines
//! of one run.
//!
//! ```no_run
//! use saltus_batch::{Batch, Output, Shard, done};
//!
//! let batch = Batch::load("missions.toml".as_ref())?;
//! let out = std::path::Path::new("results.jsonl");
//! let shard = Shard::from_env(Some("0/4"))?;
//! let before = done(out, false)?;
//! let output = Output::open(out, &before)?;
//! let tally = batch.run(batch.todo(shard, &before.ids), None, &output, &|| {})?;
//! print!("{}", saltus_batch::summary(&before.tally.merged(tally)));
//! # Ok::<(), saltus_batch::BatchError>(())
//! ```
//!
//! The library prints nothing and never exits: progress is a callback, warnings are values,
//! and every failure is a [`BatchError`] variant.

mod command;
mod error;
mod figure;
mod line;
mod lock;
mod merge;
mod missions;
mod record;
mod results;
mod run;
mod shard;
mod shard_source;
mod tally;
mod terrain;

pub use command::{resume_command, shell_word};
pub use error::{BatchError, DrawError, InternalError};
pub use figure::summary_svg;
pub use line::{Line, MonteCarloSummary, Status, run_one};
pub use lock::{OutputLock, lock_path};
pub use merge::{MergeWarning, Merged, merge, natural_cmp};
pub use missions::{Batch, MissionSpec, Missions, along_great_circle_deg};
pub use record::{agree_on_record, read_record};
pub use results::{Complete, Done, Output, done, parse_line, read_complete};
pub use shard::Shard;
pub use shard_source::ShardSource;
pub use tally::{SLOWEST, Tally, summary};
pub use terrain::{BatchTerrain, CORRIDOR_ABOVE_SAMPLES, CorridorDem, Held, LoadRule, Prepared};
