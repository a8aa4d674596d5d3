//! Whole plans on random chains: every hop passes the independent checker, the lazy pruned
//! search equals the full graph, raising a speed bound never adds hops, and the mirror image
//! of a mission needs the same hops.

use super::support;

use std::cmp::Ordering;

use crate::graph::{Cost, HopGraph, Search};
use crate::{Options, Outcome, Resolution, Split, plan};
use proptest::prelude::*;
use saltus_geom::{Chain, HopLimits, SegmentLimits};
use support::{Mission, arb_mission, verify};

fn options(k: usize, split: Split) -> Options {
    Options { resolution: Resolution::Fixed(k), split, ..Options::default() }
}

/// Either split, drawn as a bool (`true` the paper's).
fn arb_split() -> impl Strategy<Value = Split> {
    any::<bool>().prop_map(|paper| if paper { Split::Paper } else { Split::Equal })
}

fn hops_of(m: &Mission, chain: &Chain, k: usize) -> Option<usize> {
    let p = plan(chain, m.start, m.goal, &options(k, Split::Equal)).expect("on the chain");
    p.is_feasible().then(|| p.hops().len())
}

/// Dijkstra over every node pair, no pruning, no laziness: the reference, the goal's cost.
fn full_search(graph: &HopGraph<'_>) -> Option<Cost> {
    full_costs(graph)[graph.goal()]
}

/// The reference's cost of every node.
fn full_costs(graph: &HopGraph<'_>) -> Vec<Option<Cost>> {
    let n = graph.nodes().len();
    let edges: Vec<Vec<(usize, u32, f64)>> = (0..n)
        .map(|a| {
            (0..n)
                .filter(|&b| b != a)
                .filter_map(|b| graph.edge(a, b).ok().map(|e| (b, e.hops, e.speed_sum)))
                .collect()
        })
        .collect();
    let cmp = |x: &Cost, y: &Cost| x.hops.cmp(&y.hops).then(x.speed_sum.total_cmp(&y.speed_sum));
    let mut best: Vec<Option<Cost>> = vec![None; n];
    let mut done = vec![false; n];
    best[graph.start()] = Some(Cost { hops: 0, speed_sum: 0.0 });
    loop {
        let next = (0..n)
            .filter(|&i| !done[i] && best[i].is_some())
            .min_by(|&a, &b| cmp(&best[a].unwrap(), &best[b].unwrap()));
        let Some(u) = next else { break };
        done[u] = true;
        let cu = best[u].unwrap();
        for &(v, h, s) in &edges[u] {
            let c = Cost { hops: cu.hops + u64::from(h), speed_sum: cu.speed_sum + s };
            if best[v].is_none_or(|b| cmp(&c, &b) == Ordering::Less) {
                best[v] = Some(c);
            }
        }
    }
    best
}

/// The nodes a search within `bound` hops reaches: those whose fewest hops (by the reference)
/// plus the hops still needed at least, ceil((|x - x_goal| - length tolerance) / reach), stay
/// within it.
fn reachable_within(graph: &HopGraph<'_>, costs: &[Option<Cost>], bound: u64) -> Vec<usize> {
    let goal_x = graph.nodes()[graph.goal()].point.x;
    let (reach, length) = (graph.max_reach_m(), graph.tolerances().length_m);
    (0..costs.len())
        .filter(|&i| {
            let d = (graph.nodes()[i].point.x - goal_x).abs() - length;
            let needed = if d > 0.0 { (d / reach).ceil() as u64 } else { 0 };
            costs[i].is_some_and(|c| c.hops + needed <= bound)
        })
        .collect()
}

fn with_limits(chain: &Chain, f: impl Fn(usize, &SegmentLimits) -> SegmentLimits) -> Chain {
    let segments = chain.segments().iter().enumerate().map(|(i, s)| f(i, s)).collect();
    Chain::new(chain.gravity(), chain.clearance(), chain.vertices().to_vec(), segments)
        .expect("still valid")
}

proptest! {
    // About a quarter of random missions are feasible: 4000 cases check about a thousand plans.
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn every_planned_hop_passes_the_independent_checker(
        m in prop_oneof![arb_mission(8, false), arb_mission(8, true)],
        split in arb_split(),
    ) {
        let p = plan(&m.chain, m.start, m.goal, &options(m.k, split)).expect("on the chain");
        if let Err(v) = verify(&m.chain, &p) {
            return Err(TestCaseError::fail(format!("{v}\nplan: {:#?}", p.hops())));
        }
        for h in p.hops() {
            prop_assert!(h.takeoff_speed.is_finite() && h.landing_speed.is_finite() && h.flight_time_s > 0.0);
        }
        if let Outcome::Infeasible(u) = &p.outcome {
            prop_assert!(u.reachable_nodes >= 1 && u.distance_to_goal_m.is_finite());
        }
    }

}

