//! One hop between two points, in the forward frame (landing at larger x than take-off):
//! the exact feasible take-off-angle interval of Propositions 1-2 and the optimal angle.
//!
//! A reverse hop is solved here after mirroring x -> -x (points and limits); see
//! [`crate::frame`].

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use saltus_geom::{HopLimits, Point2};

use crate::Tolerances;

/// A constraint of the analysis: one of the five limits of a hop, or an edge of the forward
/// half-plane that bounds the angle when the limits do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Constraint {
    /// The take-off friction cone.
    TakeoffCone,
    /// The landing friction cone (through tan(theta_l) = 2 tan(beta) - tan(theta)).
    LandingCone,
    /// The take-off speed bound (actuator saturation).
    TakeoffSpeed,
    /// The landing speed bound (damage-free landing).
    LandingSpeed,
    /// Clearance eps over the chain vertices between take-off and landing.
    Clearance,
    /// theta must exceed the line-of-sight angle beta (an open bound).
    LineOfSight,
    /// theta must stay below 90 deg, where a forward hop stops moving forward (an open bound).
    Vertical,
}

impl Constraint {
    /// The name used in plan files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::TakeoffCone => "takeoff_cone",
            Self::LandingCone => "landing_cone",
            Self::TakeoffSpeed => "takeoff_speed",
            Self::LandingSpeed => "landing_speed",
            Self::Clearance => "clearance",
            Self::LineOfSight => "line_of_sight",
            Self::Vertical => "vertical",
        }
    }
}

/// One end of a feasible take-off-angle interval and the constraint that sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleBound {
    /// The angle, rad, forward frame.
    pub angle_rad: f64,
    /// The constraint that sets it (the first one, in [`Constraint`] order, on a tie).
    pub by: Constraint,
}

/// The feasible take-off angles Theta = [lower, upper] of a hop, forward frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleInterval {
    /// theta_minus.
    pub lower: AngleBound,
    /// theta_plus.
    pub upper: AngleBound,
}

impl AngleInterval {
    /// Whether the interval holds no angle.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        !(self.lower.angle_rad <= self.upper.angle_rad)
    }

    /// `theta` clamped into the interval (to the upper end when the interval is empty).
    #[must_use]
    pub fn clamp(&self, theta: f64) -> f64 {
        theta.max(self.lower.angle_rad).min(self.upper.angle_rad)
    }
}

/// Which end of a hop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The take-off.
    Takeoff,
    /// The landing.
    Landing,
}

/// Why no single hop joins two points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Infeasible {
    /// The two points coincide (closer than the length tolerance).
    Coincident,
    /// The landing point is not ahead of the take-off point in x (a vertical or backward hop
    /// in this frame).
    NotForward,
    /// Farther than any take-off within the take-off speed bound reaches (eq. 16).
    TakeoffSpeedReach {
        /// Line-of-sight distance R, m.
        range_m: f64,
        /// Largest R at this beta, vt_max^2 / (g (1 + sin beta)), m.
        max_range_m: f64,
    },
    /// Farther than any hop landing within the landing speed bound reaches (eq. 18); this
    /// includes drops so deep that gravity alone exceeds the bound.
    LandingSpeedReach {
        /// Line-of-sight distance R, m.
        range_m: f64,
        /// Largest R at this beta, vl_max^2 / (g (1 - sin beta)), m.
        max_range_m: f64,
    },
    /// A cone holds no direction of a forward hop (take-off cone outside (-90, 90) deg, or
    /// landing cone outside it).
    ConeOutsideHalfPlane(End),
    /// The constraints leave no take-off angle: lower is above upper.
    Empty(AngleInterval),
    /// The line of sight is so close to vertical that the closed forms lose their precision
    /// (a hop count or speed would not be finite and positive).
    Degenerate,
    /// Along a segment: more hops than the tolerated maximum per edge.
    TooManyHops {
        /// Hops needed.
        hops: u64,
    },
}

/// The two ends and limits of a hop in the forward frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardHop {
    /// Take-off point.
    pub takeoff: Point2,
    /// Landing point, at larger x.
    pub landing: Point2,
    /// Limits at take-off (cone and speed used), forward frame.
    pub takeoff_limits: HopLimits,
    /// Limits at landing (cone and speed used), forward frame.
    pub landing_limits: HopLimits,
    /// Gravity, m/s^2.
    pub gravity: f64,
    /// Clearance eps over intermediate vertices, m.
    pub clearance: f64,
}

