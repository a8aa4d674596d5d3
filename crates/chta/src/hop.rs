//! One hop between two points, in the forward frame (landing at larger x than take-off):
//! the exact feasible take-off-angle interval of Propositions 1-2 and the optimal angle.
//!
//! A reverse hop is solved here after mirroring x -> -x (points and limits); see
//! [`crate::graph`]. Everything is algebraic in t = tan(theta) on (-pi/2, pi/2), which is
//! monotone there: no trigonometry in the hot path, and +-infinity stands for +-90 deg.

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2};

use saltus_geom::{HopEnd, HopLimits, Point2};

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
    /// Every constraint, in order.
    pub const ALL: [Self; 7] = [
        Self::TakeoffCone,
        Self::LandingCone,
        Self::TakeoffSpeed,
        Self::LandingSpeed,
        Self::Clearance,
        Self::LineOfSight,
        Self::Vertical,
    ];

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

/// One end of a feasible take-off-angle interval and the constraint that sets it. The angle
/// is kept as its tangent: +-infinity stands for +-90 deg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleBound {
    /// tan(theta), forward frame.
    pub tan: f64,
    /// The constraint that sets it (the first one met, on a tie).
    pub by: Constraint,
}

impl AngleBound {
    /// The angle, rad, forward frame, in [-pi/2, pi/2].
    #[must_use]
    pub fn angle_rad(&self) -> f64 {
        self.tan.atan()
    }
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
        !(self.lower.tan <= self.upper.tan)
    }

    /// `tan` clamped into the interval (to the upper end when the interval is empty).
    #[must_use]
    pub fn clamp_tan(&self, tan: f64) -> f64 {
        tan.max(self.lower.tan).min(self.upper.tan)
    }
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
    ConeOutsideHalfPlane(HopEnd),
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
#[cfg(test)]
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
    /// Horizontal distance D, m, > 0.
    pub dx: f64,
    /// Height gain H, m.
    pub dz: f64,
    /// Distance R, m.
    pub range_m: f64,
}

impl Los {
    /// The line of sight from `t` to `l`.
    ///
    /// # Errors
    /// [`Infeasible::Coincident`] or [`Infeasible::NotForward`].
    #[inline]
    pub fn new(t: Point2, l: Point2, tol: &Tolerances) -> Result<Self, Infeasible> {
        let (dx, dz) = (l.x - t.x, l.z - t.z);
        // Not hypot: metre-scale values cannot overflow, and hypot is several times slower.
        let range_m = (dx * dx + dz * dz).sqrt();
        if range_m <= tol.length_m {
            return Err(Infeasible::Coincident);
        }
        if dx <= tol.length_m {
            return Err(Infeasible::NotForward);
        }
        Ok(Self { dx, dz, range_m })
    }

    /// The angle beta, rad, in (-pi/2, pi/2).
    #[must_use]
    pub fn beta_rad(&self) -> f64 {
        self.dz.atan2(self.dx)
    }

    /// tan(beta).
    #[must_use]
    pub fn tan_beta(&self) -> f64 {
        self.dz / self.dx
    }

    /// (sin(beta), cos(beta)).
    #[must_use]
    pub fn sin_cos_beta(&self) -> (f64, f64) {
        (self.dz / self.range_m, self.dx / self.range_m)
    }

    /// g r cos^2(beta), the numerator of K in eq. (16) over the speed bound squared.
    #[must_use]
    fn reach_term(&self, gravity: f64, cb: f64) -> f64 {
        self.range_m * gravity * cb * cb
    }

    /// tan(pi/4 + beta/2) = (1 + sin(beta)) / cos(beta): the angle of least take-off speed and
    /// greatest reach (eqs. 20 and 22).
    #[must_use]
    pub fn tan_best(&self) -> f64 {
        (self.range_m + self.dz) / self.dx
    }

