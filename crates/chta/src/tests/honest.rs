//! Honest answers: narrow windows found by the automatic resolution (checked against a
//! brute-force scan of take-off points), no plan that fails the independent check on any
//! legal chain (zero clearance, walls, tiny and huge scales, both splits), a sound lower
//! bound on the hop count and sound proofs of infeasibility.

use super::support;

use crate::{Infeasibility, Options, Outcome, Plan, PlanError, Refusal, Resolution, Split, plan};
use proptest::prelude::*;
use saltus_geom::{Chain, Cone, HopLimits, Point2, SegmentLimits};
use support::{RelativeLimits, arb_limits, cone_deg, deg, direct, verify};

/// A chain whose only way to the goal is one hop from a window of take-off points of width
/// `window_m` starting at x = `window_at_m` on a long flat segment: flat ground at a fixed
/// take-off angle, then a wall up to the goal on its top vertex, whose landing cone admits
/// only arrivals from take-off points at most as far as the window's near end. The speed
/// bound sets the far end.
struct Windowed {
    chain: Chain,
    goal: Point2,
    theta: f64,
    speed: f64,
    /// The longest hop along the flat ground, m.
    along_m: f64,
}

fn windowed(
    g: f64,
    theta_deg: f64,
    height_share: f64,
    window_at_m: f64,
    window_m: f64,
) -> Option<Windowed> {
    let (theta, v) = (deg(theta_deg), 10.0);
    let t = theta.tan();
    let h = height_share * v * v * theta.sin().powi(2) / (2.0 * g);
    // g (1 + t^2) D^2 - 2 v^2 t D + 2 v^2 H <= 0: the take-off speed bound, D in [d1, d2].
    let (a, b, c) = (g * (1.0 + t * t), -2.0 * v * v * t, 2.0 * v * v * h);
    let disc = b * b - 4.0 * a * c;
    let d2 = (-b + disc.sqrt()) / (2.0 * a);
    let d1 = c / (a * d2);
    if !(window_m < 0.5 * (d2 - d1)) {
        return None;
    }
    // tan(theta_l) = 2 H / D - t <= tan(theta_l_max) for D >= d2 - w.
    let landing_max = (2.0 * h / (d2 - window_m) - t).atan();
    let wall_dx = 0.17 * h;
    let goal = Point2::new(window_at_m + d2, h);
    let wall_foot = goal.x - wall_dx;
    let flat = HopLimits {
        takeoff: cone_deg(theta_deg, theta_deg),
        max_takeoff_speed: v,
        landing: cone_deg(-theta_deg - 5.0, -theta_deg + 5.0),
        max_landing_speed: v,
    };
    let wall = HopLimits {
        takeoff: cone_deg(95.0, 100.0),
        max_takeoff_speed: v,
        landing: super_cone(landing_max),
        max_landing_speed: v,
    };
    let top = HopLimits { landing: cone_deg(95.0, 100.0), ..wall };
    let chain = Chain::new(
        g,
        0.05,
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(wall_foot, 0.0),
            goal,
            Point2::new(goal.x + 1.0, h),
        ],
        [flat, wall, top]
            .into_iter()
            .map(|forward| SegmentLimits { forward, reverse: None })
            .collect(),
    )
    .ok()?;
    let along_m = v * v * (2.0 * theta).sin() / g;
    Some(Windowed { chain, goal, theta, speed: v, along_m })
}

/// The landing cone [-90 deg, max].
fn super_cone(max_rad: f64) -> saltus_geom::Cone {
    saltus_geom::Cone::new(deg(-90.0), max_rad).unwrap()
}

