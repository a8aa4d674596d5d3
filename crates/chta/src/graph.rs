//! The hop graph of Algorithms 2-3: nodes on the chain, edges weighted by hop count, and an
//! A* search with the lexicographic cost (hops, then the sum of take-off speeds) where the
//! paper runs a Dijkstra; the same answer.
//!
//! Edges are evaluated lazily, when the search settles their tail, and only toward nodes
//! that a hop can reach: a single hop covers at most max(vt^2, vl^2) / g horizontally
//! (a hop leaving at v_t and landing at v_l covers at most v_t v_l / g, with vt and vl the
//! largest bounds of any segment), and beyond that only nodes on a common
//! segment (hops along it) remain. Both prunings are exact: the search returns the same
//! answer as the full graph.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::Arc;

use saltus_geom::{Chain, ChainPlace, Direction, HopEnd, Point2};

use crate::hop::{self, HopSolution, Infeasible, PreparedLimits, SegmentHops};
use crate::{Split, Tolerances};

/// Grid points on a segment stay at least this many length tolerances apart in x.
pub const MIN_NODE_SPACING: f64 = 10.0;

/// Which end of the mission a place is, while the nodes are built.
#[derive(Clone, Copy, PartialEq, Eq)]
enum End {
    None,
    Start,
    Goal,
}

/// A node of the graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Where it is on the chain.
    pub place: ChainPlace,
    /// Its coordinates, m.
    pub point: Point2,
    first_segment: usize,
    last_segment: usize,
    /// Vertices with index below this lie at or left of the node (within the tolerance).
    vertices_through: usize,
    /// Vertices with index below this lie strictly left of the node.
    vertices_before: usize,
}

impl Node {
    /// Whether the node lies on segment `segment` (inside it or at one of its vertices).
    pub(crate) fn on_segment(&self, segment: usize) -> bool {
        self.segments().contains(&segment)
    }

    /// The segments the node lies on (inside one, or at a vertex the ones on either side).
    pub(crate) fn segments(&self) -> std::ops::RangeInclusive<usize> {
        self.first_segment..=self.last_segment
    }
}

/// How an edge travels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeKind {
    /// One hop between points on different segments.
    Single(HopSolution),
    /// Hops along one segment.
    Along {
        /// The segment.
        segment: usize,
        /// Its solution.
        hops: SegmentHops,
    },
}

/// An edge of the graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// Forward or reverse.
    pub direction: Direction,
    /// Number of hops.
    pub hops: u32,
    /// Sum of the take-off speeds of those hops, m/s.
    pub speed_sum: f64,
    /// How.
    pub kind: EdgeKind,
}

/// Edges along one segment (and direction) that could not be printed before every edge
/// along it takes one hop more, and those set aside are tried again: on a nearly vertical
/// wall the fewest hops of almost every edge sit so near the longest hop, where the take-off
/// interval closes on one angle, that none prints, and setting them aside one by one would
/// search again for each. One hop more makes each hop shorter, with room for its angle.
const UNPRINTABLE_ALONG_A_SEGMENT: u32 = 3;

/// A segment and a direction along it.
type Along = (usize, Direction);

/// How the edges a plan could not print are changed for its next search.
#[derive(Clone, Debug, Default)]
pub(crate) struct Reprints {
    /// Edges (from, to) the search takes no more, with the segment and direction of each
    /// along one.
    set_aside: Vec<((usize, usize), Option<Along>)>,
    /// (segment, direction): edges along it set aside since its last change, and the hops
    /// more than its fewest every edge along it takes.
    segments: Vec<(Along, (u32, u32))>,
}

impl Reprints {
    fn is_set_aside(&self, u: usize, v: usize) -> bool {
        self.set_aside.iter().any(|(edge, _)| *edge == (u, v))
    }

    fn more_hops(&self, segment: usize, direction: Direction) -> u32 {
        self.segments.iter().find(|(key, _)| *key == (segment, direction)).map_or(0, |s| s.1.1)
    }

    /// Records that a hop of the edge from node `a` to node `b`, as changed so far, could not
    /// be printed: it is set aside, and once [`UNPRINTABLE_ALONG_A_SEGMENT`] edges along one
    /// segment are, every edge along it takes one hop more and they are tried again.
    pub(crate) fn unprintable(&mut self, graph: &HopGraph<'_>, a: usize, b: usize) {
        let along = match graph.edge(a, b) {
            Ok(Edge { direction, kind: EdgeKind::Along { segment, .. }, .. }) => {
                Some((segment, direction))
            }
            _ => None,
        };
        let Some(key) = along else {
            self.set_aside.push(((a, b), None));
            return;
        };
        let at = match self.segments.iter().position(|(k, _)| *k == key) {
            Some(at) => at,
            None => {
                self.segments.push((key, (0, 0)));
                self.segments.len() - 1
            }
        };
        let (failed, more) = &mut self.segments[at].1;
        *failed += 1;
        if *failed < UNPRINTABLE_ALONG_A_SEGMENT {
            self.set_aside.push(((a, b), along));
        } else {
            *failed = 0;
            *more += 1;
            self.set_aside.retain(|(_, k)| *k != along);
        }
    }
}

/// Lexicographic path cost: hops first, then the sum of take-off speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    /// Hops.
    pub hops: u64,
    /// Sum of take-off speeds, m/s.
    pub speed_sum: f64,
}

impl Cost {
    fn cmp_total(&self, other: &Self) -> Ordering {
        self.hops.cmp(&other.hops).then(self.speed_sum.total_cmp(&other.speed_sum))
    }
}

/// A queued node by its key: (hops, then speed bits, then node index), compared as integers
/// in reverse, as `BinaryHeap` is a max-heap. A speed sum is a sum of positive speeds from
/// +0.0, never negative nor NaN, so its bits order as the speeds do.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Queued(std::cmp::Reverse<(u64, u64, usize)>);

impl Queued {
    fn new(key: Cost, node: usize) -> Self {
        Self(std::cmp::Reverse((key.hops, key.speed_sum.to_bits(), node)))
    }

    fn node(self) -> usize {
        self.0.0.2
    }
}

