//! `saltus run SCENARIO.toml`: the main job. Plan, Monte-Carlo replay (open and closed
//! loop), and every output in a folder.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use saltus_format::scenario::Scenario;
use saltus_mission::Mission;
use saltus_mission::replay;

use crate::EXIT_INFEASIBLE;
use crate::mission::recorded;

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

fn write(path: &std::path::Path, text: &str) -> Result<(), crate::Io> {
    crate::write_output(path, text.as_bytes())
}

/// The progress bar told by the replay.
struct Bar(indicatif::ProgressBar);

impl replay::Progress for Bar {
    fn stage(&self, name: &str) {
        self.0.set_message(name.to_owned());
    }

    fn run_done(&self) {
        self.0.inc(1);
    }
}

/// Runs `saltus run`.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = read_scenario(args)?;
    // Before any work: a margin that empties a cone would make every robust replan fail.
    replay::margins(&scenario)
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
    let m = Mission::prepare(scenario)?;
    let plan = m.plan(true)?;
    write(&out.join("plan.json"), &crate::plan_json(&m.plan_file(&plan))?)?;
    write(&out.join("plan.svg"), &crate::mission::plan_svg(&m, &plan)?)?;
    let hops = m.lift(&plan);
    if !plan.is_feasible() {
        let mission = recorded(&m, &plan, &hops, None);
        crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
        crate::print_out(&saltus_format::table::plan_table(&plan))?;
        return Ok(ExitCode::from(EXIT_INFEASIBLE));
    }
    let request = replay::Request { seed: args.seed, runs: args.runs };
    let runs = saltus_mission::montecarlo_config(&m.scenario, args.seed, args.runs).runs;
    let loops = 1 + replay::closed_loop_count(&m.scenario);
    let bar = Bar(crate::progress_bar(
        (loops * runs) as u64,
        "{msg:20} {bar:40} {pos}/{len} runs, {per_sec}, ETA {eta}",
        std::io::IsTerminal::is_terminal(&std::io::stdout()),
    ));
    let done = replay::replay(&m, &plan, &request, &bar)?;
    bar.0.finish_and_clear();
    write(&out.join("montecarlo.json"), &done.to_json()?)?;
    for (name, svg) in saltus_mission::figures::replay_svgs(&m, &plan, &hops, &done) {
        write(&out.join(name), &svg)?;
    }
    // Last: a recording that cannot be written leaves every other output in place.
    let recorded_replay = saltus_record::Replay {
        config: &done.config,
        open_loop: &done.open_loop,
        closed_loops: done
            .closed_loops
            .iter()
            .map(|l| saltus_record::ClosedLoopReplay {
                planner: l.planner.name(),
                closed: &l.closed,
                predicted_success: Some(l.prediction.success),
                reliability: &l.reliability,
            })
            .collect(),
    };
    let mission = recorded(&m, &plan, &hops, Some(recorded_replay));
    crate::record::write(&mission, rrd.as_deref(), mcap.as_deref(), viewer.as_deref())?;
    crate::print_out(&format!("{}wrote {}\n", done.summary(&plan), out.display()))?;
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
