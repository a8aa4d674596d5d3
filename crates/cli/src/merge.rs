//! `saltus merge [--manifest MANIFEST.toml] OUT.jsonl SHARD.jsonl...`: the shards of a batch
//! into the lines of one run, each mission of the manifest exactly once, in the natural order of
//! the ids, with the summary and figure of an unsharded batch.
//!
//! The manifest comes from `--manifest` or from the batch's record beside the shards
//! (`saltus-batch.json`, which also gives the shard count). A mission missing from every shard,
//! in two shards, or not of the manifest stops the merge with exit 2 and writes nothing; the
//! message names every shard to resume and the command that resumes it.

use std::cmp::Ordering;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::batch::{Line, load_batch, parse, read_complete, read_record, resume_command};

/// Arguments of `saltus merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The batch's manifest: every mission it makes must be in the shards exactly once
    /// (default: the manifest of the batch record, saltus-batch.json, beside the shards).
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// The merged results (and its summary figure beside it, .svg).
    out: PathBuf,
    /// Shard outputs.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
}

/// Shards that do not add up to their batch.
#[derive(Debug, thiserror::Error)]
enum MergeError {
    #[error(
        "mission `{id}` is in both {first} and {second}: a shard was run twice with different \
         shard counts, or one shard's output was given twice; nothing written"
    )]
    Twice { id: String, first: String, second: String },
    #[error(
        "{file}: mission `{id}` is not a mission of {manifest}: these are the shards of another \
         batch; nothing written"
    )]
    Unknown { file: String, id: String, manifest: String },
    #[error("{0}")]
    Incomplete(String),
}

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
pub(crate) fn natural_cmp(a: &str, b: &str) -> Ordering {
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
    args: &MergeArgs,
    manifest: &Path,
    ids: &[&str],
    found: &BTreeMap<String, Found>,
    missing: &[usize],
    torn: &[usize],
    shards: Option<usize>,
) -> String {
    let file = |f: usize| args.shards[f].display().to_string();
    let mut msg = format!(
        "incomplete batch: {} of the {} missions of {} are missing, so nothing was written to {}; \
         resume {}, then merge again:",
        missing.len(),
        ids.len(),
        manifest.display(),
        args.out.display(),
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
            .map(|&f| args.shards[f].clone())
            .or_else(|| files.iter().find_map(|(&j, &f)| like(&args.shards[f], j, k)));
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

/// Runs `saltus merge`.
pub fn merge(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    // The lines are copied as they are: parsing and printing numbers again could change them.
    let mut found: BTreeMap<String, Found> = BTreeMap::new();
    let mut torn = Vec::new();
    for (file, path) in args.shards.iter().enumerate() {
        let c = read_complete(path)?;
        if c.torn {
            torn.push(file);
        }
        for l in c.lines {
            let line: Line = parse(path, &l)?;
            if let Some(before) = found.get(&line.id) {
                return Err(MergeError::Twice {
                    id: line.id,
                    first: args.shards[before.file].display().to_string(),
                    second: path.display().to_string(),
                }
                .into());
            }
            found.insert(line.id.clone(), Found { file, text: l.1, line });
        }
    }
    // The batch: --manifest, or the record beside the shards.
    let mut record = None;
    for path in &args.shards {
        if let Some(r) = read_record(&saltus_format::batch::record_path(path))? {
            record = Some(r);
            break;
        }
    }
    let manifest = args.manifest.clone().or_else(|| record.as_ref().map(|r| r.manifest.clone()));
    if let Some(manifest) = &manifest {
        let (m, terrains) = load_batch(manifest)?;
        // A merge holds every line already; the ids of the manifest are no more.
        let all: Vec<String> = crate::batch::Missions::new(&m, &terrains)
            .iter()
            .map(|x| x.map(|x| x.id))
            .collect::<anyhow::Result<_>>()?;
        let ids: Vec<&str> = all.iter().map(String::as_str).collect();
        let known: HashMap<&str, usize> = ids.iter().enumerate().map(|(i, id)| (*id, i)).collect();
        if let Some(f) = found.values().find(|f| !known.contains_key(f.line.id.as_str())) {
            return Err(MergeError::Unknown {
                file: args.shards[f.file].display().to_string(),
                id: f.line.id.clone(),
                manifest: manifest.display().to_string(),
            }
            .into());
        }
        let missing: Vec<usize> = (0..ids.len()).filter(|&i| !found.contains_key(ids[i])).collect();
        if !missing.is_empty() {
            // The record's shard count, when it is the record of this manifest.
            let same = |r: &saltus_format::batch::BatchRecord| {
                std::fs::canonicalize(manifest).is_ok_and(|m| m == r.manifest)
            };
            let shards = record.as_ref().filter(|r| same(r)).map(|r| r.shards);
            let report = incomplete(args, manifest, &ids, &found, &missing, &torn, shards);
            return Err(MergeError::Incomplete(report).into());
        }
        for &f in &torn {
            eprintln!(
                "saltus: warning: {} ends in a torn line (a killed run) of a mission another shard holds",
                args.shards[f].display()
            );
        }
    } else {
        if let Some(&f) = torn.first() {
            return Err(MergeError::Incomplete(format!(
                "{} ends in a torn line (a killed run): its mission is missing, so nothing was \
                 written to {}; resume that shard (saltus batch ... --resume), then merge again",
                args.shards[f].display(),
                args.out.display()
            ))
            .into());
        }
        eprintln!(
            "saltus: warning: no --manifest and no {} beside the shards: cannot check that no \
             mission is missing",
            saltus_format::batch::RECORD_NAME
        );
    }
    let mut lines: Vec<&Found> = found.values().collect();
    lines.sort_by(|a, b| natural_cmp(&a.line.id, &b.line.id));
    let mut text = String::new();
    for f in &lines {
        text.push_str(&f.text);
        text.push('\n');
    }
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        crate::create_output_dir(dir)?;
    }
    // A batch still appending to the same output (or another merge) would lose its lines.
    let _lock = crate::guard::OutputLock::take(&args.out, "wait for it to finish, then merge")?;
    crate::write_output(&args.out, text.as_bytes())?;
    let mut tally = crate::batch::Tally::default();
    for f in &lines {
        tally.add(&f.line);
    }
    crate::print_out(&crate::batch::summary(&tally))?;
    let svg = args.out.with_extension("svg");
    crate::write_output(&svg, crate::batch::summary_svg(&tally).as_bytes())?;
    eprintln!(
        "saltus: merged {} missions{} into {} (figure {})",
        lines.len(),
        manifest.map_or_else(String::new, |m| format!(", every mission of {}", m.display())),
        args.out.display(),
        svg.display()
    );
    Ok(ExitCode::SUCCESS)
}
