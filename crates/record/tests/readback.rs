//! Every recording read back: the .rrd through rerun's decoder (entity paths, row counts,
//! footer), the MCAP file through the mcap reader (schemas, channels, counts, every message
//! valid against its declared JSON Schema).

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use saltus_chta::Plan;
use saltus_collision::TerrainCheck;
use saltus_geom::Chain;
use saltus_lift::{Hop3d, lift};
use saltus_montecarlo::{ClosedLoop, Config, Drift, OpenLoop, World, closed_loop, open_loop};
use saltus_record::{
    ClosedLoopReplay, RecordError, RecordOptions, RecordedLeg, RecordedMission, Recording, Replay,
    TOPICS, inspect,
};
use saltus_slice::rules::{RuleSet, Rules, chain};
use saltus_slice::{Slice, SliceTolerances, slice};
use saltus_terrain::{Grid, Terrain};

struct Fixture {
    terrain: Terrain,
    slice: Slice,
    chain: Chain,
    plan: Plan,
    hops: Vec<Hop3d>,
    config: Config,
    open: OpenLoop,
    closed: ClosedLoop,
}

/// Gentle waves, 1 m cells, far from the origin (projected coordinates), 40 m of mission.
fn fixture() -> Fixture {
    fixture_with(RuleSet::paper_mars(), 6)
}

/// Take-off cones pointing backward: no forward hop at all, so no plan.
fn backward_takeoffs() -> RuleSet {
    RuleSet {
        takeoff_deg: Some([100.0, 110.0]),
        relative_to_slope: Some(false),
        landing_deg: Some([-90.0, -60.0]),
        ..RuleSet::paper_mars()
    }
}

/// The fixture with the `forward` rule, with `runs` replays.
fn fixture_with(forward: RuleSet, runs: usize) -> Fixture {
    let gravity = 3.711;
    let (cols, rows) = (81, 41);
    let (x0, y0) = (500_000.0, 4_100_040.0);
    let heights = (0..rows).flat_map(|r| {
        (0..cols).map(move |c| {
            let (x, y) = (f64::from(c), f64::from(r));
            Some(100.0 + 0.3 * (x / 5.0).sin() + 0.2 * (y / 7.0).cos() + 0.02 * x)
        })
    });
    let grid = Grid::new(cols as usize, rows as usize, (x0, y0), (1.0, 1.0), heights).unwrap();
    let terrain = Terrain::from_grid(grid);
    let (s, g) = ([x0 + 20.0, y0 - 20.0, 0.0], [x0 + 60.0, y0 - 20.0, 0.0]);
    let at = |p: [f64; 3]| [p[0], p[1], terrain.height_at(p[0], p[1]).unwrap()];
    let tol = SliceTolerances::default();
    let cut = slice(&terrain, at(s), at(g), &tol).unwrap();
    let rules = Rules { forward, reverse: None, materials: Vec::new() };
    let ch = chain(&cut, &rules, terrain.material_names(), gravity, 0.05).unwrap();
    let plan = saltus_chta::plan(
        &ch,
        cut.chain_start(),
        cut.chain_goal(),
        &saltus_chta::Options::default(),
    )
    .unwrap();
    let hops = lift(&plan, &cut, ch.gravity());
    let cast = TerrainCheck::around(&terrain, &cut, 10.0).unwrap();
    let world = World { terrain: &terrain, cast: &cast, gravity, rule: &rules.forward };
    let config = Config {
        runs,
        drift: Drift { samples: 5, ..Config::default().drift },
        ..Config::default()
    };
    let open = open_loop(&world, &hops, &config, &|| {}).unwrap();
    let goal = Point3::from(cut.world(cut.chain_goal()));
    let first = hops.first().copied();
    let replan = |_at: Point3<f64>, _hops_left: usize| Ok(first);
    let start = Point3::from(cut.world(cut.chain_start()));
    let closed = closed_loop(&world, (start, goal), &replan, &config, &|| {}).unwrap();
    Fixture { terrain, slice: cut, chain: ch, plan, hops, config, open, closed }
}

