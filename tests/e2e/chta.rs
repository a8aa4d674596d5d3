//! `saltus chta`.

use crate::util::{Dir, says};

/// 76 m of flat ground with the Mars limits of the paper.
const FLAT: &str = r#"{"gravity": 3.711, "clearance": 0.05,
 "vertices": [[0.0, 0.0], [76.0, 0.0]],
 "segments": [{"forward": {"takeoff_deg": [60, 90], "max_takeoff_speed": 10,
                           "landing_deg": [-90, -60], "max_landing_speed": 10}}],
 "start": [0.0, 0.0], "goal": [76.0, 0.0]}"#;

/// A ridge with a 6 m wall in the middle and symmetric limits both ways.
const WALL: &str = r#"{"gravity": 3.711, "clearance": 0.05,
 "vertices": [[0.0, 0.0], [10.0, 0.0], [10.5, 6.0], [11.0, 0.0], [20.0, 0.0]],
 "segments": [
   {"forward": {"takeoff_deg": [45, 85], "max_takeoff_speed": 4, "landing_deg": [-85, -45], "max_landing_speed": 4},
    "reverse": {"takeoff_deg": [95, 135], "max_takeoff_speed": 4, "landing_deg": [-135, -95], "max_landing_speed": 4}},
   {"forward": {"takeoff_deg": [45, 85], "max_takeoff_speed": 4, "landing_deg": [-85, -45], "max_landing_speed": 4}},
   {"forward": {"takeoff_deg": [45, 85], "max_takeoff_speed": 4, "landing_deg": [-85, -45], "max_landing_speed": 4}},
   {"forward": {"takeoff_deg": [45, 85], "max_takeoff_speed": 4, "landing_deg": [-85, -45], "max_landing_speed": 4}}
 ],
 "start": [2.0, 0.0], "goal": [18.0, 0.0], "points_per_segment": 3}"#;

