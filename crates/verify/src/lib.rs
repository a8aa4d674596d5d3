//! Independent checker of saltus hopping plans.
//!
//! Every hop a plan claims is re-verified by evaluating its ballistic arc directly (point
//! mass, `x'' = 0`, `z'' = -g`, z up), without the closed-form feasibility intervals the
//! planner uses: the arc must reach the landing point, leave and arrive inside the friction
//! cones and under the speed bounds of the segments it uses, keep the chain's clearance over
//! every vertex it passes, and never go through the ground in between.
//!
//! Angles are radians, counter-clockwise from +x (messages speak degrees). A take-off at
//! `(x_t, z_t)` with speed `v` and angle `theta` follows
//! `x(s) = x_t + v cos(theta) s`, `z(s) = z_t + v sin(theta) s - g s^2 / 2`.
//!
//! ```
//! use saltus_geom::{Chain, Cone, HopLimits, Point2, SegmentLimits};
//! use saltus_verify::{check_hop, CheckTolerances, HopClaim, Violation};
//!
//! let deg = f64::to_radians;
//! let forward = HopLimits {
//!     takeoff: Cone::new(deg(60.0), deg(90.0)).unwrap(),
//!     max_takeoff_speed: 10.0,
//!     landing: Cone::new(deg(-90.0), deg(-60.0)).unwrap(),
//!     max_landing_speed: 10.0,
//! };
//! let g = 3.711;
//! let chain = Chain::new(
//!     g,
//!     0.05,
//!     vec![Point2::new(0.0, 0.0), Point2::new(40.0, 0.0)],
//!     vec![SegmentLimits { forward, reverse: None }],
//! )
//! .unwrap();
//! let range = 100.0 * deg(120.0).sin() / g; // v^2 sin(2 theta) / g, about 23.336 m
//! let mut hop = HopClaim {
//!     takeoff: Point2::new(0.0, 0.0),
//!     landing: Point2::new(range, 0.0),
//!     takeoff_angle_rad: deg(60.0),
//!     takeoff_speed: 10.0,
//! };
//! let tol = CheckTolerances::default();
//! let report = check_hop(&chain, &hop, &tol).unwrap();
//! assert!((report.landing_angle_rad - deg(-60.0)).abs() < 1e-9);
//!
//! hop.takeoff_speed = 10.01;
//! let violations = check_hop(&chain, &hop, &tol).unwrap_err();
//! assert!(violations.iter().any(|v| matches!(v, Violation::TakeoffSpeed { .. })));
//! assert!(violations.iter().any(|v| matches!(v, Violation::MissesLanding { .. })));
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used, reason = "a failing test should stop loudly"))]

use std::f64::consts::{PI, TAU};

use saltus_geom::{Chain, ChainPlace, Direction, Point2};
pub use saltus_geom::{HopClaim, HopEnd};

/// Explicit tolerances of the checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckTolerances {
    /// Positions: points on the chain, the arc at the landing, joins of a path, and how close
    /// (in x) to a contact point a vertex or a ground crossing is taken as that contact, m.
    pub position_m: f64,
    /// How far outside a cone an angle may be, rad.
    pub angle_rad: f64,
    /// Relative excess of a speed over its bound that still passes.
    pub speed_rel: f64,
    /// How far below the required clearance, or below the ground, the arc may dip, m.
    pub clearance_m: f64,
}

impl Default for CheckTolerances {
    fn default() -> Self {
        Self { position_m: 1e-6, angle_rad: 1e-9, speed_rel: 1e-9, clearance_m: 1e-7 }
    }
}

/// What the direct evaluation found for one hop. Everything here is computed from the arc
/// (take-off point, angle and speed), not from the claim's other fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcReport {
    /// The hop's direction along the chain.
    pub direction: Direction,
    /// Time from take-off to the landing x, s.
    pub flight_time_s: f64,
    /// Global angle of the velocity at touch-down, rad, in (-pi, pi].
    pub landing_angle_rad: f64,
    /// Speed at touch-down, m/s.
    pub landing_speed: f64,
    /// The highest point of the arc between take-off and landing.
    pub apex: Point2,
    /// The smallest height of the arc over a chain vertex strictly between take-off and
    /// landing (`z_arc(x_i) - z_i`), m; `None` when the hop passes no vertex.
    pub min_vertex_clearance_m: Option<f64>,
    /// The segment whose take-off limits the hop uses.
    pub takeoff_segment: usize,
    /// The segment whose landing limits the hop uses.
    pub landing_segment: usize,
}

