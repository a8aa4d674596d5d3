//! The success model of one hop: the probability that a hop flown under the scenario's process
//! noise passes the judge of [`crate::judge`] (no contact before half its flight time, a
//! landing inside the landing cone of the ground it meets and within the landing speed bound).
//!
//! - **Flight, exact.** Under white acceleration noise of density q per axis the state at time
//!   t is Gaussian about the noise-free arc, per axis with covariance
//!   [[q t^3/3, q t^2/2], [q t^2/2, q t]] (the same process the Monte Carlo draws exactly).
//! - **Contact, linearised.** The noise-free arc meets the terrain at time tau; about it the
//!   ground is the plane fitted over the landing dispersion, so the contact time shifts by
//!   -(dz - n . dxy) / (vz - n . vxy) and the landing point and velocity follow linearly: a
//!   Gaussian of the landing point on the ground (2-D), the landing angle and the landing
//!   speed.
//! - **The ground, sampled.** The slope the judge uses (over 1 m along the motion) and the cone
//!   it sets are read from the terrain itself at the nodes of a Gauss-Hermite rule over the
//!   landing point's Gaussian; at each node the angle and speed are Gaussian given the point,
//!   and the probability of the cone and the speed bound together is a rectangle of their
//!   bivariate normal, the difference of two of its quadrants (Genz's method, in `normal`).
//! - **Mid-arc contact**: the largest probability, over the first half of the flight, that the
//!   vertical clearance of the arc falls below zero (a lower bound of the union, tight when
//!   one place dominates).
//!
//! - **The heading's noise**: the judge measures the slope along the landing's own heading, so
//!   a heading turned by psi sees tan(alpha) cos(psi) + tan(alpha_across) sin(psi); the slope
//!   across the motion is read at every node with the slope along it.
//!
//! Neglected: contacts after half the flight time but before the landing (judged as landings
//! by the Monte Carlo too), the curvature of the ground within the dispersion beyond what the
//! node slopes carry, and the fold of the landing angle at -90 deg and the flip of the heading
//! when the horizontal speed is comparable to the velocity noise (short steep hops, where one
//! Gaussian is optimistic). The agreement with a Monte Carlo of 20 000 flights per hop is a
//! test of this crate.

use nalgebra::{Point3, Vector3};
use saltus_chta::risk::Candidate;
use saltus_geom::Point2;
use saltus_lift::lift_arc;
use saltus_slice::Slice;
use saltus_slice::rules::{self, RuleSet};
use saltus_terrain::Terrain;

use crate::normal::{Bivariate, phi};

/// The least weight of a node of the landing point's 16 x 16 Gauss-Hermite rule that the full
/// model evaluates: a prediction leaves out at most 3e-4 of the probability (0.03 pp).
const LANDING_NODE_MIN_WEIGHT: f64 = 3e-5;

/// Nodes and weights of the 7-point Gauss-Hermite rule for a standard normal variable.
const HERMITE: [(f64, f64); 7] = [
    (-3.750_439_717_725_742, 0.000_548_268_855_972_217_3),
    (-2.366_759_410_734_541, 0.030_757_123_967_586_5),
    (-1.154_405_394_739_968, 0.240_123_178_605_012_7),
    (0.0, 0.457_142_857_142_857_2),
    (1.154_405_394_739_968, 0.240_123_178_605_012_7),
    (2.366_759_410_734_541, 0.030_757_123_967_586_5),
    (3.750_439_717_725_742, 0.000_548_268_855_972_217_3),
];

/// Nodes and weights of the 16-point Gauss-Hermite rule for a standard normal variable: the
/// landing point's law (fewer nodes miss the terrain's slope field by up to 6 pp on rough
/// ground, against the Monte Carlo).
const HERMITE_16: [(f64, f64); 16] = [
    (-6.630_878_198_393_129_5, 1.4978147231618293e-10),
    (-5.472_225_705_949_343, 1.3094732162868184e-07),
    (-4.492_955_302_520_012, 1.5300032162487265e-05),
    (-3.600_873_624_171_548_7, 0.000_525_984_926_573_909_1),
    (-2.760_245_047_630_702, 0.007_266_937_601_184_731_6),
    (-1.951_980_345_716_333_6, 0.047_284_752_354_014_005),
    (-1.163_829_100_554_964_8, 0.158_338_372_750_949_03),
    (-0.386_760_604_500_557_4, 0.286_568_521_238_012),
    (0.386_760_604_500_557_4, 0.286_568_521_238_012),
    (1.163_829_100_554_964_8, 0.158_338_372_750_949_03),
    (1.951_980_345_716_333_6, 0.047_284_752_354_014_005),
    (2.760_245_047_630_702, 0.007_266_937_601_184_731_6),
    (3.600_873_624_171_548_7, 0.000_525_984_926_573_909_1),
    (4.492_955_302_520_012, 1.5300032162487265e-05),
    (5.472_225_705_949_343, 1.3094732162868184e-07),
    (6.630_878_198_393_129_5, 1.4978147231618293e-10),
];

