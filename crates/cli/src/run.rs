//! `saltus run SCENARIO.toml`: the main job. Plan, Monte-Carlo replay (open and closed
//! loop), and every output in a folder.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use nalgebra::Point3;
use saltus_chta::Plan;
use saltus_chta::risk::Objective;
use saltus_format::scenario::Scenario;
use saltus_lift::{Hop3d, lift};
use saltus_montecarlo::{
    ClosedLoop, Config, OpenLoop, ReplayError, World, closed_loop, open_loop, wilson95,
};
use serde::Serialize;

use saltus_mission::{Mission, Planner, Replanner, plan_checked, risk_options};

use crate::mission::{plan_file, recorded};
use crate::{EXIT_INFEASIBLE, figure};

/// Arguments of `saltus run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scenario (TOML).
    scenario: PathBuf,
    /// Output folder; default out/NAME/, NAME the scenario's name.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seed of the Monte-Carlo draws (default: the scenario's, else 1).
    #[arg(long)]
    seed: Option<u64>,
    /// Monte-Carlo runs (default: the scenario's, else 100).
    #[arg(long)]
    runs: Option<usize>,
    /// Write no recordings (by default recording.rrd and recording.mcap in the output folder).
    #[arg(long, conflicts_with_all = ["rrd", "mcap", "spawn"])]
    no_recordings: bool,
    #[command(flatten)]
    record: crate::record::RecordArgs,
}

/// The robust hop choice by default: plans keep this far from the cone limits.
const ROBUST_MARGIN_DEG: f64 = 5.0;
/// The robust hop choice by default: share of each speed bound kept in reserve.
const ROBUST_SPEED_SHARE: f64 = 0.05;
/// The threshold of the `min_success` closed loop when the scenario sets none.
const DEFAULT_MIN_SUCCESS: f64 = 0.95;

#[derive(Serialize)]
struct Robust<'a> {
    cone_margin_deg: f64,
    speed_margin_share: f64,
    closed_loop: &'a ClosedLoop,
}

/// One closed loop of `closed_loops`, as in montecarlo.json.
#[derive(Serialize)]
struct ClosedLoopEntry<'a> {
    planner: &'static str,
    min_success: Option<f64>,
    runs: usize,
    success_rate: f64,
    wilson95: [f64; 2],
    /// The predicted mission success of the planner's first plan (from the start).
    predicted_success: Option<f64>,
    hops: Option<saltus_montecarlo::Stats>,
    final_error_m: Option<saltus_montecarlo::Stats>,
    failures: &'a saltus_montecarlo::Failures,
    replans: u64,
    /// min_success only: replans where no plan reached the threshold and the safest flew.
    #[serde(skip_serializing_if = "Option::is_none")]
    replans_below_min_success: Option<u64>,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    replan_errors: &'a [saltus_montecarlo::FailedReplan],
}

#[derive(Serialize)]
struct MonteCarloFile<'a> {
    seed: u64,
    runs: usize,
    noise: &'a saltus_montecarlo::Noise,
    drift: &'a saltus_montecarlo::Drift,
    open_loop: &'a OpenLoop,
    closed_loops: Vec<ClosedLoopEntry<'a>>,
    /// Deprecated: the fewest-hops entry of `closed_loops`.
    closed_loop: &'a ClosedLoop,
    /// Deprecated: only when the scenario sets a robust margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    robust: Option<Robust<'a>>,
}

fn write(path: &std::path::Path, text: &str) -> Result<(), crate::Io> {
    crate::write_output(path, text.as_bytes())
}

/// A progress bar with rate and ETA on stderr, hidden when stdout is not a terminal.
fn progress_bar(len: u64) -> indicatif::ProgressBar {
    use std::io::IsTerminal as _;
    if !std::io::stdout().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg:20} {bar:40} {pos}/{len} runs, {per_sec}, ETA {eta}",
    ) {
        bar.set_style(style);
    }
    bar
}

/// The robust rules: the scenario's narrowed by the margins.
///
/// # Errors
/// When a margin leaves nothing of a cone, naming the key and the rule.
fn robust_rules(
    scenario: &Scenario,
    margin_deg: f64,
    speed_share: f64,
) -> anyhow::Result<saltus_rules::Rules> {
    let given = scenario.montecarlo.robust_cone_margin_deg.is_some();
    scenario.rules.with_margin(margin_deg, speed_share).with_context(|| {
        format!(
            "montecarlo.robust_cone_margin_deg = {margin_deg}{}: the robust closed loop's margin \
             is too wide for a cone of the rules",
            if given { "" } else { " (the default)" }
        )
    })
}

