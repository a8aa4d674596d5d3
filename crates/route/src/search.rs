//! The search over waypoints: A* whose edges (legs) are solved lazily.
//!
//! Every pair of nodes is a candidate leg with a lower bound on its cost. A leg enters the
//! queue with its bound; only when it comes out first is it solved (a CHTA plan on its own
//! slice), and it goes back in with its true cost, or not at all when it has no plan. With a
//! consistent heuristic (each leg's bound is admissible and obeys the triangle inequality),
//! the first time the goal leaves the queue with a solved cost, that cost is the least over
//! every path of the graph (lazy weighted A* with weight 1: Cohen, Phillips and Likhachev,
//! 2014), and the legs solved are those the search could not rule out by their bounds.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The cost of a leg or a route: hops first, then the sum of take-off speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    /// Hops.
    pub hops: u64,
    /// Sum of the take-off speeds, m/s.
    pub speed_sum: f64,
}

impl Cost {
    /// No hop.
    pub const ZERO: Self = Self { hops: 0, speed_sum: 0.0 };

    /// The costs one after the other.
    #[must_use]
    pub fn then(self, next: Self) -> Self {
        Self { hops: self.hops + next.hops, speed_sum: self.speed_sum + next.speed_sum }
    }

    /// Lexicographic order: fewer hops, then the smaller speed sum.
    #[must_use]
    pub fn cmp_lex(&self, other: &Self) -> Ordering {
        self.hops.cmp(&other.hops).then(self.speed_sum.total_cmp(&other.speed_sum))
    }
}

/// What one search found.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// The nodes of the least-cost path from the start to the goal, both included.
    pub path: Vec<usize>,
    /// Its cost.
    pub cost: Cost,
}

/// How a search ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ended {
    /// The least-cost path over the whole graph.
    Found(Found),
    /// No path: every leg that could lie on one was solved and none connects the goal.
    NoPath,
    /// The leg budget ran out first; the best path known by then, if any (not proven least).
    Budget(Option<Found>),
}

/// One queue entry: a leg `from -> to`, solved or with its bound only.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// The cost so far plus the heuristic at `to`.
    estimate: Cost,
    /// The cost at `to` through this leg (with the leg's bound when unsolved).
    cost: Cost,
    to: usize,
    from: usize,
    solved: bool,
}

