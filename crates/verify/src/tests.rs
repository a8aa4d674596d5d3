//! Tests of the arc checks, with arcs built from first principles here.

#![allow(clippy::unwrap_used)]

use super::*;
use saltus_geom::{Cone, HopLimits, SegmentLimits};

const G: f64 = 3.711;

fn deg(d: f64) -> f64 {
    d.to_radians()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Forward limits: take-off [60, 90] deg, landing [-90, -60] deg, speeds 10 m/s.
fn limits() -> HopLimits {
    HopLimits {
        takeoff: Cone::new(deg(60.0), deg(90.0)).unwrap(),
        max_takeoff_speed: 10.0,
        landing: Cone::new(deg(-90.0), deg(-60.0)).unwrap(),
        max_landing_speed: 10.0,
    }
}

fn chain_with(vertices: Vec<Point2>, limits: SegmentLimits, clearance: f64) -> Chain {
    let n = vertices.len() - 1;
    Chain::new(G, clearance, vertices, vec![limits; n]).unwrap()
}

fn flat(length: f64, reverse: Option<HopLimits>) -> Chain {
    chain_with(
        vec![Point2::new(0.0, 0.0), Point2::new(length, 0.0)],
        SegmentLimits { forward: limits(), reverse },
        0.05,
    )
}

/// The speed that takes a hop from `from` at `theta` through `to`:
/// `v^2 = g dx^2 / (2 cos^2(theta) (dx tan(theta) - dz))`.
fn speed_for(from: Point2, to: Point2, theta: f64) -> f64 {
    let (dx, dz) = (to.x - from.x, to.z - from.z);
    let c = theta.cos();
    (G * dx * dx / (2.0 * c * c * (dx * theta.tan() - dz))).sqrt()
}

fn hop_through(from: Point2, to: Point2, theta: f64) -> HopClaim {
    HopClaim {
        takeoff: from,
        landing: to,
        takeoff_angle_rad: theta,
        takeoff_speed: speed_for(from, to, theta),
    }
}

/// The flat-ground range of a 60-deg hop at 10 m/s.
fn range_60() -> f64 {
    100.0 * deg(120.0).sin() / G
}

fn hop_60(v: f64) -> HopClaim {
    HopClaim {
        takeoff: Point2::new(0.0, 0.0),
        landing: Point2::new(range_60(), 0.0),
        takeoff_angle_rad: deg(60.0),
        takeoff_speed: v,
    }
}

fn tol() -> CheckTolerances {
    CheckTolerances::default()
}

fn has(violations: &[Violation], pred: impl Fn(&Violation) -> bool) -> bool {
    violations.iter().any(pred)
}

#[test]
fn default_tolerances_are_as_documented() {
    let t = tol();
    assert!(close(t.position_m, 1e-6, 0.0));
    assert!(close(t.angle_rad, 1e-9, 0.0));
    assert!(close(t.speed_rel, 1e-9, 0.0));
    assert!(close(t.clearance_m, 1e-7, 0.0));
}

#[test]
fn flat_hop_at_sixty_degrees_passes() {
    assert!(close(range_60(), 23.336, 1e-3));
    let report = check_hop(&flat(40.0, None), &hop_60(10.0), &tol()).unwrap();
    assert_eq!(report.direction, Direction::Forward);
    assert!(close(report.landing_angle_rad, deg(-60.0), 1e-12));
    assert!(close(report.landing_speed, 10.0, 1e-12));
    let t = 2.0 * 10.0 * deg(60.0).sin() / G;
    assert!(close(report.flight_time_s, t, 1e-12));
    assert!(close(report.apex.x, range_60() / 2.0, 1e-9));
    assert!(close(report.apex.z, 100.0 * deg(60.0).sin().powi(2) / (2.0 * G), 1e-9));
    assert_eq!(report.min_vertex_clearance_m, None);
    assert_eq!((report.takeoff_segment, report.landing_segment), (0, 0));
}

#[test]
fn too_fast_a_hop_fails_its_speed_bounds() {
    let chain = flat(40.0, None);
    let v = check_hop(&chain, &hop_60(10.01), &tol()).unwrap_err();
    assert!(has(
        &v,
        |v| matches!(v, Violation::TakeoffSpeed { speed, max } if close(*speed, 10.01, 0.0) && close(*max, 10.0, 0.0))
    ));
    assert!(has(&v, |v| matches!(v, Violation::MissesLanding { miss_m } if *miss_m > 0.0)));
    // Landing where that arc really lands: only the speeds are wrong.
    let mut hop = hop_60(10.01);
    hop.landing.x = 10.01 * 10.01 * deg(120.0).sin() / G;
    let v = check_hop(&chain, &hop, &tol()).unwrap_err();
    assert!(has(&v, |v| matches!(v, Violation::TakeoffSpeed { .. })));
    assert!(has(
        &v,
        |v| matches!(v, Violation::LandingSpeed { speed, .. } if close(*speed, 10.01, 1e-9))
    ));
    assert!(!has(&v, |v| matches!(v, Violation::MissesLanding { .. })));
    assert_eq!(v.len(), 2, "{v:?}");
}

#[test]
fn a_speed_within_its_relative_tolerance_passes() {
    let chain = flat(40.0, None);
    let v = 10.0 * (1.0 + 0.5e-9);
    let mut hop = hop_60(v);
    hop.landing.x = v * v * deg(120.0).sin() / G;
    assert!(check_hop(&chain, &hop, &tol()).is_ok());
}

#[test]
fn a_forty_five_degree_hop_fails_its_cones() {
    let hop = HopClaim {
        takeoff: Point2::new(0.0, 0.0),
        landing: Point2::new(100.0 / G, 0.0),
        takeoff_angle_rad: deg(45.0),
        takeoff_speed: 10.0,
    };
    let v = check_hop(&flat(40.0, None), &hop, &tol()).unwrap_err();
    assert!(has(&v, |v| matches!(v, Violation::TakeoffAngle { angle_rad, margin_rad }
        if close(*angle_rad, deg(45.0), 1e-12) && close(*margin_rad, deg(-15.0), 1e-9))));
    assert!(has(&v, |v| matches!(v, Violation::LandingAngle { angle_rad, margin_rad }
        if close(*angle_rad, deg(-45.0), 1e-9) && close(*margin_rad, deg(-15.0), 1e-9))));
    assert!(!has(&v, |v| matches!(v, Violation::MissesLanding { .. })));
    let message = v[0].to_string();
    assert!(
        message.contains("45.000000 deg") && message.contains("15.000000 deg outside"),
        "{message}"
    );
}

/// A flat chain with a narrow spike at x = 10 of height `h`.
fn spiked(h: f64) -> Chain {
    chain_with(
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(9.9, 0.0),
            Point2::new(10.0, h),
            Point2::new(10.1, 0.0),
            Point2::new(40.0, 0.0),
        ],
        SegmentLimits { forward: limits(), reverse: None },
        0.05,
    )
}