/// Line-of-sight geometry of a forward hop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Los {
    /// Horizontal distance, m, > 0.
    pub dx: f64,
    /// Height gain, m.
    pub dz: f64,
    /// Distance R, m.
    pub range_m: f64,
    /// Angle beta, rad, in (-pi/2, pi/2).
    pub beta_rad: f64,
}

impl Los {
    /// The line of sight from `t` to `l`.
    ///
    /// # Errors
    /// [`Infeasible::Coincident`] or [`Infeasible::NotForward`].
    pub fn new(t: Point2, l: Point2, tol: &Tolerances) -> Result<Self, Infeasible> {
        let (dx, dz) = (l.x - t.x, l.z - t.z);
        let range_m = dx.hypot(dz);
        if range_m <= tol.length_m {
            return Err(Infeasible::Coincident);
        }
        if dx <= tol.length_m {
            return Err(Infeasible::NotForward);
        }
        Ok(Self { dx, dz, range_m, beta_rad: dz.atan2(dx) })
    }

    /// sin(2 theta - beta) - sin(beta) = 2 cos(theta) sin(theta - beta): positive for theta in
    /// (beta, pi/2).
    #[must_use]
    pub fn q(&self, theta: f64) -> f64 {
        2.0 * theta.cos() * (theta - self.beta_rad).sin()
    }

    /// The take-off speed that lands a hop over `range_m` along this line of sight at angle
    /// `theta` (eq. 9).
    #[must_use]
    pub fn speed_for(&self, range_m: f64, theta: f64, gravity: f64) -> f64 {
        let c = self.beta_rad.cos();
        (range_m * gravity * c * c / self.q(theta)).sqrt()
    }
}

/// The take-off angles whose speed along `los` stays within `max_speed_sq` (m^2/s^2): a
/// closed interval symmetric about pi/4 + beta/2 (eqs. 15 and 17), or `None` when R is out of
/// reach.
fn speed_interval(los: &Los, gravity: f64, max_speed_sq: f64) -> Option<(f64, f64)> {
    if max_speed_sq <= 0.0 {
        return None;
    }
    let (sb, cb) = los.beta_rad.sin_cos();
    let s = los.range_m * gravity * cb * cb / max_speed_sq + sb;
    if s > 1.0 {
        return None;
    }
    let half = 0.5 * s.asin();
    Some((0.5 * los.beta_rad + half, FRAC_PI_2 + 0.5 * los.beta_rad - half))
}

/// The take-off angles (forward frame) whose landing angle lies in `landing`: from
/// tan(theta_l) = 2 tan(beta) - tan(theta), decreasing in theta (ERRATA 1), with the cone first
/// clipped to [-pi/2, pi/2] so that no tangent wraps.
fn landing_interval(los: &Los, landing: &saltus_geom::Cone) -> Option<(f64, f64)> {
    let (c, d) = landing.clip_to(-FRAC_PI_2, FRAC_PI_2)?;
    let (sb, cb) = los.beta_rad.sin_cos();
    // atan(2 tan(beta) - tan(phi)) without a tangent that could blow up at +-pi/2.
    let takeoff_for = |phi: f64| {
        let (sp, cp) = phi.sin_cos();
        (2.0 * sb * cp - sp * cb).atan2(cb * cp)
    };
    Some((takeoff_for(d), takeoff_for(c)))
}

/// Raises `bound` to `angle` when higher (ties keep the earlier constraint).
fn raise(bound: &mut AngleBound, angle_rad: f64, by: Constraint) {
    if angle_rad > bound.angle_rad {
        *bound = AngleBound { angle_rad, by };
    }
}

/// Lowers `bound` to `angle` when lower.
fn lower(bound: &mut AngleBound, angle_rad: f64, by: Constraint) {
    if angle_rad < bound.angle_rad {
        *bound = AngleBound { angle_rad, by };
    }
}