fn replay_failed(what: &str) -> impl FnOnce(ReplayError) -> crate::Internal + '_ {
    move |e| crate::Internal(format!("{what}: {e}"))
}

/// Runs `saltus run`.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = read_scenario(args)?;
    let (margins, strict) = robust_margins(&scenario, args)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    crate::create_output_dir(&out)?;
    let viewer = if args.record.spawn { Some(crate::record::viewer()?) } else { None };
    let recording = |default: &str, given: &Option<PathBuf>| {
        (!args.no_recordings).then(|| given.clone().unwrap_or_else(|| out.join(default)))
    };
    let (rrd, mcap) = (
        recording("recording.rrd", &args.record.rrd),
        recording("recording.mcap", &args.record.mcap),
    );
    let m = Mission::prepare(scenario)?;
    let plan = m.plan(true)?;
    write(&out.join("plan.json"), &crate::plan_json(&plan_file(&m, &plan))?)?;
    write(&out.join("plan.svg"), &crate::mission::plan_svg(&m, &plan)?)?;
    let hops = lift(&plan, &m.slice, m.chain.gravity());
    if !plan.is_feasible() {
        let mission = recorded(&m, &plan, &hops, None);
        crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
        crate::print_out(&crate::chta::table(&plan))?;
        return Ok(ExitCode::from(EXIT_INFEASIBLE));
    }
    let cast = m.replay_cast().map_err(|e| crate::Internal(e.to_string()))?;
    let world = m.replay_world(&cast);
    let config = saltus_mission::montecarlo_config(&m.scenario, args.seed, args.runs);
    let loops = 3 + usize::from(strict.is_some());
    let bar = progress_bar(((1 + loops) * config.runs) as u64);
    let tick = || bar.inc(1);
    bar.set_message("open loop");
    let open = open_loop(&world, &hops, &config, &tick).map_err(replay_failed("open loop"))?;
    let goal = Point3::from(m.slice.world(m.slice.chain_goal()));
    let ends = (hops[0].takeoff, goal);
    let closed = closed_loops(&m, &plan, &world, ends, &config, &bar)?;
    let robust = robust_closed_loop(&m, strict.as_ref(), &world, ends, &config, &bar)?;
    bar.finish_and_clear();
    let entries: Vec<ClosedLoopEntry<'_>> = closed
        .iter()
        .map(|(planner, c, first, below)| entry(*planner, c, *first, *below, config.runs))
        .collect();
    let file = MonteCarloFile {
        seed: config.seed,
        runs: config.runs,
        noise: &config.noise,
        drift: &config.drift,
        open_loop: &open,
        closed_loops: entries,
        closed_loop: &closed[0].1,
        robust: robust.as_ref().zip(margins).map(|(c, (deg, share))| Robust {
            cone_margin_deg: deg,
            speed_margin_share: share,
            closed_loop: c,
        }),
    };
    write_figures(&out, &m, &plan, &hops, &file)?;
    // Last: a recording that cannot be written leaves every other output in place.
    let replay = saltus_record::Replay {
        config: &config,
        open_loop: &open,
        closed_loops: closed
            .iter()
            .map(|(p, c, first, _)| saltus_record::ClosedLoopReplay {
                planner: p.name(),
                closed: c,
                predicted_success: *first,
            })
            .collect(),
    };
    let mission = recorded(&m, &plan, &hops, Some(replay));
    crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
    crate::print_out(&summary(&plan, &config, &open, &file, margins.zip(robust.as_ref()), &out))?;
    Ok(ExitCode::SUCCESS)
}

