//! Geographic DEMs: a GeoTIFF in longitude and latitude planned in a local east-north-up frame.

use saltus_testkit::TiffField;
use serde_json::Value;

use crate::terrain::{close, close3, num, refused, scenario, tiff_tagged, xyz};
use crate::util::Dir;

/// Mars' radius, m (the IAU 2000 sphere).
const R: f64 = 3_396_190.0;
/// The north-west sample, deg.
const LON0: f64 = 137.4;
const LAT0: f64 = -4.6;
/// Samples per side.
const N: u32 = 300;

/// One sample every metre of latitude, deg.
fn step() -> f64 {
    (1.0 / R).to_degrees()
}

/// The surface: a 5 % slope rising eastward from `LON0`, m above the sphere.
fn height(lon: f64, lat: f64) -> f64 {
    0.05 * R * lat.to_radians().cos() * (lon - LON0).to_radians()
}

/// A geographic DEM to write: `size` (columns, rows) samples from the north-west one at
/// (longitude, latitude) `first`, deg, every `spacing` (longitude, latitude) deg, tied
/// PixelIsArea or (`point`) PixelIsPoint, heights `z(lon, lat)` m.
struct GeoDem<'a> {
    size: (u32, u32),
    first: (f64, f64),
    spacing: (f64, f64),
    point: bool,
    z: &'a dyn Fn(f64, f64) -> f64,
}

/// The GeoTIFF of `d` with GeoKeys `keys` (after the model type, the raster type and a
/// user-defined GeographicTypeGeoKey) and GeoDoubleParams `doubles`.
fn geo_tiff(d: &GeoDem, keys: &[u16], doubles: &[f64]) -> Vec<u8> {
    let ((lon0, lat0), (sx, sy)) = (d.first, d.spacing);
    let mut dir: Vec<u16> = vec![1, 1, 0, 3 + (keys.len() / 4) as u16];
    dir.extend([1024, 0, 1, 2, 1025, 0, 1, if d.point { 2 } else { 1 }, 2048, 0, 1, 32767]);
    dir.extend_from_slice(keys);
    let shorts: TiffField =
        (3, dir.len() as u32, dir.iter().flat_map(|v| v.to_le_bytes()).collect());
    let mut extra = vec![(34735, shorts)];
    if !doubles.is_empty() {
        let bytes = doubles.iter().flat_map(|v| v.to_le_bytes()).collect();
        extra.push((34736, (12, doubles.len() as u32, bytes)));
    }
    let value = |c: u32, r: u32| (d.z)(lon0 + f64::from(c) * sx, lat0 - f64::from(r) * sy) as f32;
    let half = if d.point { 0.0 } else { 0.5 };
    let tie = [0.0, 0.0, 0.0, lon0 - half * sx, lat0 + half * sy, 0.0];
    tiff_tagged(d.size.0, d.size.1, 1, value, (&[sx, sy, 0.0], &tie), &extra)
}

/// A geographic GeoTIFF of the surface, PixelIsArea, with GeoKeys `keys` and GeoDoubleParams
/// `doubles` (as [`geo_tiff`]).
fn geographic_tiff(keys: &[u16], doubles: &[f64]) -> Vec<u8> {
    geographic_tiff_of(&height, keys, doubles)
}

/// [`geographic_tiff`] of the surface `z(lon, lat)` m.
fn geographic_tiff_of(z: &dyn Fn(f64, f64) -> f64, keys: &[u16], doubles: &[f64]) -> Vec<u8> {
    let dem =
        GeoDem { size: (N, N), first: (LON0, LAT0), spacing: (step(), step()), point: false, z };
    geo_tiff(&dem, keys, doubles)
}

/// The geographic GeoTIFF of the surface with Mars' radius, as `mars-geo.tif` in `dir`.
fn mars_geo(dir: &Dir) {
    let tif = dir.file("mars-geo.tif");
    std::fs::write(tif, geographic_tiff(&[2057, 34736, 1, 0], &[R])).unwrap();
}

