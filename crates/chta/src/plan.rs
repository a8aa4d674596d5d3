//! Path generation (Algorithm 4) and the resolution search: from a chain, a start and a goal
//! to a [`Plan`] of hops with their angles, speeds, binding constraints and margins.

use std::f64::consts::{PI, TAU};

use std::f64::consts::FRAC_PI_2;
use std::ops::ControlFlow;

use saltus_geom::{Chain, ChainPlace, Direction, HopClaim, HopEnd, HopLimits, OffChain, Point2};

use crate::graph::{ChainLimits, EdgeKind, HopGraph, Reprints, Search, to_frame};
use crate::hop::{AngleInterval, Constraint, PreparedLimits, apply_speed_bounds};
use crate::{Options, Resolution, Split, Tolerances, hop, window};

/// The margin of a hop to each of its limits: how far inside each one it stays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Angular distance of the take-off angle inside the take-off cone, rad.
    pub takeoff_cone_rad: f64,
    /// Angular distance of the landing angle inside the landing cone, rad.
    pub landing_cone_rad: f64,
    /// Take-off speed bound minus the take-off speed, m/s.
    pub takeoff_speed: f64,
    /// Landing speed bound minus the landing speed, m/s.
    pub landing_speed: f64,
    /// Least height of the arc above (vertex + eps) over the vertices it passes, m; `None`
    /// when it passes none.
    pub clearance_m: Option<f64>,
}

/// One hop of a plan, in the global X-Z frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Hop {
    /// Forward (+x) or reverse.
    pub direction: Direction,
    /// Take-off point, m.
    pub takeoff: Point2,
    /// Landing point, m.
    pub landing: Point2,
    /// Take-off angle, rad, counter-clockwise from +x, in (-pi, pi].
    pub takeoff_angle_rad: f64,
    /// Take-off speed, m/s.
    pub takeoff_speed: f64,
    /// Landing angle (of the velocity at touch-down), rad, in (-pi, pi].
    pub landing_angle_rad: f64,
    /// Landing speed, m/s.
    pub landing_speed: f64,
    /// Flight time, s.
    pub flight_time_s: f64,
    /// The highest point of the arc, m.
    pub apex: Point2,
    /// Segment whose take-off limits the hop uses.
    pub takeoff_segment: usize,
    /// Segment whose landing limits the hop uses.
    pub landing_segment: usize,
    /// The limits whose margin is within the binding tolerance, in [`Constraint`] order.
    pub binding: Vec<Constraint>,
    /// Margins to every limit.
    pub margins: Margins,
    /// The feasible take-off angles of this hop, global frame: (lowest, highest) angle in
    /// rad, each with the constraint that sets it. For a reverse hop the lowest global angle
    /// is the mirror of the forward frame's upper bound.
    pub takeoff_interval: [(f64, Constraint); 2],
    /// The probability that the hop succeeds under the noise, when planned with a success
    /// model ([`crate::risk`]).
    pub success_probability: Option<f64>,
}

/// Why no path exists at the resolution tried.
#[derive(Clone, Debug, PartialEq)]
pub struct Unreachable {
    /// The reachable node nearest the goal (by horizontal distance).
    pub nearest: Point2,
    /// Where it is on the chain.
    pub nearest_place: ChainPlace,
    /// Its horizontal distance to the goal, m.
    pub distance_to_goal_m: f64,
    /// The next node beyond it toward the goal, which no hop reaches; `None` when the
    /// nearest reachable node is the last before the goal.
    pub gap_to: Option<Point2>,
    /// How many nodes the start reaches (itself included).
    pub reachable_nodes: usize,
    /// Which kind of "no" this is.
    pub why: Infeasibility,
}

/// Which kind of "no path" a plan gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Infeasibility {
    /// No hop sequence exists at any resolution.
    Proven(Proof),
    /// None was found up to the finest node set tried.
    Resolution {
        /// Points per segment of the finest node set tried.
        points_per_segment: usize,
        /// Its nodes, window nodes included.
        nodes: usize,
        /// What ended the refinement.
        stopped_by: Stop,
    },
}

/// Why no hop sequence exists at any resolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Proof {
    /// No take-off cone at the start holds a direction of a hop either way.
    NoTakeoffFromStart,
    /// No landing cone at the goal holds a direction of a hop arriving either way.
    NoLandingAtGoal,
    /// No hop lands at the goal from any point within reach that a hop may take off from
    /// (the vertices, the start, and points inside segments as far from their ends as nodes
    /// keep): the take-off and landing cones, both speed bounds and the clearance over the
    /// vertices between exclude every one (module `proof`).
    NoHopIntoGoal {
        /// The longest reach, m.
        reach_m: f64,
    },
    /// Between start and goal a stretch holds no point where a hop may both land and take
    /// off, and it is wider than the longest horizontal reach of any hop.
    Gap {
        /// Where the stretch begins, x, m.
        from_x_m: f64,
        /// Where it ends, x, m.
        to_x_m: f64,
        /// The longest reach, m.
        reach_m: f64,
    },
}

/// What ended the search over resolutions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The resolution was fixed by the caller.
    FixedResolution,
    /// Infeasibility was proven: nothing to refine.
    Proven,
    /// The plan reached the lower bound on the hop count.
    LowerBound,
    /// The hop count stopped falling (`patience` rounds with a path and no fewer hops, or a
    /// window pass with a path and no fewer hops).
    Patience,
    /// The most rounds of uniform refinement.
    MaxRounds(usize),
    /// The next node set would exceed this many nodes.
    MaxNodes(usize),
    /// The next node set would exceed this many node pairs along segments (uniform rounds)
    /// or window evaluations (a window pass).
    MaxPairsAlongSegments(usize),
    /// A window pass spent its budget of this many evaluations without finding a window (its
    /// budget is that of the finest uniform round, at least 100 000, at most the pair budget).
    WindowBudget(u64),
    /// The most window passes.
    WindowPasses(usize),
    /// A window pass found no new window.
    NoWindows,
    /// With no path, two rounds in a row reached no node of the round before them that it had
    /// not reached: the finer nodes only filled in what was reached already.
    NoProgress,
}

/// The answer: a path or why there is none.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A path: its hops from start to goal (none when they coincide).
    Feasible(Vec<Hop>),
    /// No path.
    Infeasible(Unreachable),
    /// Paths exist, but none within the hop budget reaches the predicted success asked for.
    Unsafe(crate::scoring::Unsafe),
}

/// One resolution tried.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Round {
    /// Points per segment k.
    pub points_per_segment: usize,
    /// Nodes of the graph.
    pub nodes: usize,
    /// Of those, nodes placed inside windows (module `window`) rather than on the grid.
    pub window_nodes: usize,
    /// The round looked only for paths of fewer hops than this: a path with this many is
    /// known from an earlier node set, which this one contains. `hops` is `None` when it
    /// found none shorter.
    pub fewer_than: Option<u64>,
    /// Hops of the best path, `None` when there was none.
    pub hops: Option<u64>,
    /// Edges evaluated by the search.
    pub edges_evaluated: u64,
    /// Edges of paths found with a hop the independent check would refuse as printed (see
    /// [`PlanError::Unprintable`]), each of which made the search look again: it sets such an
    /// edge aside, and once three edges along one segment could not be printed, every edge
    /// along it takes one hop more than its fewest (the ones set aside are tried again). The
    /// path is the best with those changes.
    pub unprintable_edges: usize,
}

/// A plan from start to goal.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The start as located on the chain.
    pub start: Point2,
    /// The goal as located on the chain.
    pub goal: Point2,
    /// The resolution k used.
    pub points_per_segment: usize,
    /// How hops along a segment were split.
    pub split: Split,
    /// The answer.
    pub outcome: Outcome,
    /// Every resolution tried, in order (one for a fixed k).
    pub rounds: Vec<Round>,
    /// Hops any path from start to goal needs at least, from the longest reach of any hop; a
    /// feasible plan with this many hops has provably the fewest.
    pub lower_bound_hops: u64,
    /// The risk-aware part, for a plan made with a success model ([`crate::risk`]).
    pub risk: Option<crate::scoring::Risk>,
}

impl Hop {
    /// The hop as the success model and the 3-D lift see it.
    #[must_use]
    pub fn candidate(&self) -> crate::scoring::Candidate {
        crate::scoring::Candidate {
            direction: self.direction,
            takeoff: self.takeoff,
            landing: self.landing,
            takeoff_angle_rad: self.takeoff_angle_rad,
            takeoff_speed: self.takeoff_speed,
            flight_time_s: self.flight_time_s,
        }
    }

