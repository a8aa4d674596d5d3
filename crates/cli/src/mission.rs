//! `saltus slice` and `saltus plan`: terrain in, chain and 3-D-checked plan out.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use saltus_chta::Plan;
use saltus_format::chain::ChainFile;
use saltus_format::scenario::{Routing, Scenario};
use saltus_lift::lift;
use saltus_mission::Mission;

use crate::{EXIT_INFEASIBLE, Internal};

/// A point "X,Y,Z" in the terrain's own coordinates (metres; for a geographic DEM longitude
/// and latitude in degrees and height in metres).
fn point3(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected X,Y,Z in the terrain's coordinates (metres, or longitude deg, latitude \
             deg, height m on a geographic DEM), got {text:?}"
        ));
    }
    let mut p = [0.0; 3];
    for (slot, part) in p.iter_mut().zip(&parts) {
        *slot = part
            .parse::<f64>()
            .map_err(|_| format!("expected a number, got {part:?} in {text:?}"))?;
        if !slot.is_finite() {
            return Err(format!("expected a finite number, got {part:?}"));
        }
    }
    Ok(p)
}

fn read_scenario(path: &Path) -> anyhow::Result<Scenario> {
    saltus_format::scenario::read(path)
        .with_context(|| format!("invalid scenario {}", path.display()))
}

/// The mission as recorded, with `plan`, its lifted `hops` and a replay.
pub fn recorded<'a>(
    m: &'a Mission,
    plan: &'a Plan,
    hops: &'a [saltus_lift::Hop3d],
    replay: Option<saltus_record::Replay<'a>>,
) -> saltus_record::RecordedMission<'a> {
    saltus_record::RecordedMission {
        name: &m.scenario.name,
        terrain: &m.terrain,
        legs: vec![saltus_record::RecordedLeg { slice: &m.slice, chain: &m.chain, plan }],
        hops,
        replay,
        epoch_unix_ns: m.scenario.epoch_unix_ns,
    }
}

/// Arguments of `saltus slice`.
#[derive(clap::Args)]
pub struct SliceArgs {
    /// The terrain: .obj, .tif/.tiff, .asc, .png (a PNG needs --config for its scale), .img/.lbl (PDS3), .cub (ISIS3) or .xml (PDS4).
    #[arg(long)]
    terrain: PathBuf,
    /// The start X,Y,Z in the terrain's coordinates: metres, world frame (on a geographic DEM:
    /// longitude deg, latitude deg, height m).
    #[arg(long, value_parser = point3, allow_hyphen_values = true)]
    start: [f64; 3],
    /// The goal X,Y,Z, as the start.
    #[arg(long, value_parser = point3, allow_hyphen_values = true)]
    goal: [f64; 3],
    /// A scenario whose gravity, clearance, snap tolerance, raster scale and rules fill in the
    /// chain; without it, the paper's Mars limits.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where to write the chain (JSON).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `saltus slice`.
pub fn run_slice(args: &SliceArgs) -> anyhow::Result<ExitCode> {
    let mut scenario = match &args.config {
        Some(p) => read_scenario(p)?,
        None => Scenario::paper_mars(args.terrain.clone(), args.start, args.goal),
    };
    scenario.terrain.clone_from(&args.terrain);
    (scenario.start, scenario.goal) = (args.start, args.goal);
    let m = Mission::prepare(scenario)?;
    let file = ChainFile::from_chain(
        &m.chain,
        m.slice.chain_start(),
        m.slice.chain_goal(),
        m.scenario.points_per_segment,
    );
    let json = file.to_json().map_err(|e| Internal(format!("cannot encode the chain: {e}")))?;
    crate::write_output(&args.out, json.as_bytes())?;
    eprintln!(
        "saltus: wrote {} ({} vertices over {:.3} m; start {:+.3} m, goal {:+.3} m off the surface)",
        args.out.display(),
        m.chain.vertices().len(),
        m.slice.length_m,
        m.slice.start_offset_m,
        m.slice.goal_offset_m
    );
    Ok(ExitCode::SUCCESS)
}

/// `--routing`: "line" or "waypoints", as the scenario names it.
pub fn routing(name: &str) -> Result<Routing, String> {
    Routing::from_name(name).map_err(|e| e.to_string())
}

/// Arguments of `saltus plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// The scenario (TOML).
    scenario: PathBuf,
    /// Override the scenario's start, X,Y,Z in the terrain's coordinates (metres, or
    /// longitude deg, latitude deg, height m on a geographic DEM).
    #[arg(long, value_parser = point3, allow_hyphen_values = true)]
    start: Option<[f64; 3]>,
    /// Override the scenario's goal, as the start.
    #[arg(long, value_parser = point3, allow_hyphen_values = true)]
    goal: Option<[f64; 3]>,
    /// Print the plan as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Override the scenario's routing: "line" (along the s-g line only) or "waypoints"
    /// (through waypoints across the terrain).
    #[arg(long, value_parser = routing)]
    routing: Option<Routing>,
    /// Also draw the plan as an SVG figure here.
    #[arg(long, value_name = "PLAN.svg")]
    svg: Option<PathBuf>,
    /// Also find the best predicted mission success for each hop count from the fewest up to
    /// six more ("frontier" in the JSON).
    #[arg(long)]
    frontier: bool,
    #[command(flatten)]
    record: crate::record::RecordArgs,
}

/// The plan figure; a chain it cannot draw (no extent in u) is a bug.
pub fn plan_svg(m: &Mission, plan: &Plan) -> Result<String, Internal> {
    saltus_mission::figures::plan_svg(m, plan)
        .ok_or_else(|| Internal("cannot draw the plan: the chain has no extent in u".to_owned()))
}

/// Runs `saltus plan`.
pub fn run_plan(args: &PlanArgs) -> anyhow::Result<ExitCode> {
    let mut scenario = read_scenario(&args.scenario)?;
    if let Some(s) = args.start {
        scenario.start = s;
    }
    if let Some(g) = args.goal {
        scenario.goal = g;
    }
    if let Some(r) = args.routing {
        scenario.routing = r;
    }
    let viewer = if args.record.spawn { Some(crate::record::viewer()?) } else { None };
    let rrd = args
        .record
        .rrd
        .clone()
        .or_else(|| viewer.as_ref().map(|_| crate::record::spawn_target(&scenario.name)));
    let recordings = crate::record::Recordings { rrd, mcap: args.record.mcap.clone(), viewer };
    if scenario.routing == Routing::Waypoints {
        anyhow::ensure!(
            !args.frontier,
            "--frontier is for plans along the line (routing = \"line\")"
        );
        return crate::route::run_route(&scenario, (args.json, args.svg.as_deref()), &recordings);
    }
    let m = Mission::prepare(scenario)?;
    let plan = m.plan(args.frontier)?;
    if recordings.rrd.is_some() || recordings.mcap.is_some() {
        let hops = lift(&plan, &m.slice, m.chain.gravity());
        recordings.write(&recorded(&m, &plan, &hops, None))?;
    }
    if let Some(path) = &args.svg {
        crate::write_output(path, plan_svg(&m, &plan)?.as_bytes())?;
    }
    if args.json {
        crate::print_out(&crate::plan_json(&m.plan_file(&plan))?)?;
    } else {
        crate::print_out(&saltus_format::table::plan_table(&plan))?;
    }
    Ok(if plan.is_feasible() { ExitCode::SUCCESS } else { ExitCode::from(EXIT_INFEASIBLE) })
}