    /// The take-off speed that lands a hop over `range_m` along this line of sight at an
    /// angle of tangent `tan`: eq. (9) in tangent form,
    /// v^2 = g r cos^2(beta) (1 + t^2) / (2 (t cos(beta) - sin(beta))).
    #[must_use]
    pub fn speed_for(&self, range_m: f64, tan: f64, gravity: f64) -> f64 {
        let (sb, cb) = self.sin_cos_beta();
        (gravity * range_m * cb * cb * (1.0 + tan * tan) / (2.0 * (tan * cb - sb))).sqrt()
    }
}

/// The tangents of the take-off angles whose speed along a line of sight stays within `max_speed_sq`
/// (m^2/s^2): eqs. (15) and (17). With t = tan(theta) and K = R g cos^2(beta) / vmax^2,
/// v^2 <= vmax^2 is K t^2 - 2 cos(beta) t + (K + 2 sin(beta)) <= 0, whose discriminant is
/// 1 - S^2 with S = K + sin(beta): reachable when S <= 1 (eq. 16). `None` when out of reach.
///
/// `(sb, cb)` is the line of sight's [`Los::sin_cos_beta`] and `reach` its
/// [`Los::reach_term`], each computed once for both bounds of a hop.
#[inline]
fn speed_interval((sb, cb): (f64, f64), reach: f64, max_speed_sq: f64) -> Option<(f64, f64)> {
    if !(max_speed_sq > 0.0) {
        return None;
    }
    let k = reach / max_speed_sq;
    let s = k + sb;
    if s > 1.0 {
        return None;
    }
    let root = ((1.0 - s) * (1.0 + s)).sqrt();
    // The smaller root without cancellation: the roots multiply to (K + 2 sin(beta)) / K.
    Some(((k + 2.0 * sb) / (cb + root), (cb + root) / k))
}

/// The tangent of an angle in [-pi/2, pi/2], +-infinity at the ends.
fn tan_of(angle: f64) -> f64 {
    if angle <= -FRAC_PI_2 {
        f64::NEG_INFINITY
    } else if angle >= FRAC_PI_2 {
        f64::INFINITY
    } else {
        angle.tan()
    }
}

/// Limits prepared once for many hops: both cones clipped to the forward half-plane
/// [-90, 90] deg before any tangent is taken (ERRATA 1: tan(-110 deg) equals tan(70 deg)),
/// kept as tangents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLimits {
    /// The limits, forward frame.
    pub limits: HopLimits,
    takeoff_tan: Option<(f64, f64)>,
    landing_tan: Option<(f64, f64)>,
}

impl PreparedLimits {
    /// Prepares `limits` (forward frame).
    #[must_use]
    pub fn new(limits: HopLimits) -> Self {
        let clip = |c: &saltus_geom::Cone| {
            c.clip_to(-FRAC_PI_2, FRAC_PI_2).map(|(a, b)| (tan_of(a), tan_of(b)))
        };
        Self { takeoff_tan: clip(&limits.takeoff), landing_tan: clip(&limits.landing), limits }
    }

    /// The take-off cone's part in the forward half-plane as tan of its ends, `None` when it
    /// has none.
    #[must_use]
    pub(crate) fn takeoff_tan(&self) -> Option<(f64, f64)> {
        self.takeoff_tan
    }

    /// The landing cone's part in the forward half-plane as tan of its ends, `None` when it
    /// has none.
    #[must_use]
    pub(crate) fn landing_tan(&self) -> Option<(f64, f64)> {
        self.landing_tan
    }