/// The angle interval from the cones alone, inside the open half-plane (beta, pi/2): the
/// paper's eqs. (24)-(25), shared by single hops and hops along a segment.
///
/// # Errors
/// [`Infeasible::ConeOutsideHalfPlane`] when a cone holds no forward direction.
pub fn cone_interval(
    los: &Los,
    takeoff_limits: &HopLimits,
    landing_limits: &HopLimits,
) -> Result<AngleInterval, Infeasible> {
    let mut lo = AngleBound { angle_rad: los.beta_rad, by: Constraint::LineOfSight };
    let mut hi = AngleBound { angle_rad: FRAC_PI_2, by: Constraint::Vertical };
    let (a, b) = takeoff_limits
        .takeoff
        .clip_to(-FRAC_PI_2, FRAC_PI_2)
        .ok_or(Infeasible::ConeOutsideHalfPlane(End::Takeoff))?;
    raise(&mut lo, a, Constraint::TakeoffCone);
    lower(&mut hi, b, Constraint::TakeoffCone);
    let (a, b) = landing_interval(los, &landing_limits.landing)
        .ok_or(Infeasible::ConeOutsideHalfPlane(End::Landing))?;
    raise(&mut lo, a, Constraint::LandingCone);
    lower(&mut hi, b, Constraint::LandingCone);
    Ok(AngleInterval { lower: lo, upper: hi })
}

/// A feasible single hop: its interval, the chosen (least-speed) angle and speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopSolution {
    /// Line of sight.
    pub los: Los,
    /// The feasible take-off angles Theta.
    pub interval: AngleInterval,
    /// theta* (eq. 22): pi/4 + beta/2 clamped into Theta, forward frame, rad.
    pub takeoff_angle_rad: f64,
    /// The take-off speed at theta*, m/s.
    pub takeoff_speed: f64,
}

/// Solves one hop exactly (Proposition 1 with the errata): the interval of take-off angles
/// that meets both cones, both speed bounds and clearance over every obstacle strictly between
/// the ends in x, and the optimal angle theta* of Proposition 2.
///
/// `obstacles` are chain vertices in the forward frame; any may be passed, those not strictly
/// between the ends (by more than the length tolerance) are ignored. Clearance over vertices
/// is exact for a polygonal chain (ERRATA 4): the arc is concave.
///
/// # Errors
/// The reason no hop exists, as data.
pub fn solve(
    hop: &ForwardHop,
    obstacles: impl IntoIterator<Item = Point2>,
    tol: &Tolerances,
) -> Result<HopSolution, Infeasible> {
    let los = Los::new(hop.takeoff, hop.landing, tol)?;
    let g = hop.gravity;
    let vt = hop.takeoff_limits.max_takeoff_speed;
    let (ts_lo, ts_hi) = speed_interval(&los, g, vt * vt).ok_or(Infeasible::TakeoffSpeedReach {
        range_m: los.range_m,
        max_range_m: vt * vt / (g * (1.0 + los.beta_rad.sin())),
    })?;
    let vl = hop.landing_limits.max_landing_speed;
    // v_l^2 = v_t^2 - 2 g R sin(beta): the landing bound is a take-off bound of vl^2 + 2 g R sin(beta).
    let landing_sq = vl * vl + 2.0 * los.range_m * g * los.beta_rad.sin();
    let (ls_lo, ls_hi) =
        speed_interval(&los, g, landing_sq).ok_or(Infeasible::LandingSpeedReach {
            range_m: los.range_m,
            max_range_m: vl * vl / (g * (1.0 - los.beta_rad.sin())),
        })?;
    let mut interval = cone_interval(&los, &hop.takeoff_limits, &hop.landing_limits)?;
    raise(&mut interval.lower, ts_lo, Constraint::TakeoffSpeed);
    lower(&mut interval.upper, ts_hi, Constraint::TakeoffSpeed);
    raise(&mut interval.lower, ls_lo, Constraint::LandingSpeed);
    lower(&mut interval.upper, ls_hi, Constraint::LandingSpeed);
    if interval.is_empty() {
        return Err(Infeasible::Empty(interval));
    }
    // Clearance: the arc through both ends at angle theta stands above the line of sight by
    // (tan(theta) - tan(beta)) d (D - d) / D at horizontal distance d; it must exceed each
    // vertex's height h above the line of sight (plus eps). The bound is on tan(theta).
    let tan_beta = los.dz / los.dx;
    let tan_upper = interval.upper.angle_rad.tan();
    let mut tan_needed = f64::NEG_INFINITY;
    for v in obstacles {
        let d = v.x - hop.takeoff.x;
        if d <= tol.length_m || d >= los.dx - tol.length_m {
            continue;
        }
        let h = v.z + hop.clearance - hop.takeoff.z - tan_beta * d;
        let need = tan_beta + h * los.dx / (d * (los.dx - d));
        if need > tan_needed {
            tan_needed = need;
            if tan_needed > tan_upper {
                let lower = AngleBound { angle_rad: need.atan(), by: Constraint::Clearance };
                return Err(Infeasible::Empty(AngleInterval { lower, upper: interval.upper }));
            }
        }
    }
    if tan_needed.is_finite() {
        raise(&mut interval.lower, tan_needed.atan(), Constraint::Clearance);
        if interval.is_empty() {
            return Err(Infeasible::Empty(interval));
        }
    }
    let takeoff_angle_rad = interval.clamp(FRAC_PI_4 + 0.5 * los.beta_rad);
    let takeoff_speed = los.speed_for(los.range_m, takeoff_angle_rad, g);
    if !(takeoff_speed.is_finite() && takeoff_speed > 0.0) {
        return Err(Infeasible::Degenerate);
    }
    Ok(HopSolution { los, interval, takeoff_angle_rad, takeoff_speed })
}

