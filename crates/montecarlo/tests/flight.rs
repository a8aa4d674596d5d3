//! Flights: without noise a hop lands where it was planned; with noise the spread does not
//! depend on the integration step (the exact discretisation of white acceleration noise).

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use rand::{SeedableRng, rngs::StdRng};
use saltus_lift::{Hop3d, TerrainCheck};
use saltus_montecarlo::{Noise, World, fly, judge};
use saltus_slice::rules::RuleSet;
use saltus_slice::{SliceTolerances, slice};
use saltus_terrain::{Grid, Terrain};

fn flat() -> Terrain {
    let heights = std::iter::repeat_n(Some(0.0), 101 * 101);
    Terrain::from_grid(Grid::new(101, 101, (0.0, 100.0), (1.0, 1.0), heights).unwrap())
}

fn hop(g: f64) -> Hop3d {
    // 60 deg at 9 m/s toward +x from (20, 50): range 81 sin(120 deg) / g.
    let (v, th) = (9.0, 60f64.to_radians());
    let range = v * v * (2.0 * th).sin() / g;
    Hop3d {
        takeoff: [20.0, 50.0, 0.0],
        landing: [20.0 + range, 50.0, 0.0],
        takeoff_velocity: [v * th.cos(), 0.0, v * th.sin()],
        heading_rad: 0.0,
        flight_time_s: range / (v * th.cos()),
        gravity: g,
    }
}

fn spread(world: &World<'_>, h: &Hop3d, step_s: f64) -> (f64, f64) {
    let noise = Noise { accel_psd: 0.1, step_s, max_flight_factor: 3.0 };
    let mut rng = StdRng::seed_from_u64(3);
    let xs: Vec<f64> = (0..3000)
        .map(|_| {
            fly(world, h.takeoff, h.takeoff_velocity, h.flight_time_s, &noise, &mut rng)
                .unwrap()
                .point[1]
        })
        .collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    (mean, (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt())
}

#[test]
fn noise_free_flights_land_as_planned_and_noise_is_step_independent() {
    let g = 3.711;
    let terrain = flat();
    let cut =
        slice(&terrain, [10.0, 50.0, 0.0], [90.0, 50.0, 0.0], &SliceTolerances::default()).unwrap();
    let cast = TerrainCheck::around(&terrain, &cut, 20.0).unwrap();
    let rule = RuleSet::paper_mars();
    let world = World { terrain: &terrain, cast: &cast, gravity: g, rule: &rule };
    let h = hop(g);
    let quiet = Noise { accel_psd: 0.0, step_s: 0.01, max_flight_factor: 3.0 };
    let c = fly(
        &world,
        h.takeoff,
        h.takeoff_velocity,
        h.flight_time_s,
        &quiet,
        &mut StdRng::seed_from_u64(1),
    )
    .unwrap();
    assert!((c.point[0] - h.landing[0]).abs() < 2e-3, "{:?} vs {:?}", c.point, h.landing);
    assert!((c.time_s - h.flight_time_s).abs() < 1e-3);
    assert_eq!(
        judge(&world, &c, h.flight_time_s),
        None,
        "lands at -60 deg and 9 m/s: within the Mars limits"
    );
    // Lateral spread of white acceleration noise of density q over T: sqrt(q T^3 / 3).
    let expected = (0.1 * h.flight_time_s.powi(3) / 3.0).sqrt();
    let (m_fine, s_fine) = spread(&world, &h, 0.005);
    let (m_coarse, s_coarse) = spread(&world, &h, 0.05);
    for (m, s) in [(m_fine, s_fine), (m_coarse, s_coarse)] {
        assert!((m - 50.0).abs() < 0.1, "unbiased: {m}");
        assert!((s / expected - 1.0).abs() < 0.08, "spread {s} vs {expected}");
    }
    // Much faster than the bound: a landing-speed failure.
    let fast = Hop3d { takeoff_velocity: h.takeoff_velocity.map(|c| 1.5 * c), ..h };
    let c = fly(
        &world,
        fast.takeoff,
        fast.takeoff_velocity,
        fast.flight_time_s * 2.25,
        &quiet,
        &mut StdRng::seed_from_u64(1),
    )
    .unwrap();
    assert_eq!(
        judge(&world, &c, fast.flight_time_s),
        Some(saltus_montecarlo::Failure::LandingSpeed)
    );
}