    /// How far in x, m, any single hop taking off with these limits can reach when no landing
    /// allows more than `max_landing_speed`: an upper bound, padded by a relative 1e-9 for
    /// rounding.
    ///
    /// A hop leaving at speed v <= vt and angle theta in the take-off cone (its part in the
    /// forward half-plane, [a, b]) keeps its horizontal speed vx = v cos(theta) and lands with
    /// a vertical speed of at most sqrt(vl^2 - vx^2) downward, so it flies at most
    /// (v sin(theta) + sqrt(vl^2 - vx^2)) / g and covers
    /// dx <= (v^2 sin(2 theta) / 2 + vx sqrt(vl^2 - vx^2)) / g. Each term is bounded on its
    /// own: the first by vt^2 max(0, max sin(2 theta)) / 2, the second, which grows with vx up
    /// to vl / sqrt(2), at vx = min(vt max cos(theta), vl / sqrt(2)). With the cone open from
    /// 0 to 45 deg this is (vt^2 + vl^2) / 2g, below max(vt, vl)^2 / g; a steep cone (on a
    /// slope) reaches much less.
    #[must_use]
    pub(crate) fn takeoff_reach_m(&self, max_landing_speed: f64, gravity: f64) -> f64 {
        let Some((a, b)) = self.takeoff_tan else { return 0.0 };
        // From the tangents, which rise with the angle on [-90, 90] deg:
        // sin(2 theta) = 2 t / (1 + t^2) and cos(theta) = 1 / sqrt(1 + t^2), both 0 at +-90 deg.
        let within = |t: f64| a <= t && t <= b;
        let of = |t: f64, f: fn(f64) -> f64| if t.is_finite() { f(t) } else { 0.0 };
        let sin_2 = |t: f64| of(t, |t| 2.0 * t / (1.0 + t * t));
        let cos = |t: f64| of(t, |t| 1.0 / (1.0 + t * t).sqrt());
        let sin_2 = if within(1.0) { 1.0 } else { sin_2(a).max(sin_2(b)) };
        let cos = if within(0.0) { 1.0 } else { cos(a).max(cos(b)) };
        let (vt, vl) = (self.limits.max_takeoff_speed, max_landing_speed);
        let vx = (vt * cos).min(vl * FRAC_1_SQRT_2);
        let climb = 0.5 * vt * vt * sin_2.max(0.0);
        let descent = vx * (vl * vl - vx * vx).max(0.0).sqrt();
        (climb + descent) / gravity * (1.0 + 1e-9)
    }
}

/// Raises `bound` to `tan` when higher (ties keep the earlier constraint).
fn raise(bound: &mut AngleBound, tan: f64, by: Constraint) {
    if tan > bound.tan {
        *bound = AngleBound { tan, by };
    }
}

/// Lowers `bound` to `tan` when lower.
fn lower(bound: &mut AngleBound, tan: f64, by: Constraint) {
    if tan < bound.tan {
        *bound = AngleBound { tan, by };
    }
}

/// The angle interval from the cones alone, inside the open half-plane (beta, pi/2): the
/// paper's eqs. (24)-(25), shared by single hops and hops along a segment. The landing angle
/// obeys tan(theta_l) = 2 tan(beta) - tan(theta), decreasing in theta (ERRATA 1), so a
/// landing cone [c, d] asks tan(theta) in [2 tan(beta) - tan(d), 2 tan(beta) - tan(c)].
///
/// # Errors
/// [`Infeasible::ConeOutsideHalfPlane`] when a cone holds no forward direction.
#[inline]
pub(crate) fn cone_interval(
    los: &Los,
    takeoff: &PreparedLimits,
    landing: &PreparedLimits,
) -> Result<AngleInterval, Infeasible> {
    let tan_beta = los.tan_beta();
    let mut lo = AngleBound { tan: tan_beta, by: Constraint::LineOfSight };
    let mut hi = AngleBound { tan: f64::INFINITY, by: Constraint::Vertical };
    let (a, b) = takeoff.takeoff_tan.ok_or(Infeasible::ConeOutsideHalfPlane(HopEnd::Takeoff))?;
    raise(&mut lo, a, Constraint::TakeoffCone);
    lower(&mut hi, b, Constraint::TakeoffCone);
    let (c, d) = landing.landing_tan.ok_or(Infeasible::ConeOutsideHalfPlane(HopEnd::Landing))?;
    raise(&mut lo, 2.0 * tan_beta - d, Constraint::LandingCone);
    lower(&mut hi, 2.0 * tan_beta - c, Constraint::LandingCone);
    Ok(AngleInterval { lower: lo, upper: hi })
}

