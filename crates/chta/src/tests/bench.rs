//! Graph build plus search on chains of 10 to 100 000 nodes at a fixed node spacing (0.5 m:
//! vertices every metre, one point inside each segment): the goal-directed search (A*) next to
//! the Dijkstra of earlier versions and a deliberately literal Algorithm 3 (every node pair,
//! every vertex), kept here only as baselines. Then the whole automatic resolution on the
//! Mars scenario's chain (`mars-chain.json`, sliced from `configs/mars.toml`) next to the
//! rounds of earlier versions (k = 0, 1, 3, each a Dijkstra from nothing). Edges evaluated by
//! each are printed before the timings.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::hint::black_box;

use super::support::chain_json;
use crate::graph::{HopGraph, Search};
use crate::hop::{self, ForwardHop};
use crate::{Options, Split, Tolerances};
use criterion::{BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use saltus_geom::{Chain, ChainPlace, Cone, Direction, HopEnd, HopLimits, Point2, SegmentLimits};

const G: f64 = 3.711;

/// Rolling terrain: vertices every metre, slopes within +-12 deg, with Mars limits relative
/// to the slope both ways.
fn chain(nodes: usize) -> Chain {
    let segments = (nodes.max(3) - 1) / 2;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut vertices = vec![Point2::new(0.0, 0.0)];
    let mut slope: f64 = 0.0;
    for _ in 0..segments {
        slope = (slope + rng.random_range(-4.0..4.0f64)).clamp(-12.0, 12.0);
        let last = vertices[vertices.len() - 1];
        vertices.push(Point2::new(last.x + 1.0, last.z + slope.to_radians().tan()));
    }
    let limits = vertices
        .windows(2)
        .map(|w| {
            let a = (w[1].z - w[0].z).atan2(w[1].x - w[0].x).to_degrees();
            let cone = |lo: f64, hi: f64| Cone::new(lo.to_radians(), hi.to_radians()).unwrap();
            let l = |t: (f64, f64), d: (f64, f64)| HopLimits {
                takeoff: cone(t.0, t.1),
                max_takeoff_speed: 10.0,
                landing: cone(d.0, d.1),
                max_landing_speed: 10.0,
            };
            SegmentLimits {
                forward: l((a + 60.0, a + 90.0), (a - 90.0, a - 60.0)),
                reverse: Some(l((a + 90.0, a + 120.0), (a - 180.0 + 60.0, a - 180.0 + 90.0))),
            }
        })
        .collect();
    Chain::new(G, 0.05, vertices, limits).unwrap()
}

fn ends(chain: &Chain) -> (ChainPlace, ChainPlace) {
    (ChainPlace::Vertex(0), ChainPlace::Vertex(chain.vertices().len() - 1))
}

/// Hops found and edges evaluated by A* (`dijkstra` false) or the Dijkstra baseline.
fn fast(chain: &Chain, dijkstra: bool) -> (Option<u64>, u64) {
    let (s, g) = ends(chain);
    let graph = HopGraph::new(chain, 1, s, g, Split::Equal, Tolerances::default());
    let (found, stats) = if dijkstra { graph.search_dijkstra() } else { graph.search() };
    let hops = match found {
        Search::Found { cost, .. } => Some(cost.hops),
        Search::Unreachable { .. } => None,
    };
    (hops, stats.edges_evaluated)
}

/// The Mars scenario's chain, start and goal from the chain file.
fn mars_chain() -> (Chain, Point2, Point2) {
    chain_json::parse(include_str!("mars-chain.json"))
}

/// The automatic resolution of earlier versions on the Mars chain: k = 0, 1, 3, each a
/// Dijkstra over a graph built from nothing. Returns the hops of each round and the edges.
fn mars_rounds_before(chain: &Chain, s: Point2, g: Point2) -> (Vec<Option<u64>>, u64) {
    let (s, g) = (chain.locate(s, 1e-6).unwrap(), chain.locate(g, 1e-6).unwrap());
    let mut edges = 0;
    let hops = [0, 1, 3]
        .into_iter()
        .map(|k| {
            let graph = HopGraph::new(chain, k, s, g, Split::Equal, Tolerances::default());
            let (found, stats) = graph.search_dijkstra();
            edges += stats.edges_evaluated;
            match found {
                Search::Found { cost, .. } => Some(cost.hops),
                Search::Unreachable { .. } => None,
            }
        })
        .collect();
    (hops, edges)
}

/// Algorithm 3 as written: NComp (Algorithm 2) for every node pair, the clearance of eq. (14)
/// over every chain vertex, all edges stored, then Dijkstra.
fn literal(chain: &Chain) -> Option<u64> {
    let (s, g) = ends(chain);
    let graph = HopGraph::new(chain, 1, s, g, Split::Equal, Tolerances::default());
    let nodes = graph.nodes();
    let tol = Tolerances::default();
    let segments_of = |p: ChainPlace| match p {
        ChainPlace::Vertex(i) => (i.saturating_sub(1), i.min(chain.segments().len() - 1)),
        ChainPlace::OnSegment { segment, .. } => (segment, segment),
    };
    let frame = |p: Point2, d: Direction| if d == Direction::Forward { p } else { p.mirrored_x() };
    let frame_limits =
        |l: &HopLimits, d: Direction| if d == Direction::Forward { *l } else { l.mirrored_x() };
    let mut edges: Vec<Vec<(usize, u64)>> = vec![Vec::new(); nodes.len()];
    for (a, na) in nodes.iter().enumerate() {
        for (b, nb) in nodes.iter().enumerate() {
            let Some(d) = Direction::between(na.point, nb.point) else { continue };
            let (Some((_, lt)), Some((_, ll))) = (
                chain.end_limits(na.place, d, HopEnd::Takeoff),
                chain.end_limits(nb.place, d, HopEnd::Landing),
            ) else {
                continue;
            };
            let (lt, ll) = (frame_limits(lt, d), frame_limits(ll, d));
            let (pa, pb) = (frame(na.point, d), frame(nb.point, d));
            let r = pa.distance(pb);
            let beta = (pb.z - pa.z).atan2(pb.x - pa.x);
            let r_max = (lt.max_takeoff_speed.powi(2) * (1.0 - beta.sin())
                / (G * beta.cos().powi(2)))
            .min(ll.max_landing_speed.powi(2) / (G * (1.0 - beta.sin())));
            let ((a0, a1), (b0, b1)) = (segments_of(na.place), segments_of(nb.place));
            let same = a0.max(b0) <= a1.min(b1);
            let n = if same {
                hop::along_segment(pa, pb, &hop::PreparedLimits::new(lt), G, &tol)
                    .ok()
                    .map(|h| u64::from(h.hops))
            } else if r < r_max {
                let problem = ForwardHop {
                    takeoff: pa,
                    landing: pb,
                    takeoff_limits: lt,
                    landing_limits: ll,
                    gravity: G,
                    clearance: chain.clearance(),
                };
                let all = chain.vertices().iter().map(|&v| frame(v, d));
                hop::solve(&problem, all, &tol).ok().map(|_| 1)
            } else {
                None
            };
            if let Some(n) = n {
                edges[a].push((b, n));
            }
        }
    }
    let mut best = vec![u64::MAX; nodes.len()];
    let mut heap = BinaryHeap::from([Reverse((0u64, graph.start()))]);
    best[graph.start()] = 0;
    while let Some(Reverse((c, u))) = heap.pop() {
        if u == graph.goal() {
            return Some(c);
        }
        if c > best[u] {
            continue;
        }
        for &(v, n) in &edges[u] {
            if c + n < best[v] {
                best[v] = c + n;
                heap.push(Reverse((c + n, v)));
            }
        }
    }
    None
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("graph_build_and_search");
    group.sample_size(10);
    for nodes in [10, 100, 1_000, 10_000, 100_000] {
        let chain = chain(nodes);
        let (hops, edges) = fast(&chain, false);
        let (baseline_hops, baseline_edges) = fast(&chain, true);
        assert!(hops.is_some(), "the benchmark chain of {nodes} nodes is traversable");
        assert_eq!(hops, baseline_hops, "A* and Dijkstra agree at {nodes} nodes");
        eprintln!("{nodes} nodes: edges evaluated A* {edges}, Dijkstra {baseline_edges}");
        group.bench_with_input(BenchmarkId::new("saltus", nodes), &chain, |b, chain| {
            b.iter(|| black_box(fast(chain, false)));
        });
        group.bench_with_input(BenchmarkId::new("dijkstra_baseline", nodes), &chain, |b, chain| {
            b.iter(|| black_box(fast(chain, true)));
        });
        if nodes <= 10_000 {
            assert_eq!(literal(&chain), hops, "the baseline agrees at {nodes} nodes");
            group.bench_with_input(
                BenchmarkId::new("literal_algorithm_3", nodes),
                &chain,
                |b, chain| {
                    b.iter(|| black_box(literal(chain)));
                },
            );
        }
    }
    group.finish();

    let (chain, s, g) = mars_chain();
    let plan = crate::plan(&chain, s, g, &Options::default()).unwrap();
    let (before, before_edges) = mars_rounds_before(&chain, s, g);
    let edges: u64 = plan.rounds.iter().map(|r| r.edges_evaluated).sum();
    assert_eq!(before.iter().flatten().min().copied(), Some(plan.hops().len() as u64));
    eprintln!(
        "Mars chain: {} hops; edges evaluated {edges} in {} rounds ({:?}); before {before_edges}",
        plan.hops().len(),
        plan.rounds.len(),
        plan.rounds.iter().map(|r| r.edges_evaluated).collect::<Vec<_>>(),
    );
    let mut group = c.benchmark_group("mars_plan");
    group.bench_function("saltus", |b| {
        b.iter(|| black_box(crate::plan(&chain, s, g, &Options::default()).unwrap()));
    });
    group.bench_function("rounds_before", |b| {
        b.iter(|| black_box(mars_rounds_before(&chain, s, g)));
    });
    group.finish();
}

/// Not a test: the criterion benchmark, run on its own (see BENCHMARKS.md).
#[test]
#[ignore = "a benchmark of several minutes"]
fn graph() {
    let mut c = Criterion::default();
    bench(&mut c);
    c.final_summary();
}
