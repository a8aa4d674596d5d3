//! On the Mars mission (`configs/mars.toml`, planned by the mission library): noisy hop
//! trajectories per second per core, cast against its terrain 30 m around its slice as the
//! main job flies them; and one risk-aware replan of the closed loops (safest and min_success
//! planned together, as the main job's replanner makes them) from the plan's first landing,
//! the baseline of the risk-aware planning speed, beside what the closed loop does there with
//! plan repair: the next hop aimed again from 2 m off, the plan rejoined from 4.5 m off. When
//! the real Jezero DEM of `../shared/data/mars` is there (it is never committed), one
//! risk-aware replan of a 190 m mission on it too, from its safest plan's first landing.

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
    jezero_replan(&mut group);
    group.finish();
}

/// The 190 m Jezero mission of BENCHMARKS.md (CTX at 20 m on a 1 m grid), the Mars rules.
const JEZERO: &str = r#"name = "jezero"
terrain = "JEZERO_PNG"
start = [600.0, 600.0, -2567.857]
goal = [790.0, 600.0, -2568.332]
gravity = 3.711
clearance = 0.05
snap_tolerance = 0.01
points_per_segment = "auto"
objective = "safest"

[raster]
cell_size = 1.0
z_scale = 0.000573923
z_offset = -2583.895

[rules.forward]
takeoff_deg = [60.0, 90.0]
landing_deg = [-90.0, -60.0]
relative_to_slope = true
max_takeoff_speed = 10.0
max_landing_speed = 10.0

[montecarlo]
max_hops = 30
"#;

/// One fresh risk-aware replan on the Jezero mission from its safest plan's first landing,
/// when its DEM is there.
fn jezero_replan(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    let png = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/mars/jezero_ctx20m_on_1m_grid_1320x1320_u16.png");
    if !png.is_file() {
        eprintln!("replan/risk_aware_..._on_jezero: skipped, no {}", png.display());
        return;
    }
    let toml =
        std::env::temp_dir().join(format!("saltus-bench-jezero-{}.toml", std::process::id()));
    std::fs::write(&toml, JEZERO.replace("JEZERO_PNG", &png.display().to_string())).unwrap();
    let scenario = saltus_format::scenario::read(&toml);
    std::fs::remove_file(&toml).unwrap();
    let mission = Mission::prepare(scenario.unwrap()).unwrap();
    let at = mission.lift(&mission.plan(false).unwrap())[0].landing;
    let planners = [Planner::Safest, Planner::MinSuccess(0.95)];
    let (s, t, rules) = (&mission.scenario, &mission.terrain, &mission.scenario.rules);
    group.bench_function("risk_aware_from_the_first_landing_on_jezero", |b| {
        b.iter_batched(
            || Replanner::new(s, t, rules.clone(), &planners),
            |r| black_box(r.replan(Planner::Safest, at, 29)),
            criterion::BatchSize::SmallInput,
        );
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