    /// The hop as the independent checker takes it.
    #[must_use]
    pub fn claim(&self) -> HopClaim {
        HopClaim {
            takeoff: self.takeoff,
            landing: self.landing,
            takeoff_angle_rad: self.takeoff_angle_rad,
            takeoff_speed: self.takeoff_speed,
        }
    }
}

impl Plan {
    /// The hops, empty when infeasible.
    #[must_use]
    pub fn hops(&self) -> &[Hop] {
        match &self.outcome {
            Outcome::Feasible(h) => h,
            Outcome::Infeasible(_) | Outcome::Unsafe(_) => &[],
        }
    }

    /// Whether a path exists.
    #[must_use]
    pub fn is_feasible(&self) -> bool {
        matches!(self.outcome, Outcome::Feasible(_))
    }

    /// Sum of the take-off speeds, m/s.
    #[must_use]
    pub fn total_takeoff_speed(&self) -> f64 {
        self.hops().iter().fold(0.0, |sum, h| sum + h.takeoff_speed)
    }
}

/// What broke in a [`PlanError::Inconsistent`]: a bug in saltus, never a property of the input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Inconsistency {
    /// The risk-aware choice kept no plan.
    #[error("no risk-aware plan")]
    NoRiskAwarePlan,
    /// A path scored without a floor was given up.
    #[error("a path given up without a floor")]
    PathWithoutFloor,
    /// The risk-aware choice found no candidate.
    #[error("no risk-aware candidate")]
    NoRiskAwareCandidate,
    /// A hop end of a plan is off the chain the plan was made on.
    #[error("a hop end of the plan is off its chain: {0}")]
    PlanEndOffChain(OffChain),
    /// An end of a hop the search built is off the chain.
    #[error("a {end} point of a hop, {point:?}, is off the chain: {error}")]
    HopPointOffChain {
        /// Which end.
        end: HopEnd,
        /// The point, global frame.
        point: Point2,
        /// How far off.
        error: OffChain,
    },
    /// An edge the search took could not be rebuilt into hops.
    #[error("the edge from {from:?} to {to:?} that the search took {fault}")]
    Edge {
        /// Its take-off node.
        from: Point2,
        /// Its landing node.
        to: Point2,
        /// What is wrong with it.
        fault: EdgeFault,
    },
    /// A node of the best path is missing from a finer node set.
    #[error("a node of the best path is missing from a finer node set")]
    MissingNode,
    /// The resolution search ended before any round.
    #[error("no resolution round ran")]
    NoRound,
}

/// What is wrong with an edge in an [`Inconsistency::Edge`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EdgeFault {
    /// Built again, the edge is infeasible.
    #[error("is infeasible ({0})")]
    Infeasible(
        /// Why, as the graph's reason prints in debug form.
        String,
    ),
    /// The segment of an edge along it has no limits in the edge's direction.
    #[error("has no limits")]
    NoLimits,
    /// A hop of an edge along a segment has no take-off interval holding its angle.
    #[error("has hop {hop} out of bounds ({why})")]
    HopOutOfBounds {
        /// The hop, from 1.
        hop: usize,
        /// Why, in words.
        why: String,
    },
}

/// Why planning could not start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The start is not on the chain.
    #[error("the start is not on the chain: {0}")]
    Start(OffChain),
    /// The goal is not on the chain.
    #[error("the goal is not on the chain: {0}")]
    Goal(OffChain),
    /// Two consecutive vertices are closer in x than the length tolerance: a wall the
    /// analysis cannot resolve.
    #[error("vertices {index} and {} are {gap_m} m apart in x, closer than the length tolerance {tolerance_m} m", index + 1)]
    VerticesTooClose {
        /// The first vertex.
        index: usize,
        /// Their x gap, m.
        gap_m: f64,
        /// The tolerance, m.
        tolerance_m: f64,
    },
    /// An edge the search accepted could not be rebuilt into hops: a bug in saltus, never a
    /// property of the input.
    #[error("internal inconsistency: {0}")]
    Inconsistent(Inconsistency),
    /// Every path the search found, after `edges - 1` changes of edges it could not print
    /// ([`Round::unprintable_edges`]), has a hop whose
    /// printed numbers the independent check would refuse: on a chain too ill-conditioned at
    /// this scale for any f64 take-off angle (a nearly vertical wall far from the origin), or
    /// with hops so short that one lands within [`Tolerances::vertex_m`] of a vertex, which
    /// the check takes as the vertex and judges by the limits of the segment on its other
    /// side. Nothing is printed.
    #[error(
        "no printable plan: {edges} edges of the paths found have a hop the independent check would refuse (the last, from {from:?} to {to:?}: {refusal}{})",
        taken_as_vertex.map_or(String::new(), |v| format!("; an end of it is so close to vertex {v} that the check takes it as that vertex"))
    )]
    Unprintable {
        /// Edges that could not be printed, this one included.
        edges: usize,
        /// The last edge's take-off node.
        from: Point2,
        /// Its landing node.
        to: Point2,
        /// What the check would refuse in its hop.
        refusal: Refusal,
        /// The vertex the check takes an end of that hop as, when the end is not exactly on it.
        taken_as_vertex: Option<usize>,
    },
    /// The success model could not judge a hop.
    #[error("the success model cannot judge a hop: {reason}")]
    Model {
        /// The hop.
        hop: crate::scoring::Candidate,
        /// What the model said (its error type is the model's own).
        reason: String,
    },
    /// A fixed resolution asks for more nodes than the limit.
    #[error(
        "{points_per_segment} points per segment make {nodes} nodes, more than the limit of {max_nodes}"
    )]
    TooManyNodes {
        /// k asked for.
        points_per_segment: usize,
        /// Nodes it makes.
        nodes: usize,
        /// The limit.
        max_nodes: usize,
    },
}

/// An angle in (-pi, pi].
fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

fn from_frame_angle(angle: f64, direction: Direction) -> f64 {
    match direction {
        Direction::Forward => wrap(angle),
        Direction::Reverse => wrap(PI - angle),
    }
}

/// How far outside a cone the printed arc of a hop may be before [`describe`] moves its
/// angle inward, rad: a tenth of the independent check's 1e-9, so that the rounding of the
/// check's own evaluation (the same operations on the same printed numbers) stays inside it.
const PRINTED_CONE_SLACK_RAD: f64 = 1e-10;

/// How far outside a cone the printed arc of a hop may end, after [`describe`]'s move inward,
/// before the hop is not printed at all, rad: half the independent check's 1e-9.
const UNPRINTABLE_CONE_RAD: f64 = 5e-10;

/// What the independent check would refuse in a hop's printed numbers, evaluated as the
/// check does. On a nearly vertical line of sight one bit of the take-off angle can swing the
/// landing angle by 3e-8 rad, more than a narrow cone's whole width there.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// No f64 angle inside the hop's interval keeps its printed arc within half the check's
    /// 1e-9 rad of its cones.
    #[error("its printed arc leaves a cone by {} rad", -margin_rad)]
    Cone {
        /// The printed arc's least cone margin, rad (negative).
        margin_rad: f64,
    },
    /// A speed is over its bound by more than half the check's 1e-9, relative.
    #[error("its {end} speed {speed} m/s is over the bound {max} m/s")]
    Speed {
        /// Which end's speed.
        end: HopEnd,
        /// The printed arc's speed there, m/s.
        speed: f64,
        /// The bound, m/s.
        max: f64,
    },
    /// The check takes an end of the hop as a vertex whose segment on that side has no limits
    /// for the hop's direction.
    #[error("the check finds no {end} limits for its direction where it takes that end to be")]
    NoLimits {
        /// Which end.
        end: HopEnd,
    },
}

/// How far over its bound, relative, the printed arc's speed may be before the hop is not
/// printed: half the independent check's 1e-9.
const UNPRINTABLE_SPEED_REL: f64 = 5e-10;

/// A hop the independent check would refuse, and the vertex it takes an end of the hop as
/// (when that end is not exactly on it): the search looks again without the hop's edge.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Unprintable {
    pub(crate) refusal: Refusal,
    pub(crate) taken_as_vertex: Option<usize>,
}

impl Unprintable {
    pub(crate) fn into_error(self, edges: usize, from: Point2, to: Point2) -> PlanError {
        PlanError::Unprintable {
            edges,
            from,
            to,
            refusal: self.refusal,
            taken_as_vertex: self.taken_as_vertex,
        }
    }
}

