//! Shared by the integration tests: random chains and direct ballistic evaluation, written
//! apart from the closed forms under test.

#![allow(dead_code, reason = "each test module uses a different part of the support module")]

pub mod chain_json;

use crate::Plan;
use proptest::prelude::*;
use saltus_geom::{Chain, ChainPlace, Cone, HopLimits, Point2, SegmentLimits};
use saltus_verify::{CheckTolerances, HopClaim, PathViolation, check_path};

pub fn deg(d: f64) -> f64 {
    d.to_radians()
}

pub fn cone_deg(lo: f64, hi: f64) -> Cone {
    Cone::new(deg(lo), deg(hi)).expect("valid cone")
}

/// Forward limits relative to the slope alpha (deg), like the paper's Mars case, and their
/// mirror image about the segment normal for reverse hops.
#[derive(Clone, Copy, Debug)]
pub struct RelativeLimits {
    /// Take-off cone [alpha + a, alpha + a + w].
    pub takeoff_offset_deg: f64,
    pub takeoff_width_deg: f64,
    /// Landing cone [alpha - 90 - c, alpha - 90 - c + w].
    pub landing_drop_deg: f64,
    pub landing_width_deg: f64,
    pub max_takeoff_speed: f64,
    pub max_landing_speed: f64,
}

impl RelativeLimits {
    pub fn forward(&self, alpha_deg: f64) -> HopLimits {
        let t = alpha_deg + self.takeoff_offset_deg;
        let l = alpha_deg - 90.0 - self.landing_drop_deg;
        HopLimits {
            takeoff: cone_deg(t, t + self.takeoff_width_deg),
            max_takeoff_speed: self.max_takeoff_speed,
            landing: cone_deg(l, l + self.landing_width_deg),
            max_landing_speed: self.max_landing_speed,
        }
    }

    /// The mirror of `forward` about the normal alpha + 90: phi -> 180 + 2 alpha - phi.
    pub fn reverse(&self, alpha_deg: f64) -> HopLimits {
        let f = self.forward(alpha_deg);
        let reflect = |c: &Cone| {
            let (lo, hi) = (c.min_rad().to_degrees(), c.max_rad().to_degrees());
            cone_deg(180.0 + 2.0 * alpha_deg - hi, 180.0 + 2.0 * alpha_deg - lo)
        };
        HopLimits { takeoff: reflect(&f.takeoff), landing: reflect(&f.landing), ..f }
    }
}

pub fn arb_limits() -> impl Strategy<Value = RelativeLimits> {
    (0.0..70.0f64, 2.0..80.0f64, -30.0..25.0f64, 2.0..70.0f64, 1.0..10.0f64, 1.0..10.0f64).prop_map(
        |(a, w, c, lw, vt, vl)| RelativeLimits {
            takeoff_offset_deg: a,
            takeoff_width_deg: w,
            landing_drop_deg: c,
            landing_width_deg: lw,
            max_takeoff_speed: vt,
            max_landing_speed: vl,
        },
    )
}

/// A random mission: chain, start, goal and a resolution k.
#[derive(Clone, Debug)]
pub struct Mission {
    pub chain: Chain,
    pub start: Point2,
    pub goal: Point2,
    pub k: usize,
}

fn arb_place(n_seg: usize) -> impl Strategy<Value = ChainPlace> {
    prop_oneof![
        (0..=n_seg).prop_map(ChainPlace::Vertex),
        (0..n_seg, 0.05..0.95f64)
            .prop_map(|(segment, fraction)| ChainPlace::OnSegment { segment, fraction }),
    ]
}

