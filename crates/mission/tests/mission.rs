//! The mission library: the Mars mission in one call, its errors by variant, the replanner.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use std::path::Path;

use nalgebra::Point3;
use saltus_format::scenario::{Scenario, parse};
use saltus_mission::{Course, Mission, MissionError, Planner, Repair, Replanner};
use saltus_terrain::Terrain;

fn mars(edit: impl Fn(&str) -> String) -> Scenario {
    let root = saltus_testkit::repo_root();
    let text = std::fs::read_to_string(root.join("configs/mars.toml")).unwrap();
    parse(&edit(&text), &root.join("configs")).unwrap()
}

#[test]
fn the_mars_mission_plans_checks_and_lifts_in_one_call() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let plan = mission.plan(true).unwrap();
    assert_eq!(plan.hops().len(), 4, "the paper's plan");
    let hops = mission.lift(&plan);
    assert_eq!(hops.len(), 4);
    assert!((hops[0].takeoff[1] - 369.0).abs() < 0.01 && (hops[3].landing[1] - 445.0).abs() < 0.01);
    let risk = plan.risk.clone().unwrap();
    assert!(risk.frontier.len() == 7 && risk.frontier[6].predicted_success > 0.9);
    assert!(
        plan.hops().iter().all(|h| h.success_probability.is_some_and(|p| (0.0..=1.0).contains(&p)))
    );
}

#[test]
fn errors_come_as_variants() {
    let missing = mars(|t| t.replace("../assets/mars/tile.png", "../assets/mars/nothing.png"));
    assert!(matches!(Mission::prepare(missing), Err(MissionError::Terrain(_))));
    let outside =
        mars(|t| t.replace("goal = [923.0, 445.0, 59.24]", "goal = [923.0, 5445.0, 59.24]"));
    let e = Mission::prepare(outside).err().unwrap();
    assert!(matches!(e, MissionError::Slice { .. }) && !e.is_internal(), "{e}");
}

#[test]
fn the_replanner_gives_a_checked_first_hop_from_anywhere_on_the_way() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let rules = mission.scenario.rules.clone();
    let safest = Replanner::new(&mission.scenario, &mission.terrain, rules, &[Planner::Safest]);
    let at = Point3::new(923.0, 400.0, mission.terrain.height_at(923.0, 400.0).unwrap());
    let hop = safest.replan(Planner::Safest, at, 6).unwrap().unwrap();
    assert!((hop.takeoff[1] - 400.0).abs() < 0.01 && hop.landing[1] > 400.0, "{hop:?}");
    assert_eq!(safest.below_min_success(Planner::Safest), 0);
    // One hop left and 45 m to go: the budget becomes the fewest hops any plan needs (the
    // closed loop itself then stops at its limit), and the hop still heads for the goal.
    let bounded = safest.replan(Planner::Safest, at, 1).unwrap().unwrap();
    assert!(bounded.landing[1] > 400.0, "{bounded:?}");
}

#[test]
fn risk_aware_planners_planned_together_fly_what_each_flies_alone() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let (scenario, terrain) = (&mission.scenario, &mission.terrain);
    let rules = &scenario.rules;
    // 0.999 is out of reach from s: the MinSuccess planner falls back on the safest plan.
    let planners = [Planner::Safest, Planner::MinSuccess(0.95), Planner::MinSuccess(0.999)];
    let together = Replanner::new(scenario, terrain, rules.clone(), &planners);
    for y in [369.0, 390.0, 421.5] {
        let at = Point3::new(923.0, y, terrain.height_at(923.0, y).unwrap());
        for planner in planners {
            let alone = Replanner::new(scenario, terrain, rules.clone(), &[planner]);
            let before = together.below_min_success(planner);
            assert_eq!(
                together.replan(planner, at, 8),
                alone.replan(planner, at, 8),
                "{planner:?}"
            );
            assert_eq!(together.scores(planner, at, 8), alone.scores(planner, at, 8));
            let below = together.below_min_success(planner) - before;
            assert_eq!(below, alone.below_min_success(planner));
        }
    }
    assert!(together.below_min_success(Planner::MinSuccess(0.999)) > 0);
    assert_eq!(together.below_min_success(Planner::Safest), 0);
    let other = together.replan(Planner::FewestHops, Point3::new(923.0, 369.0, 54.61), 8);
    assert!(matches!(other, Err(saltus_montecarlo::ReplanError::Internal(_))), "{other:?}");
}

/// A point on the terrain `dx` m east of `p`.
fn east_of(terrain: &Terrain, p: Point3<f64>, dx: f64) -> Point3<f64> {
    Point3::new(p.x + dx, p.y, terrain.height_at(p.x + dx, p.y).unwrap())
}

