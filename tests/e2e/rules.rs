//! Rules and outputs (issue 10, parts 4 and 5): material rules that apply as documented, a robust
//! margin that cannot silently empty a cone, scenario names that stay inside `out/`, and
//! outputs that cannot be written reported as such (exit 4).

use saltus_testkit::{FRICTION_RULES, SCENARIO_HEAD};

use crate::util::{Dir, Run, says};

const MTL: &str = "newmtl rock\nKd 0.5 0.5 0.5\nnewmtl sand\nKd 0.9 0.8 0.5\n";
const OBJ: &str = "mtllib ground.mtl\nv 0 -5 0\nv 10 -5 0\nv 10 5 0\nv 0 5 0\nv 20 -5 0\nv 20 5 0\n\
usemtl rock\nf 1 2 3\nf 1 3 4\nusemtl sand\nf 2 5 6\nf 2 6 3\n";

/// A folder with the review's `friction/` terrain (10 m of rock, then 10 m of sand) and its
/// [`scenario`].
fn ground(rules: &str) -> Dir {
    let dir = Dir::new();
    dir.write("ground.mtl", MTL);
    dir.write("ground.obj", OBJ);
    scenario(&dir, rules);
    dir
}

/// `scenario.toml` with `rules` after the review's header.
fn scenario(dir: &Dir, rules: &str) {
    dir.write("scenario.toml", &format!("{SCENARIO_HEAD}points_per_segment = 0\n\n{rules}"));
}

fn slice(dir: &Dir) -> Run {
    dir.run(&[
        "slice",
        "--terrain",
        "ground.obj",
        "--start",
        "1,0,0",
        "--goal",
        "19,0,0",
        "--config",
        "scenario.toml",
        "--out",
        "chain.json",
    ])
}

fn segments(dir: &Dir) -> Vec<serde_json::Value> {
    let chain: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.file("chain.json")).unwrap()).unwrap();
    chain["segments"].as_array().unwrap().clone()
}

fn cone(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

fn near(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6
}

/// `review/friction/friction-base.toml`: the rock's cones apply over a friction base rule.
#[test]
fn material_cones_replace_a_friction_base_rule() {
    let dir = ground(&format!(
        "{FRICTION_RULES}\n[materials.rock]\ntakeoff_deg = [30.0, 60.0]\n\
             landing_deg = [-60.0, -30.0]\nrelative_to_slope = true\n"
    ));
    let run = slice(&dir);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let segs = segments(&dir);
    let (rock, sand) = (&segs[0]["forward"], &segs[segs.len() - 1]["forward"]);
    assert!(near(cone(&rock["takeoff_deg"]), [30.0, 60.0]), "rock: {rock}");
    assert!(near(cone(&rock["landing_deg"]), [-60.0, -30.0]), "rock: {rock}");
    let half = 0.5_f64.atan().to_degrees();
    assert!(near(cone(&sand["takeoff_deg"]), [90.0 - half, 90.0 + half]), "sand: {sand}");
}

/// `review/friction/both-in-one.toml`: one table with friction and cones is an error naming
/// it, for `saltus slice` and `saltus plan` alike.
#[test]
fn a_table_with_friction_and_cones_is_refused_naming_it() {
    let dir = ground(
        r#"[rules.forward]
friction = 0.5
takeoff_deg = [30.0, 60.0]
landing_deg = [-60.0, -30.0]
max_takeoff_speed = 10.0
max_landing_speed = 10.0
"#,
    );
    let run = slice(&dir);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("scenario.toml")
            && run.stderr.contains("rules.forward")
            && run.stderr.contains("friction"),
        "{}",
        run.stderr
    );
    assert!(!dir.file("chain.json").exists());
    let run = dir.run(&["plan", "scenario.toml"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("rules.forward"), "{}", run.stderr);
    // In a material table too, named.
    scenario(
        &dir,
        &format!(
            "{FRICTION_RULES}[materials.sand.reverse]\nfriction = 0.3\ntakeoff_deg = [100.0, 120.0]\n"
        ),
    );
    let run = slice(&dir);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("materials.sand.reverse"), "{}", run.stderr);
}

/// `[materials.NAME.forward]` and `[materials.NAME.reverse]` reach their direction only.
#[test]
fn per_direction_material_tables_reach_one_direction() {
    let dir = ground(
        r#"[rules.forward]
takeoff_deg = [30.0, 60.0]
landing_deg = [-60.0, -30.0]
max_takeoff_speed = 10.0
max_landing_speed = 10.0

[materials.sand.forward]
max_landing_speed = 3.0

[materials.rock.reverse]
friction = 1.0
"#,
    );
    let run = slice(&dir);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let segs = segments(&dir);
    let (rock, sand) = (&segs[0], &segs[segs.len() - 1]);
    assert_eq!(sand["forward"]["max_landing_speed"], 3.0);
    assert_eq!(sand["reverse"]["max_landing_speed"], 10.0, "{sand}");
    assert_eq!(rock["forward"]["max_landing_speed"], 10.0);
    assert!(near(cone(&rock["forward"]["takeoff_deg"]), [30.0, 60.0]), "{rock}");
    assert!(near(cone(&rock["reverse"]["takeoff_deg"]), [45.0, 135.0]), "{rock}");
    // An unknown key in a direction table is an error naming it.
    scenario(&dir, &format!("{FRICTION_RULES}[materials.sand.forward]\nmax_speed = 3.0\n"));
    let run = slice(&dir);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("max_speed"), "{}", run.stderr);
}

