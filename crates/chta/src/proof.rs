//! A proof that no hop lands at the goal, from any take-off point the planner can have at any
//! resolution.
//!
//! The take-off points of the planner's hops are the chain's vertices, the start, and points
//! inside segments at least twice [`Tolerances::vertex_m`] from both ends (grid and window
//! nodes keep that far from every vertex); the last hop of an edge along the goal's own
//! segment takes off anywhere on it. The vertices and the start are checked exactly
//! ([`hop::solve_prepared`]). For the points inside a segment, four necessary conditions of a
//! hop from p to the goal G are bounded over a whole piece of the segment at once, in tan of
//! the take-off angle T (forward frame, line of sight tan(beta) = (G.z - p.z) / (G.x - p.x)):
//! - the take-off cone: T in its tan interval, and T > tan(beta);
//! - the landing cone: the arc through p and G with slope T lands with slope 2 tan(beta) - T;
//! - the speed bounds: v^2 = g dx (1 + T^2) / (2 (T - tan(beta))) <= vt^2 and
//!   v_l^2 = g dx ((T - 2 tan(beta))^2 + 1) / (2 (T - tan(beta))) <= vl^2, with
//!   dx = G.x - p.x, bounded with the piece's least dx and tan(beta) (quadratics in T);
//! - clearance over each vertex v between: the arc clears v by the chain's clearance when
//!   T >= tan(beta) + (v.z + eps - G.z + w tan(beta)) Q / w, with w = G.x - v.x and
//!   Q = (G.x - p.x) / (v.x - p.x).
//!
//! Both tan(beta) and Q are ratios of functions linear along the segment, so monotone on a
//! piece: their ranges are their values at the piece's ends. A piece where the least T the
//! conditions allow exceeds the greatest is excluded; the others are halved, down to
//! [`MAX_DEPTH`]. The proof gives
//! up (no proof, not a claim of a path) as soon as the midpoint of a piece satisfies all four
//! conditions, or after [`MAX_PIECES`] pieces.

use saltus_geom::{Chain, ChainPlace, Direction, HopEnd, HopLimits, Point2};

use crate::Tolerances;
use crate::graph::to_frame;
use crate::hop::{self, PreparedLimits};

/// Halvings of a segment before a piece that cannot be excluded ends the proof: 2^-40 of a
/// segment is far below the planner's 2e-6 m from a vertex on any segment a hop spans.
const MAX_DEPTH: u32 = 40;

/// Pieces bounded over all segments before the proof gives up.
const MAX_PIECES: usize = 20_000;

/// Relative margin by which the bounds must exclude a piece: rounding of the bounds stays far
/// inside it.
const MARGIN_REL: f64 = 1e-9;

/// Whether no hop from any point the planner can take off from lands at `goal`, by the
/// checks of the module documentation; `reach_m` bounds the horizontal length of any hop.
pub(crate) fn no_hop_lands_at(
    chain: &Chain,
    goal: ChainPlace,
    start: ChainPlace,
    reach_m: f64,
    tol: &Tolerances,
) -> bool {
    let mut pieces = 0;
    [Direction::Forward, Direction::Reverse]
        .into_iter()
        .all(|direction| none_in(chain, (goal, start), direction, reach_m, tol, &mut pieces))
}

/// Limits in the frame of `direction`, prepared.
fn framed(limits: &HopLimits, direction: Direction) -> PreparedLimits {
    PreparedLimits::new(match direction {
        Direction::Forward => *limits,
        Direction::Reverse => limits.mirrored_x(),
    })
}