/// The first plan's predicted success the fixture's closed loop is recorded with (the fixture
/// plans without the success model, so the value is given, and must come back as given).
const PREDICTED: f64 = 0.75;

/// The fixture's reliability diagram: two bins, one without a failure.
const RELIABILITY: [saltus_montecarlo::ReliabilityBin; 2] = [
    saltus_montecarlo::ReliabilityBin {
        success_min: 0.5,
        success_max: 0.8,
        hops: 10,
        predicted_success: 0.7,
        observed_success: 0.6,
        wilson95: [0.31, 0.83],
    },
    saltus_montecarlo::ReliabilityBin {
        success_min: 0.99,
        success_max: 0.995,
        hops: 40,
        predicted_success: 0.992,
        observed_success: 1.0,
        wilson95: [0.91, 1.0],
    },
];

impl Fixture {
    fn mission(&self, replay: bool) -> RecordedMission<'_> {
        RecordedMission {
            name: "waves",
            terrain: &self.terrain,
            legs: vec![RecordedLeg { slice: &self.slice, chain: &self.chain, plan: &self.plan }],
            hops: &self.hops,
            replay: replay.then_some(Replay {
                config: &self.config,
                open_loop: &self.open,
                closed_loops: vec![ClosedLoopReplay {
                    planner: "fewest_hops",
                    closed: &self.closed,
                    predicted_success: Some(PREDICTED),
                    reliability: &RELIABILITY,
                }],
            }),
            epoch_unix_ns: saltus_record::DEFAULT_EPOCH_UNIX_NS,
        }
    }
}

impl Fixture {
    fn rrd(&self, replay: bool, path: &Path) -> Result<(), RecordError> {
        Recording::new(&self.mission(replay), &RecordOptions::default())?.write_rrd(path)
    }

    fn mcap(&self, replay: bool, path: &Path) -> Result<(), RecordError> {
        Recording::new(&self.mission(replay), &RecordOptions::default())?.write_mcap(path)
    }
}

/// A new folder holding `name`, written by `write`: the folder (which goes when dropped) and
/// the file's path.
fn written(
    name: &str,
    write: impl FnOnce(&Path) -> Result<(), RecordError>,
) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    write(&path).unwrap();
    (dir, path)
}