/// One way a hop is wrong. Values are those found for the hop and the limits they broke.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Violation {
    /// A coordinate, the angle or the speed is NaN or infinite.
    #[error("the hop has a NaN or infinite coordinate, angle or speed")]
    NotFinite,
    /// The take-off speed is zero or negative.
    #[error("take-off speed {speed} m/s is not positive")]
    SpeedNotPositive {
        /// The claimed speed, m/s.
        speed: f64,
    },
    /// An end of the hop is not on the chain.
    #[error("the {which} point is {distance_m} m from the chain")]
    NotOnChain {
        /// Which end.
        which: HopEnd,
        /// Its distance to the chain, m.
        distance_m: f64,
    },
    /// Take-off and landing share their x, or the take-off velocity is vertical.
    #[error(
        "the hop has no horizontal motion (take-off and landing share x, or the take-off velocity is vertical)"
    )]
    NoHorizontalMotion,
    /// The horizontal velocity points away from the landing point.
    #[error("the take-off velocity points away from the landing point")]
    WrongWay,
    /// The arc at the landing x is not at the landing height.
    #[error("the arc passes {miss_m} m above the landing point at its x (negative: below)")]
    MissesLanding {
        /// `z_arc(x_l) - z_l`, m.
        miss_m: f64,
    },
    /// The chain has no limits for the hop's direction at one of its ends.
    #[error("no {direction:?} hop limits at the {which} point")]
    NoLimits {
        /// Which end.
        which: HopEnd,
        /// The hop's direction.
        direction: Direction,
    },
    /// The take-off angle is outside the take-off cone.
    #[error("take-off angle {:.6} deg is {:.6} deg outside its cone", .angle_rad.to_degrees(), -.margin_rad.to_degrees())]
    TakeoffAngle {
        /// The take-off angle, rad, in (-pi, pi].
        angle_rad: f64,
        /// Its signed margin inside the cone (negative here), rad.
        margin_rad: f64,
    },
    /// The landing angle is outside the landing cone.
    #[error("landing angle {:.6} deg is {:.6} deg outside its cone", .angle_rad.to_degrees(), -.margin_rad.to_degrees())]
    LandingAngle {
        /// The landing angle found, rad, in (-pi, pi].
        angle_rad: f64,
        /// Its signed margin inside the cone (negative here), rad.
        margin_rad: f64,
    },
    /// The take-off speed is above its bound.
    #[error("take-off speed {speed} m/s is above its bound {max} m/s")]
    TakeoffSpeed {
        /// The take-off speed, m/s.
        speed: f64,
        /// The bound, m/s.
        max: f64,
    },
    /// The landing speed is above its bound.
    #[error("landing speed {speed} m/s is above its bound {max} m/s")]
    LandingSpeed {
        /// The landing speed found, m/s.
        speed: f64,
        /// The bound, m/s.
        max: f64,
    },
    /// The arc passes a chain vertex lower than the chain's clearance.
    #[error(
        "the arc passes {clearance_m} m above vertex {vertex}, less than the required {required_m} m"
    )]
    Clearance {
        /// Index of the vertex in the chain.
        vertex: usize,
        /// `z_arc(x_i) - z_i`, m.
        clearance_m: f64,
        /// The chain's clearance, m.
        required_m: f64,
    },
    /// The arc goes through or below a segment between its ends.
    #[error("the arc goes through or below segment {segment} at x = {x} m")]
    CrossesSegment {
        /// Index of the segment in the chain.
        segment: usize,
        /// Where: a crossing, or a point where the arc is below the segment, m.
        x: f64,
    },
}