/// The limits of one segment in the frame of each direction (reverse ones mirrored x -> -x).
#[derive(Clone, Copy, Debug)]
struct FrameLimits([Option<PreparedLimits>; 2]);

/// What the graphs of one chain share at every resolution: its segments' limits prepared in
/// both frames (four tangents each), the reach of a hop from each, and the longest reach. A
/// plan builds it once for all its rounds and window passes.
#[derive(Clone, Debug)]
pub(crate) struct ChainLimits<'c> {
    chain: &'c Chain,
    limits: Arc<[FrameLimits]>,
    /// Per segment and direction, the reach of a single hop taking off with its limits
    /// ([`PreparedLimits::takeoff_reach_m`] at the chain's largest landing speed, padded by the
    /// length tolerance), m; 0 without limits.
    reach_m: Arc<[[f64; 2]]>,
    /// Per segment, (horizontal extent, length), m.
    extents_m: Vec<(f64, f64)>,
    max_reach_m: f64,
    tol: Tolerances,
}

impl<'c> ChainLimits<'c> {
    pub(crate) fn new(chain: &'c Chain, tol: Tolerances) -> Self {
        let limits: Arc<[FrameLimits]> = chain
            .segments()
            .iter()
            .map(|s| {
                FrameLimits([
                    Some(PreparedLimits::new(s.forward)),
                    s.reverse.map(|r| PreparedLimits::new(r.mirrored_x())),
                ])
            })
            .collect();
        let max_landing = |d: Direction| {
            chain
                .segments()
                .iter()
                .filter_map(|s| s.get(d))
                .map(|l| l.max_landing_speed)
                .fold(0.0, f64::max)
        };
        let extents_m =
            chain.vertices().windows(2).map(|w| (w[1].x - w[0].x, w[1].distance(w[0]))).collect();
        let max_landing_speed = [max_landing(Direction::Forward), max_landing(Direction::Reverse)];
        let drop_m = height_range_m(chain);
        let reach_m = limits
            .iter()
            .map(|l| {
                [Direction::Forward, Direction::Reverse].map(|d| {
                    l.0[slot(d)].as_ref().map_or(0.0, |p| {
                        let vt = p.limits.max_takeoff_speed;
                        let vl = max_landing_speed[slot(d)].min(fastest_landing(chain, vt, drop_m));
                        p.takeoff_reach_m(vl, chain.gravity()) + tol.length_m
                    })
                })
            })
            .collect();
        Self { chain, limits, reach_m, extents_m, max_reach_m: max_reach_m(chain, &tol), tol }
    }

    /// [`max_reach_m`] of the chain.
    pub(crate) fn max_reach_m(&self) -> f64 {
        self.max_reach_m
    }
}

fn slot(direction: Direction) -> usize {
    match direction {
        Direction::Forward => 0,
        Direction::Reverse => 1,
    }
}

/// A point in the frame of `direction`: reverse hops are solved mirrored.
pub(crate) fn to_frame(p: Point2, direction: Direction) -> Point2 {
    match direction {
        Direction::Forward => p,
        Direction::Reverse => p.mirrored_x(),
    }
}

/// The horizontal reach of the longest hop any limits of `chain` allow, m: the bound of the
/// search's hops still needed, of the lower bound and of the proofs, max(vt, vl)^2 / g with
/// vt the largest take-off bound and vl the largest landing bound of any segment and
/// direction (a hop takes off under one segment's limits and lands under another's), vl no
/// more than the fall allows; padded by the length tolerance. A hop leaving at v_t and landing
/// at v_l covers at most v_t v_l / g, below this. Each node's scan stops at its own, shorter
/// reach ([`PreparedLimits::takeoff_reach_m`]).
#[must_use]
pub(crate) fn max_reach_m(chain: &Chain, tol: &Tolerances) -> f64 {
    let drop_m = height_range_m(chain);
    let limits = || chain.segments().iter().flat_map(|s| [Some(s.forward), s.reverse]).flatten();
    let vt = limits().map(|l| l.max_takeoff_speed).fold(0.0, f64::max);
    let vl = limits().map(|l| l.max_landing_speed).fold(0.0, f64::max);
    let v = vt.max(vl.min(fastest_landing(chain, vt, drop_m)));
    v * v / chain.gravity() * (1.0 + 1e-12) + tol.length_m
}

/// The chain's height range, max z - min z over its vertices, m: the farthest any hop from a
/// point of it to another can fall.
fn height_range_m(chain: &Chain) -> f64 {
    let (lo, hi) = chain
        .vertices()
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v.z), hi.max(v.z)));
    hi - lo
}

/// The fastest a hop taking off at no more than `max_takeoff_speed` can land on `chain`,
/// whatever its landing bound allows: it falls at most `drop_m`, so
/// v_l^2 <= v_t^2 + 2 g drop, padded by a relative 1e-9 for rounding. A bound of 2e9 m/s
/// (`tools/fuzz`, seed 92) made every node of a 13 201-node graph within reach of every
/// other.
fn fastest_landing(chain: &Chain, max_takeoff_speed: f64, drop_m: f64) -> f64 {
    let vt = max_takeoff_speed;
    (vt * vt + 2.0 * chain.gravity() * drop_m).sqrt() * (1.0 + 1e-9)
}

/// The upper convex hull of `points`, given in increasing x.
pub(crate) fn upper_hull(points: impl IntoIterator<Item = Point2>) -> Vec<Point2> {
    let mut hull = Vec::new();
    for p in points {
        push_upper_hull(&mut hull, p);
    }
    hull
}

/// Appends `p` (at larger x than every point of `hull`) to an upper convex hull, dropping
/// the points that fall on or under it.
fn push_upper_hull(hull: &mut Vec<Point2>, p: Point2) {
    while let [.., o, a] = hull[..] {
        let cross = (a.x - o.x) * (p.z - o.z) - (a.z - o.z) * (p.x - o.x);
        if cross < 0.0 {
            break;
        }
        hull.pop();
    }
    hull.push(p);
}

/// The upper hull of the chain vertices strictly between a node and a candidate, in the hop's
/// frame (x increasing away from the node), grown as the candidate moves away from the node
/// and only as far as the candidates whose edges are evaluated.
struct Between<'a> {
    vertices: &'a [Point2],
    direction: Direction,
    /// The next vertex to add: forward, the first not yet added; reverse, one past the last
    /// not yet added.
    next: usize,
    hull: Vec<Point2>,
}