/// The segment and limits the independent check takes for the `end` of a hop at `p` (in the
/// hop's frame), and the vertex it takes `p` as when `p` is near one but not on it. The check
/// locates points within [`Tolerances::vertex_m`]: a point that close to a vertex is the
/// vertex, and a vertex takes off with the limits of the segment ahead of it and lands with
/// those of the segment behind. Grid and window nodes keep twice that distance from every
/// vertex, but the hops inside an edge along a segment shorter than it do not.
fn checked_limits<'g>(
    graph: &'g HopGraph<'_>,
    p: Point2,
    direction: Direction,
    end: HopEnd,
) -> Result<((usize, &'g PreparedLimits), Option<usize>), Rebuild> {
    let chain = graph.chain();
    let global = to_frame(p, direction);
    let place = chain.locate(global, graph.tolerances().vertex_m).map_err(|e| {
        PlanError::Inconsistent(Inconsistency::HopPointOffChain { end, point: global, error: e })
    })?;
    let taken_as_vertex = match place {
        ChainPlace::Vertex(v) if chain.vertices()[v] != global => Some(v),
        _ => None,
    };
    let unprintable = |refusal| Rebuild::Unprintable(Unprintable { refusal, taken_as_vertex });
    let segment = chain
        .end_limits(place, direction, end)
        .map(|(segment, _)| segment)
        .ok_or_else(|| unprintable(Refusal::NoLimits { end }))?;
    let limits = graph
        .frame_limits(segment, direction)
        .ok_or_else(|| unprintable(Refusal::NoLimits { end }))?;
    Ok(((segment, limits), taken_as_vertex))
}

/// Why an edge the search took gave no hops.
pub(crate) enum Rebuild {
    /// A hop of it cannot be printed (see [`Unprintable`]): the search looks again with the
    /// edge changed ([`Reprints::unprintable`]).
    Unprintable(Unprintable),
    /// Anything else: a bug.
    Plan(PlanError),
}

impl From<PlanError> for Rebuild {
    fn from(e: PlanError) -> Self {
        Self::Plan(e)
    }
}

/// A hop as it is printed and as the independent check evaluates it: the take-off angle in
/// the global frame as an f64, the speed of the arc through the two printed points at that
/// angle, and the touch-down velocity from the same operations as the check's (x'' = 0,
/// z'' = -g from the take-off point). Near a vertical hop the landing angle is so sensitive
/// to the angle's last bit and to the points' rounding that only this evaluation of the
/// printed numbers says whether the hop is inside its cones.
#[derive(Clone, Copy)]
struct Printed {
    /// Take-off angle, rad, forward frame.
    theta: f64,
    /// Take-off speed, m/s.
    v: f64,
    /// Horizontal velocity, forward frame, m/s.
    vx: f64,
    flight_time_s: f64,
    /// Landing angle, rad, forward frame.
    landing_angle: f64,
    landing_speed: f64,
    /// Margins inside the take-off and landing cones, rad.
    margins: (f64, f64),
}

impl Printed {
    fn of(spec: &HopSpec, theta: f64, gravity: f64, limits: (&HopLimits, &HopLimits)) -> Self {
        let (t, l) = (to_frame(spec.t, spec.direction), to_frame(spec.l, spec.direction));
        let global = from_frame_angle(theta, spec.direction);
        let (s, c) = (global.sin(), global.cos());
        let (dx, dz) = (l.x - t.x, l.z - t.z);
        // z(x) = d tan(theta) - g d^2 / (2 v^2 cos^2(theta)) through both points.
        let v_sq = gravity * dx * dx / (2.0 * c * (dx * s - dz * c));
        let v = if v_sq.is_finite() && v_sq > 0.0 { v_sq.sqrt() } else { spec.v };
        let (vx, vz0) = (v * c, v * s);
        let flight_time_s = dx / vx;
        let vz = vz0 - gravity * flight_time_s;
        let landing_angle = from_frame_angle(vz.atan2(vx), spec.direction);
        let margins =
            (limits.0.takeoff.margin_rad(theta), limits.1.landing.margin_rad(landing_angle));
        Self {
            theta,
            v,
            vx: vx.abs(),
            flight_time_s,
            landing_angle,
            landing_speed: vx.hypot(vz),
            margins,
        }
    }

    fn cone_margin_rad(&self) -> f64 {
        self.margins.0.min(self.margins.1)
    }
}

/// The hop that takes off from `t` toward `l` (forward frame) at `theta` with speed `v`.
pub(crate) struct HopSpec {
    pub(crate) direction: Direction,
    pub(crate) t: Point2,
    pub(crate) l: Point2,
    pub(crate) theta: f64,
    pub(crate) v: f64,
    pub(crate) interval: AngleInterval,
}

/// The hop of `spec` as it is printed, in the global frame with its margins, judged by the
/// limits the independent check takes at its ends ([`checked_limits`]) and evaluated as the
/// check does ([`Printed`]); `obstacles` are the vertices it passes, in its frame.
///
/// # Errors
/// [`Rebuild::Unprintable`] with what the check would refuse; [`PlanError::Inconsistent`]
/// when an end of it is off the chain.
pub(crate) fn describe(
    graph: &HopGraph<'_>,
    spec: &HopSpec,
    obstacles: impl Iterator<Item = Point2>,
) -> Result<Hop, Rebuild> {
    let ((ts, tl), at_t) = checked_limits(graph, spec.t, spec.direction, HopEnd::Takeoff)?;
    let ((ls, ll), at_l) = checked_limits(graph, spec.l, spec.direction, HopEnd::Landing)?;
    judge(graph, spec, (ts, &tl.limits), (ls, &ll.limits), obstacles).map_err(|refusal| {
        Rebuild::Unprintable(Unprintable { refusal, taken_as_vertex: at_t.or(at_l) })
    })
}

/// The hop of `spec` as printed ([`Printed`]), its angle moved when rounding took it outside
/// a cone; the refusal of the check when it is still outside one, or over a speed bound.
fn printable(
    spec: &HopSpec,
    gravity: f64,
    (tl, ll): (&HopLimits, &HopLimits),
) -> Result<Printed, Refusal> {
    let printed = |theta: f64| Printed::of(spec, theta, gravity, (tl, ll));
    let mut arc = printed(spec.theta);
    if arc.cone_margin_rad() < -PRINTED_CONE_SLACK_RAD {
        // Rounding (of the angle to an f64, of points placed at large coordinates) took the
        // printed arc outside a cone it binds: move the angle toward the middle of the hop's
        // interval by the least share that brings it back, if any does.
        let (lo, hi) = (spec.interval.lower.angle_rad(), spec.interval.upper.angle_rad());
        let middle = 0.5 * (lo + hi);
        if let Some(better) = (0..=52)
            .map(|e| printed(spec.theta + (middle - spec.theta) * 0.5f64.powi(52 - e)))
            .find(|a| a.cone_margin_rad() >= -PRINTED_CONE_SLACK_RAD)
        {
            arc = better;
        }
    }
    if arc.cone_margin_rad() < -UNPRINTABLE_CONE_RAD {
        return Err(Refusal::Cone { margin_rad: arc.cone_margin_rad() });
    }
    let over = |speed: f64, max: f64| speed > max * (1.0 + UNPRINTABLE_SPEED_REL);
    if over(arc.v, tl.max_takeoff_speed) {
        return Err(Refusal::Speed {
            end: HopEnd::Takeoff,
            speed: arc.v,
            max: tl.max_takeoff_speed,
        });
    }
    if over(arc.landing_speed, ll.max_landing_speed) {
        let (speed, max) = (arc.landing_speed, ll.max_landing_speed);
        return Err(Refusal::Speed { end: HopEnd::Landing, speed, max });
    }
    Ok(arc)
}

fn judge(
    graph: &HopGraph<'_>,
    spec: &HopSpec,
    (ts, tl): (usize, &HopLimits),
    (ls, ll): (usize, &HopLimits),
    obstacles: impl Iterator<Item = Point2>,
) -> Result<Hop, Refusal> {
    let (gravity, clearance) = (graph.chain().gravity(), graph.chain().clearance());
    let tol = graph.tolerances();
    let arc = printable(spec, gravity, (tl, ll))?;
    let Printed { theta, v, vx, flight_time_s, landing_angle, landing_speed, margins: cones } = arc;
    let (s, c) = theta.sin_cos();
    let vz0 = v * s;
    let t_apex = (vz0 / gravity).clamp(0.0, flight_time_s);
    let apex = Point2::new(
        spec.t.x + vx * t_apex,
        spec.t.z + vz0 * t_apex - 0.5 * gravity * t_apex * t_apex,
    );
    let arc_z = |x: f64| {
        let d = x - spec.t.x;
        spec.t.z + d * s / c - gravity * d * d / (2.0 * vx * vx)
    };
    let clearance_m = obstacles
        .filter(|v| v.x - spec.t.x > tol.length_m && spec.l.x - v.x > tol.length_m)
        .map(|v| arc_z(v.x) - v.z - clearance)
        .reduce(f64::min);
    let margins = Margins {
        takeoff_cone_rad: cones.0,
        landing_cone_rad: cones.1,
        takeoff_speed: tl.max_takeoff_speed - v,
        landing_speed: ll.max_landing_speed - landing_speed,
        clearance_m,
    };
    let b = &tol.binding;
    let binding = [
        (Constraint::TakeoffCone, margins.takeoff_cone_rad <= b.angle_rad),
        (Constraint::LandingCone, margins.landing_cone_rad <= b.angle_rad),
        (Constraint::TakeoffSpeed, margins.takeoff_speed <= b.speed),
        (Constraint::LandingSpeed, margins.landing_speed <= b.speed),
        (Constraint::Clearance, clearance_m.is_some_and(|m| m <= b.length_m)),
    ]
    .into_iter()
    .filter_map(|(c, on)| on.then_some(c))
    .collect();
    let back = |p: Point2| to_frame(p, spec.direction);
    Ok(Hop {
        direction: spec.direction,
        takeoff: back(spec.t),
        landing: back(spec.l),
        takeoff_angle_rad: from_frame_angle(theta, spec.direction),
        takeoff_speed: v,
        landing_angle_rad: from_frame_angle(landing_angle, spec.direction),
        landing_speed,
        flight_time_s,
        apex: back(apex),
        takeoff_segment: ts,
        landing_segment: ls,
        binding,
        margins,
        success_probability: None,
        takeoff_interval: {
            let (lo, hi) = (spec.interval.lower, spec.interval.upper);
            let (lo_rad, hi_rad) = (lo.angle_rad(), hi.angle_rad());
            match spec.direction {
                Direction::Forward => [(lo_rad, lo.by), (hi_rad, hi.by)],
                Direction::Reverse => [
                    (from_frame_angle(hi_rad, spec.direction), hi.by),
                    (from_frame_angle(lo_rad, spec.direction), lo.by),
                ],
            }
        },
    })
}

/// The hops of the edge from node `a` to node `b` (Algorithm 4), an edge the search accepted,
/// as `reprints` changes it.
///
/// # Errors
/// [`Rebuild::Unprintable`] when a hop of it cannot be printed; [`PlanError::Inconsistent`]
/// when the edge cannot be rebuilt: a bug, never the input.
fn edge_hops(
    graph: &HopGraph<'_>,
    (a, b): (usize, usize),
    reprints: &Reprints,
) -> Result<Vec<Hop>, Rebuild> {
    let (na, nb) = (graph.nodes()[a], graph.nodes()[b]);
    let inconsistent = |fault| {
        PlanError::Inconsistent(Inconsistency::Edge { from: na.point, to: nb.point, fault })
    };
    let edge = graph
        .reprinted_edge(a, b, reprints)
        .map_err(|e| inconsistent(EdgeFault::Infeasible(format!("{e:?}"))))?;
    let direction = edge.direction;
    let (pa, pb) = (to_frame(na.point, direction), to_frame(nb.point, direction));
    let g = graph.chain().gravity();
    match edge.kind {
        EdgeKind::Single(solution) => {
            let spec = HopSpec {
                direction,
                t: pa,
                l: pb,
                theta: solution.takeoff_angle_rad(),
                v: solution.takeoff_speed,
                interval: solution.interval,
            };
            Ok(vec![describe(graph, &spec, graph.between(a, b, direction))?])
        }
        EdgeKind::Along { segment, hops } => {
            let limits = graph
                .frame_limits(segment, direction)
                .ok_or_else(|| inconsistent(EdgeFault::NoLimits))?;
            let (ux, uz) = ((pb.x - pa.x) / hops.los.range_m, (pb.z - pa.z) / hops.los.range_m);
            // Distance along the edge to the end of each hop, by multiplication within each
            // run of equal hops: a running sum of thousands of hops drifts from the edge's
            // length, and the last hop, which lands exactly on the end node, would absorb all
            // of that drift.
            let split = graph.along_split(&hops);
            let ends: Vec<(f64, f64)> = (0..split[0].0)
                .map(|i| (split[0].1, f64::from(i + 1) * split[0].1))
                .chain((0..split[1].0).map(|i| {
                    (split[1].1, f64::from(split[0].0) * split[0].1 + f64::from(i + 1) * split[1].1)
                }))
                .collect();
            let last = ends.len() - 1;
            let at = |d: f64| Point2::new(pa.x + ux * d, pa.z + uz * d);
            ends.iter()
                .enumerate()
                .map(|(i, &(r, travelled))| {
                    let t = if i == 0 { pa } else { at(ends[i - 1].1) };
                    // The last hop lands exactly on the edge's end node.
                    let l = if i == last { pb } else { at(travelled) };
                    let interval = along_interval(&hops, r, &limits.limits, g).map_err(|e| {
                        inconsistent(EdgeFault::HopOutOfBounds { hop: i + 1, why: e.to_string() })
                    })?;
                    let spec = HopSpec {
                        direction,
                        t,
                        l,
                        theta: hops.takeoff_angle_rad(),
                        v: hops.los.speed_for(r, hops.tan_takeoff, g),
                        interval,
                    };
                    describe(graph, &spec, std::iter::empty())
                })
                .collect()
        }
    }
}

/// How far above its bound a hop's speed may be, relative, where the interval of a hop along a
/// segment is too ill-conditioned to say (see [`along_interval`]): a tenth of the independent
/// check's 1e-9.
const SPEED_REL: f64 = 1e-10;

/// The take-off interval of one hop of line-of-sight length `range_m` along a segment: the
/// segment's cone interval cut by the speed bounds at that range. The hop flies at theta*,
/// inside the interval by construction (`range_m` is at most the longest hop there); at the
/// longest hop the interval closes on theta* and its ends can round past it, so they are
/// widened to theta* when within 1e-9 of it.
fn along_interval(
    hops: &hop::SegmentHops,
    range_m: f64,
    limits: &HopLimits,
    gravity: f64,
) -> Result<AngleInterval, AlongIntervalError> {
    let t = hops.tan_takeoff;
    let mut interval = hops.interval;
    match apply_speed_bounds(&mut interval, &hops.los, range_m, (limits, limits), gravity) {
        Ok(()) | Err(hop::Infeasible::Empty(_)) => {}
        Err(
            hop::Infeasible::TakeoffSpeedReach { .. } | hop::Infeasible::LandingSpeedReach { .. },
        ) if range_m <= hops.max_hop_range_m * (1.0 + 1e-9) => {
            interval.lower = hop::AngleBound { tan: t, by: hops.limited_by };
            interval.upper = hop::AngleBound { tan: t, by: hops.limited_by };
        }
        Err(e) => return Err(AlongIntervalError::Speed(e)),
    }
    let slack = 1e-9 * (1.0 + t.abs());
    if !(interval.lower.tan <= t + slack && interval.upper.tan >= t - slack) {
        // Within a few micro-radians of vertical the speed bounds' tangents lose most of their
        // digits (1 - S^2 of eq. 16 cancels): the hop's own speeds, which do not, decide.
        let (sb, _) = hops.los.sin_cos_beta();
        let v = hops.los.speed_for(range_m, t, gravity);
        let landing_sq = v * v - 2.0 * gravity * range_m * sb;
        let (vt, vl) = (limits.max_takeoff_speed, limits.max_landing_speed);
        if !(v <= vt * (1.0 + SPEED_REL) && landing_sq <= vl * vl * (1.0 + 2.0 * SPEED_REL)) {
            return Err(AlongIntervalError::OutsideInterval { tan_takeoff: t, interval });
        }
    }
    interval.lower.tan = interval.lower.tan.min(t);
    interval.upper.tan = interval.upper.tan.max(t);
    Ok(interval)
}

/// Why a hop along a segment has no take-off interval holding its own angle: a bug, reported
/// as [`PlanError::Inconsistent`].
#[derive(Debug, thiserror::Error)]
enum AlongIntervalError {
    /// The speed bounds leave nothing at the hop's range.
    #[error("the speed bounds at its range: {0:?}")]
    Speed(hop::Infeasible),
    /// theta* lies outside the interval the speed bounds leave.
    #[error("theta* (tan {tan_takeoff}) outside {interval:?}")]
    OutsideInterval {
        /// tan(theta*).
        tan_takeoff: f64,
        /// The interval.
        interval: AngleInterval,
    },
}

/// Times one search round finds a hop it cannot print (see [`Unprintable`]) and changes its
/// edge before it gives up with [`PlanError::Unprintable`].
const MAX_UNPRINTABLE_EDGES: usize = 64;

/// Rounds in a row with no path that reach no node of the round before them anew, before the
/// uniform refinement stops (then window passes look for narrow windows). Two, not one: a
/// path that a round of k = 3 finds can leave the rounds of k = 0 and 1 with the same reach.
const NO_PROGRESS_ROUNDS: usize = 2;

/// ... and only once nodes are at most this far apart on a segment of the chain's median
/// length, m: coarser rounds that reach nothing new still miss windows a finer one hits (on
/// 3 of 10 000 short Mars missions the path appeared at k = 7 and 15 after k = 1 and 3 had
/// reached nothing new). The median, so that one huge spike does not keep it from applying.
const NO_PROGRESS_SPACING_M: f64 = 0.05;

/// The median length of the chain's segments, m.
fn median_segment_m(chain: &Chain) -> f64 {
    let mut lengths: Vec<f64> =
        chain.vertices().windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].z - w[0].z)).collect();
    lengths.sort_by(f64::total_cmp);
    lengths.get(lengths.len() / 2).copied().unwrap_or(0.0)
}