/// Plan repair: from a replan's course, a take-off on the next planned take-off flies the
/// next planned hop again; within `within_m` the hop is aimed at the same landing; within twice
/// that a leg of at most two hops rejoins the course at the landing after; farther off, or with
/// fewer hops left than the course needs, the loop replans; the paper's planner never repairs.
#[test]
fn a_course_is_kept_near_its_planned_take_offs_and_replanned_away_from_them() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let (scenario, terrain) = (&mission.scenario, &mission.terrain);
    let planners = [Planner::FewestHops, Planner::Safest];
    let repair = Repair { within_m: 3.0, slack: 0.01 };
    let replanner =
        Replanner::new(scenario, terrain, scenario.rules.clone(), &planners).with_repair(repair);
    let s = Point3::from(scenario.start);
    let mut course = Course::default();
    let first = replanner.next(Planner::Safest, s, 12, &mut course);
    assert!(!first.repaired && first.success_probability.is_some());
    let hop = first.hop.unwrap().unwrap();
    // Landing where the plan lands, twice: its second and third hops, aimed again.
    let mut kept = course.clone();
    let again = replanner.next(Planner::Safest, hop.landing, 11, &mut kept);
    assert!(again.repaired && again.success_probability.unwrap() > 0.9, "{again:?}");
    let second = again.hop.unwrap().unwrap();
    assert!((second.takeoff - hop.landing).norm() < 1e-6, "{second:?}");
    assert!(second.landing.y > hop.landing.y + 1.0, "{second:?}");
    let third = replanner.next(Planner::Safest, second.landing, 10, &mut kept);
    assert!(third.repaired, "{third:?}");
    let third = third.hop.unwrap().unwrap();
    // 2 m off the planned take-off: aimed at the same landing.
    let near = east_of(terrain, hop.landing, 2.0);
    let moved = replanner.next(Planner::Safest, near, 11, &mut course.clone());
    assert!(moved.repaired, "{moved:?}");
    let h = moved.hop.unwrap().unwrap();
    assert!((h.landing - second.landing).norm() < 0.05 && (h.takeoff - near).norm() < 0.05);
    // 4.5 m off: a leg of one or two hops to the third landing, then the course again.
    let off = east_of(terrain, hop.landing, 4.5);
    let mut rejoined = course.clone();
    let leg = replanner.next(Planner::Safest, off, 11, &mut rejoined);
    assert!(leg.repaired, "{leg:?}");
    let h = leg.hop.unwrap().unwrap();
    assert!((h.takeoff - off).norm() < 0.05, "{h:?}");
    if (h.landing - third.landing).norm() > 0.05 {
        let on = replanner.next(Planner::Safest, h.landing, 10, &mut rejoined);
        assert!(on.repaired, "{on:?}");
        let on = on.hop.unwrap().unwrap();
        assert!((on.landing - third.landing).norm() < 0.05, "{on:?} against {third:?}");
    }
    // 7 m off: replanned from there.
    let far = east_of(terrain, hop.landing, 7.0);
    let replanned = replanner.next(Planner::Safest, far, 11, &mut course.clone());
    assert!(!replanned.repaired);
    assert_eq!(replanned.hop, replanner.replan(Planner::Safest, far, 11));
    // Fewer hops left than the course needs: replanned.
    let short = replanner.next(Planner::Safest, hop.landing, 1, &mut course.clone());
    assert!(!short.repaired);
    // The paper's planner replans every hop.
    let mut paper = Course::default();
    let p1 = replanner.next(Planner::FewestHops, s, 12, &mut paper).hop.unwrap().unwrap();
    assert!(!replanner.next(Planner::FewestHops, p1.landing, 11, &mut paper).repaired);
}

/// The guard on plan repair: on a fixed seed, each risk-aware loop that repairs reaches
/// the goal within the 95 % Wilson interval of the same loop replanning after every hop, and
/// flies as many hops as it is given (replans and repairs).
#[test]
fn repairing_plans_keeps_the_closed_loops_success_of_replanning_every_hop() {
    use saltus_mission::replay::{Request, replay};
    let request = Request { seed: Some(5), runs: Some(200) };
    let run = |within_m: f64| {
        let m = Mission::prepare(mars(|t| {
            format!("{t}\n[montecarlo]\nrepair_within_m = {within_m}\nprediction_runs = 2\n")
        }))
        .unwrap();
        let plan = m.plan(false).unwrap();
        replay(&m, &plan, &request, &()).unwrap()
    };
    let (repaired, replanned) = (run(3.0), run(0.0));
    for (r, a) in repaired.closed_loops.iter().zip(&replanned.closed_loops).skip(1) {
        let name = r.planner.name();
        let repairs = r.repairs.unwrap_or_else(|| panic!("{name}: a repairing loop"));
        assert!(repairs > 100 && a.repairs.is_none(), "{name}: {repairs} repairs");
        let [lo, hi] =
            saltus_montecarlo::wilson95((a.closed.success_rate * 200.0).round() as u64, 200);
        let rate = r.closed.success_rate;
        assert!(lo <= rate && rate <= hi, "{name}: {rate} outside [{lo}, {hi}]");
        // A lost flight leaves no landing on the run's path.
        let landed: usize = r.closed.runs.iter().map(saltus_montecarlo::ClosedRun::hops).sum();
        let lost = r.closed.failures.get(&saltus_montecarlo::Failure::Lost).copied().unwrap_or(0);
        assert_eq!(r.per_hop.unwrap().flown, landed as u64 + lost, "{name}");
    }
    assert!(repaired.closed_loops[0].repairs.is_none(), "the paper's loop replans");
}