/// Chains of 1 to `max_segments` segments with mixed and steep slopes, narrow and wide
/// cones, limits that differ per segment, and reverse limits on some or all segments.
pub fn arb_mission(max_segments: usize, all_reverse: bool) -> impl Strategy<Value = Mission> {
    let segment = (0.3..9.0f64, -78.0..78.0f64, arb_limits(), any::<bool>());
    (
        prop::collection::vec(segment, 1..=max_segments),
        prop_oneof![Just(1.62), Just(3.711), Just(9.81)],
        0.0..0.1f64,
        0usize..4,
    )
        .prop_flat_map(move |(segs, g, eps, k)| {
            let n = segs.len();
            (Just((segs, g, eps, k)), arb_place(n), arb_place(n))
        })
        .prop_map(move |((segs, g, eps, k), s, t)| {
            let mut vertices = vec![Point2::new(0.0, 0.0)];
            let mut limits = Vec::new();
            for (dx, slope, l, rev) in segs {
                let last = *vertices.last().expect("a vertex");
                vertices.push(Point2::new(last.x + dx, last.z + dx * deg(slope).tan()));
                limits.push(SegmentLimits {
                    forward: l.forward(slope),
                    reverse: (rev || all_reverse).then(|| l.reverse(slope)),
                });
            }
            let chain = Chain::new(g, eps, vertices, limits).expect("valid chain");
            let (start, goal) = (chain.point(s), chain.point(t));
            Mission { chain, start, goal, k }
        })
}

/// Re-verifies every hop of `plan` with the independent checker.
pub fn verify(chain: &Chain, plan: &Plan) -> Result<(), PathViolation> {
    if !plan.is_feasible() {
        return Ok(());
    }
    let claims: Vec<HopClaim> = plan.hops().iter().map(crate::Hop::claim).collect();
    check_path(chain, plan.start, plan.goal, &claims, &CheckTolerances::default()).map(|_| ())
}

/// A point mass launched from `p` at `theta` with `speed` under gravity `g`, stepped with
/// velocity Verlet at `dt` until it first comes back below the line of slope `beta` through
/// `p` (after leaving it); the crossing is refined by bisection inside the last step.
/// Returns (distance along the line, speed at the crossing).
pub fn simulate_to_line(theta: f64, speed: f64, beta: f64, g: f64, dt: f64) -> (f64, f64) {
    let above = |x: f64, z: f64| z - x * beta.tan();
    let (mut x, mut z, mut vx, mut vz) = (0.0, 0.0, speed * theta.cos(), speed * theta.sin());
    let step = |x: f64, z: f64, vx: f64, vz: f64, h: f64| {
        (x + vx * h, z + vz * h - 0.5 * g * h * h, vx, vz - g * h)
    };
    let mut t = 0.0;
    loop {
        let (nx, nz, nvx, nvz) = step(x, z, vx, vz, dt);
        if t > 0.0 && above(nx, nz) < 0.0 {
            let (mut lo, mut hi) = (0.0, dt);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                let (mx, mz, _, _) = step(x, z, vx, vz, mid);
                if above(mx, mz) < 0.0 { hi = mid } else { lo = mid }
            }
            let (cx, cz, cvx, cvz) = step(x, z, vx, vz, lo);
            return (cx.hypot(cz), cvx.hypot(cvz));
        }
        (x, z, vx, vz) = (nx, nz, nvx, nvz);
        t += dt;
        assert!(t < 1e4, "the arc never came down");
    }
}

/// Direct evaluation of one forward hop at take-off angle `theta` from the origin to `l`:
/// the speed that lands on `l`, then every limit checked on the arc itself. `None` when no
/// speed lands there at this angle or a limit is broken by more than `slack`.
#[allow(clippy::too_many_arguments, reason = "a test helper that spells out the whole hop")]
pub fn direct(
    theta: f64,
    l: Point2,
    lim_t: &HopLimits,
    lim_l: &HopLimits,
    g: f64,
    eps: f64,
    obstacles: &[Point2],
    slack: f64,
) -> Option<f64> {
    let (s, c) = theta.sin_cos();
    let rise = l.x * s / c - l.z;
    if c <= 0.0 || rise <= 0.0 {
        return None;
    }
    let v = (g * l.x * l.x / (2.0 * c * c * rise)).sqrt();
    let t = l.x / (v * c);
    let (vx, vz) = (v * c, v * s - g * t);
    let z = |x: f64| x * s / c - g * x * x / (2.0 * v * v * c * c);
    let ok = lim_t.takeoff.margin_rad(theta) >= slack
        && lim_l.landing.margin_rad(vz.atan2(vx)) >= slack
        && v <= lim_t.max_takeoff_speed * (1.0 - slack)
        && vx.hypot(vz) <= lim_l.max_landing_speed * (1.0 - slack)
        && obstacles.iter().all(|o| z(o.x) >= o.z + eps + slack);
    ok.then_some(v)
}
