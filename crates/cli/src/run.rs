//! `saltus run SCENARIO.toml`: the main job. Plan, Monte-Carlo replay (open and closed
//! loop), and every output in a folder.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use saltus_format::scenario::Scenario;
use saltus_lift::{TerrainCheck, lift};
use saltus_montecarlo::{
    ClosedLoop, Config, OpenLoop, ReplanError, Replanned, ReplayError, World, closed_loop,
    open_loop,
};
use saltus_terrain::Terrain;
use serde::Serialize;

use crate::mission::{plan_checked, plan_file, plan_mission, prepare, slice_and_chain};
use crate::{EXIT_INFEASIBLE, figure};

/// Arguments of `saltus run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scenario (TOML).
    scenario: PathBuf,
    /// Output folder; default out/<scenario name>/.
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

#[derive(Serialize)]
struct Robust<'a> {
    cone_margin_deg: f64,
    speed_margin_share: f64,
    closed_loop: &'a ClosedLoop,
}

#[derive(Serialize)]
struct MonteCarloFile<'a> {
    seed: u64,
    runs: usize,
    noise: &'a saltus_montecarlo::Noise,
    drift: &'a saltus_montecarlo::Drift,
    open_loop: &'a OpenLoop,
    closed_loop: &'a ClosedLoop,
    robust: Robust<'a>,
}

fn write(path: &std::path::Path, text: &str) -> Result<(), crate::Io> {
    crate::write_output(path, text.as_bytes())
}

/// The Monte-Carlo configuration of a scenario's `[montecarlo]` table, with `seed` and `runs`
/// overriding it.
pub fn config(scenario: &Scenario, seed: Option<u64>, runs: Option<usize>) -> Config {
    let mc = scenario.montecarlo;
    let d = Config::default();
    Config {
        seed: seed.or(mc.seed).unwrap_or(d.seed),
        runs: runs.or(mc.runs).unwrap_or(d.runs),
        noise: saltus_montecarlo::Noise {
            accel_psd: mc.process_noise.unwrap_or(d.noise.accel_psd),
            step_s: mc.step_s.unwrap_or(d.noise.step_s),
            ..d.noise
        },
        drift: saltus_montecarlo::Drift {
            samples: mc.drift_samples.unwrap_or(d.drift.samples),
            variance_m2: mc.drift_variance.unwrap_or(d.drift.variance_m2),
        },
        goal_tolerance_m: mc.goal_tolerance.unwrap_or(d.goal_tolerance_m),
        max_hops: mc.max_hops.unwrap_or(d.max_hops),
    }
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

/// A replanner for the closed loop: from where the robot is to the scenario's goal with
/// `rules`, planned and checked exactly as `saltus plan` plans and checks
/// ([`plan_checked`]). No path is `Ok(None)`; a failed check (a bug) is
/// [`ReplanError::Internal`]; any other error (the slice from there leaves the terrain, say)
/// is [`ReplanError::Failed`] with its message.
fn replanner<'a>(
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    rules: saltus_slice::rules::Rules,
) -> impl Fn([f64; 3]) -> Replanned + Sync + 'a {
    move |at: [f64; 3]| {
        let mut s = scenario.clone();
        s.start = at;
        s.rules.clone_from(&rules);
        let planned = slice_and_chain(&s, terrain).and_then(|(cut, chain)| {
            let plan = plan_checked(&s, terrain, &cut, &chain)?;
            Ok((cut, chain, plan))
        });
        match planned {
            Ok((_, _, plan)) if !plan.is_feasible() => Ok(None),
            Ok((cut, chain, plan)) => match lift(&plan, &cut, chain.gravity()).into_iter().next() {
                Some(hop) => Ok(Some(hop)),
                None => Err(ReplanError::Failed("the plan from there has no hop".to_owned())),
            },
            Err(e) if crate::is_internal(&e) => Err(ReplanError::Internal(format!("{e:#}"))),
            Err(e) => Err(ReplanError::Failed(format!("{e:#}"))),
        }
    }
}