/// The nodes of `graph` by their exact coordinates (the bits of x and z, sorted), each with
/// whether the start reaches it: node sets nest, so a node of one round is found again by its
/// point in the next.
fn reach_by_point(graph: &HopGraph<'_>, reached: &[bool]) -> Vec<((u64, u64), bool)> {
    let mut out: Vec<((u64, u64), bool)> = graph
        .nodes()
        .iter()
        .zip(reached)
        .map(|(n, &on)| ((n.point.x.to_bits(), n.point.z.to_bits()), on))
        .collect();
    out.sort_unstable_by_key(|a| a.0);
    out
}

/// What one search at one node set gave.
struct RoundResult {
    outcome: Outcome,
    round: Round,
    /// Points of the nodes of the path found, start first; empty when none.
    path: Vec<Point2>,
    /// Nodes the start reaches (all settled ones when no path was found).
    reached: Vec<bool>,
}

fn search_round(
    graph: &HopGraph<'_>,
    proof: Infeasibility,
    extra_solves: u64,
    fewer_than: Option<u64>,
) -> Result<RoundResult, PlanError> {
    let nodes = graph.nodes();
    let mut round = Round {
        points_per_segment: graph.points_per_segment(),
        nodes: nodes.len(),
        window_nodes: graph.extra_nodes(),
        fewer_than,
        hops: None,
        edges_evaluated: extra_solves,
        unprintable_edges: 0,
    };
    // Edges of paths found whose hops cannot be printed, and how each later search takes them.
    let mut reprints = Reprints::default();
    let reachable = 'search: loop {
        let (search, stats) =
            graph.search_reprinted(fewer_than.map(|h| h.saturating_sub(1)), &reprints);
        round.edges_evaluated += stats.edges_evaluated;
        let (path, cost) = match search {
            Search::Found { path, cost } => (path, cost),
            Search::Unreachable { reachable } => break reachable,
        };
        let mut hops = Vec::new();
        for w in path.windows(2) {
            match edge_hops(graph, (w[0], w[1]), &reprints) {
                Ok(edge) => hops.extend(edge),
                Err(Rebuild::Plan(e)) => return Err(e),
                Err(Rebuild::Unprintable(u))
                    if round.unprintable_edges >= MAX_UNPRINTABLE_EDGES =>
                {
                    let (from, to) = (nodes[w[0]].point, nodes[w[1]].point);
                    return Err(u.into_error(round.unprintable_edges + 1, from, to));
                }
                Err(Rebuild::Unprintable(_)) => {
                    reprints.unprintable(graph, w[0], w[1]);
                    round.unprintable_edges += 1;
                    continue 'search;
                }
            }
        }
        round.hops = Some(cost.hops);
        let path = path.iter().map(|&i| nodes[i].point).collect();
        return Ok(RoundResult {
            outcome: Outcome::Feasible(hops),
            round,
            path,
            reached: Vec::new(),
        });
    };
    let goal_x = nodes[graph.goal()].point.x;
    let nearest = reachable
        .iter()
        .copied()
        .min_by(|&a, &b| {
            (nodes[a].point.x - goal_x).abs().total_cmp(&(nodes[b].point.x - goal_x).abs())
        })
        .unwrap_or(graph.start());
    let beyond = if goal_x > nodes[nearest].point.x {
        nearest.checked_add(1)
    } else {
        nearest.checked_sub(1)
    };
    let mut reached = vec![false; nodes.len()];
    for &r in &reachable {
        reached[r] = true;
    }
    let unreachable = Unreachable {
        nearest: nodes[nearest].point,
        nearest_place: nodes[nearest].place,
        distance_to_goal_m: (nodes[nearest].point.x - goal_x).abs(),
        gap_to: beyond.and_then(|i| nodes.get(i)).map(|n| n.point),
        reachable_nodes: reachable.len(),
        why: proof,
    };
    Ok(RoundResult { outcome: Outcome::Infeasible(unreachable), round, path: Vec::new(), reached })
}

