//! `saltus`: hopping mission planning on terrain.
//!
//! Exit codes: 0 a path exists (or the job succeeded), 1 no path exists, 2 invalid input,
//! 3 an internal error (a plan failed the independent check: a bug to report), 4 an output
//! could not be written (an unwritable place, a full disk), 128 + the signal (130 for SIGINT,
//! 143 for SIGTERM) a `saltus batch` stopped by that signal, cleanly: every line in its output
//! whole, `--resume` finishes it.

mod batch;
mod chta;
mod guard;
mod merge;
mod mission;
mod record;
mod route;
mod run;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code: no constrained hopping path exists.
const EXIT_INFEASIBLE: u8 = 1;
/// Exit code: the input is invalid.
const EXIT_INVALID: u8 = 2;
/// Exit code: saltus broke its own promise (a printed plan failed the independent check).
const EXIT_INTERNAL: u8 = 3;
/// Exit code: an output could not be written.
const EXIT_IO: u8 = 4;
/// Exit code of a batch stopped by a signal, less the signal's number (the shell's convention).
const EXIT_INTERRUPTED_BASE: i32 = 128;

#[derive(Parser)]
#[command(name = "saltus", version, about = "Constrained hopping mission planning on terrain")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the constrained hopping traversability analysis on a chain file.
    Chta(chta::Args),
    /// Slice terrain along the vertical plane through start and goal into a chain file.
    Slice(mission::SliceArgs),
    /// Plan a scenario on its terrain: slice, analyse, lift into 3-D and check on the terrain.
    Plan(mission::PlanArgs),
    /// The main job: plan a scenario and replay it in Monte Carlo, writing every output.
    Run(run::RunArgs),
    /// Plan every mission of a manifest, in parallel, resumable and shardable.
    Batch(batch::BatchArgs),
    /// Merge shard outputs of `saltus batch` into the lines of one run, checked complete
    /// against the manifest, in the natural order of the ids.
    Merge(merge::MergeArgs),
}

/// A failure that is saltus's fault, not the input's.
#[derive(Debug, thiserror::Error)]
#[error("internal error (please report): {0}")]
struct Internal(String);

/// An output saltus could not write: neither the input's fault nor saltus's.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {what}")]
struct Io {
    /// What, like `/out/plan.json` or `the rerun recording /out/recording.rrd`.
    what: String,
    /// Why; it follows in the error chain.
    source: std::io::Error,
}

/// Writes an output file atomically ([`saltus_format::write_atomically`]).
fn write_output(path: &std::path::Path, bytes: &[u8]) -> Result<(), Io> {
    saltus_format::write_atomically(path, bytes)
        .map_err(|source| Io { what: path.display().to_string(), source })
}

/// Prints `text` on stdout: a closed or full stdout is an [`Io`] error, not a panic.
fn print_out(text: &str) -> Result<(), Io> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|source| Io { what: "the standard output".to_owned(), source })
}

/// The plan file as JSON; an encoding failure is a bug.
fn plan_json(file: &saltus_format::plan::PlanFile) -> Result<String, Internal> {
    file.to_json().map_err(|e| Internal(format!("cannot encode the plan: {e}")))
}

/// A progress bar of `len` steps in the style of `template` on stderr; hidden unless `shown`.
fn progress_bar(len: u64, template: &str, shown: bool) -> indicatif::ProgressBar {
    if !shown {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}

/// Creates an output folder and its parents.
fn create_output_dir(path: &std::path::Path) -> Result<(), Io> {
    std::fs::create_dir_all(path)
        .map_err(|source| Io { what: format!("the folder {}", path.display()), source })
}

fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Chta(args) => chta::run(&args),
        Command::Slice(args) => mission::run_slice(&args),
        Command::Plan(args) => mission::run_plan(&args),
        Command::Run(args) => run::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Merge(args) => merge::merge(&args),
    }
}

/// Whether `err` is saltus's own fault: an [`Internal`] error or an inconsistency the analysis
/// found in itself.
fn is_internal(err: &anyhow::Error) -> bool {
    err.downcast_ref::<Internal>().is_some()
        || err.downcast_ref::<saltus_batch::BatchError>().is_some_and(|e| e.is_internal())
        || err.downcast_ref::<saltus_mission::MissionError>().is_some_and(|e| e.is_internal())
        || err.downcast_ref::<saltus_route::RouteError>().is_some_and(|e| e.is_internal())
        || matches!(
            err.downcast_ref::<saltus_chta::PlanError>(),
            Some(saltus_chta::PlanError::Inconsistent(_))
        )
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("saltus: error: {err:#}");
            if is_internal(&err) {
                ExitCode::from(EXIT_INTERNAL)
            } else if err.downcast_ref::<Io>().is_some()
                || err.downcast_ref::<saltus_batch::BatchError>().is_some_and(|e| e.is_output())
            {
                ExitCode::from(EXIT_IO)
            } else {
                ExitCode::from(EXIT_INVALID)
            }
        }
    }
}
