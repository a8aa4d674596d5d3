//! Honest answers on the review's cases (tests/cases/review, from an independent review with a
//! brute-force check): no "no path" where a path exists, no internal error on legal input,
//! intervals that say what the hop can really do.

use std::path::PathBuf;

use crate::util::{Dir, Run};

fn case(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/cases/review").join(name);
    p.to_str().expect("a UTF-8 path").to_owned()
}

fn chta(name: &str, extra: &[&str]) -> Run {
    let dir = Dir::new();
    let path = case(name);
    let mut args = vec!["chta", path.as_str(), "--json"];
    args.extend_from_slice(extra);
    dir.run(&args)
}

/// The JSON answer of `saltus <args>`, which must be infeasible (exit 1) for the reason `why`.
fn infeasible(dir: &Dir, args: &[&str], why: &str) -> serde_json::Value {
    let run = dir.run(args);
    assert_eq!(run.code, 1, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["infeasible"], why, "{plan}");
    plan
}

#[test]
fn a_path_through_a_window_of_a_few_centimetres_is_found() {
    // The only way on is one hop from a 3.7 cm window of take-off points on a 20 m segment:
    // the old resolution stopped after three empty rounds and said infeasible.
    let run = chta("w1-window-infeasible.json", &[]);
    assert_eq!(run.code, 0, "{}\n{}", run.stderr, run.stdout);
    let plan = run.json();
    assert_eq!(plan["hop_count"], 3, "{plan}");
    let last = &plan["hops"][2];
    let x = last["takeoff"][0].as_f64().unwrap();
    assert!((13.10..=13.15).contains(&x), "the last hop leaves from the window: {last}");
}

#[test]
fn fewer_hops_through_a_window_are_found() {
    // 4 hops over the wall exist at every uniform resolution tried; 3 through the window.
    let run = chta("w2-window-fewer-hops.json", &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["hop_count"], 3, "{plan}");
    assert!(plan["lower_bound_hops"].as_u64().unwrap() <= 3);
}