/// Narrows `interval` to the take-off angles of a hop of line-of-sight length `range_m` in the
/// direction of `los` that keep within the take-off speed bound of `limits.0` and the landing
/// speed bound of `limits.1` (eqs. 15-18).
///
/// # Errors
/// [`Infeasible::TakeoffSpeedReach`] or [`Infeasible::LandingSpeedReach`] when the hop is out
/// of reach, [`Infeasible::Empty`] when the interval empties.
pub(crate) fn apply_speed_bounds(
    interval: &mut AngleInterval,
    los: &Los,
    range_m: f64,
    limits: (&HopLimits, &HopLimits),
    gravity: f64,
) -> Result<(), Infeasible> {
    let g = gravity;
    let hop =
        Los { dx: los.dx * range_m / los.range_m, dz: los.dz * range_m / los.range_m, range_m };
    let (sb, cb) = hop.sin_cos_beta();
    let reach = hop.reach_term(g, cb);
    let vt = limits.0.max_takeoff_speed;
    let (ts_lo, ts_hi) =
        speed_interval((sb, cb), reach, vt * vt).ok_or(Infeasible::TakeoffSpeedReach {
            range_m,
            max_range_m: vt * vt / (g * (1.0 + sb)),
        })?;
    let vl = limits.1.max_landing_speed;
    // v_l^2 = v_t^2 - 2 g R sin(beta): the landing bound is a take-off bound of
    // vl^2 + 2 g R sin(beta), none at all where that is not positive (a drop too deep).
    let landing_sq = vl * vl + 2.0 * range_m * g * sb;
    let (ls_lo, ls_hi) =
        speed_interval((sb, cb), reach, landing_sq).ok_or(Infeasible::LandingSpeedReach {
            range_m,
            max_range_m: vl * vl / (g * (1.0 - sb)),
        })?;
    raise(&mut interval.lower, ts_lo, Constraint::TakeoffSpeed);
    lower(&mut interval.upper, ts_hi, Constraint::TakeoffSpeed);
    raise(&mut interval.lower, ls_lo, Constraint::LandingSpeed);
    lower(&mut interval.upper, ls_hi, Constraint::LandingSpeed);
    if interval.is_empty() {
        return Err(Infeasible::Empty(*interval));
    }
    Ok(())
}

/// The least tan(theta) that clears each obstacle strictly between the ends by the clearance
/// plus the planner's margin (eq. 14): the arc through both ends with tan(theta) = t stands
/// above the line of sight by (t - tan(beta)) d (D - d) / D at horizontal distance d; it must
/// exceed the vertex's height h above the line of sight plus eps.
fn clearance_bounds(
    los: &Los,
    takeoff: Point2,
    clearance: f64,
    obstacles: impl IntoIterator<Item = Point2>,
    tol: &Tolerances,
) -> impl Iterator<Item = f64> {
    let tan_beta = los.tan_beta();
    let required = clearance + tol.clearance_margin_m;
    let (dx, length) = (los.dx, tol.length_m);
    obstacles.into_iter().filter_map(move |v| {
        let d = v.x - takeoff.x;
        if d <= length || d >= dx - length {
            return None;
        }
        let h = v.z + required - takeoff.z - tan_beta * d;
        Some(tan_beta + h * dx / (d * (dx - d)))
    })
}

/// A feasible single hop: its interval, the chosen (least-speed) angle and speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopSolution {
    /// Line of sight.
    pub los: Los,
    /// The feasible take-off angles Theta.
    pub interval: AngleInterval,
    /// tan(theta*), theta* of eq. (22): pi/4 + beta/2 clamped into Theta, forward frame.
    pub tan_takeoff: f64,
    /// The take-off speed at theta*, m/s.
    pub takeoff_speed: f64,
}

