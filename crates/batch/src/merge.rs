//! The merge of a batch's shards into the lines of one run: each mission of the manifest
//! exactly once, in the natural order of the ids, with the summary of an unsharded batch.
//!
//! The manifest comes from the caller or from the batch's record beside the shards
//! (`saltus-batch.json`, which also gives the shard count). A mission missing from every shard,
//! in two shards, or not of the manifest is an error naming every shard to resume and the
//! command that resumes it; the lines are copied byte for byte.

use std::cmp::Ordering;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use saltus_format::batch::RECORD_NAME;

use crate::BatchError;
use crate::command::resume_command;
use crate::line::Line;
use crate::missions::Batch;
use crate::record::read_record;
use crate::results::{parse_line, read_complete};
use crate::tally::Tally;

/// Runs of ASCII digits and of everything else.
fn chunks(s: &str) -> impl Iterator<Item = &str> {
    let mut rest = s;
    std::iter::from_fn(move || {
        let digit = rest.chars().next()?.is_ascii_digit();
        let end = rest.find(|c: char| c.is_ascii_digit() != digit).unwrap_or(rest.len());
        let (head, tail) = rest.split_at(end);
        rest = tail;
        Some(head)
    })
}

/// Natural order: runs of digits compare as numbers (`jezero-5-2` before `jezero-5-10`), the
/// rest as text; ids equal that way (`m-01`, `m-1`) compare as text.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (chunks(a), chunks(b));
    loop {
        let (p, q) = match (x.next(), y.next()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(p), Some(q)) => (p, q),
        };
        let digits = |s: &str| s.starts_with(|c: char| c.is_ascii_digit());
        let o = if digits(p) && digits(q) {
            let (p, q) = (p.trim_start_matches('0'), q.trim_start_matches('0'));
            p.len().cmp(&q.len()).then_with(|| p.cmp(q))
        } else {
            p.cmp(q)
        };
        if o != Ordering::Equal {
            return o;
        }
    }
}

/// A complete line of a shard: which file, its text as written, and what it says.
struct Found {
    file: usize,
    text: String,
    line: Line,
}

/// Where a shard with no file given would write: the name of a given shard's file with its
/// shard number replaced (`results/shard-1.jsonl` for shard 1 of `results/shard-3.jsonl`).
fn like(path: &Path, its_shard: usize, shard: usize) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let number = its_shard.to_string();
    let parts: Vec<&str> = chunks(name).collect();
    let mut at = parts.iter().enumerate().filter(|(_, c)| **c == number).map(|(i, _)| i);
    let (Some(i), None) = (at.next(), at.next()) else { return None };
    let shard = shard.to_string();
    let mut out = String::new();
    for (j, c) in parts.iter().enumerate() {
        out.push_str(if j == i { &shard } else { c });
    }
    Some(path.with_file_name(out))
}

/// The report of what is missing: every shard to resume, how many of its missions are missing,
/// and the command that resumes it.
fn incomplete(
    (shard_files, out): (&[PathBuf], &Path),
    manifest: &Path,
    ids: &[&str],
    found: &BTreeMap<String, Found>,
    missing: &[usize],
    torn: &[usize],
    shards: Option<usize>,
) -> String {
    let file = |f: usize| shard_files[f].display().to_string();
    let mut msg = format!(
        "incomplete batch: {} of the {} missions of {} are missing, so nothing was written to {}; \
         resume {}, then merge again:",
        missing.len(),
        ids.len(),
        manifest.display(),
        out.display(),
        if shards.is_some() { "these shards" } else { "the shards that hold them" }
    );
    let Some(n) = shards else {
        let first: Vec<&str> = missing.iter().take(5).map(|&i| ids[i]).collect();
        let _ = write!(
            msg,
            "\n  missing: {}{} (no {} beside the shards says how the batch was sharded)",
            first.join(", "),
            if missing.len() > first.len() { ", ..." } else { "" },
            saltus_format::batch::RECORD_NAME
        );
        for &f in torn {
            let _ = write!(msg, "\n  {} ends in a torn line (a killed run)", file(f));
        }
        return msg;
    };
    // The file of each shard, from the shard of the missions it holds.
    let index: HashMap<&str, usize> = ids.iter().enumerate().map(|(i, id)| (*id, i)).collect();
    let mut files: BTreeMap<usize, usize> = BTreeMap::new();
    for f in found.values() {
        if let Some(&i) = index.get(f.line.id.as_str()) {
            files.entry(i % n).or_insert(f.file);
        }
    }
    let mut by_shard: BTreeMap<usize, usize> = BTreeMap::new();
    for &i in missing {
        *by_shard.entry(i % n).or_default() += 1;
    }
    for (k, count) in by_shard {
        let of = (ids.len() + n - 1 - k) / n;
        let out = files
            .get(&k)
            .map(|&f| shard_files[f].clone())
            .or_else(|| files.iter().find_map(|(&j, &f)| like(&shard_files[f], j, k)));
        let torn_note = match files.get(&k) {
            Some(f) if torn.contains(f) => format!(" ({} ends in a torn line)", file(*f)),
            Some(_) => String::new(),
            None => " (none of the files given holds it)".to_owned(),
        };
        let command = out.map_or_else(
            || {
                format!(
                    "saltus batch {} --out <its output> --shard {k}/{n} --resume",
                    manifest.display()
                )
            },
            |o| resume_command(manifest, &o, Some((k, n)), None),
        );
        let _ = write!(
            msg,
            "\n  shard {k}/{n}: {count} of its {of} missions missing{torn_note}: {command}"
        );
    }
    msg
}

/// What a merge says without failing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MergeWarning {
    /// A shard ends in a torn line of a mission another shard holds.
    Torn(PathBuf),
    /// No manifest given or recorded: nothing says whether a mission is missing.
    Unchecked,
}

