//! Window refinement for the automatic resolution: nodes placed inside the narrow windows of
//! take-off or landing positions that a uniform node set steps over.
//!
//! For a fixed node and a segment within reach, the hop between the node and a point moving
//! along the segment is feasible on a set of positions that can be far narrower than the
//! node spacing (a few millimetres of a 20 m segment). Its slack ([`slack_rad`]: the width of
//! the feasible take-off-angle interval, negative by how much it misses) is sampled along the
//! segment and maximised by golden-section search around the best sample; where the maximum
//! is not negative and no node of the segment already makes the hop, the maximiser becomes a
//! node. A heuristic placement, not a proof: a window the samples do not lead to is not found,
//! which is why an infeasible plan after refinement says "resolution", not "proven".

use saltus_geom::{ChainPlace, Direction, HopEnd, Point2};

use crate::graph::{HopGraph, to_frame, upper_hull};
use crate::hop::{FramedHop, slack_rad};

/// Slack samples along a segment before the golden-section search.
const SAMPLES: usize = 12;
/// Golden-section steps: 0.618^40 of two sample spacings is below 1e-8 of the segment.
const STEPS: usize = 40;

/// What the hop between a node and a point on a segment uses that point as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Moving {
    /// The point on the segment takes off toward the node.
    Takeoff,
    /// The point on the segment is where a hop from the node lands.
    Landing,
}

/// New nodes found by a refinement pass, and the hops it evaluated.
#[derive(Debug, Default)]
pub(crate) struct Found {
    /// Places inside windows, one per window.
    pub places: Vec<ChainPlace>,
    /// Slack evaluations made (each costs about one edge).
    pub solves: u64,
    /// Whether the evaluation budget stopped the pass before it looked everywhere.
    pub out_of_budget: bool,
}

/// One window search: the hop between node `node` and segment `segment` with the segment's
/// point as `moving`.
struct Probe<'g, 'c> {
    graph: &'g HopGraph<'c>,
    node: usize,
    segment: usize,
    moving: Moving,
}

