//! `saltus plan` with `routing = "waypoints"`: a route across the terrain, leg by leg.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use saltus_format::scenario::Scenario;
use saltus_route::{Outcome, Route};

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
        let map = crate::figure::route_svg(&scenario.name, &terrain, ends, legs);
        crate::write_output(path, map.as_bytes())?;
    }
    if json {
        let file = route.to_file(&scenario.terrain);
        let mut text = serde_json::to_string_pretty(&file)
            .map_err(|e| Internal(format!("cannot encode the route: {e}")))?;
        text.push('\n');
        crate::print_out(&text)?;
    } else {
        crate::print_out(&table(&route))?;
    }
    Ok(if matches!(route.outcome, Outcome::Found(_)) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_INFEASIBLE)
    })
}

/// The route as readable text: a line for the route and the search, then each leg's plan.
fn table(route: &Route) -> String {
    let r = &route.report;
    let mut out = String::new();
    let line = r.line_hops.map_or_else(|| "none".to_owned(), |h| format!("{h} hops"));
    let searched = format!(
        "{} legs solved ({} with a plan) over {} corridor(s); the line: {line}",
        r.legs_solved,
        r.legs_with_plan,
        r.corridors.len()
    );
    let Outcome::Found(legs) = &route.outcome else {
        let _ = writeln!(out, "no route: {}", route.not_found_reason());
        return out;
    };
    let hops: usize = legs.iter().map(|l| l.plan.hops().len()).sum();
    let _ = writeln!(
        out,
        "route: {hops} hops in {} legs (at least {} by the reach); {searched}",
        legs.len(),
        r.lower_bound_hops
    );
    for (i, leg) in legs.iter().enumerate() {
        let [a, b] = [leg.start, leg.goal];
        let _ = writeln!(
            out,
            "\nleg {}: [{:.3}, {:.3}, {:.3}] -> [{:.3}, {:.3}, {:.3}], heading {:.2}°, {:.3} m",
            i + 1,
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2],
            leg.slice.heading_rad.to_degrees(),
            leg.slice.length_m
        );
        out.push_str(&crate::chta::table(&leg.plan));
    }
    out
}
