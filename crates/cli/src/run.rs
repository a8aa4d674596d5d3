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
    /// Override the scenario's routing (as `saltus plan --routing`).
    #[arg(long, value_parser = crate::mission::routing)]
    routing: Option<saltus_format::scenario::Routing>,
    #[command(flatten)]
    record: crate::record::RecordArgs,
}

fn write(path: &std::path::Path, text: &str) -> Result<(), crate::Io> {
    crate::write_output(path, text.as_bytes())
}

/// The progress bar told by the replay.
struct Bar(indicatif::ProgressBar);

impl Bar {
    /// A bar over every run of every loop of the replay of `scenario` for `request`.
    fn for_replay(scenario: &Scenario, request: &replay::Request) -> Self {
        let runs = saltus_mission::montecarlo_config(scenario, request.seed, request.runs).runs;
        Self(crate::progress_bar(
            ((1 + replay::closed_loop_count(scenario)) * runs) as u64,
            "{msg:20} {bar:40} {pos}/{len} runs, {per_sec}, ETA {eta}",
            std::io::IsTerminal::is_terminal(&std::io::stdout()),
        ))
    }
}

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
    let mut scenario = saltus_format::scenario::read(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    scenario.routing = args.routing.unwrap_or(scenario.routing);
    // Before any work: a margin that empties a cone would make every robust replan fail.
    replay::margins(&scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    crate::create_output_dir(&out)?;
    let viewer = if args.record.spawn { Some(crate::record::viewer()?) } else { None };
    let recording = |default: &str, given: &Option<PathBuf>| {
        (!args.no_recordings).then(|| given.clone().unwrap_or_else(|| out.join(default)))
    };
    let recordings = crate::record::Recordings {
        rrd: recording("recording.rrd", &args.record.rrd),
        mcap: recording("recording.mcap", &args.record.mcap),
        viewer,
    };
    let request = replay::Request { seed: args.seed, runs: args.runs };
    if scenario.routing == saltus_format::scenario::Routing::Waypoints {
        let bar = Bar::for_replay(&scenario, &request);
        let job = saltus_route::job::run(&scenario, &request, &bar)?;
        bar.0.finish_and_clear();
        return crate::route::run_routed(&job, (&out, &recordings));
    }
    let m = Mission::prepare(scenario)?;
    let plan = m.plan(true)?;
    write(&out.join("plan.json"), &crate::plan_json(&m.plan_file(&plan))?)?;
    write(&out.join("plan.svg"), &crate::mission::plan_svg(&m, &plan)?)?;
    let hops = m.lift(&plan);
    if !plan.is_feasible() {
        recordings.write(&recorded(&m, &plan, &hops, None))?;
        crate::print_out(&saltus_format::table::plan_table(&plan))?;
        return Ok(ExitCode::from(EXIT_INFEASIBLE));
    }
    let bar = Bar::for_replay(&m.scenario, &request);
    let done = replay::replay(&m, &plan, &request, &bar)?;
    bar.0.finish_and_clear();
    write(&out.join("montecarlo.json"), &done.to_json()?)?;
    for (name, svg) in saltus_mission::figures::replay_svgs(&m, Some(&plan), &hops, &done) {
        write(&out.join(name), &svg)?;
    }
    // Last: a recording that cannot be written leaves every other output in place.
    recordings.write(&recorded(&m, &plan, &hops, Some(crate::record::recorded_replay(&done))))?;
    crate::print_out(&format!("{}wrote {}\n", done.summary(&plan), out.display()))?;
    Ok(ExitCode::SUCCESS)
}