/// [`mars_geo`] in `dir`, and a scenario `name` on `terrain` from s to g, 30 m east and 25 m
/// north in the DEM's own coordinates: s and g.
fn mars_geo_mission(dir: &Dir, name: &str, terrain: &str) -> ([f64; 3], [f64; 3]) {
    mars_geo(dir);
    let (s, g) = (on_dem(100.25, 150.5), on_dem(130.25, 125.5));
    dir.write(name, &scenario(terrain, s, g, ""));
    (s, g)
}

/// A point of the DEM, [lon deg, lat deg, h m], at (column, row) fractions of samples.
fn on_dem(c: f64, r: f64) -> [f64; 3] {
    let (lon, lat) = (LON0 + c * step(), LAT0 - r * step());
    [lon, lat, height(lon, lat)]
}

/// [lon deg, lat deg, h m] in the ENU frame about (lon0, lat0) deg on the sphere of `r_m`,
/// written here independently of saltus.
fn enu(p: [f64; 3], (lon0, lat0): (f64, f64), r_m: f64) -> [f64; 3] {
    let n = |lon: f64, lat: f64| {
        let (lon, lat) = (lon.to_radians(), lat.to_radians());
        [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()]
    };
    let (q, o) = (n(p[0], p[1]), n(lon0, lat0));
    let d: Vec<f64> = (0..3).map(|k| (r_m + p[2]) * q[k] - r_m * o[k]).collect();
    let (so, co) = lon0.to_radians().sin_cos();
    let (sa, ca) = lat0.to_radians().sin_cos();
    let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
    [dot([-so, co, 0.0]), dot([-sa * co, -sa * so, ca]), dot(o)]
}

/// The great-circle distance between two [lon, lat, ...] points in degrees on the sphere of R.
fn arc_m(a: [f64; 3], b: [f64; 3]) -> f64 {
    arc_on_m(a, b, R)
}

/// [`arc_m`] on the sphere of `radius_m`.
fn arc_on_m(a: [f64; 3], b: [f64; 3], radius_m: f64) -> f64 {
    let (la, lb) = (a[1].to_radians(), b[1].to_radians());
    let hav = ((lb - la) / 2.0).sin().powi(2)
        + la.cos() * lb.cos() * ((b[0] - a[0]).to_radians() / 2.0).sin().powi(2);
    2.0 * radius_m * hav.sqrt().asin()
}