/// The hop success model of a terrain, a rule and a noise.
#[derive(Clone, Copy)]
pub struct SuccessModel<'a> {
    /// The terrain the hop lands on.
    pub terrain: &'a Terrain,
    /// The rule that judges landings (the forward rule, along the motion).
    pub rule: &'a RuleSet,
    /// Gravity, m/s^2.
    pub gravity: f64,
    /// Power spectral density q of the white acceleration noise on each axis, m^2/s^3.
    pub accel_psd: f64,
}

/// The predicted outcome of one hop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Probability that the hop passes the judge.
    pub success: f64,
    /// Probability of a contact before half the planned flight time (at least).
    pub mid_arc: f64,
    /// Standard deviation of the landing point along the motion, m.
    pub along_m: f64,
    /// Standard deviation of the landing point across the motion, m.
    pub across_m: f64,
    /// Covariance of the landing point along and across the motion, m^2.
    pub along_across_m2: f64,
}

impl Prediction {
    fn failed() -> Self {
        Self { success: 0.0, mid_arc: 0.0, along_m: 0.0, across_m: 0.0, along_across_m2: 0.0 }
    }
}

fn wrap(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI { t - std::f64::consts::TAU } else { t }
}

/// A S A^T for A of R x C and S of C x C.
fn congruence<const R: usize, const C: usize>(
    a: &[[f64; C]; R],
    s: &[[f64; C]; C],
) -> [[f64; R]; R] {
    let mut as_ = [[0.0; C]; R];
    for i in 0..R {
        for j in 0..C {
            as_[i][j] = (0..C).map(|k| a[i][k] * s[k][j]).sum();
        }
    }
    let mut out = [[0.0; R]; R];
    for i in 0..R {
        for j in 0..R {
            out[i][j] = (0..C).map(|k| as_[i][k] * a[j][k]).sum();
        }
    }
    out
}

