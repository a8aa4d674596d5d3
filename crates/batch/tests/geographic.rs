//! A batch on a geographic PDS4 product: loaded whole and shared, each mission's line what
//! `saltus plan` plans (which reads only the product's rows under the corridor).

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use saltus_batch::{Batch, BatchTerrain, Status, run_one};

/// Mars' radius, m.
const R: f64 = 3_396_190.0;

/// A PDS4 label of a `cols` x `rows` float32 image `img` in longitude and latitude from the
/// north-west corner (`west`, `north`) deg, every `step` deg, on the sphere of `radius_m`.
fn label(
    img: &str,
    (cols, rows): (usize, usize),
    (west, north): (f64, f64),
    step: f64,
    radius_m: f64,
) -> String {
    let el = |name: &str, body: &str| format!("<{name}>{body}</{name}>");
    let deg = |name: &str, v: f64| format!("<cart:{name} unit=\"deg\">{v:?}</cart:{name}>");
    let bounds = deg("west_bounding_coordinate", west) + &deg("north_bounding_coordinate", north);
    let geographic = deg("latitude_resolution", step) + &deg("longitude_resolution", step);
    let model = format!("<cart:a_axis_radius unit=\"m\">{radius_m:?}</cart:a_axis_radius>")
        + &el("cart:longitude_direction", "Positive East");
    let system = el("cart:Geographic", &geographic) + &el("cart:Geodetic_Model", &model);
    let cartography = el("cart:Spatial_Domain", &el("cart:Bounding_Coordinates", &bounds))
        + &el(
            "cart:Spatial_Reference_Information",
            &el("cart:Horizontal_Coordinate_System_Definition", &system),
        );
    let axis = |name: &str, n: usize, k: usize| {
        el(
            "Axis_Array",
            &(el("axis_name", name)
                + &el("elements", &n.to_string())
                + &el("sequence_number", &k.to_string())),
        )
    };
    let array = el("offset", "0")
        + &el("axes", "2")
        + &el("axis_index_order", "Last Index Fastest")
        + &el("Element_Array", &el("data_type", "IEEE754LSBSingle"))
        + &axis("Line", rows, 1)
        + &axis("Sample", cols, 2);
    let area = el("File", &el("file_name", img)) + &el("Array_2D_Image", &array);
    let body = el("Identification_Area", &el("logical_identifier", "urn:nasa:pds:test:geo"))
        + &el("Observation_Area", &el("Discipline_Area", &el("cart:Cartography", &cartography)))
        + &el("File_Area_Observational", &area);
    format!(
        "<?xml version=\"1.0\"?><Product_Observational xmlns=\"http://pds.nasa.gov/pds4/pds/v1\" \
         xmlns:cart=\"http://pds.nasa.gov/pds4/cart/v1\">{body}</Product_Observational>"
    )
}

#[test]
fn a_batch_on_a_geographic_pds4_product_plans_each_mission_as_saltus_plan() {
    let dir = tempfile::tempdir().unwrap();
    // 400 x 400 samples 1 m apart at Jezero, hills a few metres high.
    let (n, step, west, north) = (400, (1.0 / R).to_degrees(), 77.4, 18.45);
    let z = |c: usize, r: usize| {
        let (x, y) = (c as f64, r as f64);
        (-2500.0 + 2.0 * (x / 23.0).sin() * (y / 31.0).cos() + 0.8 * (x / 7.0 + y / 11.0).sin())
            as f32
    };
    let bytes: Vec<u8> = (0..n * n).flat_map(|i| z(i % n, i / n).to_le_bytes()).collect();
    std::fs::write(dir.path().join("geo.img"), bytes).unwrap();
    std::fs::write(dir.path().join("geo.xml"), label("geo.img", (n, n), (west, north), step, R))
        .unwrap();
    let root = saltus_testkit::repo_root().display().to_string();
    let manifest = dir.path().join("m.toml");
    std::fs::write(
        &manifest,
        format!(
            "scenario = \"{root}/configs/demo.toml\"\n\
             terrain = [{{ id = \"geo\", path = \"geo.xml\" }}]\n\
             generate = [{{ terrain = \"geo\", count = 12, seed = 2, min_distance = 20.0, \
             max_distance = 80.0 }}]\n"
        ),
    )
    .unwrap();
    let batch = Batch::load(&manifest).unwrap();
    assert!(matches!(batch.terrains[0], BatchTerrain::Geographic(_)));
    let mut feasible = 0;
    for m in batch.missions().iter().map(|m| m.unwrap()) {
        let line = run_one(&batch, &m, None);
        let mut s = batch.manifest.scenario.clone();
        (s.start, s.goal, s.terrain) = (m.start, m.goal, batch.manifest.terrains[0].path.clone());
        let mission = saltus_mission::Mission::prepare(s).unwrap();
        let frame = line.frame.as_ref().unwrap();
        let geo = mission.geographic.unwrap();
        assert_eq!(frame, &saltus_format::plan::FrameFile::local_enu(&geo.frame), "{}", m.id);
        let plan = mission.plan(false).unwrap();
        if plan.is_feasible() {
            feasible += 1;
            assert_eq!(line.status, Status::Feasible, "{line:?}");
            assert_eq!(line.hop_count, Some(plan.hops().len()), "{}", m.id);
            assert_eq!(line.total_takeoff_speed, Some(plan.total_takeoff_speed()), "{}", m.id);
            assert_eq!(line.points_per_segment, Some(plan.points_per_segment), "{}", m.id);
        } else {
            assert_eq!(line.status, Status::Infeasible, "{line:?}");
        }
        let d = line.distance_m();
        assert!((20.0 - 1e-6..=80.0 + 1e-6).contains(&d), "{}: {d} m", m.id);
    }
    assert!(feasible >= 6, "{feasible} feasible of 12");
}