/// Why a whole path is wrong: the first fault found, walking from the start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathViolation {
    /// A hop is wrong.
    #[error("hop {index}: {}", join(.violations))]
    Hop {
        /// Index of the hop in the path.
        index: usize,
        /// Everything wrong with it.
        violations: Vec<Violation>,
    },
    /// A hop does not take off where the previous one landed (or at the start, for hop 0).
    #[error(
        "hop {index} takes off {distance_m} m from where the path is (the previous landing, or the start for hop 0)"
    )]
    Gap {
        /// Index of the hop.
        index: usize,
        /// Distance between its take-off and the previous landing (or the start), m.
        distance_m: f64,
    },
    /// The last hop does not land at the goal.
    #[error("the last hop lands {distance_m} m from the goal")]
    EndsOffGoal {
        /// Distance between the last landing and the goal, m.
        distance_m: f64,
    },
    /// The path has no hops but the start is not the goal.
    #[error("the path has no hops but the goal is {distance_m} m from the start")]
    EmptyButApart {
        /// Distance between start and goal, m.
        distance_m: f64,
    },
}

/// The violations as one line.
fn join(violations: &[Violation]) -> String {
    violations.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
}

/// `value <= limit`, false for NaN: every check reads "passes when at most the limit".
fn at_most(value: f64, limit: f64) -> bool {
    value <= limit
}

/// An angle taken into (-pi, pi].
fn principal(angle_rad: f64) -> f64 {
    if angle_rad > -PI && angle_rad <= PI {
        return angle_rad;
    }
    let a = (angle_rad + PI).rem_euclid(TAU) - PI;
    if a <= -PI { a + TAU } else { a }
}

