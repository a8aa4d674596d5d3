//! `saltus slice` and `saltus plan`: terrain files in, chains and 3-D-checked plans out.

use std::fmt::Write as _;
use std::path::Path;

use saltus_testkit::TiffField;
use serde_json::Value;

use crate::util::{Dir, Run};

/// The ramp's rise per metre in x.
const RAMP_SLOPE: f64 = 0.05;

pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

pub fn xyz(v: &Value) -> [f64; 3] {
    [num(&v[0]), num(&v[1]), num(&v[2])]
}

#[track_caller]
pub fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} is not {b} (within {tol})");
}

#[track_caller]
pub fn close3(a: [f64; 3], b: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        close(a[k], b[k], tol, &format!("{what}[{k}]"));
    }
}

/// An angle in degrees brought into (-180, 180].
fn wrap_deg(a: f64) -> f64 {
    let r = a.rem_euclid(360.0);
    if r > 180.0 { r - 360.0 } else { r }
}

/// Two cones [min, max] in degrees agree modulo 360.
#[track_caller]
fn same_cone(got: &Value, want: [f64; 2], what: &str) {
    let (lo, hi) = (num(&got[0]), num(&got[1]));
    close(hi - lo, want[1] - want[0], 1e-9, &format!("{what} width"));
    close(wrap_deg(lo - want[0]), 0.0, 1e-9, &format!("{what} min {lo} vs {}", want[0]));
}

/// A 40 m x 10 m ramp rising `RAMP_SLOPE` per metre in x, as `nx` x `ny` quads of two
/// triangles each.
fn ramp_obj(nx: usize, ny: usize) -> String {
    let mut out = String::from("# a ramp\n");
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (40.0 * i as f64 / nx as f64, 10.0 * j as f64 / ny as f64);
            writeln!(out, "v {x} {y} {}", RAMP_SLOPE * x).unwrap();
        }
    }
    let id = |i: usize, j: usize| j * (nx + 1) + i + 1;
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            writeln!(out, "f {a} {b} {c}\nf {a} {c} {d}").unwrap();
        }
    }
    out
}

/// A scenario with the paper's Mars limits; `extra` is appended (material tables).
pub fn scenario(terrain: &str, start: [f64; 3], goal: [f64; 3], extra: &str) -> String {
    format!(
        "name = \"e2e\"\n\
         terrain = \"{terrain}\"\n\
         start = [{:?}, {:?}, {:?}]\n\
         goal = [{:?}, {:?}, {:?}]\n\
         gravity = 3.711\n\
         clearance = 0.05\n\
         snap_tolerance = 0.5\n\
         points_per_segment = \"auto\"\n\
         \n\
         [rules.forward]\n\
         takeoff_deg = [60.0, 90.0]\n\
         landing_deg = [-90.0, -60.0]\n\
         relative_to_slope = true\n\
         max_takeoff_speed = 10.0\n\
         max_landing_speed = 10.0\n\
         {extra}",
        start[0], start[1], start[2], goal[0], goal[1], goal[2]
    )
}

/// Perpendicular distance of `p` from the line through `s` and `g` in x-y, and the fraction
/// along s -> g of its foot.
fn on_line(p: [f64; 3], s: [f64; 3], g: [f64; 3]) -> (f64, f64) {
    let (dx, dy) = (g[0] - s[0], g[1] - s[1]);
    let len = dx.hypot(dy);
    let (px, py) = (p[0] - s[0], p[1] - s[1]);
    ((px * dy - py * dx).abs() / len, (px * dx + py * dy) / (len * len))
}