fn no_partial_files(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn rrd_reads_back_with_every_entity_and_its_footer() {
    let f = fixture();
    assert!(f.plan.is_feasible());
    let (dir, path) = written("waves.rrd", |p| f.rrd(true, p));
    no_partial_files(dir.path());
    let got = inspect::rrd(&path).unwrap();
    // One footer per store: the recording and its blueprint.
    assert_eq!(got.footers, 2);
    let hops = f.plan.hops().len();
    let flight_s: f64 = f.hops.iter().map(|h| h.flight_time_s).sum();
    let poses = (flight_s / 0.04).ceil() as usize + 1;
    let mut expected: BTreeMap<String, usize> = [
        ("mission", 1),
        ("mission/terrain", 1),
        ("mission/chain", 1),
        ("mission/ends", 1),
        ("mission/plan/arcs", 1),
        ("mission/plan/landings", 1),
        ("mission/plan/cones/takeoff", 1),
        ("mission/plan/cones/landing", 1),
        ("mission/hopper", poses),
        ("mission/montecarlo/robots", poses),
        ("mission/closed_loop/fewest_hops/paths", 1),
        // One value per hop and the series' static name and colour.
        ("stats/plan/takeoff_speed_mps", hops + 1),
        ("stats/plan/landing_speed_mps", hops + 1),
        ("stats/plan/flight_time_s", hops + 1),
    ]
    .into_iter()
    .map(|(k, v)| (format!("/{k}"), v))
    .collect();
    for h in 1..=hops {
        expected.insert(format!("/mission/montecarlo/hop_{h}/trajectories"), 1);
        expected.insert(format!("/mission/montecarlo/hop_{h}/landings"), 1);
    }
    for s in ["min", "q1", "median", "q3", "max", "mean"] {
        expected.insert(format!("/stats/landing_error_m/{s}"), hops + 1);
    }
    // One value per run on `run`, two levels on `sim_time`, the series' name and colour.
    for s in ["observed", "wilson95_low", "wilson95_high", "predicted"] {
        expected.insert(format!("/stats/success/fewest_hops/{s}"), f.closed.runs.len() + 2 + 1);
    }
    // The origin line, one line per hop, the closed loop's legend, and per closed-loop run one
    // per replan and its end.
    let events = 1 + hops + 1 + f.closed.runs.len() + f.closed.replans as usize;
    expected.insert("/events".to_owned(), events);
    // The reliability diagram: the diagonal, the loop's bins and their intervals, static.
    for e in [
        "/stats/reliability/diagonal",
        "/stats/reliability/fewest_hops",
        "/stats/reliability/fewest_hops/wilson95",
    ] {
        expected.insert(e.to_owned(), 1);
    }
    // The SDK adds its own entity for recording properties; everything else is ours.
    let ours: BTreeMap<String, usize> = got
        .rows
        .iter()
        .filter(|(k, _)| !k.starts_with("/__"))
        .map(|(k, v)| (k.clone(), *v))
        .collect();
    assert_eq!(ours, expected);
    for e in [
        "/mission/terrain",
        "/mission/chain",
        "/mission/plan/arcs",
        "/stats/reliability/fewest_hops",
    ] {
        assert_eq!(got.static_rows.get(e), Some(&1), "{e} is static");
    }
    let bins = &got.components["/stats/reliability/fewest_hops"];
    assert!(bins.contains("Points2D:positions") && bins.contains("Points2D:labels"), "{bins:?}");
    assert!(got.timelines.contains_key(saltus_record::SIM_TIME), "{:?}", got.timelines);
    assert!(got.timelines.contains_key(saltus_record::HOP), "{:?}", got.timelines);
}

#[test]
fn rrd_holds_its_layout_a_bounded_shaded_terrain_and_stats_on_sim_time() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("waves.rrd");
    // A margin of 5 + 0.25 x 40 = 15 m, well inside the 80 x 40 m terrain.
    let mut options = RecordOptions::default();
    options.mesh.corridor_m = 5.0;
    options.mesh.margin_ratio = 0.25;
    Recording::new(&f.mission(true), &options).unwrap().write_rrd(&path).unwrap();
    let got = inspect::rrd(&path).unwrap();
    // The blueprint: stored, made active and default, with the views the README lists.
    assert!(got.blueprint_activated);
    assert!(got.blueprint_entities.contains("/viewport"), "{:?}", got.blueprint_entities);
    assert!(got.blueprint_entities.contains("/time_panel"), "{:?}", got.blueprint_entities);
    let views: Vec<(&str, &str)> =
        got.blueprint_views.iter().map(|(c, o)| (c.as_str(), o.as_str())).collect();
    assert_eq!(
        views,
        [
            ("2D", "/stats/reliability"),
            ("3D", "/mission"),
            ("TextLog", "/events"),
            ("TimeSeries", "/stats/landing_error_m"),
            ("TimeSeries", "/stats/plan"),
            ("TimeSeries", "/stats/success"),
        ]
    );
    // No wall-clock timeline of the SDK's.
    assert!(!got.timelines.contains_key("log_time"), "{:?}", got.timelines);
    // Every statistic is on sim_time, and on hop, or on run for the closed loops' success.
    let timed = |e: &&String| e.starts_with("/stats/") && !e.starts_with("/stats/reliability");
    for (entity, timelines) in got.entity_timelines.iter().filter(|(e, _)| timed(e)) {
        let other = if entity.starts_with("/stats/success/") {
            saltus_record::RUN
        } else {
            saltus_record::HOP
        };
        assert!(timelines.contains(saltus_record::SIM_TIME), "{entity}: {timelines:?}");
        assert!(timelines.contains(other), "{entity}: {timelines:?}");
    }
    let stats = got.entity_timelines.keys().filter(timed).count();
    assert_eq!(stats, 9 + 4);
    // The terrain has normals and reaches no farther than the margin around the s-g line.
    let terrain = &got.components["/mission/terrain"];
    assert!(terrain.contains("Mesh3D:vertex_normals"), "{terrain:?}");
    let [x0, x1, y0, y1] = got.mesh_extents["/mission/terrain"];
    let (s, g) = (f.slice.start, f.slice.goal);
    let length = (g[0] - s[0]).hypot(g[1] - s[1]);
    let margin = options.mesh.margin_m(length) + 2f64.sqrt();
    assert!((margin - 15.0 - 2f64.sqrt()).abs() < 1e-9, "{margin}");
    let (gx, gy) = (g[0] - s[0], g[1] - s[1]);
    assert!(x0 >= gx.min(0.0) - margin && x1 <= gx.max(0.0) + margin, "x {x0}..{x1}");
    assert!(y0 >= gy.min(0.0) - margin && y1 <= gy.max(0.0) + margin, "y {y0}..{y1}");
    // And it is drawn out to that margin (less a cell), not shrunk to nothing.
    assert!(x1 - x0 >= length + 2.0 * (margin - 2.5), "x {x0}..{x1}");
    assert!(y1 - y0 >= 2.0 * (margin - 2.5), "y {y0}..{y1}");
}

