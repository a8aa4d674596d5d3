//! The 3-D check passes planned hops on the real terrain and rejects wrong ones: an arc
//! through a hill, an arc that does not reach its landing point, and a plan made on a wrong
//! slice.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use nalgebra::{Point3, Vector3};
use saltus_chta::{Options, plan};
use saltus_collision::{CheckError, TerrainCheck, TerrainCheckTolerances};
use saltus_lift::{Hop3d, lift};
use saltus_slice::rules::{RuleSet, Rules, chain};
use saltus_slice::{SliceTolerances, slice};
use saltus_terrain::{Grid, Terrain};

/// 80 x 20 cells of 1 m with a 3 m hill around x = 40, rotated so that s -> g runs at 30 deg.
fn hill(bump_m: f64) -> Terrain {
    let (cols, rows) = (81, 81);
    let heights = (0..rows).flat_map(|r| (0..cols).map(move |c| (c, r))).map(|(c, r)| {
        let (x, y) = (c as f64, 80.0 - r as f64);
        // Distance along the 30 deg line through (10, 10).
        let along = (x - 10.0) * 30f64.to_radians().cos() + (y - 10.0) * 30f64.to_radians().sin();
        Some(bump_m * (-(along - 35.0).powi(2) / 20.0).exp())
    });
    let heights: Vec<Option<f64>> = heights.collect();
    Terrain::from_grid(Grid::new(cols, rows, (0.0, 80.0), (1.0, 1.0), heights).unwrap())
}

fn mars_rules() -> Rules {
    let forward = RuleSet::paper_mars();
    Rules { forward, reverse: None, materials: Vec::new() }
}

fn ends() -> ([f64; 3], [f64; 3]) {
    let a = 30f64.to_radians();
    let s = [10.0, 10.0, 0.0];
    let g = [10.0 + 65.0 * a.cos(), 10.0 + 65.0 * a.sin(), 0.0];
    (s, g)
}

#[test]
fn planned_hops_pass_and_wrong_hops_fail() {
    let terrain = hill(3.0);
    let (s, g) = ends();
    let cut = slice(&terrain, s, g, &SliceTolerances::default()).unwrap();
    let ch = chain(&cut, &mars_rules(), &[], 3.711, 0.05).unwrap();
    let p = plan(&ch, cut.chain_start(), cut.chain_goal(), &Options::default()).unwrap();
    assert!(p.is_feasible());
    let hops = lift(&p, &cut, 3.711);
    let check = TerrainCheck::around(&terrain, &cut, 2.0).unwrap();
    check.check(&hops, &TerrainCheckTolerances::default()).unwrap();
    for h in &hops {
        assert!((h.heading_rad - 30f64.to_radians()).abs() < 1e-12);
        let z = terrain.height_at(h.landing[0], h.landing[1]).unwrap();
        assert!((z - h.landing[2]).abs() < 1e-9, "lands on the surface");
    }

    // A low hop straight through the hill, from one foot to the other: ballistic, ends right.
    let (a, b) = (
        cut.world(saltus_geom::Point2::new(25.0, 0.0)),
        cut.world(saltus_geom::Point2::new(45.0, 0.0)),
    );
    let (a, b) = (
        [a[0], a[1], terrain.height_at(a[0], a[1]).unwrap()],
        [b[0], b[1], terrain.height_at(b[0], b[1]).unwrap()],
    );
    let theta = 15f64.to_radians();
    let d = 20.0;
    let v =
        (3.711 * d * d / (2.0 * theta.cos().powi(2) * (d * theta.tan() - (b[2] - a[2])))).sqrt();
    let t = d / (v * theta.cos());
    let h = 30f64.to_radians();
    let through = Hop3d {
        takeoff: Point3::from(a),
        landing: Point3::from(b),
        takeoff_velocity: Vector3::new(
            v * theta.cos() * h.cos(),
            v * theta.cos() * h.sin(),
            v * theta.sin(),
        ),
        heading_rad: h,
        flight_time_s: t,
        gravity: 3.711,
    };
    assert!(matches!(
        check.check(&[through], &TerrainCheckTolerances::default()),
        Err(CheckError::Collision { hop: 1, .. })
    ));
    let mut short = hops[0];
    short.takeoff_velocity = short.takeoff_velocity.map(|c| 0.9 * c);
    assert!(matches!(
        check.check(&[short], &TerrainCheckTolerances::default()),
        Err(CheckError::MissesLanding { .. })
    ));
}