/// Checks what every plan made from terrain must satisfy: hops on the surface `height` and
/// on the s-g line, with the s-g heading, joined end to end from s to g (both projected onto
/// the surface).
#[track_caller]
fn check_lifted_plan(plan: &Value, s: [f64; 3], g: [f64; 3], height: &dyn Fn(f64, f64) -> f64) {
    assert_eq!(plan["feasible"], true, "{plan}");
    let hops = plan["hops"].as_array().unwrap();
    assert!(!hops.is_empty());
    assert_eq!(plan["hop_count"].as_u64().unwrap(), hops.len() as u64);
    let psi = (g[1] - s[1]).atan2(g[0] - s[0]).to_degrees();
    close(num(&plan["slice"]["heading_deg"]), psi, 1e-9, "slice heading");
    close(num(&plan["slice"]["length_m"]), (g[0] - s[0]).hypot(g[1] - s[1]), 1e-9, "length");
    close3(xyz(&plan["slice"]["start_3d"]), s, 0.0, "slice start_3d is s as given");
    close3(xyz(&plan["slice"]["goal_3d"]), g, 0.0, "slice goal_3d is g as given");
    close(num(&plan["slice"]["start_offset_m"]), s[2] - height(s[0], s[1]), 1e-6, "s offset");
    close(num(&plan["slice"]["goal_offset_m"]), g[2] - height(g[0], g[1]), 1e-6, "g offset");
    let mut previous: Option<[f64; 3]> = None;
    for (n, h) in hops.iter().enumerate() {
        let (a, b) = (xyz(&h["takeoff_3d"]), xyz(&h["landing_3d"]));
        for (p, which) in [(a, "takeoff_3d"), (b, "landing_3d")] {
            let what = format!("hop {n} {which} {p:?}");
            close(p[2], height(p[0], p[1]), 1e-6, &format!("{what} on the surface"));
            let (off, t) = on_line(p, s, g);
            assert!(off <= 1e-6, "{what} is {off} m off the s-g line");
            assert!((-1e-9..=1.0 + 1e-9).contains(&t), "{what} lies outside s..g ({t})");
        }
        // The 2-D hop is the 3-D one in chain coordinates: u is the distance from s.
        let u = |p: [f64; 3]| (p[0] - s[0]).hypot(p[1] - s[1]);
        close(num(&h["takeoff"][0]), u(a), 1e-6, &format!("hop {n} takeoff u"));
        close(num(&h["landing"][0]), u(b), 1e-6, &format!("hop {n} landing u"));
        close(num(&h["takeoff"][1]), a[2], 1e-9, &format!("hop {n} takeoff z"));
        close(num(&h["landing"][1]), b[2], 1e-9, &format!("hop {n} landing z"));
        let heading = num(&h["heading_deg"]);
        match h["direction"].as_str().unwrap() {
            "forward" => {
                close(heading, psi, 1e-9, &format!("hop {n} heading"));
                assert!(on_line(b, s, g).1 > on_line(a, s, g).1, "hop {n} goes toward g");
            }
            "reverse" => close(wrap_deg(heading - psi - 180.0), 0.0, 1e-9, "reverse heading"),
            other => panic!("hop {n} direction {other}"),
        }
        match previous {
            None => close3(a, [s[0], s[1], height(s[0], s[1])], 1e-9, "first take-off is s"),
            Some(p) => close3(a, p, 1e-9, &format!("hop {n} takes off where hop {} landed", n - 1)),
        }
        previous = Some(b);
    }
    close3(previous.unwrap(), [g[0], g[1], height(g[0], g[1])], 1e-9, "last landing is g");
}