impl<'a> Between<'a> {
    fn new(vertices: &'a [Point2], node: &Node, direction: Direction) -> Self {
        let next = match direction {
            Direction::Forward => node.vertices_through,
            Direction::Reverse => node.vertices_before,
        };
        Self { vertices, direction, next, hull: Vec::new() }
    }

    /// The hull of the vertices strictly between the node and `candidate`.
    fn through(&mut self, candidate: &Node) -> &[Point2] {
        match self.direction {
            Direction::Forward => {
                while self.next < candidate.vertices_before {
                    push_upper_hull(&mut self.hull, self.vertices[self.next]);
                    self.next += 1;
                }
            }
            Direction::Reverse => {
                while self.next > candidate.vertices_through {
                    self.next -= 1;
                    push_upper_hull(&mut self.hull, self.vertices[self.next].mirrored_x());
                }
            }
        }
        &self.hull
    }

    /// [`Between::through`] when iterated, not before: an edge stopped before its clearance
    /// is solved grows no hull.
    fn lazily<'b>(&'b mut self, candidate: &'b Node) -> LazyHull<'b, 'a> {
        LazyHull { between: self, candidate }
    }
}

/// The hull [`Between::lazily`] grows once iterated.
struct LazyHull<'b, 'a> {
    between: &'b mut Between<'a>,
    candidate: &'b Node,
}

impl<'b> IntoIterator for LazyHull<'b, '_> {
    type Item = Point2;
    type IntoIter = std::iter::Copied<std::slice::Iter<'b, Point2>>;

    fn into_iter(self) -> Self::IntoIter {
        self.between.through(self.candidate).iter().copied()
    }
}

/// The nodes a search may still take as candidates, by index: a closed node is passed over in
/// runs, not visited again (a forest toward each end of the chain, with path halving).
struct Open {
    /// Leads from `i` to the first open node at or after it; `n`, past the last node, is open.
    ahead: Vec<usize>,
    /// Leads from `i` to one past the last open node before it; 0 when there is none.
    behind: Vec<usize>,
}

impl Open {
    fn new(n: usize) -> Self {
        Self { ahead: (0..=n).collect(), behind: (0..=n).collect() }
    }

    /// The first open node at or after `i` (`n` when none is).
    fn at_or_after(&mut self, mut i: usize) -> usize {
        while self.ahead[i] != i {
            let next = self.ahead[self.ahead[i]];
            self.ahead[i] = next;
            i = next;
        }
        i
    }

    /// The last open node before `i`.
    fn before(&mut self, mut i: usize) -> Option<usize> {
        while self.behind[i] != i {
            let next = self.behind[self.behind[i]];
            self.behind[i] = next;
            i = next;
        }
        i.checked_sub(1)
    }

    fn close(&mut self, v: usize) {
        self.ahead[v] = v + 1;
        self.behind[v + 1] = v;
    }
}

/// The graph of one chain at one resolution, with its start and goal.
#[derive(Debug)]
pub struct HopGraph<'c> {
    chain: &'c Chain,
    nodes: Vec<Node>,
    start: usize,
    goal: usize,
    limits: Arc<[FrameLimits]>,
    /// [`ChainLimits`]'s reach per segment and direction.
    reach_m: Arc<[[f64; 2]]>,
    /// [`max_reach_m`] of the chain, once.
    max_reach_m: f64,
    points_per_segment: usize,
    extra_nodes: usize,
    split: Split,
    tol: Tolerances,
}

/// What a search found.
#[derive(Clone, Debug, PartialEq)]
pub enum Search {
    /// The node sequence from start to goal and its cost.
    Found {
        /// Node indices, start first.
        path: Vec<usize>,
        /// Its cost.
        cost: Cost,
    },
    /// No path: every node reachable from the start is settled.
    Unreachable {
        /// Reachable node indices, in increasing x.
        reachable: Vec<usize>,
    },
}

/// Search statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// Node pairs whose edge was evaluated.
    pub edges_evaluated: u64,
    /// Nodes settled.
    pub nodes_settled: u64,
}

/// The path to node `u` by the predecessors `prev` (`usize::MAX` at the start), start first.
fn path_to(prev: &[usize], u: usize) -> Vec<usize> {
    let mut path = vec![u];
    while let Some(&p) = path.last().map(|&i| &prev[i]) {
        if p == usize::MAX {
            break;
        }
        path.push(p);
    }
    path.reverse();
    path
}

/// The places of the nodes of [`HopGraph::with_limits`] before merging coincident ones: each
/// vertex and the `k` grid points after it on its segment (fewer where they would be closer
/// than the spacing allows), then `extra`, the start and the goal.
fn grid_places(
    prepared: &ChainLimits<'_>,
    k: usize,
    extra: &[ChainPlace],
    start: ChainPlace,
    goal: ChainPlace,
) -> Vec<(ChainPlace, End)> {
    let (chain, tol) = (prepared.chain, prepared.tol);
    let n_seg = chain.segments().len();
    let vertices = chain.vertices();
    let min_spacing = MIN_NODE_SPACING * tol.length_m;
    let mut places = Vec::with_capacity(vertices.len() + n_seg * k + extra.len() + 2);
    for s in 0..n_seg {
        places.push((ChainPlace::Vertex(s), End::None));
        let (dx, length) = prepared.extents_m[s];
        let mut parts = k + 1;
        while parts > 1
            && (dx / (parts as f64) < min_spacing || length / (parts as f64) < 2.0 * tol.vertex_m)
        {
            parts = if parts.is_multiple_of(2) { parts / 2 } else { 1 };
        }
        places.extend((1..parts).map(|j| {
            let fraction = j as f64 / parts as f64;
            (ChainPlace::OnSegment { segment: s, fraction }, End::None)
        }));
    }
    places.push((ChainPlace::Vertex(n_seg), End::None));
    places.extend(extra.iter().map(|&p| (p, End::None)));
    places.push((start, End::Start));
    places.push((goal, End::Goal));
    places
}