/// The take-off points of the flat segment from which one hop at the fixed angle reaches the
/// goal, found by evaluating arcs directly at `steps` points of [lo, hi].
fn scan_window(w: &Windowed, lo: f64, hi: f64, steps: usize) -> Option<(f64, f64)> {
    let limits = |s: usize| w.chain.segments()[s].forward;
    let (flat, wall) = (limits(0), limits(1));
    let foot = w.chain.vertices()[1];
    let mut found: Option<(f64, f64)> = None;
    for i in 0..=steps {
        let x = lo + (hi - lo) * i as f64 / steps as f64;
        let l = Point2::new(w.goal.x - x, w.goal.z);
        let obstacles = [Point2::new(foot.x - x, foot.z)];
        if direct(w.theta, l, &flat, &wall, w.chain.gravity(), 0.05, &obstacles, 0.0)
            .is_some_and(|v| v <= w.speed)
        {
            found = Some(found.map_or((x, x), |(a, _)| (a, x)));
        }
    }
    found
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    /// Windows from 1 mm to 1 m anywhere on segments up to 60 m long: the automatic resolution
    /// finds the path through them with the fewest hops the brute-force scan allows.
    #[test]
    fn narrow_windows_anywhere_on_long_segments_are_found(
        g in prop_oneof![Just(3.711), Just(9.81)],
        theta_deg in 35.0..60.0f64,
        height_share in 0.2..0.8f64,
        log_window in -3.0..0.0f64,
        place in 0.0..1.0f64,
        hops_before in 0u32..4,
    ) {
        let window_m = 10f64.powf(log_window);
        let along = 100.0 * (2.0 * deg(theta_deg)).sin() / g;
        // The window within one run of along-segment hops, so that its near and far ends
        // need the same number of them.
        let room = along - window_m - 0.02;
        prop_assume!(room > 0.0);
        let at = f64::from(hops_before) * along + 0.01 + place * room;
        let Some(w) = windowed(g, theta_deg, height_share, at, window_m) else {
            return Err(TestCaseError::reject("no window of that width at this height"));
        };
        // The scan confirms the construction: feasible exactly on [at, at + window].
        let step = window_m / 200.0;
        let (lo, hi) = scan_window(&w, at - 20.0 * step, at + window_m + 20.0 * step, 240).unwrap();
        prop_assert!((lo - at).abs() <= 2.0 * step && (hi - at - window_m).abs() <= 2.0 * step,
            "scan found [{lo}, {hi}] for [{at}, {}]", at + window_m);
        let p = plan(&w.chain, Point2::new(0.0, 0.0), w.goal, &Options::default()).unwrap();
        prop_assert!(verify(&w.chain, &p).is_ok());
        let expected = if at > 0.0 { (at / w.along_m).ceil() as usize } else { 0 } + 1;
        prop_assert_eq!(p.hops().len(), expected, "window {} m at {} m: {:?}", window_m, at, p.rounds);
        prop_assert!(p.lower_bound_hops as usize <= expected);
    }
}

/// A random legal chain with what breaks careless planners: walls narrower than the node
/// spacing, zero clearance, a scale from millimetres to kilometres.
#[derive(Clone, Debug)]
struct Hostile {
    chain: Chain,
    start: Point2,
    goal: Point2,
    k: Option<usize>,
    split: Split,
}