/// Height of the 60-deg, 10 m/s arc from the origin at `x`.
fn arc_60_z(x: f64) -> f64 {
    let c = deg(60.0).cos();
    x * deg(60.0).tan() - G * x * x / (2.0 * 100.0 * c * c)
}

#[test]
fn a_spike_below_the_clearance_is_caught() {
    let z = arc_60_z(10.0);
    let v = check_hop(&spiked(z - 0.03), &hop_60(10.0), &tol()).unwrap_err();
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(matches!(v[0], Violation::Clearance { vertex: 2, clearance_m, required_m }
        if close(clearance_m, 0.03, 1e-9) && close(required_m, 0.05, 0.0)));
    // Enough room: passes, and reports the spike's clearance as the smallest.
    let report = check_hop(&spiked(z - 0.06), &hop_60(10.0), &tol()).unwrap();
    assert!(close(report.min_vertex_clearance_m.unwrap(), 0.06, 1e-9));
}

#[test]
fn a_spike_through_the_arc_crosses_its_segments() {
    let z = arc_60_z(10.0);
    let v = check_hop(&spiked(z + 0.03), &hop_60(10.0), &tol()).unwrap_err();
    assert!(has(
        &v,
        |v| matches!(v, Violation::Clearance { vertex: 2, clearance_m, .. } if *clearance_m < 0.0)
    ));
    assert!(has(
        &v,
        |v| matches!(v, Violation::CrossesSegment { segment: 1, x } if *x > 9.9 && *x < 10.0)
    ));
    assert!(has(
        &v,
        |v| matches!(v, Violation::CrossesSegment { segment: 2, x } if *x > 10.0 && *x < 10.1)
    ));
}

