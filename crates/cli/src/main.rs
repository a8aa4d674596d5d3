//! `saltus`: hopping mission planning on terrain.
//!
//! Exit codes: 0 a path exists (or the job succeeded), 1 no path exists, 2 invalid input,
//! 3 an internal error (a plan failed the independent check: a bug to report).

mod batch;
mod chta;
mod figure;
mod mission;
mod record;
mod run;
mod verify;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code: no constrained hopping path exists.
const EXIT_INFEASIBLE: u8 = 1;
/// Exit code: the input is invalid.
const EXIT_INVALID: u8 = 2;
/// Exit code: saltus broke its own promise (a printed plan failed the independent check).
const EXIT_INTERNAL: u8 = 3;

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
    /// Merge shard outputs of `saltus batch` into the lines of one run, sorted by id.
    Merge(batch::MergeArgs),
}

/// A failure that is saltus's fault, not the input's.
#[derive(Debug)]
struct Internal(String);

impl std::fmt::Display for Internal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "internal error (please report): {}", self.0)
    }
}

impl std::error::Error for Internal {}

fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Chta(args) => chta::run(&args),
        Command::Slice(args) => mission::run_slice(&args),
        Command::Plan(args) => mission::run_plan(&args),
        Command::Run(args) => run::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Merge(args) => batch::merge(&args),
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("saltus: error: {err:#}");
            let inconsistent = matches!(
                err.downcast_ref::<saltus_chta::PlanError>(),
                Some(saltus_chta::PlanError::Inconsistent(_))
            );
            if err.downcast_ref::<Internal>().is_some() || inconsistent {
                ExitCode::from(EXIT_INTERNAL)
            } else {
                ExitCode::from(EXIT_INVALID)
            }
        }
    }
}
