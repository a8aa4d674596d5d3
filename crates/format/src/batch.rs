//! The record of a sharded batch: `saltus-batch.json` in the folder of its shard outputs.
//!
//! The first shard of a batch to start writes it; every later shard (a re-run task, a retried
//! pod) checks that it runs the same manifest with the same shard count, so that the count
//! belongs to the batch, not to whatever job array happens to run a task. `saltus merge` reads
//! it to know which missions to expect and how they were sharded.
//!
//! ```text
//! {
//!   "manifest": "/home/me/missions.toml",
//!   "shards": 4,
//!   "missions": 400
//! }
//! ```
//!
//! `manifest` is absolute; `shards` at least 1; `missions` the number the manifest makes.
//! Unknown keys are errors.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{FormatError, Problem};

/// The file name of the record, in the folder of the shard outputs.
pub const RECORD_NAME: &str = "saltus-batch.json";

/// What a sharded batch is: its manifest, its shard count and how many missions it has.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchRecord {
    /// The manifest, as an absolute path.
    pub manifest: PathBuf,
    /// The shard count of the batch, at least 1.
    pub shards: usize,
    /// How many missions the manifest makes.
    pub missions: usize,
}

/// Where the record of the batch that writes `out` lives: beside it.
#[must_use]
pub fn record_path(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join(RECORD_NAME),
        _ => PathBuf::from(RECORD_NAME),
    }
}

/// Parses and validates a record.
///
/// # Errors
/// [`FormatError`] naming the field.
pub fn parse(text: &str) -> Result<BatchRecord, FormatError> {
    let r: BatchRecord = crate::from_json(text)?;
    if r.shards == 0 {
        return Err(FormatError::invalid("shards", Problem::NoShards));
    }
    if !r.manifest.is_absolute() {
        return Err(FormatError::invalid("manifest", Problem::RelativePath(r.manifest)));
    }
    Ok(r)
}

impl BatchRecord {
    /// The record as JSON, one key per line (so that a shell script can read `shards`).
    #[must_use]
    pub fn to_json(&self) -> String {
        // A path and two numbers always encode (a path that is not UTF-8 is refused earlier).
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors_name_the_field() {
        let r = BatchRecord { manifest: "/m.toml".into(), shards: 4, missions: 400 };
        let text = r.to_json();
        assert!(text.contains("\n  \"shards\": 4,\n"), "{text}");
        assert_eq!(parse(&text).unwrap(), r);
        let e = parse(&text.replace("\"shards\": 4", "\"shards\": 0")).unwrap_err();
        assert!(
            matches!(&e, FormatError::Invalid { field, problem: Problem::NoShards } if field == "shards"),
            "{e}"
        );
        assert_eq!(e.to_string(), "shards: expected at least 1 shard, got 0");
        let e = parse(&text.replace("/m.toml", "m.toml")).unwrap_err();
        assert!(
            matches!(&e, FormatError::Invalid { field, problem: Problem::RelativePath(p) }
                if field == "manifest" && p == Path::new("m.toml")),
            "{e}"
        );
        assert_eq!(e.to_string(), "manifest: expected an absolute path, got m.toml");
        let e = parse(&text.replace("\"shards\": 4", "\"shards\": \"4\"")).unwrap_err();
        assert!(e.to_string().starts_with("shards:"), "{e}");
        assert_eq!(record_path(Path::new("r/shard-1.jsonl")), Path::new("r/saltus-batch.json"));
        assert_eq!(record_path(Path::new("s.jsonl")), Path::new("saltus-batch.json"));
    }
}