/// The success plot: per run the running rate, inside its Wilson interval, ending on the
/// closed loop's own rate; on sim_time the levels over all runs; the prediction as given.
#[test]
#[expect(clippy::float_cmp, reason = "the plotted rates are the closed loop's, bit for bit")]
fn rrd_plots_predicted_against_observed_success() {
    let f = fixture_with(RuleSet::paper_mars(), 40);
    let (_dir, path) = written("waves.rrd", |p| f.rrd(true, p));
    let got = inspect::rrd(&path).unwrap();
    let series = |name: &str, timeline: &str| -> Vec<(i64, f64)> {
        got.scalars[&format!("/stats/success/fewest_hops/{name}")][timeline].clone()
    };
    let runs = f.closed.runs.len();
    assert_eq!(runs, 40);
    let observed = series("observed", saltus_record::RUN);
    let (low, high) =
        (series("wilson95_low", saltus_record::RUN), series("wilson95_high", saltus_record::RUN));
    assert_eq!(observed.iter().map(|&(n, _)| n).collect::<Vec<_>>(), (1..=40).collect::<Vec<_>>());
    let mut ok = 0;
    for (i, run) in f.closed.runs.iter().enumerate() {
        ok += u64::from(run.failure.is_none());
        let rate = ok as f64 / (i + 1) as f64;
        assert_eq!(observed[i].1, rate, "run {}", i + 1);
        assert!(low[i].1 <= rate && rate <= high[i].1, "run {}: {low:?} {high:?}", i + 1);
        assert!(high[i].1 - low[i].1 > 0.0, "run {}: an interval, not a point", i + 1);
    }
    // The last running value is the closed loop's rate, exactly (montecarlo.json's number).
    assert_eq!(observed.last().unwrap().1, f.closed.success_rate);
    let [l, h] = saltus_montecarlo::wilson95(ok, runs as u64);
    assert_eq!((low.last().unwrap().1, high.last().unwrap().1), (l, h));
    for (_, p) in series("predicted", saltus_record::RUN) {
        assert_eq!(p, PREDICTED);
    }
    // On sim_time, where the layout opens: the levels at the mission clock's start and end.
    let flight_s: f64 = f.hops.iter().map(|h| h.flight_time_s).sum();
    let levels = series("observed", saltus_record::SIM_TIME);
    assert_eq!(levels.len(), 2);
    assert_eq!(levels[0], (0, f.closed.success_rate));
    assert_eq!(levels[1].1, f.closed.success_rate);
    assert!((levels[1].0 as f64 * 1e-9 - flight_s).abs() < 1e-6, "{levels:?} vs {flight_s} s");
    assert_eq!(
        series("predicted", saltus_record::SIM_TIME),
        [(0, PREDICTED), (levels[1].0, PREDICTED)]
    );
}