/// The number of nodes a resolution makes (before merging coincident places).
#[must_use]
pub fn node_count(chain: &Chain, k: usize) -> usize {
    chain.vertices().len() + chain.segments().len().saturating_mul(k) + 2
}

/// Node pairs on common segments at resolution `k`: segments x (k + 2)^2.
#[must_use]
pub(crate) fn pairs_along_segments(chain: &Chain, k: usize) -> usize {
    chain.segments().len().saturating_mul(k.saturating_add(2).saturating_pow(2))
}

/// The first k of the automatic resolution: node spacing at most half the shortest flat-ground
/// reach min(vt^2, vl^2) / g over all limits, on the longest segment.
#[must_use]
pub fn initial_points_per_segment(chain: &Chain) -> usize {
    let g = chain.gravity();
    let reach = chain
        .segments()
        .iter()
        .flat_map(|s| [Some(s.forward), s.reverse])
        .flatten()
        .map(|l| l.max_takeoff_speed.min(l.max_landing_speed).powi(2) / g)
        .fold(f64::INFINITY, f64::min);
    let longest = chain.vertices().windows(2).map(|w| w[0].distance(w[1])).fold(0.0, f64::max);
    let k = (longest / (0.5 * reach)).ceil() - 1.0;
    if k.is_finite() && k > 0.0 { k.min(1e9) as usize } else { 0 }
}

/// Whether `limits` (global frame) hold a direction of a hop in `direction` at `end`.
fn cone_opens(limits: &HopLimits, direction: Direction, end: HopEnd) -> bool {
    let l = match direction {
        Direction::Forward => *limits,
        Direction::Reverse => limits.mirrored_x(),
    };
    let cone = match end {
        HopEnd::Takeoff => l.takeoff,
        HopEnd::Landing => l.landing,
    };
    cone.clip_to(-FRAC_PI_2, FRAC_PI_2).is_some_and(|(a, b)| a < FRAC_PI_2 && b > -FRAC_PI_2)
}

/// Whether a hop in some direction may take off from `place` (`Takeoff`) or land there.
fn opens(chain: &Chain, place: ChainPlace, end: HopEnd) -> bool {
    [Direction::Forward, Direction::Reverse]
        .into_iter()
        .any(|d| chain.end_limits(place, d, end).is_some_and(|(_, l)| cone_opens(l, d, end)))
}

