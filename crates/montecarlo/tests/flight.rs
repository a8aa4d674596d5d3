//! Flights: without noise a hop lands where it was planned; with noise the spread does not
//! depend on the integration step (the exact discretisation of white acceleration noise).

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use saltus_collision::TerrainCheck;
use saltus_lift::Hop3d;
use saltus_montecarlo::{Config, Drift, Noise, World, closed_loop, fly, judge};
use saltus_slice::rules::RuleSet;
use saltus_slice::{SliceTolerances, slice};
use saltus_terrain::{Grid, Terrain};

fn flat() -> Terrain {
    let heights = std::iter::repeat_n(Some(0.0), 101 * 101);
    Terrain::from_grid(Grid::new(101, 101, (0.0, 100.0), (1.0, 1.0), heights).unwrap())
}

/// The terrain's triangles around the line y = 50 from x = 10 to 90.
fn cast_along_x(terrain: &Terrain) -> TerrainCheck {
    let cut =
        slice(terrain, [10.0, 50.0, 0.0], [90.0, 50.0, 0.0], &SliceTolerances::default()).unwrap();
    TerrainCheck::around(terrain, &cut, 20.0).unwrap()
}

const G: f64 = 3.711;

/// The flat terrain, its triangles around y = 50 and the paper's Mars rule.
struct Flat {
    terrain: Terrain,
    cast: TerrainCheck,
    rule: RuleSet,
}

impl Flat {
    fn new() -> Self {
        let terrain = flat();
        let cast = cast_along_x(&terrain);
        Self { terrain, cast, rule: RuleSet::paper_mars() }
    }

    fn world(&self) -> World<'_> {
        World { terrain: &self.terrain, cast: &self.cast, gravity: G, rule: &self.rule }
    }
}

fn hop(g: f64) -> Hop3d {
    // 60 deg at 9 m/s toward +x from (20, 50): range 81 sin(120 deg) / g.
    let (v, th) = (9.0, 60f64.to_radians());
    let range = v * v * (2.0 * th).sin() / g;
    Hop3d {
        takeoff: Point3::new(20.0, 50.0, 0.0),
        landing: Point3::new(20.0 + range, 50.0, 0.0),
        takeoff_velocity: Vector3::new(v * th.cos(), 0.0, v * th.sin()),
        heading_rad: 0.0,
        flight_time_s: range / (v * th.cos()),
        gravity: g,
    }
}