/// The 3-D view's eye: one, at the 3-D view, seeing s, g and every arc's apex inside a square
/// view of rerun's default 55 deg field of view (the layout's 3-D view is wider than tall), from
/// above and to the side of the line.
#[test]
fn the_3d_view_looks_at_the_whole_mission() {
    let f = fixture();
    let (_dir, path) = written("waves.rrd", |p| f.rrd(true, p));
    let got = inspect::rrd(&path).unwrap();
    assert_eq!(got.blueprint_eyes.len(), 1, "{:?}", got.blueprint_eyes);
    let (at, eye) = got.blueprint_eyes.iter().next().unwrap();
    let view = at.strip_suffix("/EyeControls3D").unwrap();
    assert!(got.blueprint_entities.contains(view), "{view} is a view of the blueprint");
    let (position, target) = (Point3::from(eye.0), Point3::from(eye.1));
    let origin = Vector3::new(f.slice.start[0], f.slice.start[1], 0.0);
    let ends = [f.slice.chain_start(), f.slice.chain_goal()]
        .map(|p| Point3::from(f.slice.world(p)) - origin);
    let mut seen: Vec<Point3<f64>> = ends.to_vec();
    for h in &f.hops {
        let apex = h.samples(64).into_iter().fold(h.takeoff, |a, p| if p.z > a.z { p } else { a });
        seen.push(apex - origin);
    }
    let forward = (target - position).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let up = right.cross(&forward);
    let half = (27.5f64).to_radians().tan();
    for p in &seen {
        let d = p - position;
        let depth = d.dot(&forward);
        assert!(depth > 0.0, "{p:?} behind the eye");
        let (x, y) = (d.dot(&right) / depth, d.dot(&up) / depth);
        assert!(x.abs() < half && y.abs() < half, "{p:?} out of frame: {x:.3}, {y:.3}");
    }
    // Oblique: looking down at 20 to 40 deg, and across the line rather than along it.
    let down = (-forward.z).asin().to_degrees();
    assert!((20.0..=40.0).contains(&down), "{down} deg down");
    let line = (ends[1] - ends[0]).normalize();
    assert!(
        forward.dot(&Vector3::new(line.x, line.y, 0.0)).abs() < 0.5,
        "{forward:?} along {line:?}"
    );
    // s on the left, g on the right.
    assert!((ends[0] - position).dot(&right) < 0.0 && (ends[1] - position).dot(&right) > 0.0);
}

#[test]
fn the_foxglove_layout_shows_the_mission_frame_the_errors_and_the_hops() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("waves.mcap");
    let path = saltus_record::foxglove_layout_path(&mcap);
    assert_eq!(path, dir.path().join("waves.layout.json"));
    let mission = f.mission(true);
    Recording::new(&mission, &RecordOptions::default())
        .unwrap()
        .write_foxglove_layout(&path)
        .unwrap();
    no_partial_files(dir.path());
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let panels = layout["configById"].as_object().unwrap();
    assert_eq!(panels["3D!mission"]["followTf"], saltus_record::MISSION_FRAME);
    // The camera aims at the middle of s-g, in the mission frame (s at the origin).
    let target = &panels["3D!mission"]["cameraState"]["targetOffset"];
    let mid_x = 0.5 * (f.slice.goal[0] - f.slice.start[0]);
    assert!((target[0].as_f64().unwrap() - mid_x).abs() < 1e-6, "{target}");
    assert_eq!(panels["RawMessages!hops"]["topicPath"], "/saltus/hop");
    // The plot's title under the key the app keeps every panel's title in, not the Plot
    // panel's `title` of old.
    let plot = &panels["Plot!landing-errors"];
    assert_eq!(plot["foxglovePanelTitle"], "open-loop landing error per hop, m");
    assert!(plot.get("title").is_none(), "{plot}");
    // Every plotted path is a field of the MonteCarloHop schema, on a topic of the file.
    let topics: Vec<&str> = TOPICS.iter().map(|(t, _)| *t).collect();
    let schema = saltus_record::schemas()
        [topics.iter().position(|t| *t == "/saltus/montecarlo/hop").unwrap()]
    .clone();
    let stats = &schema["properties"]["error_m"];
    let paths = panels["Plot!landing-errors"]["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 5);
    for p in paths {
        let v = p["value"].as_str().unwrap();
        let field = v.strip_prefix("/saltus/montecarlo/hop.error_m.").unwrap();
        assert!(stats.to_string().contains(&format!("\"{field}\"")), "{field} not in {stats}");
    }
    // Every panel of the tree is configured.
    let tree = layout["layout"].to_string();
    for id in panels.keys() {
        assert!(tree.contains(id.as_str()), "{id} not placed");
    }
}

