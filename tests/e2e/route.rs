//! `saltus plan` with `routing = "waypoints"`: routes around what the line cannot cross.

use std::fmt::Write as _;

use serde_json::Value;

use crate::terrain::{refused, scenario, xyz};
use crate::util::Dir;

/// A 200 x 120 m plain at 1 m cells with a wall 60 m high (four times the highest a 10 m/s hop
/// rises on Mars) across x = 98..102 from y = `wall_from_y` to the northern edge.
fn walled_asc(wall_from_y: f64) -> String {
    plain_asc(wall_from_y, "60.0")
}

/// [`walled_asc`] with `wall` written where the wall stands: a height, or the NODATA value
/// -9999 for a hole in the DEM.
fn plain_asc(wall_from_y: f64, wall: &str) -> String {
    let (w, h) = (201, 121);
    let mut asc = format!(
        "ncols {w}\nnrows {h}\nxllcorner -0.5\nyllcorner -0.5\ncellsize 1\nNODATA_value -9999\n"
    );
    for r in 0..h {
        let y = f64::from(h - 1 - r);
        let row: Vec<String> = (0..w)
            .map(|c| {
                let x = f64::from(c);
                if (98.0..=102.0).contains(&x) && y >= wall_from_y {
                    return wall.to_owned();
                }
                format!("{:.4}", 0.02 * (x / 7.0).sin() * (y / 5.0).cos())
            })
            .collect();
        writeln!(asc, "{}", row.join(" ")).unwrap();
    }
    asc
}

const S: [f64; 3] = [20.0, 60.0, 0.0];
const G: [f64; 3] = [180.0, 60.0, 0.0];

fn route(dir: &Dir, args: &[&str]) -> Value {
    let mut all = vec!["plan", "walled.toml", "--routing", "waypoints", "--json"];
    all.extend_from_slice(args);
    let run = dir.run(&all);
    assert_eq!(run.code, 0, "{}\n{}", run.stderr, run.stdout);
    run.json()
}

fn walled_dir(wall_from_y: f64) -> Dir {
    let dir = Dir::new();
    dir.write("walled.asc", &walled_asc(wall_from_y));
    dir.write("walled.toml", &scenario("walled.asc", S, G, ""));
    dir
}

#[test]
#[allow(clippy::float_cmp, reason = "consecutive legs share their node, to the bit")]
fn a_route_goes_around_a_wall_the_line_cannot_cross() {
    let dir = walled_dir(30.0);
    let line = dir.run(&["plan", "walled.toml", "--json"]);
    assert_eq!(line.code, 1, "the line has no plan: {}", line.stdout);

    let r = route(&dir, &[]);
    assert_eq!(r["routing"], "waypoints");
    assert_eq!(r["feasible"], true);
    assert_eq!(r["search"]["line_hops"], Value::Null);
    let hops = r["hops"].as_array().unwrap();
    assert_eq!(r["hop_count"].as_u64().unwrap() as usize, hops.len());
    assert!(hops.len() as u64 >= r["lower_bound_hops"].as_u64().unwrap());
    let legs = r["legs"].as_array().unwrap();
    assert!(legs.len() >= 2, "a detour has a waypoint: {r}");
    // The legs join end to end from s to g, and list every hop once, in order.
    let mut next_hop = 0;
    let mut at = S;
    for leg in legs {
        let (a, b) = (xyz(&leg["start_3d"]), xyz(&leg["goal_3d"]));
        assert_eq!([a[0], a[1]], [at[0], at[1]], "legs join: {leg}");
        at = b;
        for i in leg["hops"].as_array().unwrap() {
            assert_eq!(i.as_u64().unwrap() as usize, next_hop);
            next_hop += 1;
        }
    }
    assert_eq!([at[0], at[1]], [G[0], G[1]]);
    assert_eq!(next_hop, hops.len());
    // Each hop lands where the next takes off, and every take-off and landing is off the wall.
    for pair in hops.windows(2) {
        let (l, t) = (xyz(&pair[0]["landing_3d"]), xyz(&pair[1]["takeoff_3d"]));
        for k in 0..3 {
            assert!((l[k] - t[k]).abs() < 1e-6, "hops join: {l:?} {t:?}");
        }
    }
    for h in hops {
        for p in [xyz(&h["takeoff_3d"]), xyz(&h["landing_3d"])] {
            assert!(p[2] < 1.0, "no hop takes off or lands on the wall: {p:?}");
        }
    }
}

