//! Path generation (Algorithm 4) and the resolution search: from a chain, a start and a goal
//! to a [`Plan`] of hops with their angles, speeds, binding constraints and margins.

use std::f64::consts::{PI, TAU};

use saltus_geom::{Chain, ChainPlace, Direction, HopLimits, OffChain, Point2};

use crate::graph::{EdgeKind, HopGraph, Search, SearchStats, to_frame};
use crate::hop::{AngleInterval, Constraint};
use crate::{Options, Resolution, Split, Tolerances};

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
}

/// The answer: a path or why there is none.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A path: its hops from start to goal (none when they coincide).
    Feasible(Vec<Hop>),
    /// No path.
    Infeasible(Unreachable),
}

/// One resolution tried.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Round {
    /// Points per segment k.
    pub points_per_segment: usize,
    /// Nodes of the graph.
    pub nodes: usize,
    /// Hops of the best path, `None` when there was none.
    pub hops: Option<u64>,
    /// Edges evaluated by the search.
    pub edges_evaluated: u64,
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
}

impl Plan {
    /// The hops, empty when infeasible.
    #[must_use]
    pub fn hops(&self) -> &[Hop] {
        match &self.outcome {
            Outcome::Feasible(h) => h,
            Outcome::Infeasible(_) => &[],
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

/// The hop that takes off from `t` toward `l` (forward frame) at `theta` with speed `v`,
/// described in the global frame with its margins.
struct HopSpec<'a> {
    direction: Direction,
    t: Point2,
    l: Point2,
    theta: f64,
    v: f64,
    takeoff: (usize, &'a HopLimits),
    landing: (usize, &'a HopLimits),
    interval: AngleInterval,
}

fn describe(
    spec: &HopSpec<'_>,
    gravity: f64,
    clearance: f64,
    obstacles: impl Iterator<Item = Point2>,
    tol: &Tolerances,
) -> Hop {
    let (s, c) = spec.theta.sin_cos();
    let (vx, vz0) = (spec.v * c, spec.v * s);
    let dx = spec.l.x - spec.t.x;
    let flight_time_s = dx / vx;
    let vz = vz0 - gravity * flight_time_s;
    let landing_angle = vz.atan2(vx);
    let landing_speed = vx.hypot(vz);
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
    let (ts, tl) = spec.takeoff;
    let (ls, ll) = spec.landing;
    let margins = Margins {
        takeoff_cone_rad: tl.takeoff.margin_rad(spec.theta),
        landing_cone_rad: ll.landing.margin_rad(landing_angle),
        takeoff_speed: tl.max_takeoff_speed - spec.v,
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
    Hop {
        direction: spec.direction,
        takeoff: back(spec.t),
        landing: back(spec.l),
        takeoff_angle_rad: from_frame_angle(spec.theta, spec.direction),
        takeoff_speed: spec.v,
        landing_angle_rad: from_frame_angle(landing_angle, spec.direction),
        landing_speed,
        flight_time_s,
        apex: back(apex),
        takeoff_segment: ts,
        landing_segment: ls,
        binding,
        margins,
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
    }
}

/// The hops of the edge from node `a` to node `b` (Algorithm 4).
fn edge_hops(graph: &HopGraph<'_>, a: usize, b: usize) -> Vec<Hop> {
    let chain = graph.chain();
    let Ok(edge) = graph.edge(a, b) else { return Vec::new() };
    let direction = edge.direction;
    let (pa, pb) =
        (to_frame(graph.nodes()[a].point, direction), to_frame(graph.nodes()[b].point, direction));
    let (g, eps, tol) = (chain.gravity(), chain.clearance(), graph.tolerances());
    match edge.kind {
        EdgeKind::Single(solution) => {
            let ts = chain.takeoff_limits(graph.nodes()[a].place, direction).map_or(0, |s| s.0);
            let ls = chain.landing_limits(graph.nodes()[b].place, direction).map_or(0, |s| s.0);
            let (Some(tl), Some(ll)) =
                (graph.frame_limits(ts, direction), graph.frame_limits(ls, direction))
            else {
                return Vec::new();
            };
            let spec = HopSpec {
                direction,
                t: pa,
                l: pb,
                theta: solution.takeoff_angle_rad(),
                v: solution.takeoff_speed,
                takeoff: (ts, &tl.limits),
                landing: (ls, &ll.limits),
                interval: solution.interval,
            };
            vec![describe(&spec, g, eps, graph.between(a, b, direction), tol)]
        }
        EdgeKind::Along { segment, hops } => {
            let Some(limits) = graph.frame_limits(segment, direction) else { return Vec::new() };
            let (ux, uz) = ((pb.x - pa.x) / hops.los.range_m, (pb.z - pa.z) / hops.los.range_m);
            let mut travelled = 0.0;
            let ranges = graph.along_ranges(&hops);
            let last = ranges.len() - 1;
            ranges
                .iter()
                .enumerate()
                .map(|(i, &r)| {
                    let t = Point2::new(pa.x + ux * travelled, pa.z + uz * travelled);
                    travelled += r;
                    // The last hop lands exactly on the edge's end node.
                    let l = if i == last {
                        pb
                    } else {
                        Point2::new(pa.x + ux * travelled, pa.z + uz * travelled)
                    };
                    let spec = HopSpec {
                        direction,
                        t,
                        l,
                        theta: hops.takeoff_angle_rad(),
                        v: hops.los.speed_for(r, hops.tan_takeoff, g),
                        takeoff: (segment, &limits.limits),
                        landing: (segment, &limits.limits),
                        interval: hops.interval,
                    };
                    describe(&spec, g, eps, std::iter::empty(), tol)
                })
                .collect()
        }
    }
}

fn plan_at(
    chain: &Chain,
    k: usize,
    start: ChainPlace,
    goal: ChainPlace,
    options: &Options,
) -> (Outcome, Round) {
    let graph = HopGraph::new(chain, k, start, goal, options.split, options.tolerances);
    let (search, stats): (Search, SearchStats) = graph.search();
    let nodes = graph.nodes();
    let mut round = Round {
        points_per_segment: k,
        nodes: nodes.len(),
        hops: None,
        edges_evaluated: stats.edges_evaluated,
    };
    match search {
        Search::Found { path, cost } => {
            round.hops = Some(cost.hops);
            let hops = path.windows(2).flat_map(|w| edge_hops(&graph, w[0], w[1])).collect();
            (Outcome::Feasible(hops), round)
        }
        Search::Unreachable { reachable } => {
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
            (
                Outcome::Infeasible(Unreachable {
                    nearest: nodes[nearest].point,
                    nearest_place: nodes[nearest].place,
                    distance_to_goal_m: (nodes[nearest].point.x - goal_x).abs(),
                    gap_to: beyond.and_then(|i| nodes.get(i)).map(|n| n.point),
                    reachable_nodes: reachable.len(),
                }),
                round,
            )
        }
    }
}

/// The number of nodes a resolution makes (before merging coincident places).
#[must_use]
pub fn node_count(chain: &Chain, k: usize) -> usize {
    chain.vertices().len() + chain.segments().len().saturating_mul(k) + 2
}

/// Node pairs on common segments at resolution `k`: segments x (k + 2)^2.
#[must_use]
pub fn pairs_along_segments(chain: &Chain, k: usize) -> usize {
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

/// Plans from `start` to `goal` (Algorithms 3 and 4): the path with the fewest hops, then the
/// least sum of take-off speeds, at the resolution of `options`.
///
/// With [`Resolution::Auto`], k starts at [`initial_points_per_segment`] and k + 1 doubles
/// (so every node set contains the previous one and the hop count never rises) until the hop
/// count has not fallen for `patience` rounds in a row or a limit is reached (rounds, nodes,
/// pairs along segments); the plan of the first k with the fewest hops is returned (the
/// start's k when none is feasible: its reason is the coarsest).
///
/// # Errors
/// [`PlanError`] when the start or goal is off the chain or a fixed k has too many nodes.
pub fn plan(
    chain: &Chain,
    start: Point2,
    goal: Point2,
    options: &Options,
) -> Result<Plan, PlanError> {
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
    let finish = |k, outcome, rounds| Plan {
        start: chain.point(start_place),
        goal: chain.point(goal_place),
        points_per_segment: k,
        split: options.split,
        outcome,
        rounds,
    };
    match options.resolution {
        Resolution::Fixed(k) => {
            let nodes = node_count(chain, k);
            if nodes > options.max_nodes {
                return Err(PlanError::TooManyNodes {
                    points_per_segment: k,
                    nodes,
                    max_nodes: options.max_nodes,
                });
            }
            let (outcome, round) = plan_at(chain, k, start_place, goal_place, options);
            Ok(finish(k, outcome, vec![round]))
        }
        Resolution::Auto { patience, max_rounds, max_pairs_along_segments } => {
            let within = |k: usize| {
                node_count(chain, k) <= options.max_nodes
                    && pairs_along_segments(chain, k) <= max_pairs_along_segments
            };
            let mut k = initial_points_per_segment(chain);
            while k > 0 && !within(k) {
                k /= 2;
            }
            let (outcome, round) = plan_at(chain, k, start_place, goal_place, options);
            let mut rounds = vec![round];
            let mut kept = (k, outcome);
            let mut best_hops = round.hops;
            let mut stale = 0;
            loop {
                let next = 2 * k + 1;
                if rounds.len() >= max_rounds || !within(next) {
                    break;
                }
                k = next;
                let (outcome, round) = plan_at(chain, k, start_place, goal_place, options);
                rounds.push(round);
                let fewer = match (round.hops, best_hops) {
                    (Some(h), Some(b)) => h < b,
                    (Some(_), None) => true,
                    (None, _) => false,
                };
                if fewer {
                    kept = (k, outcome);
                    best_hops = round.hops;
                    stale = 0;
                } else {
                    stale += 1;
                    if stale >= patience.max(1) {
                        break;
                    }
                }
            }
            let (k, outcome) = kept;
            Ok(finish(k, outcome, rounds))
        }
    }
}