impl SuccessModel<'_> {
    /// Height of the ground at a horizontal point.
    fn ground(&self, x: f64, y: f64) -> Option<f64> {
        self.terrain.height_at(x, y)
    }

    /// The slope the judge measures at (x, y) along the unit horizontal direction `d`, rad.
    fn judged_slope(&self, x: f64, y: f64, d: [f64; 2]) -> f64 {
        crate::judged_slope_tan(self.terrain, (x, y), d).atan()
    }

    /// The covariance (x, y, z) of a take-off point drawn with horizontal variances
    /// `drift_m2` around `p` and snapped onto the surface, and its mean rise: the height's
    /// moments over the draw from 5 x 5 Gauss-Hermite nodes.
    fn takeoff_drift(&self, p: Point3<f64>, drift_m2: [f64; 2]) -> ([[f64; 3]; 3], f64) {
        let (sx, sy) = (drift_m2[0].max(0.0).sqrt(), drift_m2[1].max(0.0).sqrt());
        let none = ([[0.0; 3]; 3], 0.0);
        if sx == 0.0 && sy == 0.0 {
            return none;
        }
        let Some(h0) = self.ground(p.x, p.y) else { return none };
        // Moments of the height over the draw: E[dz dx], E[dz dy], E[dz^2].
        let (mut zx, mut zy, mut zz, mut zm, mut w) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(a, wa) in &HERMITE[1..6] {
            for &(b, wb) in &HERMITE[1..6] {
                let (dx, dy) = (sx * a, sy * b);
                let Some(h) = self.ground(p.x + dx, p.y + dy) else { continue };
                let dz = h - h0;
                let ww = wa * wb;
                (zx, zy, zz, zm, w) =
                    (zx + ww * dz * dx, zy + ww * dz * dy, zz + ww * dz * dz, zm + ww * dz, w + ww);
            }
        }
        if !(w > 0.0) {
            return none;
        }
        let (zx, zy, zm) = (zx / w, zy / w, zm / w);
        let var_z = (zz / w - zm * zm).max(0.0);
        ([[sx * sx, 0.0, zx], [0.0, sy * sy, zy], [zx, zy, var_z]], zm)
    }

    /// The point where the line through the plane point `p` (plane of gradient `n` through
    /// `c`) along the velocity `v` meets the terrain, horizontally; a few secant steps.
    fn onto_ground(
        &self,
        p: [f64; 2],
        c: Point3<f64>,
        n: [f64; 2],
        v: Vector3<f64>,
    ) -> Option<(f64, f64)> {
        let z = c.z + n[0] * (p[0] - c.x) + n[1] * (p[1] - c.y);
        // Height above the terrain after moving s seconds along v from the plane point.
        let gap = |s: f64| {
            let (x, y) = (p[0] + v.x * s, p[1] + v.y * s);
            self.ground(x, y).map(|h| z + v.z * s - h)
        };
        let (mut s0, mut f0) = (0.0, gap(0.0)?);
        let mut s1 = -f0 / (v.z - n[0] * v.x - n[1] * v.y);
        for _ in 0..6 {
            let f1 = gap(s1)?;
            if f1.abs() < 1e-6 || (f1 - f0).abs() < 1e-15 {
                break;
            }
            let next = s1 - f1 * (s1 - s0) / (f1 - f0);
            (s0, f0, s1) = (s1, f1, next);
        }
        Some((p[0] + v.x * s1, p[1] + v.y * s1))
    }

    /// The predicted outcome of the hop from `takeoff` with velocity `v0` that the plan lands
    /// after `planned_time_s`; the flight starts 2 mm above the take-off point, as the Monte
    /// Carlo's does.
    ///
    /// # Errors
    /// The [`rules::RuleError`] of a rule that gives no limits where a landing may be judged.
    pub fn predict(
        &self,
        takeoff: Point3<f64>,
        v0: Vector3<f64>,
        planned_time_s: f64,
    ) -> Result<Prediction, rules::RuleError> {
        self.predict_drifted(takeoff, v0, planned_time_s, [0.0, 0.0])
    }

    /// [`SuccessModel::predict`] for a take-off point drawn around `takeoff` with horizontal
    /// variances `drift_m2` (x, y) and snapped onto the surface, as the open-loop replay draws
    /// the take-off of every hop after the first. The drift shifts the whole arc: it adds to the
    /// position's covariance, its height through the ground's plane about the take-off and the
    /// spread of the surface about that plane.
    ///
    /// # Errors
    /// As [`SuccessModel::predict`].
    pub fn predict_drifted(
        &self,
        takeoff: Point3<f64>,
        v0: Vector3<f64>,
        planned_time_s: f64,
        drift_m2: [f64; 2],
    ) -> Result<Prediction, rules::RuleError> {
        let (drift, rise) = self.takeoff_drift(takeoff, drift_m2);
        let g = self.gravity;
        let q = self.accel_psd;
        let flight =
            Flight { p0: Point3::new(takeoff.x, takeoff.y, takeoff.z + rise + 0.002), v0, g };
        let half = 0.5 * planned_time_s;
        let Some(mid_arc) = self.mid_arc_risk(&flight, half) else {
            return Ok(Prediction::failed());
        };
        let tau = match self.contact_time_s(&flight, half, planned_time_s) {
            Ok(tau) => tau,
            Err(early) => return Ok(early),
        };
        let c = flight.at(tau);
        let v = Vector3::new(v0.x, v0.y, v0.z - g * tau);
        let horizontal = v.x.hypot(v.y);
        if !(horizontal > 0.0) {
            return Ok(Prediction::failed());
        }
        let d = [v.x / horizontal, v.y / horizontal];
        let across = [-d[1], d[0]];
        // Covariance of the state at tau, per axis.
        let (spp, spv, svv) = (q * tau * tau * tau / 3.0, q * tau * tau / 2.0, q * tau);
        let n = self.ground_gradient(c, spp.sqrt().max(0.5));
        let rate = v.z - n[0] * v.x - n[1] * v.y;
        if !(rate < 0.0) {
            return Ok(Prediction::failed());
        }
        let rows = landing_rows(d, across, v, n, rate, g);
        let s = state_covariance((spp, spv, svv), &drift);
        let f = congruence(&rows, &s);
        // Cholesky of the landing point's covariance.
        let l00 = f[0][0].sqrt();
        if !(l00 > 1e-12) {
            return self.noise_free_landing(c, d, v, horizontal, mid_arc);
        }
        let l10 = f[1][0] / l00;
        let l11 = (f[1][1] - l10 * l10).max(0.0).sqrt();
        let (gain, cond) = velocity_given_point(&f);
        let spread =
            LandingSpread { c, v, d, across, n, l00, l10, l11, gain, columns: cholesky3(&cond) };
        let landing = self.landing_probability(&spread)?;
        let success = ((1.0 - mid_arc) * landing).clamp(0.0, 1.0);
        Ok(Prediction {
            success,
            mid_arc,
            along_m: l00,
            across_m: f[1][1].sqrt(),
            along_across_m2: f[1][0],
        })
    }

    /// Height of the arc above the ground `t` seconds into the flight, m.
    fn clearance_m(&self, flight: &Flight, t: f64) -> Option<f64> {
        let p = flight.at(t);
        self.ground(p.x, p.y).map(|h| p.z - h)
    }

    /// Mid-arc: the largest chance that the noise takes the first half of the flight
    /// (`half_s`) below the ground, against the noise's vertical spread; None where the arc
    /// leaves the terrain.
    fn mid_arc_risk(&self, flight: &Flight, half_s: f64) -> Option<f64> {
        let q = self.accel_psd;
        let mut mid_arc: f64 = 0.0;
        for k in 1..=24 {
            let t = half_s * f64::from(k) / 24.0;
            let d = self.clearance_m(flight, t)?;
            let sigma = (q * t * t * t / 3.0).sqrt();
            let p = if sigma > 0.0 {
                phi(-d / sigma)
            } else if d > 0.0 {
                0.0
            } else {
                1.0
            };
            mid_arc = mid_arc.max(p);
        }
        Some(mid_arc)
    }

    /// The noise-free contact time, s: the first sign change of the clearance after half the
    /// planned time (`half_s`), refined by bisection; else the prediction to give at once.
    fn contact_time_s(
        &self,
        flight: &Flight,
        half_s: f64,
        planned_time_s: f64,
    ) -> Result<f64, Prediction> {
        let step = planned_time_s / 64.0;
        let (mut lo, mut hi) = (half_s, half_s);
        let mut steps = 0;
        loop {
            let Some(d) = self.clearance_m(flight, hi) else { return Err(Prediction::failed()) };
            if d <= 0.0 {
                break;
            }
            lo = hi;
            hi += step;
            steps += 1;
            if hi > 3.0 * planned_time_s {
                return Err(Prediction::failed());
            }
        }
        if steps == 0 {
            // Below ground at half the flight: the noise-free hop fails mid-arc.
            return Err(Prediction { mid_arc: 1.0, ..Prediction::failed() });
        }
        for _ in 0..40 {
            let m = 0.5 * (lo + hi);
            match self.clearance_m(flight, m) {
                Some(d) if d > 0.0 => lo = m,
                Some(_) => hi = m,
                None => return Err(Prediction::failed()),
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// The gradient (dz/dx, dz/dy) of the ground plane over the dispersion about `c`: central
    /// differences at `scale_m`.
    fn ground_gradient(&self, c: Point3<f64>, scale_m: f64) -> [f64; 2] {
        let slope = |dx: f64, dy: f64| match (
            self.ground(c.x + dx, c.y + dy),
            self.ground(c.x - dx, c.y - dy),
        ) {
            (Some(a), Some(b)) => (a - b) / (2.0 * scale_m),
            _ => 0.0,
        };
        [slope(scale_m, 0.0), slope(0.0, scale_m)]
    }

    /// No noise: the landing is the noise-free contact at `c` with velocity `v` (horizontal
    /// speed `horizontal`, heading `d`), judged as the replay judges it.
    fn noise_free_landing(
        &self,
        c: Point3<f64>,
        d: [f64; 2],
        v: Vector3<f64>,
        horizontal: f64,
        mid_arc: f64,
    ) -> Result<Prediction, rules::RuleError> {
        let alpha = self.judged_slope(c.x, c.y, d);
        let limits = rules::limits("rules.forward", self.rule, alpha)?;
        let passes = limits.landing.margin_rad(v.z.atan2(horizontal)) >= 0.0
            && v.x.hypot(v.y).hypot(v.z) <= limits.max_landing_speed;
        let success = if passes { 1.0 - mid_arc } else { 0.0 };
        Ok(Prediction { success, mid_arc, ..Prediction::failed() })
    }

    /// The chance that the landing's angle and speed pass the rule, over the landing point's
    /// spread by Gauss-Hermite quadrature.
    fn landing_probability(&self, spread: &LandingSpread) -> Result<f64, rules::RuleError> {
        let LandingSpread { c, v, d, across, n, l00, l10, l11, gain, columns } = *spread;
        let eps = 1e-3;
        let at_alpha = |a: f64| rules::limits("rules.forward", self.rule, a);
        let follow =
            wrap(at_alpha(eps)?.landing.min_rad() - at_alpha(0.0)?.landing.min_rad()) / eps;
        let mut landing = 0.0;
        for &(z0, w0) in &HERMITE_16 {
            for &(z1, w1) in &HERMITE_16 {
                // The 80 nodes kept carry all but 2.92e-4 of the probability (112 nodes of
                // weight 1e-6 and more would carry all but 8.4e-6).
                if w0 * w1 < LANDING_NODE_MIN_WEIGHT {
                    continue;
                }
                let (u, w) = (l00 * z0, l10 * z0 + l11 * z1);
                let (px, py) = (c.x + u * d[0] + w * across[0], c.y + u * d[1] + w * across[1]);
                // From the fitted plane to the terrain itself, along the incoming motion.
                let Some((x, y)) = self.onto_ground([px, py], c, n, v) else { continue };
                let ta = crate::judged_slope_tan(self.terrain, (x, y), d);
                let alpha = ta.atan();
                let limits = rules::limits("rules.forward", self.rule, alpha)?;
                // The judge measures the slope along the landing's own heading: a heading
                // turned by psi sees tan(alpha) cos(psi) + tan(alpha_across) sin(psi), and the
                // cone follows the slope at the rule's own rate.
                let tc = crate::judged_slope_tan(self.terrain, (x, y), across);
                let relative = |p: [f64; 3]| {
                    let (ahead, aside) =
                        (d[0] * p[0] + d[1] * p[1], across[0] * p[0] + across[1] * p[1]);
                    let horizontal = ahead.hypot(aside);
                    // cos(psi) and sin(psi) are ahead and aside over the horizontal speed.
                    let seen =
                        if horizontal > 0.0 { (ta * ahead + tc * aside) / horizontal } else { ta };
                    let angle = p[2].atan2(horizontal) - follow * (seen.atan() - alpha);
                    (angle, horizontal.hypot(p[2]))
                };
                let mean = [0, 1, 2].map(|a| v[a] + gain[a][0] * u + gain[a][1] * w);
                let (angle, speed, rho) = angle_and_speed(mean, &columns, relative);
                let cone = limits.landing;
                let centre = cone.min_rad() + 0.5 * cone.width_rad();
                let centre = angle.0 + wrap(centre - angle.0);
                let (a, b) = (centre - 0.5 * cone.width_rad(), centre + 0.5 * cone.width_rad());
                landing +=
                    w0 * w1 * cone_and_speed((a, b), limits.max_landing_speed, angle, speed, rho);
            }
        }
        Ok(landing)
    }
}

/// The noise-free flight of a prediction: from `p0` with velocity `v0` under gravity `g`.
struct Flight {
    p0: Point3<f64>,
    v0: Vector3<f64>,
    g: f64,
}

impl Flight {
    /// The position `t` seconds into the flight.
    fn at(&self, t: f64) -> Point3<f64> {
        let mut p = self.p0 + self.v0 * t;
        p.z -= 0.5 * self.g * t * t;
        p
    }
}

/// The noise-free contact and the Gaussian spread of the landing about it.
#[derive(Clone, Copy)]
struct LandingSpread {
    /// The noise-free contact point.
    c: Point3<f64>,
    /// The velocity at contact.
    v: Vector3<f64>,
    /// The unit horizontal heading of the motion, and the direction across it.
    d: [f64; 2],
    across: [f64; 2],
    /// The gradient of the ground plane about `c`.
    n: [f64; 2],
    /// The lower Cholesky factor of the landing point's covariance (along, across), m.
    l00: f64,
    l10: f64,
    l11: f64,
    /// The landing velocity given the point: gain (3 x 2) and the Cholesky columns of its
    /// covariance.
    gain: [[f64; 2]; 3],
    columns: [[f64; 3]; 3],
}

/// Landing features as rows over the noise e = (dpx, dpy, dpz, dvx, dvy, dvz): along, across,
/// then the landing velocity, for the contact of velocity `v` on the plane of gradient `n`
/// that the arc crosses at `rate` (its vertical speed relative to the plane).
fn landing_rows(
    d: [f64; 2],
    across: [f64; 2],
    v: Vector3<f64>,
    n: [f64; 2],
    rate: f64,
    g: f64,
) -> [[f64; 6]; 5] {
    // The contact time shift dtau = k . e.
    let k = [n[0] / rate, n[1] / rate, -1.0 / rate, 0.0, 0.0, 0.0];
    let mut rows = [[0.0; 6]; 5];
    for i in 0..6 {
        let dp = |axis: usize| f64::from(u8::from(i == axis)) + v[axis] * k[i];
        rows[0][i] = d[0] * dp(0) + d[1] * dp(1);
        rows[1][i] = across[0] * dp(0) + across[1] * dp(1);
        for axis in 0..3 {
            rows[2 + axis][i] =
                f64::from(u8::from(i == axis + 3)) + if axis == 2 { -g * k[i] } else { 0.0 };
        }
    }
    rows
}

/// The covariance of the state (position, velocity) at contact: per axis (position, cross,
/// velocity) terms, plus the take-off drift's on the position.
fn state_covariance((spp, spv, svv): (f64, f64, f64), drift: &[[f64; 3]; 3]) -> [[f64; 6]; 6] {
    let mut s = [[0.0; 6]; 6];
    for axis in 0..3 {
        s[axis][axis] = spp;
        s[axis][axis + 3] = spv;
        s[axis + 3][axis] = spv;
        s[axis + 3][axis + 3] = svv;
    }
    for a in 0..3 {
        for b in 0..3 {
            s[a][b] += drift[a][b];
        }
    }
    s
}

/// The landing velocity given the landing point, from the features' covariance `f`: the gain
/// (3 x 2) and the conditional covariance (3 x 3).
fn velocity_given_point(f: &[[f64; 5]; 5]) -> ([[f64; 2]; 3], [[f64; 3]; 3]) {
    let det = f[0][0] * f[1][1] - f[0][1] * f[0][1];
    let inv = [[f[1][1] / det, -f[0][1] / det], [-f[0][1] / det, f[0][0] / det]];
    let mut gain = [[0.0; 2]; 3];
    for a in 0..3 {
        for b in 0..2 {
            gain[a][b] = f[a + 2][0] * inv[0][b] + f[a + 2][1] * inv[1][b];
        }
    }
    let mut cond = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            cond[a][b] = f[a + 2][b + 2] - gain[a][0] * f[0][b + 2] - gain[a][1] * f[1][b + 2];
        }
    }
    (gain, cond)
}