fn spread(world: &World<'_>, h: &Hop3d, step_s: f64) -> (f64, f64) {
    let noise = Noise { accel_psd: 0.1, step_s, max_flight_factor: 3.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let xs: Vec<f64> = (0..3000)
        .map(|_| {
            fly(world, h.takeoff, h.takeoff_velocity, h.flight_time_s, &noise, &mut rng)
                .unwrap()
                .point
                .y
        })
        .collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    (mean, (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt())
}

#[test]
fn noise_free_flights_land_as_planned_and_noise_is_step_independent() {
    let (g, fixture) = (G, Flat::new());
    let world = fixture.world();
    let h = hop(g);
    let quiet = Noise { accel_psd: 0.0, step_s: 0.01, max_flight_factor: 3.0 };
    let c = fly(
        &world,
        h.takeoff,
        h.takeoff_velocity,
        h.flight_time_s,
        &quiet,
        &mut ChaCha8Rng::seed_from_u64(1),
    )
    .unwrap();
    assert!((c.point.x - h.landing.x).abs() < 2e-3, "{:?} vs {:?}", c.point, h.landing);
    assert!((c.time_s - h.flight_time_s).abs() < 1e-3);
    assert_eq!(
        judge(&world, &c, h.flight_time_s).unwrap(),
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
        &mut ChaCha8Rng::seed_from_u64(1),
    )
    .unwrap();
    assert_eq!(
        judge(&world, &c, fast.flight_time_s).unwrap(),
        Some(saltus_montecarlo::Failure::LandingSpeed)
    );
    // A rule that gives no limits is an error, never a good landing.
    let broken = RuleSet { max_landing_speed: None, ..RuleSet::paper_mars() };
    let world = World { rule: &broken, ..world };
    assert!(matches!(
        judge(&world, &c, fast.flight_time_s),
        Err(saltus_slice::rules::RuleError::Missing { key: "max_landing_speed", .. })
    ));
}

/// A replan that fails ends its run as `replan_error` with the message kept; one that breaks
/// saltus's promise stops the replay; neither is ever counted as `no_replan`.
#[test]
fn failed_replans_are_reported_not_hidden() {
    use saltus_montecarlo::{Failure, ReplanError, ReplayError};
    let (g, fixture) = (G, Flat::new());
    let world = fixture.world();
    let config = Config {
        runs: 4,
        noise: Noise { accel_psd: 0.0, step_s: 0.01, max_flight_factor: 3.0 },
        drift: Drift { samples: 1, variance_m2: [0.0; 3] },
        ..Config::default()
    };
    let h = hop(g);
    let (start, goal) = (h.takeoff, Point3::new(95.0, 50.0, 0.0));
    // The first replan gives a hop, the second fails.
    let failing = |at: Point3<f64>, _hops_left: usize| {
        if at.x < 21.0 { Ok(Some(h)) } else { Err(ReplanError::Failed("off the terrain".into())) }
    };
    let c = closed_loop(&world, (start, goal), &failing, &config, &|| {}).unwrap();
    assert_eq!(c.failures.get(&Failure::ReplanError), Some(&4));
    assert_eq!(c.failures.get(&Failure::NoReplan), None);
    assert_eq!(c.replan_errors.len(), 4);
    assert!(c.replan_errors.iter().all(|e| e.message == "off the terrain" && e.replan == 2));
    assert_eq!(c.runs[0].message.as_deref(), Some("off the terrain"));
    let json = serde_json::to_value(&c).unwrap();
    assert_eq!(json["failures"]["replan_error"], 4);
    assert_eq!(json["replan_errors"][0]["message"], "off the terrain");
    // No path from there is `no_replan`, and no error is listed.
    let none = |_: Point3<f64>, _: usize| Ok(None);
    let c = closed_loop(&world, (start, goal), &none, &config, &|| {}).unwrap();
    assert_eq!(c.failures.get(&Failure::NoReplan), Some(&4));
    assert!(
        c.replan_errors.is_empty()
            && serde_json::to_value(&c).unwrap().get("replan_errors").is_none()
    );
    // A broken promise stops the replay, naming the first run.
    let buggy = |_: Point3<f64>, _: usize| {
        Err(ReplanError::Internal("the plan failed the 3-D check".into()))
    };
    match closed_loop(&world, (start, goal), &buggy, &config, &|| {}) {
        Err(ReplayError::Replan { run: 0, replan: 1, message, .. }) => {
            assert!(message.contains("3-D check"));
        }
        other => panic!("expected the replay to stop: {other:?}"),
    }
}

#[test]
fn a_landing_within_the_goal_tolerance_ends_the_run_before_any_drift() {
    let (g, fixture) = (G, Flat::new());
    let world = fixture.world();
    let h = hop(g);
    // No process noise, and a drift far wider than the tolerance: had the run judged the
    // drifted point, almost every run would miss the goal.
    let config = Config {
        runs: 50,
        noise: Noise { accel_psd: 0.0, step_s: 0.01, max_flight_factor: 3.0 },
        drift: Drift { samples: 1, variance_m2: [25.0, 25.0, 0.0] },
        max_hops: 1,
        ..Config::default()
    };
    let seen = std::sync::Mutex::new(Vec::new());
    let replan = |at: Point3<f64>, hops_left: usize| {
        seen.lock().unwrap().push(hops_left);
        Ok(Some(Hop3d { takeoff: at, ..h }))
    };
    let c = closed_loop(&world, (h.takeoff, h.landing), &replan, &config, &|| {}).unwrap();
    assert!(c.failures.is_empty(), "{:?}", c.failures);
    assert!(c.runs.iter().all(|r| r.hops() == 1 && r.final_error_m < 2e-3));
    // The replanner is told the hops left of the budget.
    assert!(seen.lock().unwrap().iter().all(|&left| left == 1));
}

/// The model's closed loop scores a run by the product of its hops' predicted successes where
/// it lands within the goal tolerance, and by nothing where it cannot go on: one hop onto a
/// goal it cannot miss gives that hop's probability, exactly, in every run; a second hop
/// squares it; a replanner with nothing after the first hop gives 0.
#[test]
fn the_model_loop_scores_each_run_by_its_hops_predicted_successes() {
    use saltus_montecarlo::predict_closed_loop;
    use saltus_montecarlo::success::SuccessModel;
    let fixture = Flat::new();
    let world = fixture.world();
    let h = hop(G);
    let model =
        SuccessModel { terrain: &fixture.terrain, rule: &fixture.rule, gravity: G, accel_psd: 0.1 };
    let p = model.predict(h.takeoff, h.takeoff_velocity, h.flight_time_s).unwrap().success;
    // The hop lands on the landing cone's edge: about half its landings pass.
    assert!(p > 0.2 && p < 0.8, "{p}");
    // Within 15 m of its 19 m hop's landing: the start is not, every landing is.
    let wide = Config { runs: 20, goal_tolerance_m: 15.0, max_hops: 3, ..Config::default() };
    // The same hop from wherever the robot is.
    let again = |at: Point3<f64>, _: usize, (): &mut ()| {
        Ok(Some(Hop3d { takeoff: at, landing: h.landing + (at - h.takeoff), ..h }))
    };
    let once =
        predict_closed_loop(&world, &model, (h.takeoff, h.landing), &again, &wide, 20).unwrap();
    assert!((once.success - p).abs() < 1e-12 && once.standard_error < 1e-12, "{once:?}");
    assert!((once.mean_hops - 1.0).abs() < 1e-12, "{once:?}");
    // The goal beyond the first landing: every run flies two hops, each scored from its
    // take-off (the same flat ground, so the same probability).
    let far = Point3::new(h.landing.x + (h.landing.x - h.takeoff.x), 50.0, 0.0);
    let near = Config { goal_tolerance_m: 10.0, ..wide };
    let twice = predict_closed_loop(&world, &model, (h.takeoff, far), &again, &near, 20).unwrap();
    assert!((twice.mean_hops - 2.0).abs() < 1e-12, "{twice:?}");
    assert!((twice.success - p * p).abs() < 1e-3, "{twice:?} against {}", p * p);
    let stuck = |at: Point3<f64>, _: usize, (): &mut ()| {
        Ok((at == h.takeoff).then_some(Hop3d { takeoff: at, ..h }))
    };
    let none = predict_closed_loop(&world, &model, (h.takeoff, far), &stuck, &near, 20).unwrap();
    assert!(none.success == 0.0 && (none.mean_hops - 1.0).abs() < 1e-12, "{none:?}");
}