#[test]
fn a_mirrored_reverse_hop_passes_and_needs_reverse_limits() {
    let mirrored = limits().mirrored_x();
    assert!(close(mirrored.takeoff.min_rad(), deg(90.0), 1e-12));
    assert!(close(mirrored.takeoff.max_rad(), deg(120.0), 1e-12));
    assert!(close(mirrored.landing.margin_rad(deg(-120.0)), 0.0, 1e-12));
    let hop = HopClaim {
        takeoff: Point2::new(40.0, 0.0),
        landing: Point2::new(40.0 - range_60(), 0.0),
        takeoff_angle_rad: deg(120.0),
        takeoff_speed: 10.0,
    };
    let report = check_hop(&flat(40.0, Some(mirrored)), &hop, &tol()).unwrap();
    assert_eq!(report.direction, Direction::Reverse);
    assert!(close(report.landing_angle_rad, deg(-120.0), 1e-12));
    assert!(close(report.apex.x, 40.0 - range_60() / 2.0, 1e-9));
    assert_eq!((report.takeoff_segment, report.landing_segment), (0, 0));

    let v = check_hop(&flat(40.0, None), &hop, &tol()).unwrap_err();
    assert!(has(&v, |v| *v
        == Violation::NoLimits { which: HopEnd::Takeoff, direction: Direction::Reverse }));
    assert!(has(&v, |v| *v
        == Violation::NoLimits { which: HopEnd::Landing, direction: Direction::Reverse }));

    // A forward angle toward a landing on the left goes the wrong way.
    let wrong = HopClaim { takeoff_angle_rad: deg(60.0), ..hop };
    let v = check_hop(&flat(40.0, Some(mirrored)), &wrong, &tol()).unwrap_err();
    assert_eq!(v, vec![Violation::WrongWay]);
}

/// A ramp up to (10, 5), then a steep drop to (20, -20); wide cones, fast bounds.
fn ramp() -> Chain {
    let wide = HopLimits {
        takeoff: Cone::new(deg(10.0), deg(170.0)).unwrap(),
        max_takeoff_speed: 100.0,
        landing: Cone::new(deg(-180.0), deg(0.0)).unwrap(),
        max_landing_speed: 100.0,
    };
    chain_with(
        vec![Point2::new(0.0, 0.0), Point2::new(10.0, 5.0), Point2::new(20.0, -20.0)],
        SegmentLimits { forward: wide, reverse: None },
        0.05,
    )
}

#[test]
fn taking_off_below_the_ramp_slope_goes_into_the_ground() {
    let (from, to) = (Point2::new(2.0, 1.0), Point2::new(18.0, -15.0));
    // The steep control hop clears the crest.
    assert!(check_hop(&ramp(), &hop_through(from, to, deg(70.0)), &tol()).is_ok());
    // 20 deg is inside the cone but below the 26.6-deg ramp.
    let v = check_hop(&ramp(), &hop_through(from, to, deg(20.0)), &tol()).unwrap_err();
    assert!(!has(&v, |v| matches!(
        v,
        Violation::TakeoffAngle { .. } | Violation::MissesLanding { .. }
    )));
    assert!(has(&v, |v| matches!(v, Violation::CrossesSegment { segment: 0, .. })));
    assert!(has(&v, |v| matches!(v, Violation::Clearance { vertex: 1, .. })));
}

#[test]
fn the_crossing_check_works_without_a_vertex_between() {
    // Take off from the ramp just below its crest and land just past it: no vertex lies
    // strictly between when both ends are on segment 0, so only the crossing check can see
    // a hop that starts below the ramp slope.
    let chain = ramp();
    let (from, to) = (Point2::new(2.0, 1.0), Point2::new(8.0, 4.0));
    let v = check_hop(&chain, &hop_through(from, to, deg(20.0)), &tol());
    // dx tan(20) < dz: no such arc exists at 20 deg, the speed is NaN.
    assert_eq!(v.unwrap_err(), vec![Violation::NotFinite]);
    // Claim the arc anyway with some speed: it misses and goes below the ramp.
    let hop =
        HopClaim { takeoff: from, landing: to, takeoff_angle_rad: deg(20.0), takeoff_speed: 9.0 };
    let v = check_hop(&chain, &hop, &tol()).unwrap_err();
    assert!(has(&v, |v| matches!(v, Violation::MissesLanding { .. })));
    assert!(has(&v, |v| matches!(v, Violation::CrossesSegment { segment: 0, .. })));
    assert!(!has(&v, |v| matches!(v, Violation::Clearance { .. })));
}