#[test]
fn every_leg_is_the_plan_of_its_own_two_ends() {
    let dir = walled_dir(30.0);
    let r = route(&dir, &[]);
    let hops = r["hops"].as_array().unwrap();
    for leg in r["legs"].as_array().unwrap() {
        let (a, b) = (xyz(&leg["start_3d"]), xyz(&leg["goal_3d"]));
        let point = |p: [f64; 3]| format!("{:?},{:?},{:?}", p[0], p[1], p[2]);
        let (pa, pb) = (point(a), point(b));
        let run = dir.run(&["plan", "walled.toml", "--start", &pa, "--goal", &pb, "--json"]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let own = run.json();
        let own_hops = own["hops"].as_array().unwrap();
        let ours: Vec<&Value> = leg["hops"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| &hops[i.as_u64().unwrap() as usize])
            .collect();
        assert_eq!(own_hops.len(), ours.len());
        for (o, h) in own_hops.iter().zip(ours) {
            assert_eq!(o, h, "the leg's hop is the plan's, to the bit");
        }
        assert_eq!(own["resolution"], leg["resolution"]);
        assert_eq!(own["slice"]["heading_deg"], leg["heading_deg"]);
    }
}

#[test]
fn where_the_line_has_a_plan_the_route_has_no_more_hops() {
    // No wall: the plain alone (its wall would start north of the DEM).
    let dir = walled_dir(200.0);
    let line = dir.run(&["plan", "walled.toml", "--json"]);
    assert_eq!(line.code, 0, "{}", line.stderr);
    let line_hops = line.json()["hop_count"].as_u64().unwrap();
    let r = route(&dir, &[]);
    assert_eq!(r["search"]["line_hops"].as_u64(), Some(line_hops));
    assert!(r["hop_count"].as_u64().unwrap() <= line_hops);
}

#[test]
fn a_spent_budget_or_a_narrow_corridor_says_what_was_searched() {
    let dir = walled_dir(30.0);
    // Only the corridor within 20 m of the line: the wall spans it all.
    dir.write(
        "narrow.toml",
        &scenario(
            "walled.asc",
            S,
            G,
            "[waypoints]\ncorridor_m = 20.0\nmax_corridor_m = 20.0\nspacing_m = 20.0\n",
        ),
    );
    let run = dir.run(&["plan", "narrow.toml", "--routing", "waypoints", "--json"]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    let r = run.json();
    assert_eq!(r["feasible"], false);
    assert_eq!(r["infeasible"], "not_found");
    let reason = r["reason"].as_str().unwrap();
    assert!(reason.contains("20.0 m either side") && reason.contains("legs solved"), "{reason}");
    assert!(r["hops"].as_array().unwrap().is_empty());

    dir.write("few.toml", &scenario("walled.asc", S, G, "[waypoints]\nmax_legs = 3\n"));
    let run = dir.run(&["plan", "few.toml", "--routing", "waypoints", "--json"]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    let r = run.json();
    assert_eq!(r["infeasible"], "budget");
    assert_eq!(r["search"]["legs_solved"], 3);
    assert!(r["reason"].as_str().unwrap().contains("waypoints.max_legs"), "{r}");
    let table = dir.run(&["plan", "few.toml", "--routing", "waypoints"]);
    assert_eq!(table.code, 1);
    assert!(table.stdout.starts_with("no route: "), "{}", table.stdout);
}

#[test]
fn bad_routing_input_names_the_key() {
    let dir = walled_dir(30.0);
    let cases: [(&str, &str, &[&str]); 7] = [
        ("routing = \"detour\"\n", "", &["routing", "\"detour\"", "\"waypoints\""]),
        ("", "[waypoints]\ncorridor_m = 0.0\n", &["waypoints.corridor_m", "got 0"]),
        ("", "[waypoints]\nspacing_m = -3.0\n", &["waypoints.spacing_m"]),
        ("", "[waypoints]\nmax_corridor_m = nan\n", &["waypoints.max_corridor_m", "NaN"]),
        ("", "[waypoints]\ncorridor_m = 1e12\n", &["waypoints.corridor_m", "1000000"]),
        ("", "[waypoints]\nmax_nodes = 0\n", &["waypoints.max_nodes", "[2, 100000]"]),
        (
            "",
            "[waypoints]\ncorridor_m = 50.0\nmax_corridor_m = 10.0\n",
            &["waypoints.max_corridor_m", "narrower"],
        ),
    ];
    for (i, (top, table, needles)) in cases.iter().enumerate() {
        let text = format!("{top}{}", scenario("walled.asc", S, G, table));
        let name = format!("bad{i}.toml");
        dir.write(&name, &text);
        let run = dir.run(&["plan", &name]);
        refused(&run, &name, needles);
    }
    let run = dir.run(&["plan", "walled.toml", "--routing", "sideways"]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("sideways"), "{}", run.stderr);
    let run = dir.run(&["plan", "walled.toml", "--routing", "waypoints", "--frontier"]);
    refused(&run, "a route's frontier", &["--frontier", "routing = \"line\""]);
}

/// The walled plain planned for the highest predicted success within 30 hops.
fn safest_walled_dir() -> Dir {
    let dir = walled_dir(30.0);
    let table = "[montecarlo]\nmax_hops = 30\n";
    dir.write(
        "safe.toml",
        &format!("objective = \"safest\"\n{}", scenario("walled.asc", S, G, table)),
    );
    dir
}

#[test]
fn a_safest_route_is_the_product_of_its_legs_each_the_safest_plan_of_its_own_ends() {
    let dir = safest_walled_dir();
    let run = dir.run(&["plan", "safe.toml", "--routing", "waypoints", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let r = run.json();
    assert_eq!(r["objective"], "safest");
    let hops = r["hops"].as_array().unwrap();
    assert!(hops.len() <= 30);
    let product: f64 = hops.iter().map(|h| h["success_probability"].as_f64().unwrap()).product();
    assert!((r["predicted_success"].as_f64().unwrap() - product).abs() < 1e-12, "{r}");
    assert!(product > 0.9, "around the wall by safe hops: {product}");
    let legs = r["legs"].as_array().unwrap();
    assert!(legs.len() >= 2, "a detour: {r}");
    for (i, leg) in legs.iter().enumerate() {
        let ours = leg["hops"].as_array().unwrap();
        let (a, b) = (xyz(&leg["start_3d"]), xyz(&leg["goal_3d"]));
        let table = format!("[montecarlo]\nmax_hops = {}\n", ours.len());
        let name = format!("leg{i}.toml");
        dir.write(
            &name,
            &format!("objective = \"safest\"\n{}", scenario("walled.asc", a, b, &table)),
        );
        let own = dir.run(&["plan", &name, "--json"]);
        assert_eq!(own.code, 0, "{}", own.stderr);
        let own = own.json();
        let own_hops = own["hops"].as_array().unwrap();
        assert_eq!(own_hops.len(), ours.len());
        for (o, k) in own_hops.iter().zip(ours) {
            assert_eq!(
                o,
                &hops[k.as_u64().unwrap() as usize],
                "leg {i}: the plan's hop, to the bit"
            );
        }
    }
}

#[test]
fn a_safest_route_is_at_least_as_safe_as_the_line() {
    let dir = walled_dir(200.0);
    let table = "[montecarlo]\nmax_hops = 30\n";
    dir.write(
        "safe.toml",
        &format!("objective = \"safest\"\n{}", scenario("walled.asc", S, G, table)),
    );
    let line = dir.run(&["plan", "safe.toml", "--json"]);
    assert_eq!(line.code, 0, "{}", line.stderr);
    let line = line.json()["predicted_success"].as_f64().unwrap();
    let run = dir.run(&["plan", "safe.toml", "--routing", "waypoints", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let route = run.json()["predicted_success"].as_f64().unwrap();
    assert!(route >= line, "route {route} against the line's {line}");
}

#[test]
fn the_closed_loops_fly_the_route_around_the_wall_as_predicted() {
    let dir = safest_walled_dir();
    let line = dir.run(&["run", "safe.toml", "--runs", "4", "--no-recordings", "--out", "line"]);
    assert_eq!(line.code, 1, "the line has no plan: {}", line.stdout);
    let run =
        dir.run(&["run", "safe.toml", "--routing", "waypoints", "--runs", "40", "--out", "out"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    for file in
        ["plan.json", "plan.svg", "montecarlo.json", "reliability.svg", "trajectories-top.svg"]
    {
        assert!(dir.file(&format!("out/{file}")).exists(), "{file}");
    }
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.file("out/plan.json")).unwrap()).unwrap();
    assert_eq!(plan["routing"], "waypoints");
    let mc: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.file("out/montecarlo.json")).unwrap())
            .unwrap();
    let safest = mc["closed_loops"].as_array().unwrap().iter().find(|l| l["planner"] == "safest");
    let safest = safest.unwrap();
    // 99 of 100 runs reached g, 97.5 % predicted (seed 1, when written).
    let (observed, predicted) =
        (safest["success_rate"].as_f64().unwrap(), safest["predicted_success"].as_f64().unwrap());
    assert!(observed >= 0.9, "{safest}");
    let se = (predicted * (1.0 - predicted) / 40.0).sqrt();
    assert!((observed - predicted).abs() <= 0.015_f64.max(2.5 * se), "{safest}");
    assert!(run.stdout.contains("route: ") && run.stdout.contains("closed loop"), "{}", run.stdout);
    // The recordings show the route: every hop of every leg, each loop's runs.
    let hops = plan["hops"].as_array().unwrap().len() as u64;
    let mcap = saltus_record::inspect::mcap(&dir.file("out/recording.mcap"), |_, _, _, _| {});
    assert_eq!(mcap.unwrap().channels["/saltus/hop"].messages, hops);
    let rrd = saltus_record::inspect::rrd(&dir.file("out/recording.rrd")).unwrap();
    assert_eq!(rrd.rows["/stats/plan/takeoff_speed_mps"], hops as usize + 1);
    for planner in ["fewest_hops", "safest", "min_success"] {
        assert_eq!(rrd.rows[&format!("/mission/closed_loop/{planner}/paths")], 1, "{planner}");
    }
    let planned = dir.run(&["plan", "safe.toml", "--routing", "waypoints", "--mcap", "p.mcap"]);
    assert_eq!(planned.code, 0, "{}", planned.stderr);
    let mcap = saltus_record::inspect::mcap(&dir.file("p.mcap"), |_, _, _, _| {}).unwrap();
    assert_eq!(mcap.channels["/saltus/hop"].messages, hops);
}

#[test]
fn the_readme_ridge_is_routed_around_and_its_map_drawn() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = Dir::new();
    let config = format!("{root}/configs/ridge.toml");
    let line = dir.run(&["plan", &config, "--routing", "line"]);
    assert_eq!(line.code, 1, "the ridge blocks the line: {}", line.stdout);
    let run = dir.run(&["plan", &config, "--json", "--svg", "route.svg"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let r = run.json();
    assert_eq!(r["feasible"], true);
    let legs = r["legs"].as_array().unwrap().len();
    let svg = std::fs::read_to_string(dir.file("route.svg")).unwrap();
    let hops = r["hop_count"].as_u64().unwrap();
    let title = format!("<title>saltus route: ridge — {legs} legs, {hops} hops</title>");
    assert!(svg.contains(&title), "{title} in the map");
    assert_eq!(svg.matches("<polyline").count(), legs, "a line per leg");
}

#[test]
fn a_routed_batch_gives_each_mission_its_route_and_the_line_s_hops() {
    let dir = walled_dir(30.0);
    dir.write(
        "routed.toml",
        &format!("routing = \"waypoints\"\n{}", scenario("walled.asc", S, G, "")),
    );
    dir.write(
        "m.toml",
        "scenario = \"routed.toml\"\n[[terrain]]\nid = \"walled\"\npath = \"walled.asc\"\n\
         [[mission]]\nid = \"around\"\nterrain = \"walled\"\nstart = [20.0, 60.0, 0.0]\ngoal = [180.0, 60.0, 0.0]\n\
         [[mission]]\nid = \"south\"\nterrain = \"walled\"\nstart = [20.0, 10.0, 0.0]\ngoal = [180.0, 10.0, 0.0]\n",
    );
    let run = dir.run(&["batch", "m.toml", "--out", "out.jsonl", "--jobs", "1"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(dir.file("out.jsonl")).unwrap();
    let lines: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let by_id = |id: &str| lines.iter().find(|l| l["id"] == id).unwrap();
    let around = by_id("around");
    assert_eq!(around["routing"], "waypoints");
    assert_eq!(around["status"], "feasible");
    assert!(around["legs"].as_u64().unwrap() >= 2);
    assert_eq!(around.get("line_hop_count"), None, "the line has no plan");
    // South of the wall the line is free: the route has no more hops than it.
    let south = by_id("south");
    assert_eq!(south["status"], "feasible");
    assert!(south["hop_count"].as_u64() <= south["line_hop_count"].as_u64());
    // Each line is what saltus plan routes for the mission.
    let plan = route(&dir, &[]);
    assert_eq!(around["hop_count"], plan["hop_count"]);
    assert_eq!(around["legs"].as_u64(), Some(plan["legs"].as_array().unwrap().len() as u64));

    // Replayed open loop: a landing error per hop of the route, as for a plan along the line.
    let replay = dir.run(&["batch", "m.toml", "--out", "mc.jsonl", "--montecarlo", "5"]);
    assert_eq!(replay.code, 0, "{}", replay.stderr);
    let text = std::fs::read_to_string(dir.file("mc.jsonl")).unwrap();
    let lines: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let around = lines.iter().find(|l| l["id"] == "around").unwrap();
    let mc = &around["montecarlo"];
    assert_eq!(mc["runs"], 5, "{around}");
    let errors = mc["median_error_m"].as_array().unwrap();
    assert_eq!(errors.len() as u64, around["hop_count"].as_u64().unwrap());
    assert!(errors.iter().all(|e| e.as_f64().is_some_and(|m| m >= 0.0)), "{mc}");
}

#[test]
fn a_route_around_a_hole_in_the_dem_is_replayed() {
    let dir = Dir::new();
    dir.write("holed.asc", &plain_asc(30.0, "-9999"));
    let table = "[montecarlo]\nmax_hops = 30\n";
    dir.write(
        "holed.toml",
        &format!("objective = \"safest\"\n{}", scenario("holed.asc", S, G, table)),
    );
    let line = dir.run(&["plan", "holed.toml"]);
    assert_ne!(line.code, 0, "the line crosses the hole: {}", line.stdout);
    let args = ["run", "holed.toml", "--routing", "waypoints", "--runs", "5", "--out", "o"];
    let run = dir.run(&args);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mc: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.file("o/montecarlo.json")).unwrap())
            .unwrap();
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.file("o/plan.json")).unwrap()).unwrap();
    let hops = plan["hops"].as_array().unwrap().len();
    assert_eq!(mc["open_loop"]["landings"].as_array().unwrap().len(), hops);
    assert!(
        dir.file("o/recording.mcap").is_file() && dir.file("o/trajectories-side.svg").is_file()
    );
}
