//! Slices with known exact profiles, the exactness of the grid walk on random height fields,
//! precision at UTM-sized coordinates, symmetry in the heading, and errors as data.

#![allow(
    clippy::unwrap_used,
    clippy::float_cmp,
    reason = "a failing test should stop loudly; values passed through unchanged compare exactly"
)]

use proptest::prelude::*;
use saltus_slice::rules::{self, RuleSet, Rules};
use saltus_slice::{
    MissionEnd, Slice, SliceError, SliceTolerances, corridor, corridor_geographic, slice,
};
use saltus_terrain::{Grid, Mesh, Terrain};

fn grid(
    cols: usize,
    rows: usize,
    origin: (f64, f64),
    cell: f64,
    z: impl Fn(f64, f64) -> Option<f64>,
) -> Terrain {
    let heights = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .map(|(c, r)| z(origin.0 + c as f64 * cell, origin.1 - r as f64 * cell));
    let heights: Vec<Option<f64>> = heights.collect();
    Terrain::from_grid(Grid::new(cols, rows, origin, (cell, cell), heights).unwrap())
}

fn tol() -> SliceTolerances {
    SliceTolerances { merge_m: 1e-6, snap_m: 10.0, end_piece_m: 0.0 }
}

/// The chain interpolated at u.
fn chain_z(s: &Slice, u: f64) -> f64 {
    let v = &s.vertices;
    let i = v.partition_point(|p| p.x <= u).clamp(1, v.len() - 1);
    let (a, b) = (v[i - 1], v[i]);
    a.z + (u - a.x) * (b.z - a.z) / (b.x - a.x)
}

#[test]
fn a_plane_slices_flat() {
    let t = grid(20, 20, (0.0, 19.0), 1.0, |_, _| Some(3.5));
    let s = slice(&t, [1.2, 3.4, 3.5], [17.9, 15.1, 3.5], &tol()).unwrap();
    assert!(s.vertices.iter().all(|p| (p.z - 3.5).abs() < 1e-12));
    assert!(s.vertices.windows(2).all(|w| w[1].x > w[0].x));
    assert!((s.vertices.last().unwrap().x - s.length_m).abs() < 1e-12);
}

#[test]
fn a_ramp_slices_to_its_directional_slope() {
    let (a, b) = (0.3, -0.2);
    let t = grid(30, 30, (0.0, 29.0), 1.0, |x, y| Some(a * x + b * y + 7.0));
    let (s0, g0) = ([2.5, 3.1], [26.2, 21.7]);
    let z = |p: [f64; 2]| a * p[0] + b * p[1] + 7.0;
    let s = slice(&t, [s0[0], s0[1], z(s0)], [g0[0], g0[1], z(g0)], &tol()).unwrap();
    let slope = a * s.heading_rad.cos() + b * s.heading_rad.sin();
    for p in &s.vertices {
        assert!((p.z - (z(s0) + slope * p.x)).abs() < 1e-9, "{p:?}");
    }
    assert!(s.start_offset_m.abs() < 1e-9 && s.goal_offset_m.abs() < 1e-9);
}