impl HopSolution {
    /// theta*, rad, forward frame.
    #[must_use]
    pub fn takeoff_angle_rad(&self) -> f64 {
        self.tan_takeoff.atan()
    }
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
#[cfg(test)]
pub fn solve(
    hop: &ForwardHop,
    obstacles: impl IntoIterator<Item = Point2>,
    tol: &Tolerances,
) -> Result<HopSolution, Infeasible> {
    let t = PreparedLimits::new(hop.takeoff_limits);
    let l = PreparedLimits::new(hop.landing_limits);
    let framed = FramedHop {
        ends: (hop.takeoff, hop.landing),
        limits: (&t, &l),
        gravity: hop.gravity,
        clearance: hop.clearance,
    };
    solve_prepared(&framed, obstacles, tol)
}

/// A hop in the forward frame with its limits prepared once for many hops: what
/// [`solve_prepared`] and [`slack_rad`] judge.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FramedHop<'l> {
    /// (take-off, landing).
    pub(crate) ends: (Point2, Point2),
    /// (at take-off, at landing).
    pub(crate) limits: (&'l PreparedLimits, &'l PreparedLimits),
    /// m/s^2.
    pub(crate) gravity: f64,
    /// Clearance eps over the vertices between, m.
    pub(crate) clearance: f64,
}

/// [`solve`] of a [`FramedHop`].
///
/// # Errors
/// The reason no hop exists, as data.
pub(crate) fn solve_prepared(
    hop: &FramedHop<'_>,
    obstacles: impl IntoIterator<Item = Point2>,
    tol: &Tolerances,
) -> Result<HopSolution, Infeasible> {
    Coned::new(hop.ends, hop.limits, tol)?.solve(hop.gravity, hop.clearance, obstacles, tol)
}

/// A hop with its cone interval known and the speed bounds and clearance still to apply:
/// [`solve_prepared`] in two steps, so that a search can drop the hop between them when even
/// its least possible take-off speed ([`Coned::least_speed`]) is of no use.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coned<'l> {
    takeoff: Point2,
    limits: (&'l PreparedLimits, &'l PreparedLimits),
    los: Los,
    interval: AngleInterval,
}

impl<'l> Coned<'l> {
    /// The line of sight and the cone interval (the cones need no square root beyond the line
    /// of sight's, and an empty cone interval ends the hop).
    ///
    /// # Errors
    /// As [`solve_prepared`], for the line of sight and the cones.
    #[inline]
    pub(crate) fn new(
        (takeoff, landing): (Point2, Point2),
        limits: (&'l PreparedLimits, &'l PreparedLimits),
        tol: &Tolerances,
    ) -> Result<Self, Infeasible> {
        let los = Los::new(takeoff, landing, tol)?;
        let interval = cone_interval(&los, limits.0, limits.1)?;
        if interval.is_empty() {
            return Err(Infeasible::Empty(interval));
        }
        Ok(Self { takeoff, limits, los, interval })
    }

    /// A lower bound of the take-off speed of the hop, m/s: the speed at the angle of least
    /// speed clamped into the cone interval. The speed bounds and clearance only narrow the
    /// interval, and the speed grows away from that angle on either side, so the solved
    /// speed is not below it (it is the same float when nothing else binds).
    // Inlined into the search's hot path, as `HopGraph::single_over` is (see there).
    #[inline(always)]
    pub(crate) fn least_speed(&self, gravity: f64) -> f64 {
        let tan = self.interval.clamp_tan(self.los.tan_best());
        self.los.speed_for(self.los.range_m, tan, gravity)
    }

    /// Whether the hop breaks a speed bound even at `least`, its [`Coned::least_speed`], by
    /// more than a relative 1e-9 (far above rounding): then no angle of its cones keeps within
    /// both bounds, and [`Coned::solve`] would find it out of reach or empty. The landing
    /// speed grows with the take-off speed (v_l^2 = v_t^2 - 2 g H), so both are least there.
    pub(crate) fn beyond_speed_bounds(&self, least: f64, gravity: f64) -> bool {
        let vt = self.limits.0.limits.max_takeoff_speed;
        let vl = self.limits.1.limits.max_landing_speed;
        let margin = 1.0 + 1e-9;
        let least_sq = least * least;
        least_sq > vt * vt * margin || least_sq > (vl * vl + 2.0 * gravity * self.los.dz) * margin
    }