fn demo(dir: &Dir, extra: &str, name: &str) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/configs/demo.toml"))
        .unwrap()
        .replace("../assets", &format!("{root}/assets"));
    let file = format!("{name}.toml");
    dir.write(&file, &format!("{text}\n{extra}"));
    file
}

/// A robust margin wider than half a cone stops `saltus run` before any work, naming the key
/// and the rule, never a closed loop of silent `no_replan`.
#[test]
fn a_robust_margin_that_empties_a_cone_is_an_error() {
    let dir = Dir::new();
    // Only the speed margin given: the cone margin is the default 5 deg, too wide for 8 deg.
    let narrow = demo(&dir, "[montecarlo]\nrobust_speed_margin = 0.05\n", "narrow");
    dir.edit(&narrow, |text| {
        text.replace("takeoff_deg = [60.0, 90.0]", "takeoff_deg = [60.0, 68.0]")
    });
    let run = dir.run(&["run", &narrow, "--out", "o", "--runs", "1"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    for want in ["montecarlo.robust_cone_margin_deg", "(the default)", "rules.forward.takeoff_deg"]
    {
        assert!(run.stderr.contains(want), "{want}: {}", run.stderr);
    }
    assert!(!dir.file("o").exists(), "refused before any output");
    let wide = demo(&dir, "[montecarlo]\nrobust_cone_margin_deg = 16.0\n", "wide");
    let run = dir.run(&["run", &wide, "--out", "w", "--runs", "1"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    says(&run, &["robust_cone_margin_deg = 16", "wide.toml"]);
}

/// `name` names the folder `out/<name>/`: a path is refused.
#[test]
fn a_scenario_name_that_is_a_path_is_refused() {
    let dir = Dir::new();
    for bad in ["../../x", "a/b", "..", ""] {
        let file = demo(&dir, "", "named");
        dir.edit(&file, |text| text.replace("name = \"demo\"", &format!("name = {bad:?}")));
        let run = dir.run(&["run", &file, "--runs", "1"]);
        assert_eq!(run.code, 2, "{bad:?}: {}", run.stderr);
        assert!(run.stderr.contains("name:"), "{bad:?}: {}", run.stderr);
        let run = dir.run(&["plan", &file]);
        assert_eq!(run.code, 2, "{bad:?}: {}", run.stderr);
    }
    assert!(!dir.file("out").exists(), "nothing written");
}

/// An output that cannot be written (its parent is a regular file) exits 4, not 2.
#[test]
fn an_unwritable_output_exits_4() {
    let dir = Dir::new();
    dir.write("blocker", "a regular file, not a folder\n");
    let file = demo(&dir, "", "demo");
    let check = |run: Run, what: &str| {
        assert_eq!(run.code, 4, "{what}: {}", run.stderr);
        assert!(
            run.stderr.contains("cannot write") && run.stderr.contains("blocker"),
            "{what}: {}",
            run.stderr
        );
    };
    check(dir.run(&["run", &file, "--out", "blocker/o", "--runs", "1"]), "run --out");
    check(dir.run(&["plan", &file, "--svg", "blocker/p.svg"]), "plan --svg");
    check(dir.run(&["plan", &file, "--mcap", "blocker/p.mcap"]), "plan --mcap");
    check(
        dir.run(&[
            "slice",
            "--terrain",
            concat!(env!("CARGO_MANIFEST_DIR"), "/assets/terrain/demo.asc"),
            "--start",
            "5.5,30.5,0.09",
            "--goal",
            "115.5,30.5,3.43",
            "--out",
            "blocker/c.json",
        ]),
        "slice --out",
    );
    manifest(&dir, "");
    check(dir.run(&["batch", "m.toml", "--out", "blocker/r.jsonl"]), "batch --out");
    // A real shard (merge reads every field, for the merged batch's summary).
    assert_eq!(dir.run(&["batch", "m.toml", "--out", "s.jsonl"]).code, 0);
    check(dir.run(&["merge", "blocker/all.jsonl", "s.jsonl"]), "merge");
}

/// `m.toml`: a manifest of the demo scenario and terrain, then `rest`.
fn manifest(dir: &Dir, rest: &str) {
    let root = env!("CARGO_MANIFEST_DIR");
    dir.write(
        "m.toml",
        &format!(
            "scenario = \"{root}/configs/demo.toml\"\n[[terrain]]\nid = \"demo\"\n\
             path = \"{root}/assets/terrain/demo.asc\"\n{rest}"
        ),
    );
}

/// A `[[generate]]` that cannot place its missions on the terrain is an error naming it, not a
/// made-up mission off the terrain.
#[test]
fn a_generate_entry_that_cannot_place_missions_is_an_error() {
    let dir = Dir::new();
    manifest(
        &dir,
        "[[generate]]\nterrain = \"demo\"\ncount = 2\nseed = 7\nmin_distance = 500.0\nmax_distance = 600.0\n",
    );
    let run = dir.run(&["batch", "m.toml", "--out", "r.jsonl"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("generate[0]") && run.stderr.contains("m.toml"), "{}", run.stderr);
    assert!(std::fs::read_to_string(dir.file("r.jsonl")).map_or(true, |t| t.is_empty()));
}

/// A job-array variable that is set but not a number is an error, not "run every mission".
#[test]
fn a_malformed_job_array_variable_is_an_error() {
    let dir = Dir::new();
    manifest(&dir, "");
    let run = dir.run_with_env(
        &["batch", "m.toml", "--out", "r.jsonl"],
        &[("SLURM_ARRAY_TASK_ID", "three"), ("SLURM_ARRAY_TASK_COUNT", "4")],
    );
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("SLURM_ARRAY_TASK_ID"), "{}", run.stderr);
}