#[test]
fn a_truncated_rrd_is_rejected() {
    let f = fixture();
    let (dir, path) = written("waves.rrd", |p| f.rrd(false, p));
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() - 64]).unwrap();
    assert!(inspect::rrd(&cut).is_err());
    std::fs::write(&cut, b"not a recording at all").unwrap();
    assert!(inspect::rrd(&cut).is_err());
}

fn validators() -> BTreeMap<&'static str, (String, jsonschema::Validator)> {
    TOPICS
        .iter()
        .zip(saltus_record::schemas())
        .map(|((topic, name), schema)| {
            assert_eq!(schema["title"], *name);
            let v = jsonschema::validator_for(&schema).unwrap();
            (*topic, (serde_json::to_string(&schema).unwrap(), v))
        })
        .collect()
}

#[test]
fn mcap_reads_back_indexed_compressed_and_valid_against_its_schemas() {
    let f = fixture();
    let (dir, path) = written("waves.mcap", |p| f.mcap(true, p));
    no_partial_files(dir.path());
    let validators = validators();
    let mut checked = 0u64;
    let mut entity_keys = std::collections::BTreeSet::new();
    let summary = inspect::mcap(&path, |topic, schema, data, _| {
        let (declared, v) = &validators[topic];
        assert_eq!(std::str::from_utf8(schema).unwrap(), declared);
        let msg: serde_json::Value = serde_json::from_slice(data).unwrap();
        if let Err(e) = v.validate(&msg) {
            panic!("{topic}: {e}");
        }
        if topic == "/scene" {
            for e in msg["entities"].as_array().unwrap() {
                entity_keys.insert(e.as_object().unwrap().keys().cloned().collect::<Vec<_>>());
            }
        }
        checked += 1;
    })
    .unwrap();
    let hops = f.plan.hops().len() as u64;
    let flight_s: f64 = f.hops.iter().map(|h| h.flight_time_s).sum();
    let poses = (flight_s / 0.04).ceil() as u64 + 1;
    let contacts: u64 = f.open.contacts.iter().map(|c| c.len() as u64).sum();
    let expected: BTreeMap<&str, u64> = [
        ("/scene", 1 + 2 * hops),
        ("/tf", 1 + poses),
        ("/saltus/plan", 1),
        ("/saltus/hop", hops),
        ("/saltus/montecarlo/landing", contacts),
        ("/saltus/montecarlo/hop", hops),
        ("/saltus/montecarlo/reliability", RELIABILITY.len() as u64),
    ]
    .into_iter()
    .collect();
    assert_eq!(summary.channels.len(), TOPICS.len());
    for (topic, name) in TOPICS {
        let c = &summary.channels[topic];
        assert_eq!(c.schema, name);
        assert_eq!(
            (c.schema_encoding.as_str(), c.message_encoding.as_str()),
            ("jsonschema", "json")
        );
        assert_eq!(c.messages, expected[topic], "{topic}");
        assert_eq!(c.summary_messages, c.messages, "{topic}: statistics");
    }
    assert_eq!(checked, expected.values().sum::<u64>());
    assert_eq!(summary.compressions, ["zstd"]);
    assert!(summary.chunk_indexes >= 1);
    assert!(summary.log_time_ordered);
    // Every entity carries every field of foxglove.SceneEntity, in Foxglove's order.
    let all: Vec<String> = [
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ]
    .map(str::to_owned)
    .to_vec();
    let mut sorted = all.clone();
    sorted.sort();
    assert_eq!(entity_keys.into_iter().collect::<Vec<_>>(), [sorted]);
}

