//! Noisy hop trajectories per second per core, cast against the Mars mission's terrain
//! (`configs/mars.toml`, planned by the mission library, flown 30 m around its slice as the
//! main job flies them).

#![allow(clippy::unwrap_used, reason = "a failing benchmark should stop loudly")]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng as _;
use rand_chacha::ChaCha8Rng;
use saltus_mission::Mission;
use saltus_montecarlo::{Config, fly};

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/mars.toml");
    let mission = Mission::prepare(saltus_format::scenario::read(&path).unwrap()).unwrap();
    let plan = mission.plan(false).unwrap();
    let hops = mission.lift(&plan);
    let cast = mission.replay_cast().unwrap();
    let world = mission.replay_world(&cast);
    let noise = Config::default().noise;
    let mut group = c.benchmark_group("montecarlo");
    group.throughput(Throughput::Elements(1));
    group.bench_function("noisy_hop_on_mars_tile", |b| {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let h = hops[1];
        b.iter(|| {
            black_box(fly(&world, h.takeoff, h.takeoff_velocity, h.flight_time_s, &noise, &mut rng))
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