/// Exit 2, no plan on stdout, and every one of `needles` in stderr.
#[track_caller]
pub fn refused(run: &Run, case: &str, needles: &[&str]) {
    assert_eq!(run.code, 2, "{case}: exit code; stderr:\n{}", run.stderr);
    assert!(run.stdout.is_empty(), "{case}: prints nothing on stdout:\n{}", run.stdout);
    for n in needles {
        assert!(run.stderr.contains(n), "{case}: stderr names {n:?}:\n{}", run.stderr);
    }
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

// ---------------------------------------------------------------------------------------------
// 1. Slicing a ramp
// ---------------------------------------------------------------------------------------------

#[test]
fn slicing_a_ramp_gives_its_profile_and_the_mars_cones() {
    let dir = Dir::new();
    let terrain = dir.write("ramp.obj", &ramp_obj(8, 2));
    let (s, g) = ([2.0, 3.3, 0.1], [38.0, 3.3, 1.9]);
    let out = terrain.with_file_name("chain.json");
    let run = dir.run(&[
        "slice",
        "--terrain",
        "ramp.obj",
        "--start",
        "2,3.3,0.1",
        "--goal",
        "38,3.3,1.9",
        "--out",
        "chain.json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stderr.contains("wrote chain.json"), "{}", run.stderr);
    let chain = read_json(&out);
    close(num(&chain["gravity"]), 3.711, 1e-12, "default gravity");
    close(num(&chain["clearance"]), 0.05, 1e-12, "default clearance");
    assert!(chain.get("points_per_segment").is_none(), "automatic resolution: {chain}");
    let vertices = chain["vertices"].as_array().unwrap();
    assert!(vertices.len() >= 2);
    let length = g[0] - s[0];
    close(num(&vertices[0][0]), 0.0, 0.0, "the chain starts at u = 0");
    close(num(&vertices[vertices.len() - 1][0]), length, 1e-9, "the chain ends at u = length");
    for w in vertices.windows(2) {
        assert!(num(&w[1][0]) > num(&w[0][0]), "u strictly increases: {w:?}");
    }
    for v in vertices {
        let (u, z) = (num(&v[0]), num(&v[1]));
        close(z, s[2] + RAMP_SLOPE * u, 1e-9, &format!("ramp height at u = {u}"));
    }
    close(num(&chain["start"][0]), 0.0, 1e-12, "start u");
    close(num(&chain["start"][1]), s[2], 1e-9, "start on the chain");
    close(num(&chain["goal"][0]), length, 1e-9, "goal u");
    close(num(&chain["goal"][1]), g[2], 1e-9, "goal on the chain");

    let alpha = RAMP_SLOPE.atan().to_degrees();
    let segments = chain["segments"].as_array().unwrap();
    assert_eq!(segments.len(), vertices.len() - 1);
    for (i, seg) in segments.iter().enumerate() {
        let f = &seg["forward"];
        let what = |k: &str| format!("segments[{i}].{k}");
        close(num(&f["takeoff_deg"][0]), alpha + 60.0, 1e-9, &what("forward.takeoff min"));
        close(num(&f["takeoff_deg"][1]), alpha + 90.0, 1e-9, &what("forward.takeoff max"));
        close(num(&f["landing_deg"][0]), alpha - 90.0, 1e-9, &what("forward.landing min"));
        close(num(&f["landing_deg"][1]), alpha - 60.0, 1e-9, &what("forward.landing max"));
        close(num(&f["max_takeoff_speed"]), 10.0, 0.0, &what("forward.max_takeoff_speed"));
        close(num(&f["max_landing_speed"]), 10.0, 0.0, &what("forward.max_landing_speed"));
        // Reverse: the mirror image about the normal, phi -> 180 + 2 alpha - phi.
        let r = &seg["reverse"];
        same_cone(&r["takeoff_deg"], [alpha + 90.0, alpha + 120.0], &what("reverse.takeoff"));
        same_cone(&r["landing_deg"], [alpha - 120.0, alpha - 90.0], &what("reverse.landing"));
    }

    // The written chain is a valid `saltus chta` input: 36 m is beyond one hop (at most
    // 23.3 m at 60 deg and 10 m/s) and two hops of 18 m fly.
    let table = dir.run(&["chta", "chain.json"]);
    assert_eq!(table.code, 0, "{}{}", table.stdout, table.stderr);
    let plan = dir.run(&["chta", "chain.json", "--json"]).json();
    assert_eq!(plan["hop_count"], 2, "{plan}");
    // Atomic write: no temporary file is left beside the chain.
    let names: Vec<String> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

// ---------------------------------------------------------------------------------------------
// 2. Planning across a ramp
// ---------------------------------------------------------------------------------------------

#[test]
fn planning_across_a_ramp_lifts_every_hop_onto_the_surface() {
    let dir = Dir::new();
    dir.write("ramp.obj", &ramp_obj(8, 2));
    // Across the ramp at atan2(8, 36) = 12.5 deg, s 0.2 m above the surface (snapped down).
    let (s, g) = ([2.0, 1.0, 0.3], [38.0, 9.0, 1.9]);
    dir.write("ramp.toml", &scenario("ramp.obj", s, g, ""));
    let run = dir.run(&["plan", "ramp.toml", "--json", "--svg", "plan.svg"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    let ramp = |x: f64, _y: f64| RAMP_SLOPE * x;
    check_lifted_plan(&plan, s, g, &ramp);
    close(num(&plan["slice"]["start_offset_m"]), 0.2, 1e-9, "s is 0.2 m above the ramp");
    assert_eq!(plan["slice"]["terrain"], "ramp.obj");
    let hop_count = plan["hop_count"].as_u64().unwrap();
    // 36.9 m: beyond one hop (23.3 m at most at 60 deg and 10 m/s); two of 18.4 m fly.
    assert_eq!(hop_count, 2, "{plan}");

    let svg = std::fs::read_to_string(dir.write("probe", "").with_file_name("plan.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(200)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<polyline").count() as u64, hop_count, "one arc per hop");

    // The plan's chain is a `saltus chta` input giving the same plan.
    let chain = serde_json::to_string_pretty(&plan["chain"]).unwrap();
    dir.write("plan-chain.json", &chain);
    let again = dir.run(&["chta", "plan-chain.json", "--json"]);
    assert_eq!(again.code, 0, "{}", again.stderr);
    let again = again.json();
    assert_eq!(again["hop_count"].as_u64().unwrap(), hop_count);
    for (a, b) in plan["hops"].as_array().unwrap().iter().zip(again["hops"].as_array().unwrap()) {
        for k in 0..2 {
            close(num(&a["takeoff"][k]), num(&b["takeoff"][k]), 1e-9, "same take-off");
            close(num(&a["landing"][k]), num(&b["landing"][k]), 1e-9, "same landing");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 3. An ESRI ASCII grid
// ---------------------------------------------------------------------------------------------

/// A 60 x 10 grid of 1 m cells with gentle bumps, lower-left corner at (`x0`, `y0`); the
/// file text and its heights (row 0 the northern row), as the file rounds them.
fn bumps_asc(x0: f64, y0: f64) -> (String, Vec<Vec<f64>>) {
    let mut text = format!("ncols 60\nnrows 10\nxllcorner {x0}\nyllcorner {y0}\ncellsize 1\n");
    let mut heights = Vec::new();
    for r in 0..10 {
        let y = 9.5 - f64::from(r);
        let row: Vec<String> = (0..60)
            .map(|c| {
                let x = f64::from(c) + 0.5;
                format!("{:.4}", 0.3 * (x / 4.0).sin() + 0.1 * (y / 3.0).cos())
            })
            .collect();
        writeln!(text, "{}", row.join(" ")).unwrap();
        heights.push(row.iter().map(|v| v.parse::<f64>().unwrap()).collect());
    }
    (text, heights)
}

/// The height of the grid surface at (x, y) for the grid of `bumps_asc(0, 0)`: samples at
/// cell centres, each cell split along its north-west to south-east diagonal.
fn bumps_height(h: &[Vec<f64>], x: f64, y: f64) -> f64 {
    let (i, j) = (x - 0.5, 9.5 - y);
    let c = (i.floor().max(0.0) as usize).min(58);
    let r = (j.floor().max(0.0) as usize).min(8);
    let (fi, fj) = (i - c as f64, j - r as f64);
    let (nw, ne, sw, se) = (h[r][c], h[r][c + 1], h[r + 1][c], h[r + 1][c + 1]);
    if fi >= fj {
        nw + fi * (ne - nw) + fj * (se - ne)
    } else {
        nw + fj * (sw - nw) + fi * (se - sw)
    }
}

#[test]
fn an_esri_grid_plans_and_a_goal_off_the_grid_is_refused() {
    let dir = Dir::new();
    let (text, heights) = bumps_asc(0.0, 0.0);
    dir.write("bumps.asc", &text);
    let (s, g) = ([2.0, 3.0, 0.3], [57.0, 7.0, 0.0]);
    dir.write("bumps.toml", &scenario("bumps.asc", s, g, ""));
    let run = dir.run(&["plan", "bumps.toml", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    check_lifted_plan(&plan, s, g, &|x, y| bumps_height(&heights, x, y));
    // 55 m: at least three hops of at most 23.3 m.
    assert!(plan["hop_count"].as_u64().unwrap() >= 3, "{plan}");
    let vertices = plan["chain"]["vertices"].as_array().unwrap();
    assert!(vertices.len() > 10, "the bumps are in the chain: {} vertices", vertices.len());
    let (psi_s, psi_c) = (g[1] - s[1]).atan2(g[0] - s[0]).sin_cos();
    for v in vertices {
        let (u, z) = (num(&v[0]), num(&v[1]));
        let (x, y) = (s[0] + u * psi_c, s[1] + u * psi_s);
        close(z, bumps_height(&heights, x, y), 1e-9, &format!("chain vertex at u = {u}"));
    }

    // The grid's samples end at x = 59.5: a goal at x = 70 leaves it there.
    let off = dir.run(&["plan", "bumps.toml", "--goal", "70,5,0"]);
    refused(&off, "goal off the grid", &["bumps.asc", "leaves the terrain", "u = "]);
    let after = &off.stderr[off.stderr.find("u = ").unwrap() + 4..];
    let u: f64 = after.split_whitespace().next().unwrap().parse().unwrap();
    let expected = (59.5 - s[0]) * 68.0_f64.hypot(2.0) / 68.0;
    close(u, expected, 1e-3, "where the line leaves the grid");
}

#[test]
fn a_goal_a_million_kilometres_off_the_grid_is_refused_with_the_extent() {
    // Once, the slice listed every grid crossing of the whole line first: 936 MB, SIGABRT.
    let dir = Dir::new();
    let (text, _) = bumps_asc(0.0, 0.0);
    dir.write("bumps.asc", &text);
    dir.write("bumps.toml", &scenario("bumps.asc", [2.0, 3.0, 0.3], [57.0, 7.0, 0.0], ""));
    let run = dir.run(&["plan", "bumps.toml", "--goal", "1000000000,5,0"]);
    refused(
        &run,
        "goal 1e9 m away",
        &[
            "bumps.asc",
            "the goal (1000000000, 5) is outside",
            "x from 0.5 to 59.5 m, y from 0.5 to 9.5 m",
        ],
    );
    let run = dir.run(&["plan", "bumps.toml", "--start=-1e9,5,0"]);
    refused(&run, "start 1e9 m away", &["the start (-1000000000, 5) is outside", "x from 0.5"]);
}

// ---------------------------------------------------------------------------------------------
// 4. Materials
// ---------------------------------------------------------------------------------------------

const MATERIALS_MTL: &str = "newmtl rock\nKd 0.5 0.5 0.5\nnewmtl sand\nKd 0.9 0.8 0.5\n";

/// 40 m x 10 m of flat ground: rock, a strip of sand for 12 <= x <= 28, rock.
const MATERIALS_OBJ: &str = "mtllib ground.mtl
v 0 0 0
v 12 0 0
v 28 0 0
v 40 0 0
v 0 10 0
v 12 10 0
v 28 10 0
v 40 10 0
usemtl rock
f 1 2 6
f 1 6 5
usemtl sand
f 2 3 7
f 2 7 6
usemtl rock
f 3 4 8
f 3 8 7
";

const SAND_IS_SOFT: &str = "\n[materials.sand]\nmax_landing_speed = 1.0\n";

/// Landing x of every hop of a plan.
fn landings_x(plan: &Value) -> Vec<f64> {
    plan["hops"].as_array().unwrap().iter().map(|h| num(&h["landing_3d"][0])).collect()
}

/// On sand, or on its far edge, where a hop from the left lands with the sand's limits.
fn in_sand(x: f64) -> bool {
    x > 12.0 + 1e-6 && x < 28.0 + 1e-6
}

#[test]
fn sand_that_no_hop_may_land_on_is_jumped_over() {
    let dir = Dir::new();
    dir.write("ground.mtl", MATERIALS_MTL);
    dir.write("ground.obj", MATERIALS_OBJ);
    let (s, g) = ([2.0, 5.0, 0.0], [38.0, 5.0, 0.0]);
    dir.write("plain.toml", &scenario("ground.obj", s, g, ""));
    dir.write("soft.toml", &scenario("ground.obj", s, g, SAND_IS_SOFT));
    let flat = |_x: f64, _y: f64| 0.0;

    // Without the override: two hops of 18 m, the middle landing on the sand.
    let run = dir.run(&["plan", "plain.toml", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plain = run.json();
    check_lifted_plan(&plain, s, g, &flat);
    assert_eq!(plain["hop_count"], 2, "{plain}");
    assert!(landings_x(&plain).into_iter().any(in_sand), "{:?}", landings_x(&plain));

    // With it: the 16 m of sand are jumped over, which takes a third hop.
    let run = dir.run(&["plan", "soft.toml", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let soft = run.json();
    check_lifted_plan(&soft, s, g, &flat);
    assert_eq!(soft["hop_count"], 3, "{soft}");
    let xs = landings_x(&soft);
    assert!(!xs.iter().any(|&x| in_sand(x)), "a hop lands on the sand: {xs:?}");

    // The chain carries the sand's limit on its segment only, both ways.
    let run = slice_flat(&dir, "ground.obj", &["--config", "soft.toml"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let chain = read_json(&dir.write("probe", "").with_file_name("chain.json"));
    let us: Vec<f64> = chain["vertices"].as_array().unwrap().iter().map(|v| num(&v[0])).collect();
    assert_eq!(us.len(), 4, "vertices at the material edges: {us:?}");
    for (u, want) in us.iter().zip([0.0, 10.0, 26.0, 36.0]) {
        close(*u, want, 1e-9, "vertex u");
    }
    for (i, seg) in chain["segments"].as_array().unwrap().iter().enumerate() {
        let want = if i == 1 { 1.0 } else { 10.0 };
        for dir in ["forward", "reverse"] {
            let what = format!("segments[{i}].{dir}");
            close(num(&seg[dir]["max_landing_speed"]), want, 0.0, &what);
            close(num(&seg[dir]["max_takeoff_speed"]), 10.0, 0.0, &what);
        }
    }
}

#[test]
fn a_rule_for_a_material_the_terrain_lacks_is_refused() {
    let dir = Dir::new();
    dir.write("ground.mtl", MATERIALS_MTL);
    dir.write("ground.obj", MATERIALS_OBJ);
    let ice = "\n[materials.ice]\nmax_landing_speed = 1.0\n";
    dir.write("ice.toml", &scenario("ground.obj", [2.0, 5.0, 0.0], [38.0, 5.0, 0.0], ice));
    let run = dir.run(&["plan", "ice.toml"]);
    refused(&run, "unknown material", &["materials.ice", "rock", "sand"]);
}

#[test]

fn an_obj_whose_material_library_is_missing_is_refused() {
    let dir = Dir::new();
    dir.write("ground.obj", &MATERIALS_OBJ.replace("ground.mtl", "absent.mtl"));
    let run = slice_flat(&dir, "ground.obj", &[]);
    refused(&run, "missing mtllib", &["ground.obj", "mtllib"]);
}

// ---------------------------------------------------------------------------------------------
// 5. Bad terrain
// ---------------------------------------------------------------------------------------------

/// A little-endian TIFF of `w` x `h` pixels, `spp` 32-bit float samples per pixel, one strip,
/// georeferenced by a 1 m pixel scale and a tie point at (0, `h`).
pub(crate) fn tiff(w: u32, h: u32, spp: u16, value: impl Fn(u32, u32) -> f32) -> Vec<u8> {
    let tie = [0.0, 0.0, 0.0, 0.0, f64::from(h), 0.0];
    tiff_tagged(w, h, spp, value, (&[1.0, 1.0, 0.0], &tie), &[])
}

/// [`tiff`] with the pixel scale and tie point `georef` and the `extra` tags.
pub fn tiff_tagged(
    w: u32,
    h: u32,
    spp: u16,
    value: impl Fn(u32, u32) -> f32,
    georef: (&[f64], &[f64]),
    extra: &[(u16, TiffField)],
) -> Vec<u8> {
    let mut image = Vec::new();
    for r in 0..h {
        for c in 0..w {
            for _ in 0..spp {
                image.extend_from_slice(&value(c, r).to_le_bytes());
            }
        }
    }
    let shorts = |v: &[u16]| -> (u16, u32, Vec<u8>) {
        (3, v.len() as u32, v.iter().flat_map(|x| x.to_le_bytes()).collect())
    };
    let long = |v: u32| -> (u16, u32, Vec<u8>) { (4, 1, v.to_le_bytes().to_vec()) };
    let doubles = |v: &[f64]| -> (u16, u32, Vec<u8>) {
        (12, v.len() as u32, v.iter().flat_map(|x| x.to_le_bytes()).collect())
    };
    let n = usize::from(spp);
    let photometric = if spp == 1 { 1 } else { 2 };
    let mut entries = vec![
        (256, long(w)),
        (257, long(h)),
        (258, shorts(&vec![32; n])),
        (259, shorts(&[1])),
        (262, shorts(&[photometric])),
        (273, long(0)), // patched below
        (277, shorts(&[spp])),
        (278, long(h)),
        (279, long(image.len() as u32)),
        (339, shorts(&vec![3; n])),
        (33550, doubles(georef.0)),
        (33922, doubles(georef.1)),
    ];
    entries.extend(extra.iter().cloned());
    entries.sort_by_key(|e| e.0);
    let image_at = saltus_testkit::tiff_data_offset(&entries);
    for e in &mut entries {
        if e.0 == 273 {
            e.1 = long(image_at);
        }
    }
    saltus_testkit::tiff_file(&entries, &image)
}

/// `saltus slice` on `terrain` from (2, 5) to (38, 5) at z = 0, with `options` after the
/// terrain.
fn slice_flat(dir: &Dir, terrain: &str, options: &[&str]) -> Run {
    let ends = ["--start", "2,5,0", "--goal", "38,5,0", "--out", "chain.json"];
    dir.run(&[&["slice", "--terrain", terrain][..], options, &ends[..]].concat())
}

#[test]
fn the_tiff_builder_makes_a_terrain_saltus_reads() {
    // So that the refusals below are about what they change, not a broken file.
    let dir = Dir::new();
    let p = dir.write("flat.tif", "");
    std::fs::write(&p, tiff(40, 10, 1, |_, _| 0.0)).unwrap();
    let run = slice_flat(&dir, "flat.tif", &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let chain = read_json(&p.with_file_name("chain.json"));
    let vertices = chain["vertices"].as_array().unwrap();
    close(num(&vertices[vertices.len() - 1][0]), 36.0, 1e-9, "length");
    assert!(vertices.iter().all(|v| num(&v[1]).abs() < 1e-12), "{chain}");
}

#[test]
fn a_geotiff_read_by_its_corridor_slices_as_the_same_dem_read_whole() {
    // `saltus slice` reads of a GeoTIFF only the mission's corridor (here about 175 of its 400
    // columns and 125 of its 300 rows); the same heights as an ESRI grid are read whole.
    let dir = Dir::new();
    let (w, h) = (400u32, 300u32);
    let z = |c: u32, r: u32| {
        (0.7 * (f64::from(c) / 9.0).sin() + 0.4 * (f64::from(r) / 7.0).cos()) as f32
    };
    let tif = dir.write("wide.tif", "");
    std::fs::write(&tif, tiff(w, h, 1, z)).unwrap();
    let mut asc = format!("ncols {w}\nnrows {h}\nxllcorner 0\nyllcorner 0\ncellsize 1\n");
    for r in 0..h {
        let row: Vec<String> = (0..w).map(|c| format!("{}", f64::from(z(c, r)))).collect();
        writeln!(asc, "{}", row.join(" ")).unwrap();
    }
    dir.write("wide.asc", &asc);
    let mut chains = Vec::new();
    for terrain in ["wide.tif", "wide.asc"] {
        let out = format!("{terrain}.json");
        let run = dir.run(&[
            "slice",
            "--terrain",
            terrain,
            "--start",
            "10.2,150.5,0",
            "--goal",
            "60.9,139.7,0",
            "--out",
            &out,
        ]);
        assert_eq!(run.code, 0, "{terrain}: {}", run.stderr);
        chains.push(read_json(&tif.with_file_name(&out)));
    }
    let (a, b) =
        (chains[0]["vertices"].as_array().unwrap(), chains[1]["vertices"].as_array().unwrap());
    assert_eq!(a.len(), b.len(), "the same vertices");
    assert!(a.len() > 50, "the line crosses many cells: {}", a.len());
    for (p, q) in a.iter().zip(b) {
        close(num(&p[0]), num(&q[0]), 1e-9, "u");
        close(num(&p[1]), num(&q[1]), 1e-9, "z");
    }
}

#[test]
fn bad_terrain_files_exit_2_naming_the_file() {
    let ramp = ramp_obj(1, 1);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "empty.obj",
            b"# vertices but no faces\nv 0 0 0\nv 1 0 0\nv 0 1 0\n".to_vec(),
            "no triangles",
        ),
        ("nan.obj", ramp.replacen("v 40 0 2", "v 40 0 nan", 1).into_bytes(), "not finite"),
        (
            "collinear.obj",
            b"v 0 0 0\nv 20 5 1\nv 40 10 2\nv 10 2.5 0.5\nf 1 2 3\nf 1 4 2\nf 3 2 4\n".to_vec(),
            "degenerate",
        ),
        ("garbage.tif", b"this is not a TIFF at all\n".to_vec(), "TIFF"),
        ("cut.tif", tiff(40, 10, 1, |_, _| 0.0)[..40].to_vec(), "truncated"),
        (
            "cut-data.tif",
            {
                let t = tiff(40, 10, 1, |_, _| 0.0);
                t[..t.len() - 100].to_vec()
            },
            "truncated",
        ),
        ("rgb.tif", tiff(40, 10, 3, |_, _| 0.0), "3 samples per pixel"),
        ("terrain.xyz", b"0 0 0\n1 0 0\n0 1 0\n".to_vec(), "unknown terrain format"),
        ("heights.png", b"\x89PNG\r\n\x1a\n".to_vec(), "[raster]"),
    ];
    for (name, bytes, why) in &cases {
        let dir = Dir::new();
        let p = dir.write(name, "");
        std::fs::write(&p, bytes).unwrap();
        let run = slice_flat(&dir, name, &[]);
        refused(&run, name, &[name, why]);
        assert!(!p.with_file_name("chain.json").exists(), "{name}: no chain is written");
    }
    for name in ["absent.obj", "absent.asc", "absent.tif"] {
        let dir = Dir::new();
        refused(&slice_flat(&dir, name, &[]), name, &[name]);
    }
}

#[test]
fn a_png_terrain_needs_the_raster_table_in_plan_too() {
    let dir = Dir::new();
    let p = dir.write("heights.png", "");
    std::fs::write(&p, b"\x89PNG\r\n\x1a\n").unwrap();
    dir.write("png.toml", &scenario("heights.png", [2.0, 5.0, 0.0], [38.0, 5.0, 0.0], ""));
    refused(&dir.run(&["plan", "png.toml"]), "png", &["heights.png", "[raster]"]);
}

#[test]

fn a_missing_terrain_file_is_explained_once() {
    let dir = Dir::new();
    let run = slice_flat(&dir, "absent.asc", &[]);
    refused(&run, "absent.asc", &["absent.asc"]);
    assert_eq!(run.stderr.matches("(os error").count(), 1, "{}", run.stderr);
    let run = slice_flat(&dir, "absent.obj", &[]);
    refused(&run, "absent.obj", &["absent.obj"]);
    assert_eq!(run.stderr.matches("(os error").count(), 1, "{}", run.stderr);
}

// ---------------------------------------------------------------------------------------------
// 6. Bad scenarios
// ---------------------------------------------------------------------------------------------

#[test]
fn bad_scenarios_exit_2_naming_the_key() {
    let (s, g) = ([2.0, 1.0, 0.1], [38.0, 9.0, 1.9]);
    let base = scenario("ramp.obj", s, g, "");
    let edit = |from: &str, to: &str| {
        assert!(base.contains(from), "the base scenario holds {from:?}");
        base.replacen(from, to, 1)
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("unknown", edit("gravity = 3.711", "colour = \"red\"\ngravity = 3.711"), vec!["colour"]),
        (
            "order",
            edit("takeoff_deg = [60.0, 90.0]", "takeoff_deg = [90, 60]"),
            vec!["rules.forward.takeoff_deg", "above"],
        ),
        (
            "wide",
            edit("landing_deg = [-90.0, -60.0]", "landing_deg = [-170.0, 20.0]"),
            vec!["rules.forward.landing_deg", "180"],
        ),
        (
            "still",
            edit("max_takeoff_speed = 10.0", "max_takeoff_speed = 0"),
            vec!["rules.forward.max_takeoff_speed"],
        ),
        ("antigravity", edit("gravity = 3.711", "gravity = -1"), vec!["gravity", "-1"]),
        (
            "many",
            edit("points_per_segment = \"auto\"", "points_per_segment = \"many\""),
            vec!["points_per_segment", "many"],
        ),
        (
            "soft-sand",
            format!("{base}\n[materials.sand]\nmax_landing_speed = -3\n"),
            vec!["materials.sand", "max_landing_speed"],
        ),
    ];
    for (name, text, keys) in &cases {
        let dir = Dir::new();
        dir.write("ramp.obj", &ramp_obj(1, 1));
        let file = format!("{name}.toml");
        dir.write(&file, text);
        let mut needles = vec![file.as_str()];
        needles.extend(keys);
        refused(&dir.run(&["plan", &file]), name, &needles);
    }

    // s or g farther off the surface than snap_tolerance (0.5 m).
    let dir = Dir::new();
    dir.write("ramp.obj", &ramp_obj(1, 1));
    dir.write("ramp.toml", &base);
    for (flag, point) in [("--start", "2,1,0.7"), ("--goal", "38,9,1.3")] {
        let run = dir.run(&["plan", "ramp.toml", flag, point]);
        refused(&run, flag, &["ramp.obj", "off the surface", "snap"]);
        assert!(run.stderr.contains("0.6"), "{flag}: gives the offset: {}", run.stderr);
    }
    // Within the tolerance it plans.
    let run = dir.run(&["plan", "ramp.toml", "--start", "2,1,0.5"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]

fn the_snap_message_names_start_and_goal_as_the_scenario_does() {
    let dir = Dir::new();
    dir.write("ramp.obj", &ramp_obj(1, 1));
    dir.write("ramp.toml", &scenario("ramp.obj", [2.0, 1.0, 0.1], [38.0, 9.0, 1.9], ""));
    let run = dir.run(&["plan", "ramp.toml", "--start", "2,1,0.7"]);
    refused(&run, "start", &["the start is 0.600 m off the surface"]);
    let run = dir.run(&["plan", "ramp.toml", "--goal", "38,9,1.3"]);
    refused(&run, "goal", &["the goal is -0.600 m off the surface"]);
}

// ---------------------------------------------------------------------------------------------
// 7. UTM-sized coordinates
// ---------------------------------------------------------------------------------------------

#[test]
fn utm_sized_coordinates_keep_their_millimetres() {
    let (e, n) = (500_000.0, 4_000_000.0);
    let dir = Dir::new();
    dir.write("local.asc", &bumps_asc(0.0, 0.0).0);
    dir.write("utm.asc", &bumps_asc(e, n).0);
    let slice = |terrain: &str, out: &str, x0: f64, y0: f64| {
        let start = format!("{},{},0.3", x0 + 2.0, y0 + 3.0);
        let goal = format!("{},{},0.0", x0 + 57.0, y0 + 7.0);
        let run = dir.run(&[
            "slice",
            "--terrain",
            terrain,
            "--start",
            &start,
            "--goal",
            &goal,
            "--out",
            out,
        ]);
        assert_eq!(run.code, 0, "{terrain}: {}", run.stderr);
        read_json(&dir.write("probe", "").with_file_name(out))
    };
    let local = slice("local.asc", "local.json", 0.0, 0.0);
    let utm = slice("utm.asc", "utm.json", e, n);
    let (a, b) = (local["vertices"].as_array().unwrap(), utm["vertices"].as_array().unwrap());
    assert!(a.len() > 10, "{} vertices", a.len());
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(b) {
        for k in 0..2 {
            close(num(&p[k]), num(&q[k]), 1e-3, &format!("vertex {p} vs {q}"));
        }
    }
    for key in ["start", "goal"] {
        for k in 0..2 {
            close(num(&local[key][k]), num(&utm[key][k]), 1e-3, key);
        }
    }

    // And the plan: the same hops, shifted by the origin.
    let sc = |terrain: &str, x0: f64, y0: f64| {
        scenario(terrain, [x0 + 2.0, y0 + 3.0, 0.3], [x0 + 57.0, y0 + 7.0, 0.0], "")
    };
    dir.write("local.toml", &sc("local.asc", 0.0, 0.0));
    dir.write("utm.toml", &sc("utm.asc", e, n));
    let local = dir.run(&["plan", "local.toml", "--json"]);
    let utm = dir.run(&["plan", "utm.toml", "--json"]);
    assert_eq!((local.code, utm.code), (0, 0), "{}{}", local.stderr, utm.stderr);
    let (local, utm) = (local.json(), utm.json());
    assert_eq!(local["hop_count"], utm["hop_count"]);
    let (a, b) = (local["hops"].as_array().unwrap(), utm["hops"].as_array().unwrap());
    for (p, q) in a.iter().zip(b) {
        for key in ["takeoff_3d", "landing_3d"] {
            let (p, q) = (xyz(&p[key]), xyz(&q[key]));
            close3([p[0] + e, p[1] + n, p[2]], q, 1e-3, key);
        }
    }
}