proptest! {
    /// On any height field, the chain is the triangulated surface itself along the line:
    /// between its vertices it matches the surface at every sampled point.
    #[test]
    fn the_grid_walk_is_exact(
        cols in 3usize..12, rows in 3usize..12, cell in 0.3..3.0f64,
        seed in prop::collection::vec(-5.0..5.0f64, 144),
        a in (0.0..1.0f64, 0.0..1.0f64), b in (0.0..1.0f64, 0.0..1.0f64),
    ) {
        let t = grid(cols, rows, (10.0, 50.0), cell, |x, y| {
            let (c, r) = (((x - 10.0) / cell).round() as usize, ((50.0 - y) / cell).round() as usize);
            Some(seed[(r * 12 + c) % 144])
        });
        let Terrain::Grid(g) = &t else { unreachable!() };
        let span = |f: f64, n: usize| f * (n - 1) as f64 * cell;
        let s3 = [10.0 + span(a.0, cols), 50.0 - span(a.1, rows)];
        let g3 = [10.0 + span(b.0, cols), 50.0 - span(b.1, rows)];
        prop_assume!((s3[0] - g3[0]).hypot(s3[1] - g3[1]) > 1e-3);
        let zs = g.height_at(s3[0], s3[1]).unwrap();
        let zg = g.height_at(g3[0], g3[1]).unwrap();
        let s = slice(&t, [s3[0], s3[1], zs], [g3[0], g3[1], zg], &SliceTolerances { merge_m: 1e-9, snap_m: 1e-6, end_piece_m: 0.0 }).unwrap();
        for k in 0..=400 {
            let u = s.length_m * f64::from(k) / 400.0;
            let w = s.world(saltus_geom::Point2::new(u, 0.0));
            let surface = g.height_at(w[0], w[1]).unwrap();
            prop_assert!((chain_z(&s, u) - surface).abs() < 1e-7, "u {u}: chain {} surface {surface}", chain_z(&s, u));
        }
    }
}

#[test]
fn utm_sized_coordinates_slice_to_the_millimetre() {
    let bowl = |x: f64, y: f64| Some(0.01 * (x * x + y * y) - 3.0);
    let near = grid(60, 60, (-30.0, 30.0), 1.0, bowl);
    let (e, n) = (500_000.0, 4_000_000.0);
    let far = grid(60, 60, (e - 30.0, n + 30.0), 1.0, move |x, y| bowl(x - e, y - n));
    let a = slice(&near, [-21.3, -7.7, 0.0], [18.4, 12.9, 0.0], &tol()).unwrap();
    let b = slice(&far, [e - 21.3, n - 7.7, 0.0], [e + 18.4, n + 12.9, 0.0], &tol()).unwrap();
    assert_eq!(a.vertices.len(), b.vertices.len());
    for (p, q) in a.vertices.iter().zip(&b.vertices) {
        assert!((p.x - q.x).abs() < 1e-3 && (p.z - q.z).abs() < 1e-3, "{p:?} vs {q:?}");
    }
}

/// A cone of 64 sectors around the origin: symmetric under every 45 deg turn.
fn cone_mesh() -> Terrain {
    let sectors = 64;
    let rings = [0.0, 5.0, 10.0, 20.0, 30.0];
    let mut vertices = vec![[0.0, 0.0, 0.0]];
    for &r in &rings[1..] {
        for k in 0..sectors {
            let a = std::f64::consts::TAU * f64::from(k) / f64::from(sectors);
            vertices.push([r * a.cos(), r * a.sin(), 0.2 * r + 0.002 * r * r]);
        }
    }
    let ring = |i: u32, k: u32| 1 + (i - 1) * sectors + k % sectors;
    let mut triangles = Vec::new();
    for k in 0..sectors {
        triangles.push([0, ring(1, k), ring(1, k + 1)]);
        for i in 1..(rings.len() as u32 - 1) {
            triangles.push([ring(i, k), ring(i + 1, k), ring(i + 1, k + 1)]);
            triangles.push([ring(i, k), ring(i + 1, k + 1), ring(i, k + 1)]);
        }
    }
    let n = triangles.len();
    Terrain::Mesh(Mesh::new(vertices, triangles, vec![None; n], Vec::new()).unwrap())
}

#[test]
fn headings_in_all_eight_octants_give_the_same_chain() {
    let t = cone_mesh();
    let chains: Vec<Slice> = (0..8)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_4 * f64::from(k);
            let (s, g) = ([2.0 * a.cos(), 2.0 * a.sin()], [25.0 * a.cos(), 25.0 * a.sin()]);
            let zs = t.height_at(s[0], s[1]).unwrap();
            let zg = t.height_at(g[0], g[1]).unwrap();
            slice(&t, [s[0], s[1], zs], [g[0], g[1], zg], &tol()).unwrap()
        })
        .collect();
    for c in &chains[1..] {
        assert_eq!(c.vertices.len(), chains[0].vertices.len());
        for (p, q) in c.vertices.iter().zip(&chains[0].vertices) {
            assert!((p.x - q.x).abs() < 1e-9 && (p.z - q.z).abs() < 1e-9, "{p:?} vs {q:?}");
        }
    }
}