#[test]
fn mcap_bytes_are_reproducible_and_messages_keep_sim_time() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    f.mcap(true, &a).unwrap();
    f.mcap(true, &b).unwrap();
    // The data section (every message, chunked and compressed) is the same bytes; the mcap
    // crate lists the summary's channels in hash order, so only its content is compared.
    let data_section = |p: &Path| {
        let bytes = std::fs::read(p).unwrap();
        let start = mcap::read::footer(&bytes).unwrap().summary_start as usize;
        bytes[..start].to_vec()
    };
    assert!(data_section(&a) == data_section(&b), "the same data section twice");
    let summary = |p: &Path| inspect::mcap(p, |_, _, _, _| {}).unwrap();
    assert_eq!(summary(&a), summary(&b));
    let flight_s: f64 = f.hops.iter().map(|h| h.flight_time_s).sum();
    let epoch = saltus_record::DEFAULT_EPOCH_UNIX_NS;
    let scenario_default = saltus_format::scenario::DEFAULT_EPOCH;
    assert_eq!(saltus_format::scenario::parse_epoch(scenario_default).unwrap(), epoch);
    let (mut first, mut last_tf) = (u64::MAX, 0);
    inspect::mcap(&a, |topic, _, data, log_time| {
        first = first.min(log_time);
        let msg: serde_json::Value = serde_json::from_slice(data).unwrap();
        if topic == "/tf" {
            let t = msg["timestamp"]["sec"].as_u64().unwrap() * 1_000_000_000
                + msg["timestamp"]["nsec"].as_u64().unwrap();
            assert_eq!(t, log_time, "the stamp is the log time");
            last_tf = last_tf.max(log_time);
        }
    })
    .unwrap();
    // The clock starts at the mission's epoch, not 1970, and runs on sim_time from there.
    assert_eq!(first, epoch);
    assert_eq!(last_tf - epoch, (flight_s * 1e9).round() as u64);
}

#[test]
fn a_failed_write_leaves_nothing_behind() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/x.mcap");
    assert!(f.mcap(false, &missing).is_err());
    let missing = dir.path().join("no/such/dir/x.rrd");
    assert!(f.rrd(false, &missing).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // Over an existing file: replaced whole.
    let path = dir.path().join("x.mcap");
    std::fs::write(&path, b"old").unwrap();
    f.mcap(false, &path).unwrap();
    assert!(inspect::mcap(&path, |_, _, _, _| {}).is_ok());
    no_partial_files(dir.path());
}

