//! `saltus merge [--manifest MANIFEST.toml] OUT.jsonl SHARD.jsonl...`: the shards of a batch
//! into the lines of one run (`saltus_batch::merge`: each mission of the manifest exactly once,
//! in the natural order of the ids), written under the output's lock, with the summary and
//! figure of an unsharded batch.
//!
//! A mission missing from every shard, in two shards, or not of the manifest stops the merge
//! with exit 2 and writes nothing; the message names every shard to resume and the command that
//! resumes it.

use std::path::PathBuf;
use std::process::ExitCode;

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

/// Runs `saltus merge`.
pub fn merge(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    let merged = saltus_batch::merge(&args.shards, args.manifest.as_deref(), &args.out)?;
    for w in &merged.warnings {
        eprintln!("saltus: warning: {w}");
    }
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        crate::create_output_dir(dir)?;
    }
    // A batch still appending to the same output (or another merge) would lose its lines.
    let _lock = saltus_batch::OutputLock::take(&args.out, "wait for it to finish, then merge")?;
    crate::write_output(&args.out, merged.text.as_bytes())?;
    crate::print_out(&saltus_batch::summary(&merged.tally))?;
    let svg = args.out.with_extension("svg");
    crate::write_output(&svg, saltus_batch::summary_svg(&merged.tally).as_bytes())?;
    eprintln!(
        "saltus: merged {} missions{} into {} (figure {})",
        merged.tally.missions(),
        merged.manifest.map_or_else(String::new, |m| format!(", every mission of {}", m.display())),
        args.out.display(),
        svg.display()
    );
    Ok(ExitCode::SUCCESS)
}