#[test]
fn paths_join_start_and_goal() {
    let chain = flat(50.0, None);
    let r = range_60();
    let first = hop_60(10.0);
    let second =
        HopClaim { takeoff: Point2::new(r, 0.0), landing: Point2::new(2.0 * r, 0.0), ..first };
    let (start, goal) = (Point2::new(0.0, 0.0), Point2::new(2.0 * r, 0.0));
    let reports = check_path(&chain, start, goal, &[first, second], &tol()).unwrap();
    assert_eq!(reports.len(), 2);

    // The second hop takes off 1 cm past the first landing.
    let shifted = HopClaim {
        takeoff: Point2::new(r + 0.01, 0.0),
        landing: Point2::new(2.0 * r + 0.01, 0.0),
        ..first
    };
    let e = check_path(&chain, start, shifted.landing, &[first, shifted], &tol()).unwrap_err();
    assert!(
        matches!(e, PathViolation::Gap { index: 1, distance_m } if close(distance_m, 0.01, 1e-9))
    );
    let e = check_path(&chain, Point2::new(1.0, 0.0), goal, &[first, second], &tol()).unwrap_err();
    assert!(matches!(e, PathViolation::Gap { index: 0, .. }));

    let e = check_path(&chain, start, Point2::new(2.0 * r + 0.5, 0.0), &[first, second], &tol())
        .unwrap_err();
    assert!(matches!(e, PathViolation::EndsOffGoal { distance_m } if close(distance_m, 0.5, 1e-9)));

    let fast = HopClaim { takeoff_speed: 10.01, ..second };
    let e = check_path(&chain, start, goal, &[first, fast], &tol()).unwrap_err();
    assert!(matches!(&e, PathViolation::Hop { index: 1, violations } if !violations.is_empty()));
    assert!(e.to_string().starts_with("hop 1: "), "{e}");

    assert_eq!(check_path(&chain, start, start, &[], &tol()), Ok(Vec::new()));
    let e = check_path(&chain, start, goal, &[], &tol()).unwrap_err();
    assert!(
        matches!(e, PathViolation::EmptyButApart { distance_m } if close(distance_m, 2.0 * r, 1e-9))
    );
}

#[test]
fn degenerate_claims_are_violations() {
    let chain = flat(40.0, None);
    let base = hop_60(10.0);
    let v = check_hop(&chain, &HopClaim { takeoff_speed: f64::NAN, ..base }, &tol()).unwrap_err();
    assert_eq!(v, vec![Violation::NotFinite]);
    let v = check_hop(&chain, &HopClaim { takeoff_angle_rad: f64::INFINITY, ..base }, &tol());
    assert_eq!(v.unwrap_err(), vec![Violation::NotFinite]);

    let v = check_hop(&chain, &HopClaim { takeoff_speed: 0.0, ..base }, &tol()).unwrap_err();
    assert!(has(&v, |v| matches!(v, Violation::SpeedNotPositive { .. })));
    let v = check_hop(&chain, &HopClaim { takeoff_speed: -10.0, ..base }, &tol()).unwrap_err();
    assert!(has(&v, |v| matches!(v, Violation::SpeedNotPositive { .. })));

    let vertical = HopClaim { takeoff_angle_rad: std::f64::consts::FRAC_PI_2, ..base };
    let v = check_hop(&chain, &vertical, &tol()).unwrap_err();
    assert!(has(&v, |v| matches!(
        v,
        Violation::NoHorizontalMotion | Violation::MissesLanding { .. }
    )));

    let in_place = HopClaim { landing: base.takeoff, ..base };
    let v = check_hop(&chain, &in_place, &tol()).unwrap_err();
    assert_eq!(v, vec![Violation::NoHorizontalMotion]);

    let off = HopClaim { landing: Point2::new(range_60(), 0.5), ..base };
    let v = check_hop(&chain, &off, &tol()).unwrap_err();
    assert!(has(
        &v,
        |v| matches!(v, Violation::NotOnChain { which: HopEnd::Landing, distance_m } if close(*distance_m, 0.5, 1e-12))
    ));
    let outside = HopClaim { takeoff: Point2::new(-3.0, 4.0), ..base };
    let v = check_hop(&chain, &outside, &tol()).unwrap_err();
    assert!(has(
        &v,
        |v| matches!(v, Violation::NotOnChain { which: HopEnd::Takeoff, distance_m } if close(*distance_m, 5.0, 1e-12))
    ));
}