fn arb_hostile() -> impl Strategy<Value = Hostile> {
    let segment = prop_oneof![
        3 => (0.3..9.0f64, -60.0..60.0f64).prop_map(|(dx, slope)| (dx, dx * deg(slope).tan())),
        1 => (-9.0..-2.0f64, 0.2..5.0f64, any::<bool>())
            .prop_map(|(e, dz, up)| (10f64.powf(e), if up { dz } else { -dz })),
    ];
    (
        prop::collection::vec((segment, arb_limits()), 1..=6),
        prop_oneof![Just(0.0), 0.0..0.1f64],
        prop_oneof![Just(1e-3), Just(1.0), Just(1e3)],
        // k = 2500: nodes 1e-9 (k + 1) m apart across a wall, as the review's case.
        prop_oneof![3 => Just(None), 4 => (0usize..40).prop_map(Some), 1 => Just(Some(2500))],
        any::<bool>(),
        (0.0..1.0f64, 0.0..1.0f64),
    )
        .prop_filter_map("a legal chain", |(segs, eps, scale, k, paper, (fs, fg))| {
            let mut vertices = vec![Point2::new(0.0, 0.0)];
            let mut limits = Vec::new();
            for ((dx, dz), l) in segs {
                let last = *vertices.last()?;
                vertices.push(Point2::new(last.x + dx * scale, last.z + dz * scale));
                let alpha = dz.atan2(dx).to_degrees();
                let l = RelativeLimits {
                    max_takeoff_speed: l.max_takeoff_speed * scale.sqrt(),
                    max_landing_speed: l.max_landing_speed * scale.sqrt(),
                    ..l
                };
                limits.push(SegmentLimits {
                    forward: l.forward(alpha),
                    reverse: Some(l.reverse(alpha)),
                });
            }
            let chain = Chain::new(9.81, eps * scale, vertices, limits).ok()?;
            let at = |f: f64| {
                let v = chain.vertices();
                let x = v[0].x + f * (v[v.len() - 1].x - v[0].x);
                let i = v.partition_point(|p| p.x <= x).clamp(1, v.len() - 1);
                let (a, b) = (v[i - 1], v[i]);
                let u = ((x - a.x) / (b.x - a.x)).clamp(0.0, 1.0);
                Point2::new(a.x + u * (b.x - a.x), a.z + u * (b.z - a.z))
            };
            let (start, goal) = (at(fs), at(fg));
            let split = if paper { Split::Paper } else { Split::Equal };
            Some(Hostile { chain, start, goal, k, split })
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// On any legal chain a plan is a valid answer or an error of the input, never an
    /// internal inconsistency, and every hop it prints passes the independent check.
    #[test]
    fn legal_chains_never_give_an_internal_error(m in arb_hostile()) {
        let resolution = m.k.map_or(Options::default().resolution, Resolution::Fixed);
        let options = Options { resolution, split: m.split, ..Options::default() };
        match plan(&m.chain, m.start, m.goal, &options) {
            Ok(p) => {
                if let Err(v) = verify(&m.chain, &p) {
                    return Err(TestCaseError::fail(format!("{v}\nplan: {:#?}", p.hops())));
                }
                if p.is_feasible() {
                    prop_assert!(p.hops().len() as u64 >= p.lower_bound_hops);
                }
            }
            Err(PlanError::Inconsistent(why)) => return Err(TestCaseError::fail(why.to_string())),
            // Walls under the length tolerance and off-chain ends are input errors.
            Err(_) => {}
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// A "proven" infeasible plan stays infeasible at a far finer resolution, and no feasible
    /// plan at any resolution has fewer hops than the lower bound.
    #[test]
    fn proofs_and_lower_bounds_hold_at_finer_resolutions(
        m in support::arb_mission(6, false),
    ) {
        let p = plan(&m.chain, m.start, m.goal, &Options::default()).unwrap();
        let fine = Options { resolution: Resolution::Fixed(63), ..Options::default() };
        let q = plan(&m.chain, m.start, m.goal, &fine).unwrap();
        if let Outcome::Infeasible(u) = &p.outcome
            && matches!(u.why, Infeasibility::Proven(_))
        {
            prop_assert!(!q.is_feasible(), "proven infeasible, yet k = 63 finds {:?}", q.hops());
        }
        if q.is_feasible() {
            prop_assert!(q.hops().len() as u64 >= p.lower_bound_hops);
        }
    }
}

/// tools/fuzz's chain with a vertex at z = 65536 m (tests/fuzz/regressions/chain/): thousands
/// of hops up a segment 6 m wide, each nearly vertical, one of which the checker found
/// 8e-6 deg outside its landing cone.
#[test]
fn nearly_vertical_hops_up_a_tall_segment_pass_the_checker() {
    let path = saltus_testkit::repo_root()
        .join("tests/fuzz/regressions/chain/landing-angle-8e-6-deg-outside-its-cone.json");
    let (chain, start, goal) = support::chain_json::parse(&std::fs::read_to_string(path).unwrap());
    let p = plan(&chain, start, goal, &Options::default()).unwrap();
    assert!(p.is_feasible(), "{:?}", p.outcome);
    let worst = p.hops().iter().map(|h| h.margins.landing_cone_rad).fold(f64::INFINITY, f64::min);
    // The planner evaluates each printed hop as the check does, and keeps inside by 1e-10.
    assert!(worst >= -1e-10, "least landing margin the planner reports: {worst:e} rad");
    if let Err(v) = verify(&chain, &p) {
        panic!(
            "{v}\nhops: {}, least landing margin the planner reports: {worst:e} rad",
            p.hops().len()
        );
    }
}

/// A wall of `height_m` over `width_m` between two short flat stretches, the whole chain
/// shifted by `offset`: edges along the wall of thousands of nearly vertical hops, at
/// coordinates where a metre has few bits to spare.
fn tall_wall(
    height_m: f64,
    width_m: f64,
    offset: (f64, f64),
    limits: [RelativeLimits; 3],
    up: bool,
) -> Option<(Chain, Point2, Point2)> {
    let (x0, z0) = offset;
    let h = if up { height_m } else { -height_m };
    let steps = [(1.0, 0.0), (width_m, h), (1.0, 0.0)];
    let mut vertices = vec![Point2::new(x0, z0)];
    let mut segments = Vec::new();
    for (i, ((dx, dz), mut l)) in steps.into_iter().zip(limits).enumerate() {
        if i == 1 {
            // A take-off cone that reaches past the wall's own direction (the fuzzed case:
            // [alpha - 27, alpha + 3] deg), else no hop climbs it.
            l.takeoff_offset_deg -= 45.0;
        }
        let last = *vertices.last()?;
        vertices.push(Point2::new(last.x + dx, last.z + dz));
        let alpha = dz.atan2(dx).to_degrees();
        segments.push(SegmentLimits { forward: l.forward(alpha), reverse: Some(l.reverse(alpha)) });
    }
    let chain = Chain::new(3.711, 0.05, vertices.clone(), segments).ok()?;
    Some((chain, vertices[0], vertices[3]))
}

/// Limits relative to the slope: take-off offset and width, landing drop and width (deg),
/// take-off and landing speed bounds (m/s), as the property test below draws them.
fn relative(takeoff: [f64; 2], landing: [f64; 2], speeds: [f64; 2]) -> RelativeLimits {
    RelativeLimits {
        takeoff_offset_deg: takeoff[0],
        takeoff_width_deg: takeoff[1],
        landing_drop_deg: landing[0],
        landing_width_deg: landing[1],
        max_takeoff_speed: speeds[0],
        max_landing_speed: speeds[1],
    }
}

/// The plan up a [`tall_wall`] from the origin, which the independent check must pass.
fn checked_plan_up(height_m: f64, width_m: f64, limits: [RelativeLimits; 3]) -> Plan {
    let (chain, start, goal) = tall_wall(height_m, width_m, (0.0, 0.0), limits, true).unwrap();
    let p = plan(&chain, start, goal, &Options::default()).unwrap();
    verify(&chain, &p).unwrap();
    p
}

/// Found by the property test below on 2026-12-15 (issue 15): up a 51 km wall the
/// line of sight is 0.009 deg from vertical, and one bit of the take-off angle swings the
/// landing angle by 3e-8 rad, more than the 2-deg landing cone's width in take-off angles.
/// The 111 693-hop plan had hop 1615 land 2e-6 deg outside its cone (`saltus chta` exited 3).
/// The search now sets such an edge aside and plans without it.
#[test]
fn a_hop_up_a_51_km_wall_that_no_angle_prints_is_planned_around() {
    let limits = [
        relative(
            [60.862801796272954, 65.52045561051277],
            [0.0, 2.0],
            [8.220623333362978, 2.3227916784983704],
        ),
        relative(
            [0.0, 68.21199467073923],
            [-18.862168673006522, 2.0],
            [1.8477824634410696, 2.1300819547849983],
        ),
        relative(
            [56.462032624481644, 2.0],
            [0.0, 50.14157299010313],
            [4.554817635016251, 1.1559070441562966],
        ),
    ];
    let p = checked_plan_up(51374.841289494056, 8.166009915310898, limits);
    assert!(
        p.rounds.iter().any(|r| r.unprintable_edges > 0),
        "the edge with the unprintable hop is no longer taken: {:?}",
        p.rounds
    );
}

/// Found by the property test below with 5 000 cases on 2026-12-24: up a 61.6 km wall 2 m
/// wide each edge climbs it in some 65 772 hops, each within 1e-8 of the longest, where the
/// take-off interval closes on one angle; none of them printed inside its 2-deg landing
/// cone, and after 64 edges set aside the plan failed with "no printable plan". Now once
/// three edges along one segment could not be printed, every edge along it takes one hop
/// more, and those hops print.
#[test]
fn edges_up_a_wall_whose_fewest_hops_do_not_print_take_one_more() {
    let limits = [
        relative(
            [4.587649386374184, 15.384932585355703],
            [0.0, 2.0],
            [4.043462588841645, 5.689786340324516],
        ),
        relative(
            [0.0, 69.19196414967185],
            [-2.512367054406384, 2.0],
            [1.5111069563133128, 5.211753320336994],
        ),
        relative(
            [53.48048873776352, 29.54569731444471],
            [0.0, 35.30126305737075],
            [3.5800560437504694, 9.690466347978745],
        ),
    ];
    let p = checked_plan_up(61572.124013752255, 2.0, limits);
    assert!(p.is_feasible(), "{:?}", p.outcome);
    let changed: Vec<usize> = p.rounds.iter().map(|r| r.unprintable_edges).collect();
    // One search per change: a few, not one for each of the wall's edges.
    assert!(changed.iter().any(|&n| n > 0) && changed.iter().all(|&n| n <= 6), "{changed:?}");
}

/// Found by `legal_chains_never_give_an_internal_error` on 2026-12-24: a chain under 7 mm
/// long whose second segment lands forward hops only when they come down vertically, so each
/// hop along it covers under 1e-7 m. The plan of 1 592 hops printed the first dozen from its
/// first vertex landing within 1e-6 m of that vertex, where the independent check takes them
/// as landing on the vertex, under the landing cone of the segment behind it, 15.8 deg away
/// (`saltus chta` exited 3). No hop from that vertex can land farther, so there is no plan
/// the check accepts, and the planner says so.
#[test]
fn hops_the_check_takes_as_landing_on_a_vertex_are_judged_by_its_limits() {
    // The case as drawn (cones as their least angle and width, rad): rounder numbers leave
    // no way to the goal at all.
    let v = 0.03162277660168379;
    let cone = |min_rad: f64, width_rad: f64| Cone::new(min_rad, min_rad + width_rad).unwrap();
    let limits = |takeoff: (f64, f64), landing: (f64, f64)| HopLimits {
        takeoff: cone(takeoff.0, takeoff.1),
        max_takeoff_speed: v,
        landing: cone(landing.0, landing.1),
        max_landing_speed: v,
    };
    let segments = vec![
        SegmentLimits {
            forward: limits(
                (0.6935449622002102, 0.49446003414883755),
                (4.988585323110184, 0.10849090425422636),
            ),
            reverse: Some(limits(
                (1.9535876572407453, 0.4944600341488379),
                (4.327701733404968, 0.1084909042542268),
            )),
        },
        SegmentLimits {
            forward: limits(
                (0.8854088169926014, 1.2868585921401525),
                (3.9714952225924756, 0.7413032669224457),
            ),
            reverse: Some(limits(
                (0.3203649298735849, 1.2868585921401527),
                (4.063019156671004, 0.741303266922446),
            )),
        },
    ];
    let vertices = vec![
        Point2::new(0.0, 0.0),
        Point2::new(0.005600600254113012, 0.0),
        Point2::new(0.0064813764795518015, -0.00029626581379593346),
    ];
    let chain = Chain::new(9.81, 0.0, vertices, segments).unwrap();
    let (start, goal) =
        (Point2::new(0.0, 0.0), Point2::new(0.005726873107683852, -4.2474272855017626e-5));
    match plan(&chain, start, goal, &Options::default()) {
        Ok(p) => panic!("{} hops, check: {:?}", p.hops().len(), verify(&chain, &p)),
        Err(PlanError::Unprintable {
            refusal: Refusal::Cone { margin_rad },
            taken_as_vertex,
            ..
        }) => {
            assert_eq!(taken_as_vertex, Some(1));
            assert!(margin_rad < -0.1, "{margin_rad}");
        }
        Err(e) => panic!("{e}"),
    }
}

proptest! {
    // A fixed seed: CI tries the same 48 walls on every run (1 500 random ones passed on
    // 2026-12-15, none unprintable).
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_215),
        ..ProptestConfig::default()
    })]

    /// Every printed hop passes the independent check on walls up to 65 km high and chains far
    /// from the origin, whatever the resolution (tests/fuzz/regressions/chain/landing-angle-*),
    /// and none needs more edges set aside than a round allows. With this seed, hop 8563 of a
    /// 26 882-hop plan used to land 2e-6 deg outside its cone.
    #[test]
    fn hops_up_and_down_tall_walls_far_from_the_origin_pass_the_checker(
        height_m in prop_oneof![1e2..1e3f64, 1e3..7e4f64],
        width_m in 2.0..10.0f64,
        offset in (prop_oneof![Just(0.0), 1e3..1e6f64], prop_oneof![Just(0.0), -1e4..1e4f64]),
        limits in [arb_limits(), arb_limits(), arb_limits()],
        up in any::<bool>(),
        k in prop_oneof![Just(None), (0usize..4).prop_map(Some)],
    ) {
        let Some((chain, start, goal)) = tall_wall(height_m, width_m, offset, limits, up) else {
            return Ok(());
        };
        let resolution = k.map_or(Options::default().resolution, Resolution::Fixed);
        let options = Options { resolution, ..Options::default() };
        match plan(&chain, start, goal, &options) {
            Ok(p) => {
                if let Err(v) = verify(&chain, &p) {
                    return Err(TestCaseError::fail(format!("{v} ({} hops)", p.hops().len())));
                }
            }
            Err(PlanError::Inconsistent(why)) => return Err(TestCaseError::fail(why.to_string())),
            Err(e @ PlanError::Unprintable { .. }) => return Err(TestCaseError::fail(e.to_string())),
            Err(_) => {}
        }
    }
}