/// The scenario of `saltus run`, which must route along the line.
fn read_scenario(args: &RunArgs) -> anyhow::Result<Scenario> {
    let scenario = saltus_format::scenario::read(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    if scenario.routing == saltus_format::scenario::Routing::Waypoints {
        anyhow::bail!(
            "invalid scenario {}: routing = \"waypoints\" is planned by `saltus plan` so far; \
             `saltus run` replays plans along the line (routing = \"line\")",
            args.scenario.display()
        );
    }
    Ok(scenario)
}

/// The margins (deg, share of speed) of the deprecated margins' closed loop, which runs only
/// when the scenario asks for it, and the rules they narrow, checked before any work.
fn robust_margins(
    scenario: &Scenario,
    args: &RunArgs,
) -> anyhow::Result<(Option<Margins>, Option<saltus_rules::Rules>)> {
    let mc = scenario.montecarlo;
    let margins =
        (mc.robust_cone_margin_deg.is_some() || mc.robust_speed_margin.is_some()).then(|| {
            (
                mc.robust_cone_margin_deg.unwrap_or(ROBUST_MARGIN_DEG),
                mc.robust_speed_margin.unwrap_or(ROBUST_SPEED_SHARE),
            )
        });
    // Before any work: a margin that empties a cone would make every robust replan fail.
    let strict = margins
        .map(|(deg, share)| robust_rules(scenario, deg, share))
        .transpose()
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    Ok((margins, strict))
}

/// The margins of the robust hop choice: cones narrowed by this at each end, deg; share of each
/// speed bound kept in reserve.
type Margins = (f64, f64);

/// A planner's closed loop, the predicted success of its first plan, and its replans below
/// min_success.
type PlannerLoop = (Planner, ClosedLoop, Option<f64>, u64);

/// The closed loop of each planner from the start to the goal (`ends`), with the predicted
/// success of its first plan and its replans below min_success.
fn closed_loops(
    m: &Mission,
    plan: &Plan,
    world: &World<'_>,
    (start, goal): (Point3<f64>, Point3<f64>),
    config: &Config,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<PlannerLoop>> {
    let tick = || bar.inc(1);
    let threshold = match m.scenario.objective {
        Objective::MinSuccess(p) => p,
        _ => DEFAULT_MIN_SUCCESS,
    };
    // Replanning from where the robot is with each planner; the replay always judges landings
    // by the scenario's own limits.
    // The risk-aware planners share one replanner: they plan from one search, and their loops
    // draw the same noise, so they often stand on the same spot.
    let mut closed = Vec::new();
    let rules = &m.scenario.rules;
    let paper = Replanner::new(&m.scenario, &m.terrain, rules.clone(), &[Planner::FewestHops]);
    let risk_aware = [Planner::Safest, Planner::MinSuccess(threshold)];
    let risk = Replanner::new(&m.scenario, &m.terrain, rules.clone(), &risk_aware);
    for planner in [Planner::FewestHops, Planner::Safest, Planner::MinSuccess(threshold)] {
        bar.set_message(format!("closed loop, {}", planner.name()));
        let replanner = if planner.objective().is_some() { &risk } else { &paper };
        let replan = |at: Point3<f64>, left: usize| replanner.replan(planner, at, left);
        let result = closed_loop(world, (start, goal), &replan, config, &tick)
            .map_err(replay_failed("closed loop"))?;
        let first = match planner.objective() {
            // The risk-aware loops fly this plan first; the replanner made it already.
            Some(_) => {
                replanner.predicted_success(planner, start, config.max_hops).map_err(|e| {
                    anyhow::anyhow!("closed loop, {}: the first plan: {e}", planner.name())
                })?
            }
            None => fewest_hops_prediction(m, plan)?,
        };
        closed.push((planner, result, first, replanner.below_min_success(planner)));
    }
    Ok(closed)
}

/// The deprecated margins' closed loop, replanning by the `strict` rules, if any.
fn robust_closed_loop(
    m: &Mission,
    strict: Option<&saltus_rules::Rules>,
    world: &World<'_>,
    ends: (Point3<f64>, Point3<f64>),
    config: &Config,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Option<ClosedLoop>> {
    let Some(rules) = strict else { return Ok(None) };
    let tick = || bar.inc(1);
    bar.set_message("closed loop, margins");
    let replanner = Replanner::new(&m.scenario, &m.terrain, rules.clone(), &[Planner::FewestHops]);
    let replan = |at: Point3<f64>, left: usize| replanner.replan(Planner::FewestHops, at, left);
    Ok(Some(
        closed_loop(world, ends, &replan, config, &tick)
            .map_err(replay_failed("robust closed loop"))?,
    ))
}

/// Writes montecarlo.json and the figures of the replay into `out`.
fn write_figures(
    out: &std::path::Path,
    m: &Mission,
    plan: &Plan,
    hops: &[Hop3d],
    file: &MonteCarloFile<'_>,
) -> anyhow::Result<()> {
    let open = file.open_loop;
    let mut json = serde_json::to_string_pretty(file)
        .map_err(|e| crate::Internal(format!("cannot encode the Monte-Carlo results: {e}")))?;
    json.push('\n');
    write(&out.join("montecarlo.json"), &json)?;
    write(&out.join("landing-errors.svg"), &figure::boxplot_svg(open))?;
    write(
        &out.join("trajectories-top.svg"),
        &figure::trajectories_svg(m, hops, open, figure::View::Top),
    )?;
    write(
        &out.join("trajectories-side.svg"),
        &figure::trajectories_svg(m, hops, open, figure::View::Side),
    )?;
    let observed: Vec<(&str, f64, [f64; 2], f64)> = file
        .closed_loops
        .iter()
        .filter_map(|e| e.hops.map(|h| (e.planner, e.success_rate, e.wilson95, h.median)))
        .collect();
    let frontier = plan.risk.as_ref().map_or(&[][..], |r| &r.frontier[..]);
    write(&out.join("frontier.svg"), &figure::frontier_svg(frontier, &observed))?;
    Ok(())
}

/// The predicted mission success of the paper's plan from the start: the main plan's when it
/// was made for that objective, else a plan for it.
fn fewest_hops_prediction(m: &Mission, main: &Plan) -> anyhow::Result<Option<f64>> {
    if let Some(r) = main.risk.as_ref().filter(|r| r.objective == Objective::FewestHops) {
        return Ok(Some(r.predicted_success));
    }
    let mut risk = risk_options(&m.scenario, false);
    risk.objective = Objective::FewestHops;
    let plan = plan_checked(&m.scenario, &m.terrain, &m.slice, &m.chain, Some(risk))?;
    Ok(plan.risk.map(|r| r.predicted_success))
}

fn entry(
    planner: Planner,
    c: &ClosedLoop,
    predicted_success: Option<f64>,
    below: u64,
    runs: usize,
) -> ClosedLoopEntry<'_> {
    let failed: u64 = c.failures.values().sum();
    let runs_u = runs as u64;
    ClosedLoopEntry {
        planner: planner.name(),
        min_success: match planner {
            Planner::MinSuccess(p) => Some(p),
            _ => None,
        },
        runs,
        success_rate: c.success_rate,
        wilson95: wilson95(runs_u.saturating_sub(failed), runs_u),
        predicted_success,
        hops: c.hops,
        final_error_m: c.final_error_m,
        failures: &c.failures,
        replans: c.replans,
        replans_below_min_success: matches!(planner, Planner::MinSuccess(_)).then_some(below),
        replan_errors: &c.replan_errors,
    }
}

/// The summary `saltus run` prints.
fn summary(
    plan: &Plan,
    config: &Config,
    open: &OpenLoop,
    file: &MonteCarloFile<'_>,
    robust: Option<((f64, f64), &ClosedLoop)>,
    out: &std::path::Path,
) -> String {
    use std::fmt::Write as _;
    let mut text = crate::chta::table(plan);
    let _ = writeln!(
        text,
        "Monte Carlo: {} runs, seed {}, {} take-off draws per landing",
        config.runs, config.seed, config.drift.samples
    );
    for l in &open.landings {
        if let Some(e) = l.error_m {
            let _ = writeln!(
                text,
                "  open loop, landing {}: error median {:.2} m, q3 {:.2} m, max {:.2} m over {} trajectories",
                l.hop, e.median, e.q3, e.max, l.trajectories
            );
        }
    }
    let _ = writeln!(
        text,
        "  closed loop      success   95 % interval    predicted  median hops  failures"
    );
    for e in &file.closed_loops {
        let name = match e.min_success {
            Some(p) => format!("{} {p}", e.planner),
            None => e.planner.to_owned(),
        };
        let failures: Vec<String> = e.failures.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let _ = writeln!(
            text,
            "  {name:16} {:6.1} %   [{:5.1}, {:5.1}] %   {:>7}    {:>5}        {}",
            100.0 * e.success_rate,
            100.0 * e.wilson95[0],
            100.0 * e.wilson95[1],
            e.predicted_success.map_or_else(|| "-".to_owned(), |p| format!("{:.1} %", 100.0 * p)),
            e.hops.map_or_else(|| "-".to_owned(), |h| format!("{}", h.median)),
            if failures.is_empty() { "-".to_owned() } else { failures.join(", ") }
        );
        if let Some(first) = e.replan_errors.first() {
            let _ = writeln!(
                text,
                "    {} replans failed (replan_error); the first, run {} replan {}: {}",
                e.replan_errors.len(),
                first.run,
                first.replan,
                first.message
            );
        }
    }
    if let Some(((deg, share), r)) = robust {
        let _ = writeln!(
            text,
            "  closed loop with {deg} deg and {:.0} % margins (deprecated): success {:.0} %",
            100.0 * share,
            100.0 * r.success_rate
        );
    }
    let _ = writeln!(text, "wrote {}", out.display());
    text
}
