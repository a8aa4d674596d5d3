//! Routes for the success model's objectives (`safest`, `min_success`): a dynamic programme
//! over the nodes and the hops spent.
//!
//! A leg goes from a node to one nearer the goal (horizontally) and at most a leg's reach
//! away, or straight from s to g; the graph of legs is acyclic. Each leg is known by its
//! frontier: for a count of hops, the highest predicted success of a plan of at most that
//! many. The programme visits the nodes farthest from the goal first and keeps, for each node
//! and each count of hops spent, the route there with the highest product; a route's product
//! is the product of its legs', so the best route to the goal within the budget is found
//! among every route of these legs. Legs are solved only from nodes some route reaches.

use std::cmp::Ordering;

use saltus_chta::risk::Objective;

/// A leg's frontier: `(hops, predicted success)` of the best plan of at most that many hops.
pub type Frontier = Vec<(u64, f64)>;

/// The best route found: its nodes, each leg's hops, and the product of their successes.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// The nodes from the start to the goal, both included.
    pub path: Vec<usize>,
    /// The hops of each leg along `path`.
    pub leg_hops: Vec<u64>,
    /// The predicted success of the route.
    pub product: f64,
}

/// The graph: the nodes' horizontal positions, which are the start and the goal, and how far
/// a leg may reach.
pub struct Graph<'a> {
    /// Each node's x, y, m.
    pub points: &'a [[f64; 3]],
    /// The start node.
    pub start: usize,
    /// The goal node.
    pub goal: usize,
    /// The longest leg but the direct one, horizontally, m.
    pub leg_m: f64,
    /// The most hops of a route.
    pub max_hops: u64,
}

/// The best label of a node at a count of hops: the product, the node and count it came from,
/// and the leg's hops.
#[derive(Clone, Copy)]
struct Label {
    product: f64,
    from: (usize, u64),
    leg_hops: u64,
}

impl Graph<'_> {
    fn to_goal_m(&self, i: usize) -> f64 {
        distance_m(self.points[i], self.points[self.goal])
    }

    /// Whether `a -> b` is a leg.
    fn is_leg(&self, a: usize, b: usize) -> bool {
        if a == b || b == self.start || a == self.goal {
            return false;
        }
        (a == self.start && b == self.goal)
            || (self.to_goal_m(b) < self.to_goal_m(a)
                && distance_m(self.points[a], self.points[b]) <= self.leg_m)
    }

    /// The route for `objective` (safest: the highest product within the budget; min_success:
    /// the fewest hops whose best product reaches the threshold, else the safest); `None` when
    /// no route of legs with plans reaches the goal. `frontier` solves a leg.
    ///
    /// # Errors
    /// The first error of `frontier`.
    pub fn search<E>(
        &self,
        objective: Objective,
        mut frontier: impl FnMut(usize, usize) -> Result<Frontier, E>,
    ) -> Result<Option<Found>, E> {
        let n = self.points.len();
        let budget = usize::try_from(self.max_hops).unwrap_or(usize::MAX).min(4096);
        let mut labels: Vec<Vec<Option<Label>>> = vec![vec![None; budget + 1]; n];
        labels[self.start][0] = Some(Label { product: 1.0, from: (self.start, 0), leg_hops: 0 });
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| self.to_goal_m(b).total_cmp(&self.to_goal_m(a)).then(a.cmp(&b)));
        for &a in &order {
            if a == self.goal || labels[a].iter().all(Option::is_none) {
                continue;
            }
            for b in (0..n).filter(|&b| self.is_leg(a, b)) {
                for (k, p) in frontier(a, b)? {
                    self.relax(&mut labels, (a, b), (k, p), budget);
                }
            }
        }
        Ok(self.chosen(&labels, objective))
    }

    /// Every label of `a` carried over the leg `a -> b` of `k` hops and success `p`.
    fn relax(
        &self,
        labels: &mut [Vec<Option<Label>>],
        (a, b): (usize, usize),
        (k, p): (u64, f64),
        budget: usize,
    ) {
        let Some(room) = usize::try_from(k).ok().and_then(|k| budget.checked_sub(k)) else {
            return;
        };
        let k = budget - room;
        for h in 0..=room {
            let Some(at) = labels[a][h] else { continue };
            let product = at.product * p;
            let better = labels[b][h + k].is_none_or(|l| product > l.product);
            if better {
                labels[b][h + k] = Some(Label { product, from: (a, h as u64), leg_hops: k as u64 });
            }
        }
    }

    fn chosen(&self, labels: &[Vec<Option<Label>>], objective: Objective) -> Option<Found> {
        let at_goal: Vec<(usize, f64)> = labels[self.goal]
            .iter()
            .enumerate()
            .filter_map(|(h, l)| l.map(|l| (h, l.product)))
            .collect();
        let safest =
            || at_goal.iter().copied().max_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)));
        let (hops, _) = match objective {
            Objective::MinSuccess(t) => {
                at_goal.iter().copied().find(|&(_, p)| p >= t).or_else(safest)?
            }
            _ => safest()?,
        };
        let mut path = vec![self.goal];
        let mut leg_hops = Vec::new();
        let (mut node, mut h) = (self.goal, hops);
        let product = labels[node][h]?.product;
        while node != self.start {
            let l = labels[node][h]?;
            leg_hops.push(l.leg_hops);
            (node, h) = (l.from.0, usize::try_from(l.from.1).ok()?);
            path.push(node);
        }
        path.reverse();
        leg_hops.reverse();
        Some(Found { path, leg_hops, product })
    }
}