impl Probe<'_, '_> {
    /// The slack at fraction `s` of the segment and the ends of the hop, or `None` when no
    /// hop between them is possible in a fixed direction (a side without limits, the segment
    /// reaching past the node in x).
    fn evaluator(&self) -> Option<impl Fn(f64) -> f64 + '_> {
        let graph = self.graph;
        let chain = graph.chain();
        let tol = graph.tolerances();
        let fixed = graph.nodes()[self.node];
        let vertices = chain.vertices();
        let (a, b) = (vertices[self.segment], vertices[self.segment + 1]);
        let left_of_node = b.x < fixed.point.x - tol.length_m;
        let right_of_node = a.x > fixed.point.x + tol.length_m;
        let direction = match (self.moving, left_of_node, right_of_node) {
            (Moving::Takeoff, true, _) | (Moving::Landing, _, true) => Direction::Forward,
            (Moving::Takeoff, _, true) | (Moving::Landing, true, _) => Direction::Reverse,
            _ => return None,
        };
        let on_segment = ChainPlace::OnSegment { segment: self.segment, fraction: 0.5 };
        let (takeoff_place, landing_place) = match self.moving {
            Moving::Takeoff => (on_segment, fixed.place),
            Moving::Landing => (fixed.place, on_segment),
        };
        let (ts, _) = chain.end_limits(takeoff_place, direction, HopEnd::Takeoff)?;
        let (ls, _) = chain.end_limits(landing_place, direction, HopEnd::Landing)?;
        let limits = (graph.frame_limits(ts, direction)?, graph.frame_limits(ls, direction)?);
        let (x_lo, x_hi) = (a.x.min(fixed.point.x), b.x.max(fixed.point.x));
        // Vertices go in increasing x.
        let (first, end) =
            (vertices.partition_point(|v| v.x <= x_lo), vertices.partition_point(|v| v.x < x_hi));
        let mut between: Vec<Point2> =
            vertices[first..end.max(first)].iter().map(|&v| to_frame(v, direction)).collect();
        if direction == Direction::Reverse {
            between.reverse();
        }
        // Every hop of the probe passes over the same vertices: those between the node and
        // the segment's near end (the samples keep off that end). The arc is concave, so it
        // clears them all when it clears their upper hull, unless one lies so close to the
        // node that some hops leave it out (a node within 2 length tolerances of a vertex).
        let node_x = to_frame(fixed.point, direction).x;
        let obstacles = if between.iter().any(|v| (v.x - node_x).abs() <= 2.0 * tol.length_m) {
            between
        } else {
            upper_hull(between)
        };
        let (g, eps) = (chain.gravity(), chain.clearance());
        let moving = self.moving;
        let node_point = to_frame(fixed.point, direction);
        Some(move |s: f64| {
            let p = to_frame(Point2::new(a.x + s * (b.x - a.x), a.z + s * (b.z - a.z)), direction);
            let ends = match moving {
                Moving::Takeoff => (p, node_point),
                Moving::Landing => (node_point, p),
            };
            let framed = FramedHop { ends, limits, gravity: g, clearance: eps };
            slack_rad(&framed, obstacles.iter().copied(), tol)
        })
    }

    /// The fraction of the segment where the hop has the most slack, when that slack is not
    /// negative and no node of the segment already has it; the evaluations spent.
    fn search(&self) -> (Option<f64>, u64) {
        let Some(slack) = self.evaluator() else { return (None, 0) };
        let graph = self.graph;
        let vertices = graph.chain().vertices();
        let (a, b) = (vertices[self.segment], vertices[self.segment + 1]);
        let reach = graph.max_reach_m();
        let node_x = graph.nodes()[self.node].point.x;
        // The fractions of the segment within horizontal reach of the node.
        let dx = b.x - a.x;
        let at = |x: f64| ((x - a.x) / dx).clamp(0.0, 1.0);
        let (s0, s1) =
            if b.x < node_x { (at(node_x - reach), 1.0) } else { (0.0, at(node_x + reach)) };
        // Grid points keep this far from the vertices; so does a window's node, and so do the
        // samples: at a vertex itself the hop passes over no vertex there, and its slack can
        // be that of a point no node may take (a window toward the goal 2e-6 m before a
        // vertex the arc must clear by 5 cm, found at the vertex, was lost there).
        let tol = graph.tolerances();
        let margin = (crate::graph::MIN_NODE_SPACING * tol.length_m / dx)
            .max(2.0 * tol.vertex_m / a.distance(b));
        let (s0, s1) = (s0.max(margin), s1.min(1.0 - margin));
        if !(s1 > s0) {
            return (None, 0);
        }
        let solves = std::cell::Cell::new(0_u64);
        let eval = |s: f64| {
            solves.set(solves.get() + 1);
            slack(s)
        };
        let step = (s1 - s0) / SAMPLES as f64;
        let samples: Vec<f64> = (0..=SAMPLES).map(|j| eval(s0 + step * j as f64)).collect();
        let (best, &best_slack) = samples
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(y.1))
            .unwrap_or((0, &f64::NEG_INFINITY));
        if best_slack == f64::NEG_INFINITY {
            return (None, solves.get());
        }
        let around =
            (s0 + step * best.saturating_sub(1) as f64, (s0 + step * (best + 1) as f64).min(s1));
        let [(c, fc), (d, fd)] = golden_section(eval, around);
        let (s_best, f_best) = [(c, fc), (d, fd), (s0 + step * best as f64, best_slack)]
            .into_iter()
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap_or((c, fc));
        if !(f_best >= 0.0) {
            return (None, solves.get());
        }
        // A node inside the segment next to the window that already makes the hop needs no
        // twin. Not one of its vertices: a vertex takes off and lands with the limits of the
        // segment ahead or behind (Definition 2), and passes over no vertex there, so the
        // slack here says nothing of its hop.
        let x_best = a.x + s_best * dx;
        let nodes = graph.nodes();
        let i = nodes.partition_point(|n| n.point.x < x_best);
        for n in [i.checked_sub(1), Some(i)].into_iter().flatten().filter_map(|j| nodes.get(j)) {
            let inside =
                matches!(n.place, ChainPlace::OnSegment { segment, .. } if segment == self.segment);
            if inside {
                let s = (n.point.x - a.x) / dx;
                if eval(s) >= 0.0 {
                    return (None, solves.get());
                }
            }
        }
        (Some(s_best), solves.get())
    }
}

