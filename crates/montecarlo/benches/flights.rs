//! Noisy hop trajectories per second per core, cast against the shipped Mars tile.

#![allow(clippy::unwrap_used, reason = "a failing benchmark should stop loudly")]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{SeedableRng, rngs::StdRng};
use saltus_chta::{Options, plan};
use saltus_collision::TerrainCheck;
use saltus_lift::lift;
use saltus_montecarlo::{Config, World, fly};
use saltus_slice::rules::{RuleSet, Rules, chain};
use saltus_slice::{SliceTolerances, slice};
use saltus_terrain::Terrain;
use saltus_terrain::raster::{PngScale, read_png};

fn bench(c: &mut Criterion) {
    let tile = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/mars/tile.png");
    // The scale of assets/mars/tile.toml.
    let scale = PngScale { cell_size_m: 1.0, z_scale_m: 0.002, z_offset_m: 29.52 };
    let terrain = Terrain::from_grid(read_png(&tile, &scale).unwrap());
    let (s, g) = ([923.0, 369.0, 54.61], [923.0, 445.0, 59.24]);
    let cut = slice(&terrain, s, g, &SliceTolerances { merge_m: 1e-6, snap_m: 0.01 }).unwrap();
    let rules = Rules { forward: RuleSet::paper_mars(), reverse: None, materials: Vec::new() };
    let ch = chain(&cut, &rules, &[], 3.711, 0.05).unwrap();
    let p = plan(&ch, cut.chain_start(), cut.chain_goal(), &Options::default()).unwrap();
    let hops = lift(&p, &cut, 3.711);
    let cast = TerrainCheck::around(&terrain, &cut, 30.0).unwrap();
    let rule = RuleSet::paper_mars();
    let world = World { terrain: &terrain, cast: &cast, gravity: 3.711, rule: &rule };
    let noise = Config::default().noise;
    let mut group = c.benchmark_group("montecarlo");
    group.throughput(Throughput::Elements(1));
    group.bench_function("noisy_hop_on_mars_tile", |b| {
        let mut rng = StdRng::seed_from_u64(1);
        let h = hops[1];
        b.iter(|| {
            black_box(fly(&world, h.takeoff, h.takeoff_velocity, h.flight_time_s, &noise, &mut rng))
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
