//! The success model against a Monte Carlo of the same hop on the shipped Mars tile: within 3
//! percentage points on every hop of a set that covers flat, sloped and rough ground, short
//! and long hops, four headings, and hops near and far from the landing cone and the landing
//! speed bound.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use saltus_collision::TerrainCheck;
use saltus_montecarlo::success::SuccessModel;
use saltus_montecarlo::{Config, World, fly, judge};
use saltus_slice::rules::RuleSet;
use saltus_slice::{SliceTolerances, slice};
use saltus_terrain::{Dem, LoadOptions, PngScale, Terrain};

const G: f64 = 3.711;
const FLIGHTS: usize = 20_000;

fn tile() -> Terrain {
    let tile = saltus_testkit::repo_root().join("assets/mars/tile.png");
    let scale = PngScale { cell_size_m: 1.0, z_scale_m: 0.002, z_offset_m: 29.52 };
    match Dem::open(&tile, &LoadOptions { png: Some(scale) }, None).unwrap() {
        Dem::Projected(t) => t,
        Dem::Geographic(_) => panic!("the Mars tile is in metres"),
    }
}

/// A place of the scan: where, its mean slope and the spread of its 1 m slopes, deg.
struct Place {
    x: f64,
    y: f64,
    slope: f64,
    rough: f64,
}

/// The ground around (x, y): the mean slope over +-5 m and the spread of the 1 m slopes.
fn ground(terrain: &Terrain, x: f64, y: f64) -> Option<(f64, f64)> {
    let mut slopes = Vec::new();
    for i in -5..5 {
        for j in -5..=5 {
            let (a, b) = (x + f64::from(i), y + f64::from(j));
            let d = terrain.height_at(a + 1.0, b)? - terrain.height_at(a, b)?;
            slopes.push(d.atan().to_degrees());
        }
    }
    let mean = slopes.iter().sum::<f64>() / slopes.len() as f64;
    let var = slopes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / slopes.len() as f64;
    Some((mean.abs(), var.sqrt()))
}

/// A hop from (x, y) on the ground, `range` m away at `heading_deg`, taking off `theta_deg`
/// above the horizontal: (take-off, velocity, flight time).
fn hop(
    terrain: &Terrain,
    (x, y): (f64, f64),
    heading_deg: f64,
    range: f64,
    theta_deg: f64,
) -> (Point3<f64>, Vector3<f64>, f64) {
    let (sp, cp) = heading_deg.to_radians().sin_cos();
    let (lx, ly) = (x + range * cp, y + range * sp);
    let (z0, z1) = (terrain.height_at(x, y).unwrap(), terrain.height_at(lx, ly).unwrap());
    let th = theta_deg.to_radians();
    let dz = z1 - z0;
    let v = (G * range * range / (2.0 * th.cos().powi(2) * (range * th.tan() - dz))).sqrt();
    let (vh, vz) = (v * th.cos(), v * th.sin());
    (Point3::new(x, y, z0), Vector3::new(vh * cp, vh * sp, vz), range / vh)
}

/// The predicted and the observed success of the hop of `place`, `heading_deg`, `range_m`
/// and `theta_deg`, over `FLIGHTS` flights seeded from `seed`. With `drift` (variances, m^2),
/// each flight takes off from a point drawn around the take-off and snapped onto the surface.
fn compare(
    terrain: &Terrain,
    model: &SuccessModel<'_>,
    ((x, y), heading_deg, range_m, theta_deg): ((f64, f64), f64, f64, f64),
    drift: Option<[f64; 2]>,
    seed: u64,
) -> (f64, f64) {
    let (p0, v0, t) = hop(terrain, (x, y), heading_deg, range_m, theta_deg);
    let (lx, ly) = (p0.x + v0.x * t, p0.y + v0.y * t);
    let landing = [lx, ly, terrain.height_at(lx, ly).unwrap()];
    let cut = slice(terrain, p0.into(), landing, &SliceTolerances::default()).unwrap();
    let cast = TerrainCheck::around(terrain, &cut, 30.0).unwrap();
    let world = World { terrain, cast: &cast, gravity: G, rule: model.rule };
    let predicted = match drift {
        Some(variance) => model.predict_drifted(p0, v0, t, variance),
        None => model.predict(p0, v0, t),
    };
    let noise = Config::default().noise;
    let passed: usize = (0..FLIGHTS / 500)
        .into_par_iter()
        .map(|chunk| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed + chunk as u64);
            (0..500)
                .filter(|_| {
                    let from = match drift {
                        Some(variance) => {
                            let (dx, dy): (f64, f64) =
                                (rng.sample(StandardNormal), rng.sample(StandardNormal));
                            let (x, y) =
                                (p0.x + dx * variance[0].sqrt(), p0.y + dy * variance[1].sqrt());
                            Point3::new(x, y, terrain.height_at(x, y).unwrap())
                        }
                        None => p0,
                    };
                    fly(&world, from, v0, t, &noise, &mut rng)
                        .is_some_and(|c| judge(&world, &c, t).unwrap().is_none())
                })
                .count()
        })
        .sum();
    (predicted.unwrap().success, passed as f64 / FLIGHTS as f64)
}

