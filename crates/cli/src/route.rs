//! `saltus plan` and `saltus run` with `routing = "waypoints"`: a route across the terrain,
//! leg by leg, and its replay.

use std::path::Path;
use std::process::ExitCode;

use saltus_format::scenario::Scenario;
use saltus_record::{RecordedLeg, RecordedMission};
use saltus_route::Outcome;

use crate::EXIT_INFEASIBLE;

/// Writes the recordings of `route` on `terrain` for `scenario` (its `hops` lifted, with the
/// replay when there is one); none when no route was found.
fn record(
    (scenario, terrain): (&Scenario, &saltus_terrain::Terrain),
    (route, hops): (&saltus_route::Route, &[saltus_lift::Hop3d]),
    replay: Option<saltus_record::Replay<'_>>,
    recordings: &crate::record::Recordings,
) -> anyhow::Result<()> {
    let legs: Vec<RecordedLeg<'_>> = (route.legs().iter())
        .map(|l| RecordedLeg { slice: &l.slice, chain: &l.chain, plan: &l.plan })
        .collect();
    if legs.is_empty() {
        return Ok(());
    }
    let (name, epoch_unix_ns) = (&scenario.name, scenario.epoch_unix_ns);
    recordings.write(&RecordedMission { name, terrain, legs, hops, replay, epoch_unix_ns })
}

/// Plans the route of `scenario` and prints it (as JSON with `json`), drawing its map into
/// `svg` and writing `recordings` when given.
pub fn run_route(
    scenario: &Scenario,
    (json, svg): (bool, Option<&Path>),
    recordings: &crate::record::Recordings,
) -> anyhow::Result<ExitCode> {
    let saltus_route::Loaded { scenario: planned, terrain, geographic } =
        saltus_route::load(scenario)?;
    let route = saltus_route::plan_on(&planned, &terrain)?;
    let hops = saltus_route::job::hops(route.legs());
    record((&planned, &terrain), (&route, &hops), None, recordings)?;
    if let Some(path) = svg {
        let ends = [planned.start, planned.goal];
        let map = saltus_route::map::map_svg(&scenario.name, &terrain, ends, route.legs());
        crate::write_output(path, map.as_bytes())?;
    }
    crate::print_out(&if json {
        route.to_json(&scenario.terrain, geographic.as_ref())?
    } else {
        route.table()
    })?;
    Ok(if matches!(route.outcome, Outcome::Found(_)) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_INFEASIBLE)
    })
}

/// The outputs of `saltus run` on a route: `job`'s files into `out`, its `recordings` (none
/// when no route was found) and its summary.
pub fn run_routed(
    job: &saltus_route::job::RoutedJob,
    (out, recordings): (&Path, &crate::record::Recordings),
) -> anyhow::Result<ExitCode> {
    for (name, text) in job.files()? {
        crate::write_output(&out.join(name), text.as_bytes())?;
    }
    let replay = job.replay.as_ref().map(|r| crate::record::recorded_replay(&r.0));
    record((&job.scenario, &job.terrain), (&job.route, &job.hops), replay, recordings)?;
    crate::print_out(&format!("{}wrote {}\n", job.summary(), out.display()))?;
    Ok(if job.replay.is_some() { ExitCode::SUCCESS } else { ExitCode::from(EXIT_INFEASIBLE) })
}