/// The columns of the lower Cholesky factor of a 3 x 3 covariance (semi-definite parts
/// clipped to zero).
fn cholesky3(c: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let sum: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                l[i][i] = (c[i][i] - sum).max(0.0).sqrt();
            } else if l[j][j] > 0.0 {
                l[i][j] = (c[i][j] - sum) / l[j][j];
            }
        }
    }
    // Column j is (l[0][j], l[1][j], l[2][j]).
    [0, 1, 2].map(|j| [l[0][j], l[1][j], l[2][j]])
}

/// The landing angle and speed (as `angle_and_speed` measures them) of a Gaussian velocity
/// (mean, Cholesky columns) by the unscented transform (six sigma points, exact to second
/// order): ((mean, deviation) of the angle, of the speed, and their correlation).
fn angle_and_speed(
    mean: [f64; 3],
    columns: &[[f64; 3]; 3],
    angle_and_speed: impl Fn([f64; 3]) -> (f64, f64),
) -> ((f64, f64), (f64, f64), f64) {
    let root3 = 3f64.sqrt();
    let mut points = [(0.0, 0.0); 6];
    for (j, col) in columns.iter().enumerate() {
        for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
            let p = [0, 1, 2].map(|a| mean[a] + sign * root3 * col[a]);
            points[2 * j + k] = angle_and_speed(p);
        }
    }
    let n = points.len() as f64;
    let ma = points.iter().map(|p| p.0).sum::<f64>() / n;
    let ms = points.iter().map(|p| p.1).sum::<f64>() / n;
    let va = points.iter().map(|p| (p.0 - ma).powi(2)).sum::<f64>() / n;
    let vs = points.iter().map(|p| (p.1 - ms).powi(2)).sum::<f64>() / n;
    let cv = points.iter().map(|p| (p.0 - ma) * (p.1 - ms)).sum::<f64>() / n;
    let (sa, ss) = (va.max(1e-18).sqrt(), vs.max(1e-18).sqrt());
    ((ma, sa), (ms, ss), (cv / (sa * ss)).clamp(-0.999_999, 0.999_999))
}