#[test]
fn predicted_success_agrees_with_a_monte_carlo_of_each_hop() {
    let terrain = tile();
    let rule = RuleSet::paper_mars();
    let model = SuccessModel { terrain: &terrain, rule: &rule, gravity: G, accel_psd: 0.1 };
    // Places chosen by the ground itself: the flattest, the most sloped and the roughest of a
    // coarse scan of the tile away from its edges.
    let mut places = Vec::new();
    for i in 0..18 {
        for j in 0..18 {
            let (x, y) = (100.0 + 45.0 * f64::from(i), 100.0 + 45.0 * f64::from(j));
            if let Some((slope, rough)) = ground(&terrain, x, y) {
                places.push(Place { x, y, slope, rough });
            }
        }
    }
    let pick = |key: &dyn Fn(&Place) -> f64| {
        let p = places.iter().max_by(|a, b| key(a).total_cmp(&key(b))).unwrap();
        (p.x, p.y)
    };
    let flat = pick(&|p| -(p.slope + p.rough));
    let sloped = pick(&|p| p.slope);
    let rough = pick(&|p| p.rough);
    let mission = (923.0, 369.0);
    // (place, heading deg, range m, take-off angle deg, what it covers).
    let cases = [
        (flat, 0.0, 3.0, 75.0, "flat, short, cone centre"),
        (flat, 90.0, 12.0, 75.0, "flat, long, near the landing speed bound"),
        (flat, 180.0, 8.0, 62.0, "flat, reverse, near the landing cone"),
        (flat, 270.0, 6.0, 85.0, "flat, steep, near the other cone edge"),
        (sloped, 0.0, 8.0, 70.0, "sloped"),
        (sloped, 180.0, 8.0, 70.0, "sloped, reverse"),
        (sloped, 90.0, 15.0, 65.0, "sloped, long"),
        (rough, 0.0, 4.0, 75.0, "rough, short"),
        (rough, 90.0, 10.0, 70.0, "rough, medium"),
        (rough, 225.0, 14.0, 62.0, "rough, long, near the cone"),
        (mission, 90.0, 9.0, 63.776, "the Mars plan's first hop"),
        (mission, 90.0, 23.0, 58.4, "the Mars plan's second hop, on both limits"),
        (mission, 270.0, 5.0, 80.0, "behind the start, reverse"),
        (mission, 45.0, 2.0, 72.0, "very short"),
    ];
    // Open-loop hops after the first take off from a point drawn around the landing (the
    // paper's drift, variances 1 and 1 m^2) and snapped onto the surface.
    let drifted = [
        (flat, 90.0, 8.0, 72.0, "flat, drifted take-off"),
        (rough, 0.0, 8.0, 70.0, "rough, drifted take-off"),
        (mission, 90.0, 23.0, 58.4, "the Mars plan's second hop, drifted"),
    ];
    let runs = cases.iter().enumerate().map(|(case, c)| (c, None, 1000 * case as u64)).chain(
        drifted
            .iter()
            .enumerate()
            .map(|(case, c)| (c, Some([1.0, 1.0]), 900_000 + 1000 * case as u64)),
    );
    let mut lines = Vec::new();
    let mut worst: f64 = 0.0;
    let mut predictions = Vec::new();
    for (&(place, heading, range, theta, what), drift, seed) in runs {
        let (predicted, observed) =
            compare(&terrain, &model, (place, heading, range, theta), drift, seed);
        worst = worst.max((predicted - observed).abs());
        if drift.is_none() {
            predictions.push(predicted);
        }
        lines.push(format!(
            "{what:48} predicted {:5.1} %  observed {:5.1} %  ({:+.1} pp)",
            100.0 * predicted,
            100.0 * observed,
            100.0 * (predicted - observed)
        ));
    }
    let table = lines.join("\n");
    println!("{table}\nlargest difference {:.2} pp", 100.0 * worst);
    assert!(worst <= 0.03, "a prediction is off by more than 3 pp:\n{table}");
    // The set spans the range: hops that almost always pass, and hops near a limit.
    assert!(predictions.iter().any(|&p| p > 0.95), "{table}");
    assert!(predictions.iter().any(|&p| p < 0.7), "{table}");
}