/// [`no_hop_lands_at`] for hops in one direction.
fn none_in(
    chain: &Chain,
    (goal, start): (ChainPlace, ChainPlace),
    direction: Direction,
    reach_m: f64,
    tol: &Tolerances,
    pieces: &mut usize,
) -> bool {
    let limits_at = |place, end| chain.end_limits(place, direction, end);
    let Some((_, landing)) = limits_at(goal, HopEnd::Landing) else { return true };
    let landing = framed(landing, direction);
    let Some(landing_tan) = landing.landing_tan() else { return true };
    let g = to_frame(chain.point(goal), direction);
    let vertices: Vec<Point2> = chain.vertices().iter().map(|&v| to_frame(v, direction)).collect();
    let within = |p: Point2| p.x < g.x - tol.length_m && g.x - p.x <= reach_m;
    let between = |lo: f64| vertices.iter().copied().filter(move |v| v.x > lo && v.x < g.x);
    // The start and every vertex within reach: exactly, with the limits they take off with,
    // the nearest first (where a goal that takes hops most often takes one).
    let mut places: Vec<(ChainPlace, Point2)> = (0..vertices.len())
        .map(ChainPlace::Vertex)
        .chain(std::iter::once(start))
        .map(|place| (place, to_frame(chain.point(place), direction)))
        .filter(|&(_, p)| within(p))
        .collect();
    places.sort_by(|a, b| b.1.x.total_cmp(&a.1.x));
    for (place, p) in places {
        let Some((_, limits)) = limits_at(place, HopEnd::Takeoff) else { continue };
        let takeoff = framed(limits, direction);
        let (gravity, clearance) = (chain.gravity(), chain.clearance());
        let h = hop::FramedHop { ends: (p, g), limits: (&takeoff, &landing), gravity, clearance };
        if hop::solve_prepared(&h, between(p.x), tol).is_ok() {
            return false;
        }
    }
    // The points inside each segment.
    for (i, limits) in chain.segments().iter().enumerate() {
        let Some(limits) = limits.get(direction) else { continue };
        let Some(takeoff_tan) = framed(limits, direction).takeoff_tan() else { continue };
        let (mut a, mut b) = (vertices[i], vertices[i + 1]);
        if a.x > b.x {
            (a, b) = (b, a);
        }
        if a.x >= g.x - tol.length_m || g.x - b.x > reach_m {
            continue;
        }
        let own = goal_on(goal, i);
        let length = a.distance(b);
        // Fractions of a -> b the planner can take off from.
        let (t0, t1) = if own {
            (0.0, ((g.x - a.x) / (b.x - a.x)).min(1.0))
        } else {
            let keep = 2.0 * tol.vertex_m / length;
            (keep, 1.0 - keep)
        };
        let t0 = t0.max(((g.x - reach_m - a.x) / (b.x - a.x)).max(0.0));
        if !(t0 < t1) {
            continue;
        }
        let piece = Piece {
            a,
            b,
            g,
            own,
            takeoff_tan,
            landing_tan,
            clearance: chain.clearance(),
            gravity: chain.gravity(),
            max_takeoff_speed: limits.max_takeoff_speed,
            max_landing_speed: landing.limits.max_landing_speed,
            obstacles: if own { Vec::new() } else { between(a.x).collect() },
            length_m: tol.length_m,
        };
        if !piece.excluded_on(t0, t1, 0, pieces) {
            return false;
        }
    }
    true
}

/// The T with a T^2 + b T + c <= 0 (a > 0), `None` when there is none.
fn at_most_zero(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) {
        return None;
    }
    let root = disc.sqrt();
    Some(((-b - root) / (2.0 * a), (-b + root) / (2.0 * a)))
}

/// Whether `goal` lies on segment `i` (inside it or at either end).
fn goal_on(goal: ChainPlace, i: usize) -> bool {
    match goal {
        ChainPlace::OnSegment { segment, .. } => segment == i,
        ChainPlace::Vertex(v) => v == i || v == i + 1,
    }
}

/// The hops from a segment a -> b (a.x < b.x < G.x, forward frame) to the goal G.
struct Piece {
    a: Point2,
    b: Point2,
    g: Point2,
    /// The goal is on this segment: the line of sight is the segment itself.
    own: bool,
    takeoff_tan: (f64, f64),
    landing_tan: (f64, f64),
    clearance: f64,
    gravity: f64,
    /// The segment's take-off speed bound, m/s.
    max_takeoff_speed: f64,
    /// The goal's landing speed bound, m/s.
    max_landing_speed: f64,
    /// Vertices strictly between the segment and the goal.
    obstacles: Vec<Point2>,
    length_m: f64,
}

impl Piece {
    fn at(&self, t: f64) -> Point2 {
        Point2::new(self.a.x + t * (self.b.x - self.a.x), self.a.z + t * (self.b.z - self.a.z))
    }

    fn tan_beta(&self, p: Point2) -> f64 {
        if self.own {
            (self.b.z - self.a.z) / (self.b.x - self.a.x)
        } else {
            (self.g.z - p.z) / (self.g.x - p.x)
        }
    }