#[test]
#[expect(clippy::float_cmp, reason = "longitudes shifted by whole turns are exact")]
fn longitudes_are_taken_into_the_dems_own_and_the_long_way_round_is_refused() {
    use saltus_mission::on_dem_longitudes;
    use saltus_slice::{MissionEnd, SliceError};
    use saltus_terrain::GeoExtent;
    let r = 3_396_190.0;
    let across =
        GeoExtent { lon_min_deg: 179.5, lon_max_deg: 180.5, lat_min_deg: 0.0, lat_max_deg: 1.0 };
    // -179.8 deg is 180.2 on a DEM written from 179.5 to 180.5; ends already on it stay as given.
    let (s, g) = on_dem_longitudes([179.9, 0.5, 0.0], [-179.8, 0.5, 0.0], &across, r).unwrap();
    assert_eq!((s[0], g[0]), (179.9, -179.8 + 360.0));
    let west = GeoExtent { lon_min_deg: -180.5, lon_max_deg: -179.5, ..across };
    let (s, _) = on_dem_longitudes([179.9, 0.5, 0.0], [-179.8, 0.5, 0.0], &west, r).unwrap();
    assert_eq!(s[0], 179.9 - 360.0);
    assert!(matches!(
        on_dem_longitudes([179.9, 0.5, 0.0], [178.0, 0.5, 0.0], &across, r),
        Err(SliceError::OutsideGeographicExtent { which: MissionEnd::Goal, lon_deg, .. }) if lon_deg == 178.0
    ));
    // Both ends on a DEM all round the body, but only the long way round.
    let ring =
        GeoExtent { lon_min_deg: 0.0, lon_max_deg: 359.0, lat_min_deg: -2.0, lat_max_deg: 0.0 };
    assert!(matches!(
        on_dem_longitudes([358.5, -1.0, 0.0], [0.5, -1.0, 0.0], &ring, r),
        Err(SliceError::AcrossLongitudeEdge { edge_lon_deg, .. }) if edge_lon_deg == 359.0
    ));
    // Within the mission's length of a pole the corridor takes every longitude: no edge.
    let cap =
        GeoExtent { lon_min_deg: 0.0, lon_max_deg: 359.5, lat_min_deg: 89.99, lat_max_deg: 90.0 };
    assert!(on_dem_longitudes([10.0, 89.9992, 0.0], [200.0, 89.9996, 0.0], &cap, r).is_ok());
}

/// A small body's radius, m: a turn of longitude is 12.6 km, so a DEM all round it is small.
const BODY_M: f64 = 2000.0;
/// Columns per degree of the ring DEMs (a binary fraction of a degree apart, so that their
/// longitudes are exact however they are written).
const PER_DEG: f64 = 8.0;
/// Columns in one turn, and lines (latitude 3.9375 to -3.9375 deg) of the ring DEMs.
const TURN: usize = 2880;
const LINES: usize = 64;

/// The height of the ground at column `j` (from 0 deg east) and line `l` of the ring, m.
fn ring_height(j: usize, l: usize) -> f64 {
    let (a, b) = (std::f64::consts::TAU * j as f64 / 24.0, std::f64::consts::TAU * l as f64 / 40.0);
    f64::from((1.5 * a.sin() * b.cos() + 0.3 * (3.0 * a).cos()) as f32)
}

/// A PDS3 simple cylindrical DEM of the ring as MOLA's MEGDRs are written (a detached label,
/// float32 samples at the centres of cells from longitude `west_deg`), of its first `cols`
/// columns, as `name`.lbl in `dir`.
fn ring_dem(dir: &Path, name: &str, west_deg: f64, cols: usize) -> std::path::PathBuf {
    let shift = (west_deg * PER_DEG) as usize;
    let data: Vec<u8> = (0..LINES)
        .flat_map(|l| (0..cols).map(move |i| ring_height((i + shift) % TURN, l) as f32))
        .flat_map(f32::to_le_bytes)
        .collect();
    std::fs::write(dir.join(format!("{name}.img")), data).unwrap();
    let label = format!(
        "PDS_VERSION_ID = PDS3\r\nRECORD_TYPE = UNDEFINED\r\n^IMAGE = \"{name}.img\"\r\n\
         OBJECT = IMAGE\r\n  LINES = {LINES}\r\n  LINE_SAMPLES = {cols}\r\n  BANDS = 1\r\n\
         \x20 SAMPLE_TYPE = PC_REAL\r\n  SAMPLE_BITS = 32\r\nEND_OBJECT = IMAGE\r\n\
         OBJECT = IMAGE_MAP_PROJECTION\r\n  MAP_PROJECTION_TYPE = \"SIMPLE CYLINDRICAL\"\r\n\
         \x20 A_AXIS_RADIUS = {:?} <KM>\r\n  CENTER_LATITUDE = 0.0 <DEG>\r\n\
         \x20 CENTER_LONGITUDE = {west_deg:?} <DEG>\r\n\
         \x20 POSITIVE_LONGITUDE_DIRECTION = \"EAST\"\r\n  MAP_RESOLUTION = {PER_DEG:?} <PIX/DEG>\r\n\
         \x20 LINE_PROJECTION_OFFSET = 31.5 <PIXEL>\r\n  SAMPLE_PROJECTION_OFFSET = -0.5 <PIXEL>\r\n\
         END_OBJECT = IMAGE_MAP_PROJECTION\r\nEND\r\n",
        BODY_M / 1000.0
    );
    let path = dir.join(format!("{name}.lbl"));
    std::fs::write(&path, label).unwrap();
    path
}