/// A proof that no hop sequence joins `start` to `goal` at any resolution, when one of the
/// simple ones holds; `reach_m` bounds the horizontal length of any hop.
fn prove_infeasible(
    chain: &Chain,
    start: ChainPlace,
    goal: ChainPlace,
    reach_m: f64,
    tol: &Tolerances,
) -> Option<Proof> {
    let (s, g) = (chain.point(start), chain.point(goal));
    if s.distance(g) == 0.0 {
        return None;
    }
    if !opens(chain, start, HopEnd::Takeoff) {
        return Some(Proof::NoTakeoffFromStart);
    }
    if !opens(chain, goal, HopEnd::Landing) {
        return Some(Proof::NoLandingAtGoal);
    }
    if crate::proof::no_hop_lands_at(chain, goal, start, reach_m, tol) {
        return Some(Proof::NoHopIntoGoal { reach_m });
    }
    // Every landing on the way is a point where a hop may land and take off again; no hop
    // crosses a stretch without one that is wider than any hop.
    let usable =
        |p: ChainPlace| opens(chain, p, HopEnd::Takeoff) && opens(chain, p, HopEnd::Landing);
    let vertices = chain.vertices();
    let mut spans: Vec<(f64, f64)> = vec![(s.x, s.x), (g.x, g.x)];
    for i in 0..vertices.len() {
        if usable(ChainPlace::Vertex(i)) {
            spans.push((vertices[i].x, vertices[i].x));
        }
        if i + 1 < vertices.len() && usable(ChainPlace::OnSegment { segment: i, fraction: 0.5 }) {
            spans.push((vertices[i].x, vertices[i + 1].x));
        }
    }
    let (lo, hi) = (s.x.min(g.x), s.x.max(g.x));
    spans.retain(|&(a, b)| b >= lo && a <= hi);
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut covered = lo;
    for (a, b) in spans {
        if a - covered > reach_m {
            return Some(Proof::Gap { from_x_m: covered, to_x_m: a, reach_m });
        }
        covered = covered.max(b);
    }
    None
}

/// Hops any path from `start` to `goal` needs at least: their horizontal distance over the
/// longest horizontal reach of any hop, rounded up.
fn hop_lower_bound(start: Point2, goal: Point2, reach_m: f64, tol: &Tolerances) -> u64 {
    let d = (goal.x - start.x).abs();
    if start.distance(goal) <= tol.length_m {
        0
    } else {
        ((d - tol.length_m) / reach_m).ceil().max(1.0) as u64
    }
}

/// One window pass from the search `from` on `graph` (the same node set): toward every node
/// the start does not reach, on the segments it reaches, and from every node it reaches, onto
/// the segments it does not, when no path was found; toward the goal and from the start of the
/// best path otherwise.
///
/// # Errors
/// [`PlanError::Inconsistent`] when a node of the best path is not in `graph` (node sets
/// only grow, so that is a bug).
fn refine_windows(
    graph: &HopGraph<'_>,
    from: &RoundResult,
    best_path: &[Point2],
    budget: u64,
) -> Result<window::Found, PlanError> {
    use window::Moving::{Landing, Takeoff};
    let nodes = graph.nodes();
    let segments = graph.chain().segments().len();
    if best_path.is_empty() {
        let reached = &from.reached;
        let holds = &segments_holding(graph, reached);
        // The goal first: a pass may stop at its budget or its cap of nodes before it gets
        // to the last node of the chain, and a window toward the goal is the one a path needs.
        let goal = graph.goal();
        let targets = std::iter::once(goal)
            .chain((0..nodes.len()).filter(move |&i| i != goal))
            .filter(|&i| !reached[i]);
        let takeoffs = targets.flat_map(move |b| {
            (0..segments).filter(move |&s| holds[s][1]).map(move |s| (b, s, Takeoff))
        });
        let landings = (0..nodes.len()).filter(|&i| reached[i]).flat_map(move |a| {
            (0..segments).filter(move |&s| holds[s][0]).map(move |s| (a, s, Landing))
        });
        Ok(window::refine(graph, takeoffs.chain(landings), budget))
    } else {
        // Take-off windows toward the goal and landing windows from the start: a window node
        // on segment i shortens the path of H hops only if the hops it needs at least (from
        // the reach) leave room, lb(start, i) + 1 < H for a take-off from i toward the goal,
        // 1 + lb(i, goal) < H for a landing on i from the start.
        // The path's nodes are nodes of this graph too: node sets only grow.
        let path = best_path
            .iter()
            .map(|&p| graph.node_at(p))
            .collect::<Option<Vec<usize>>>()
            .ok_or(PlanError::Inconsistent(Inconsistency::MissingNode))?;
        let path = &path;
        let hops = path.len() - 1;
        let reach = graph.max_reach_m();
        let vertices = graph.chain().vertices();
        let lb = |segment: usize, node: usize| {
            let x = nodes[node].point.x;
            let (a, b) = (vertices[segment].x, vertices[segment + 1].x);
            let d = (a - x).max(x - b).max(0.0);
            (d / reach).ceil() as usize
        };
        let (start, goal) = (graph.start(), graph.goal());
        let takeoffs = (hops..=hops).flat_map(move |j| {
            (0..segments).filter(move |&s| lb(s, start) + 1 < j).map(move |s| (path[j], s, Takeoff))
        });
        let landings = (0..1.min(hops)).flat_map(move |j| {
            (0..segments)
                .filter(move |&s| j + 1 + lb(s, goal) < hops)
                .map(move |s| (path[j], s, Landing))
        });
        Ok(window::refine(graph, takeoffs.chain(landings), budget))
    }
}

/// The fewest slack evaluations a window pass may spend, whatever the uniform rounds cost.
const WINDOW_MIN_BUDGET: u64 = 100_000;

/// Evaluations of the look for take-off windows toward the goal after a uniform round without
/// a path: about 400 segments' searches.
const GOAL_WINDOW_BUDGET: u64 = 20_000;

/// The window searches of take-offs toward the goal from every segment holding a node the
/// start reaches (`reached`, by node).
fn toward_goal(
    graph: &HopGraph<'_>,
    reached: &[bool],
) -> impl Iterator<Item = (usize, usize, window::Moving)> + use<> {
    let goal = graph.goal();
    segments_holding(graph, reached)
        .into_iter()
        .enumerate()
        .filter(|(_, holds)| holds[1])
        .map(move |(s, _)| (goal, s, window::Moving::Takeoff))
}

/// Per segment: whether it holds a node the start does not reach, and whether it holds one
/// it reaches (`reached`, by node).
fn segments_holding(graph: &HopGraph<'_>, reached: &[bool]) -> Vec<[bool; 2]> {
    let mut holds = vec![[false; 2]; graph.chain().segments().len()];
    for (n, &r) in graph.nodes().iter().zip(reached) {
        for segment in n.segments() {
            if let Some(slot) = holds.get_mut(segment) {
                slot[usize::from(r)] = true;
            }
        }
    }
    holds
}

/// What every resolution of [`plan`] works from: the prepared chain, the options, where start
/// and goal are, and what holds at any resolution.
struct Setup<'c> {
    chain: &'c Chain,
    options: &'c Options,
    prepared: ChainLimits<'c>,
    start_place: ChainPlace,
    goal_place: ChainPlace,
    /// The start and the goal as located on the chain.
    start: Point2,
    goal: Point2,
    lower_bound_hops: u64,
    /// Rounds look for fewer hops than this at most: the scenario's bound, or a path known.
    cap: Option<u64>,
    proof: Option<Proof>,
}

impl<'c> Setup<'c> {
    fn new(
        chain: &'c Chain,
        start: Point2,
        goal: Point2,
        options: &'c Options,
    ) -> Result<Self, PlanError> {
        let length = options.tolerances.length_m;
        if let Some((index, w)) =
            chain.vertices().windows(2).enumerate().find(|(_, w)| !(w[1].x - w[0].x > length))
        {
            return Err(PlanError::VerticesTooClose {
                index,
                gap_m: w[1].x - w[0].x,
                tolerance_m: length,
            });
        }
        let tol = options.on_chain_tolerance_m;
        let start_place = chain.locate(start, tol).map_err(PlanError::Start)?;
        let goal_place = chain.locate(goal, tol).map_err(PlanError::Goal)?;
        let (s, g) = (chain.point(start_place), chain.point(goal_place));
        let prepared = ChainLimits::new(chain, options.tolerances);
        let reach_m = prepared.max_reach_m();
        let lower_bound_hops = hop_lower_bound(s, g, reach_m, &options.tolerances);
        let cap = options.max_hops.map(|m| m.saturating_add(1));
        let proof = prove_infeasible(chain, start_place, goal_place, reach_m, &options.tolerances);
        Ok(Self {
            chain,
            options,
            prepared,
            start_place,
            goal_place,
            start: s,
            goal: g,
            lower_bound_hops,
            cap,
            proof,
        })
    }