/// P(angle in [a, b] and speed <= max) for a bivariate normal (angle, speed) with means,
/// deviations and correlation `rho`.
fn cone_and_speed(
    (a, b): (f64, f64),
    max_speed: f64,
    (ma, sa): (f64, f64),
    (ms, ss): (f64, f64),
    rho: f64,
) -> f64 {
    let (za, zb) = ((a - ma) / sa, (b - ma) / sa);
    let zs = (max_speed - ms) / ss;
    if zs > 7.0 {
        return (phi(zb) - phi(za)).max(0.0);
    }
    if zs < -7.0 {
        return 0.0;
    }
    // Beyond 9 deviations the angle's tails hold less than 1e-18.
    let (za, zb) = (za.max(-TAIL), zb.min(TAIL));
    if !(za < zb) {
        return 0.0;
    }
    let law = Bivariate::new(rho);
    let below_a = if za > -TAIL { law.lower(za, zs) } else { 0.0 };
    (law.lower(zb, zs) - below_a).max(0.0)
}

/// Deviations of the landing angle beyond which [`cone_and_speed`] counts no probability.
const TAIL: f64 = 9.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bivariate_rectangle_matches_its_independent_case() {
        let p = cone_and_speed((-1.0, 1.0), 1.0, (0.0, 1.0), (0.0, 1.0), 0.0);
        let want = (phi(1.0) - phi(-1.0)) * phi(1.0);
        assert!((p - want).abs() < 1e-6, "{p} vs {want}");
    }

    #[test]
    fn the_landing_nodes_left_out_carry_what_the_model_says() {
        let (mut kept, mut left) = (0, 0.0);
        for &(_, w0) in &HERMITE_16 {
            for &(_, w1) in &HERMITE_16 {
                if w0 * w1 < LANDING_NODE_MIN_WEIGHT {
                    left += w0 * w1;
                } else {
                    kept += 1;
                }
            }
        }
        assert_eq!(kept, 80);
        assert!(left < 3e-4 && left > 2.9e-4, "{left}");
    }

    #[test]
    fn the_bivariate_rectangle_matches_a_fine_integral_when_correlated() {
        // P(a < A <= b, S <= s) = P(A > a, S <= s) - P(A > b, S <= s), each quadrant by the
        // fine quadrature the quadrants are tested against.
        let fine = |(a, b): (f64, f64), s: f64, rho: f64| {
            let below = |h: f64| phi(-h) - crate::normal::tests::reference(h, s, rho);
            below(a) - below(b)
        };
        for (cone, speed, rho) in [
            ((-1.5, 0.4), 0.3, 0.2),
            ((-0.2, 3.0), -1.0, -0.25),
            ((-20.0, 1.0), 2.0, 0.6),
            ((-1.0, 30.0), 0.0, -0.9),
            ((0.5, 2.5), 1.5, 0.97),
            ((-3.0, -1.0), -0.5, -0.999),
        ] {
            let p = cone_and_speed(cone, speed, (0.0, 1.0), (0.0, 1.0), rho);
            let want = fine(cone, speed, rho);
            assert!((p - want).abs() < 5e-7, "{cone:?} {speed} {rho}: {p} vs {want}");
        }
    }
}