/// The demo scenario on `terrain`, from `start` to `goal`.
fn demo_on(terrain: &Path, start: [f64; 3], goal: [f64; 3]) -> Scenario {
    let root = saltus_testkit::repo_root();
    let text = std::fs::read_to_string(root.join("configs/demo.toml")).unwrap();
    let ends = format!("start = {start:?}\ngoal = {goal:?}\n");
    let text: String = text
        .lines()
        .filter(|l| !["terrain =", "start =", "goal ="].iter().any(|k| l.starts_with(k)))
        .map(|l| format!("{l}\n"))
        .collect();
    parse(&format!("terrain = {terrain:?}\n{ends}{text}"), terrain.parent().unwrap()).unwrap()
}

/// The ring written from 0 deg (its seam at 0/360) and from 180 deg (its seam at 180/540),
/// in a new directory named after `tag`: the same ground at the same longitudes.
fn rings(tag: &str) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("saltus-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (from_0, from_180) =
        (ring_dem(&dir, "from0", 0.0, TURN), ring_dem(&dir, "from180", 180.0, TURN));
    (dir, from_0, from_180)
}

/// The mission from `s` to `g` on the ring from 0 deg, once checked to be the one on the ring
/// from 180 deg: the same frame, corridor mesh, slice, chain and feasible plan, to the bit.
fn planned_alike_on_both(from_0: &Path, from_180: &Path, s: [f64; 3], g: [f64; 3]) -> Mission {
    let seam = Mission::prepare(demo_on(from_0, s, g)).unwrap();
    let rotated = Mission::prepare(demo_on(from_180, s, g)).unwrap();
    assert_eq!(seam.geographic, rotated.geographic);
    let (Terrain::Mesh(a), Terrain::Mesh(b)) = (&seam.terrain, &rotated.terrain) else {
        panic!("a geographic DEM planned on as a mesh")
    };
    assert!(a == b, "the corridor's mesh from {s:?} to {g:?}, both pieces of it");
    assert_eq!(seam.slice, rotated.slice);
    assert_eq!(seam.chain, rotated.chain);
    let plan = seam.plan(false).unwrap();
    assert!(plan.is_feasible(), "{plan:?}");
    assert_eq!(plan, rotated.plan(false).unwrap());
    seam
}