#[test]
fn a_mission_on_a_geographic_geotiff_is_planned_in_a_local_enu_frame() {
    let dir = Dir::new();
    let (s, g) = mars_geo_mission(&dir, "geo.toml", "mars-geo.tif");
    let run = dir.run(&["plan", "geo.toml", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["feasible"], true, "{plan}");

    // The frame: local ENU about the midpoint of s and g on the sphere.
    let frame = &plan["frame"];
    assert_eq!(frame["kind"], "local ENU", "{frame}");
    close(num(&frame["body_radius_m"]), R, 0.0, "the radius of the file");
    close(num(&frame["origin_height_m"]), 0.0, 0.0, "the origin on the sphere");
    let origin = (num(&frame["origin_lon_deg"]), num(&frame["origin_lat_deg"]));
    close(origin.0, (s[0] + g[0]) / 2.0, 1e-9, "origin longitude");
    close(origin.1, (s[1] + g[1]) / 2.0, 1e-9, "origin latitude");

    // The slice says the terrain was geographic and gives s and g in both frames.
    let slice = &plan["slice"];
    assert_eq!(slice["terrain_coordinates"], "geographic", "{slice}");
    close3(xyz(&slice["start_geographic"]), s, 0.0, "start as given");
    close3(xyz(&slice["goal_geographic"]), g, 0.0, "goal as given");
    close3(xyz(&slice["start_3d"]), enu(s, origin, R), 1e-6, "start in ENU");
    close3(xyz(&slice["goal_3d"]), enu(g, origin, R), 1e-6, "goal in ENU");
    // The horizontal length in ENU is the arc on the sphere at the ends' mean height, R + 5.7
    // m (the 1.5 m rise along verticals tilted by 6e-6 rad from z changes it by 2e-7).
    let arc = arc_m(s, g) * (R + (s[2] + g[2]) / 2.0) / R;
    close(num(&slice["length_m"]), arc, 1e-6 * arc, "s-g length");
    close(num(&slice["start_offset_m"]), 0.0, 1e-6, "s on the surface");

    // Every hop's points in both frames, on the surface, from s to g.
    let hops = plan["hops"].as_array().unwrap();
    assert!(hops.len() >= 2, "{plan}");
    for (n, h) in hops.iter().enumerate() {
        for which in ["takeoff", "landing", "apex"] {
            let (p3, geo) =
                (xyz(&h[format!("{which}_3d")]), xyz(&h[format!("{which}_geographic")]));
            close3(enu(geo, origin, R), p3, 1e-6, &format!("hop {n} {which}: the two frames"));
            if which != "apex" {
                close(geo[2], height(geo[0], geo[1]), 1e-4, &format!("hop {n} {which} height"));
            }
        }
        let apex = xyz(&h["apex_geographic"]);
        assert!(apex[2] > xyz(&h["takeoff_geographic"])[2], "hop {n} rises");
    }
    let first = xyz(&hops[0]["takeoff_geographic"]);
    let last = xyz(&hops[hops.len() - 1]["landing_geographic"]);
    close3(first, s, 1e-6, "the first hop takes off at s");
    close3(last, g, 1e-6, "the last hop lands at g");

    // `saltus slice` cuts the same chain.
    let chain = sliced(&dir, "mars-geo.tif", (s, g), "geo.toml");
    assert_eq!(chain["vertices"], plan["chain"]["vertices"]);
}

/// The chain JSON `saltus slice` writes of `terrain` from s to g (`ends`, [lon deg, lat deg,
/// h m]) with the scenario `config`.
fn sliced(dir: &Dir, terrain: &str, (s, g): ([f64; 3], [f64; 3]), config: &str) -> Value {
    let point = |p: [f64; 3]| format!("{},{},{}", p[0], p[1], p[2]);
    let (s, g) = (point(s), point(g));
    let args = ["slice", "--terrain", terrain, "--start", &s, "--goal", &g, "--config", config];
    let run = dir.run(&[&args[..], &["--out", "chain.json"]].concat());
    assert_eq!(run.code, 0, "{}", run.stderr);
    serde_json::from_str(&std::fs::read_to_string(dir.file("chain.json")).unwrap()).unwrap()
}

#[test]
fn a_geographic_dem_without_a_radius_or_a_goal_off_it_is_refused_in_degrees() {
    let dir = Dir::new();
    let (s, g) = (on_dem(100.0, 150.0), on_dem(130.0, 125.0));
    let no_radius = dir.write("no-radius.tif", "");
    std::fs::write(&no_radius, geographic_tiff(&[], &[])).unwrap();
    dir.write("a.toml", &scenario("no-radius.tif", s, g, ""));
    refused(
        &dir.run(&["plan", "a.toml"]),
        "no radius",
        &["no-radius.tif", "GeogSemiMajorAxisGeoKey (2057) is missing"],
    );
    let good = dir.write("good.tif", "");
    std::fs::write(&good, geographic_tiff(&[2057, 34736, 1, 0], &[R])).unwrap();
    // 20 m past the DEM's eastern edge.
    let off = on_dem(f64::from(N) + 19.0, 125.0);
    dir.write("b.toml", &scenario("good.tif", s, off, ""));
    refused(
        &dir.run(&["plan", "b.toml"]),
        "goal off the DEM",
        &[
            "the goal (longitude 137.40",
            "is outside the terrain, which spans longitude from 137.4 to",
            "latitude from -4.60",
        ],
    );
}

/// The lines of a results file, sorted by id, each without its wall time.
fn result_lines(dir: &Dir, name: &str) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.file(name)).unwrap();
    let mut lines: Vec<Value> = text
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("time_s");
            v
        })
        .collect();
    lines.sort_by_key(|l| l["id"].as_str().unwrap().to_owned());
    lines
}

