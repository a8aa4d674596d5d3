//! The paper's Mars scenario on the shipped tile: 4 hops, each through both checks.

use crate::util::{Dir, says};

#[test]
fn the_mars_scenario_takes_four_hops() {
    let dir = Dir::new();
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml");
    let run = dir.run(&["plan", scenario, "--json", "--svg", "mars.svg"]);
    // Exit 0: a plan exists and passed the independent 2-D check and the 3-D terrain check
    // (a failure of either exits 3).
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["feasible"], true);
    assert_eq!(plan["hop_count"], 4, "the paper's 4 hops");
    let hops = plan["hops"].as_array().unwrap();
    let first = hops[0]["takeoff_3d"].as_array().unwrap();
    let last = hops[3]["landing_3d"].as_array().unwrap();
    for (got, want) in
        first.iter().zip([923.0, 369.0, 54.61]).chain(last.iter().zip([923.0, 445.0, 59.24]))
    {
        assert!(
            (got.as_f64().unwrap() - want).abs() < 0.01,
            "s and g on the surface to the cm: {got} vs {want}"
        );
    }
    for h in hops {
        assert!((h["heading_deg"].as_f64().unwrap() - 90.0).abs() < 1e-9, "due north: {h}");
        assert!(h["takeoff_speed"].as_f64().unwrap() <= 10.0 + 1e-9);
        assert!(h["landing_speed"].as_f64().unwrap() <= 10.0 + 1e-9);
    }
    let svg = std::fs::read_to_string(dir.file("mars.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.matches("<polyline").count() == 4);
    // The whole plan as printed, every digit: a change to any hop, margin, interval, round or
    // field shows as a diff to review (`INSTA_UPDATE=always` rewrites it on purpose).
    let printed = run.stdout.replace(env!("CARGO_MANIFEST_DIR"), "[repo]");
    insta::assert_snapshot!("mars_plan_json", printed);
}

/// `saltus run`: every output, the Monte-Carlo file's shape, and the same bytes whatever the
/// number of threads; another seed gives another replay.
#[test]
fn the_main_job_replays_the_plan_deterministically() {
    let dir = Dir::new();
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml");
    let once = |out: &str, seed: &str, threads: &str| {
        let run = dir.run_with_env(
            &["run", scenario, "--out", out, "--runs", "6", "--seed", seed],
            &[("RAYON_NUM_THREADS", threads)],
        );
        assert_eq!(run.code, 0, "{}", run.stderr);
        std::fs::read(dir.file(out).join("montecarlo.json")).unwrap()
    };
    let messages = |out: &str| {
        let mut all = Vec::new();
        let path = dir.file(out).join("recording.mcap");
        saltus_record::inspect::mcap(&path, |topic, _, data, t| {
            all.push((topic.to_owned(), data.to_vec(), t));
        })
        .unwrap();
        all
    };
    let one = once("a", "7", "1");
    let two = once("b", "7", "2");
    assert!(one == two, "the same seed gives the same bytes with 1 and 2 threads");
    assert!(messages("a") == messages("b"), "and the same recorded messages");
    assert!(once("c", "8", "2") != one, "another seed, another replay");
    let written = ["plan.json", "plan.svg", "landing-errors.svg", "montecarlo.json"];
    for f in written.into_iter().chain(["frontier.svg", "reliability.svg"]) {
        assert!(dir.file("a").join(f).is_file(), "{f} written");
    }
    let mc: serde_json::Value = serde_json::from_slice(&one).unwrap();
    assert_eq!(mc["seed"], 7);
    assert_eq!(mc["runs"], 6);
    let landings = mc["open_loop"]["landings"].as_array().unwrap();
    assert_eq!(landings.len(), 4, "one entry per planned hop");
    let medians: Vec<f64> =
        landings.iter().map(|l| l["error_m"]["median"].as_f64().unwrap()).collect();
    for l in landings {
        let e = &l["error_m"];
        let q = |k: &str| e[k].as_f64().unwrap();
        assert!(
            q("min") <= q("q1")
                && q("q1") <= q("median")
                && q("median") <= q("q3")
                && q("q3") <= q("max"),
            "{e}"
        );
        assert_eq!(l["trajectories"], 600);
    }
    assert!(medians[3] > medians[0], "open-loop errors grow hop after hop: {medians:?}");
    let rate = mc["closed_loop"]["success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate));
    // The three closed loops, in order, each with its interval and the first plan's prediction.
    let loops = mc["closed_loops"].as_array().unwrap();
    let planners: Vec<&str> = loops.iter().map(|l| l["planner"].as_str().unwrap()).collect();
    assert_eq!(planners, ["fewest_hops", "safest", "min_success"]);
    assert_eq!(loops[0]["success_rate"], mc["closed_loop"]["success_rate"], "the deprecated key");
    assert_eq!(loops[2]["min_success"], 0.95);
    assert!(loops[0]["min_success"].is_null());
    for l in loops {
        let rate = l["success_rate"].as_f64().unwrap();
        let [lo, hi] = [0, 1].map(|i| l["wilson95"][i].as_f64().unwrap());
        assert!(lo <= rate && rate <= hi && (0.0..=1.0).contains(&lo) && hi <= 1.0, "{l}");
        let p = l["predicted_success"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p), "{l}");
        let failed: u64 =
            l["failures"].as_object().unwrap().values().map(|v| v.as_u64().unwrap()).sum();
        assert!((rate * 6.0 - (6 - failed) as f64).abs() < 1e-9, "{l}");
    }
    assert!(mc.get("robust").is_none(), "the margins' loop runs only when asked for");
}

/// The scenario's `[montecarlo]` table sets the replay, the command line overrides it, and a
/// bad value names its key.
#[test]
fn the_montecarlo_table_sets_the_replay() {
    let dir = Dir::new();
    let base =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml")).unwrap();
    let tile = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/mars/tile.png");
    let base = base.replace("../assets/mars/tile.png", tile);
    dir.write(
        "mc.toml",
        &format!("{base}\n[montecarlo]\nruns = 2\nseed = 5\ndrift_samples = 10\n"),
    );
    let run = dir.run(&["run", "mc.toml", "--out", "o"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.file("o").join("montecarlo.json")).unwrap())
            .unwrap();
    assert_eq!((mc["runs"].as_u64(), mc["seed"].as_u64()), (Some(2), Some(5)));
    assert_eq!(mc["open_loop"]["landings"][0]["trajectories"], 20);
    let run = dir.run(&["run", "mc.toml", "--out", "p", "--runs", "3"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.file("p").join("montecarlo.json")).unwrap())
            .unwrap();
    assert_eq!(mc["runs"], 3);
    let patience = base.replace(
        "points_per_segment = \"auto\"",
        "points_per_segment = \"auto\"\nresolution_patience = 0",
    );
    dir.write("patience.toml", &patience);
    let run = dir.run(&["plan", "patience.toml"]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("resolution_patience"), "{}", run.stderr);
    dir.write("bad.toml", &format!("{base}\n[montecarlo]\nstep_s = 0.0\n"));
    let run = dir.run(&["run", "bad.toml"]);
    assert_eq!(run.code, 2);
    says(&run, &["montecarlo.step_s", "bad.toml"]);
    for bad in ["-1.0", "nan", "inf"] {
        dir.write("bad.toml", &format!("{base}\n[montecarlo]\nrepair_within_m = {bad}\n"));
        let run = dir.run(&["run", "bad.toml"]);
        assert_eq!(run.code, 2, "{bad}");
        says(&run, &["montecarlo.repair_within_m", "a finite distance >= 0 m"]);
    }
}

/// configs/example.toml, every key of a scenario spelt out (docs/reference/scenario.md shows
/// it, word for word: tests/e2e/docs.rs), plans the Mars case.
#[test]
fn the_example_scenario_with_every_key_plans() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = Dir::new();
    let run = dir.run(&["plan", &format!("{root}/configs/example.toml"), "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(run.json()["hop_count"], 4);
}