/// The robust rules: the scenario's narrowed by the margins.
///
/// # Errors
/// When a margin leaves nothing of a cone, naming the key and the rule.
fn robust_rules(
    scenario: &Scenario,
    margin_deg: f64,
    speed_share: f64,
) -> anyhow::Result<saltus_slice::rules::Rules> {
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
    let scenario = saltus_format::scenario::read(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let mc = scenario.montecarlo;
    let margin_deg = mc.robust_cone_margin_deg.unwrap_or(ROBUST_MARGIN_DEG);
    let speed_share = mc.robust_speed_margin.unwrap_or(ROBUST_SPEED_SHARE);
    // Before any work: a margin that empties a cone would make every robust replan fail.
    let strict = robust_rules(&scenario, margin_deg, speed_share)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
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
    let m = prepare(scenario)?;
    let plan = plan_mission(&m)?;
    write(&out.join("plan.json"), &crate::plan_json(&plan_file(&m, &plan))?)?;
    write(&out.join("plan.svg"), &crate::mission::plan_svg(&m, &plan)?)?;
    let hops = lift(&plan, &m.slice, m.chain.gravity());
    if !plan.is_feasible() {
        let mission = m.recorded(&plan, &hops, None);
        crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
        crate::print_out(&crate::chta::table(&plan))?;
        return Ok(ExitCode::from(EXIT_INFEASIBLE));
    }
    // Trajectories drift metres off the plane: cast against the terrain 30 m around it.
    let cast = TerrainCheck::around(&m.terrain, &m.slice, 30.0)
        .map_err(|e| crate::Internal(e.to_string()))?;
    let world = World {
        terrain: &m.terrain,
        cast: &cast,
        gravity: m.chain.gravity(),
        rule: &m.scenario.rules.forward,
    };
    let config = config(&m.scenario, args.seed, args.runs);
    let bar = progress_bar(3 * config.runs as u64);
    let tick = || bar.inc(1);
    bar.set_message("open loop");
    let open = open_loop(&world, &hops, &config, &tick).map_err(replay_failed("open loop"))?;
    let goal = m.slice.world(m.slice.chain_goal());
    // Replanning from where the robot is, with the scenario's rules or stricter ones; the
    // replay always judges landings by the scenario's own limits.
    let start = hops[0].takeoff;
    bar.set_message("closed loop");
    let own = replanner(&m.scenario, &m.terrain, m.scenario.rules.clone());
    let closed = closed_loop(&world, (start, goal), &own, &config, &tick)
        .map_err(replay_failed("closed loop"))?;
    bar.set_message("closed loop, robust");
    let robust_replanner = replanner(&m.scenario, &m.terrain, strict);
    let robust = closed_loop(&world, (start, goal), &robust_replanner, &config, &tick)
        .map_err(replay_failed("robust closed loop"))?;
    bar.finish_and_clear();
    let file = MonteCarloFile {
        seed: config.seed,
        runs: config.runs,
        noise: &config.noise,
        drift: &config.drift,
        open_loop: &open,
        closed_loop: &closed,
        robust: Robust {
            cone_margin_deg: margin_deg,
            speed_margin_share: speed_share,
            closed_loop: &robust,
        },
    };
    let mut json = serde_json::to_string_pretty(&file)
        .map_err(|e| crate::Internal(format!("cannot encode the Monte-Carlo results: {e}")))?;
    json.push('\n');
    write(&out.join("montecarlo.json"), &json)?;
    write(&out.join("landing-errors.svg"), &figure::boxplot_svg(&open))?;
    write(
        &out.join("trajectories-top.svg"),
        &figure::trajectories_svg(&m, &hops, &open, figure::View::Top),
    )?;
    write(
        &out.join("trajectories-side.svg"),
        &figure::trajectories_svg(&m, &hops, &open, figure::View::Side),
    )?;
    // Last: a recording that cannot be written leaves every other output in place.
    let replay = saltus_record::Replay { config: &config, open_loop: &open, closed_loop: &closed };
    let mission = m.recorded(&plan, &hops, Some(replay));
    crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
    crate::print_out(&summary(
        &plan,
        &config,
        (&open, &closed, &robust),
        (margin_deg, speed_share),
        &out,
    ))?;
    Ok(ExitCode::SUCCESS)
}

/// The summary `saltus run` prints.
fn summary(
    plan: &saltus_chta::Plan,
    config: &Config,
    (open, closed, robust): (&OpenLoop, &ClosedLoop, &ClosedLoop),
    (margin_deg, speed_share): (f64, f64),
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
    let hops_median =
        |c: &ClosedLoop| c.hops.map_or_else(|| "-".to_owned(), |h| format!("{}", h.median));
    let errors = |text: &mut String, c: &ClosedLoop| {
        if let Some(first) = c.replan_errors.first() {
            let _ = writeln!(
                text,
                "    {} replans failed (replan_error); the first, run {} replan {}: {}",
                c.replan_errors.len(),
                first.run,
                first.replan,
                first.message
            );
        }
    };
    let _ = writeln!(
        text,
        "  closed loop: success {:.0} %, median hops {}, {} replans",
        100.0 * closed.success_rate,
        hops_median(closed),
        closed.replans
    );
    errors(&mut text, closed);
    let _ = writeln!(
        text,
        "  closed loop with {margin_deg} deg and {:.0} % margins: success {:.0} %, median hops {}",
        100.0 * speed_share,
        100.0 * robust.success_rate,
        hops_median(robust)
    );
    errors(&mut text, robust);
    let _ = writeln!(text, "wrote {}", out.display());
    text
}