#[test]
fn a_batch_on_a_geographic_geotiff_gives_each_mission_the_plan_of_saltus_plan() {
    let dir = Dir::new();
    let (s, g) = mars_geo_mission(&dir, "defaults.toml", "unused.tif");
    let point = |p: [f64; 3]| format!("[{:?}, {:?}, {:?}]", p[0], p[1], p[2]);
    dir.write(
        "m.toml",
        &format!(
            "scenario = \"defaults.toml\"\n\
             terrain = [{{ id = \"geo\", path = \"mars-geo.tif\" }}]\n\
             mission = [{{ id = \"a\", terrain = \"geo\", start = {}, goal = {} }},\n\
             {{ id = \"off\", terrain = \"geo\", start = {}, goal = {} }}]\n\
             generate = [{{ terrain = \"geo\", count = 8, seed = 11, min_distance = 15.0, \
             max_distance = 40.0 }}]\n",
            point(s),
            point(g),
            point(s),
            point(on_dem(f64::from(N) + 19.0, 125.0)),
        ),
    );
    let (mut runs, mut summary) = (Vec::new(), String::new());
    for (out, extra) in [
        ("whole.jsonl", &["--jobs", "2"][..]),
        ("one-job.jsonl", &["--jobs", "1"][..]),
        ("corridors.jsonl", &["--corridors"][..]),
    ] {
        let run = dir.run(&[&["batch", "m.toml", "--out", out][..], extra].concat());
        assert_eq!(run.code, 0, "{out}: {}", run.stderr);
        runs.push(result_lines(&dir, out));
        summary = run.stdout;
    }
    // The same lines, byte for byte, whatever the jobs, and read by corridors.
    assert_eq!(runs[0], runs[1], "--jobs 1");
    assert_eq!(runs[0], runs[2], "--corridors");
    let lines = &runs[0];
    assert_eq!(lines.len(), 10);
    let off = lines.iter().find(|l| l["id"] == "off").unwrap();
    assert_eq!(off["status"], "error", "{off}");
    assert!(off["reason"].as_str().unwrap().contains("outside the terrain"), "{off}");

    let mut feasible = 0;
    for l in lines.iter().filter(|l| l["id"] != "off") {
        let frame = &l["frame"];
        assert_eq!(frame["kind"], "local ENU", "{l}");
        close(num(&frame["body_radius_m"]), R, 0.0, "the radius of the file");
        let (a, b) = (xyz(&l["start"]), xyz(&l["goal"]));
        if l["id"] != "a" {
            // Drawn in degrees on the DEM, 15 to 40 m apart along the sphere.
            let d = arc_m(a, b);
            assert!((15.0 - 1e-6..=40.0 + 1e-6).contains(&d), "{d} m: {l}");
            for p in [a, b] {
                close(p[2], height(p[0], p[1]), 1e-6, "drawn on the surface");
            }
        }
        // `saltus plan` of the same mission: the same frame, hops, speeds and resolution.
        let name = format!("{}.toml", l["id"].as_str().unwrap());
        dir.write(&name, &scenario("mars-geo.tif", a, b, ""));
        let run = dir.run(&["plan", &name, "--json"]);
        let plan = run.json();
        assert_eq!(&plan["frame"], frame, "{l}");
        match l["status"].as_str().unwrap() {
            "feasible" => {
                feasible += 1;
                assert_eq!(run.code, 0, "{}", run.stderr);
                assert_eq!(plan["hop_count"], l["hop_count"], "{l}");
                assert_eq!(plan["total_takeoff_speed"], l["total_takeoff_speed"], "{l}");
                assert_eq!(plan["points_per_segment"], l["points_per_segment"], "{l}");
            }
            other => {
                assert_eq!(plan["feasible"], false, "{other}: {l} vs {plan}");
                assert_eq!(plan["reason"], l["reason"], "{l}");
            }
        }
    }
    assert!(feasible >= 5, "{feasible} feasible: {lines:?}");

    // The summary's distance bands are in metres along the surface, not degrees.
    assert!(summary.contains("25-50") && summary.contains("200-225"), "{summary}");
}

/// Mars' radius as GeogSemiMajorAxisGeoKey.
const RADIUS_KEY: [u16; 4] = [2057, 34736, 1, 0];

