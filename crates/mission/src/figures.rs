//! The figures of a mission: its plan, its replay and its frontier as plain data for
//! `saltus_figures`, which draws them as SVG.

use nalgebra::Point3;
use saltus_chta::Plan;
use saltus_figures::{
    BoxStats, Observed, PlanFigure, PlanHop, ReliabilityLoop, ReliabilityPoint, Trajectories,
};
use saltus_montecarlo::OpenLoop;

use crate::Mission;
use crate::replay::Replay;

pub use saltus_figures::View;

/// The chain's vertices (u, z), m.
fn chain(m: &Mission) -> Vec<(f64, f64)> {
    m.chain.vertices().iter().map(|v| (v.x, v.z)).collect()
}

/// The SVG of `plan` on the mission's chain: segments coloured by material where the terrain
/// has them, else by slope; the graph nodes; the hop arcs and their apexes. `None` when there
/// is nothing to draw.
#[must_use]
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
#[must_use]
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
#[must_use]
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
#[must_use]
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

/// The reliability diagram of the closed loops whose hops are scored.
#[must_use]
pub fn reliability_svg(done: &Replay) -> String {
    let points: Vec<(&str, Vec<ReliabilityPoint>)> = done
        .closed_loops
        .iter()
        .filter(|l| !l.reliability.is_empty())
        .map(|l| {
            let bins = l
                .reliability
                .iter()
                .map(|b| ReliabilityPoint {
                    predicted_success: b.predicted_success,
                    observed_success: b.observed_success,
                    interval: b.wilson95,
                    hops: b.hops,
                })
                .collect();
            (l.planner.name(), bins)
        })
        .collect();
    let loops: Vec<ReliabilityLoop<'_>> =
        points.iter().map(|(name, bins)| ReliabilityLoop { name, bins }).collect();
    saltus_figures::reliability(&loops)
}

/// The figures of `done`, a replay of `plan` (lifted as `hops`; `None` for a route's), by file
/// name: the open loop's landing errors and trajectories from above and the side, the frontier
/// (the plan's, empty for a route) with each closed loop's observed success, and the closed
/// loops' hop reliability.
#[must_use]
pub fn replay_svgs(
    m: &Mission,
    plan: Option<&Plan>,
    hops: &[saltus_lift::Hop3d],
    done: &Replay,
) -> [(&'static str, String); 5] {
    let open = &done.open_loop;
    let observed: Vec<(&str, f64, [f64; 2], f64)> = done
        .file()
        .closed_loops
        .iter()
        .filter_map(|e| e.hops.map(|h| (e.planner.name(), e.success_rate, e.wilson95, h.median)))
        .collect();
    let frontier = plan.and_then(|p| p.risk.as_ref()).map_or(&[][..], |r| &r.frontier[..]);
    [
        ("landing-errors.svg", boxplot_svg(open)),
        ("trajectories-top.svg", trajectories_svg(m, hops, open, View::Top)),
        ("trajectories-side.svg", trajectories_svg(m, hops, open, View::Side)),
        ("frontier.svg", frontier_svg(frontier, &observed)),
        ("reliability.svg", reliability_svg(done)),
    ]
}