/// The mission frame is the world shifted to s's (x, y); the cone fans leave the take-off
/// points upward and forward (Mars cones: 60 to 90 deg above the slope), and the landing fans
/// point back up against the arrival (60 to 90 deg below the slope, reversed), 2 m long.
#[test]
fn mcap_geometry_is_in_the_mission_frame() {
    let f = fixture();
    let (_dir, path) = written("waves.mcap", |p| f.mcap(false, p));
    let s = f.slice.start;
    let (mut plan, mut cones) = (None, None);
    inspect::mcap(&path, |topic, _, data, _| {
        let msg: serde_json::Value = serde_json::from_slice(data).unwrap();
        if topic == "/saltus/plan" {
            plan = Some(msg);
        } else if topic == "/scene" {
            for e in msg["entities"].as_array().unwrap() {
                if e["id"] == "plan/cones" {
                    cones = Some(e.clone());
                }
            }
        }
    })
    .unwrap();
    let (plan, cones) = (plan.unwrap(), cones.unwrap());
    let v = |p: &serde_json::Value| ["x", "y", "z"].map(|k| p[k].as_f64().unwrap());
    let origin = v(&plan["origin_m"]);
    assert!((0..3).all(|i| (origin[i] - [s[0], s[1], 0.0][i]).abs() < 1e-9), "{origin:?}");
    let start = v(&plan["start_m"]);
    assert!(start[0].abs() < 1e-9 && start[1].abs() < 1e-9, "{start:?}");
    let takeoffs: Vec<[f64; 3]> =
        f.hops.iter().map(|h| [h.takeoff[0] - s[0], h.takeoff[1] - s[1], h.takeoff[2]]).collect();
    let heading = f.slice.heading_rad;
    let rays = |k: usize| -> Vec<([f64; 3], [f64; 3])> {
        let pts: Vec<[f64; 3]> =
            cones["lines"][k]["points"].as_array().unwrap().iter().map(v).collect();
        pts.chunks(2).map(|c| (c[0], c[1])).collect()
    };
    let angle_above_slope = |(p, q): ([f64; 3], [f64; 3])| {
        let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let along = d[0] * heading.cos() + d[1] * heading.sin();
        let across = -d[0] * heading.sin() + d[1] * heading.cos();
        assert!(across.abs() < 1e-9, "a fan lies in the vertical plane of the slice");
        assert!(((along.hypot(d[2])) - 2.0).abs() < 1e-9, "rays are 2 m long");
        d[2].atan2(along).to_degrees()
    };
    let steepest_slope_deg = 15.0;
    for ray in rays(0) {
        assert!(takeoffs.iter().any(|t| (0..3).all(|i| (t[i] - ray.0[i]).abs() < 1e-9)));
        let a = angle_above_slope(ray);
        assert!((60.0 - steepest_slope_deg..=90.0 + steepest_slope_deg).contains(&a), "{a}");
    }
    for ray in rays(1) {
        // Reversed arrival directions of [-90, -60] deg about the slope: up and backward.
        let a = angle_above_slope(ray);
        assert!((90.0 - steepest_slope_deg..=120.0 + steepest_slope_deg).contains(&a), "{a}");
    }
}

/// An infeasible plan and a replay of zero runs still record whole: terrain, chain, ends.
#[test]
fn infeasible_plans_and_empty_replays_record() {
    for (rule, feasible) in [(backward_takeoffs(), false), (RuleSet::paper_mars(), true)] {
        let f = fixture_with(rule, 0);
        assert_eq!(f.plan.is_feasible(), feasible);
        let dir = tempfile::tempdir().unwrap();
        let (rrd, mcap) = (dir.path().join("x.rrd"), dir.path().join("x.mcap"));
        let replay = f.plan.is_feasible();
        f.rrd(replay, &rrd).unwrap();
        f.mcap(replay, &mcap).unwrap();
        let got = inspect::rrd(&rrd).unwrap();
        for e in ["/mission/terrain", "/mission/chain", "/mission/ends"] {
            assert_eq!(got.rows.get(e), Some(&1), "{e}");
        }
        let validators = validators();
        let summary = inspect::mcap(&mcap, |topic, _, data, _| {
            let msg: serde_json::Value = serde_json::from_slice(data).unwrap();
            assert!(validators[topic].1.is_valid(&msg), "{topic}: {msg}");
        })
        .unwrap();
        assert_eq!(summary.channels["/saltus/plan"].messages, 1);
        assert_eq!(summary.channels["/saltus/hop"].messages, f.plan.hops().len() as u64);
    }
}

#[test]
fn bad_options_are_errors() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    for options in [
        RecordOptions { pose_step_s: 0.0, ..RecordOptions::default() },
        RecordOptions { pose_step_s: f64::NAN, ..RecordOptions::default() },
        RecordOptions { arc_samples: 0, ..RecordOptions::default() },
    ] {
        // Refused before either file is begun.
        let Err(e) = Recording::new(&f.mission(true), &options) else { panic!("{options:?}") };
        assert!(e.to_string().contains("recording option"), "{e}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
