//! On the Mars mission (`configs/mars.toml`, planned by the mission library): noisy hop
//! trajectories per second per core, cast against its terrain 30 m around its slice as the
//! main job flies them; and one risk-aware replan of the closed loops (safest and min_success
//! planned together, as the main job's replanner makes them) from the plan's first landing,
//! the baseline of the risk-aware planning speed, beside what the closed loop does there with
//! plan repair: the next hop aimed again from 2 m off, the plan rejoined from 4.5 m off.

#![allow(clippy::unwrap_used, reason = "a failing benchmark should stop loudly")]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Point3;
use rand::SeedableRng as _;
use rand_chacha::ChaCha8Rng;
use saltus_mission::{Course, Mission, Planner, Repair, Replanner};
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

    // A fresh replanner each time: a replanner keeps every replan by place.
    let mut group = c.benchmark_group("replan");
    group.sample_size(30);
    let planners = [Planner::Safest, Planner::MinSuccess(0.95)];
    let at = hops[0].landing;
    let fresh = || {
        Replanner::new(
            &mission.scenario,
            &mission.terrain,
            mission.scenario.rules.clone(),
            &planners,
        )
    };
    assert!(matches!(fresh().replan(Planner::Safest, at, 29), Ok(Some(_))), "a replan with a hop");
    group.bench_function("risk_aware_from_the_first_landing_on_mars", |b| {
        b.iter_batched(
            || {
                Replanner::new(
                    &mission.scenario,
                    &mission.terrain,
                    mission.scenario.rules.clone(),
                    &planners,
                )
            },
            |r| black_box(r.replan(Planner::Safest, at, 29)),
            criterion::BatchSize::SmallInput,
        );
    });
    let repair = Repair { within_m: 3.0, slack: 0.01 };
    let s = Point3::from(mission.scenario.start);
    let planned = || {
        let r = fresh().with_repair(repair);
        let mut course = Course::default();
        let first = r.next(Planner::Safest, s, 30, &mut course).hop.unwrap().unwrap();
        (r, course, first.landing)
    };
    let landing = planned().2;
    for (name, off_m) in [("aimed_again_2_m_off", 2.0), ("rejoined_4_5_m_off", 4.5)] {
        let x = landing.x + off_m;
        let from = Point3::new(x, landing.y, mission.terrain.height_at(x, landing.y).unwrap());
        let (r, mut course, _) = planned();
        assert!(r.next(Planner::Safest, from, 29, &mut course).repaired, "{name}: repaired");
        group.bench_function(format!("repair_{name}_on_mars"), |b| {
            b.iter_batched(
                planned,
                |(r, mut course, _)| black_box(r.next(Planner::Safest, from, 29, &mut course)),
                criterion::BatchSize::SmallInput,
            );
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
