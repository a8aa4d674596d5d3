//! The baseline that BENCHMARKS.md sets beside routes: a lattice whose edges are single exact
//! hops between lattice points (the approach of the 2.5-D hopping planners and of HPP's
//! parabola planner), searched breadth first, so its answer is the fewest hops through the
//! lattice.
//!
//! ```text
//! cargo run --release -p saltus-route --example single_hop_lattice -- SCENARIO.toml MISSIONS SPACING_M
//! ```
//!
//! Each line of MISSIONS is `id sx sy sz gx gy gz` (m); each mission is the scenario with
//! those ends, its lattice the routes' first corridor (a quarter of the s-g distance either
//! side) at `SPACING_M`. Prints `id hops hops_evaluated nodes time_s` per mission, hops `-`
//! when the lattice holds no path. `tools/routes-bench/louth.py --baseline` runs it.

use std::collections::VecDeque;
use std::error::Error;
use std::path::Path;
use std::time::Instant;

use saltus_chta::Resolution;
use saltus_format::scenario::Scenario;
use saltus_route::horizontal_m;
use saltus_terrain::Terrain;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scenario, missions, spacing] = &args[..] else {
        return Err("usage: single_hop_lattice SCENARIO.toml MISSIONS SPACING_M".into());
    };
    let base = saltus_format::scenario::read(Path::new(scenario))?;
    let spacing_m: f64 = spacing.parse()?;
    for line in std::fs::read_to_string(missions)?.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        let [id, ends @ ..] = &fields[..] else { continue };
        let v: Vec<f64> = ends.iter().map(|x| x.parse()).collect::<Result<_, _>>()?;
        let [sx, sy, sz, gx, gy, gz] = v[..] else {
            return Err(format!("{missions}: `{line}` is not `id sx sy sz gx gy gz`").into());
        };
        let mut mission = base.clone();
        (mission.start, mission.goal) = ([sx, sy, sz], [gx, gy, gz]);
        let clock = Instant::now();
        let loaded = saltus_route::load(&mission)?;
        let found = fewest_single_hops(&loaded.scenario, &loaded.terrain, spacing_m)?;
        let hops = found.hops.map_or_else(|| "-".to_owned(), |h| h.to_string());
        let time_s = clock.elapsed().as_secs_f64();
        println!("{id} {hops} {} {} {time_s:.3}", found.evaluated, found.nodes);
    }
    Ok(())
}

/// What the breadth-first search found.
struct Found {
    /// The fewest single hops from s to g through the lattice.
    hops: Option<u64>,
    /// Single hops evaluated.
    evaluated: usize,
    /// Lattice nodes, s and g included.
    nodes: usize,
}

fn fewest_single_hops(
    mission: &Scenario,
    terrain: &Terrain,
    spacing_m: f64,
) -> Result<Found, Box<dyn Error>> {
    let (s, g) = (mission.start, mission.goal);
    let nodes = saltus_route::lattice::nodes(terrain, s, g, horizontal_m(s, g) / 4.0, spacing_m);
    let points = &nodes.points;
    let (vt, vl) = mission.rules.fastest_m_s()?;
    let (z_lo, z_hi) = terrain.height_range_m(&saltus_route::region(mission));
    let reach_m = saltus_route::reach_m(vt, vl, mission.gravity_mps2, z_hi - z_lo);
    let mut depth: Vec<Option<u64>> = vec![None; points.len()];
    depth[0] = Some(0);
    let mut queue = VecDeque::from([0_usize]);
    let mut evaluated = 0;
    while let Some(a) = queue.pop_front() {
        let next = depth[a].map(|d| d + 1);
        for b in 0..points.len() {
            if depth[b].is_some() || horizontal_m(points[a], points[b]) > reach_m {
                continue;
            }
            evaluated += 1;
            if one_hop(mission, terrain, points[a], points[b]) {
                depth[b] = next;
                if b == 1 {
                    return Ok(Found { hops: next, evaluated, nodes: points.len() });
                }
                queue.push_back(b);
            }
        }
    }
    Ok(Found { hops: None, evaluated, nodes: points.len() })
}

/// Whether one hop, checked as the planner checks it, flies from `from` to `to`.
fn one_hop(mission: &Scenario, terrain: &Terrain, from: [f64; 3], to: [f64; 3]) -> bool {
    let mut leg = mission.clone();
    (leg.start, leg.goal) = (from, to);
    let Ok((slice, chain)) = saltus_mission::slice_and_chain(&leg, terrain) else {
        return false;
    };
    let mut options = saltus_mission::options(&leg);
    options.resolution = Resolution::Fixed(0);
    options.max_hops = Some(1);
    saltus_chta::plan(&chain, slice.chain_start(), slice.chain_goal(), &options)
        .is_ok_and(|p| p.is_feasible())
}
