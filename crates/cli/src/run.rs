//! `saltus run SCENARIO.toml`: the main job. Plan, Monte-Carlo replay (open and closed
//! loop), and every output in a folder.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use saltus_lift::{TerrainCheck, lift};
use saltus_montecarlo::{ClosedLoop, Config, OpenLoop, World, closed_loop, open_loop};
use serde::Serialize;

use crate::mission::{options, plan_file, plan_mission, prepare, slice_and_chain};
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

fn write(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    saltus_format::write_atomically(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The Monte-Carlo configuration of a scenario's `[montecarlo]` table, with `seed` and `runs`
/// overriding it.
pub fn config(
    scenario: &saltus_format::scenario::Scenario,
    seed: Option<u64>,
    runs: Option<usize>,
) -> Config {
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

/// Runs `saltus run`.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = saltus_format::scenario::read(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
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
    write(&out.join("plan.json"), &plan_file(&m, &plan).to_json())?;
    if let Some(svg) = figure::plan_svg(&m, &plan) {
        write(&out.join("plan.svg"), &svg)?;
    }
    let hops = lift(&plan, &m.slice, m.chain.gravity());
    if !plan.is_feasible() {
        let mission = m.recorded(&plan, &hops, None);
        crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
        print!("{}", crate::chta::table(&plan));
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
    let mc = m.scenario.montecarlo;
    let config = config(&m.scenario, args.seed, args.runs);
    let margin_deg = mc.robust_cone_margin_deg.unwrap_or(ROBUST_MARGIN_DEG);
    let speed_share = mc.robust_speed_margin.unwrap_or(ROBUST_SPEED_SHARE);
    let bar = progress_bar(3 * config.runs as u64);
    let tick = || bar.inc(1);
    bar.set_message("open loop");
    let open = open_loop(&world, &hops, &config, &tick);
    let goal = m.slice.world(m.slice.chain_goal());
    // Replanning from where the robot is, with the scenario's rules or stricter ones; the
    // replay always judges landings by the scenario's own limits.
    let replanner = |rules: saltus_slice::rules::Rules| {
        let scenario = m.scenario.clone();
        let terrain = &m.terrain;
        move |at: [f64; 3]| {
            let mut s = scenario.clone();
            s.start = at;
            s.rules.clone_from(&rules);
            let (cut, chain) = slice_and_chain(&s, terrain).ok()?;
            let p = saltus_chta::plan(&chain, cut.chain_start(), cut.chain_goal(), &options(&s))
                .ok()?;
            lift(&p, &cut, chain.gravity()).into_iter().next()
        }
    };
    let start = hops[0].takeoff;
    bar.set_message("closed loop");
    let closed =
        closed_loop(&world, (start, goal), &replanner(m.scenario.rules.clone()), &config, &tick);
    let strict = m.scenario.rules.with_margin(margin_deg, speed_share);
    bar.set_message("closed loop, robust");
    let robust = closed_loop(&world, (start, goal), &replanner(strict), &config, &tick);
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
    let mut json =
        serde_json::to_string_pretty(&file).context("cannot encode the Monte-Carlo results")?;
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
    print!("{}", crate::chta::table(&plan));
    println!(
        "Monte Carlo: {} runs, seed {}, {} take-off draws per landing",
        config.runs, config.seed, config.drift.samples
    );
    for l in &open.landings {
        if let Some(e) = l.error_m {
            println!(
                "  open loop, landing {}: error median {:.2} m, q3 {:.2} m, max {:.2} m over {} trajectories",
                l.hop, e.median, e.q3, e.max, l.trajectories
            );
        }
    }
    let hops_median =
        |c: &ClosedLoop| c.hops.map_or_else(|| "-".to_owned(), |h| format!("{}", h.median));
    println!(
        "  closed loop: success {:.0} %, median hops {}, {} replans",
        100.0 * closed.success_rate,
        hops_median(&closed),
        closed.replans
    );
    println!(
        "  closed loop with {margin_deg} deg and {:.0} % margins: success {:.0} %, median hops {}",
        100.0 * speed_share,
        100.0 * robust.success_rate,
        hops_median(&robust)
    );
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
