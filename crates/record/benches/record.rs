//! Writing the recordings of the Mars scenario with a 100-run replay: the .rrd and the MCAP
//! file, each whole (scene, encoding, compression, the atomic rename; the .rrd read back).

#![allow(clippy::unwrap_used, reason = "a failing benchmark should stop loudly")]

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use saltus_montecarlo::{Config, closed_loop, open_loop};
use saltus_record::{RecordOptions, RecordedMission, Recording, Replay};

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = saltus_format::scenario::read(&root.join("configs/mars.toml")).unwrap();
    let m = saltus_mission::Mission::prepare(sc).unwrap();
    let p = m.plan(false).unwrap();
    let hops = m.lift(&p);
    let cast = m.replay_cast().unwrap();
    let world = m.replay_world(&cast);
    let config = Config::default();
    let open = open_loop(&world, &hops, &config, &|| {}).unwrap();
    // The closed loop's paths are drawn too: fly the planned first hop again after each landing.
    let first = hops[0];
    let goal = nalgebra::Point3::from(m.scenario.goal);
    let closed =
        closed_loop(&world, (first.takeoff, goal), &|_, _| Ok(Some(first)), &config, &|| {})
            .unwrap();
    let mission = RecordedMission {
        name: "mars",
        terrain: &m.terrain,
        legs: vec![saltus_record::RecordedLeg { slice: &m.slice, chain: &m.chain, plan: &p }],
        hops: &hops,
        replay: Some(Replay {
            config: &config,
            open_loop: &open,
            closed_loops: vec![saltus_record::ClosedLoopReplay {
                planner: "fewest_hops",
                closed: &closed,
                predicted_success: None,
                reliability: &[],
            }],
        }),
        epoch_unix_ns: saltus_record::DEFAULT_EPOCH_UNIX_NS,
    };
    let dir = tempfile::tempdir().unwrap();
    let options = RecordOptions::default();
    let mut group = c.benchmark_group("record");
    group.sample_size(10);
    group.bench_function("mars_100_runs_rrd", |b| {
        // Drawing the scene included, as each file alone costs.
        b.iter(|| {
            Recording::new(&mission, &options).unwrap().write_rrd(&dir.path().join("mars.rrd"))
        });
    });
    group.bench_function("mars_100_runs_mcap", |b| {
        b.iter(|| {
            Recording::new(&mission, &options).unwrap().write_mcap(&dir.path().join("mars.mcap"))
        });
    });
    group.finish();
    for f in ["mars.rrd", "mars.mcap"] {
        let bytes = std::fs::metadata(dir.path().join(f)).unwrap().len();
        println!("{f}: {:.2} MB", bytes as f64 / 1e6);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