impl<'c> HopGraph<'c> {
    /// The graph with the chain vertices, `k` equidistant points inside every segment (at
    /// fractions j/(k+1)), and the start and goal; places within the length tolerance of each
    /// other (in the plane, not in x alone) are one node.
    ///
    /// A segment too narrow for k points, spaced at least [`MIN_NODE_SPACING`] length
    /// tolerances apart in x and twice the vertex tolerance along the segment, gets (k + 1) / 2^m - 1 of them for the least m that fits (none when
    /// that is not a whole number), so node sets still nest as k + 1 doubles.
    #[cfg(test)]
    #[must_use]
    pub fn new(
        chain: &'c Chain,
        k: usize,
        start: ChainPlace,
        goal: ChainPlace,
        split: Split,
        tol: Tolerances,
    ) -> Self {
        Self::with_extra(chain, k, &[], start, goal, split, tol)
    }

    /// [`HopGraph::new`] with `extra` places as nodes too.
    #[must_use]
    pub fn with_extra(
        chain: &'c Chain,
        k: usize,
        extra: &[ChainPlace],
        start: ChainPlace,
        goal: ChainPlace,
        split: Split,
        tol: Tolerances,
    ) -> Self {
        Self::with_limits(&ChainLimits::new(chain, tol), k, extra, start, goal, split)
    }

    /// [`HopGraph::with_extra`] on limits prepared once for the chain.
    pub(crate) fn with_limits(
        prepared: &ChainLimits<'c>,
        k: usize,
        extra: &[ChainPlace],
        start: ChainPlace,
        goal: ChainPlace,
        split: Split,
    ) -> Self {
        let (chain, tol) = (prepared.chain, prepared.tol);
        let n_seg = chain.segments().len();
        let vertices = chain.vertices();
        let places = grid_places(prepared, k, extra, start, goal);
        let mut located: Vec<(Point2, ChainPlace, [bool; 2])> = places
            .into_iter()
            .map(|(p, end)| (chain.point(p), p, [end == End::Start, end == End::Goal]))
            .collect();
        // Stable: among places at one point, the vertex or grid point (pushed first) is kept.
        located.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
        located.dedup_by(|later, kept| {
            // Sorted by x: the distance is at least the gap in x, and no hypot is needed when
            // that gap alone is over the tolerance.
            let same =
                later.0.x - kept.0.x <= tol.length_m && later.0.distance(kept.0) <= tol.length_m;
            if same {
                kept.2[0] |= later.2[0];
                kept.2[1] |= later.2[1];
            }
            same
        });
        let index_of = |end: usize| located.iter().position(|l| l.2[end]).unwrap_or(0);
        let (start, goal) = (index_of(0), index_of(1));
        // The nodes go in x, so the vertices through and before each only grow: one sweep.
        let (mut through, mut before) = (0, 0);
        let nodes: Vec<Node> = located
            .into_iter()
            .map(|(point, place, _)| {
                while vertices.get(through).is_some_and(|v| v.x <= point.x + tol.length_m) {
                    through += 1;
                }
                while vertices.get(before).is_some_and(|v| v.x < point.x - tol.length_m) {
                    before += 1;
                }
                let (first_segment, last_segment) = match place {
                    ChainPlace::Vertex(i) => (i.saturating_sub(1), i.min(n_seg - 1)),
                    ChainPlace::OnSegment { segment, .. } => (segment, segment),
                };
                Node {
                    place,
                    point,
                    first_segment,
                    last_segment,
                    vertices_through: through,
                    vertices_before: before,
                }
            })
            .collect();
        Self {
            chain,
            nodes,
            start,
            goal,
            limits: Arc::clone(&prepared.limits),
            reach_m: Arc::clone(&prepared.reach_m),
            max_reach_m: prepared.max_reach_m,
            points_per_segment: k,
            extra_nodes: extra.len(),
            split,
            tol,
        }
    }

    /// The node at `p` (within the length tolerance), if any.
    #[must_use]
    pub(crate) fn node_at(&self, p: Point2) -> Option<usize> {
        let first = self.nodes.partition_point(|n| n.point.x < p.x - self.tol.length_m);
        (first..self.nodes.len())
            .take_while(|&i| self.nodes[i].point.x <= p.x + self.tol.length_m)
            .find(|&i| self.nodes[i].point.distance(p) <= self.tol.length_m)
    }

    /// Points per segment k of the grid.
    #[must_use]
    pub fn points_per_segment(&self) -> usize {
        self.points_per_segment
    }

    /// Extra places given to [`HopGraph::with_extra`].
    #[must_use]
    pub(crate) fn extra_nodes(&self) -> usize {
        self.extra_nodes
    }

    /// The nodes, in increasing x.
    #[must_use]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Index of the start node.
    #[must_use]
    pub fn start(&self) -> usize {
        self.start
    }

    /// Index of the goal node.
    #[must_use]
    pub fn goal(&self) -> usize {
        self.goal
    }