    /// Whether no point at fractions [t0, t1] has a hop to the goal, halving the piece while
    /// its bounds do not decide.
    fn excluded_on(&self, t0: f64, t1: f64, depth: u32, pieces: &mut usize) -> bool {
        *pieces += 1;
        if *pieces > MAX_PIECES {
            return false;
        }
        if self.excluded(t0, t1) {
            return true;
        }
        let mid = 0.5 * (t0 + t1);
        if depth >= MAX_DEPTH || !self.excluded(mid, mid) || !(t0 < mid && mid < t1) {
            return false;
        }
        self.excluded_on(t0, mid, depth + 1, pieces) && self.excluded_on(mid, t1, depth + 1, pieces)
    }

    /// Whether the bounds over fractions [t0, t1] leave no take-off angle.
    fn excluded(&self, t0: f64, t1: f64) -> bool {
        let (p0, p1) = (self.at(t0), self.at(t1));
        let (b0, b1) = (self.tan_beta(p0), self.tan_beta(p1));
        let (beta_lo, beta_hi) = (b0.min(b1), b0.max(b1));
        let (lo_t, hi_t) = self.takeoff_tan;
        let (lo_l, hi_l) = self.landing_tan;
        let mut low = lo_t.max(beta_lo).max(2.0 * beta_lo - hi_l);
        let mut high = hi_t.min(2.0 * beta_hi - lo_l);
        // The speeds, with a = g dx_min over the piece, and T - tan(beta) > 0 on any hop.
        let a = self.gravity * (self.g.x - p0.x.max(p1.x));
        if a > 0.0 {
            // Take-off: v^2 = g dx (1 + T^2) / (2 (T - tan beta)) <= vt^2 at the point, so
            // a (1 + T^2) <= 2 vt^2 (T - tan beta_min).
            let vt_sq = self.max_takeoff_speed * self.max_takeoff_speed;
            let Some((r0, r1)) = at_most_zero(a, -2.0 * vt_sq, a + 2.0 * vt_sq * beta_lo) else {
                return true;
            };
            low = low.max(r0);
            high = high.min(r1);
            // Landing: v_l^2 = g dx ((T - 2 tan beta)^2 + 1) / (2 (T - tan beta)) <= vl^2, so
            // a (m(T) + 1) <= 2 vl^2 (T - tan beta_min), m(T) the least (T - 2 tan beta)^2
            // over the piece: 0 for T in [2 tan beta_min, 2 tan beta_max], else the square of
            // the distance to that range. The hull of the three ranges' solutions.
            let vl_sq = self.max_landing_speed * self.max_landing_speed;
            let (c0, c1) = (2.0 * beta_lo, 2.0 * beta_hi);
            let flat = Some((c0.max(beta_lo + a / (2.0 * vl_sq)), c1));
            let outside = |c: f64| {
                at_most_zero(a, -2.0 * (a * c + vl_sq), a * c * c + a + 2.0 * vl_sq * beta_lo)
            };
            let above = outside(c1).map(|(x, y)| (x.max(c1), y));
            let below = outside(c0).map(|(x, y)| (x, y.min(c0)));
            let hull = [flat, above, below]
                .into_iter()
                .flatten()
                .map(|(x, y)| (x.max(low), y.min(high)))
                .filter(|(x, y)| x <= y)
                .reduce(|(x0, y0), (x1, y1)| (x0.min(x1), y0.max(y1)));
            let Some((x, y)) = hull else { return true };
            (low, high) = (x, y);
        }
        for v in &self.obstacles {
            let w = self.g.x - v.x;
            // The solver passes over a vertex within the length tolerance of an end.
            if v.x - p0.x.max(p1.x) <= self.length_m || w <= self.length_m {
                continue;
            }
            let q = |p: Point2| (self.g.x - p.x) / (v.x - p.x);
            let (q0, q1) = (q(p0), q(p1));
            let rise = (v.z + self.clearance - self.g.z) / w;
            // Bilinear in (tan beta, Q): least at a corner of the box.
            let least = [(beta_lo, q0), (beta_lo, q1), (beta_hi, q0), (beta_hi, q1)]
                .into_iter()
                .map(|(tb, q)| tb + (rise + tb) * q)
                .fold(f64::INFINITY, f64::min);
            low = low.max(least);
        }
        // NaN compares false: an undecided piece is not excluded.
        let scale = 1.0 + low.abs().min(1e300) + high.abs().min(1e300);
        low > high + MARGIN_REL * scale
    }
}