/// The success model on a slice: hops of the slice's chain, lifted into the world by its
/// heading, for the risk-aware planner ([`saltus_chta::risk`]).
#[derive(Clone, Copy)]
pub struct SliceModel<'a> {
    /// The model.
    pub model: SuccessModel<'a>,
    /// The slice the chain was cut along.
    pub slice: &'a Slice,
}

/// What the quick estimate keeps of the ground around a landing point, at each of
/// the quick estimate's footprints (`QUICK_FOOTPRINTS_M`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandingGround {
    /// Slope of the ground along the motion (over 2 m), for the contact.
    gradient: f64,
    /// Per footprint; `None` when the rule gives no limits somewhere in it.
    footprints: [Option<Footprint>; QUICK_FOOTPRINTS_M.len()],
}

/// The landing limits over one footprint: the cone at the mean judged slope and how it moves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Footprint {
    /// The cone's centre in (-pi, pi] and width, rad.
    cone: (f64, f64),
    /// The landing speed bound, m/s.
    max_landing_speed: f64,
    /// Standard deviation of the cone's position over the footprint, rad.
    cone_sd_rad: f64,
    /// How fast the cone turns with the landing's heading: the rule's rate times the RMS slope
    /// across the motion (the judge measures along the real heading).
    cone_per_heading: f64,
}