fn quad(
    vertices: &mut Vec<[f64; 3]>,
    tris: &mut Vec<[u32; 3]>,
    mats: &mut Vec<Option<u32>>,
    corners: [[f64; 3]; 4],
    m: u32,
) {
    let b = vertices.len() as u32;
    vertices.extend(corners);
    tris.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
    mats.extend([Some(m), Some(m)]);
}

#[test]
fn a_pyramid_and_a_step_slice_exactly_with_materials() {
    // Pyramid apex (10, 0, 4) over a 20 x 20 base; the x axis cuts it along two faces.
    let apex = [10.0, 0.0, 4.0];
    let corners = [[0.0, -10.0, 0.0], [20.0, -10.0, 0.0], [20.0, 10.0, 0.0], [0.0, 10.0, 0.0]];
    let mut vertices = vec![apex];
    vertices.extend(corners);
    let triangles = vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]];
    let p = Terrain::Mesh(Mesh::new(vertices, triangles, vec![None; 4], Vec::new()).unwrap());
    let s = slice(&p, [0.0, 0.0, 0.0], [20.0, 0.0, 0.0], &tol()).unwrap();
    for k in 0..=40 {
        let u = 0.5 * f64::from(k);
        assert!((chain_z(&s, u) - (4.0 - 0.4 * (u - 10.0).abs())).abs() < 1e-9, "u {u}");
    }
    // A step: flat sand at z = 0 up to x = 5, a vertical wall, flat rock at z = 1 beyond.
    let (mut v, mut t, mut m) = (Vec::new(), Vec::new(), Vec::new());
    quad(
        &mut v,
        &mut t,
        &mut m,
        [[0.0, -1.0, 0.0], [5.0, -1.0, 0.0], [5.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        0,
    );
    quad(
        &mut v,
        &mut t,
        &mut m,
        [[5.0, -1.0, 0.0], [5.0, -1.0, 1.0], [5.0, 1.0, 1.0], [5.0, 1.0, 0.0]],
        1,
    );
    quad(
        &mut v,
        &mut t,
        &mut m,
        [[5.0, -1.0, 1.0], [10.0, -1.0, 1.0], [10.0, 1.0, 1.0], [5.0, 1.0, 1.0]],
        1,
    );
    let names = vec!["sand".to_owned(), "rock".to_owned()];
    let step = Terrain::Mesh(Mesh::new(v, t, m, names.clone()).unwrap());
    let s = slice(&step, [0.5, 0.0, 0.0], [9.5, 0.0, 1.0], &tol()).unwrap();
    assert!((chain_z(&s, 4.0)).abs() < 1e-12 && (chain_z(&s, 6.0) - 1.0).abs() < 1e-12);
    let wall = s.vertices.windows(2).position(|w| w[1].z - w[0].z > 0.5).unwrap();
    assert!(s.vertices[wall + 1].x - s.vertices[wall].x < 1e-5, "the step is kept nearly vertical");
    assert_eq!(s.materials.first().copied().flatten(), Some(0));
    assert_eq!(s.materials.last().copied().flatten(), Some(1));
    // Material rules reach the chain: sand lands slower than rock.
    let forward = RuleSet::paper_mars();
    let sand = RuleSet { max_landing_speed: Some(6.0), ..RuleSet::default() };
    let r =
        Rules { forward, reverse: None, materials: vec![rules::MaterialRules::both("sand", sand)] };
    let chain = rules::chain(&s, &r, &names, 3.711, 0.05).unwrap();
    assert_eq!(chain.segments()[0].forward.max_landing_speed, 6.0);
    assert_eq!(chain.segments().last().unwrap().forward.max_landing_speed, 10.0);
    // A chain the slice and rules cannot make says why, by the chain's own error.
    let e = rules::chain(&s, &r, &names, 3.711, -0.05).unwrap_err();
    assert_eq!(e, rules::RuleError::Chain(saltus_geom::ChainError::Clearance(-0.05)));
    assert!(e.to_string().starts_with("the slice does not make a valid chain: clearance"), "{e}");
    let bad = Rules { materials: vec![rules::MaterialRules::both("ice", RuleSet::default())], ..r };
    assert!(matches!(
        rules::chain(&s, &bad, &names, 3.711, 0.05),
        Err(rules::RuleError::UnknownMaterial { .. })
    ));
}

#[test]
fn leaving_the_terrain_or_crossing_a_hole_names_the_place() {
    let t = grid(10, 10, (0.0, 9.0), 1.0, |x, y| {
        if (4.0..=5.0).contains(&x) && y > 6.0 { None } else { Some(0.0) }
    });
    match slice(&t, [0.5, 8.0, 0.0], [8.5, 8.0, 0.0], &tol()) {
        Err(SliceError::Hole { u_m }) => assert!((2.0..=4.6).contains(&u_m), "{u_m}"),
        other => panic!("{other:?}"),
    }
    match slice(&t, [0.5, 1.0, 0.0], [12.5, 1.0, 0.0], &tol()) {
        Err(SliceError::OutsideExtent {
            which: MissionEnd::Goal,
            leaves_at_u_m: Some(u_m),
            ..
        }) => {
            assert!((u_m - 8.5).abs() < 1e-9, "{u_m}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        slice(&t, [1.0, 1.0, 0.0], [1.0, 1.0, 0.0], &tol()),
        Err(SliceError::SameHorizontalPosition)
    ));
    assert!(matches!(
        slice(&t, [1.0, 1.0, 3.0], [5.0, 1.0, 0.0], &SliceTolerances { snap_m: 1.0, ..tol() }),
        Err(SliceError::Snap { .. })
    ));
}

#[test]
fn an_end_far_outside_the_grid_is_refused_with_the_extent_before_any_walk() {
    let t = grid(10, 10, (100.0, 209.0), 1.0, |_, _| Some(0.0));
    let extent =
        saltus_terrain::Extent { x_min_m: 100.0, x_max_m: 109.0, y_min_m: 200.0, y_max_m: 209.0 };
    // 1e9 m and 1e300 m away: the walk would list ~1e9 crossings (or never end).
    for far in [1e9, 1e300] {
        let e = slice(&t, [101.0, 201.0, 0.0], [101.0 + far, 201.0, 0.0], &tol()).unwrap_err();
        assert_eq!(
            e,
            SliceError::OutsideExtent {
                which: MissionEnd::Goal,
                x_m: 101.0 + far,
                y_m: 201.0,
                leaves_at_u_m: Some(8.0),
                extent,
            }
        );
        let m = e.to_string();
        assert!(m.contains("x from 100 to 109 m, y from 200 to 209 m"), "{m}");
        assert!(m.contains("leaves the terrain at u = 8.000 m"), "{m}");
        let e = slice(&t, [-far, 201.0, 0.0], [101.0, 201.0, 0.0], &tol()).unwrap_err();
        assert!(
            matches!(
                e,
                SliceError::OutsideExtent { which: MissionEnd::Start, leaves_at_u_m: None, .. }
            ),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("the start ("), "{e}");
    }
    // Both ends on the outer edge are inside.
    assert!(slice(&t, [100.0, 200.0, 0.0], [109.0, 209.0, 0.0], &tol()).is_ok());
}

#[test]
fn the_upper_envelope_of_three_crossing_layers() {
    // Over [0, 2]: 1 - x, x - 1 and a flat 0.2, each a strip across y in [-1, 1].
    let (mut v, mut t, mut m) = (Vec::new(), Vec::new(), Vec::new());
    quad(
        &mut v,
        &mut t,
        &mut m,
        [[0.0, -1.0, 1.0], [2.0, -1.0, -1.0], [2.0, 1.0, -1.0], [0.0, 1.0, 1.0]],
        0,
    );
    quad(
        &mut v,
        &mut t,
        &mut m,
        [[0.0, -1.0, -1.0], [2.0, -1.0, 1.0], [2.0, 1.0, 1.0], [0.0, 1.0, -1.0]],
        0,
    );
    quad(
        &mut v,
        &mut t,
        &mut m,
        [[0.0, -1.0, 0.2], [2.0, -1.0, 0.2], [2.0, 1.0, 0.2], [0.0, 1.0, 0.2]],
        0,
    );
    let layers = Terrain::Mesh(Mesh::new(v, t, m, vec!["rock".to_owned()]).unwrap());
    let s = slice(&layers, [0.0, 0.0, 1.0], [2.0, 0.0, 1.0], &tol()).unwrap();
    for k in 0..=40 {
        let u = 0.05 * f64::from(k);
        let want = (1.0 - u).max(u - 1.0).max(0.2);
        assert!((chain_z(&s, u) - want).abs() < 1e-9, "u {u}: {} vs {want}", chain_z(&s, u));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// The corridor's window of a grid (what `saltus plan` reads of a GeoTIFF) gives the
    /// slice of the whole grid bit for bit: a window keeps the whole grid's origin and
    /// indices. On a grid far from the origin with a spacing that is not a power of two, where
    /// positions reckoned from the window's own first sample round differently.
    #[test]
    fn the_corridor_window_slices_as_the_whole_grid_to_the_bit(
        sx in 0.0f64..600.0, sy in 0.0f64..600.0,
        d in 1.0f64..150.0, a in 0.0f64..std::f64::consts::TAU,
    ) {
        let (gx, gy) = ((sx + d * a.cos()).clamp(0.0, 600.0), (sy + d * a.sin()).clamp(0.0, 600.0));
        prop_assume!((gx - sx).hypot(gy - sy) > 1.0);
        static WHOLE: std::sync::OnceLock<Terrain> = std::sync::OnceLock::new();
        let (x0, y0, cell) = (612_345.37, 4_190_600.11, 0.3);
        let whole = WHOLE.get_or_init(|| {
            grid(2001, 2001, (x0, y0), cell, |x, y| {
                let (x, y) = (x - x0, y - y0);
                Some((x * 0.37 + y * 0.11).sin() * 3.0 + (x * y * 1e-4).cos())
            })
        });
        let at = |u: f64, v: f64| {
            let (x, y) = (x0 + u, y0 - v);
            [x, y, whole.height_at(x, y).unwrap()]
        };
        let (start, goal) = (at(sx, sy), at(gx, gy));
        let Terrain::Grid(g) = whole else { unreachable!() };
        let part = Terrain::from_grid(g.window(&corridor(start, goal)).unwrap());
        let Terrain::Grid(p) = &part else { unreachable!() };
        prop_assume!(p.cols < g.cols || p.rows < g.rows);
        let a = slice(whole, start, goal, &tol()).unwrap();
        let b = slice(&part, start, goal, &tol()).unwrap();
        let bits = |s: &Slice| {
            let v: Vec<_> = s.vertices.iter().map(|p| (p.x.to_bits(), p.z.to_bits())).collect();
            (v, s.start_offset_m.to_bits(), s.goal_offset_m.to_bits())
        };
        prop_assert_eq!(bits(&a), bits(&b));
        prop_assert_eq!(&a.materials, &b.materials);
        prop_assert_eq!((a.start, a.goal, a.heading_rad, a.length_m), (b.start, b.goal, b.heading_rad, b.length_m));
    }
}

#[test]
fn an_end_outside_a_windowed_grid_is_refused_with_the_whole_dem_extent() {
    let whole = grid(101, 51, (0.0, 100.0), 2.0, |x, _| Some(x * 0.01));
    let Terrain::Grid(g) = &whole else { unreachable!() };
    let (start, goal) = ([150.0, 75.0, 1.5], [260.0, 75.0, 0.0]);
    let part = Terrain::from_grid(g.window(&corridor(start, goal)).unwrap());
    let Terrain::Grid(p) = &part else { unreachable!() };
    assert!(p.extent().x_min_m > 0.0, "the window is a part of the grid");
    let err = slice(&part, start, goal, &tol()).unwrap_err();
    let SliceError::OutsideExtent { which, extent, leaves_at_u_m, .. } = err else {
        panic!("{err}")
    };
    assert_eq!(which, MissionEnd::Goal);
    assert_eq!(extent, g.extent());
    assert_eq!(leaves_at_u_m, Some(50.0));
}

#[test]
fn the_geographic_corridor_grows_the_box_by_the_same_metres_in_degrees() {
    let r = 3_396_190.0;
    // About 59 m east along the parallel at 4.6 S on Mars.
    let (s, g) = ([137.4, -4.6, 0.0], [137.401, -4.6, 10.0]);
    let c = corridor_geographic(s, g, r);
    let length = r * 0.001_f64.to_radians() * (-4.6_f64).to_radians().cos();
    let grow = 100.0 + 0.25 * length;
    assert!(((s[1] - c.lat_min_deg).to_radians() * r - grow).abs() < 1e-3, "{c}");
    assert!(((c.lat_max_deg - s[1]).to_radians() * r - grow).abs() < 1e-3, "{c}");
    // In longitude, the same metres at the latitude farthest from the equator.
    let west_m = (s[0] - c.lon_min_deg).to_radians() * r * c.lat_min_deg.to_radians().cos();
    let east_m = (c.lon_max_deg - g[0]).to_radians() * r * c.lat_min_deg.to_radians().cos();
    assert!((west_m - grow).abs() < 1e-3 && (east_m - grow).abs() < 1e-3, "{c}");
    // Reaching a pole, every longitude.
    let p = corridor_geographic([0.0, 89.9999, 0.0], [10.0, 89.9999, 0.0], r);
    assert!(p.lon_min_deg.is_infinite() && p.lon_max_deg.is_infinite() && p.lat_max_deg > 90.0);
}

/// s 1 mm before a cell's edge and g 2 mm past one, on ground whose slope breaks at every
/// edge: by default the slivers of those cells are merged into the pieces beyond them, which
/// then start at s and end at g; with `end_piece_m = 0` the slivers stay.
#[test]
fn slivers_at_the_ends_are_merged_into_their_neighbours() {
    let t =
        grid(20, 20, (0.0, 19.0), 1.0, |x, _| Some(if (x as i64) % 2 == 0 { 0.0 } else { 0.5 }));
    let (s, g) = ([2.999, 5.5, 0.25], [12.002, 5.5, 0.25]);
    let exact = slice(&t, s, g, &tol()).unwrap();
    let merged = slice(&t, s, g, &SliceTolerances { end_piece_m: 0.01, ..tol() }).unwrap();
    let pieces = |c: &Slice| c.vertices.windows(2).map(|w| w[1].x - w[0].x).collect::<Vec<_>>();
    let (e, m) = (pieces(&exact), pieces(&merged));
    assert!(e[0] < 0.002 && e[e.len() - 1] < 0.003, "{e:?}");
    assert!(m[0] > 0.5 && m[m.len() - 1] > 0.5, "{m:?}");
    assert_eq!(m.len(), e.len() - 2);
    assert_eq!(merged.vertices[0], exact.vertices[0]);
    assert_eq!(merged.vertices.last(), exact.vertices.last());
    assert_eq!(
        merged.vertices[1..merged.vertices.len() - 1],
        exact.vertices[2..exact.vertices.len() - 2]
    );
    assert_eq!(SliceTolerances::default().end_piece_m, saltus_slice::END_PIECE_M);
}