/// [`STEPS`] golden-section steps toward the most of `eval` on (`lo`, `hi`): the last two
/// points tried, each with its value.
fn golden_section(eval: impl Fn(f64) -> f64, (mut lo, mut hi): (f64, f64)) -> [(f64, f64); 2] {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut fc, mut fd) = (eval(c), eval(d));
    for _ in 0..STEPS {
        if fc >= fd {
            hi = d;
            (d, fd) = (c, fc);
            c = hi - ratio * (hi - lo);
            fc = eval(c);
        } else {
            lo = c;
            (c, fc) = (d, fd);
            d = lo + ratio * (hi - lo);
            fd = eval(d);
        }
    }
    [(c, fc), (d, fd)]
}

/// One refinement pass over `jobs`: (node, segment, what the segment's point is to the
/// hop), within `budget` slack evaluations.
pub(crate) fn refine(
    graph: &HopGraph<'_>,
    jobs: impl IntoIterator<Item = (usize, usize, Moving)>,
    budget: u64,
) -> Found {
    let mut found = Found::default();
    let reach = graph.max_reach_m();
    let vertices = graph.chain().vertices();
    for (node, segment, moving) in jobs {
        let x = graph.nodes()[node].point.x;
        let (a, b) = (vertices[segment].x, vertices[segment + 1].x);
        if graph.nodes()[node].on_segment(segment) || a - x > reach || x - b > reach {
            continue;
        }
        // Within the evaluations, and adding at most two nodes per segment in a pass: the
        // windows toward many nodes of one stretch are mostly one window.
        if found.solves >= budget || found.places.len() >= 2 * graph.chain().segments().len() {
            found.out_of_budget = true;
            break;
        }
        let (place, solves) = Probe { graph, node, segment, moving }.search();
        found.solves += solves;
        if let Some(fraction) = place {
            found.places.push(ChainPlace::OnSegment { segment, fraction });
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use rand::{Rng as _, SeedableRng as _};
    use saltus_geom::{Cone, HopLimits, Point2};

    use crate::Tolerances;
    use crate::graph::upper_hull;
    use crate::hop::{FramedHop, PreparedLimits, slack_rad};

    /// The probes pass the upper hull of the vertices a hop passes over instead of the
    /// vertices: the slack is the same, on rough profiles where the clearance often binds.
    #[test]
    fn the_slack_over_the_upper_hull_is_the_slack_over_every_vertex() {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(21);
        let tol = Tolerances::default();
        let limits = PreparedLimits::new(HopLimits {
            takeoff: Cone::new(0.9, 1.5).unwrap(),
            max_takeoff_speed: 9.0,
            landing: Cone::new(-1.6, -0.9).unwrap(),
            max_landing_speed: 9.0,
        });
        let (mut binding, mut compared) = (0, 0);
        for _ in 0..20_000 {
            let count = rng.random_range(1..30);
            let mut x = 0.0;
            let vertices: Vec<Point2> = (0..count)
                .map(|_| {
                    x += rng.random_range(0.05..1.5);
                    Point2::new(x, rng.random_range(-2.0..2.5))
                })
                .collect();
            let landing = Point2::new(x + rng.random_range(0.05..3.0), rng.random_range(-2.0..2.0));
            let ends = (Point2::new(0.0, 0.0), landing);
            let hull = upper_hull(vertices.iter().copied());
            let slack = |obstacles: &[Point2]| {
                let framed =
                    FramedHop { ends, limits: (&limits, &limits), gravity: 3.711, clearance: 0.05 };
                slack_rad(&framed, obstacles.iter().copied(), &tol)
            };
            let (all, over_hull, clear) = (slack(&vertices), slack(&hull), slack(&[]));
            if all == f64::NEG_INFINITY {
                continue;
            }
            compared += 1;
            binding += usize::from(all < clear - 1e-9);
            assert!(
                (all - over_hull).abs() <= 1e-12,
                "{vertices:?} to {landing:?}: {all} {over_hull}"
            );
        }
        assert!(compared > 15_000 && binding > 2_000, "{compared} compared, {binding} binding");
    }
}