/// Standard deviations of the landing point the quick estimate keeps the ground for, m: it
/// reads the one nearest the hop's own dispersion.
const QUICK_FOOTPRINTS_M: [f64; 3] = [0.7, 1.4, 2.8];

impl SliceModel<'_> {
    /// The footprint of `scale` at `p` for landings along `d` and along -d: the judged slopes
    /// over the footprint change sign with the direction (the nodes are symmetric), their
    /// spread does not, so one pass serves both.
    fn footprints(&self, p: [f64; 3], d: [f64; 2], scale: f64) -> [Option<Footprint>; 2] {
        let m = &self.model;
        let across = [-d[1], d[0]];
        let (mut sum, mut sum2, mut across2, mut weight) = (0.0, 0.0, 0.0, 0.0);
        for &(z0, w0) in &HERMITE[1..6] {
            for &(z1, w1) in &HERMITE[1..6] {
                let (u, w) = (scale * z0, scale * z1);
                let (x, y) = (p[0] + u * d[0] + w * across[0], p[1] + u * d[1] + w * across[1]);
                let a = m.judged_slope(x, y, d);
                let c = crate::judged_slope_tan(m.terrain, (x, y), across);
                sum += w0 * w1 * a;
                sum2 += w0 * w1 * a * a;
                across2 += w0 * w1 * c * c;
                weight += w0 * w1;
            }
        }
        let mean = sum / weight;
        let sd = (sum2 / weight - mean * mean).max(0.0).sqrt();
        let rms_across = (across2 / weight).sqrt();
        [mean, -mean].map(|slope| {
            let eps = 1e-3;
            let l = rules::limits("rules.forward", m.rule, slope).ok()?;
            let moved = rules::limits("rules.forward", m.rule, slope + eps).ok()?;
            let follow = (wrap(moved.landing.min_rad() - l.landing.min_rad()) / eps).abs();
            Some(Footprint {
                cone: (
                    wrap(l.landing.min_rad() + 0.5 * l.landing.width_rad()),
                    l.landing.width_rad(),
                ),
                max_landing_speed: l.max_landing_speed,
                cone_sd_rad: follow * sd,
                cone_per_heading: follow * rms_across * slope.cos().powi(2),
            })
        })
    }
}

