//! `saltus chta CHAIN.json`: the analysis on a chain file.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use saltus_chta::{Options, Outcome, Plan, Resolution, Split};
use saltus_format::plan::{PlanFile, reason};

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

/// The plan as a readable table.
pub fn table(plan: &Plan) -> String {
    let mut out = String::new();
    match &plan.outcome {
        Outcome::Infeasible(u) => {
            let _ = writeln!(out, "infeasible: {}", reason(u));
            return out;
        }
        Outcome::Unsafe(u) => {
            let _ = writeln!(out, "infeasible: {}", saltus_format::plan::unsafe_reason(u));
            frontier(&mut out, plan);
            return out;
        }
        Outcome::Feasible(_) => {}
    }
    let _ = writeln!(
        out,
        "feasible: {} hops (at least {} by the reach), total take-off speed {:.3} m/s, {} points \
         per segment, split {}",
        plan.hops().len(),
        plan.lower_bound_hops,
        plan.total_takeoff_speed(),
        plan.points_per_segment,
        saltus_format::plan::split_name(plan.split),
    );
    let _ = writeln!(
        out,
        "{:>4}  {:>22}  {:>22}  {:>8}  {:>7}  {:>8}  {:>7}  {:>7}  {:>7}  binding",
        "hop",
        "take-off [x, z] m",
        "landing [x, z] m",
        "angle°",
        "v m/s",
        "land°",
        "vl m/s",
        "t s",
        "success"
    );
    for (i, h) in plan.hops().iter().enumerate() {
        let _ = writeln!(
            out,
            "{:>4}  {:>22}  {:>22}  {:>8.3}  {:>7.3}  {:>8.3}  {:>7.3}  {:>7.3}  {:>7}  {}",
            i + 1,
            format!("[{:.3}, {:.3}]", h.takeoff.x, h.takeoff.z),
            format!("[{:.3}, {:.3}]", h.landing.x, h.landing.z),
            h.takeoff_angle_rad.to_degrees(),
            h.takeoff_speed,
            h.landing_angle_rad.to_degrees(),
            h.landing_speed,
            h.flight_time_s,
            h.success_probability.map_or_else(|| "-".to_owned(), |p| format!("{:.1} %", 100.0 * p)),
            h.binding.iter().map(|c| c.name()).collect::<Vec<_>>().join(", "),
        );
    }
    if let Some(r) = &plan.risk {
        let (name, _) = saltus_format::plan::objective_name(r.objective);
        let _ = writeln!(
            out,
            "objective {name}: predicted mission success {:.1} %",
            100.0 * r.predicted_success
        );
    }
    frontier(&mut out, plan);
    out
}

/// The frontier line, when the plan has one.
fn frontier(out: &mut String, plan: &Plan) {
    if let Some(r) = plan.risk.as_ref().filter(|r| !r.frontier.is_empty()) {
        let points: Vec<String> = r
            .frontier
            .iter()
            .map(|f| format!("{} hops {:.1} %", f.hops, 100.0 * f.predicted_success))
            .collect();
        let _ = writeln!(out, "best predicted success with at most: {}", points.join(", "));
    }
}

/// The most bytes of a chain file read: about 500 000 segments, a quarter of what the planner
/// takes at its least resolution (its limit is 2 000 000 nodes). Parsing holds a few times the
/// file's size, so a larger file is refused before it is read.
const MAX_CHAIN_BYTES: u64 = 64 << 20;

/// The text of the chain file at `path`, refused before it is read when it is too large to plan.
fn read_chain_text(path: &std::path::Path) -> anyhow::Result<String> {
    let cannot = || format!("cannot read the chain file {}", path.display());
    let len = std::fs::metadata(path).with_context(cannot)?.len();
    if len > MAX_CHAIN_BYTES {
        anyhow::bail!(
            "invalid chain file {}: it has {len} bytes; at most {MAX_CHAIN_BYTES} are read (about \
             500 000 segments; the planner takes at most 2 000 000 nodes)",
            path.display()
        );
    }
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut std::io::Read::take(std::fs::File::open(path).with_context(cannot)?, MAX_CHAIN_BYTES),
        &mut text,
    )
    .with_context(cannot)?;
    Ok(text)
}

/// Runs `saltus chta`.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let path = &args.chain;
    let text = read_chain_text(path)?;
    let spec = saltus_format::chain::parse(&text)
        .with_context(|| format!("invalid chain file {}", path.display()))?;
    drop(text);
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
        crate::print_out(&table(&plan))?;
    }
    Ok(if plan.is_feasible() { ExitCode::SUCCESS } else { ExitCode::from(EXIT_INFEASIBLE) })
}