    /// The node set of `k` points per segment, with the nodes `extra` besides.
    fn graph_at(&self, k: usize, extra: &[ChainPlace]) -> HopGraph<'c> {
        let (start, goal, split) = (self.start_place, self.goal_place, self.options.split);
        HopGraph::with_limits(&self.prepared, k, extra, start, goal, split)
    }

    fn why(&self, points_per_segment: usize, nodes: usize, stopped_by: Stop) -> Infeasibility {
        match self.proof {
            Some(p) => Infeasibility::Proven(p),
            None => Infeasibility::Resolution { points_per_segment, nodes, stopped_by },
        }
    }

    fn finish(&self, k: usize, outcome: Outcome, rounds: Vec<Round>) -> Plan {
        Plan {
            start: self.start,
            goal: self.goal,
            points_per_segment: k,
            split: self.options.split,
            outcome,
            rounds,
            lower_bound_hops: self.lower_bound_hops,
            risk: None,
        }
    }

    /// The plan of [`Resolution::Fixed`]: one round at `k`.
    fn fixed(&self, k: usize) -> Result<Plan, PlanError> {
        let nodes = node_count(self.chain, k);
        if nodes > self.options.max_nodes {
            return Err(PlanError::TooManyNodes {
                points_per_segment: k,
                nodes,
                max_nodes: self.options.max_nodes,
            });
        }
        let graph = self.graph_at(k, &[]);
        let n = graph.nodes().len();
        let r = search_round(&graph, self.why(k, n, Stop::FixedResolution), 0, self.cap)?;
        Ok(self.finish(k, r.outcome, vec![r.round]))
    }
}

/// The first round with the fewest hops, while none has a path the finest.
struct Best {
    k: usize,
    outcome: Outcome,
    hops: Option<u64>,
    /// The points of its path.
    path: Vec<Point2>,
}

/// The automatic resolution ([`Resolution::Auto`]) under way: uniform rounds of k points per
/// segment, each with its look for take-off windows toward the goal, then window passes.
///
/// Each round's reason for no path names this node set; the plan's own, set at the end,
/// names the finest one and what stopped the search.
struct Auto<'s, 'c> {
    setup: &'s Setup<'c>,
    patience: usize,
    max_rounds: usize,
    max_pairs: usize,
    k: usize,
    median_m: f64,
    rounds: Vec<Round>,
    /// The first round with the fewest hops, while none has a path the finest: its k, outcome
    /// and the points of its path. Once a path of H hops is known, later node sets contain its
    /// nodes, so their rounds look only for paths of fewer than H hops.
    best: Option<Best>,
    stale: usize,
    /// With no path yet: the points of the previous round's nodes (sorted) with whether the
    /// start reached each, and the rounds in a row that reached none of them anew.
    previous_reach: Vec<((u64, u64), bool)>,
    stagnant: usize,
    /// Take-off windows toward the goal found while no round had a path: every later node set
    /// holds them, so node sets still nest.
    goal_windows: Vec<ChainPlace>,
    uniform_rounds: usize,
    /// Whether any uniform round found a path.
    uniform_path: bool,
}

impl<'s, 'c> Auto<'s, 'c> {
    fn new(setup: &'s Setup<'c>, patience: usize, max_rounds: usize, max_pairs: usize) -> Self {
        let (chain, max_nodes) = (setup.chain, setup.options.max_nodes);
        let mut k = initial_points_per_segment(chain);
        while k > 0
            && !(node_count(chain, k) <= max_nodes && pairs_along_segments(chain, k) <= max_pairs)
        {
            k /= 2;
        }
        Self {
            setup,
            patience,
            max_rounds,
            max_pairs,
            k,
            median_m: median_segment_m(chain),
            rounds: Vec::new(),
            best: None,
            stale: 0,
            previous_reach: Vec::new(),
            stagnant: 0,
            goal_windows: Vec::new(),
            uniform_rounds: 0,
            uniform_path: false,
        }
    }

    /// Hops of the best path known.
    fn known(&self) -> Option<u64> {
        self.best.as_ref().and_then(|b| b.hops)
    }

    fn fewer_than(&self) -> Option<u64> {
        self.known().or(self.setup.cap)
    }

    /// Whether nodes are as close as `no_progress` asks.
    fn fine(&self) -> bool {
        self.median_m / (self.k + 1) as f64 <= NO_PROGRESS_SPACING_M
    }

    /// Takes `r` as the best when it has fewer hops than the best known (or none is known).
    fn consider(&mut self, r: &RoundResult) -> bool {
        let improved = match self.known() {
            Some(h) => r.round.hops.is_some_and(|f| f < h),
            None => true,
        };
        if improved {
            self.best = Some(Best {
                k: self.k,
                outcome: r.outcome.clone(),
                hops: r.round.hops,
                path: r.path.clone(),
            });
        }
        improved
    }

    /// The uniform rounds, until one of the limits stops them: what stopped them and the last
    /// round's search.
    fn uniform(&mut self) -> Result<(Stop, RoundResult), PlanError> {
        loop {
            let r = self.uniform_round()?;
            if let Some(stop) = self.stop().or_else(|| self.advance()) {
                return Ok((stop, r));
            }
        }
    }

    /// One uniform round at k (with the goal windows found so far), and the look for take-off
    /// windows toward the goal when it has no path.
    fn uniform_round(&mut self) -> Result<RoundResult, PlanError> {
        let (setup, k) = (self.setup, self.k);
        let graph = setup.graph_at(k, &self.goal_windows);
        let mut r = search_round(
            &graph,
            setup.why(k, graph.nodes().len(), Stop::Proven),
            0,
            self.fewer_than(),
        )?;
        // With no uniform path yet: whether this node set's search reached a node of the one
        // before it anew (from this search, before any window toward the goal is added).
        if !self.uniform_path && r.path.is_empty() {
            let reach = reach_by_point(&graph, &r.reached);
            let gained = reach.iter().any(|(p, on)| {
                *on && self
                    .previous_reach
                    .binary_search_by(|(q, _)| q.cmp(p))
                    .is_ok_and(|i| !self.previous_reach[i].1)
            });
            if !self.previous_reach.is_empty() && !gained {
                self.stagnant += 1;
            } else {
                self.stagnant = 0;
            }
            self.previous_reach = reach;
        }
        // Whether this round's path came from its goal windows.
        let mut by_window = false;
        if self.known().is_none() && r.path.is_empty() && setup.proof.is_none() {
            (r, by_window) = self.toward_goal_round(&graph, r)?;
        }
        self.rounds.push(r.round);
        let bounded = self.known().is_some();
        let fine = self.fine();
        if self.consider(&r) {
            self.stale = 0;
            self.uniform_path |= !by_window && !r.path.is_empty();
        } else if bounded && (self.uniform_path || fine) {
            // Only a round that knows a path and found none shorter counts toward the
            // patience; while that path came through a window toward the goal, only once
            // nodes are as close as `no_progress` asks: coarser uniform rounds that find no
            // path still miss the ones a finer round finds, with fewer hops than the window's.
            self.stale += 1;
        }
        Ok(r)
    }

    /// The goal-window attempt after the uniform search `r` on `graph` found no path: the
    /// search on the node set with the take-off windows toward the goal added, and whether it
    /// found a path; `r` itself (and `false`) when they add no node or too many.
    fn toward_goal_round(
        &mut self,
        graph: &HopGraph<'_>,
        r: RoundResult,
    ) -> Result<(RoundResult, bool), PlanError> {
        // No path yet: a window toward the goal from where the start reaches may be all
        // that is missing, and finer uniform rounds would step over it for many rounds.
        let setup = self.setup;
        let found = window::refine(graph, toward_goal(graph, &r.reached), GOAL_WINDOW_BUDGET);
        let before = graph.nodes().len();
        let mut with = self.goal_windows.clone();
        with.extend(found.places);
        let finer = setup.graph_at(self.k, &with);
        if finer.nodes().len() > before && finer.nodes().len() <= setup.options.max_nodes {
            self.rounds.push(r.round);
            self.goal_windows = with;
            let why = setup.why(self.k, finer.nodes().len(), Stop::Proven);
            let r = search_round(&finer, why, found.solves, setup.cap)?;
            let by_window = !r.path.is_empty();
            return Ok((r, by_window));
        }
        Ok((r, false))
    }

    /// What stops the uniform rounds after the one just done, if anything does.
    fn stop(&self) -> Option<Stop> {
        if self.setup.proof.is_some() {
            return Some(Stop::Proven);
        }
        if !self.uniform_path && self.stagnant >= NO_PROGRESS_ROUNDS && self.fine() {
            return Some(Stop::NoProgress);
        }
        if let Some(h) = self.known() {
            if h <= self.setup.lower_bound_hops {
                return Some(Stop::LowerBound);
            }
            if self.stale >= self.patience {
                return Some(Stop::Patience);
            }
        }
        None
    }