#[test]
fn zero_clearance_over_a_ridge_plans_and_passes_the_check() {
    let run = chta("clearance0-ridge.json", &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    let hop = &plan["hops"][0];
    assert!(hop["binding"].as_array().unwrap().iter().any(|b| b == "clearance"), "{hop}");
    let clearance = hop["margins"]["clearance_m"].as_f64().unwrap();
    assert!(clearance > 0.0 && clearance < 1e-5, "kept just above the ridge: {clearance}");
}

#[test]
fn zero_clearance_over_ridges_of_many_heights_never_fails_the_check() {
    // The review found 12 of 40 ridge heights failing the check at clearance 0.
    let dir = Dir::new();
    for i in 0..40 {
        let h = 0.5 + 0.1 * f64::from(i);
        let text = std::fs::read_to_string(case("clearance0-ridge.json"))
            .unwrap()
            .replace("[5, 3.0]", &format!("[5, {h}]"));
        dir.write("ridge.json", &text);
        let run = dir.run(&["chta", "ridge.json", "--json"]);
        assert!(run.code == 0 || run.code == 1, "height {h}: exit {}: {}", run.code, run.stderr);
    }
}

#[test]
fn the_paper_split_keeps_every_hop_checkable_and_within_its_bounds() {
    for name in ["p1-paper-split-tiny-hop.json", "p2-paper-split-last-hop-over-bound.json"] {
        let run = chta(name, &["--split", "paper"]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let plan = run.json();
        for h in plan["hops"].as_array().unwrap() {
            let r = (h["landing"][0].as_f64().unwrap() - h["takeoff"][0].as_f64().unwrap()).abs();
            assert!(r > 0.1, "{name}: a hop of {r} m");
            assert!(h["takeoff_speed"].as_f64().unwrap() <= 10.0 * (1.0 + 1e-12), "{name}: {h}");
        }
    }
}

#[test]
fn hops_along_a_segment_report_the_interval_the_speed_bounds_leave() {
    let run = chta("i1-along-interval.json", &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    for h in plan["hops"].as_array().unwrap() {
        let [lo, hi] = [0, 1].map(|i| h["takeoff_interval_deg"][i].as_f64().unwrap());
        assert!((lo - 60.0).abs() < 1e-9, "{h}");
        // Four hops of 19 m at 10 m/s: sin(2 theta) >= 19 * 3.711 / 100 gives theta <= 67.6 deg.
        let expected = 90.0 - 0.5 * (19.0_f64 * 3.711 / 100.0).asin().to_degrees();
        assert!((hi - expected).abs() < 1e-6, "{hi} against {expected}: {h}");
        assert_eq!(h["takeoff_interval_set_by"][1], "takeoff_speed", "{h}");
    }
}

#[test]
fn walls_narrower_than_the_node_spacing_plan_or_refuse_but_never_fail_the_check() {
    for name in ["wall-2e-9.json", "wall-2e-6-k2500.json"] {
        let run = chta(name, &[]);
        assert!(run.code == 0 || run.code == 1 || run.code == 2, "{name}: {}", run.stderr);
        assert_ne!(run.code, 3, "{name}: {}", run.stderr);
    }
    let run = chta("wall-2e-6-k2500.json", &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

/// A chain file of three segments on `vertices` under `gravity` (clearance 0.05 m), from (0, 0)
/// to `goal`: each segment's forward rule a take-off cone of [30, 80] deg, both speed bounds
/// `speed` m/s and its landing cone from `landing_deg`.
fn chain_file(
    gravity: f64,
    vertices: &str,
    goal: &str,
    speed: u32,
    landing_deg: [&str; 3],
) -> String {
    let segments = landing_deg.map(|l| {
        format!(
            r#"   {{"forward": {{"takeoff_deg": [30, 80], "max_takeoff_speed": {speed}, "landing_deg": {l}, "max_landing_speed": {speed}}}}}"#
        )
    });
    format!(
        "{{\"gravity\": {gravity}, \"clearance\": 0.05,\n \"vertices\": {vertices},\n \"segments\": [\n{}],\n \"start\": [0, 0], \"goal\": {goal}}}",
        segments.join(",\n")
    )
}

#[test]
fn an_unreachable_goal_says_whether_the_no_is_proven() {
    let dir = Dir::new();
    // 60 m of ground that no hop may land on, wider than the longest reach 100 / 3.711 m.
    let vertices = "[[0, 0], [5, 0], [65, 0], [70, 0]]";
    let landing = ["[-80, -30]", "[100, 120]", "[-80, -30]"];
    dir.write("gap.json", &chain_file(3.711, vertices, "[70, 0]", 10, landing));
    let plan = infeasible(&dir, &["chta", "gap.json", "--json"], "proven");
    assert!(plan["reason"].as_str().unwrap().contains("wider than the longest reach"), "{plan}");

    // A speed bound too low for a 1 m step: not provable by the simple proofs, so the answer
    // is "not found up to the finest node set", with its size and what stopped it.
    let vertices = "[[0, 0], [5, 0], [5.01, 3], [10, 3]]";
    dir.write("step.json", &chain_file(9.81, vertices, "[10, 3]", 3, ["[-80, -30]"; 3]));
    let plan = infeasible(&dir, &["chta", "step.json", "--json"], "resolution");
    assert!(plan["finest"]["nodes"].as_u64().unwrap() > 4, "{plan}");
    assert!(plan["finest"]["stopped_by"].is_string(), "{plan}");
    let run = dir.run(&["chta", "step.json"]);
    assert!(run.stdout.contains("a finer resolution may still find one"), "{}", run.stdout);
}

#[test]
fn a_window_pass_out_of_its_budget_says_so() {
    // Clearance 65535 m: nothing plans, the window pass spends its own budget (as much as the
    // finest uniform round, at least 100 000 evaluations) and finds no window; the answer names
    // that budget, not the 4 000 000 pairs of the uniform rounds.
    let root = env!("CARGO_MANIFEST_DIR");
    let kept = std::fs::read_to_string(format!(
        "{root}/tests/fuzz/regressions/scenario/slow-4s-clearance-65535.toml"
    ))
    .unwrap();
    let dir = Dir::new();
    dir.write("s.toml", &kept.replace("@ROOT@", root));
    let plan = infeasible(&dir, &["plan", "s.toml", "--json"], "resolution");
    assert_eq!(plan["finest"]["stopped_by"], "window_budget", "{plan}");
    let rounds = plan["resolution"].as_array().unwrap();
    // The last round is the window pass; the one before it, the finest uniform round.
    let finest_round = rounds[rounds.len() - 2]["edges_evaluated"].as_u64().unwrap();
    assert_eq!(plan["finest"]["limit"], finest_round.max(100_000), "{plan}");
    assert_ne!(plan["finest"]["limit"], 4_000_000, "{plan}");
}
