//! What the risk-aware choice of [`crate::risk`] scores and reports, which a plan carries: the
//! hop a success model scores (`Candidate`, from `Hop::candidate`), the objective, and the risk
//! of a risk-aware plan (`Plan::risk`) or why it has none within its budget (`Outcome::Unsafe`).
//! Named in [`crate::risk`], which re-exports them.

use saltus_geom::{Direction, Point2};

/// A hop to score, in the chain's global frame: one ballistic arc, which from `takeoff` at
/// the angle and speed reaches `landing` after `flight_time_s` (a model may read it either
/// way).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Forward (+x) or reverse.
    pub direction: Direction,
    /// Take-off point, m.
    pub takeoff: Point2,
    /// Landing point, m.
    pub landing: Point2,
    /// Take-off angle, rad, counter-clockwise from +x, global.
    pub takeoff_angle_rad: f64,
    /// Take-off speed, m/s.
    pub takeoff_speed: f64,
    /// Flight time, s.
    pub flight_time_s: f64,
}

/// What a plan optimises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// The fewest hops, then the least total take-off speed (the paper's plan).
    FewestHops,
    /// The highest predicted mission success within the hop budget; fewer hops on a tie.
    Safest,
    /// The fewest hops whose predicted mission success reaches this probability.
    MinSuccess(f64),
}

/// The best predicted mission success with at most `hops` hops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontierPoint {
    /// Hops, at most.
    pub hops: u64,
    /// The predicted mission success of the best path found with at most that many hops.
    pub predicted_success: f64,
}

/// What a risk-aware plan adds.
#[derive(Clone, Debug, PartialEq)]
pub struct Risk {
    /// The objective planned for.
    pub objective: Objective,
    /// Their product; for a plan that misses its `MinSuccess`, the best found.
    pub predicted_success: f64,
    /// From the fewest hops up to six more (within the budget), when asked for.
    pub frontier: Vec<FrontierPoint>,
}

/// No path within the hop budget reaches the `MinSuccess` asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unsafe {
    /// The threshold.
    pub min_success: f64,
    /// The best predicted mission success found within the budget.
    pub best_success: f64,
    /// Its hops.
    pub best_hops: u64,
    /// The hop budget.
    pub max_hops: u64,
}