/// A DEM of Mars' sphere itself (every height 0), PixelIsPoint, as `name` in `dir` (see
/// [`GeoDem`] for the sizes).
fn sphere_tiff(dir: &Dir, name: &str, size: (u32, u32), first: (f64, f64), spacing: (f64, f64)) {
    let dem = GeoDem { size, first, spacing, point: true, z: &|_, _| 0.0 };
    std::fs::write(dir.file(name), geo_tiff(&dem, &RADIUS_KEY, &[R])).unwrap();
}

#[test]
#[expect(clippy::float_cmp, reason = "longitudes shifted by whole turns are exact")]
fn a_dem_across_the_antimeridian_plans_with_longitudes_given_either_way() {
    // 300 samples at 1 m from 179.9975 deg: the DEM spans 179.9975 to 180.0025 deg. A mission
    // to 180.0017 deg plans the same, to the bit, with its goal given as -179.9983 deg.
    let dir = Dir::new();
    let lon0 = 179.9975;
    let z = move |lon: f64, lat: f64| 0.05 * R * lat.to_radians().cos() * (lon - lon0).to_radians();
    let at = |first: f64, c: f64, r: f64| {
        let (lon, lat) = (first + c * step(), LAT0 - r * step());
        [lon, lat, z(lon - first + lon0, lat)]
    };
    let tif = |first: f64| {
        let ground = move |lon: f64, lat: f64| z(lon - first + lon0, lat);
        let size = (N, N);
        let dem = GeoDem {
            size,
            first: (first, LAT0),
            spacing: (step(), step()),
            point: false,
            z: &ground,
        };
        geo_tiff(&dem, &RADIUS_KEY, &[R])
    };
    std::fs::write(dir.file("east.tif"), tif(lon0)).unwrap();
    let (s, g) = (at(lon0, 100.25, 150.5), at(lon0, 250.25, 125.5));
    assert!(s[0] < 180.0 && g[0] > 180.0, "{s:?} {g:?}");
    let west = [g[0] - 360.0, g[1], g[2]];
    assert_eq!(west[0] + 360.0, g[0], "the shift is exact");
    let mut plans = Vec::new();
    for (name, goal) in [("as-written.toml", g), ("west.toml", west)] {
        dir.write(name, &scenario("east.tif", s, goal, ""));
        let run = dir.run(&["plan", name, "--json"]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        plans.push(run.json());
    }
    assert_eq!(plans[0]["feasible"], true, "{}", plans[0]);
    for key in ["frame", "hops", "chain", "total_takeoff_speed", "hop_count"] {
        assert_eq!(plans[0][key], plans[1][key], "{key}");
    }
    close(num(&plans[0]["frame"]["origin_lon_deg"]), 180.0, 2e-3, "the frame at 180 deg");
    // The goal as given, in the plan: west of -179.99 deg.
    assert_eq!(xyz(&plans[1]["slice"]["goal_geographic"]), west);

    // The same ground written from -180.0025 deg: a mission given east of 179.99 deg plans.
    let first = lon0 - 360.0;
    std::fs::write(dir.file("west.tif"), tif(first)).unwrap();
    let (s, g) = (at(first, 100.25, 150.5), at(first, 250.25, 125.5));
    let east = [s[0] + 360.0, s[1], s[2]];
    dir.write("east.toml", &scenario("west.tif", east, g, ""));
    let run = dir.run(&["plan", "east.toml", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let plan = run.json();
    assert_eq!(plan["hop_count"], plans[0]["hop_count"], "{plan}");
    let (a, b) = (num(&plan["total_takeoff_speed"]), num(&plans[0]["total_takeoff_speed"]));
    close(a, b, 1e-9 * b, "the same ground, written 360 deg apart");
}

#[test]
fn a_mission_the_long_way_round_a_dem_is_refused_naming_its_edge() {
    // 1 deg samples from 0 to 358 deg, one column short of a turn (not all round the body):
    // 357.5 -> 0.5 deg is 3 deg east across 0/360, where the DEM has no cell; within it, it
    // is 357 deg west.
    let dir = Dir::new();
    sphere_tiff(&dir, "ring.tif", (359, 3), (0.0, 0.0), (1.0, 1.0));
    dir.write("ring.toml", &scenario("ring.tif", [357.5, -1.0, 0.0], [0.5, -1.0, 0.0], ""));
    refused(
        &dir.run(&["plan", "ring.toml"]),
        "across the edge",
        &["ring.tif", "crosses the DEM's edge at longitude 358 deg", "longitude from 0 to 358 deg"],
    );
}

/// A 2 km body's radius, m: a turn of longitude is 12.6 km, so a DEM all round it is small.
const BODY_M: f64 = 2000.0;
/// The ring DEMs' spacing, deg (a binary fraction, so that their longitudes are exact), and
/// columns in one turn.
const RING_STEP: f64 = 0.125;
const RING_COLS: u32 = 2880;

/// The ground all round the 2 km body at the centre of cell (`lon`, `lat`) deg of a ring DEM,
/// by the cell's index from 0 deg east, m: the same sample however the DEM's longitudes run.
fn ring_ground(lon: f64, lat: f64) -> f64 {
    let j = (lon / RING_STEP - 0.5).round().rem_euclid(f64::from(RING_COLS));
    let (a, b) = (std::f64::consts::TAU * j / 24.0, std::f64::consts::TAU * lat / 5.0);
    1.5 * a.sin() * b.cos() + 0.3 * (3.0 * a).cos()
}

/// A PixelIsArea GeoTIFF of the ring, cells from longitude `west` deg and latitude 4 to -4
/// deg, as `name` in `dir`.
fn ring_tiff(dir: &Dir, name: &str, west: f64) {
    let half = 0.5 * RING_STEP;
    let dem = GeoDem {
        size: (RING_COLS, 64),
        first: (west + half, 4.0 - half),
        spacing: (RING_STEP, RING_STEP),
        point: false,
        z: &ring_ground,
    };
    std::fs::write(dir.file(name), geo_tiff(&dem, &RADIUS_KEY, &[BODY_M])).unwrap();
}

#[test]
fn a_mission_across_the_seam_of_a_dem_all_round_the_body_plans_as_on_the_dem_rotated() {
    // The ring from 0 deg (its seam at 0/360) and from 180 deg (at 180/540): a mission from
    // 359.4375 to 0.8125 deg is the same ground at the same longitudes on both, the goal
    // 360.8125 deg on the second.
    let dir = Dir::new();
    ring_tiff(&dir, "from0.tif", 0.0);
    ring_tiff(&dir, "from180.tif", 180.0);
    let at = |lon: f64, lat: f64| [lon, lat, f64::from(ring_ground(lon, lat) as f32)];
    let (s, g) = (at(359.4375, 0.0625), at(0.8125, -0.3125));
    let mut plans = Vec::new();
    for tif in ["from0.tif", "from180.tif"] {
        let name = format!("{tif}.toml");
        dir.write(&name, &scenario(tif, s, g, ""));
        let run = dir.run(&["plan", &name, "--json"]);
        assert_eq!(run.code, 0, "{tif}: {}", run.stderr);
        plans.push(run.json());
    }
    assert_eq!(plans[0]["feasible"], true, "{}", plans[0]);
    for plan in &mut plans {
        plan["slice"].as_object_mut().unwrap().remove("terrain");
    }
    for key in ["frame", "hops", "chain", "total_takeoff_speed", "hop_count", "slice"] {
        assert_eq!(plans[0][key], plans[1][key], "{key}");
    }
    close(num(&plans[0]["frame"]["origin_lon_deg"]), 360.125, 1e-4, "the frame past 360 deg");
    let arc = arc_on_m(s, g, BODY_M);
    assert!((40.0..60.0).contains(&arc), "{arc} m");
    // The slice is the frame's horizontal distance: on a 2 km body, 1e-4 of it short of the arc.
    close(num(&plans[0]["slice"]["length_m"]), arc, 2e-4 * arc, "the short way round");
    // `saltus slice` and `saltus run` take it the short way too.
    let chain = sliced(&dir, "from0.tif", (s, g), "from0.tif.toml");
    assert_eq!(chain["vertices"], plans[0]["chain"]["vertices"]);
    let run = dir.run(&["run", "from0.tif.toml", "--out", "mc", "--runs", "3"]);
    assert_eq!(run.code, 0, "{}", run.stderr);

    // A batch, the DEM loaded whole or read by corridors (two pieces a mission): each line
    // what `saltus plan` plans.
    let ends = [(s, g), (g, s), (at(0.1875, 1.0625), at(359.5625, 0.5625))];
    let missions: Vec<String> = ends
        .iter()
        .enumerate()
        .map(|(k, (a, b))| {
            format!("{{ id = \"m{k}\", terrain = \"ring\", start = {a:?}, goal = {b:?} }}")
        })
        .collect();
    dir.write(
        "m.toml",
        &format!(
            "scenario = \"from0.tif.toml\"\n\
             terrain = [{{ id = \"ring\", path = \"from0.tif\" }}]\n\
             mission = [{}]\n",
            missions.join(",\n")
        ),
    );
    let mut runs = Vec::new();
    for (out, extra) in [("whole.jsonl", None), ("corridors.jsonl", Some("--corridors"))] {
        let args: Vec<&str> = ["batch", "m.toml", "--out", out].into_iter().chain(extra).collect();
        let run = dir.run(&args);
        assert_eq!(run.code, 0, "{out}: {}", run.stderr);
        runs.push(result_lines(&dir, out));
    }
    assert_eq!(runs[0], runs[1], "--corridors");
    for (l, (a, b)) in runs[0].iter().zip(ends) {
        assert_eq!(l["status"], "feasible", "{l}");
        dir.write("one.toml", &scenario("from0.tif", a, b, ""));
        let plan = dir.run(&["plan", "one.toml", "--json"]).json();
        for key in ["frame", "hop_count", "total_takeoff_speed", "points_per_segment"] {
            assert_eq!(plan[key], l[key], "{key}: {l}");
        }
    }
}

#[test]
fn missions_within_their_length_of_the_pole_plan_on_every_longitude() {
    // A polar cap: latitude 90 down to 89.9961 deg every 1e-4 deg (6 m), longitude 0 to 360
    // deg every 0.5 deg, on the sphere. The corridors reach the pole and take every longitude;
    // "across" runs through the pole along the samples of longitudes 0 and 180 deg.
    let dir = Dir::new();
    sphere_tiff(&dir, "cap.tif", (721, 40), (0.0, 90.0), (0.5, 1e-4));
    plan_on_the_cap(
        &dir,
        &[
            ("across.toml", [0.0, 89.9995, 0.0], [180.0, 89.9995, 0.0]),
            ("round.toml", [10.0, 89.9992, 0.0], [200.0, 89.9996, 0.0]),
            ("by.toml", [350.0, 89.9993, 0.0], [80.0, 89.9990, 0.0]),
        ],
    );
}

/// Plans each (scenario name, s, g) on `cap.tif` in `dir`, a cap of the sphere from the north
/// pole to 89.996 deg: feasible, the slice the arc on the sphere, every hop on the cap.
fn plan_on_the_cap(dir: &Dir, missions: &[(&str, [f64; 3], [f64; 3])]) {
    for &(name, s, g) in missions {
        dir.write(name, &scenario("cap.tif", s, g, ""));
        let run = dir.run(&["plan", name, "--json"]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let plan = run.json();
        assert_eq!(plan["feasible"], true, "{name}: {plan}");
        // The slice is the arc on the sphere; every hop stays on the cap.
        let arc = arc_m(s, g);
        close(num(&plan["slice"]["length_m"]), arc, 1e-6 * arc, name);
        for h in plan["hops"].as_array().unwrap() {
            for which in ["takeoff_geographic", "landing_geographic"] {
                let p = xyz(&h[which]);
                assert!(p[1] <= 90.0 && p[1] > 89.996 && p[2].abs() < 1e-3, "{name}: {p:?}");
            }
        }
        let landed = xyz(&plan["hops"].as_array().unwrap().last().unwrap()["landing_geographic"]);
        close(arc_m(landed, g), 0.0, 1e-6, "the last hop lands at g");
    }
}

#[test]
fn a_polar_cap_of_cell_centres_closes_across_its_seam() {
    // The cap of the test above as the centres of 0.5 deg cells, longitude 0.25 to 359.75 deg
    // (PixelIsArea from 0 deg): the cell between 359.75 and 0.25 deg closes the ring, so a
    // mission across 0 deg beside the pole, or along it, plans.
    let dir = Dir::new();
    let dem = GeoDem {
        size: (720, 40),
        first: (0.25, 90.0),
        spacing: (0.5, 1e-4),
        point: false,
        z: &|_, _| 0.0,
    };
    std::fs::write(dir.file("cap.tif"), geo_tiff(&dem, &RADIUS_KEY, &[R])).unwrap();
    plan_on_the_cap(
        &dir,
        &[
            ("by.toml", [350.0, 89.9993, 0.0], [80.0, 89.9990, 0.0]),
            ("along.toml", [359.9, 89.9985, 0.0], [0.1, 89.9965, 0.0]),
        ],
    );
}

/// The surface with a wall 60 m high across columns 113 to 117 from row 100 to row 170: no hop
/// under the Mars rules rises over it.
fn walled_height(lon: f64, lat: f64) -> f64 {
    let (c, r) = ((lon - LON0) / step(), (LAT0 - lat) / step());
    let wall = (113.0..=117.0).contains(&c) && (100.0..=170.0).contains(&r);
    height(lon, lat) + if wall { 60.0 } else { 0.0 }
}

#[test]
fn a_route_on_a_geographic_dem_goes_around_a_wall_in_its_enu_frame() {
    let dir = Dir::new();
    let tif = geographic_tiff_of(&walled_height, &[2057, 34736, 1, 0], &[R]);
    std::fs::write(dir.file("walled-geo.tif"), tif).unwrap();
    let (s, g) = (on_dem(100.25, 150.5), on_dem(130.25, 125.5));
    let extra = "routing = \"waypoints\"\n";
    let table = "[waypoints]\nspacing_m = 8.0\n";
    dir.write("route.toml", &format!("{extra}{}", scenario("walled-geo.tif", s, g, table)));
    let line = dir.run(&["plan", "route.toml", "--routing", "line"]);
    assert_eq!(line.code, 1, "the wall blocks the line: {}", line.stdout);
    let run = dir.run(&["plan", "route.toml", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stdout);
    let r = run.json();
    assert_eq!(r["feasible"], true, "{r}");
    assert!(r["legs"].as_array().unwrap().len() >= 2, "a detour: {r}");
    let frame = &r["frame"];
    assert_eq!(frame["kind"], "local ENU", "{frame}");
    let origin = (num(&frame["origin_lon_deg"]), num(&frame["origin_lat_deg"]));
    // Every hop in both frames, on the surface and off the wall; from s to g.
    let hops = r["hops"].as_array().unwrap();
    for (n, h) in hops.iter().enumerate() {
        for which in ["takeoff", "landing"] {
            let (p3, geo) =
                (xyz(&h[format!("{which}_3d")]), xyz(&h[format!("{which}_geographic")]));
            close3(enu(geo, origin, R), p3, 1e-6, &format!("hop {n} {which}: the two frames"));
            close(geo[2], height(geo[0], geo[1]), 1e-3, &format!("hop {n} {which}: off the wall"));
        }
    }
    close3(xyz(&hops[0]["takeoff_geographic"]), s, 1e-6, "the first hop takes off at s");
    close3(xyz(&hops[hops.len() - 1]["landing_geographic"]), g, 1e-6, "the last lands at g");
    let replay = dir.run(&["run", "route.toml", "--runs", "3", "--no-recordings", "--out", "o"]);
    assert_eq!(replay.code, 0, "{}", replay.stderr);
    let mc = std::fs::read_to_string(dir.file("o").join("montecarlo.json")).unwrap();
    let mc: Value = serde_json::from_str(&mc).unwrap();
    assert_eq!(mc["open_loop"]["landings"].as_array().unwrap().len(), hops.len());
}
