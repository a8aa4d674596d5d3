//! The closed forms of a single hop and of hops along a segment, against hand values, direct
//! simulation and brute-force scans of the take-off angle.

use super::support;

use std::f64::consts::FRAC_PI_2;

use crate::Tolerances;
use crate::hop::{self, Constraint, ForwardHop, Infeasible, PreparedLimits};
use proptest::prelude::*;
use saltus_geom::{Cone, HopLimits, Point2};
use support::{cone_deg, deg, direct, simulate_to_line};

fn limits(takeoff: Cone, landing: Cone, vt: f64, vl: f64) -> HopLimits {
    HopLimits { takeoff, max_takeoff_speed: vt, landing, max_landing_speed: vl }
}

fn flat_hop(range: f64, l: HopLimits, g: f64) -> ForwardHop {
    ForwardHop {
        takeoff: Point2::new(0.0, 0.0),
        landing: Point2::new(range, 0.0),
        takeoff_limits: l,
        landing_limits: l,
        gravity: g,
        clearance: 0.0,
    }
}

#[test]
fn flat_ground_at_45_degrees_reaches_v_squared_over_g() {
    let (v, g) = (7.0, 9.81);
    let wide = limits(cone_deg(0.0, 90.0), cone_deg(-90.0, 0.0), v, v);
    let reach = v * v / g;
    let tol = Tolerances::default();
    let s = hop::solve(&flat_hop(reach * (1.0 - 1e-9), wide, g), [], &tol).unwrap();
    assert!(
        (s.takeoff_angle_rad() - deg(45.0)).abs() < 1e-4,
        "{}",
        s.takeoff_angle_rad().to_degrees()
    );
    assert!((s.takeoff_speed - v).abs() < 1e-6);
    let far = hop::solve(&flat_hop(reach * (1.0 + 1e-6), wide, g), [], &tol);
    assert!(matches!(far, Err(Infeasible::TakeoffSpeedReach { .. })), "{far:?}");
    let along = |length: f64| {
        hop::along_segment(
            Point2::new(0.0, 0.0),
            Point2::new(length, 0.0),
            &PreparedLimits::new(wide),
            g,
            &tol,
        )
        .unwrap()
    };
    assert!((along(10.0).max_hop_range_m - reach).abs() < 1e-9);
    assert_eq!(along(2.0 * reach * (1.0 - 1e-6)).hops, 2);
    assert_eq!(along(2.0 * reach * (1.0 + 1e-6)).hops, 3);
}