    /// The chain.
    #[must_use]
    pub fn chain(&self) -> &'c Chain {
        self.chain
    }

    /// The tolerances.
    #[must_use]
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }

    /// Segment `segment`'s limits for `direction`, in that direction's frame.
    #[must_use]
    pub fn frame_limits(&self, segment: usize, direction: Direction) -> Option<&PreparedLimits> {
        self.limits.get(segment)?.0[slot(direction)].as_ref()
    }

    fn common_segment(&self, a: usize, b: usize) -> Option<usize> {
        let (na, nb) = (&self.nodes[a], &self.nodes[b]);
        let first = na.first_segment.max(nb.first_segment);
        (first <= na.last_segment.min(nb.last_segment)).then_some(first)
    }

    /// Chain vertices strictly between nodes `a` and `b`, in the frame of the hop from `a` to `b`.
    pub(crate) fn between(
        &self,
        a: usize,
        b: usize,
        direction: Direction,
    ) -> impl Iterator<Item = Point2> + '_ {
        let (left, right) = if a < b { (a, b) } else { (b, a) };
        let range = self.nodes[left].vertices_through
            ..self.nodes[right].vertices_before.max(self.nodes[left].vertices_through);
        self.chain.vertices()[range].iter().map(move |&v| to_frame(v, direction))
    }

    /// The edge from node `a` to node `b` (Algorithm 2): hops along a common segment, or one
    /// hop between different segments.
    ///
    /// # Errors
    /// Why there is none, as data; `None` inside when a side has no limits in that direction.
    pub fn edge(&self, a: usize, b: usize) -> Result<Edge, Option<Infeasible>> {
        let direction = Direction::between(self.nodes[a].point, self.nodes[b].point)
            .ok_or(Some(Infeasible::Coincident))?;
        self.edge_over(a, b, self.between(a, b, direction), None, &Reprints::default())
    }

    /// [`HopGraph::edge`] as a plan changed it: a set-aside edge is `Err(None)`.
    pub(crate) fn reprinted_edge(
        &self,
        a: usize,
        b: usize,
        reprints: &Reprints,
    ) -> Result<Edge, Option<Infeasible>> {
        if reprints.is_set_aside(a, b) {
            return Err(None);
        }
        let direction = Direction::between(self.nodes[a].point, self.nodes[b].point)
            .ok_or(Some(Infeasible::Coincident))?;
        self.edge_over(a, b, self.between(a, b, direction), None, reprints)
    }

    /// [`HopGraph::edge`] with the obstacles given: the vertices between the nodes, or any
    /// set whose upper convex hull is theirs (the arc is concave, so clearing the hull is
    /// clearing them all). With `prune`, the search's test of a single hop's least possible
    /// take-off speed ([`hop::Coned::least_speed`]), a single hop it finds of no use or that
    /// no angle of its cones keeps within its speed bounds is `Err(None)`, without its reason
    /// and before its speed bounds and clearance are solved. An edge along a segment takes
    /// the hops more than its fewest that `reprints` asks of that segment (whether it is set
    /// aside is for the caller to ask first).
    fn edge_over(
        &self,
        a: usize,
        b: usize,
        obstacles: impl IntoIterator<Item = Point2>,
        prune: Option<&dyn Fn(f64) -> bool>,
        reprints: &Reprints,
    ) -> Result<Edge, Option<Infeasible>> {
        let (na, nb) = (&self.nodes[a], &self.nodes[b]);
        let direction =
            Direction::between(na.point, nb.point).ok_or(Some(Infeasible::Coincident))?;
        let (pa, pb) = (to_frame(na.point, direction), to_frame(nb.point, direction));
        let g = self.chain.gravity();
        if let Some(segment) = self.common_segment(a, b) {
            let limits = self.frame_limits(segment, direction).ok_or(None)?;
            let mut hops = hop::along_segment(pa, pb, limits, g, &self.tol).map_err(Some)?;
            let more = reprints.more_hops(segment, direction);
            if more > 0 {
                let n = hops.hops.checked_add(more).filter(|&n| n <= self.tol.max_hops_per_edge);
                let too_many =
                    || Infeasible::TooManyHops { hops: u64::from(hops.hops) + u64::from(more) };
                hops.hops = n.ok_or_else(too_many).map_err(Some)?;
            }
            let speed_sum = self.along_speed_sum(&hops, g);
            return Ok(Edge {
                direction,
                hops: hops.hops,
                speed_sum,
                kind: EdgeKind::Along { segment, hops },
            });
        }
        let (solution, _) = self.single_over(a, b, direction, obstacles, prune)?;
        Ok(Edge {
            direction,
            hops: 1,
            speed_sum: solution.takeoff_speed,
            kind: EdgeKind::Single(solution),
        })
    }

    /// One hop from node `a` to node `b` whatever segments they are on (a hop along a common
    /// segment too): its direction, solution and the segments of its take-off and landing
    /// limits; `None` when there is none.
    #[must_use]
    pub fn single_hop(
        &self,
        a: usize,
        b: usize,
    ) -> Option<(Direction, HopSolution, (usize, usize))> {
        let direction = Direction::between(self.nodes[a].point, self.nodes[b].point)?;
        let (solution, segments) =
            self.single_over(a, b, direction, self.between(a, b, direction), None).ok()?;
        Some((direction, solution, segments))
    }

    /// [`HopGraph::single_hop`] from node `a` to every other node, in increasing order of
    /// that node, each as (node, direction, solution). The vertices between are
    /// cleared as their upper hull (the arc is concave), grown outward from `a` once for all
    /// of them, as the search grows it.
    pub(crate) fn single_hops_from(&self, a: usize) -> Vec<(usize, Direction, HopSolution)> {
        let node = &self.nodes[a];
        // Nodes go along the chain, whose x strictly increases: a node before `a` is behind
        // it and one after it ahead (or on it: no hop), as the hull of each pass grows.
        let one = |b: usize, between: &mut Between<'_>| {
            let direction = Direction::between(node.point, self.nodes[b].point)?;
            let obstacles = between.lazily(&self.nodes[b]);
            let (solution, _) = self.single_over(a, b, direction, obstacles, None).ok()?;
            Some((b, direction, solution))
        };
        // Each pass stops at the node's reach that way: no single hop goes farther.
        let reach = |direction| self.reach_m(a, direction).unwrap_or(f64::NEG_INFINITY);
        let within = |b: usize, reach: f64| (self.nodes[b].point.x - node.point.x).abs() <= reach;
        let vertices = self.chain.vertices();
        let mut hops = Vec::new();
        let (mut between, back) =
            (Between::new(vertices, node, Direction::Reverse), reach(Direction::Reverse));
        for b in (0..a).rev().take_while(|&b| within(b, back)) {
            hops.extend(one(b, &mut between));
        }
        hops.reverse();
        let (mut between, ahead) =
            (Between::new(vertices, node, Direction::Forward), reach(Direction::Forward));
        for b in (a + 1..self.nodes.len()).take_while(|&b| within(b, ahead)) {
            hops.extend(one(b, &mut between));
        }
        hops
    }

    // Inlined into `edge_over`, the search's hot path: left to the compiler it became a call
    // once other code of the crate changed, 3 % more instructions on the 100 000-node chain.
    #[inline(always)]
    fn single_over(
        &self,
        a: usize,
        b: usize,
        direction: Direction,
        obstacles: impl IntoIterator<Item = Point2>,
        prune: Option<&dyn Fn(f64) -> bool>,
    ) -> Result<(HopSolution, (usize, usize)), Option<Infeasible>> {
        let (na, nb) = (&self.nodes[a], &self.nodes[b]);
        let (pa, pb) = (to_frame(na.point, direction), to_frame(nb.point, direction));
        let (ts, _) = self.chain.end_limits(na.place, direction, HopEnd::Takeoff).ok_or(None)?;
        let (ls, _) = self.chain.end_limits(nb.place, direction, HopEnd::Landing).ok_or(None)?;
        let limits = (
            self.frame_limits(ts, direction).ok_or(None)?,
            self.frame_limits(ls, direction).ok_or(None)?,
        );
        let g = self.chain.gravity();
        let coned = hop::Coned::new((pa, pb), limits, &self.tol).map_err(Some)?;
        if let Some(no_use) = prune {
            let least = coned.least_speed(g);
            if no_use(least) || coned.beyond_speed_bounds(least, g) {
                return Err(None);
            }
        }
        let solution =
            coned.solve(g, self.chain.clearance(), obstacles, &self.tol).map_err(Some)?;
        Ok((solution, (ts, ls)))
    }

    /// How the hops of an edge along a segment are split: `(count, range_m)` runs, in order.
    ///
    /// `Paper`: N - 1 hops of the longest range R_m, then the remainder. Two cases keep every
    /// hop within R_m and of a checkable length: when the hop count was rounded down by the
    /// relative slack (R / N a hair above R_m), every hop is R / N; when the remainder would
    /// be shorter than a hundredth of R_m, the last two hops share R_m plus the remainder
    /// equally.
    #[must_use]
    pub(crate) fn along_split(&self, hops: &SegmentHops) -> [(u32, f64); 2] {
        let n = hops.hops;
        let range = hops.los.range_m;
        let equal = [(n, range / f64::from(n)), (0, 0.0)];
        match self.split {
            Split::Equal => equal,
            Split::Paper => {
                let long = hops.max_hop_range_m;
                if n == 1 || range / f64::from(n) >= long {
                    return equal;
                }
                let rest = range - f64::from(n - 1) * long;
                if rest >= 0.01 * long {
                    [(n - 1, long), (1, rest)]
                } else {
                    [(n - 2, long), (2, 0.5 * (long + rest))]
                }
            }
        }
    }

    fn along_speed_sum(&self, hops: &SegmentHops, g: f64) -> f64 {
        self.along_split(hops)
            .iter()
            .filter(|(count, _)| *count > 0)
            .map(|&(count, r)| f64::from(count) * hops.los.speed_for(r, hops.tan_takeoff, g))
            .sum()
    }

    /// The horizontal reach of the longest hop any limits of the chain allow, m: max(vt, vl)^2
    /// / g with the largest take-off and landing bounds of any segment, vl no more than the
    /// fall allows.
    #[must_use]
    pub fn max_reach_m(&self) -> f64 {
        self.max_reach_m
    }

    /// How far in x a single hop from `node` may reach in `direction`
    /// ([`PreparedLimits::takeoff_reach_m`] with the chain's largest landing speed), m;
    /// `None` when no limits there allow a take-off that way.
    fn reach_m(&self, node: usize, direction: Direction) -> Option<f64> {
        let (segment, _) =
            self.chain.end_limits(self.nodes[node].place, direction, HopEnd::Takeoff)?;
        Some(self.reach_m[segment][slot(direction)])
    }

    /// The path with the fewest hops, then the least sum of take-off speeds: A* from the start
    /// with the lexicographic cost, stopping when the goal is settled.
    ///
    /// The heuristic adds to the hops so far the hops still needed at least, ceil(d / reach)
    /// with d the node's horizontal distance to the goal and reach the longest hop any limits
    /// of the chain allow, max(vt, vl)^2 / g: no edge of e hops covers more than e reaches, so
    /// it is admissible and consistent, the
    /// order stays lexicographic (hops + bound, then speeds so far) and every node is settled
    /// at its optimal cost. The answer is the same as [`HopGraph::search_dijkstra`]'s.
    #[cfg(test)]
    #[must_use]
    pub fn search(&self) -> (Search, SearchStats) {
        self.run_search(true, None, &Reprints::default())
    }

    /// [`HopGraph::search`] for paths of at most `max_hops` hops: no node is queued, and no
    /// edge evaluated, whose hops so far plus the hops still needed exceed it.
    /// [`Search::Unreachable`] then means no path within the bound, and its reachable set
    /// holds only the nodes settled within it.
    #[cfg(test)]
    #[must_use]
    pub fn search_within(&self, max_hops: u64) -> (Search, SearchStats) {
        self.run_search(true, Some(max_hops), &Reprints::default())
    }

    /// [`HopGraph::search`], bounded by `max_hops` when given, with the edges a plan could
    /// not print changed as `reprints` says.
    #[must_use]
    pub(crate) fn search_reprinted(
        &self,
        max_hops: Option<u64>,
        reprints: &Reprints,
    ) -> (Search, SearchStats) {
        self.run_search(true, max_hops, reprints)
    }

    /// The plain Dijkstra of earlier versions (no heuristic, no bound), kept as the reference
    /// that tests and benchmarks compare [`HopGraph::search`] with.
    #[cfg(test)]
    #[must_use]
    pub fn search_dijkstra(&self) -> (Search, SearchStats) {
        self.run_search(false, None, &Reprints::default())
    }

    /// Hops still needed at least from each node to the goal.
    fn hops_to_goal(&self) -> Vec<u64> {
        let reach = self.max_reach_m();
        let goal_x = self.nodes[self.goal].point.x;
        self.nodes
            .iter()
            .map(|n| {
                let d = (n.point.x - goal_x).abs() - self.tol.length_m;
                if d > 0.0 { (d / reach).ceil() as u64 } else { 0 }
            })
            .collect()
    }

    /// The least speed any arc from node `u` to node `v` needs under gravity `g`,
    /// sqrt(g (R + dz)). R without hypot (metre-scale values cannot overflow): its last bit is
    /// far inside the 1e-12 that keeps the bound below.
    fn least_speed(&self, u: usize, v: usize, g: f64) -> f64 {
        let (pu, pv) = (self.nodes[u].point, self.nodes[v].point);
        let (dx, dz) = (pv.x - pu.x, pv.z - pu.z);
        let range_m = (dx * dx + dz * dz).sqrt();
        (g * (range_m + dz)).max(0.0).sqrt()
    }

    fn run_search(
        &self,
        goal_directed: bool,
        max_hops: Option<u64>,
        reprints: &Reprints,
    ) -> (Search, SearchStats) {
        let n = self.nodes.len();
        let mut best = vec![Cost { hops: u64::MAX, speed_sum: f64::INFINITY }; n];
        let mut prev = vec![usize::MAX; n];
        let mut settled = vec![false; n];
        let mut open = Open::new(n);
        let mut stats = SearchStats::default();
        let mut heap = BinaryHeap::new();
        let to_goal = if goal_directed { self.hops_to_goal() } else { vec![0; n] };
        let g = self.chain.gravity();
        let bound = max_hops.unwrap_or(u64::MAX);
        if goal_directed
            && max_hops.is_some()
            && let Some(reachable) = self.unreachable_within(bound, reprints, &to_goal, &mut stats)
        {
            return (Search::Unreachable { reachable }, stats);
        }
        best[self.start] = Cost { hops: 0, speed_sum: 0.0 };
        if to_goal[self.start] <= bound {
            heap.push(Queued::new(Cost { hops: to_goal[self.start], speed_sum: 0.0 }, self.start));
        }
        while let Some(u) = heap.pop().map(Queued::node) {
            if settled[u] {
                continue;
            }
            settled[u] = true;
            open.close(u);
            stats.nodes_settled += 1;
            let cost = best[u];
            if u == self.goal {
                return (Search::Found { path: path_to(&prev, u), cost }, stats);
            }
            let mut relax = |v: usize, between: &mut Between<'_>, stats: &mut SearchStats| {
                // An edge has at least one hop.
                if cost.hops.saturating_add(1 + to_goal[v]) > bound || reprints.is_set_aside(u, v) {
                    return;
                }
                // Nor can it beat v's best so far when even its least possible cost does not:
                // one hop at the least speed any arc from u to v needs (`least_speed`), and
                // once the cones are known, the least speed within them.
                let best_v = best[v];
                let no_use = |least: f64| {
                    let floor = Cost { hops: cost.hops + 1, speed_sum: cost.speed_sum + least };
                    goal_directed && floor.cmp_total(&best_v) != Ordering::Less
                };
                if no_use(self.least_speed(u, v, g) * (1.0 - 1e-12)) {
                    return;
                }
                stats.edges_evaluated += 1;
                // The reference Dijkstra solves every edge in full.
                let prune = |least: f64| no_use(least * (1.0 - 1e-12));
                let prune = goal_directed.then_some(&prune as &dyn Fn(f64) -> bool);
                // More hops cost more: an edge pruned at its fewest stays pruned.
                let edge = self.edge_over(u, v, between.lazily(&self.nodes[v]), prune, reprints);
                if let Ok(e) = edge {
                    let c = Cost {
                        hops: cost.hops + u64::from(e.hops),
                        speed_sum: cost.speed_sum + e.speed_sum,
                    };
                    let key = c.hops.saturating_add(to_goal[v]);
                    if key <= bound && c.cmp_total(&best[v]) == Ordering::Less {
                        best[v] = c;
                        prev[v] = u;
                        heap.push(Queued::new(Cost { hops: key, speed_sum: c.speed_sum }, v));
                    }
                }
            };
            self.each_candidate(u, &mut open, |v, between| {
                relax(v, between, &mut stats);
                true
            });
        }
        let reachable = (0..n).filter(|&i| settled[i]).collect();
        (Search::Unreachable { reachable }, stats)
    }

    /// Calls `visit` with every `open` node that a hop from `u` may reach (within its reach, or
    /// on a common segment), forward then in reverse, each with the hull of the vertices
    /// between; a node `visit` returns `false` for is closed. A closed node is passed over
    /// without a look, so a search closes only the nodes it would turn away from every later
    /// `u` too. Once a node is beyond reach and off `u`'s segments, so is every node after it
    /// (nodes go along the chain): the scan stops at the same place whichever nodes are closed.
    fn each_candidate(
        &self,
        u: usize,
        open: &mut Open,
        mut visit: impl FnMut(usize, &mut Between<'_>) -> bool,
    ) {
        let vertices = self.chain.vertices();
        let x = self.nodes[u].point.x;
        let beyond =
            |v: usize, dx_m: f64, reach: f64| dx_m > reach && self.common_segment(u, v).is_none();
        if let Some(reach) = self.reach_m(u, Direction::Forward) {
            let mut between = Between::new(vertices, &self.nodes[u], Direction::Forward);
            let mut v = open.at_or_after(u + 1);
            while v < self.nodes.len() && !beyond(v, self.nodes[v].point.x - x, reach) {
                if !visit(v, &mut between) {
                    open.close(v);
                }
                v = open.at_or_after(v + 1);
            }
        }
        if let Some(reach) = self.reach_m(u, Direction::Reverse) {
            let mut between = Between::new(vertices, &self.nodes[u], Direction::Reverse);
            let mut next = open.before(u);
            while let Some(v) = next.filter(|&v| !beyond(v, x - self.nodes[v].point.x, reach)) {
                if !visit(v, &mut between) {
                    open.close(v);
                }
                next = open.before(v);
            }
        }
    }

    /// The nodes reachable within `bound` hops when the goal is not, by hop counts alone;
    /// `None` when the goal is. A breadth-first search in buckets of hops (an edge along a
    /// segment may have several), with the A*'s bound on hops so far plus hops still needed.
    ///
    /// Its set is the bounded A*'s settled set: both hold the nodes whose fewest hops plus the
    /// hops still needed stay within the bound (the bound on hops still needed is consistent,
    /// so every node of such a node's fewest-hops path stays within it too). But one feasible
    /// edge reaching a node with fewer hops is all it needs: no edge is evaluated toward a node
    /// already reached with at most one hop more, where the A* evaluates them all for the
    /// speeds. The rounds after the first of an automatic plan mostly search for fewer hops
    /// than found and fail.
    fn unreachable_within(
        &self,
        bound: u64,
        reprints: &Reprints,
        to_goal: &[u64],
        stats: &mut SearchStats,
    ) -> Option<Vec<usize>> {
        let n = self.nodes.len();
        let mut hops = vec![u64::MAX; n];
        let mut done = vec![false; n];
        let mut open = Open::new(n);
        // The search's test of the speed bounds alone: no speed so far to beat.
        let never = |_: f64| false;
        let mut buckets: Vec<Vec<usize>> = Vec::new();
        let push = |buckets: &mut Vec<Vec<usize>>, h: u64, v: usize| {
            let h = usize::try_from(h).unwrap_or(usize::MAX);
            if buckets.len() <= h {
                buckets.resize_with(h.saturating_add(1), Vec::new);
            }
            buckets[h].push(v);
        };
        if to_goal[self.start] > bound {
            return Some(Vec::new());
        }
        hops[self.start] = 0;
        push(&mut buckets, 0, self.start);
        let mut level = 0;
        let mut found = Vec::new();
        while level < buckets.len() {
            let Some(u) = buckets[level].pop() else {
                level += 1;
                continue;
            };
            if done[u] {
                continue;
            }
            done[u] = true;
            open.close(u);
            stats.nodes_settled += 1;
            if u == self.goal {
                return None;
            }
            let here = hops[u];
            // The levels only rise and a node's hops only fall, so a node turned away for its
            // hops or the bound is turned away by every later node too: it is closed.
            self.each_candidate(u, &mut open, |v, between| {
                if hops[v] <= here + 1 || here + 1 + to_goal[v] > bound {
                    return false;
                }
                if reprints.is_set_aside(u, v) {
                    return true;
                }
                stats.edges_evaluated += 1;
                let lazily = between.lazily(&self.nodes[v]);
                if let Ok(e) = self.edge_over(u, v, lazily, Some(&never), reprints) {
                    let h = here + u64::from(e.hops);
                    if h + to_goal[v] <= bound && h < hops[v] {
                        hops[v] = h;
                        found.push((h, v));
                    }
                }
                hops[v] > here + 1
            });
            for (h, v) in found.drain(..) {
                push(&mut buckets, h, v);
            }
        }
        Some((0..n).filter(|&i| done[i]).collect())
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng as _, SeedableRng as _};
    use saltus_geom::{Chain, ChainPlace, Cone, HopLimits, Point2, SegmentLimits};

    use super::{HopGraph, Open};
    use crate::{Split, Tolerances};

    /// The single hops from a node, cleared over the hull grown outward, are the ones found
    /// pair by pair over every vertex between: the same nodes, the same solutions to the bit.
    /// Bumpy chains (slopes to 70 deg, so clearance binds), reverse limits on some segments.
    #[test]
    fn single_hops_from_a_node_are_its_single_hops() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let deg = f64::to_radians;
        let (mut pairs, mut found) = (0, 0);
        for _ in 0..150 {
            let n = rng.random_range(2..14);
            let mut vertices = vec![Point2::new(0.0, 0.0)];
            let mut limits = Vec::new();
            for _ in 0..n {
                let last = vertices[vertices.len() - 1];
                let (dx, slope) = (rng.random_range(0.3..4.0), rng.random_range(-70.0..70.0));
                vertices.push(Point2::new(last.x + dx, last.z + dx * deg(slope).tan()));
                let lo = slope + rng.random_range(0.0..50.0);
                let land = slope - 90.0 - rng.random_range(-20.0..20.0);
                let forward = HopLimits {
                    takeoff: Cone::new(deg(lo), deg(lo + rng.random_range(5.0..80.0))).unwrap(),
                    max_takeoff_speed: rng.random_range(2.0..10.0),
                    landing: Cone::new(deg(land), deg(land + rng.random_range(5.0..70.0))).unwrap(),
                    // Sometimes far above what any fall on the chain reaches: the reach is
                    // then bounded by the fall, not by this.
                    max_landing_speed: if rng.random_bool(0.3) {
                        rng.random_range(1e3..1e9)
                    } else {
                        rng.random_range(2.0..10.0)
                    },
                };
                let reverse = rng.random_bool(0.5).then(|| HopLimits {
                    takeoff: Cone::new(deg(180.0 - lo - 60.0), deg(180.0 - lo)).unwrap(),
                    landing: Cone::new(deg(-180.0 - land), deg(-120.0 - land)).unwrap(),
                    ..forward
                });
                limits.push(SegmentLimits { forward, reverse });
            }
            let chain = Chain::new(3.711, 0.03, vertices, limits).unwrap();
            let k = rng.random_range(0..4);
            let (s, g) = (ChainPlace::Vertex(0), ChainPlace::Vertex(n));
            let graph = HopGraph::new(&chain, k, s, g, Split::Equal, Tolerances::default());
            let nodes = graph.nodes().len();
            for a in 0..nodes {
                let from: Vec<_> = graph.single_hops_from(a);
                let pairwise: Vec<_> = (0..nodes)
                    .filter(|&b| b != a)
                    .filter_map(|b| graph.single_hop(a, b).map(|(d, h, _)| (b, d, h)))
                    .collect();
                assert_eq!(from, pairwise, "from node {a} of {nodes}");
                pairs += nodes - 1;
                found += from.len();
            }
        }
        // Enough hops exist, and enough are refused, for the comparison to mean something.
        assert!(found > 2_000 && pairs > 2 * found, "{found} hops of {pairs} pairs");
    }

    /// The open set's runs lead to the same nodes as a scan of the nodes not yet closed.
    #[test]
    fn the_open_set_finds_what_a_scan_finds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for _ in 0..200 {
            let n = rng.random_range(1..60);
            let mut open = Open::new(n);
            let mut closed = vec![false; n];
            for _ in 0..3 * n {
                let i = rng.random_range(0..=n);
                let ahead = (i..n).find(|&j| !closed[j]).unwrap_or(n);
                assert_eq!(open.at_or_after(i), ahead, "after {i} of {n}: {closed:?}");
                let behind = (0..i).rev().find(|&j| !closed[j]);
                assert_eq!(open.before(i), behind, "before {i} of {n}: {closed:?}");
                let v = rng.random_range(0..n);
                open.close(v);
                closed[v] = true;
            }
        }
    }
}
