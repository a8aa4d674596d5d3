//! A plan as readable text, the way the CLI prints it.

use std::fmt::Write as _;

use saltus_chta::{Outcome, Plan};

use crate::plan::reason;

/// The plan as `saltus chta` and `saltus plan` print it: the outcome, a row per hop, the
/// objective's predicted success and the frontier.
#[must_use]
pub fn plan_table(plan: &Plan) -> String {
    let mut out = String::new();
    match &plan.outcome {
        Outcome::Infeasible(u) => {
            let _ = writeln!(out, "infeasible: {}", reason(u));
            return out;
        }
        Outcome::Unsafe(u) => {
            let _ = writeln!(out, "infeasible: {}", crate::plan::unsafe_reason(u));
            frontier(&mut out, plan);
            return out;
        }
        Outcome::Feasible(_) => {}
    }
    let _ = writeln!(
        out,
        "feasible: {} hops (at least {} by the reach), total take-off speed {:.3} m/s, {} points \
         per segment, split {}",
        plan.hops().len(),
        plan.lower_bound_hops,
        plan.total_takeoff_speed(),
        plan.points_per_segment,
        crate::plan::SplitFile::from(plan.split).name(),
    );
    let _ = writeln!(
        out,
        "{:>4}  {:>22}  {:>22}  {:>8}  {:>7}  {:>8}  {:>7}  {:>7}  {:>7}  binding",
        "hop",
        "take-off [x, z] m",
        "landing [x, z] m",
        "angle°",
        "v m/s",
        "land°",
        "vl m/s",
        "t s",
        "success"
    );
    for (i, h) in plan.hops().iter().enumerate() {
        let _ = writeln!(
            out,
            "{:>4}  {:>22}  {:>22}  {:>8.3}  {:>7.3}  {:>8.3}  {:>7.3}  {:>7.3}  {:>7}  {}",
            i + 1,
            format!("[{:.3}, {:.3}]", h.takeoff.x, h.takeoff.z),
            format!("[{:.3}, {:.3}]", h.landing.x, h.landing.z),
            h.takeoff_angle_rad.to_degrees(),
            h.takeoff_speed,
            h.landing_angle_rad.to_degrees(),
            h.landing_speed,
            h.flight_time_s,
            h.success_probability.map_or_else(|| "-".to_owned(), |p| format!("{:.1} %", 100.0 * p)),
            h.binding.iter().map(|c| c.name()).collect::<Vec<_>>().join(", "),
        );
    }
    if let Some(r) = &plan.risk {
        let name = crate::plan::ObjectiveFile::from(r.objective).name();
        let _ = writeln!(
            out,
            "objective {name}: predicted mission success {:.1} %",
            100.0 * r.predicted_success
        );
    }
    frontier(&mut out, plan);
    out
}

/// The frontier line, when the plan has one.
fn frontier(out: &mut String, plan: &Plan) {
    if let Some(r) = plan.risk.as_ref().filter(|r| !r.frontier.is_empty()) {
        let points: Vec<String> = r
            .frontier
            .iter()
            .map(|f| format!("{} hops {:.1} %", f.hops, 100.0 * f.predicted_success))
            .collect();
        let _ = writeln!(out, "best predicted success with at most: {}", points.join(", "));
    }
}