#[test]
fn mars_limits_reach_23_34_m_so_76_m_takes_four_hops() {
    let g = 3.711;
    let mars = limits(cone_deg(60.0, 90.0), cone_deg(-90.0, -60.0), 10.0, 10.0);
    let tol = Tolerances::default();
    let seg = hop::along_segment(
        Point2::new(0.0, 0.0),
        Point2::new(76.0, 0.0),
        &PreparedLimits::new(mars),
        g,
        &tol,
    )
    .unwrap();
    assert!((seg.max_hop_range_m - 100.0 * deg(120.0).sin() / g).abs() < 1e-9);
    assert!((seg.max_hop_range_m - 23.34).abs() < 5e-3);
    assert!((seg.takeoff_angle_rad() - deg(60.0)).abs() < 1e-12);
    assert_eq!(seg.hops, 4);
    // One hop up to the reach is feasible, and just beyond it is not.
    let one = hop::solve(&flat_hop(seg.max_hop_range_m * (1.0 - 1e-12), mars, g), [], &tol);
    assert_eq!(one.unwrap().interval.lower.by, Constraint::TakeoffCone);
    assert!(hop::solve(&flat_hop(seg.max_hop_range_m * (1.0 + 1e-9), mars, g), [], &tol).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// R_max of eq. (19), reached at theta = pi/4 + beta/2, against a simulated flight: with the
    /// take-off speed at its bound, and with the speed whose simulated landing speed is at
    /// the landing bound.
    #[test]
    fn r_max_matches_simulation(beta_deg in -70.0..70.0f64, vt in 1.0..12.0f64, vl in 1.0..12.0f64) {
        let (g, beta) = (3.711, deg(beta_deg));
        let theta = std::f64::consts::FRAC_PI_4 + beta / 2.0;
        let dt = 1e-3;
        let (range_t, _) = simulate_to_line(theta, vt, beta, g, dt);
        prop_assert!((range_t - vt * vt / (g * (1.0 + beta.sin()))).abs() < 1e-7 * (1.0 + range_t));
        // The speed whose landing speed is vl, found by bisection on simulations.
        let (mut lo, mut hi) = (1e-3, 100.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if simulate_to_line(theta, mid, beta, g, dt).1 < vl { lo = mid } else { hi = mid }
        }
        let (range_l, _) = simulate_to_line(theta, lo, beta, g, dt);
        prop_assert!((range_l - vl * vl / (g * (1.0 - beta.sin()))).abs() < 1e-6 * (1.0 + range_l));
        // And the analysis reports that R_max as the edge of reach.
        let r_max = (vt * vt / (g * (1.0 + beta.sin()))).min(vl * vl / (g * (1.0 - beta.sin())));
        let wide = limits(Cone::new(-FRAC_PI_2, FRAC_PI_2).unwrap(), Cone::new(-FRAC_PI_2, FRAC_PI_2).unwrap(), vt, vl);
        let at = |r: f64| ForwardHop {
            takeoff: Point2::new(0.0, 0.0),
            landing: Point2::new(r * beta.cos(), r * beta.sin()),
            takeoff_limits: wide, landing_limits: wide, gravity: g, clearance: 0.0,
        };
        let tol = Tolerances::default();
        let inside = hop::solve(&at(r_max * (1.0 - 1e-7)), [], &tol).unwrap();
        prop_assert!((inside.takeoff_angle_rad() - theta).abs() < 1e-3);
        prop_assert!(hop::solve(&at(r_max * (1.0 + 1e-7)), [], &tol).is_err());
    }

    /// The landing speed of eq. (11) against a simulated flight.
    #[test]
    fn landing_speed_matches_simulation(beta_deg in -70.0..70.0f64, above in 0.02..0.98f64, v in 0.5..15.0f64) {
        let (g, beta) = (1.62, deg(beta_deg));
        let theta = beta + above * (FRAC_PI_2 - beta);
        let (range, landing_speed) = simulate_to_line(theta, v, beta, g, 1e-3);
        let closed = (v * v - 2.0 * range * g * beta.sin()).sqrt();
        prop_assert!((landing_speed - closed).abs() < 1e-7 * (1.0 + v), "{landing_speed} vs {closed}");
    }
}

fn arb_cone(lo: std::ops::Range<f64>, width: std::ops::Range<f64>) -> impl Strategy<Value = Cone> {
    (lo, width).prop_map(|(a, w)| cone_deg(a, a + w))
}

fn arb_hop_limits() -> impl Strategy<Value = HopLimits> {
    (
        arb_cone(-40.0..110.0, 0.5..100.0),
        arb_cone(-140.0..40.0, 0.5..100.0),
        0.5..12.0f64,
        0.5..12.0f64,
    )
        .prop_map(|(t, l, vt, vl)| limits(t, l, vt, vl))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// The interval of Proposition 1 is exactly the set of angles a brute-force scan finds
    /// feasible, and theta* needs the least speed of them.
    #[test]
    fn single_hop_interval_matches_an_angle_scan(
        dx in 0.2..25.0f64, dz in -25.0..25.0f64,
        lim_t in arb_hop_limits(), lim_l in arb_hop_limits(),
        g in prop_oneof![Just(1.62), Just(3.711), Just(9.81)],
        eps in 0.0..0.2f64,
        bumps in prop::collection::vec((0.02..0.98f64, -3.0..3.0f64), 0..5),
    ) {
        let l = Point2::new(dx, dz);
        let obstacles: Vec<Point2> = bumps.iter().map(|&(f, h)| Point2::new(f * dx, f * dz + h)).collect();
        let problem = ForwardHop { takeoff: Point2::new(0.0, 0.0), landing: l, takeoff_limits: lim_t, landing_limits: lim_l, gravity: g, clearance: eps };
        let result = hop::solve(&problem, obstacles.iter().copied(), &Tolerances::default());
        let beta = dz.atan2(dx);
        let n = 4000;
        let step = (FRAC_PI_2 - beta) / f64::from(n);
        // The planner keeps its stated margin above the clearance; so does the scan.
        let eps = eps + Tolerances::default().clearance_margin_m;
        let scan: Vec<(f64, Option<f64>)> = (1..n)
            .map(|i| beta + f64::from(i) * step)
            .map(|th| (th, direct(th, l, &lim_t, &lim_l, g, eps, &obstacles, 1e-9)))
            .collect();
        match result {
            Ok(sol) => {
                let (lo, hi) = (sol.interval.lower.angle_rad(), sol.interval.upper.angle_rad());
                prop_assert!(sol.takeoff_speed.is_finite() && sol.tan_takeoff.is_finite());
                for &(th, feasible) in &scan {
                    if feasible.is_some() {
                        prop_assert!(th >= lo - 1e-9 && th <= hi + 1e-9, "scan-feasible {} outside [{}, {}]", th.to_degrees(), lo.to_degrees(), hi.to_degrees());
                    } else if th > lo + 1e-6 && th < hi - 1e-6 {
                        // Strictly inside, a scan point must pass (with its tiny slack).
                        prop_assert!(direct(th, l, &lim_t, &lim_l, g, eps, &obstacles, -1e-9).is_some(), "{} inside [{}, {}] fails the scan", th.to_degrees(), lo.to_degrees(), hi.to_degrees());
                    }
                }
                let best = scan.iter().filter_map(|s| s.1).fold(f64::INFINITY, f64::min);
                prop_assert!(sol.takeoff_speed <= best * (1.0 + 1e-9), "theta* speed {} above a scanned {}", sol.takeoff_speed, best);
                // theta* itself passes direct evaluation.
                prop_assert!(direct(sol.takeoff_angle_rad(), l, &lim_t, &lim_l, g, eps, &obstacles, -1e-7).is_some());
            }
            Err(why) => {
                let found = scan.iter().find(|s| s.1.is_some());
                prop_assert!(found.is_none(), "infeasible ({why:?}) but the scan flies at {} deg", found.map_or(0.0, |s| s.0.to_degrees()));
            }
        }
    }

    /// Hops along a segment (Proposition 4): no scanned angle needs fewer hops than N, and N
    /// hops at theta* are each feasible by direct evaluation.
    #[test]
    fn hops_along_a_segment_match_an_angle_scan(
        length in 0.5..120.0f64, slope_deg in -75.0..75.0f64,
        lim in arb_hop_limits(),
        g in prop_oneof![Just(1.62), Just(3.711), Just(9.81)],
    ) {
        let beta = deg(slope_deg);
        let l = Point2::new(length * beta.cos(), length * beta.sin());
        let tol = Tolerances { max_hops_per_edge: 1_000_000, ..Tolerances::default() };
        let result = hop::along_segment(Point2::new(0.0, 0.0), l, &PreparedLimits::new(lim), g, &tol);
        // Hops needed at angle theta, evaluated from a unit hop along the line.
        let hops_at = |th: f64| -> Option<f64> {
            let unit = Point2::new(beta.cos(), beta.sin());
            // The cones alone decide whether theta flies along the line at all.
            let cones = HopLimits { max_takeoff_speed: f64::INFINITY, max_landing_speed: f64::INFINITY, ..lim };
            direct(th, unit, &cones, &cones, g, 0.0, &[], -1e-12)?;
            let (s, c) = th.sin_cos();
            let v1_sq = g * unit.x * unit.x / (2.0 * c * c * (unit.x * s / c - unit.z));
            let r_t = lim.max_takeoff_speed.powi(2) / v1_sq;
            let landing_per_m = v1_sq - 2.0 * g * beta.sin();
            let r_l = if landing_per_m > 0.0 { lim.max_landing_speed.powi(2) / landing_per_m } else { f64::INFINITY };
            Some((length / r_t.min(r_l)).ceil())
        };
        let n = 3000;
        let step = (FRAC_PI_2 - beta) / f64::from(n);
        let scan: Vec<f64> = (1..n).filter_map(|i| hops_at(beta + f64::from(i) * step)).collect();
        match result {
            Ok(seg) => {
                let hops = f64::from(seg.hops);
                for &h in &scan {
                    prop_assert!(h >= hops - 1e-9 * hops, "a scanned angle needs {h} hops, fewer than {hops}");
                }
                let r = length / hops;
                let each = Point2::new(r * beta.cos(), r * beta.sin());
                prop_assert!(direct(seg.takeoff_angle_rad(), each, &lim, &lim, g, 0.0, &[], -1e-7).is_some(), "an equal hop at theta* is not feasible");
            }
            // More hops than an edge may take: no scanned angle needs fewer.
            Err(Infeasible::TooManyHops { hops }) => {
                let hops = hops as f64;
                prop_assert!(hops > f64::from(tol.max_hops_per_edge), "{hops} hops refused as too many");
                for &h in &scan {
                    prop_assert!(h >= hops - 1e-9 * hops, "a scanned angle needs {h} hops, fewer than {hops}");
                }
            }
            Err(why) => prop_assert!(scan.is_empty(), "infeasible ({why:?}) but {} scanned angles fly", scan.len()),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// No input makes NaN: extreme slopes, cones past 90 deg or below -90 deg, huge drops,
    /// nearly vertical lines of sight, nearly coincident points.
    #[test]
    fn outcomes_are_finite_for_any_input(
        dx in prop_oneof![0.0..1e-6f64, 1e-6..1e-3f64, 0.0..100.0f64],
        dz in prop_oneof![-1e3..1e3f64, -1e-6..1e-6f64],
        lim_t in arb_hop_limits(), lim_l in arb_hop_limits(),
        bumps in prop::collection::vec((0.0..1.0f64, -5.0..5.0f64), 0..4),
    ) {
        let l = Point2::new(dx, dz);
        let obstacles: Vec<Point2> = bumps.iter().map(|&(f, h)| Point2::new(f * dx, f * dz + h)).collect();
        let problem = ForwardHop { takeoff: Point2::new(0.0, 0.0), landing: l, takeoff_limits: lim_t, landing_limits: lim_l, gravity: 3.711, clearance: 0.05 };
        let tol = Tolerances::default();
        let finite_interval = |i: &hop::AngleInterval| !i.lower.tan.is_nan() && !i.upper.tan.is_nan();
        match hop::solve(&problem, obstacles, &tol) {
            Ok(s) => prop_assert!(s.takeoff_speed.is_finite() && s.tan_takeoff.is_finite() && finite_interval(&s.interval)),
            Err(Infeasible::Empty(i)) => prop_assert!(finite_interval(&i)),
            Err(Infeasible::TakeoffSpeedReach { max_range_m, .. } | Infeasible::LandingSpeedReach { max_range_m, .. }) => prop_assert!(!max_range_m.is_nan()),
            Err(_) => {}
        }
        if let Ok(seg) = hop::along_segment(Point2::new(0.0, 0.0), l, &PreparedLimits::new(lim_t), 3.711, &tol) {
            prop_assert!(seg.max_hop_range_m.is_finite() && seg.max_hop_range_m > 0.0 && seg.tan_takeoff.is_finite());
        }
    }
}

#[test]
fn downhill_cones_below_minus_90_are_clipped_before_any_tangent() {
    // A 30 deg downhill with slope-relative cones: landing [alpha - 90, alpha - 60] =
    // [-120, -90] has no forward direction; widening it to [-120, -80] leaves [-90, -80].
    let g = 3.711;
    let alpha = deg(-30.0);
    let l = Point2::new(5.0 * alpha.cos(), 5.0 * alpha.sin());
    let takeoff = cone_deg(30.0, 85.0);
    let tol = Tolerances::default();
    let none = limits(takeoff, cone_deg(-120.0, -90.0), 10.0, 10.0);
    let r = hop::along_segment(Point2::new(0.0, 0.0), l, &PreparedLimits::new(none), g, &tol);
    // [-120, -90] touches the half-plane only at -90: the interval collapses to theta -> 90.
    assert!(r.is_err(), "{r:?}");
    let some = limits(takeoff, cone_deg(-120.0, -80.0), 10.0, 10.0);
    let seg =
        hop::along_segment(Point2::new(0.0, 0.0), l, &PreparedLimits::new(some), g, &tol).unwrap();
    // tan(theta_l) = 2 tan(beta) - tan(theta) <= tan(-80 deg) needs theta >= atan(2 tan(-30) + tan(80)).
    let bound = (2.0 * alpha.tan() + deg(80.0).tan()).atan();
    assert!((seg.interval.lower.angle_rad() - bound).abs() < 1e-12);
    assert_eq!(seg.interval.lower.by, Constraint::LandingCone);
}

#[test]
fn a_drop_too_deep_for_the_landing_bound_is_out_of_reach() {
    let wide = limits(cone_deg(-89.0, 89.0), cone_deg(-89.0, 89.0), 3.0, 3.0);
    let hop = ForwardHop {
        takeoff: Point2::new(0.0, 10.0),
        landing: Point2::new(1.0, 0.0),
        takeoff_limits: wide,
        landing_limits: wide,
        gravity: 9.81,
        clearance: 0.0,
    };
    // Falling 10 m alone lands at sqrt(2 g h) = 14 m/s > 3 m/s.
    assert!(matches!(
        hop::solve(&hop, [], &Tolerances::default()),
        Err(Infeasible::LandingSpeedReach { .. })
    ));
}