#[test]
fn a_mission_across_the_seam_of_a_dem_all_round_the_body_plans_as_on_the_dem_rotated() {
    // The same ground at 359.4375 and 360.8125 deg, the second ring's 0.8125.
    let (dir, from_0, from_180) = rings("seam");
    let at = |j: usize| [(j as f64 + 0.5) / PER_DEG % 360.0, 0.0625, ring_height(j, 31)];
    let (west, east) = (at(2875), at(6));
    assert!(west[0] > 359.0 && east[0] < 1.0, "{west:?} {east:?}");
    // An end between the last column and the first (359.97 deg, given as -0.03), on the
    // cell across the seam: the mean of its two columns' heights, within the snap tolerance.
    let between = [-0.03, 0.0625, 0.5 * (ring_height(TURN - 1, 31) + ring_height(0, 31))];
    for (s, g) in [(west, east), (east, west), (at(2870), between)] {
        let seam = planned_alike_on_both(&from_0, &from_180, s, g);
        let length_m = seam.slice.length_m;
        assert!((20.0..50.0).contains(&length_m), "{length_m} m, the short way");
        let frame = seam.geographic.unwrap().frame;
        let lon_deg = frame.origin_lon_rad.to_degrees();
        assert!((358.5..360.5).contains(&lon_deg), "{frame:?}");
    }
    // One column short of a turn, the same ends are on the DEM only the long way round.
    let short = ring_dem(&dir, "short", 0.0, TURN - 1);
    let e = Mission::prepare(demo_on(&short, west, east)).err().unwrap();
    assert!(
        matches!(
            e,
            MissionError::Slice {
                source: saltus_slice::SliceError::AcrossLongitudeEdge { .. },
                ..
            }
        ),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_corridor_past_either_edge_of_a_dem_all_round_the_body_is_continued_across_its_seam() {
    let (dir, from_0, from_180) = rings("seam-edge");
    let at = |j: usize| [(j as f64 + 0.5) / PER_DEG, 0.0625, ring_height(j, 31)];
    // 26 m missions 2.5 deg (87 m) inside the western and the eastern edge of the DEM from 0
    // deg: their corridors (grown by over 100 m) reach past the edge without the mission
    // crossing it; on the DEM from 180 deg they lie inside.
    for (s, g) in [(at(20), at(26)), (at(26), at(20)), (at(2859), at(2853))] {
        planned_alike_on_both(&from_0, &from_180, s, g);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_polar_corridor_over_the_mesh_limit_says_it_reaches_the_pole_and_what_to_plan_on() {
    use saltus_terrain::GeographicDem;
    use saltus_terrain::MAX_MESH_SAMPLES;
    // A cap 0.1 deg a column and 1e-4 deg a line from the north pole, as a DEM's header
    // gives it (the samples are never read: the limit is checked before the conversion).
    let grid = saltus_terrain::Grid::new(2, 2, (0.0, 90.0), (0.1, 1e-4), [Some(0.0); 4]);
    let mut dem =
        GeographicDem { grid: grid.unwrap(), radius_m: 3_396_190.0, path: "cap.lbl".into() };
    (dem.grid.cols, dem.grid.rows) = (3600, 1200);
    const { assert!(3600 * 1200 > MAX_MESH_SAMPLES) };
    let mut across = demo_on(Path::new("/cap.lbl"), [10.0, 89.9995, 0.0], [190.0, 89.9993, 0.0]);
    let Err(MissionError::Terrain(e)) = saltus_mission::in_enu(&mut across, &dem) else {
        panic!("a polar corridor over the limit was converted");
    };
    let e = e.to_string();
    // Across the pole, 0.0005 + 0.0007 deg of arc: the corridor grows 100 m plus a quarter of
    // that, from the northern end.
    let grow_m = 100.0 + 0.25 * dem.radius_m * 0.0012_f64.to_radians();
    let lat_deg = 89.9995 + (grow_m / dem.radius_m).to_degrees();
    for needle in [
        "cap.lbl".to_owned(),
        format!("grown by {grow_m:.0} m"),
        format!("reaches latitude {lat_deg:.6} deg, past the north pole"),
        "so it takes every longitude".to_owned(),
        "3600 x 1200 = 4320000 samples".to_owned(),
        "polar stereographic".to_owned(),
    ] {
        assert!(e.contains(&needle), "{needle:?} in {e}");
    }
    // A corridor as large short of the pole is refused as any other too large.
    let mut away = demo_on(Path::new("/cap.lbl"), [10.0, 89.95, 0.0], [10.01, 89.95, 0.0]);
    let Err(MissionError::Terrain(e)) = saltus_mission::in_enu(&mut away, &dem) else {
        panic!("a corridor over the limit was converted");
    };
    let e = e.to_string();
    assert!(e.contains("3600 x 1200 samples") && !e.contains("pole"), "{e}");
}

/// Counts what a replay tells.
#[derive(Default)]
struct Told {
    stages: std::sync::Mutex<Vec<String>>,
    runs: std::sync::atomic::AtomicUsize,
}

impl saltus_mission::replay::Progress for Told {
    fn stage(&self, name: &str) {
        self.stages.lock().unwrap().push(name.to_owned());
    }

    fn run_done(&self) {
        self.runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

#[test]
fn the_main_jobs_replay_runs_in_the_library_and_gives_montecarlo_json() {
    use saltus_mission::replay::{Request, replay};
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let plan = mission.plan(true).unwrap();
    let told = Told::default();
    let done = replay(&mission, &plan, &Request { seed: Some(3), runs: Some(12) }, &told).unwrap();
    let stages = told.stages.lock().unwrap().clone();
    assert_eq!(
        stages,
        [
            "open loop",
            "closed loop, fewest_hops",
            "closed loop, fewest_hops, prediction",
            "closed loop, safest",
            "closed loop, safest, prediction",
            "closed loop, min_success",
            "closed loop, min_success, prediction"
        ]
    );
    assert_eq!(told.runs.load(std::sync::atomic::Ordering::Relaxed), 4 * 12);
    let json: serde_json::Value = serde_json::from_str(&done.to_json().unwrap()).unwrap();
    assert_eq!((json["seed"].as_u64(), json["runs"].as_u64()), (Some(3), Some(12)));
    let loops = json["closed_loops"].as_array().unwrap();
    let names: Vec<&str> = loops.iter().map(|l| l["planner"].as_str().unwrap()).collect();
    assert_eq!(names, ["fewest_hops", "safest", "min_success"]);
    for l in loops {
        let (rate, lo, hi) = (
            l["success_rate"].as_f64().unwrap(),
            l["wilson95"][0].as_f64().unwrap(),
            l["wilson95"][1].as_f64().unwrap(),
        );
        assert!(lo <= rate && rate <= hi, "{l}");
    }
    assert_eq!(json["closed_loop"]["success_rate"], loops[0]["success_rate"], "the deprecated key");
    let summary = done.summary(&plan);
    assert!(
        summary.starts_with("feasible: 4 hops") && summary.contains("min_success 0.95"),
        "{summary}"
    );

    let wide = mars(|t| format!("{t}\n[montecarlo]\nrobust_cone_margin_deg = 60.0\n"));
    let e = saltus_mission::replay::margins(&wide).err().unwrap();
    assert!(matches!(e, MissionError::Margin { default: false, .. }) && !e.is_internal(), "{e}");
}

/// The calibration issue's goal for whole missions: each closed loop's `predicted_success`,
/// the model's own closed loop over 1 000 runs, is what 1 000 runs of the replay observe on
/// Mars, within max(1.5 points, 2.5 binomial standard errors at the prediction). The first
/// plan's product, blind to the end game's extra hops, promises more than that to the
/// risk-aware loops.
#[test]
fn each_closed_loops_prediction_is_what_it_observes_on_mars() {
    use saltus_mission::replay::{Request, replay};
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let plan = mission.plan(false).unwrap();
    let done = replay(&mission, &plan, &Request { seed: Some(1), runs: Some(1000) }, &()).unwrap();
    for l in &done.closed_loops {
        let name = l.planner.name();
        let (p, observed) = (l.prediction.success, l.closed.success_rate);
        let tolerance = (2.5 * (p * (1.0 - p) / 1000.0).sqrt()).max(0.015);
        eprintln!("{name}: observed {observed}, predicted {:?}", l.prediction);
        assert!((observed - p).abs() <= tolerance, "{name}: {observed} against {:?}", l.prediction);
        assert!(l.prediction.runs == 1000 && l.prediction.standard_error < 0.005, "{name}");
        if l.planner.objective().is_some() {
            let first = l.first_plan_predicted_success.unwrap();
            assert!(first - observed > tolerance, "{name}: the first plan's {first}");
        }
    }
}

/// The calibration issue's first proof: every hop a closed loop flies, with the
/// model's probability that it succeeds (from where its replan started); the failed hops
/// observed against the sum of 1 - p, a Poisson z within 3. 400 runs of the Mars mission.
#[test]
fn the_closed_loops_hop_failures_are_what_the_model_predicts_for_the_hops_flown() {
    use saltus_mission::replay::{Request, replay};
    let mission =
        Mission::prepare(mars(|t| format!("{t}\n[montecarlo]\nprediction_runs = 2\n"))).unwrap();
    let plan = mission.plan(false).unwrap();
    let done = replay(&mission, &plan, &Request { seed: Some(11), runs: Some(400) }, &()).unwrap();
    for l in &done.closed_loops {
        let name = l.planner.name();
        let h = l.per_hop.unwrap_or_else(|| panic!("{name}: every loop's hops are scored"));
        assert!(h.flown >= 400 && h.predicted_failures > 5.0, "{name}: {h:?}");
        let failed = 400 - (l.closed.success_rate * 400.0).round() as u64;
        assert!(h.observed_failures <= failed, "{name}: {h:?}, {failed} runs failed");
        assert!(h.z.abs() <= 3.0, "{name}: {h:?}");
        // The reliability bins partition the same hops.
        let bins = &l.reliability;
        assert_eq!(bins.iter().map(|b| b.hops).sum::<u64>(), h.flown, "{name}");
        let failed: f64 = bins.iter().map(|b| b.hops as f64 * (1.0 - b.observed_success)).sum();
        assert!((failed - h.observed_failures as f64).abs() < 1e-6, "{name}: {bins:?}");
        let predicted: f64 = bins.iter().map(|b| b.hops as f64 * (1.0 - b.predicted_success)).sum();
        assert!((predicted - h.predicted_failures).abs() < 1e-6, "{name}: {bins:?}");
        for b in bins {
            assert!(b.success_min <= b.predicted_success && b.predicted_success <= b.success_max);
            assert!(b.wilson95[0] <= b.observed_success && b.observed_success <= b.wilson95[1]);
        }
    }
    let svg = saltus_mission::figures::reliability_svg(&done);
    for name in ["fewest_hops", "safest", "min_success"] {
        assert!(svg.contains(name), "{name} in the reliability diagram");
    }
    let dots: usize = done.closed_loops.iter().map(|l| l.reliability.len()).sum();
    assert_eq!(svg.matches("<circle").count(), dots, "one dot per bin");
}

/// Flights of each agreement hop.
const AGREEMENT_FLIGHTS: u64 = 20_000;

/// Flies `hop` [`AGREEMENT_FLIGHTS`] times from its take-off (or, with `drift`, from a point
/// drawn around it with those variances, m^2, on the surface) and counts the failures the
/// replay's judge finds.
fn failures_flown(
    mission: &Mission,
    world: &saltus_montecarlo::World<'_>,
    hop: &saltus_lift::Hop3d,
    drift: Option<[f64; 2]>,
    seed: u64,
) -> u64 {
    use rand::{Rng as _, SeedableRng as _};
    let noise = saltus_montecarlo::Config::default().noise;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut failed = 0;
    for _ in 0..AGREEMENT_FLIGHTS {
        let from = match drift {
            Some([vx, vy]) => {
                // Box-Muller: rand_distr is not a dependency of this crate.
                let (u, w): (f64, f64) = (rng.random(), rng.random());
                let r = (-2.0 * (1.0 - u).ln()).sqrt();
                let (dx, dy) =
                    (r * (std::f64::consts::TAU * w).cos(), r * (std::f64::consts::TAU * w).sin());
                let (x, y) = (hop.takeoff.x + dx * vx.sqrt(), hop.takeoff.y + dy * vy.sqrt());
                Point3::new(x, y, mission.terrain.height_at(x, y).unwrap())
            }
            None => hop.takeoff,
        };
        let t = hop.flight_time_s;
        let ok = saltus_montecarlo::fly(world, from, hop.takeoff_velocity, t, &noise, &mut rng)
            .is_some_and(|c| saltus_montecarlo::judge(world, &c, t).unwrap().is_none());
        failed += u64::from(!ok);
    }
    failed
}

/// The hops the planners choose on `mission`'s terrain, as the pooled agreement flies them: the
/// hops of the safest and the min_success plans (once where they agree), their later hops from
/// drifted take-offs, and the end game's short hops to g (the safest single hop from 1.2 to 2.5
/// m off g, steep, forward and back).
fn chosen_hops(mission: &Mission) -> Vec<(String, saltus_lift::Hop3d, Option<[f64; 2]>)> {
    use saltus_chta::risk::Objective;
    let (scenario, terrain) = (&mission.scenario, &mission.terrain);
    let mut hops: Vec<(String, saltus_lift::Hop3d, Option<[f64; 2]>)> = Vec::new();
    for objective in [Objective::Safest, Objective::MinSuccess(0.95)] {
        let mut s = scenario.clone();
        s.objective = objective;
        let m = Mission::on_terrain(s, mission.terrain.clone()).unwrap();
        let lifted = m.lift(&m.plan(false).unwrap());
        // The safest plan is there where any is; no plan may reach min_success's threshold.
        assert!(!lifted.is_empty() || !hops.is_empty(), "{}: no plan", scenario.name);
        // The two plans may be the same hops: each is flown once.
        if lifted.is_empty() || hops.iter().any(|(_, h, _)| *h == lifted[0]) {
            continue;
        }
        for (i, h) in lifted.iter().enumerate() {
            hops.push((format!("{objective:?} hop {}", i + 1), *h, None));
            if i > 0 {
                hops.push((format!("{objective:?} hop {}, drifted", i + 1), *h, Some([1.0, 1.0])));
            }
        }
    }
    let replanner = Replanner::new(scenario, terrain, scenario.rules.clone(), &[Planner::Safest]);
    let g = Point3::from(scenario.goal);
    for (dx, dy) in [(0.0, -1.2), (0.0, -2.5), (1.5, -1.0), (0.0, 2.0), (-1.8, 0.6)] {
        let (x, y) = (g.x + dx, g.y + dy);
        let Some(z) = terrain.height_at(x, y) else { continue };
        if let Ok(Some(hop)) = replanner.replan(Planner::Safest, Point3::new(x, y, z), 4) {
            hops.push((format!("end game from ({dx:+}, {dy:+}) m"), hop, None));
        }
    }
    hops
}

/// The failures predicted (the sum of 1 - p) and observed over hops flown 20 000 times each,
/// with the table per hop.
struct Pool {
    predicted: f64,
    observed: u64,
    table: String,
}

impl Pool {
    fn ratio(&self) -> f64 {
        self.observed as f64 / self.predicted
    }

    fn z(&self) -> f64 {
        (self.observed as f64 - self.predicted) / self.predicted.sqrt()
    }
}

/// Each of `mission`'s [`chosen_hops`] flown 20 000 times, against the model.
fn pool(mission: &Mission) -> Pool {
    let model = saltus_mission::success_model(&mission.scenario, &mission.terrain, &mission.slice);
    let cast = mission.replay_cast().unwrap();
    let world = mission.replay_world(&cast);
    let hops = chosen_hops(mission);
    let (mut predicted, mut observed) = (0.0, 0);
    let mut lines = vec![format!("{}: {} hops", mission.scenario.name, hops.len())];
    for (k, (what, hop, drift)) in hops.iter().enumerate() {
        let (v, t) = (hop.takeoff_velocity, hop.flight_time_s);
        let p = match drift {
            Some(d) => model.model.predict_drifted(hop.takeoff, v, t, *d),
            None => model.model.predict(hop.takeoff, v, t),
        }
        .unwrap()
        .success;
        let failed = failures_flown(mission, &world, hop, *drift, 7_000 + k as u64);
        let expected = AGREEMENT_FLIGHTS as f64 * (1.0 - p);
        let length = (hop.landing - hop.takeoff).xy().norm();
        lines.push(format!(
            "{what:38} {length:5.1} m  predicted {expected:7.1} failures  observed {failed:6}  ratio {:5.2}{}",
            failed as f64 / expected.max(1e-9),
            if length < 2.0 { "  (short)" } else { "" }
        ));
        predicted += expected;
        observed += failed;
    }
    lines.push(String::new());
    Pool { predicted, observed, table: lines.join("\n") }
}

/// Pools the [`chosen_hops`] of every one of `missions` and asserts the pooled failures within
/// a factor 1.2 of the predicted, both ways, with a hop under 2 m among them; prints the
/// tables, and gives each mission's pool.
fn assert_pooled_agreement(missions: &[&Mission]) -> Vec<Pool> {
    let pools: Vec<Pool> = missions.iter().map(|m| pool(m)).collect();
    let all = Pool {
        predicted: pools.iter().map(|p| p.predicted).sum(),
        observed: pools.iter().map(|p| p.observed).sum(),
        table: pools.iter().map(|p| p.table.as_str()).collect(),
    };
    let (ratio, z, table) = (all.ratio(), all.z(), &all.table);
    println!(
        "{table}pooled: predicted {:.1}, observed {}, ratio {ratio:.3}, z {z:+.2}",
        all.predicted, all.observed
    );
    assert!(table.contains("(short)"), "no hop under 2 m:\n{table}");
    assert!((1.0 / 1.2..=1.2).contains(&ratio), "pooled ratio {ratio:.3}:\n{table}");
    pools
}

/// The Mars scenario's rules on flat ground with a step up of 0.5 m (a 1 m ramp from x = 30
/// to 31), s at (20, 10) below it and g 1.5 m past its top: the safest plan lands just after
/// the step, where short landings meet its face.
fn step_mission() -> Mission {
    let heights = (0..21).flat_map(|_| (0..61).map(|c| Some(if c <= 30 { 0.0 } else { 0.5 })));
    let grid = saltus_terrain::Grid::new(61, 21, (0.0, 20.0), (1.0, 1.0), heights).unwrap();
    let scenario = mars(|t| {
        t.replace("name = \"mars\"", "name = \"step\"")
            .replace("start = [923.0, 369.0, 54.61]", "start = [20.0, 10.0, 0.0]")
            .replace("goal = [923.0, 445.0, 59.24]", "goal = [32.5, 10.0, 0.5]")
    });
    Mission::on_terrain(scenario, Terrain::from_grid(grid)).unwrap()
}

/// The calibration issue's pooled test over the hops the planners choose on Mars and over a
/// step just before the landing ([`chosen_hops`] of both), each flown 20 000 times
/// ([`assert_pooled_agreement`]); on Mars alone within 3 Poisson standard deviations too.
#[test]
fn the_hops_the_planners_choose_fail_as_often_as_the_model_predicts_pooled() {
    let mars = Mission::prepare(mars(str::to_owned)).unwrap();
    let pools = assert_pooled_agreement(&[&mars, &step_mission()]);
    let z = pools[0].z();
    assert!(z.abs() <= 3.0, "Mars: pooled z {z:+.2}:\n{}", pools[0].table);
}

/// The Mars scenario's rules and replay on a real DEM of `SALTUS_MARS_DATA` (by default
/// `../shared/data/mars` beside the repository, never committed), from `start` to `goal`.
fn on_real_dem(file: &str, raster: &str, start: [f64; 3], goal: [f64; 3]) -> Mission {
    let data = std::env::var_os("SALTUS_MARS_DATA").map_or_else(
        || saltus_testkit::repo_root().join("../shared/data/mars"),
        std::path::PathBuf::from,
    );
    let dem = data.join(file);
    assert!(
        dem.is_file(),
        "{} is missing: set SALTUS_MARS_DATA to the real DEMs' folder",
        dem.display()
    );
    let name = file.split('_').next().unwrap_or(file);
    let scenario = format!(
        "name = \"{name}\"\nterrain = {:?}\nstart = {start:?}\ngoal = {goal:?}\ngravity = 3.711\n\
         clearance = 0.05\nsnap_tolerance = 0.01\npoints_per_segment = \"auto\"\n{raster}\n\
         [rules.forward]\ntakeoff_deg = [60.0, 90.0]\nlanding_deg = [-90.0, -60.0]\n\
         relative_to_slope = true\nmax_takeoff_speed = 10.0\nmax_landing_speed = 10.0\n\
         [montecarlo]\nmax_hops = 30\n",
        dem.display().to_string()
    );
    Mission::prepare(parse(&scenario, &data).unwrap()).unwrap()
}

/// A 101 m mission in Louth crater (generated by `saltus batch`, seed 7), where the safest plan
/// predicts 87 % and its closed loop reaches the goal in about three runs of four.
const LOUTH_START: [f64; 3] =
    [1_143_948.046_290_475_2, 280_472.949_215_976_1, -4_659.501_547_732_452];
const LOUTH_GOAL: [f64; 3] = [1_143_901.913_490_143_1, 280_382.730_310_346, -4_657.224_000_447_183];

/// [`assert_pooled_agreement`] on real DEMs: a 190 m Jezero mission on the CTX DEM and a 101 m
/// mission in Louth crater on the HiRISE DTM, within the factor 1.2 (on Jezero the model
/// is conservative, 0.84, far more than 3 Poisson deviations at 2 400 failures). Needs the DEMs
/// (not in the repository): run with `--ignored` where they are.
#[test]
#[ignore = "needs the real DEMs of ../shared/data/mars, which are not in the repository"]
fn the_hops_the_planners_choose_on_real_dems_fail_as_often_as_the_model_predicts_pooled() {
    let jezero = on_real_dem(
        "jezero_ctx20m_on_1m_grid_1320x1320_u16.png",
        "[raster]\ncell_size = 1.0\nz_scale = 0.000573923\nz_offset = -2583.895",
        [600.0, 600.0, -2567.857],
        [790.0, 600.0, -2568.332],
    );
    assert_pooled_agreement(&[&jezero]);
    let louth = on_real_dem("hirise_louth_crater_1m_1000x1000.tif", "", LOUTH_START, LOUTH_GOAL);
    assert_pooled_agreement(&[&louth]);
}