/// The ground of a ring all round a 2 km body at column `j` (from 0 deg east, 8 a degree) and
/// line `l` (from latitude 4 deg, 8 a degree), m.
fn ring_height(j: usize, l: usize) -> f32 {
    let (a, b) = (std::f64::consts::TAU * j as f64 / 24.0, std::f64::consts::TAU * l as f64 / 40.0);
    (1.5 * a.sin() * b.cos() + 0.3 * (3.0 * a).cos()) as f32
}

#[test]
fn a_batch_plans_missions_across_the_seam_of_a_dem_all_round_the_body_as_on_it_rotated() {
    // The ring as two PDS4 products, from 0 deg (its seam at 0/360) and from 180 deg (seam at
    // 180/540): 2880 x 64 samples at the centres of 0.125 deg cells, latitude 4 to -4 deg.
    let dir = tempfile::tempdir().unwrap();
    let (cols, rows, step, body_m) = (2880, 64, 0.125, 2000.0);
    for (name, west) in [("from0", 0.0), ("from180", 180.0)] {
        let shift = (west / step) as usize;
        let bytes: Vec<u8> = (0..rows)
            .flat_map(|l| (0..cols).map(move |i| ring_height((i + shift) % cols, l)))
            .flat_map(f32::to_le_bytes)
            .collect();
        let img = format!("{name}.img");
        std::fs::write(dir.path().join(&img), bytes).unwrap();
        let xml = label(&img, (cols, rows), (west, 4.0), step, body_m);
        std::fs::write(dir.path().join(format!("{name}.xml")), xml).unwrap();
    }
    let at = |j: usize, l: usize| {
        [
            (j as f64 + 0.5) * step % 360.0,
            4.0 - (l as f64 + 0.5) * step,
            f64::from(ring_height(j, l)),
        ]
    };
    // Eastward and westward across 0 deg, along the seam's column and obliquely.
    let ends = [(at(2875, 31), at(6, 31)), (at(3, 30), at(2874, 33)), (at(2877, 29), at(2, 33))];
    let mut manifest = format!(
        "scenario = \"{}/configs/demo.toml\"\n\
         terrain = [{{ id = \"from0\", path = \"from0.xml\" }}, \
         {{ id = \"from180\", path = \"from180.xml\" }}]\n",
        saltus_testkit::repo_root().display()
    );
    // Each mission again with its goal 50 m above the ground: a line that fails once its
    // ends are on the DEM.
    let high = |(s, g): ([f64; 3], [f64; 3])| (s, [g[0], g[1], g[2] + 50.0]);
    for terrain in ["from0", "from180"] {
        let missions = ends.iter().map(|e| ("", *e)).chain(ends.map(|e| ("-high", high(e))));
        for (k, (kind, (s, g))) in missions.enumerate() {
            manifest += &format!(
                "[[mission]]\nid = \"{terrain}-{}{kind}\"\nterrain = \"{terrain}\"\n\
                 start = {s:?}\ngoal = {g:?}\n",
                k % ends.len()
            );
        }
    }
    let path = dir.path().join("m.toml");
    std::fs::write(&path, manifest).unwrap();
    let batch = Batch::load(&path).unwrap();
    let lines: Vec<_> =
        batch.missions().iter().map(|m| run_one(&batch, &m.unwrap(), None)).collect();
    let (seam, rotated) = lines.split_at(2 * ends.len());
    // A failed line's frame is the frame of the same mission where it does not fail: about
    // its ends in the DEM's longitudes (the western 360 deg east across the seam; a goal at
    // 0.4375 deg on the DEM from 180 deg at 360.4375).
    for lines in [seam, rotated] {
        let (planned, failed) = lines.split_at(ends.len());
        for (line, high) in planned.iter().zip(failed) {
            assert_eq!(high.status, Status::Error, "{high:?}");
            assert!(high.reason.as_ref().unwrap().contains("off the surface"), "{high:?}");
            assert_eq!(high.frame, line.frame, "{}", high.id);
        }
    }
    for ((line, other), (s, g)) in seam.iter().zip(rotated).zip(ends) {
        assert_eq!(line.status, Status::Feasible, "{line:?}");
        assert_eq!(line.frame, other.frame, "{}", line.id);
        assert_eq!(line.hop_count, other.hop_count, "{}", line.id);
        assert_eq!(line.total_takeoff_speed, other.total_takeoff_speed, "{}", line.id);
        assert_eq!(line.points_per_segment, other.points_per_segment, "{}", line.id);
        // What `saltus plan` plans, reading the two pieces of the corridor from the product.
        let mut scenario = batch.manifest.scenario.clone();
        (scenario.start, scenario.goal) = (s, g);
        scenario.terrain = dir.path().join("from0.xml");
        let mission = saltus_mission::Mission::prepare(scenario).unwrap();
        let plan = mission.plan(false).unwrap();
        assert_eq!(line.total_takeoff_speed, Some(plan.total_takeoff_speed()), "{}", line.id);
        let frame = saltus_format::plan::FrameFile::local_enu(&mission.geographic.unwrap().frame);
        assert_eq!(line.frame.as_ref(), Some(&frame), "{}", line.id);
        let d = line.distance_m();
        assert!((20.0..60.0).contains(&d), "{}: {d} m, the short way", line.id);
    }
}