impl std::fmt::Display for MergeWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Torn(path) => write!(
                f,
                "{} ends in a torn line (a killed run) of a mission another shard holds",
                path.display()
            ),
            Self::Unchecked => write!(
                f,
                "no --manifest and no {RECORD_NAME} beside the shards: cannot check that no \
                 mission is missing"
            ),
        }
    }
}

/// The shards merged, not yet written.
#[derive(Debug)]
pub struct Merged {
    /// Every line of the shards as it was written, in the natural order of the ids, each with
    /// its newline.
    pub text: String,
    /// Their tally (with how many lines in all, [`Tally::missions`]).
    pub tally: Tally,
    /// The manifest checked against: the caller's, or the record's.
    pub manifest: Option<PathBuf>,
    /// What to say before writing.
    pub warnings: Vec<MergeWarning>,
}

/// Merges the result files `shards`, checked complete against `manifest` (else the manifest of
/// the record beside the shards, else unchecked); `out` is where the caller will write them,
/// for the report of what is missing.
///
/// # Errors
/// [`BatchError::Twice`], [`BatchError::Unknown`], [`BatchError::Incomplete`]; the shards',
/// the record's and the manifest's own.
pub fn merge(
    shards: &[PathBuf],
    manifest: Option<&Path>,
    out: &Path,
) -> Result<Merged, BatchError> {
    // The lines are copied as they are: parsing and printing numbers again could change them.
    let mut found: BTreeMap<String, Found> = BTreeMap::new();
    let mut torn = Vec::new();
    for (file, path) in shards.iter().enumerate() {
        let c = read_complete(path)?;
        if c.torn {
            torn.push(file);
        }
        for l in c.lines {
            let line = parse_line(path, &l)?;
            if let Some(before) = found.get(&line.id) {
                return Err(BatchError::Twice {
                    id: line.id,
                    first: shards[before.file].display().to_string(),
                    second: path.display().to_string(),
                });
            }
            found.insert(line.id.clone(), Found { file, text: l.1, line });
        }
    }
    // The batch: the caller's manifest, or the record beside the shards.
    let mut record = None;
    for path in shards {
        if let Some(r) = read_record(&saltus_format::batch::record_path(path))? {
            record = Some(r);
            break;
        }
    }
    let manifest =
        manifest.map(Path::to_owned).or_else(|| record.as_ref().map(|r| r.manifest.clone()));
    let mut warnings = Vec::new();
    if let Some(manifest) = &manifest {
        let batch = Batch::load(manifest)?;
        // A merge holds every line already; the ids of the manifest are no more.
        let all: Vec<String> =
            batch.missions().iter().map(|x| x.map(|x| x.id)).collect::<Result<_, _>>().map_err(
                |source| BatchError::Draw { path: manifest.clone(), source: Box::new(source) },
            )?;
        let ids: Vec<&str> = all.iter().map(String::as_str).collect();
        let known: HashMap<&str, usize> = ids.iter().enumerate().map(|(i, id)| (*id, i)).collect();
        if let Some(f) = found.values().find(|f| !known.contains_key(f.line.id.as_str())) {
            return Err(BatchError::Unknown {
                file: shards[f.file].display().to_string(),
                id: f.line.id.clone(),
                manifest: manifest.display().to_string(),
            });
        }
        let missing: Vec<usize> = (0..ids.len()).filter(|&i| !found.contains_key(ids[i])).collect();
        if !missing.is_empty() {
            // The record's shard count, when it is the record of this manifest.
            let same = |r: &saltus_format::batch::BatchRecord| {
                std::fs::canonicalize(manifest).is_ok_and(|m| m == r.manifest)
            };
            let count = record.as_ref().filter(|r| same(r)).map(|r| r.shards);
            let report = incomplete((shards, out), manifest, &ids, &found, &missing, &torn, count);
            return Err(BatchError::Incomplete { missing: missing.len(), report });
        }
        warnings.extend(torn.iter().map(|&f| MergeWarning::Torn(shards[f].clone())));
    } else {
        if let Some(&f) = torn.first() {
            return Err(BatchError::Incomplete {
                missing: 1,
                report: format!(
                    "{} ends in a torn line (a killed run): its mission is missing, so nothing was \
                     written to {}; resume that shard (saltus batch ... --resume), then merge again",
                    shards[f].display(),
                    out.display()
                ),
            });
        }
        warnings.push(MergeWarning::Unchecked);
    }
    let mut lines: Vec<&Found> = found.values().collect();
    lines.sort_by(|a, b| natural_cmp(&a.line.id, &b.line.id));
    let mut text = String::new();
    let mut tally = Tally::default();
    for f in &lines {
        text.push_str(&f.text);
        text.push('\n');
        tally.add(&f.line);
    }
    Ok(Merged { text, tally, manifest, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_sort_in_natural_order() {
        let mut ids = ["m-10", "jezero-5-10", "m-01", "jezero-5-2", "m-1", "m-9", "a"];
        ids.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(ids, ["a", "jezero-5-2", "jezero-5-10", "m-01", "m-1", "m-9", "m-10"]);
    }

    #[test]
    fn a_missing_shard_is_named_after_a_given_one() {
        let like_it = |p: &str, its, shard| like(Path::new(p), its, shard);
        assert_eq!(
            like_it("results/shard-3.jsonl", 3, 1),
            Some(PathBuf::from("results/shard-1.jsonl"))
        );
        // Its number twice in the name, or not at all: no guess.
        assert_eq!(like_it("results/3-shard-3.jsonl", 3, 1), None);
        assert_eq!(like_it("results/shard-13.jsonl", 3, 1), None);
    }
}