/// Whether `p` was proven infeasible because no hop lands at its goal.
fn no_hop_into_goal(p: &crate::Plan) -> bool {
    matches!(
        &p.outcome,
        Outcome::Infeasible(u)
            if matches!(u.why, Infeasibility::Proven(crate::Proof::NoHopIntoGoal { .. }))
    )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 3000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_216),
        ..ProptestConfig::default()
    })]

    /// The proof that no hop lands at the goal (bounds over whole pieces of segments) against
    /// the exact single-hop solver from every node of a node set 64 times finer than the
    /// default's first: not one of them has a hop to the goal. The share of missions it
    /// proves is checked apart ([`the_goal_proof_applies_to_some_random_missions`]).
    #[test]
    fn a_goal_proven_to_take_no_hop_takes_none_from_any_node_of_a_fine_set(
        m in support::arb_mission(6, false),
    ) {
        let options = Options::default();
        let p = plan(&m.chain, m.start, m.goal, &options).unwrap();
        if no_hop_into_goal(&p) {
            let tol = options.on_chain_tolerance_m;
            let s = m.chain.locate(m.start, tol).unwrap();
            let g = m.chain.locate(m.goal, tol).unwrap();
            let graph = crate::graph::HopGraph::with_extra(
                &m.chain, 255, &[], s, g, Split::Equal, options.tolerances,
            );
            for a in 0..graph.nodes().len() {
                prop_assert!(
                    graph.single_hop(a, graph.goal()).is_none(),
                    "node {:?} has a hop to the goal {:?}", graph.nodes()[a].point, m.goal
                );
            }
        }
    }
}