#[test]
fn a_plan_made_on_a_wrong_slice_fails_on_the_real_terrain() {
    // Plan on flat ground, where low hops are fine, then check on the terrain with the hill.
    let (s, g) = ends();
    let flat = hill(0.0);
    let cut = slice(&flat, s, g, &SliceTolerances::default()).unwrap();
    let ch = chain(&cut, &mars_rules(), &[], 3.711, 0.05).unwrap();
    let p = plan(&ch, cut.chain_start(), cut.chain_goal(), &Options::default()).unwrap();
    let hops = lift(&p, &cut, 3.711);
    let real = hill(12.0);
    let real_cut =
        slice(&real, s, g, &SliceTolerances { snap_m: 20.0, ..Default::default() }).unwrap();
    let check = TerrainCheck::around(&real, &real_cut, 2.0).unwrap();
    assert!(check.check(&hops, &TerrainCheckTolerances::default()).is_err());
}

/// Casts within the slice's vertical plane, as every lifted arc's are, meet the same terrain
/// through a corridor of 0.5 m (the mission's) as through one of 4 m, at the same point: on
/// rough ground, at headings across the cells, hits and misses both common.
#[test]
fn casts_in_the_slice_plane_see_the_same_terrain_through_a_narrow_corridor() {
    use rand::{Rng as _, SeedableRng as _};
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(5);
    let (cols, rows) = (61, 61);
    let heights: Vec<Option<f64>> =
        (0..cols * rows).map(|_| Some(rng.random_range(0.0..1.5))).collect();
    let terrain =
        Terrain::from_grid(Grid::new(cols, rows, (0.0, 60.0), (1.0, 1.0), heights).unwrap());
    let (mut hits, mut misses, mut control_differs) = (0, 0, 0);
    for _ in 0..40 {
        let heading = rng.random_range(0.0..std::f64::consts::TAU);
        let on_ground = |x: f64, y: f64| [x, y, terrain.height_at(x, y).unwrap()];
        let (s, g) = (
            on_ground(30.0, 30.0),
            on_ground(30.0 + 25.0 * heading.cos(), 30.0 + 25.0 * heading.sin()),
        );
        let cut = slice(&terrain, s, g, &SliceTolerances::default()).unwrap();
        let narrow = TerrainCheck::around(&terrain, &cut, 0.5).unwrap();
        let wide = TerrainCheck::around(&terrain, &cut, 4.0).unwrap();
        // The control: cut inside the line, the corridor misses what it crosses (at some
        // headings it keeps no triangle at all).
        let inside = TerrainCheck::around(&terrain, &cut, -0.3).ok();
        for _ in 0..200 {
            let mut end = || {
                let x = rng.random_range(0.0..cut.length_m);
                let p = cut.world(saltus_geom::Point2::new(x, rng.random_range(-0.5..2.5)));
                Point3::new(p[0], p[1], p[2])
            };
            let (a, b) = (end(), end());
            let found = narrow.cast(a, b);
            assert_eq!(found, wide.cast(a, b), "{a:?} -> {b:?} at heading {heading}");
            control_differs += usize::from(inside.as_ref().and_then(|c| c.cast(a, b)) != found);
            if found.is_some() {
                hits += 1;
            } else {
                misses += 1;
            }
        }
    }
    assert!(hits > 1_000 && misses > 1_000, "{hits} hits, {misses} misses");
    assert!(control_differs > 100, "the control differs in {control_differs} casts only");
}