#[test]
fn no_input_panics() {
    let chains = [flat(40.0, None), flat(40.0, Some(limits().mirrored_x())), ramp(), spiked(7.0)];
    let values = [
        0.0,
        -0.0,
        1e-300,
        -1e-300,
        1.0,
        -1.0,
        23.0,
        1e300,
        -1e300,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::PI,
    ];
    let tolerances = [
        tol(),
        CheckTolerances {
            position_m: f64::NAN,
            angle_rad: -1.0,
            speed_rel: f64::INFINITY,
            clearance_m: 0.0,
        },
    ];
    for chain in &chains {
        for t in &tolerances {
            for &a in &values {
                for &b in &values {
                    let hops = [
                        HopClaim {
                            takeoff: Point2::new(a, 0.0),
                            landing: Point2::new(b, 0.0),
                            takeoff_angle_rad: 1.0,
                            takeoff_speed: 10.0,
                        },
                        HopClaim {
                            takeoff: Point2::new(0.0, 0.0),
                            landing: Point2::new(20.0, 0.0),
                            takeoff_angle_rad: a,
                            takeoff_speed: b,
                        },
                        HopClaim {
                            takeoff: Point2::new(0.0, a),
                            landing: Point2::new(20.0, b),
                            takeoff_angle_rad: 1.0,
                            takeoff_speed: 10.0,
                        },
                    ];
                    for hop in &hops {
                        if let Err(v) = check_hop(chain, hop, t) {
                            assert!(!v.is_empty());
                            for violation in &v {
                                let _ = violation.to_string();
                            }
                        }
                    }
                    let _ = check_path(chain, Point2::new(a, b), Point2::new(b, a), &hops, t);
                }
            }
        }
    }
}

#[test]
fn angles_are_principal() {
    assert!(close(principal(-PI), PI, 0.0));
    assert!(close(principal(3.0 * PI), PI, 1e-12));
    assert!(close(principal(deg(-60.0)), deg(-60.0), 0.0));
    assert!(close(principal(deg(420.0)), deg(60.0), 1e-12));
}

#[test]
fn roots_of_the_clearance_quadratic() {
    // d = 1 + 0 w - w^2: roots +-1.
    let mut r: Vec<f64> = concave_roots(1.0, 0.0, 1.0).into_iter().flatten().collect();
    r.sort_by(f64::total_cmp);
    assert!(close(r[0], -1.0, 1e-15) && close(r[1], 1.0, 1e-15));
    // d = 1e-20 + 1 w - 1e-3 w^2: a tiny root near -1e-20 kept without cancellation.
    let r: Vec<f64> = concave_roots(1e-20, 1.0, 1e-3).into_iter().flatten().collect();
    assert!(
        r.iter().any(|&w| close(w, -1e-20, 1e-30)) && r.iter().any(|&w| close(w, 1000.0, 1e-9))
    );
    // d = -1 - w^2: none.
    assert_eq!(concave_roots(-1.0, 0.0, 1.0), [None, None]);
}

/// A flat chain with a vertex every metre from -500 to 500 m, vertex `raised` (if any) lifted
/// by `h`.
fn long_flat(raised: Option<(usize, f64)>) -> Chain {
    let vertices = (-500..=500)
        .enumerate()
        .map(|(i, x)| {
            let z = raised.filter(|r| r.0 == i).map_or(0.0, |r| r.1);
            Point2::new(f64::from(x), z)
        })
        .collect();
    chain_with(vertices, SegmentLimits { forward: limits(), reverse: None }, 0.05)
}

#[test]
fn on_a_long_chain_every_vertex_under_the_arc_is_read_and_no_other() {
    // From the vertex at 0 m (index 500) to 23.3 m: vertices 1 to 23 m are under the arc.
    let hop = hop_60(10.0);
    assert!(check_hop(&long_flat(None), &hop, &tol()).is_ok());
    for x in 1..=23 {
        let i = 500 + x;
        let low = arc_60_z(f64::from(x as u32)) - 0.03;
        let v = check_hop(&long_flat(Some((i, low))), &hop, &tol()).unwrap_err();
        assert!(
            v.iter().any(|v| matches!(v, Violation::Clearance { vertex, .. } if *vertex == i)),
            "{x} m: {v:?}"
        );
    }
    // Through the arc over the last metre: both segments beside the vertex at 23 m cross it.
    let v = check_hop(&long_flat(Some((523, 1.0))), &hop, &tol()).unwrap_err();
    for segment in [522, 523] {
        assert!(
            v.iter().any(
                |v| matches!(v, Violation::CrossesSegment { segment: s, .. } if *s == segment)
            ),
            "segment {segment}: {v:?}"
        );
    }
    // Far from the arc, whatever its height, a vertex changes nothing.
    for i in [0, 250, 498, 526, 1000] {
        assert!(check_hop(&long_flat(Some((i, 50.0))), &hop, &tol()).is_ok(), "vertex {i}");
    }
}