    /// The rest of [`solve_prepared`]: the speed bounds, clearance and the optimal angle.
    ///
    /// # Errors
    /// As [`solve_prepared`].
    pub(crate) fn solve(
        self,
        gravity: f64,
        clearance: f64,
        obstacles: impl IntoIterator<Item = Point2>,
        tol: &Tolerances,
    ) -> Result<HopSolution, Infeasible> {
        let Self { takeoff, limits, los, mut interval } = self;
        let g = gravity;
        apply_speed_bounds(
            &mut interval,
            &los,
            los.range_m,
            (&limits.0.limits, &limits.1.limits),
            g,
        )?;
        for tan in clearance_bounds(&los, takeoff, clearance, obstacles, tol) {
            raise(&mut interval.lower, tan, Constraint::Clearance);
            if interval.is_empty() {
                return Err(Infeasible::Empty(interval));
            }
        }
        let tan_takeoff = interval.clamp_tan(los.tan_best());
        let takeoff_speed = los.speed_for(los.range_m, tan_takeoff, g);
        if !(takeoff_speed.is_finite() && takeoff_speed > 0.0) {
            return Err(Infeasible::Degenerate);
        }
        Ok(HopSolution { los, interval, tan_takeoff, takeoff_speed })
    }
}

/// How far one hop is from feasible, for the resolution search: the width of its feasible
/// take-off-angle interval (the same constraints as [`solve_prepared`]), rad, and when that
/// is empty how far the constraints miss each other (negative). A speed bound out of reach
/// counts as a point interval at the best angle pushed past itself by S - 1 rad (S of eq. 16),
/// so the slack stays continuous as a take-off point moves toward a narrow window.
/// Minus infinity when no hop in this frame exists at all (coincident or backward ends, a
/// cone with no forward direction).
#[must_use]
pub(crate) fn slack_rad(
    hop: &FramedHop<'_>,
    obstacles: impl IntoIterator<Item = Point2>,
    tol: &Tolerances,
) -> f64 {
    let FramedHop { ends, limits, gravity, clearance } = *hop;
    let (takeoff, _) = ends;
    let Ok(los) = Los::new(ends.0, ends.1, tol) else { return f64::NEG_INFINITY };
    let Ok(interval) = cone_interval(&los, limits.0, limits.1) else { return f64::NEG_INFINITY };
    // Bounds kept as tangents (monotone in the angle), one arctangent per end at the close; an
    // out-of-reach speed bound adds an angle bound of its own.
    let (mut lo_tan, mut hi_tan) = (interval.lower.tan, interval.upper.tan);
    let (mut lo_rad, mut hi_rad) = (f64::NEG_INFINITY, f64::INFINITY);
    // The best angle only where a speed bound is out of reach: one arctangent fewer elsewhere.
    let best = || los.tan_best().atan();
    let (sb, cb) = los.sin_cos_beta();
    let reach = los.reach_term(gravity, cb);
    let vt = limits.0.limits.max_takeoff_speed;
    let vl = limits.1.limits.max_landing_speed;
    for max_speed_sq in [vt * vt, vl * vl + 2.0 * los.range_m * gravity * sb] {
        if let Some((a, b)) = speed_interval((sb, cb), reach, max_speed_sq) {
            lo_tan = lo_tan.max(a);
            hi_tan = hi_tan.min(b);
        } else {
            let s = if max_speed_sq > 0.0 { reach / max_speed_sq + sb } else { 2.0 };
            let best = best();
            lo_rad = lo_rad.max(best + (s - 1.0));
            hi_rad = hi_rad.min(best - (s - 1.0));
        }
    }
    for tan in clearance_bounds(&los, takeoff, clearance, obstacles, tol) {
        lo_tan = lo_tan.max(tan);
    }
    hi_tan.atan().min(hi_rad) - lo_tan.atan().max(lo_rad)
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
    /// tan(theta*), forward frame.
    pub tan_takeoff: f64,
    /// The longest hop at theta* within both speed bounds, min(R_t, R_l) (eqs. 29-30), m.
    pub max_hop_range_m: f64,
    /// Which speed bound sets `max_hop_range_m`.
    pub limited_by: Constraint,
    /// N = max(N_t, N_l) (eq. 26).
    pub hops: u32,
}

