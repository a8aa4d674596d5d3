//! `--rrd`, `--mcap`, `--spawn`, and the recordings `saltus run` writes by default, read back.

use crate::util::Dir;

const DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/demo.toml");
const MARS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml");

fn hop_count(plan_json: &serde_json::Value) -> u64 {
    plan_json["hop_count"].as_u64().unwrap()
}

/// `saltus plan --rrd --mcap`: both files, holding the plan that was printed.
#[test]
fn plan_writes_both_recordings() {
    let dir = Dir::new();
    let run = dir.run(&["plan", DEMO, "--json", "--rrd", "p.rrd", "--mcap", "p.mcap"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let hops = hop_count(&run.json());
    let rrd = saltus_record::inspect::rrd(&dir.file("p.rrd")).unwrap();
    assert_eq!(rrd.footers, 2, "the recording and its blueprint");
    for e in ["/mission/terrain", "/mission/chain", "/mission/plan/arcs", "/mission/hopper"] {
        assert!(rrd.rows.contains_key(e), "{e} in {:?}", rrd.rows.keys());
    }
    // A value per hop, and the series' static name and colour.
    assert_eq!(rrd.rows["/stats/plan/takeoff_speed_mps"], hops as usize + 1);
    assert!(!rrd.rows.keys().any(|k| k.contains("montecarlo")), "no replay in a plan");
    assert!(!rrd.rows.keys().any(|k| k.contains("landing_error")), "no landing errors");
    let mcap = saltus_record::inspect::mcap(&dir.file("p.mcap"), |_, _, _, _| {}).unwrap();
    assert_eq!(mcap.channels["/saltus/hop"].messages, hops);
    assert_eq!(mcap.channels["/saltus/plan"].messages, 1);
    assert_eq!(mcap.channels["/saltus/montecarlo/landing"].messages, 0);
}

/// `saltus run` writes recording.rrd and recording.mcap into its folder unless told not to,
/// with the replay in them.
#[test]
#[expect(clippy::float_cmp, reason = "the plotted rates are montecarlo.json's, bit for bit")]
fn run_records_by_default() {
    let dir = Dir::new();
    let run = dir.run(&["run", MARS, "--out", "o", "--runs", "3"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let rrd = saltus_record::inspect::rrd(&dir.file("o").join("recording.rrd")).unwrap();
    for h in 1..=4 {
        assert_eq!(rrd.rows[&format!("/mission/montecarlo/hop_{h}/landings")], 1);
    }
    // A value per hop, and the series' static name and colour.
    assert_eq!(rrd.rows["/stats/landing_error_m/median"], 4 + 1);
    assert_eq!(rrd.static_rows["/stats/landing_error_m/median"], 1);
    // Every closed loop of the run, in its own entity; the layout; the Foxglove layout beside
    // the MCAP file.
    for planner in ["fewest_hops", "safest", "min_success"] {
        assert_eq!(rrd.rows[&format!("/mission/closed_loop/{planner}/paths")], 1, "{planner}");
    }
    assert!(rrd.blueprint_activated);
    assert_eq!(rrd.blueprint_eyes.len(), 1, "the 3-D view's eye is set");
    // Predicted against observed success: each loop's last running rate is montecarlo.json's,
    // and its prediction the model's closed loop's; its reliability bins, drawn when it has
    // any.
    let mc = std::fs::read_to_string(dir.file("o").join("montecarlo.json")).unwrap();
    let mc: serde_json::Value = serde_json::from_str(&mc).unwrap();
    for entry in mc["closed_loops"].as_array().unwrap() {
        let planner = entry["planner"].as_str().unwrap();
        let series = |name: &str, timeline: &str| {
            rrd.scalars[&format!("/stats/success/{planner}/{name}")][timeline].clone()
        };
        let observed = series("observed", "run");
        assert_eq!(observed.len(), 3, "{planner}: one value per run");
        let rate = entry["success_rate"].as_f64().unwrap();
        assert_eq!(observed[2].1, rate, "{planner}");
        assert_eq!(series("observed", "sim_time").last().unwrap().1, rate, "{planner}");
        let wilson = &entry["wilson95"];
        assert_eq!(series("wilson95_low", "run")[2].1, wilson[0].as_f64().unwrap(), "{planner}");
        assert_eq!(series("wilson95_high", "run")[2].1, wilson[1].as_f64().unwrap(), "{planner}");
        let predicted = entry["predicted_success"].as_f64().unwrap();
        assert!(series("predicted", "run").iter().all(|&(_, p)| p == predicted), "{planner}");
        let bins = entry["reliability"].as_array().map_or(0, Vec::len);
        let drawn = rrd.static_rows.get(&format!("/stats/reliability/{planner}")).copied();
        assert_eq!(drawn, (bins > 0).then_some(1), "{planner}");
    }
    let bins: usize = mc["closed_loops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["reliability"].as_array().map_or(0, Vec::len))
        .sum();
    // The terrain: the 76 m mission due north plus a margin of 30 + 0.5 x 76 = 68 m (and a
    // cell), not the 1 km tile; with normals.
    let [x0, x1, y0, y1] = rrd.mesh_extents["/mission/terrain"];
    eprintln!("terrain drawn over x {x0}..{x1}, y {y0}..{y1} m");
    let m = 68.0 + 2f64.sqrt() + 1e-3;
    assert!(x0 >= -m && x1 <= m && y0 >= -m && y1 <= 76.0 + m, "{x0}..{x1}, {y0}..{y1}");
    assert!(x1 - x0 > 2.0 * 66.0 && y1 - y0 > 76.0 + 2.0 * 66.0, "{x0}..{x1}, {y0}..{y1}");
    assert!(rrd.components["/mission/terrain"].contains("Mesh3D:vertex_normals"));
    assert!(rrd.entity_timelines["/stats/landing_error_m/median"].contains("sim_time"));
    let layout = std::fs::read_to_string(dir.file("o").join("recording.layout.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&layout).unwrap();
    assert_eq!(layout["configById"]["3D!mission"]["followTf"], "mission");
    // Each landing message's error is its distance from its hop's planned landing.
    let mut planned = std::collections::BTreeMap::new();
    let mut landings = Vec::new();
    let v = |p: &serde_json::Value| ["x", "y", "z"].map(|k| p[k].as_f64().unwrap());
    let mcap = saltus_record::inspect::mcap(&dir.file("o").join("recording.mcap"), |t, _, d, _| {
        let msg: serde_json::Value = serde_json::from_slice(d).unwrap();
        match t {
            "/saltus/montecarlo/hop" => {
                planned.insert(msg["hop"].as_u64().unwrap(), v(&msg["planned_m"]));
            }
            "/saltus/montecarlo/landing" => landings.push(msg),
            _ => {}
        }
    })
    .unwrap();
    assert!(!landings.is_empty());
    for l in &landings {
        let (p, q) = (v(&l["point_m"]), planned[&l["hop"].as_u64().unwrap()]);
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        assert!((d - l["error_m"].as_f64().unwrap()).abs() < 1e-9, "{l}");
    }
    assert_eq!(mcap.channels["/saltus/hop"].messages, 4);
    assert_eq!(mcap.channels["/saltus/montecarlo/reliability"].messages, bins as u64);
    // What Foxglove lists of the file: every topic with its schema, encodings and message
    // counts (read and in the summary's statistics), the chunks' compression and indexes.
    insta::assert_snapshot!("mars_run_3_mcap_summary", format!("{mcap:#?}"));
    let run = dir.run(&["run", MARS, "--out", "q", "--runs", "2", "--no-recordings"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(dir.file("q").join("montecarlo.json").is_file());
    assert!(!dir.file("q").join("recording.rrd").exists());
    assert!(!dir.file("q").join("recording.mcap").exists());
    assert!(!dir.file("q").join("recording.layout.json").exists());
}

/// `--spawn` without `rerun` on PATH: a clear error before any work, exit 2; with a `rerun`
/// on PATH, it is started on the written file.
#[cfg(unix)]
#[test]
fn spawn_needs_the_viewer_and_opens_the_file() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = Dir::new();
    let empty = dir.file("empty-bin");
    std::fs::create_dir(&empty).unwrap();
    let path = empty.to_string_lossy().into_owned();
    let run = dir.run_with_env(&["plan", DEMO, "--spawn", "--rrd", "s.rrd"], &[("PATH", &path)]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("`rerun` is not on PATH"), "{}", run.stderr);
    assert!(run.stderr.contains("pip install rerun-sdk==0.36.3"), "{}", run.stderr);
    assert!(!dir.file("s.rrd").exists());
    // A stand-in viewer that notes what it was asked to open.
    let bin = dir.file("bin");
    std::fs::create_dir(&bin).unwrap();
    let log = dir.file("viewer.log");
    let script = format!("#!/bin/sh\necho \"$@\" > '{}'\n", log.display());
    let fake = bin.join("rerun");
    std::fs::write(&fake, script).unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:/usr/bin:/bin", bin.display());
    let run = dir.run_with_env(&["plan", DEMO, "--spawn", "--rrd", "s.rrd"], &[("PATH", &path)]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mut opened = String::new();
    for _ in 0..100 {
        opened = std::fs::read_to_string(&log).unwrap_or_default();
        if !opened.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert_eq!(opened.trim(), "s.rrd");
    assert_eq!(saltus_record::inspect::rrd(&dir.file("s.rrd")).unwrap().footers, 2);
}

/// A recording that cannot be written is an error naming the file, exit 4 (an output, not
/// invalid input), and leaves nothing.
#[test]
fn an_unwritable_recording_is_a_clear_error() {
    let dir = Dir::new();
    let run = dir.run(&["plan", DEMO, "--mcap", "missing/dir/p.mcap"]);
    assert_eq!(run.code, 4, "{}", run.stderr);
    assert!(run.stderr.contains("missing/dir/p.mcap"), "{}", run.stderr);
    assert!(!dir.file("missing").exists());
}