/// The goal proof is not vacuous on the generator above: it proves a tenth of 3 000 missions.
#[test]
fn the_goal_proof_applies_to_some_random_missions() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = support::arb_mission(6, false);
    let proven = (0..3000)
        .filter(|_| {
            let m = strategy.new_tree(&mut runner).unwrap().current();
            no_hop_into_goal(&plan(&m.chain, m.start, m.goal, &Options::default()).unwrap())
        })
        .count();
    // 713 on 2026-12-15.
    assert!(proven >= 300, "{proven} of 3000 missions proven to take no hop into the goal");
}

/// The last 9 m of a 10 000-mission batch's mission (t11-7-7736, tests/cases/): the goal takes
/// hops only from the last 3.4 mm of segment 22, a nearly vertical hop (89.8 deg) that must
/// clear vertex 23 by 5 cm, so no closer than 0.2 mm to it. The window search sampled the
/// vertex itself, where no vertex is passed over, took that for the window, and called the
/// goal unreachable up to k = 63; a node inside the window makes the path, and the look for
/// windows toward the goal after a round without a path finds it at k = 0.
#[test]
fn a_window_just_before_a_vertex_the_arc_must_clear_is_found() {
    let path = saltus_testkit::repo_root().join("tests/cases/window-before-a-vertex.json");
    let (chain, start, goal) = support::chain_json::parse(&std::fs::read_to_string(path).unwrap());
    let p = plan(&chain, start, goal, &Options::default()).unwrap();
    assert!(p.is_feasible(), "{:?}", p.outcome);
    verify(&chain, &p).unwrap();
    let last = p.hops().last().unwrap();
    let (a, b) = (chain.vertices()[22], chain.vertices()[23]);
    let along = (last.takeoff.x - a.x) / (b.x - a.x);
    assert!(last.takeoff_segment == 22 && along > 0.99 && along < 1.0, "{last:?}");
    assert!((last.takeoff_angle_rad.to_degrees() - 89.79).abs() < 0.01, "{last:?}");
    // Found by the look toward the goal after the first round without a path, not after
    // refining to k = 63.
    let first = &p.rounds[1];
    assert!(first.points_per_segment == 0 && first.window_nodes > 0, "{:?}", p.rounds);
    assert_eq!(first.hops, Some(3), "{:?}", p.rounds);
}