impl saltus_chta::risk::SuccessModel for SliceModel<'_> {
    type Ground = LandingGround;

    fn ground(&self, landing: Point2) -> [LandingGround; 2] {
        let m = &self.model;
        let p = self.slice.world(landing);
        let d = [self.slice.heading_rad.cos(), self.slice.heading_rad.sin()];
        let ahead = m.ground(p[0] + d[0], p[1] + d[1]);
        let behind = m.ground(p[0] - d[0], p[1] - d[1]);
        let gradient = match (ahead, behind) {
            (Some(a), Some(b)) => 0.5 * (a - b),
            _ => 0.0,
        };
        let f = QUICK_FOOTPRINTS_M.map(|s| self.footprints(p, d, s));
        [
            LandingGround { gradient, footprints: f.map(|[forward, _]| forward) },
            LandingGround { gradient: -gradient, footprints: f.map(|[_, reverse]| reverse) },
        ]
    }

    fn quick(&self, hop: &Candidate, ground: &LandingGround) -> f64 {
        let (g, q, t) = (self.model.gravity, self.model.accel_psd, hop.flight_time_s);
        // The footprint nearest the hop's dispersion on a log scale: split at geometric means.
        let spread2 = q * t * t * t / 3.0;
        let f = QUICK_FOOTPRINTS_M;
        let nearest = if spread2 < f[0] * f[1] {
            0
        } else if spread2 < f[1] * f[2] {
            1
        } else {
            2
        };
        let Some(fp) = ground.footprints[nearest] else { return 0.0 };
        // The arc's horizontal speed and vertical landing speed from its ends and its time
        // (dx = h t and dz = vz0 t - g t^2 / 2), without the sine and cosine of its angle.
        let per_t = 1.0 / t;
        let h = (hop.landing.x - hop.takeoff.x).abs() * per_t;
        let vz = (hop.landing.z - hop.takeoff.z) * per_t - 0.5 * g * t;
        let rate = vz - ground.gradient * h;
        if !(rate < 0.0 && h > 0.0) {
            return 0.0;
        }
        // The linear model's marginal law of the landing velocity (along, vertical).
        let c = g / rate;
        let n = ground.gradient;
        let (pp, pv, vv) = (q * t * t * t / 3.0, q * t * t / 2.0, q * t);
        let var_a = vv;
        let var_z = vv + c * c * pp * (1.0 + n * n) + 2.0 * c * pv;
        let cov = -c * n * pv;
        let s2 = h * h + vz * vz;
        let s = s2.sqrt();
        // Few divisions: their latency, not their count, is what this function costs.
        let (per_h, per_s2) = (1.0 / h, 1.0 / s2);
        // Second order: the across-track velocity adds to the horizontal speed and the speed.
        let (h_mean, s_mean) = (h + 0.5 * vv * per_h, s + vv * s * per_s2);
        let angle = (vz / h_mean).atan();
        let var_angle = (h * h * var_z + vz * vz * var_a - 2.0 * h * vz * cov) * per_s2 * per_s2
            + fp.cone_sd_rad * fp.cone_sd_rad
            + fp.cone_per_heading * fp.cone_per_heading * vv * per_h * per_h;
        let var_speed = (h * h * var_a + vz * vz * var_z + 2.0 * h * vz * cov) * per_s2;
        let (centre, width) = fp.cone;
        // The centre's branch nearest the angle (both lie in (-pi, pi]).
        let mut off = centre - angle;
        if off > std::f64::consts::PI {
            off -= std::f64::consts::TAU;
        } else if off < -std::f64::consts::PI {
            off += std::f64::consts::TAU;
        }
        let per_sa = 1.0 / var_angle.max(1e-18).sqrt();
        let cone = phi((off + 0.5 * width) * per_sa) - phi((off - 0.5 * width) * per_sa);
        let z = (fp.max_landing_speed - s_mean) / var_speed.max(1e-18).sqrt();
        let speed = if z > 7.0 { 1.0 } else { phi(z) };
        (cone * speed).max(0.0)
    }

    type Error = rules::RuleError;

    fn success(&self, hop: &Candidate) -> Result<f64, rules::RuleError> {
        let h = lift_arc(hop, self.slice, self.model.gravity);
        self.model.predict(h.takeoff, h.takeoff_velocity, h.flight_time_s).map(|p| p.success)
    }
}
