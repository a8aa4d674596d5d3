//! `saltus plan` with `routing = "waypoints"`: a route across the terrain, leg by leg.

use std::path::Path;
use std::process::ExitCode;

use saltus_format::scenario::Scenario;
use saltus_route::Outcome;

use crate::{EXIT_INFEASIBLE, Internal};

/// Plans the route of `scenario` and prints it (as JSON with `json`), drawing its map into
/// `svg` when given.
pub fn run_route(scenario: &Scenario, json: bool, svg: Option<&Path>) -> anyhow::Result<ExitCode> {
    let internal = |e: saltus_route::RouteError| {
        if e.is_internal() { anyhow::Error::new(Internal(e.to_string())) } else { e.into() }
    };
    let terrain = saltus_route::load_terrain(scenario).map_err(internal)?;
    let route = saltus_route::plan_on(scenario, &terrain).map_err(internal)?;
    if let Some(path) = svg {
        let legs = match &route.outcome {
            Outcome::Found(legs) => &legs[..],
            Outcome::NotFound => &[],
        };
        let ends = [scenario.start, scenario.goal];
        let map = saltus_route::map::map_svg(&scenario.name, &terrain, ends, legs);
        crate::write_output(path, map.as_bytes())?;
    }
    if json {
        let text = saltus_format::pretty_json(&route.to_file(&scenario.terrain))
            .map_err(|e| Internal(format!("cannot encode the route: {e}")))?;
        crate::print_out(&text)?;
    } else {
        crate::print_out(&route.table())?;
    }
    Ok(if matches!(route.outcome, Outcome::Found(_)) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_INFEASIBLE)
    })
}
