//! The record of a sharded batch beside its output (`saltus-batch.json`): the manifest, the
//! shard count and the number of missions, written by the batch's first shard; every later
//! shard must agree with it.

use std::path::{Path, PathBuf};

use saltus_format::batch::{BatchRecord, RECORD_NAME};

use crate::BatchError;
use crate::shard::Shard;
use crate::shard_source::ShardSource;

/// Reads the record at `path`, `None` when there is none.
///
/// # Errors
/// [`BatchError::InvalidRecord`], [`BatchError::Read`].
pub fn read_record(path: &Path) -> Result<Option<BatchRecord>, BatchError> {
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(Some(
            saltus_format::batch::parse(&text)
                .map_err(|source| BatchError::InvalidRecord { path: path.to_owned(), source })?,
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(BatchError::Read { path: path.to_owned(), source }),
    }
}

/// The record beside `out`: the one there, or `want` written there whole if there is none yet
/// (shards that start together race for it; exactly one wins).
fn record_beside(out: &Path, want: &BatchRecord) -> Result<(PathBuf, BatchRecord), BatchError> {
    let path = saltus_format::batch::record_path(out);
    if let Some(r) = read_record(&path)? {
        return Ok((path, r));
    }
    let tmp = path.with_file_name(format!(".{RECORD_NAME}.{}.tmp", std::process::id()));
    saltus_format::write_atomically(&tmp, want.to_json().as_bytes())
        .map_err(|source| BatchError::Io { what: tmp.display().to_string(), source })?;
    // A hard link never replaces a file: the first shard's record stays.
    let linked = std::fs::hard_link(&tmp, &path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok((path, want.clone())),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let r = read_record(&path)?
                .ok_or_else(|| BatchError::RecordVanished { path: path.clone() })?;
            Ok((path, r))
        }
        Err(source) => Err(BatchError::Io { what: path.display().to_string(), source }),
    }
}

/// Checks that shard `sh` of a batch of `missions` missions of `manifest` belongs to the batch
/// recorded beside its output `out`, writing the record if this is the batch's first shard.
///
/// # Errors
/// [`BatchError::RecordManifest`], [`BatchError::RecordShards`] (with a hint of the shard to
/// run: a Slurm task re-run alone, `SLURM_ARRAY_TASK_ID`), [`BatchError::RecordMissions`];
/// [`BatchError::Resolve`], [`BatchError::ManifestNotUtf8`] and the record's own.
pub fn agree_on_record(
    manifest: &Path,
    out: &Path,
    sh: Shard,
    missions: usize,
) -> Result<BatchRecord, BatchError> {
    let abs = std::fs::canonicalize(manifest)
        .map_err(|source| BatchError::Resolve { path: manifest.to_owned(), source })?;
    if abs.to_str().is_none() {
        return Err(BatchError::ManifestNotUtf8 { path: abs });
    }
    let want = BatchRecord { manifest: abs, shards: sh.count, missions };
    let (path, found) = record_beside(out, &want)?;
    let record = path.display().to_string();
    let manifest = found.manifest.display().to_string();
    if found.manifest != want.manifest {
        return Err(BatchError::RecordManifest {
            record,
            recorded: manifest,
            this: want.manifest.display().to_string(),
        });
    }
    if found.shards != want.shards {
        // A Slurm task re-run alone is task 0 of an array of its own: its own id is the shard.
        let task = std::env::var("SLURM_ARRAY_TASK_ID").ok().and_then(|v| v.trim().parse().ok());
        let index =
            if sh.source == ShardSource::Argument { sh.index } else { task.unwrap_or(sh.index) };
        let hint = if index < found.shards {
            format!("pass --shard {index}/{} to run that shard of this batch", found.shards)
        } else {
            format!("this batch's shards are 0 to {}", found.shards - 1)
        };
        return Err(BatchError::RecordShards {
            record,
            manifest,
            recorded: found.shards,
            index: sh.index,
            count: sh.count,
            from: sh.source,
            hint,
        });
    }
    if found.missions != want.missions {
        return Err(BatchError::RecordMissions {
            record,
            manifest,
            recorded: found.missions,
            now: want.missions,
        });
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_shard_writes_the_record_and_the_others_must_agree_with_it() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let manifest = dir.path().join("m.toml");
        std::fs::write(&manifest, "").expect("written");
        let out = dir.path().join("shard-0.jsonl");
        let first = agree_on_record(&manifest, &out, Shard::new(0, 3).expect("a shard"), 14)
            .expect("the first shard");
        assert_eq!((first.shards, first.missions), (3, 14));
        let on_disk = read_record(&dir.path().join(RECORD_NAME)).expect("valid").expect("there");
        assert_eq!(on_disk, first);
        // Another shard of the same batch agrees.
        let out2 = dir.path().join("shard-2.jsonl");
        agree_on_record(&manifest, &out2, Shard::new(2, 3).expect("a shard"), 14).expect("agrees");
        let wrong = agree_on_record(&manifest, &out2, Shard::new(1, 4).expect("a shard"), 14);
        match wrong {
            Err(BatchError::RecordShards { recorded: 3, index: 1, count: 4, hint, .. }) => {
                assert_eq!(hint, "pass --shard 1/3 to run that shard of this batch");
            }
            other => panic!("expected RecordShards, got {other:?}"),
        }
        let changed = agree_on_record(&manifest, &out2, Shard::new(1, 3).expect("a shard"), 15);
        assert!(matches!(changed, Err(BatchError::RecordMissions { recorded: 14, now: 15, .. })));
        let other = dir.path().join("other.toml");
        std::fs::write(&other, "").expect("written");
        let another = agree_on_record(&other, &out2, Shard::new(1, 3).expect("a shard"), 14);
        assert!(matches!(another, Err(BatchError::RecordManifest { .. })));
    }
}
