//! The figures of `saltus plan` and `saltus run`: the mission's plan, replay and frontier as
//! plain data for `saltus_figures`, which draws them.

use nalgebra::Point3;
use saltus_chta::Plan;
use saltus_figures::{BoxStats, Observed, PlanFigure, PlanHop, Trajectories};
use saltus_mission::Mission;
use saltus_montecarlo::OpenLoop;

pub use saltus_figures::View;

/// The chain's vertices (u, z), m.
fn chain(m: &Mission) -> Vec<(f64, f64)> {
    m.chain.vertices().iter().map(|v| (v.x, v.z)).collect()
}

/// The SVG of `plan` on the mission's chain: segments coloured by material where the terrain
/// has them, else by slope; the graph nodes; the hop arcs and their apexes. `None` when there
/// is nothing to draw.
pub fn plan_svg(m: &Mission, plan: &Plan) -> Option<String> {
    let hops: Vec<PlanHop> = plan
        .hops()
        .iter()
        .map(|h| PlanHop {
            takeoff_m: (h.takeoff.x, h.takeoff.z),
            takeoff_angle_rad: h.takeoff_angle_rad,
            takeoff_speed_m_s: h.takeoff_speed,
            flight_time_s: h.flight_time_s,
            apex_m: (h.apex.x, h.apex.z),
        })
        .collect();
    let materials =
        if m.terrain.material_names().is_empty() { &[][..] } else { &m.slice.materials };
    saltus_figures::plan(&PlanFigure {
        name: &m.scenario.name,
        chain_m: &chain(m),
        materials,
        points_per_segment: plan.points_per_segment,
        gravity_m_s2: m.chain.gravity(),
        hops: &hops,
    })
}

/// A box plot of the open-loop landing errors per hop, like the paper's Fig. 6b.
pub fn boxplot_svg(open: &OpenLoop) -> String {
    let per_hop: Vec<Option<BoxStats>> = open
        .landings
        .iter()
        .map(|l| {
            l.error_m.map(|s| BoxStats {
                min: s.min,
                q1: s.q1,
                median: s.median,
                q3: s.q3,
                max: s.max,
            })
        })
        .collect();
    saltus_figures::landing_errors(&per_hop)
}

/// The frontier, and each closed loop's observed success `(name, rate, 95 % interval, median
/// hops)`.
pub fn frontier_svg(
    frontier: &[saltus_chta::risk::FrontierPoint],
    observed: &[(&str, f64, [f64; 2], f64)],
) -> String {
    let predicted: Vec<(u64, f64)> =
        frontier.iter().map(|p| (p.hops, p.predicted_success)).collect();
    let observed: Vec<Observed<'_>> = observed
        .iter()
        .map(|&(name, success, interval, median_hops)| Observed {
            name,
            success,
            interval,
            median_hops,
        })
        .collect();
    saltus_figures::frontier(&predicted, &observed)
}

/// The replayed trajectories (the worst of each hop in every run) over the plan, from above or
/// from the side.
pub fn trajectories_svg(
    m: &Mission,
    planned: &[saltus_lift::Hop3d],
    open: &OpenLoop,
    view: View,
) -> String {
    // saltus-figures draws from plain arrays and depends on nothing.
    let arrays = |points: &[Point3<f64>]| points.iter().map(|&p| p.into()).collect::<Vec<_>>();
    let planned: Vec<Vec<[f64; 3]>> = planned.iter().map(|h| arrays(&h.samples(48))).collect();
    let flown: Vec<Vec<[f64; 3]>> = open.traces.iter().flatten().map(|t| arrays(t)).collect();
    let flown: Vec<&[[f64; 3]]> = flown.iter().map(Vec::as_slice).collect();
    let figure = Trajectories {
        start_m: m.slice.start,
        heading_rad: m.slice.heading_rad,
        chain_m: &chain(m),
        planned_m: &planned,
        flown_m: &flown,
    };
    saltus_figures::trajectories(&figure, view)
}

/// Cells of the route map's relief along its longer side, at most.
const RELIEF_CELLS: usize = 160;

/// The route map: the route's legs through their landings over a hillshade of `terrain`
/// around s, g and every landing (sun from the north-west, 45° up).
pub fn route_svg(
    name: &str,
    terrain: &saltus_terrain::Terrain,
    ends: [[f64; 3]; 2],
    route: &[saltus_route::Leg],
) -> String {
    let legs: Vec<Vec<(f64, f64)>> = route
        .iter()
        .map(|leg| {
            let hops = saltus_lift::lift(&leg.plan, &leg.slice, leg.chain.gravity());
            let first = hops.first().map(|h| (h.takeoff.x, h.takeoff.y));
            first.into_iter().chain(hops.iter().map(|h| (h.landing.x, h.landing.y))).collect()
        })
        .collect();
    let points = || legs.iter().flatten().copied().chain(ends.iter().map(|p| (p[0], p[1])));
    let span = |f: fn((f64, f64)) -> f64| {
        points().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |r, v| (r.0.min(v), r.1.max(v)))
    };
    let ((x0, x1), (y0, y1)) = (span(|p| p.0), span(|p| p.1));
    let margin = 0.1 * (x1 - x0).max(y1 - y0).max(10.0);
    let (x0, y0) = (x0 - margin, y0 - margin);
    let cell_m = ((x1 + margin - x0).max(y1 + margin - y0) / RELIEF_CELLS as f64).max(1e-3);
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "at most RELIEF_CELLS"
    )]
    let (cols, rows) = (
        (((x1 + margin - x0) / cell_m).ceil() as usize).max(1),
        (((y1 + margin - y0) / cell_m).ceil() as usize).max(1),
    );
    let height = |c: usize, r: usize| {
        let (x, y) = (x0 + (c as f64 + 0.5) * cell_m, y0 + (r as f64 + 0.5) * cell_m);
        terrain.height_at(x, y)
    };
    let heights: Vec<Option<f64>> =
        (0..rows).flat_map(|r| (0..cols).map(move |c| (c, r))).map(|(c, r)| height(c, r)).collect();
    let at = |c: usize, r: usize| heights[r * cols + c];
    let (alt, az) = (45_f64.to_radians(), 315_f64.to_radians());
    let sun = [alt.cos() * az.sin(), alt.cos() * az.cos(), alt.sin()];
    let shade: Vec<f64> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .map(|(c, r)| {
            let (Some(l), Some(rt), Some(d), Some(u)) = (
                at(c.saturating_sub(1), r),
                at((c + 1).min(cols - 1), r),
                at(c, r.saturating_sub(1)),
                at(c, (r + 1).min(rows - 1)),
            ) else {
                return f64::NAN;
            };
            let (run_x, run_y) = (
                cell_m * ((c + 1).min(cols - 1) - c.saturating_sub(1)) as f64,
                cell_m * ((r + 1).min(rows - 1) - r.saturating_sub(1)) as f64,
            );
            let (gx, gy) = ((rt - l) / run_x.max(cell_m), (u - d) / run_y.max(cell_m));
            let n = (gx * gx + gy * gy + 1.0).sqrt();
            ((-gx * sun[0] - gy * sun[1] + sun[2]) / n).max(0.0)
        })
        .collect();
    saltus_figures::route_map(&saltus_figures::RouteMap {
        name,
        relief: saltus_figures::Relief { cols, rows, origin_m: (x0, y0), cell_m, shade: &shade },
        ends_m: ends.map(|p| (p[0], p[1])),
        legs_m: &legs,
    })
}
