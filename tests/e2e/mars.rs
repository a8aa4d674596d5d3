//! The paper's Mars scenario on the shipped tile: 4 hops, each through both checks.

use crate::util::Dir;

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
}
