//! Risk-aware planning through the CLI on the Mars scenario: the objectives, the frontier, the
//! scenario keys and their errors, and the success model's prediction against the closed loop.

use crate::util::{Dir, Run};

/// configs/mars.toml with the tile's absolute path and `extra` after the top-level keys.
fn mars(dir: &Dir, name: &str, extra: &str) -> String {
    let base =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml")).unwrap();
    let tile = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/mars/tile.png");
    let text = base.replace("../assets/mars/tile.png", tile).replace(
        "points_per_segment = \"auto\"",
        &format!("points_per_segment = \"auto\"\n{extra}"),
    );
    let file = format!("{name}.toml");
    dir.write(&file, &text);
    file
}

/// `saltus run <file> --out o --runs <runs> --no-recordings`, which must succeed: the run and
/// its `o/montecarlo.json`.
fn closed_loops(dir: &Dir, file: &str, runs: &str) -> (Run, serde_json::Value) {
    let run = dir.run(&["run", file, "--out", "o", "--runs", runs, "--no-recordings"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mc = serde_json::from_slice(&std::fs::read(dir.file("o").join("montecarlo.json")).unwrap())
        .unwrap();
    (run, mc)
}

fn product(plan: &serde_json::Value) -> f64 {
    plan["hops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["success_probability"].as_f64().unwrap())
        .product()
}

#[test]
fn the_objectives_choose_as_documented_and_every_hop_checks() {
    let dir = Dir::new();
    // Exit 0 for each: every hop passed the 2-D and 3-D checks (a failure exits 3).
    let fewest = dir.run(&["plan", &mars(&dir, "fewest", ""), "--json", "--frontier"]);
    assert_eq!(fewest.code, 0, "{}", fewest.stderr);
    let fewest = fewest.json();
    assert_eq!(fewest["objective"], "fewest_hops");
    assert_eq!(fewest["hop_count"], 4, "the paper's plan stays the default");
    let p_fewest = fewest["predicted_success"].as_f64().unwrap();
    assert!((product(&fewest) - p_fewest).abs() < 1e-12);
    // The frontier: from the fewest hops up to six more, never decreasing.
    let frontier = fewest["frontier"].as_array().unwrap();
    assert_eq!(frontier.len(), 7);
    let points: Vec<(u64, f64)> = frontier
        .iter()
        .map(|f| (f["hops"].as_u64().unwrap(), f["predicted_success"].as_f64().unwrap()))
        .collect();
    assert_eq!(points[0].0, 4);
    assert!(points.windows(2).all(|w| w[1].0 == w[0].0 + 1 && w[1].1 >= w[0].1), "{points:?}");
    assert!(points[0].1 >= p_fewest, "the frontier at 4 hops is at least the paper's plan");

    let safest = dir.run(&["plan", &mars(&dir, "safest", "objective = \"safest\""), "--json"]);
    assert_eq!(safest.code, 0, "{}", safest.stderr);
    let safest = safest.json();
    assert_eq!(safest["objective"], "safest");
    let p_safest = safest["predicted_success"].as_f64().unwrap();
    assert!((product(&safest) - p_safest).abs() < 1e-12);
    let best = points.iter().map(|p| p.1).fold(0.0, f64::max);
    assert!(p_safest >= best - 1e-12 && p_safest > p_fewest, "{p_safest} vs {points:?}");
    assert!(safest["hop_count"].as_u64().unwrap() <= 12, "within montecarlo.max_hops");

    // min_success: the fewest hops whose prediction reaches it, as the frontier says.
    let threshold = 0.5 * (points[0].1 + best);
    let min =
        dir.run(&["plan", &mars(&dir, "min", &format!("min_success = {threshold}")), "--json"]);
    assert_eq!(min.code, 0, "{}", min.stderr);
    let min = min.json();
    assert_eq!(
        (min["objective"].as_str(), min["min_success"].as_f64()),
        (Some("min_success"), Some(threshold))
    );
    let want = points.iter().find(|p| p.1 >= threshold).unwrap().0;
    assert_eq!(min["hop_count"].as_u64(), Some(want));
    assert!(min["predicted_success"].as_f64().unwrap() >= threshold);

    // Out of reach: infeasible (exit 1), saying why and what the best is.
    let high = dir.run(&["plan", &mars(&dir, "high", "min_success = 0.999999")]);
    assert_eq!(high.code, 1, "{}", high.stderr);
    assert!(
        high.stdout.contains("min_success") && high.stdout.contains("best found"),
        "{}",
        high.stdout
    );
    let high = dir.run(&["plan", &mars(&dir, "high", "min_success = 0.999999"), "--json"]).json();
    assert_eq!(
        (high["feasible"].as_bool(), high["infeasible"].as_str()),
        (Some(false), Some("min_success"))
    );
}

#[test]
fn bad_objectives_name_their_key() {
    let dir = Dir::new();
    for (extra, key) in [
        ("objective = \"bravest\"", "objective"),
        ("min_success = 1.5", "min_success"),
        ("min_success = 0.0", "min_success"),
        ("objective = \"safest\"\nmin_success = 0.9", "objective"),
    ] {
        let run = dir.run(&["plan", &mars(&dir, "bad", extra)]);
        assert_eq!(run.code, 2, "{extra}: {}", run.stderr);
        assert!(
            run.stderr.contains(key) && run.stderr.contains("bad.toml"),
            "{extra}: {}",
            run.stderr
        );
    }
}

/// The risk-aware closed loops on Mars reach g in about nine runs in ten, near what the first
/// plan predicts; the paper's plan almost never does. 200 runs (seed 1; BENCHMARKS.md has
/// 1 000): the bounds leave room for the binomial spread (about 2 pp).
#[test]
fn the_risk_aware_closed_loops_reach_the_goal_as_predicted() {
    let dir = Dir::new();
    let scenario = mars(&dir, "loops", "");
    let (run, mc) = closed_loops(&dir, &scenario, "200");
    let loops = mc["closed_loops"].as_array().unwrap();
    let rate = |i: usize| loops[i]["success_rate"].as_f64().unwrap();
    let predicted = |i: usize| loops[i]["predicted_success"].as_f64().unwrap();
    assert!(rate(0) < 0.1, "the paper's plan rides the cone limits: {}", loops[0]);
    for i in [1, 2] {
        assert!(rate(i) >= 0.87, "{}", loops[i]);
        assert!((rate(i) - predicted(i)).abs() <= 0.10, "{}", loops[i]);
    }
    // The summary prints the three side by side.
    for name in ["fewest_hops", "safest", "min_success 0.95"] {
        assert!(run.stdout.contains(name), "{}", run.stdout);
    }
    let svg = std::fs::read_to_string(dir.file("o").join("frontier.svg")).unwrap();
    assert!(svg.contains("safest (observed)") && svg.contains("<polyline"), "{svg}");
}

/// A scenario name with XML's special characters gives well-formed figures.
#[test]
fn figure_text_is_escaped() {
    let dir = Dir::new();
    let file = mars(&dir, "amp", "");
    dir.edit(&file, |text| text.replace("name = \"mars\"", "name = \"a & <b>\""));
    let run = dir.run(&["plan", &file, "--svg", "p.svg"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let svg = std::fs::read_to_string(dir.file("p.svg")).unwrap();
    assert!(svg.contains("a &amp; &lt;b&gt;") && !svg.contains("a & <b>"), "{svg}");
    assert!(!svg.contains("0000000001"), "tick labels are not accumulated: {svg}");
}

/// Without noise and drift a landing is decided by the ground alone, and the model says so:
/// each loop's first plan is predicted to succeed with probability 0 or 1 and the loop does
/// exactly that. The paper's plan fails (its hops sit on the cone limits of the chain's
/// segments, and the judge reads the slope over 1 m at the contact); the risk-aware plans
/// reach g, landing where planned.
#[test]
fn without_noise_every_closed_loop_reaches_the_goal() {
    let dir = Dir::new();
    let file = mars(&dir, "quiet", "");
    dir.edit(&file, |text| format!("{text}\n[montecarlo]\nprocess_noise = 0.0\ndrift_variance = [0.0, 0.0, 0.0]\ndrift_samples = 1\n"));
    let (_, mc) = closed_loops(&dir, &file, "2");
    let loops = mc["closed_loops"].as_array().unwrap();
    for l in loops {
        let (observed, predicted) =
            (l["success_rate"].as_f64().unwrap(), l["predicted_success"].as_f64().unwrap());
        assert!((observed - predicted).abs() < 0.01, "{l}");
    }
    for l in &loops[1..] {
        assert_eq!(l["success_rate"], 1.0, "{l}");
        assert!(l["final_error_m"]["max"].as_f64().unwrap() < 0.05, "{l}");
    }
}