/// Hops along one segment (Propositions 3-4, Algorithm 1): the least number of hops N of
/// equal line of sight and angle theta* that cover the line of sight within both speed
/// bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentHops {
    /// Line of sight (the segment itself between the two points).
    pub los: Los,
    /// The cone interval Theta (eqs. 23-25).
    pub interval: AngleInterval,
    /// theta*, forward frame, rad.
    pub takeoff_angle_rad: f64,
    /// The longest hop at theta* within both speed bounds, min(R_t, R_l) (eqs. 29-30), m.
    pub max_hop_range_m: f64,
    /// Which speed bound sets `max_hop_range_m`.
    pub limited_by: Constraint,
    /// N = max(N_t, N_l) (eq. 26).
    pub hops: u32,
}

/// Solves hops along one segment between two of its points with the segment's limits
/// (forward frame): Algorithm 1.
///
/// # Errors
/// The reason, as data: a cone with no forward direction, an empty interval, or more hops than
/// `tol.max_hops_per_edge`.
pub fn along_segment(
    takeoff: Point2,
    landing: Point2,
    limits: &HopLimits,
    gravity: f64,
    tol: &Tolerances,
) -> Result<SegmentHops, Infeasible> {
    let los = Los::new(takeoff, landing, tol)?;
    let interval = cone_interval(&los, limits, limits)?;
    let theta = interval.clamp(FRAC_PI_4 + 0.5 * los.beta_rad);
    // The open ends beta and pi/2 admit no hop, and neither does an empty interval.
    if interval.is_empty() || theta <= los.beta_rad || theta >= FRAC_PI_2 {
        return Err(Infeasible::Empty(interval));
    }
    let (sb, cb) = los.beta_rad.sin_cos();
    let q = los.q(theta);
    let (vt, vl) = (limits.max_takeoff_speed, limits.max_landing_speed);
    let range_t = vt * vt * q / (gravity * cb * cb);
    // cos^2(beta) - 2 q sin(beta) >= (1 - sin(beta))^2 > 0 for beta < pi/2, but rounding can
    // take it to zero for a nearly vertical line.
    let range_l = vl * vl * q / (gravity * (cb * cb - 2.0 * q * sb));
    let (max_hop_range_m, limited_by) = if range_t <= range_l {
        (range_t, Constraint::TakeoffSpeed)
    } else {
        (range_l, Constraint::LandingSpeed)
    };
    if !(max_hop_range_m.is_finite() && max_hop_range_m > 0.0) || !(range_l > 0.0) {
        return Err(Infeasible::Degenerate);
    }
    let needed = (los.range_m / max_hop_range_m * (1.0 - tol.hop_count_rel)).ceil().max(1.0);
    if needed.is_nan() || needed > f64::from(tol.max_hops_per_edge) {
        return Err(Infeasible::TooManyHops { hops: needed.min(u64::MAX as f64) as u64 });
    }
    Ok(SegmentHops {
        los,
        interval,
        takeoff_angle_rad: theta,
        max_hop_range_m,
        limited_by,
        // Bounded by max_hops_per_edge, a u32, just above.
        hops: needed as u32,
    })
}