impl SegmentHops {
    /// theta*, rad, forward frame.
    #[must_use]
    pub fn takeoff_angle_rad(&self) -> f64 {
        self.tan_takeoff.atan()
    }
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
    limits: &PreparedLimits,
    gravity: f64,
    tol: &Tolerances,
) -> Result<SegmentHops, Infeasible> {
    let los = Los::new(takeoff, landing, tol)?;
    let interval = cone_interval(&los, limits, limits)?;
    let t = interval.clamp_tan(los.tan_best());
    // The open ends beta and pi/2 admit no hop, and neither does an empty interval.
    if interval.is_empty() || t <= los.tan_beta() || !t.is_finite() {
        return Err(Infeasible::Empty(interval));
    }
    let (sb, cb) = los.sin_cos_beta();
    // q = 2 cos(theta) sin(theta - beta) = 2 (t cos(beta) - sin(beta)) / (1 + t^2).
    let q = 2.0 * (t * cb - sb) / (1.0 + t * t);
    let (vt, vl) = (limits.limits.max_takeoff_speed, limits.limits.max_landing_speed);
    let range_t = vt * vt * q / (gravity * cb * cb);
    // cos^2(beta) - 2 q sin(beta) >= (1 - sin(beta))^2 > 0 for beta < pi/2, but rounding can
    // take it to zero for a nearly vertical line.
    let range_l = vl * vl * q / (gravity * (cb * cb - 2.0 * q * sb));
    let (max_hop_range_m, limited_by) = if range_t <= range_l {
        (range_t, Constraint::TakeoffSpeed)
    } else {
        (range_l, Constraint::LandingSpeed)
    };
    if !(max_hop_range_m.is_finite() && max_hop_range_m > 0.0 && range_l > 0.0) {
        return Err(Infeasible::Degenerate);
    }
    let needed = (los.range_m / max_hop_range_m * (1.0 - tol.hop_count_rel)).ceil().max(1.0);
    if needed.is_nan() || needed > f64::from(tol.max_hops_per_edge) {
        return Err(Infeasible::TooManyHops { hops: needed.min(u64::MAX as f64) as u64 });
    }
    Ok(SegmentHops {
        los,
        interval,
        tan_takeoff: t,
        max_hop_range_m,
        limited_by,
        // Bounded by max_hops_per_edge, a u32, just above.
        hops: needed as u32,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use std::f64::consts::FRAC_PI_2;

    use rand::{Rng as _, SeedableRng as _};
    use saltus_geom::{Cone, HopLimits, Point2};

    use super::{Coned, Constraint, FramedHop, PreparedLimits, solve_prepared};
    use crate::Tolerances;

    #[test]
    fn all_holds_every_constraint_in_order() {
        for (i, c) in Constraint::ALL.into_iter().enumerate() {
            assert_eq!(c as usize, i);
        }
        assert_eq!(Constraint::ALL.len(), Constraint::Vertical as usize + 1);
    }

    /// The two tests the search makes between the cones and the rest hold for every hop they
    /// judge: the least speed never exceeds the solved speed, and a hop beyond its speed
    /// bounds at that speed has no solution. Both tests fire often enough to be tested.
    #[test]
    fn the_least_speed_and_the_speed_bounds_test_never_drop_a_solvable_hop() {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(12);
        let tol = Tolerances::default();
        let (mut bounded, mut beyond) = (0, 0);
        for _ in 0..400_000 {
            let cone = |rng: &mut rand_chacha::ChaCha12Rng| {
                let a = rng.random_range(-2.5..2.0);
                Cone::new(a, a + rng.random_range(0.01..2.0)).unwrap()
            };
            let (takeoff_cone, landing_cone) = (cone(&mut rng), cone(&mut rng));
            let limits = |takeoff: Cone, landing: Cone, vt: f64, vl: f64| {
                PreparedLimits::new(HopLimits {
                    takeoff,
                    max_takeoff_speed: vt,
                    landing,
                    max_landing_speed: vl,
                })
            };
            let t = limits(takeoff_cone, landing_cone, rng.random_range(1.0..8.0), 8.0);
            let l = limits(cone(&mut rng), cone(&mut rng), 8.0, rng.random_range(1.0..8.0));
            let ends = (
                Point2::new(0.0, 0.0),
                Point2::new(rng.random_range(0.05..12.0), rng.random_range(-6.0..6.0)),
            );
            let g = 3.71;
            let obstacles = [Point2::new(0.5 * ends.1.x, rng.random_range(-6.0..3.0))];
            let Ok(coned) = Coned::new(ends, (&t, &l), &tol) else { continue };
            let least = coned.least_speed(g);
            let framed = FramedHop { ends, limits: (&t, &l), gravity: g, clearance: 0.05 };
            let solved = solve_prepared(&framed, obstacles, &tol);
            if coned.beyond_speed_bounds(least, g) {
                beyond += 1;
                assert!(solved.is_err(), "{ends:?}: beyond its bounds at {least} m/s: {solved:?}");
            } else if let Ok(s) = solved {
                bounded += 1;
                assert!(least <= s.takeoff_speed, "{ends:?}: {least} > {}", s.takeoff_speed);
            }
        }
        assert!(bounded > 5_000 && beyond > 5_000, "{bounded} solved, {beyond} beyond");
    }

    /// No solved single hop reaches farther in x than its take-off limits'
    /// `takeoff_reach_m` at the landing's speed bound, and hops flown at the take-off speed
    /// bound come close to it: the bound the search stops its scan at loses no hop, and is
    /// not loose. The hops are points of arcs flown within both cones and speed bounds, at
    /// every cone the existing test draws, on flat ground and over drops.
    #[test]
    fn no_single_hop_reaches_past_its_takeoff_reach() {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(13);
        let tol = Tolerances::default();
        let g = 3.71;
        let open = Cone::new(-FRAC_PI_2 + 1e-3, FRAC_PI_2 - 1e-3).unwrap();
        let (mut solved, mut near) = (0, 0);
        for _ in 0..200_000 {
            let a = rng.random_range(-2.5..2.0);
            let takeoff_cone = Cone::new(a, a + rng.random_range(0.01..2.0)).unwrap();
            let Some((lo, hi)) = takeoff_cone.clip_to(-FRAC_PI_2, FRAC_PI_2) else { continue };
            let (vt, vl) = (rng.random_range(1.0..8.0), rng.random_range(1.0..8.0));
            let limits = |takeoff: Cone, vt: f64, vl: f64| {
                PreparedLimits::new(HopLimits {
                    takeoff,
                    max_takeoff_speed: vt,
                    landing: open,
                    max_landing_speed: vl,
                })
            };
            let t = limits(takeoff_cone, vt, 8.0);
            let l = limits(open, 8.0, vl);
            // An arc leaving within the cone at most at vt, stopped before it lands faster
            // than vl; mostly at the bound and late, where the reach is.
            let theta = match rng.random_range(0..3) {
                0 => lo,
                1 => hi,
                _ => rng.random_range(lo..=hi),
            };
            let v = vt * rng.random_range(0.95..=1.0);
            let (vx, vz) = (v * theta.cos(), v * theta.sin());
            if vx >= vl {
                continue;
            }
            let flight_s = (vz + (vl * vl - vx * vx).sqrt()) / g;
            let time_s = flight_s * rng.random_range(0.5..1.0_f64).powf(0.2);
            let ends = (
                Point2::new(0.0, 0.0),
                Point2::new(vx * time_s, vz * time_s - 0.5 * g * time_s * time_s),
            );
            let reach = t.takeoff_reach_m(vl, g);
            let framed = FramedHop { ends, limits: (&t, &l), gravity: g, clearance: 0.05 };
            if let Ok(s) = solve_prepared(&framed, [], &tol) {
                solved += 1;
                let dx = ends.1.x;
                assert!(dx <= reach, "{ends:?} at {s:?} reaches {dx} m, past {reach} m");
                near += usize::from(dx > 0.97 * reach);
            }
        }
        assert!(solved > 50_000 && near > 500, "{solved} solved, {near} within 3 % of the reach");
    }
}