/// Whether a route of `a` = (hops, predicted success) is better than one of `b` for
/// `objective`: safest, by its success; min_success, by reaching the threshold, then by fewer
/// hops, then by its success.
#[must_use]
pub fn better(objective: Objective, a: (u64, f64), b: (u64, f64)) -> bool {
    match objective {
        Objective::MinSuccess(t) => match (a.1 >= t, b.1 >= t) {
            (true, true) => a.0 < b.0 || (a.0 == b.0 && a.1 > b.1),
            (reaches, _) if reaches != (b.1 >= t) => reaches,
            _ => a.1 > b.1,
        },
        _ => a.1 > b.1,
    }
}

fn distance_m(a: [f64; 3], b: [f64; 3]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// A frontier with at most one point per count of hops, the best, in order of hops.
#[must_use]
pub fn normalised(mut points: Frontier) -> Frontier {
    points.sort_by(|x, y| x.0.cmp(&y.0).then(y.1.total_cmp(&x.1)));
    points.dedup_by(|later, kept| later.0 == kept.0);
    points.retain(|p| p.1.partial_cmp(&0.0) == Some(Ordering::Greater));
    points
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use std::collections::HashMap;

    use proptest::prelude::*;

    use super::*;

    /// Every route of legs by brute force: each path of the graph, each choice of a frontier
    /// point per leg, within the budget.
    fn every_route(g: &Graph<'_>, legs: &HashMap<(usize, usize), Frontier>) -> Vec<(u64, f64)> {
        let mut out = Vec::new();
        let mut stack = vec![(g.start, 0_u64, 1.0_f64)];
        while let Some((at, hops, product)) = stack.pop() {
            if at == g.goal {
                out.push((hops, product));
                continue;
            }
            for b in (0..g.points.len()).filter(|&b| g.is_leg(at, b)) {
                for &(k, p) in &legs[&(at, b)] {
                    if hops + k <= g.max_hops {
                        stack.push((b, hops + k, product * p));
                    }
                }
            }
        }
        out
    }

    fn world() -> impl Strategy<Value = (Vec<[f64; 3]>, Vec<(u64, f64)>, u64)> {
        (3_usize..8).prop_flat_map(|n| {
            (
                prop::collection::vec((0.0..60.0_f64, 0.0..40.0_f64), n),
                prop::collection::vec((1_u64..4, 0.2..1.0_f64), n * n),
                2_u64..12,
            )
                .prop_map(|(xy, legs, max_hops)| {
                    (xy.into_iter().map(|(x, y)| [x, y, 0.0]).collect(), legs, max_hops)
                })
        })
    }

    proptest! {
        #[test]
        fn the_programme_finds_the_best_route_of_every_route(
            (points, draws, max_hops) in world(),
            threshold in 0.0..1.0_f64,
            safest in any::<bool>(),
        ) {
            let n = points.len();
            let g = Graph { points: &points, start: 0, goal: n - 1, leg_m: 35.0, max_hops };
            // Each leg: a point with few hops and a safer one with one hop more.
            let legs: HashMap<(usize, usize), Frontier> = (0..n * n)
                .map(|i| {
                    let (k, p) = draws[i];
                    ((i / n, i % n), vec![(k, p * 0.9), (k + 1, p)])
                })
                .collect();
            let objective = if safest { Objective::Safest } else { Objective::MinSuccess(threshold) };
            let found = g.search(objective, |a, b| Ok::<_, ()>(legs[&(a, b)].clone())).unwrap();
            let all = every_route(&g, &legs);
            match found {
                None => prop_assert!(all.is_empty()),
                Some(f) => {
                    let hops: u64 = f.leg_hops.iter().sum();
                    prop_assert!(hops <= max_hops);
                    let along: f64 = f.path.windows(2).zip(&f.leg_hops).map(|(w, &k)| {
                        legs[&(w[0], w[1])].iter().find(|q| q.0 == k).unwrap().1
                    }).product();
                    prop_assert!((along - f.product).abs() < 1e-12);
                    let best = all.iter().map(|r| r.1).fold(0.0, f64::max);
                    let reaching = all.iter().filter(|r| r.1 >= threshold).map(|r| r.0).min();
                    match (safest, reaching) {
                        (false, Some(fewest)) => {
                            prop_assert_eq!(hops, fewest);
                            prop_assert!(f.product >= threshold);
                        }
                        _ => prop_assert!((f.product - best).abs() < 1e-12),
                    }
                }
            }
        }
    }

    #[test]
    fn min_success_prefers_reaching_the_threshold_then_fewer_hops_then_success() {
        let m = Objective::MinSuccess(0.9);
        assert!(better(m, (9, 0.91), (5, 0.89)));
        assert!(better(m, (5, 0.91), (6, 0.99)));
        assert!(better(m, (5, 0.95), (5, 0.92)));
        assert!(better(m, (9, 0.5), (5, 0.4)), "below it, the safer");
        assert!(!better(m, (5, 0.89), (9, 0.91)));
        assert!(better(Objective::Safest, (9, 0.6), (3, 0.5)));
    }

    #[test]
    fn a_frontier_keeps_the_best_point_of_each_count() {
        let f = normalised(vec![(3, 0.5), (2, 0.4), (3, 0.7), (4, 0.0)]);
        assert_eq!(f, vec![(2, 0.4), (3, 0.7)]);
    }
}