#[test]
fn flat_mars_ground_takes_four_hops_at_sixty_degrees() {
    let dir = Dir::new();
    dir.write("flat.json", FLAT);
    let run = dir.run(&["chta", "flat.json", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["feasible"], true);
    assert_eq!(plan["hop_count"], 4);
    let hops = plan["hops"].as_array().unwrap();
    assert_eq!(hops.len(), 4);
    for h in hops {
        assert!((h["takeoff_angle_deg"].as_f64().unwrap() - 60.0).abs() < 1e-9, "{h}");
        assert!(h["takeoff_speed"].as_f64().unwrap() <= 10.0 + 1e-9);
        assert_eq!(h["direction"], "forward");
    }
    assert!((hops[3]["landing"][0].as_f64().unwrap() - 76.0).abs() < 1e-12, "lands on the goal");
}

#[test]
fn the_paper_split_flies_the_longest_hops_first() {
    let dir = Dir::new();
    dir.write("flat.json", FLAT);
    let run =
        dir.run(&["chta", "flat.json", "--json", "--split", "paper", "--points-per-segment", "0"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["points_per_segment"], 0);
    let first = &plan["hops"][0];
    // One hop at 60 deg and 10 m/s reaches 100 sin(120 deg) / 3.711 = 23.34 m.
    assert!((first["landing"][0].as_f64().unwrap() - 23.3367).abs() < 1e-3, "{first}");
    assert!(first["binding"].as_array().unwrap().iter().any(|b| b == "takeoff_speed"));
}

#[test]
fn the_table_is_readable() {
    let dir = Dir::new();
    dir.write("flat.json", FLAT);
    let run = dir.run(&["chta", "flat.json"]);
    assert_eq!(run.code, 0);
    assert!(run.stdout.starts_with("feasible: 4 hops"), "{}", run.stdout);
    assert_eq!(run.stdout.lines().count(), 6, "{}", run.stdout);
}

#[test]
fn a_wall_too_high_is_infeasible_with_a_reason() {
    let dir = Dir::new();
    dir.write("wall.json", WALL);
    let run = dir.run(&["chta", "wall.json", "--json"]);
    assert_eq!(run.code, 1, "{}{}", run.stdout, run.stderr);
    let plan = run.json();
    assert_eq!(plan["feasible"], false);
    assert_eq!(plan["hops"].as_array().unwrap().len(), 0);
    let reason = plan["reason"].as_str().unwrap();
    assert!(reason.contains("nearest"), "{reason}");
    let near = plan["nearest_reachable"]["point"][0].as_f64().unwrap();
    assert!(near <= 10.0 + 1e-9, "the start side ends at the wall foot: {near}");
    let table = dir.run(&["chta", "wall.json"]);
    assert_eq!(table.code, 1);
    assert!(table.stdout.starts_with("infeasible:"), "{}", table.stdout);
}

/// Each bad input exits 2 with a message naming the file and the field (or line).
#[test]
fn invalid_inputs_exit_2_naming_file_and_field() {
    let cases: &[(&str, String, &str)] = &[
        ("malformed", FLAT.replace("\"gravity\": 3.711,", "\"gravity\": 3.711"), "line 1"),
        ("nan", FLAT.replace("3.711", "NaN"), "line 1"),
        ("decreasing", FLAT.replace("[76.0, 0.0]],", "[-76.0, 0.0]],"), "vertices[1]"),
        ("cone", FLAT.replace("[60, 90]", "[90, 60]"), "segments[0].forward.takeoff_deg"),
        (
            "speed",
            FLAT.replace("\"max_takeoff_speed\": 10", "\"max_takeoff_speed\": -10"),
            "segments[0].forward.max_takeoff_speed",
        ),
        ("offchain", FLAT.replace("\"start\": [0.0, 0.0]", "\"start\": [0.0, 1.0]"), "start"),
        ("wide", FLAT.replace("[-90, -60]", "[-90, 100]"), "segments[0].forward.landing_deg"),
        ("unknown", FLAT.replace("\"clearance\"", "\"clearence\""), "clearence"),
        ("missing", FLAT.replace("\"goal\": [76.0, 0.0]", "\"goul\": [76.0, 0.0]"), "goul"),
    ];
    for (name, text, field) in cases {
        let dir = Dir::new();
        let file = format!("{name}.json");
        dir.write(&file, text);
        let run = dir.run(&["chta", &file]);
        assert_eq!(run.code, 2, "{name}: {}", run.stderr);
        assert!(run.stderr.contains(&file), "{name} names the file: {}", run.stderr);
        assert!(run.stderr.contains(field), "{name} names {field}: {}", run.stderr);
        assert!(run.stdout.is_empty(), "{name} prints no plan");
    }
    let dir = Dir::new();
    let run = dir.run(&["chta", "absent.json"]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("absent.json"), "{}", run.stderr);
    let run = dir.run(&["chta", "absent.json", "--split", "sideways"]);
    assert_eq!(run.code, 2);
}

#[test]
fn reverse_hops_report_global_angles() {
    let dir = Dir::new();
    let back = FLAT
        .replace(
            "\"max_landing_speed\": 10}}]",
            "\"max_landing_speed\": 10}, \"reverse\": {\"takeoff_deg\": [90, 120], \"max_takeoff_speed\": 10, \"landing_deg\": [-120, -90], \"max_landing_speed\": 10}}]",
        )
        .replace("\"start\": [0.0, 0.0], \"goal\": [76.0, 0.0]", "\"start\": [76.0, 0.0], \"goal\": [0.0, 0.0]");
    dir.write("back.json", &back);
    let run = dir.run(&["chta", "back.json", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["hop_count"], 4);
    for h in plan["hops"].as_array().unwrap() {
        assert_eq!(h["direction"], "reverse");
        let angle = h["takeoff_angle_deg"].as_f64().unwrap();
        assert!((angle - 120.0).abs() < 1e-9, "{h}");
        assert!((h["landing_angle_deg"].as_f64().unwrap() + 120.0).abs() < 1e-9, "{h}");
        let lo = h["takeoff_interval_deg"][0].as_f64().unwrap();
        let hi = h["takeoff_interval_deg"][1].as_f64().unwrap();
        assert!(lo <= angle && angle <= hi && hi <= 120.0 + 1e-9, "{h}");
        assert!(h["landing"][0].as_f64().unwrap() < h["takeoff"][0].as_f64().unwrap());
    }
}

#[test]
fn vertices_closer_than_the_tolerance_are_refused() {
    let dir = Dir::new();
    let wall = r#"{"gravity": 3.711, "clearance": 0.05,
 "vertices": [[0.0, 0.0], [5.0, 0.0], [5.0000000001, 3.0], [10.0, 3.0]],
 "segments": [
  {"forward": {"takeoff_deg": [1, 89], "max_takeoff_speed": 10, "landing_deg": [-89, -1], "max_landing_speed": 10}},
  {"forward": {"takeoff_deg": [1, 89], "max_takeoff_speed": 10, "landing_deg": [-89, -1], "max_landing_speed": 10}},
  {"forward": {"takeoff_deg": [1, 89], "max_takeoff_speed": 10, "landing_deg": [-89, -1], "max_landing_speed": 10}}],
 "start": [0.0, 0.0], "goal": [10.0, 3.0], "points_per_segment": 3}"#;
    dir.write("wall.json", wall);
    let run = dir.run(&["chta", "wall.json"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["vertices 1 and 2", "wall.json"]);
}

/// A chain whose limits differ along it: a fast take-off at s, a slow landing bound there, and
/// a fast landing bound far off. A hop takes off under one segment's limits and lands under
/// another's, so the longest reach pairs the largest take-off bound with the largest landing
/// bound (a bound that paired each segment's own two once gave 2 hops at least for a 1-hop
/// plan, and a "proven" gap over ground that 11 hops cross).
fn mixed_limits_chain(vertices: &str, middle: &[&str], goal_x: f64) -> String {
    let fast = r#"{"forward": {"takeoff_deg": [0, 89], "max_takeoff_speed": 1.0, "landing_deg": [-89, 0], "max_landing_speed": 0.1}}"#;
    let last = r#"{"forward": {"takeoff_deg": [0, 89], "max_takeoff_speed": 0.01, "landing_deg": [-89, 0], "max_landing_speed": 10.0}}"#;
    let segments: Vec<&str> =
        std::iter::once(fast).chain(middle.iter().copied()).chain([last]).collect();
    format!(
        r#"{{"gravity": 1.0, "clearance": 0.01, "vertices": {vertices}, "segments": [{}],
            "start": [0.0, 0.5], "goal": [{goal_x}, 0.0]}}"#,
        segments.join(",")
    )
}

#[test]
fn the_lower_bound_and_the_proofs_hold_when_limits_differ_along_the_chain() {
    let dir = Dir::new();
    let slow = r#"{"forward": {"takeoff_deg": [0, 89], "max_takeoff_speed": 0.01, "landing_deg": [-89, 0], "max_landing_speed": 0.1}}"#;
    let one = mixed_limits_chain("[[0.0, 0.5], [0.2, 0.5], [0.21, 0.0], [3.0, 0.0]]", &[slow], 1.4);
    dir.write("one.json", &one);
    let p = dir.run(&["chta", "one.json", "--json"]).json();
    assert_eq!(p["hop_count"], 1, "{p}");
    assert!(p["lower_bound_hops"].as_u64().unwrap() <= 1, "{p}");

    let upright = r#"{"forward": {"takeoff_deg": [90, 90], "max_takeoff_speed": 0.01, "landing_deg": [-90, -90], "max_landing_speed": 0.1}}"#;
    let gap = mixed_limits_chain(
        "[[0.0, 0.5], [0.2, 0.5], [0.21, 0.0], [1.3, 0.0], [3.0, 0.0]]",
        &[upright, upright],
        1.45,
    );
    dir.write("gap.json", &gap);
    let coarse = dir.run(&["chta", "gap.json", "--points-per-segment", "0", "--json"]);
    let fine = dir.run(&["chta", "gap.json", "--points-per-segment", "1", "--json"]);
    assert_eq!(fine.code, 0, "k = 1 finds a path: {}", fine.stdout);
    let c = coarse.json();
    assert_ne!(c["infeasible"], "proven", "a path exists, so no proof may say none does: {c}");
    assert!(c["lower_bound_hops"].as_u64().unwrap() <= fine.json()["hop_count"].as_u64().unwrap());
}