proptest! {
    // Automatic resolution runs up to eight searches of up to millions of node pairs.
    #![proptest_config(ProptestConfig::with_cases(100))]

    #[test]
    fn automatic_resolution_plans_pass_the_checker(m in arb_mission(5, true)) {
        let p = plan(&m.chain, m.start, m.goal, &Options::default()).expect("on the chain");
        prop_assert!(verify(&m.chain, &p).is_ok());
        // k + 1 doubles, so the hop count never rises from round to round.
        let counts: Vec<u64> = p.rounds.iter().filter_map(|r| r.hops).collect();
        prop_assert!(counts.windows(2).all(|w| w[1] <= w[0]), "{:?}", p.rounds);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The goal-directed search (A*), with and without a hop bound, and the Dijkstra of
    /// earlier versions, against the full unpruned graph: the same hops and total speeds.
    #[test]
    fn the_pruned_lazy_search_equals_the_full_graph(
        m in prop_oneof![arb_mission(6, true), arb_mission(8, false)],
        split in arb_split(),
    ) {
        let start = m.chain.locate(m.start, 1e-6).unwrap();
        let goal = m.chain.locate(m.goal, 1e-6).unwrap();
        let graph = HopGraph::new(&m.chain, m.k, start, goal, split, Default::default());
        let full = full_search(&graph);
        let same = |found: Search, what: &str| -> Result<(), TestCaseError> {
            match (found, full) {
                (Search::Found { cost, .. }, Some(f)) => {
                    prop_assert_eq!(cost.hops, f.hops, "{}", what);
                    prop_assert!((cost.speed_sum - f.speed_sum).abs() <= 1e-9 * (1.0 + f.speed_sum), "{}", what);
                }
                (Search::Unreachable { .. }, None) => {}
                (a, b) => prop_assert!(false, "{what} {a:?} vs full {b:?}"),
            }
            Ok(())
        };
        let (astar, _) = graph.search();
        let (dijkstra, _) = graph.search_dijkstra();
        same(astar, "A*")?;
        same(dijkstra, "Dijkstra")?;
        if let Some(f) = full {
            // Bounded at the optimum it finds it.
            same(graph.search_within(f.hops).0, "A* within the optimum")?;
        }
        // Below the optimum (or with no path at all), a bounded search reaches exactly the
        // nodes the bound allows.
        let costs = full_costs(&graph);
        for bound in 0..full.map_or(4, |f| f.hops) {
            match graph.search_within(bound).0 {
                Search::Unreachable { reachable } => {
                    prop_assert_eq!(reachable, reachable_within(&graph, &costs, bound), "within {}", bound);
                }
                found => prop_assert!(false, "within {bound}: {found:?}"),
            }
        }
    }

    #[test]
    fn raising_a_speed_bound_never_adds_hops(
        m in arb_mission(6, false),
        which in 0usize..4, seg in 0usize..6, factor in 1.0..2.0f64,
    ) {
        let seg = seg % m.chain.segments().len();
        let raised = with_limits(&m.chain, |i, s| {
            let bump = |l: HopLimits| {
                let mut l = l;
                match which % 2 {
                    0 => l.max_takeoff_speed *= factor,
                    _ => l.max_landing_speed *= factor,
                }
                l
            };
            if i != seg { return *s; }
            if which < 2 { SegmentLimits { forward: bump(s.forward), ..*s } }
            else { SegmentLimits { reverse: s.reverse.map(bump), ..*s } }
        });
        let before = hops_of(&m, &m.chain, m.k);
        let after = hops_of(&m, &raised, m.k);
        match (before, after) {
            (Some(b), Some(a)) => prop_assert!(a <= b, "{b} hops became {a}"),
            (Some(b), None) => prop_assert!(false, "{b} hops became infeasible"),
            _ => {}
        }
    }

    #[test]
    fn the_mirror_image_needs_the_same_hops(m in arb_mission(6, true)) {
        let mirrored = m.chain.mirrored_x().expect("reverse limits everywhere");
        let o = options(m.k, Split::Equal);
        let there = plan(&m.chain, m.start, m.goal, &o).unwrap();
        let back = plan(&mirrored, m.start.mirrored_x(), m.goal.mirrored_x(), &o).unwrap();
        prop_assert_eq!(there.is_feasible(), back.is_feasible());
        prop_assert_eq!(there.hops().len(), back.hops().len());
        let (a, b) = (there.total_takeoff_speed(), back.total_takeoff_speed());
        prop_assert!((a - b).abs() <= 1e-6 * (1.0 + a), "{a} vs {b}");
        prop_assert!(verify(&mirrored, &back).is_ok());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// At a fixed k, `max_hops` at the plan's own hops or above gives the same hops and speeds,
    /// and one below no plan: the same node set, searched within the bound. The automatic
    /// resolution never answers more hops than the bound; its rounds go otherwise once a bound
    /// hides the coarse paths (a round without a path looks for windows toward the goal), so
    /// it may find fewer hops than without the bound (the seed of `c73b67fe` in the
    /// regressions: 2 hops within 2, 3 without).
    #[test]
    fn a_hop_bound_keeps_the_plans_within_it_and_only_those(m in arb_mission(5, false)) {
        for resolution in [Resolution::Fixed(m.k), Resolution::Fixed(2 * m.k + 1), Options::default().resolution] {
            let free = Options { resolution, ..Options::default() };
            let p = plan(&m.chain, m.start, m.goal, &free).unwrap();
            let Outcome::Feasible(hops) = &p.outcome else { continue };
            let n = hops.len() as u64;
            let below = n.checked_sub(1).map(|b| (b, false));
            for (max_hops, same) in [(n, true), (n + 3, true)].into_iter().chain(below) {
                let bounded = Options { max_hops: Some(max_hops), ..free };
                let q = plan(&m.chain, m.start, m.goal, &bounded).unwrap();
                let at = format!("within {max_hops} at {resolution:?}, {n} without");
                prop_assert!(q.hops().len() as u64 <= max_hops, "{} hops {at}", q.hops().len());
                if !matches!(resolution, Resolution::Fixed(_)) {
                    continue;
                }
                if same {
                    prop_assert_eq!(q.hops().len(), hops.len(), "{}", at);
                    prop_assert!((q.total_takeoff_speed() - p.total_takeoff_speed()).abs() <= 1e-9 * n as f64);
                } else {
                    prop_assert!(!q.is_feasible(), "{} hops {at}", q.hops().len());
                }
            }
        }
    }
}
