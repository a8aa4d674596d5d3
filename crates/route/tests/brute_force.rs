//! Routes on generated plains with walls across them, against a brute force over the same
//! lattice: every leg of every pair of nodes solved as the search solves its legs, then the
//! fewest hops by Dijkstra.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use std::collections::BinaryHeap;

use proptest::prelude::*;
use saltus_chta::Resolution;
use saltus_format::scenario::{Scenario, WaypointsFile};
use saltus_route::{Budget, Outcome, horizontal_m, lattice};
use saltus_terrain::{Grid, Terrain};

const COLS: usize = 81;
const ROWS: usize = 41;

/// A wall: x from, x to, y from, y to (m), 60 m high: no hop under the Mars rules rises 14 m.
type Wall = (f64, f64, f64, f64);

fn plain(walls: &[Wall]) -> Terrain {
    let heights = (0..ROWS).flat_map(|r| {
        let y = (ROWS - 1 - r) as f64;
        (0..COLS).map(move |c| {
            let x = c as f64;
            let on = walls.iter().any(|w| (w.0..=w.1).contains(&x) && (w.2..=w.3).contains(&y));
            Some(if on { 60.0 } else { 0.02 * (x / 5.0).sin() * (y / 3.0).cos() })
        })
    });
    let grid = Grid::new(COLS, ROWS, (0.0, (ROWS - 1) as f64), (1.0, 1.0), heights).unwrap();
    Terrain::from_grid(grid)
}

fn scenario(terrain: &Terrain) -> Scenario {
    let on = |x: f64, y: f64| [x, y, terrain.height_at(x, y).unwrap()];
    let mut s = Scenario::paper_mars("plain.asc".into(), on(5.0, 20.0), on(75.0, 20.0));
    s.waypoints = WaypointsFile {
        corridor_m: Some(10.0),
        max_corridor_m: Some(20.0),
        spacing_m: Some(10.0),
        max_nodes: None,
        max_legs: Some(100_000),
    };
    s
}

/// The hops of the leg from `a` to `b` as the search plans it: the direct leg as `saltus plan`
/// plans it, any other at one round of the automatic resolution's second k.
fn leg_hops(
    s: &Scenario,
    terrain: &Terrain,
    (a, b): ([f64; 3], [f64; 3]),
    direct: bool,
) -> Option<u64> {
    let mut leg = s.clone();
    (leg.start, leg.goal) = (a, b);
    let (slice, chain) = saltus_mission::slice_and_chain(&leg, terrain).ok()?;
    let plan = if direct {
        saltus_mission::plan_checked(&leg, terrain, &slice, &chain, None).ok()?
    } else {
        let mut options = saltus_mission::options(&leg);
        let first = saltus_chta::plan::initial_points_per_segment(&chain);
        let second = 2 * first + 1;
        let fits = saltus_chta::plan::node_count(&chain, second) <= options.max_nodes;
        options.resolution = Resolution::Fixed(if fits { second } else { first });
        saltus_chta::plan(&chain, slice.chain_start(), slice.chain_goal(), &options).ok()?
    };
    plan.is_feasible().then(|| plan.hops().len() as u64)
}

/// The fewest hops from s to g over every leg between the widest corridor's nodes.
fn brute_force(s: &Scenario, terrain: &Terrain) -> Option<u64> {
    let budget = Budget::new(&s.waypoints, horizontal_m(s.start, s.goal));
    let nodes = lattice::nodes(terrain, s.start, s.goal, budget.max_corridor_m, budget.spacing_m);
    let n = nodes.points.len();
    let legs: Vec<Vec<Option<u64>>> = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| {
                    let ends = (nodes.points[a], nodes.points[b]);
                    (a != b).then(|| leg_hops(s, terrain, ends, (a, b) == (0, 1))).flatten()
                })
                .collect()
        })
        .collect();
    let mut best = vec![u64::MAX; n];
    let mut heap = BinaryHeap::from([std::cmp::Reverse((0_u64, 0_usize))]);
    best[0] = 0;
    while let Some(std::cmp::Reverse((h, a))) = heap.pop() {
        if a == 1 {
            return Some(h);
        }
        if h > best[a] {
            continue;
        }
        for (b, leg) in legs[a].iter().enumerate() {
            if let Some(k) = leg.filter(|&k| h + k < best[b]) {
                best[b] = h + k;
                heap.push(std::cmp::Reverse((h + k, b)));
            }
        }
    }
    None
}

fn walls() -> impl Strategy<Value = Vec<Wall>> {
    let wall = (20.0..58.0_f64, 1.0..4.0_f64, 0.0..40.0_f64, 5.0..40.0_f64)
        .prop_map(|(x, w, y, h)| (x, x + w, y, (y + h).min(40.0)));
    prop::collection::vec(wall, 0..3)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    #[test]
    fn a_route_is_found_whenever_the_brute_force_finds_one_and_has_no_more_hops(walls in walls()) {
        let terrain = plain(&walls);
        let s = scenario(&terrain);
        let route = saltus_route::plan_on(&s, &terrain).unwrap();
        let fewest = brute_force(&s, &terrain);
        match (&route.outcome, fewest) {
            (Outcome::Found(legs), Some(bound)) => {
                let hops: u64 = legs.iter().map(|l| l.plan.hops().len() as u64).sum();
                prop_assert!(hops <= bound, "{hops} hops against the brute force's {bound}");
                if let Some(line) = route.report.search.line_hops {
                    prop_assert!(hops <= line);
                }
                let mut at = s.start;
                for leg in legs {
                    prop_assert_eq!(&leg.slice.start[..2], &at[..2], "the legs join");
                    at = leg.slice.goal;
                    saltus_mission::check_plan(&leg.chain, &leg.plan).unwrap();
                }
                prop_assert_eq!(&at[..2], &s.goal[..2]);
            }
            (Outcome::NotFound, None) => {}
            (Outcome::Found(_), None) => prop_assert!(false, "a route the brute force has not"),
            (Outcome::NotFound, Some(h)) => {
                prop_assert!(false, "no route, but the brute force has one of {} hops: {}", h, route.not_found_reason());
            }
        }
    }
}

#[test]
fn a_wall_across_the_whole_plain_has_no_route_and_no_brute_force_path() {
    let terrain = plain(&[(40.0, 42.0, 0.0, 40.0)]);
    let s = scenario(&terrain);
    let route = saltus_route::plan_on(&s, &terrain).unwrap();
    assert!(matches!(route.outcome, Outcome::NotFound), "{:?}", route.report);
    assert_eq!(brute_force(&s, &terrain), None);
    assert!(route.not_found_reason().contains("every corridor"), "{}", route.not_found_reason());
}
