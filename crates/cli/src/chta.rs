//! `saltus chta CHAIN.json`: the analysis on a chain file.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use saltus_chta::{Options, Resolution, Split};
use saltus_format::plan::PlanFile;
use saltus_format::table::plan_table;

use saltus_mission::check_plan;

use crate::EXIT_INFEASIBLE;

/// How hops along one segment are split.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SplitArg {
    /// N hops of R/N: the same N, a lower peak take-off speed.
    Equal,
    /// N - 1 hops at the longest range, then the remainder (the paper's Algorithm 4).
    Paper,
}

impl From<SplitArg> for Split {
    fn from(s: SplitArg) -> Self {
        match s {
            SplitArg::Equal => Self::Equal,
            SplitArg::Paper => Self::Paper,
        }
    }
}

/// Arguments of `saltus chta`.
#[derive(clap::Args)]
pub struct Args {
    /// The chain file (JSON).
    chain: PathBuf,
    /// Points per segment k; overrides the file's; absent in both: automatic.
    #[arg(long, value_name = "K")]
    points_per_segment: Option<usize>,
    /// Split of hops along a segment.
    #[arg(long, value_enum, default_value = "equal")]
    split: SplitArg,
    /// Print the plan as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `saltus chta`.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let path = &args.chain;
    let spec = saltus_format::chain::read(path)?;
    let resolution = match args.points_per_segment.or(spec.points_per_segment) {
        Some(k) => Resolution::Fixed(k),
        None => Options::default().resolution,
    };
    let options = Options { resolution, split: args.split.into(), ..Options::default() };
    let plan = saltus_chta::plan(&spec.chain, spec.start, spec.goal, &options)
        .with_context(|| format!("cannot plan on {}", path.display()))?;
    check_plan(&spec.chain, &plan)?;
    if args.json {
        crate::print_out(&crate::plan_json(&PlanFile::from_plan(&plan))?)?;
    } else {
        crate::print_out(&plan_table(&plan))?;
    }
    Ok(if plan.is_feasible() { ExitCode::SUCCESS } else { ExitCode::from(EXIT_INFEASIBLE) })
}