    /// Moves on to the next k, 2k + 1; the limit that keeps it from, if one does.
    fn advance(&mut self) -> Option<Stop> {
        let (chain, max_nodes) = (self.setup.chain, self.setup.options.max_nodes);
        let next = 2 * self.k + 1;
        self.uniform_rounds += 1;
        if self.uniform_rounds >= self.max_rounds {
            return Some(Stop::MaxRounds(self.max_rounds));
        }
        if node_count(chain, next) > max_nodes {
            return Some(Stop::MaxNodes(max_nodes));
        }
        if pairs_along_segments(chain, next) > self.max_pairs {
            return Some(Stop::MaxPairsAlongSegments(self.max_pairs));
        }
        self.k = next;
        None
    }

    /// Window passes on the finest uniform node set, each from the search before it
    /// (`latest`, the last uniform round's first): what stopped them (`stopped_by`, the
    /// uniform rounds' reason, when the first pass finds nothing) and the last search.
    fn window_passes(
        &mut self,
        stopped_by: Stop,
        mut latest: RoundResult,
    ) -> Result<(Stop, RoundResult), PlanError> {
        let mut extra: Vec<ChainPlace> = std::mem::take(&mut self.goal_windows);
        for pass in 0..MAX_WINDOW_PASSES {
            if let ControlFlow::Break(stop) = self.window_pass(pass, &mut extra, &mut latest)? {
                return Ok((stop.unwrap_or(stopped_by), latest));
            }
        }
        Ok((Stop::WindowPasses(MAX_WINDOW_PASSES), latest))
    }

    /// Window pass `pass` on the node set of k and `extra`, from the search `latest`; it adds
    /// the windows it finds to `extra` and sets `latest` to its search. Breaks with what ends
    /// the passes (`None`: the reason standing).
    fn window_pass(
        &mut self,
        pass: usize,
        extra: &mut Vec<ChainPlace>,
        latest: &mut RoundResult,
    ) -> Result<ControlFlow<Option<Stop>>, PlanError> {
        let (setup, k) = (self.setup, self.k);
        let max_nodes = setup.options.max_nodes;
        let graph = setup.graph_at(k, extra);
        let best_path = self.best.as_ref().map_or(&[][..], |b| &b.path[..]);
        // A pass may cost as much as the finest uniform round, at least 100 000
        // evaluations, at most the pair budget: refinement stays within a small multiple of
        // the uniform rounds' work.
        let budget = latest.round.edges_evaluated.max(WINDOW_MIN_BUDGET).min(self.max_pairs as u64);
        let found = refine_windows(&graph, latest, best_path, budget)?;
        if found.places.is_empty() {
            // A pass that finds no window is a round of its own: the same node set, and
            // the evaluations it spent.
            let edges_evaluated = found.solves;
            self.rounds.push(Round { window_nodes: extra.len(), edges_evaluated, ..latest.round });
            // A first pass that finds nothing leaves the uniform rounds' reason standing.
            return Ok(ControlFlow::Break(if found.out_of_budget {
                Some(Stop::WindowBudget(budget))
            } else {
                (pass > 0).then_some(Stop::NoWindows)
            }));
        }
        if graph.nodes().len() + found.places.len() > max_nodes {
            return Ok(ControlFlow::Break(Some(Stop::MaxNodes(max_nodes))));
        }
        let before = graph.nodes().len();
        extra.extend(found.places);
        let graph = setup.graph_at(k, extra);
        if graph.nodes().len() == before {
            // Every window found is a node already (found again by an earlier pass, or at
            // a node of the grid): a search on the same node set would find what the last
            // one did.
            let edges_evaluated = found.solves;
            self.rounds.push(Round { window_nodes: extra.len(), edges_evaluated, ..latest.round });
            return Ok(ControlFlow::Break((pass > 0).then_some(Stop::NoWindows)));
        }
        let why = setup.why(k, graph.nodes().len(), Stop::Proven);
        let r = search_round(&graph, why, found.solves, self.fewer_than())?;
        self.rounds.push(r.round);
        let improved = self.consider(&r);
        *latest = r;
        if let Some(h) = self.known() {
            if h <= setup.lower_bound_hops {
                return Ok(ControlFlow::Break(Some(Stop::LowerBound)));
            }
            if !improved {
                return Ok(ControlFlow::Break(Some(Stop::Patience)));
            }
        }
        Ok(ControlFlow::Continue(()))
    }

    /// The plan of the best round, its reason for no path naming the finest node set and
    /// what stopped the search (`stopped_by`; `latest`, the last search).
    fn into_plan(self, stopped_by: Stop, latest: &RoundResult) -> Result<Plan, PlanError> {
        let Some(Best { k: best_k, outcome, .. }) = self.best else {
            return Err(PlanError::Inconsistent(Inconsistency::NoRound));
        };
        let outcome = match outcome {
            Outcome::Infeasible(mut u) => {
                let finest =
                    self.rounds.iter().max_by_key(|r| r.nodes).copied().unwrap_or(latest.round);
                u.why = self.setup.why(finest.points_per_segment, finest.nodes, stopped_by);
                Outcome::Infeasible(u)
            }
            other @ (Outcome::Feasible(_) | Outcome::Unsafe(_)) => other,
        };
        Ok(self.setup.finish(best_k, outcome, self.rounds))
    }
}

/// Most refinement passes of the automatic resolution after the uniform rounds.
const MAX_WINDOW_PASSES: usize = 6;

/// Plans from `start` to `goal` (Algorithms 3 and 4): the node path with the fewest hops,
/// then the least sum of take-off speeds (each run of hops along a segment costed as it is
/// split), at the resolution of `options`.
///
/// With [`Resolution::Auto`], k starts at [`initial_points_per_segment`] and k + 1 doubles
/// (so every node set contains the previous one and the hop count never rises). A round
/// that finds no path never counts toward `patience`: refinement goes on while no path is
/// found, up to the limits (rounds, nodes, pairs along segments). Then, unless the plan is
/// proven infeasible or already has [`Plan::lower_bound_hops`] hops, window passes add nodes
/// inside the narrow take-off and landing windows (module `window`): toward every node the
/// start does not reach and from every node it does when there is no path, toward the goal
/// and from the start when there is one. The plan of the first node set with the fewest hops is returned.
///
/// # Errors
/// [`PlanError`] when the start or goal is off the chain or a fixed k has too many nodes;
/// [`PlanError::Inconsistent`] on a bug.
pub fn plan(
    chain: &Chain,
    start: Point2,
    goal: Point2,
    options: &Options,
) -> Result<Plan, PlanError> {
    let setup = Setup::new(chain, start, goal, options)?;
    let (patience, max_rounds, max_pairs) = match options.resolution {
        Resolution::Fixed(k) => return setup.fixed(k),
        Resolution::Auto { patience, max_rounds, max_pairs_along_segments } => {
            (patience.max(1), max_rounds, max_pairs_along_segments)
        }
    };
    let mut auto = Auto::new(&setup, patience, max_rounds, max_pairs);
    let (mut stopped_by, mut latest) = auto.uniform()?;
    if !matches!(stopped_by, Stop::Proven | Stop::LowerBound) {
        (stopped_by, latest) = auto.window_passes(stopped_by, latest)?;
    }
    auto.into_plan(stopped_by, &latest)
}

#[cfg(test)]
mod tests {
    use saltus_geom::{Cone, HopLimits, Point2};

    use super::{AlongIntervalError, along_interval};
    use crate::hop::{self, PreparedLimits};

    #[test]
    fn a_hop_along_a_segment_past_its_longest_range_is_a_typed_inconsistency() {
        let deg = f64::to_radians;
        let limits = HopLimits {
            takeoff: Cone::new(deg(60.0), deg(90.0)).unwrap(),
            max_takeoff_speed: 10.0,
            landing: Cone::new(deg(-90.0), deg(-60.0)).unwrap(),
            max_landing_speed: 10.0,
        };
        let prepared = PreparedLimits::new(limits);
        let (a, b) = (Point2::new(0.0, 0.0), Point2::new(76.0, 0.0));
        let tol = crate::Tolerances::default();
        let hops = hop::along_segment(a, b, &prepared, 3.711, &tol).unwrap();
        let each = along_interval(&hops, 76.0 / f64::from(hops.hops), &limits, 3.711).unwrap();
        assert!(each.lower.tan <= hops.tan_takeoff && hops.tan_takeoff <= each.upper.tan);
        let past = along_interval(&hops, 2.0 * hops.max_hop_range_m, &limits, 3.711);
        assert!(matches!(past, Err(AlongIntervalError::Speed(_))), "{past:?}");
    }
}