impl Entry {
    /// Smaller estimates first; among equal ones the deeper entry (more hops so far), then
    /// solved before unsolved, then the lower node indices, so the order is total and the
    /// search deterministic.
    fn order(&self, other: &Self) -> Ordering {
        self.estimate
            .cmp_lex(&other.estimate)
            .then(other.cost.hops.cmp(&self.cost.hops))
            .then(other.solved.cmp(&self.solved))
            .then(self.to.cmp(&other.to))
            .then(self.from.cmp(&other.from))
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.order(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap pops the greatest: the least-ordered entry must be the greatest.
        other.order(self)
    }
}

/// The graph the search runs on: `nodes` nodes, a bound on each leg, and the solver.
pub struct Graph<B, S, K> {
    /// Number of nodes.
    pub nodes: usize,
    /// The start node.
    pub start: usize,
    /// The goal node.
    pub goal: usize,
    /// A lower bound on the cost of leg `(from, to)`, consistent: `bound(a, c)` is at most
    /// `bound(a, b)` then `bound(b, c)`.
    pub bound: B,
    /// Solves leg `(from, to)`: its cost, `None` when it has no plan. The third argument,
    /// when given, is the most hops the leg can have and still be of use to the search: the
    /// solver may answer `None` for a leg that needs more (and must not cache that as "no
    /// plan": a later search may allow it more).
    pub solve: S,
    /// Whether leg `(from, to)` is known already: solving it again takes nothing from the
    /// budget.
    pub known: K,
    /// Whether a path of as few hops and a smaller speed sum is still sought once one is
    /// known (the least cost, lexicographic); else the first path found with the fewest hops
    /// is kept, and no leg is solved that could only lower the speed sum.
    pub least_speed: bool,
}

impl<B, S, K, E> Graph<B, S, K>
where
    B: Fn(usize, usize) -> Cost,
    S: FnMut(usize, usize, Option<u64>) -> Result<Option<Cost>, E>,
    K: Fn(usize, usize) -> bool,
{
    /// The least-cost path from `start` to `goal`, solving at most `max_legs` legs not known
    /// already; returns how it ended and the legs it solved anew. The direct leg is solved
    /// first: its cost bounds the search from the start.
    ///
    /// # Errors
    /// The first error of the solver.
    pub fn search(&mut self, max_legs: usize) -> Result<(Ended, usize), E> {
        let (start, goal) = (self.start, self.goal);
        if start == goal {
            return Ok((Ended::Found(Found { path: vec![start], cost: Cost::ZERO }), 0));
        }
        if max_legs == 0 && !(self.known)(start, goal) {
            return Ok((Ended::Budget(None), 0));
        }
        let solved = usize::from(!(self.known)(start, goal));
        let best =
            (self.solve)(start, goal, None)?.map(|c| Found { path: vec![start, goal], cost: c });
        let mut run =
            Run { best, solved, settled: vec![None; self.nodes], queue: BinaryHeap::new() };
        run.queue.push(Entry {
            estimate: self.to_goal(start),
            cost: Cost::ZERO,
            to: start,
            from: start,
            solved: true,
        });
        while let Some(e) = run.queue.pop() {
            if run.settled[e.to].is_some() {
                continue;
            }
            if !self.beats_best(&e.estimate, &run.best) {
                break;
            }
            if !e.solved {
                if let Some(ended) = self.solve_leg(&mut run, e, max_legs)? {
                    return Ok((ended, run.solved));
                }
                continue;
            }
            run.settled[e.to] = Some((e.cost, e.from));
            if e.to == goal {
                let path = path_to(&run.settled, start, goal);
                return Ok((Ended::Found(Found { path, cost: e.cost }), run.solved));
            }
            self.expand(&mut run, e);
        }
        Ok((run.best.map_or(Ended::NoPath, Ended::Found), run.solved))
    }

    /// The bound from `v` to the goal: none at the goal itself.
    fn to_goal(&self, v: usize) -> Cost {
        if v == self.goal { Cost::ZERO } else { (self.bound)(v, self.goal) }
    }

    /// Whether a path of cost `c` would beat `best`: by the least cost with `least_speed`,
    /// else by fewer hops only.
    fn beats_best(&self, c: &Cost, best: &Option<Found>) -> bool {
        best.as_ref().is_none_or(|b| {
            if self.least_speed {
                c.cmp_lex(&b.cost) == Ordering::Less
            } else {
                c.hops < b.cost.hops
            }
        })
    }

    /// Solves the leg of the unsolved entry `e`: a route to the goal through it that beats
    /// the best becomes the best, any other goes back in the queue, solved, while it can
    /// still beat it. `Budget` when the leg is not known and the budget is spent.
    fn solve_leg(&mut self, run: &mut Run, e: Entry, max_legs: usize) -> Result<Option<Ended>, E> {
        let fresh = !(self.known)(e.from, e.to);
        if fresh && run.solved == max_legs {
            return Ok(Some(Ended::Budget(run.best.take())));
        }
        run.solved += usize::from(fresh);
        let before = run.settled[e.from].map_or(Cost::ZERO, |s| s.0);
        let after = self.to_goal(e.to);
        // A leg is of use only while the route through it can beat the best: fewer hops
        // than it (as many, by speed), with the hops still needed after it.
        let allowed = run.best.as_ref().map(|b| {
            let within = b.cost.hops - u64::from(!self.least_speed);
            within.saturating_sub(before.hops + after.hops)
        });
        if let Some(leg) = (self.solve)(e.from, e.to, allowed)? {
            let cost = before.then(leg);
            let estimate = cost.then(after);
            if e.to == self.goal && self.beats_best(&cost, &run.best) {
                let mut path = path_to(&run.settled, self.start, e.from);
                path.push(self.goal);
                run.best = Some(Found { path, cost });
            } else if self.beats_best(&estimate, &run.best) {
                run.queue.push(Entry { estimate, cost, solved: true, ..e });
            }
        }
        Ok(None)
    }

    /// Queues, with its bound, each leg from the node `e` settled to a node not settled yet
    /// while the route through it can still beat the best.
    fn expand(&self, run: &mut Run, e: Entry) {
        for next in (0..self.nodes).filter(|&m| run.settled[m].is_none() && m != e.to) {
            // The direct leg is solved already; it is `best` when it has a plan.
            if e.to == self.start && next == self.goal {
                continue;
            }
            let cost = e.cost.then((self.bound)(e.to, next));
            let estimate = cost.then(self.to_goal(next));
            if self.beats_best(&estimate, &run.best) {
                run.queue.push(Entry { estimate, cost, to: next, from: e.to, solved: false });
            }
        }
    }
}

/// A search under way: the best path known, the legs solved anew, each settled node's cost
/// and predecessor, and the queue.
struct Run {
    best: Option<Found>,
    solved: usize,
    settled: Vec<Option<(Cost, usize)>>,
    queue: BinaryHeap<Entry>,
}

/// The settled path from `start` to `to`, by each node's predecessor.
fn path_to(settled: &[Option<(Cost, usize)>], start: usize, to: usize) -> Vec<usize> {
    let mut path = vec![to];
    let mut at = to;
    while at != start {
        at = settled[at].map_or(start, |s| s.1);
        path.push(at);
    }
    path.reverse();
    path
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use std::collections::HashMap;

    use proptest::prelude::*;

    use super::*;

    /// Nodes on a plane, a leg's bound from their distance over a reach, and each leg's true
    /// cost at least its bound (or no plan), from the test's draws.
    #[derive(Debug)]
    struct World {
        points: Vec<(f64, f64)>,
        reach: f64,
        legs: HashMap<(usize, usize), Option<Cost>>,
    }

    impl World {
        fn bound(&self, a: usize, b: usize) -> Cost {
            let (p, q) = (self.points[a], self.points[b]);
            let d = (p.0 - q.0).hypot(p.1 - q.1);
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "small")]
            let hops = ((d / self.reach).ceil() as u64).max(1);
            Cost { hops, speed_sum: 0.1 * d.sqrt() }
        }
    }

    fn world() -> impl Strategy<Value = World> {
        (3_usize..12).prop_flat_map(|n| {
            (
                prop::collection::vec((0.0..100.0_f64, 0.0..100.0_f64), n),
                prop::collection::vec((any::<bool>(), 0_u64..4, 0.0..5.0_f64), n * n),
            )
                .prop_map(move |(points, draws)| {
                    let mut w = World { points, reach: 30.0, legs: HashMap::new() };
                    for a in 0..n {
                        for b in (0..n).filter(|&b| b != a) {
                            let (ok, extra, speed) = draws[a * n + b];
                            let lb = w.bound(a, b);
                            let cost =
                                Cost { hops: lb.hops + extra, speed_sum: lb.speed_sum + speed };
                            w.legs.insert((a, b), ok.then_some(cost));
                        }
                    }
                    w
                })
        })
    }

    /// Dijkstra over every leg, solved up front: the reference.
    fn brute_force(w: &World, start: usize, goal: usize) -> Option<Cost> {
        let n = w.points.len();
        let mut best: Vec<Option<Cost>> = vec![None; n];
        let mut done = vec![false; n];
        best[start] = Some(Cost::ZERO);
        loop {
            let next = (0..n)
                .filter(|&i| !done[i] && best[i].is_some())
                .min_by(|&a, &b| best[a].unwrap().cmp_lex(&best[b].unwrap()));
            let a = next?;
            if a == goal {
                return best[a];
            }
            done[a] = true;
            for b in (0..n).filter(|&b| b != a) {
                if let Some(leg) = w.legs[&(a, b)] {
                    let c = best[a].unwrap().then(leg);
                    if best[b].is_none_or(|o| c.cmp_lex(&o) == Ordering::Less) {
                        best[b] = Some(c);
                    }
                }
            }
        }
    }

    proptest! {
        #[test]
        fn the_lazy_search_finds_the_least_cost_of_every_leg_solved(
            w in world(),
            least_speed in any::<bool>(),
            within_allowed in any::<bool>(),
        ) {
            let (start, goal) = (0, w.points.len() - 1);
            let mut calls = 0;
            let mut graph = Graph {
                nodes: w.points.len(),
                start,
                goal,
                bound: |a, b| w.bound(a, b),
                // A solver that answers no plan for a leg with more hops than the search
                // allows finds the same routes.
                solve: |a, b, allowed: Option<u64>| {
                    calls += 1;
                    let leg = w.legs[&(a, b)];
                    let over = |c: &Cost| within_allowed && allowed.is_some_and(|m| c.hops > m);
                    Ok::<_, ()>(leg.filter(|c| !over(c)))
                },
                known: |_, _| false,
                least_speed,
            };
            let (ended, solved) = graph.search(usize::MAX).unwrap();
            let expected = brute_force(&w, start, goal);
            match ended {
                Ended::Found(f) => {
                    let e = expected.unwrap();
                    prop_assert_eq!(f.cost.hops, e.hops);
                    if least_speed {
                        prop_assert!((f.cost.speed_sum - e.speed_sum).abs() < 1e-9);
                    }
                    let along = f.path.windows(2).fold(Cost::ZERO, |c, p| c.then(w.legs[&(p[0], p[1])].unwrap()));
                    prop_assert_eq!(along.hops, f.cost.hops);
                    prop_assert!((along.speed_sum - f.cost.speed_sum).abs() < 1e-9);
                    prop_assert_eq!(f.path.first(), Some(&start));
                    prop_assert_eq!(f.path.last(), Some(&goal));
                }
                Ended::NoPath => prop_assert!(expected.is_none()),
                Ended::Budget(_) => prop_assert!(false, "no budget was set"),
            }
            prop_assert_eq!(solved, calls);
            let n = w.points.len();
            prop_assert!(solved <= n * (n - 1));
        }

        #[test]
        fn a_spent_budget_is_said_and_never_solves_more(w in world(), budget in 1_usize..6) {
            let mut calls = 0;
            let mut graph = Graph {
                nodes: w.points.len(),
                start: 0,
                goal: w.points.len() - 1,
                bound: |a, b| w.bound(a, b),
                solve: |a, b, _| {
                    calls += 1;
                    Ok::<_, ()>(w.legs[&(a, b)])
                },
                known: |_, _| false,
                least_speed: true,
            };
            let (ended, solved) = graph.search(budget).unwrap();
            prop_assert!(solved <= budget);
            prop_assert_eq!(solved, calls);
            if let Ended::Budget(_) = ended {
                prop_assert_eq!(solved, budget);
            }
        }
    }

    #[test]
    fn a_detour_beats_a_direct_leg_that_has_no_plan() {
        let w = World {
            points: vec![(0.0, 0.0), (50.0, 20.0), (100.0, 0.0)],
            reach: 30.0,
            legs: HashMap::from([
                ((0, 2), None),
                ((0, 1), Some(Cost { hops: 2, speed_sum: 12.0 })),
                ((1, 2), Some(Cost { hops: 3, speed_sum: 15.0 })),
                ((1, 0), None),
                ((2, 0), None),
                ((2, 1), None),
            ]),
        };
        let mut graph = Graph {
            nodes: 3,
            start: 0,
            goal: 2,
            bound: |a, b| w.bound(a, b),
            solve: |a, b, _| Ok::<_, ()>(w.legs[&(a, b)]),
            known: |_, _| false,
            least_speed: true,
        };
        let (ended, _) = graph.search(100).unwrap();
        assert_eq!(
            ended,
            Ended::Found(Found { path: vec![0, 1, 2], cost: Cost { hops: 5, speed_sum: 27.0 } })
        );
    }
}