/// Distance from `p` to the nearest point of the chain, m.
fn distance_to_chain(chain: &Chain, p: Point2) -> f64 {
    chain
        .vertices()
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dz) = (b.x - a.x, b.z - a.z);
            let t = (((p.x - a.x) * dx + (p.z - a.z) * dz) / (dx * dx + dz * dz)).clamp(0.0, 1.0);
            if t.is_finite() {
                Point2::new(a.x + t * dx, a.z + t * dz).distance(p)
            } else {
                a.distance(p).min(b.distance(p))
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The ballistic arc as a function of x.
struct Arc {
    x0: f64,
    z0: f64,
    vx: f64,
    vz0: f64,
    g: f64,
}

impl Arc {
    /// Time at which the arc reaches `x`, s.
    fn time_at(&self, x: f64) -> f64 {
        (x - self.x0) / self.vx
    }

    /// Height of the arc at `x`.
    fn z_at(&self, x: f64) -> f64 {
        let s = self.time_at(x);
        self.z0 + self.vz0 * s - 0.5 * self.g * s * s
    }

    /// dz/dx of the arc at `x`.
    fn slope_at(&self, x: f64) -> f64 {
        (self.vz0 - self.g * self.time_at(x)) / self.vx
    }

    /// The speed and the angle (principal, rad) of the velocity at the end of a flight of
    /// `flight_time_s`.
    fn touchdown(&self, flight_time_s: f64) -> (f64, f64) {
        let vz_land = self.vz0 - self.g * flight_time_s;
        (self.vx.hypot(vz_land), principal(vz_land.atan2(self.vx)))
    }

    /// The highest point of the arc over a flight of `flight_time_s`.
    fn apex(&self, flight_time_s: f64) -> Point2 {
        let s_apex = (self.vz0 / self.g).max(0.0).min(flight_time_s);
        Point2::new(
            self.x0 + self.vx * s_apex,
            self.z0 + self.vz0 * s_apex - 0.5 * self.g * s_apex * s_apex,
        )
    }

    /// The curvature coefficient `A` of `z(x) = ... - A (x - x0)^2`.
    fn bend(&self) -> f64 {
        0.5 * self.g / (self.vx * self.vx)
    }
}

/// Where `p` is on the chain, or a [`Violation::NotOnChain`] pushed to `found`.
fn locate(
    chain: &Chain,
    p: Point2,
    tol: &CheckTolerances,
    which: HopEnd,
    found: &mut Vec<Violation>,
) -> Option<ChainPlace> {
    match chain.locate(p, tol.position_m) {
        Ok(place) => Some(place),
        Err(_) => {
            found.push(Violation::NotOnChain { which, distance_m: distance_to_chain(chain, p) });
            None
        }
    }
}

/// The real roots of `d0 + d1 w - a w^2 = 0` (a >= 0), computed without cancellation.
fn concave_roots(d0: f64, d1: f64, a: f64) -> [Option<f64>; 2] {
    let disc = d1 * d1 + 4.0 * a * d0;
    if disc.is_nan() || disc < 0.0 {
        return [None, None];
    }
    // a w^2 - d1 w - d0 = 0: q = (d1 + sign(d1) sqrt(disc)) / 2, roots q / a and -d0 / q.
    let q = 0.5 * (d1 + disc.sqrt().copysign(d1));
    if q == 0.0 {
        // d1 = 0 and disc = 0, so d0 = 0: a double root at 0 (or, with a = 0, d = 0).
        return [Some(0.0), None];
    }
    let finite = |w: f64| w.is_finite().then_some(w);
    [finite(q / a), finite(-d0 / q)]
}

/// Checks one hop by evaluating its arc.
///
/// # Errors
/// Every [`Violation`] found (more than one when several checks fail).
pub fn check_hop(
    chain: &Chain,
    hop: &HopClaim,
    tol: &CheckTolerances,
) -> Result<ArcReport, Vec<Violation>> {
    let HopClaim { takeoff, landing, takeoff_angle_rad: theta, takeoff_speed: v } = *hop;
    if ![takeoff.x, takeoff.z, landing.x, landing.z, theta, v].iter().all(|c| c.is_finite()) {
        return Err(vec![Violation::NotFinite]);
    }
    let mut found = Vec::new();
    let takeoff_place = locate(chain, takeoff, tol, HopEnd::Takeoff, &mut found);
    let landing_place = locate(chain, landing, tol, HopEnd::Landing, &mut found);
    if v <= 0.0 {
        found.push(Violation::SpeedNotPositive { speed: v });
    }
    // Any horizontal motion at all sets the direction: a nearly vertical hop of less than the
    // position tolerance in x is still a hop, checked by its arc like any other.
    let dx = landing.x - takeoff.x;
    let Some(direction) = direction_of(dx) else {
        found.push(Violation::NoHorizontalMotion);
        return Err(found);
    };
    if v <= 0.0 {
        return Err(found);
    }

    // 1. The arc and its flight time.
    let (vx, vz0) = (v * theta.cos(), v * theta.sin());
    let flight_time_s = dx / vx;
    if let Some(violation) = flight_time_violation(flight_time_s) {
        found.push(violation);
        return Err(found);
    }
    let arc = Arc { x0: takeoff.x, z0: takeoff.z, vx, vz0, g: chain.gravity() };

    // 2. The arc reaches the landing point.
    let miss_m = arc.z_at(landing.x) - landing.z;
    if !at_most(miss_m.abs(), tol.position_m) {
        found.push(Violation::MissesLanding { miss_m });
    }

    // 3. Touch-down velocity.
    let (landing_speed, landing_angle_rad) = arc.touchdown(flight_time_s);

    // 4. Cones and speed bounds.
    let takeoff_end = (takeoff_place, HopEnd::Takeoff);
    let takeoff_segment =
        check_end_limits(chain, takeoff_end, direction, (theta, v), tol, &mut found);
    let (landing_end, touchdown) =
        ((landing_place, HopEnd::Landing), (landing_angle_rad, landing_speed));
    let landing_segment =
        check_end_limits(chain, landing_end, direction, touchdown, tol, &mut found);

    // 5. Clearance over every vertex passed.
    let (x_lo, x_hi) = (takeoff.x.min(landing.x), takeoff.x.max(landing.x));
    let min_vertex_clearance_m = check_vertex_clearance(chain, &arc, (x_lo, x_hi), tol, &mut found);

    // 6. The arc never goes through the ground between its ends.
    let ends = (takeoff.x, landing.x);
    check_ground_crossings(chain, &arc, ends, (x_lo, x_hi), tol, &mut found);
    if !found.is_empty() {
        return Err(found);
    }
    let (Some(takeoff_segment), Some(landing_segment)) = (takeoff_segment, landing_segment) else {
        // Unreachable: a place without limits was reported above.
        return Err(found);
    };
    Ok(ArcReport {
        direction,
        flight_time_s,
        landing_angle_rad,
        landing_speed,
        // 7. The apex over [0, T].
        apex: arc.apex(flight_time_s),
        min_vertex_clearance_m,
        takeoff_segment,
        landing_segment,
    })
}

/// The direction of a hop that moves `dx` in x, None without horizontal motion.
fn direction_of(dx: f64) -> Option<Direction> {
    if dx > 0.0 {
        Some(Direction::Forward)
    } else if dx < 0.0 {
        Some(Direction::Reverse)
    } else {
        None
    }
}

/// What is wrong with a flight time, s, that is not finite or not positive.
fn flight_time_violation(flight_time_s: f64) -> Option<Violation> {
    if !flight_time_s.is_finite() {
        Some(Violation::NoHorizontalMotion)
    } else if flight_time_s <= 0.0 {
        Some(Violation::WrongWay)
    } else {
        None
    }
}

/// Whether `speed` is within `max`, with the speed tolerance.
fn speed_ok(speed: f64, max: f64, tol: &CheckTolerances) -> bool {
    at_most(speed, max * (1.0 + tol.speed_rel))
}

/// Checks the `end` of a hop, its angle and speed `(angle_rad, speed)` (the take-off's, or
/// the velocity's at touch-down), against that end's cone and speed bound at `place` (if
/// located), pushing what fails to `found`; the segment whose limits apply.
fn check_end_limits(
    chain: &Chain,
    (place, end): (Option<ChainPlace>, HopEnd),
    direction: Direction,
    (angle_rad, speed): (f64, f64),
    tol: &CheckTolerances,
    found: &mut Vec<Violation>,
) -> Option<usize> {
    let place = place?;
    let Some((segment, limits)) = chain.end_limits(place, direction, end) else {
        found.push(Violation::NoLimits { which: end, direction });
        return None;
    };
    let (cone, max) = match end {
        HopEnd::Takeoff => (&limits.takeoff, limits.max_takeoff_speed),
        HopEnd::Landing => (&limits.landing, limits.max_landing_speed),
    };
    let margin_rad = cone.margin_rad(angle_rad);
    if !at_most(-margin_rad, tol.angle_rad) {
        found.push(match end {
            HopEnd::Takeoff => {
                Violation::TakeoffAngle { angle_rad: principal(angle_rad), margin_rad }
            }
            HopEnd::Landing => Violation::LandingAngle { angle_rad, margin_rad },
        });
    }
    if !speed_ok(speed, max, tol) {
        found.push(match end {
            HopEnd::Takeoff => Violation::TakeoffSpeed { speed, max },
            HopEnd::Landing => Violation::LandingSpeed { speed, max },
        });
    }
    Some(segment)
}

/// Checks the clearance of the arc over every vertex passed strictly between `x_lo` and `x_hi`
/// (the hop's ends, the position tolerance in from each), pushing what fails to `found`; the
/// smallest clearance, m, if any vertex is passed.
fn check_vertex_clearance(
    chain: &Chain,
    arc: &Arc,
    (x_lo, x_hi): (f64, f64),
    tol: &CheckTolerances,
    found: &mut Vec<Violation>,
) -> Option<f64> {
    let pos = tol.position_m;
    let required_m = chain.clearance();
    let mut min_vertex_clearance_m: Option<f64> = None;
    // The chain's x increases strictly: the vertices passed are one run of them.
    let vertices = chain.vertices();
    let passed = vertices.partition_point(|p| p.x <= x_lo + pos)
        ..vertices.partition_point(|p| p.x < x_hi - pos);
    for (vertex, p) in vertices.iter().enumerate().take(passed.end).skip(passed.start) {
        let clearance_m = arc.z_at(p.x) - p.z;
        min_vertex_clearance_m =
            Some(min_vertex_clearance_m.map_or(clearance_m, |m| m.min(clearance_m)));
        if !at_most(required_m - tol.clearance_m, clearance_m) {
            found.push(Violation::Clearance { vertex, clearance_m, required_m });
        }
    }
    min_vertex_clearance_m
}

/// Checks that the arc never goes through the ground between its ends (x of take-off and of
/// landing; `(x_lo, x_hi)` the lesser and the greater), pushing each segment it crosses to
/// `found`.
fn check_ground_crossings(
    chain: &Chain,
    arc: &Arc,
    (takeoff_x, landing_x): (f64, f64),
    (x_lo, x_hi): (f64, f64),
    tol: &CheckTolerances,
    found: &mut Vec<Violation>,
) {
    let pos = tol.position_m;
    let vertices = chain.vertices();
    let is_contact = |x: f64| (x - takeoff_x).abs() <= pos || (x - landing_x).abs() <= pos;
    // The segments under the arc: from the last one that starts at or before x_lo to the last
    // one that starts before x_hi (any other has no part in (x_lo, x_hi)).
    let under = vertices.partition_point(|p| p.x <= x_lo).saturating_sub(1)
        ..vertices.partition_point(|p| p.x < x_hi);
    for (segment, w) in vertices.windows(2).enumerate().take(under.end).skip(under.start) {
        let (a, b) = (w[0], w[1]);
        let (lo, hi) = (a.x.max(x_lo), b.x.min(x_hi));
        if hi <= lo {
            continue;
        }
        let slope = (b.z - a.z) / (b.x - a.x);
        let ground = |x: f64| {
            // Interpolate from the nearer end of the segment.
            if x - a.x <= b.x - x { a.z + slope * (x - a.x) } else { b.z - slope * (b.x - x) }
        };
        // d(w) = z_arc(lo + w) - z_segment(lo + w) = d0 + d1 w - A w^2 on [0, hi - lo].
        let d0 = arc.z_at(lo) - ground(lo);
        let d1 = arc.slope_at(lo) - slope;
        let crossing = concave_roots(d0, d1, arc.bend())
            .into_iter()
            .flatten()
            .map(|w| lo + w)
            .find(|&x| x > lo && x < hi && !is_contact(x));
        if let Some(x) = crossing {
            found.push(Violation::CrossesSegment { segment, x });
            continue;
        }
        let mid = 0.5 * (lo + hi);
        if !at_most(-tol.clearance_m, arc.z_at(mid) - ground(mid)) {
            found.push(Violation::CrossesSegment { segment, x: mid });
        }
    }
}

/// Checks a whole path from `start` to `goal`: every hop passes [`check_hop`], each takes off
/// where the previous one landed (the first at `start`), and the last lands at `goal`, all
/// within `tol.position_m`. An empty path is valid only when `start` is `goal`.
///
/// # Errors
/// The first [`PathViolation`] found, walking from the start.
pub fn check_path(
    chain: &Chain,
    start: Point2,
    goal: Point2,
    hops: &[HopClaim],
    tol: &CheckTolerances,
) -> Result<Vec<ArcReport>, PathViolation> {
    let Some(last) = hops.last() else {
        let distance_m = start.distance(goal);
        return if at_most(distance_m, tol.position_m) {
            Ok(Vec::new())
        } else {
            Err(PathViolation::EmptyButApart { distance_m })
        };
    };
    let mut at = start;
    let mut reports = Vec::with_capacity(hops.len());
    for (index, hop) in hops.iter().enumerate() {
        let distance_m = at.distance(hop.takeoff);
        if !at_most(distance_m, tol.position_m) {
            return Err(PathViolation::Gap { index, distance_m });
        }
        let report = check_hop(chain, hop, tol)
            .map_err(|violations| PathViolation::Hop { index, violations })?;
        reports.push(report);
        at = hop.landing;
    }
    let distance_m = last.landing.distance(goal);
    if !at_most(distance_m, tol.position_m) {
        return Err(PathViolation::EndsOffGoal { distance_m });
    }
    Ok(reports)
}

#[cfg(test)]
mod tests;
