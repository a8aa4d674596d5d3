//! The independent check every printed plan passes.

use saltus_chta::Plan;
use saltus_geom::Chain;
use saltus_verify::{CheckTolerances, HopClaim, check_path};

use crate::Internal;

/// Re-verifies `plan` by evaluating each arc directly; an [`Internal`] error when it fails.
pub fn check_plan(chain: &Chain, plan: &Plan) -> Result<(), Internal> {
    if !plan.is_feasible() {
        return Ok(());
    }
    let claims: Vec<HopClaim> = plan
        .hops()
        .iter()
        .map(|h| HopClaim {
            takeoff: h.takeoff,
            landing: h.landing,
            takeoff_angle_rad: h.takeoff_angle_rad,
            takeoff_speed: h.takeoff_speed,
        })
        .collect();
    check_path(chain, plan.start, plan.goal, &claims, &CheckTolerances::default())
        .map(|_| ())
        .map_err(|v| Internal(format!("the plan failed the independent ballistic check: {v}")))
}
