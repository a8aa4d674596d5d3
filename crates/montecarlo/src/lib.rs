//! Monte-Carlo replay of a plan, as in the paper's Mars scenario (Section V-B), and past it.
//!
//! - **Process noise.** Zero-mean white Gaussian accelerations of power spectral density q
//!   (m^2/s^3, the paper's "0.1 variance") act on x, y and z. Each integration step h draws the
//!   exact increments of that continuous process: per axis, the velocity gains N(0, q h) and the
//!   position gains the correlated N(0, q h^3 / 3) part, so the statistics do not depend on h.
//! - **Flight.** Each hop flies its planned take-off velocity (angle, speed, heading) in 3-D until
//!   a step's segment meets the terrain (a parry cast against the terrain's own triangles).
//! - **Bounce and drift.** Around each landing, `samples` take-off points are drawn with
//!   variances (1, 1, 0.1) m^2 and snapped onto the surface; the next hop is flown from each,
//!   the farthest landing from the planned one (the worst) is kept and the replay goes on from
//!   it (open loop).
//! - **Closed loop.** After each noisy landing and drift, a caller-supplied planner replans from
//!   where the robot is; the run succeeds when it lands within the goal tolerance.
//! - **The closed loop's prediction** ([`predict_closed_loop`]): the same loop flown through
//!   the success model alone, which predicts what the closed loop observes.
//! - **Failures by kind**: landing outside the landing cone, landing faster than the bound,
//!   meeting the terrain mid-arc (before half the planned flight time), flying off the terrain
//!   near the path, and (closed loop) no path from where the robot is, a replan that failed
//!   (its message kept) or too many hops.
//! - **No silent fallbacks.** A rule that gives no limits where a landing is judged, or a
//!   replan that breaks saltus's own promise (a plan failing its checks), stops the replay
//!   with a [`ReplayError`].
//!
//! Every run draws from its own generator, seeded from (seed, run), and runs are combined in
//! order: the result is the same whatever the number of threads.

mod normal;
mod prediction;
mod reliability;
pub mod success;

pub use prediction::{LoopPrediction, predict_closed_loop};
pub use reliability::{RELIABILITY_EDGES, ReliabilityBin};

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use saltus_collision::TerrainCheck;
use saltus_lift::Hop3d;
use saltus_slice::rules::{self, RuleSet};
use saltus_terrain::Terrain;
use serde::Serialize;

/// Process noise and integration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Noise {
    /// Power spectral density q of the white acceleration noise on each axis, m^2/s^3.
    pub accel_psd: f64,
    /// Integration step, s.
    pub step_s: f64,
    /// Longest flight before a trajectory counts as lost, in planned flight times.
    pub max_flight_factor: f64,
}

/// Bounce and drift around each landing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Drift {
    /// Take-off points drawn around each landing.
    pub samples: usize,
    /// Variances of the draw in x, y and z, m^2.
    pub variance_m2: [f64; 3],
}

/// A Monte-Carlo configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Config {
    /// Seed of every draw.
    pub seed: u64,
    /// Runs.
    pub runs: usize,
    /// Process noise.
    pub noise: Noise,
    /// Bounce and drift.
    pub drift: Drift,
    /// Closed loop: a landing this close to the goal (horizontally) ends the run, m.
    pub goal_tolerance_m: f64,
    /// Closed loop: most hops a run may take.
    pub max_hops: usize,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            seed: 1,
            runs: 100,
            // The noise is discretised exactly, so the step only sets how finely contacts are
            // found: chords of 0.04 s sag g h^2 / 8 < 1 mm below the arc.
            noise: Noise { accel_psd: 0.1, step_s: 0.04, max_flight_factor: 3.0 },
            drift: Drift { samples: 100, variance_m2: [1.0, 1.0, 0.1] },
            goal_tolerance_m: 1.0,
            max_hops: 12,
        }
    }
}

/// How a trajectory or a run failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Landed with its velocity outside the landing cone of the ground it met.
    LandingCone,
    /// Landed faster than the landing speed bound.
    LandingSpeed,
    /// Met the terrain before half its planned flight time.
    MidArc,
    /// Left the terrain near the path, or flew too long.
    Lost,
    /// Closed loop: no plan from where the robot was (the analysis found no path).
    NoReplan,
    /// Closed loop: replanning from where the robot was failed (the slice from there left
    /// the terrain, say); the run keeps the message.
    ReplanError,
    /// Closed loop: more hops than allowed.
    TooManyHops,
}

impl Failure {
    /// Whether the hop itself failed (its landing, a contact mid-arc, lost), not the loop
    /// around it (no replan, a failed replan, too many hops).
    #[must_use]
    pub fn of_the_hop(self) -> bool {
        matches!(self, Self::LandingCone | Self::LandingSpeed | Self::MidArc | Self::Lost)
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::LandingCone => "landing_cone",
            Self::LandingSpeed => "landing_speed",
            Self::MidArc => "mid_arc",
            Self::Lost => "lost",
            Self::NoReplan => "no_replan",
            Self::ReplanError => "replan_error",
            Self::TooManyHops => "too_many_hops",
        })
    }
}

/// Why a replan gave no hop, when it is not that no path exists.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReplanError {
    /// Replanning from there failed for a reason of the place (the slice leaves the terrain,
    /// a plan finds no limits): the run fails with [`Failure::ReplanError`] and the message.
    #[error("{0}")]
    Failed(String),
    /// saltus broke its own promise (a plan failed its independent check): the replay stops.
    #[error("{0}")]
    Internal(String),
}

/// What a replanner gives: the first hop of a plan from where the robot is, `Ok(None)` when
/// the analysis finds no path from there.
pub type Replanned = Result<Option<Hop3d>, ReplanError>;

/// A replay that cannot go on: a bug of saltus, never a statistic.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// The rule gives no limits where a landing is judged.
    #[error("run {run}, hop {hop}: cannot judge the landing: {source}")]
    Judge {
        /// The run, from 0.
        run: usize,
        /// The hop, from 1.
        hop: usize,
        /// Why.
        source: rules::RuleError,
    },
    /// A replan broke saltus's own promise.
    #[error("closed loop, run {run}, replan {replan} from {at:?}: {message}")]
    Replan {
        /// The run, from 0.
        run: usize,
        /// The replan, from 1.
        replan: u64,
        /// Where the robot was, m.
        at: Point3<f64>,
        /// What failed.
        message: String,
    },
}

/// The terrain as a flight meets it.
pub struct World<'a> {
    /// The terrain (heights for snapping and local slopes).
    pub terrain: &'a Terrain,
    /// The terrain's triangles near the path, for casts.
    pub cast: &'a TerrainCheck,
    /// Gravity, m/s^2.
    pub gravity: f64,
    /// The forward rule: landing cones and speed bounds by local slope.
    pub rule: &'a RuleSet,
}

/// Where a flight met the terrain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The contact point, m.
    pub point: Point3<f64>,
    /// Velocity there, m/s.
    pub velocity: Vector3<f64>,
    /// Flight time, s.
    pub time_s: f64,
}

/// Flies from `p0` with velocity `v0` under gravity and process noise until the trajectory
/// meets the terrain; `None` when it leaves the terrain near the path or flies longer than
/// `max_flight_factor` planned flight times.
pub fn fly(
    world: &World<'_>,
    p0: Point3<f64>,
    v0: Vector3<f64>,
    planned_time_s: f64,
    noise: &Noise,
    rng: &mut impl Rng,
) -> Option<Contact> {
    flight(world, (p0, v0), planned_time_s, noise, rng, |_| {})
}

/// [`fly`] from `(p0, v0)`, also pushing every integration point (take-off and contact
/// included) to `trace`.
pub fn fly_traced(
    world: &World<'_>,
    (p0, v0): (Point3<f64>, Vector3<f64>),
    planned_time_s: f64,
    noise: &Noise,
    rng: &mut impl Rng,
    trace: &mut Vec<Point3<f64>>,
) -> Option<Contact> {
    trace.clear();
    trace.push(p0);
    let contact = flight(world, (p0, v0), planned_time_s, noise, rng, |p| trace.push(p));
    if let Some(c) = contact {
        trace.push(c.point);
    }
    contact
}

fn flight(
    world: &World<'_>,
    (p0, v0): (Point3<f64>, Vector3<f64>),
    planned_time_s: f64,
    noise: &Noise,
    rng: &mut impl Rng,
    mut on_step: impl FnMut(Point3<f64>),
) -> Option<Contact> {
    let h = noise.step_s;
    let q = noise.accel_psd;
    let (sv, sp) = ((q * h).sqrt(), (q * h * h * h / 12.0).sqrt());
    // Leave the ground: the first cast starts 2 mm above the take-off point.
    let (mut p, mut v) = (Point3::new(p0.x, p0.y, p0.z + 0.002), v0);
    let mut t = 0.0;
    let limit = noise.max_flight_factor * planned_time_s.max(h);
    while t < limit {
        let mut next_p = p;
        let mut next_v = v;
        for axis in 0..3 {
            let a = if axis == 2 { -world.gravity } else { 0.0 };
            let dv: f64 = sv * rng.sample::<f64, _>(StandardNormal);
            let extra: f64 = sp * rng.sample::<f64, _>(StandardNormal);
            next_p[axis] = p[axis] + v[axis] * h + 0.5 * a * h * h + 0.5 * h * dv + extra;
            next_v[axis] = v[axis] + a * h + dv;
        }
        if let Some(f) = world.cast.cast(p, next_p) {
            let point = p + (next_p - p) * f;
            let velocity = v + (next_v - v) * f;
            return Some(Contact { point, velocity, time_s: t + f * h });
        }
        world.terrain.height_at(next_p.x, next_p.y)?;
        on_step(next_p);
        (p, v, t) = (next_p, next_v, t + h);
    }
    None
}

/// Judges a contact against the limits of the ground it met: the landing cone and speed of
/// the forward rule at the local slope along the direction of motion; `Ok(None)` when it
/// passes.
///
/// # Errors
/// The [`rules::RuleError`] of a rule that gives no limits there.
pub fn judge(
    world: &World<'_>,
    c: &Contact,
    planned_time_s: f64,
) -> Result<Option<Failure>, rules::RuleError> {
    if c.time_s < 0.5 * planned_time_s {
        return Ok(Some(Failure::MidArc));
    }
    let horizontal = c.velocity.x.hypot(c.velocity.y);
    let (dx, dy) = if horizontal > 0.0 {
        (c.velocity.x / horizontal, c.velocity.y / horizontal)
    } else {
        (1.0, 0.0)
    };
    let alpha = judged_slope_tan(world.terrain, (c.point.x, c.point.y), [dx, dy]).atan();
    let limits = rules::limits("rules.forward", world.rule, alpha)?;
    let angle = c.velocity.z.atan2(horizontal);
    let speed = (horizontal * horizontal + c.velocity.z * c.velocity.z).sqrt();
    Ok(if limits.landing.margin_rad(angle) < 0.0 {
        Some(Failure::LandingCone)
    } else if speed > limits.max_landing_speed {
        Some(Failure::LandingSpeed)
    } else {
        None
    })
}

/// The slope the judge measures at `at` along the unit horizontal direction `d`, as a
/// tangent: over 1 m centred on the point; at the terrain's edge, over the half metre on the
/// terrain's side; flat only where the terrain is narrower than that.
pub(crate) fn judged_slope_tan(terrain: &Terrain, (x, y): (f64, f64), d: [f64; 2]) -> f64 {
    let z = |s: f64| terrain.height_at(x + s * d[0], y + s * d[1]);
    match (z(-0.5), z(0.5)) {
        (Some(a), Some(b)) => b - a,
        (Some(a), None) => z(0.0).map_or(0.0, |m| 2.0 * (m - a)),
        (None, Some(b)) => z(0.0).map_or(0.0, |m| 2.0 * (b - m)),
        (None, None) => 0.0,
    }
}

/// A take-off point drawn around `p` with the drift variances, snapped onto the surface.
fn drift_point(
    world: &World<'_>,
    p: Point3<f64>,
    drift: &Drift,
    rng: &mut impl Rng,
) -> Point3<f64> {
    let mut d = [0.0; 3];
    for (k, slot) in d.iter_mut().enumerate() {
        let n: f64 = rng.sample(StandardNormal);
        *slot = n * drift.variance_m2[k].sqrt();
    }
    let (x, y) = (p.x + d[0], p.y + d[1]);
    match world.terrain.height_at(x, y) {
        Some(z) => Point3::new(x, y, z),
        None => p,
    }
}

/// Order statistics of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Stats {
    /// Smallest.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl Stats {
    /// The statistics of `xs` (linear interpolation between order statistics); `None` when
    /// empty.
    #[must_use]
    pub fn of(xs: &[f64]) -> Option<Self> {
        if xs.is_empty() {
            return None;
        }
        let mut v = xs.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |f: f64| {
            let x = f * (v.len() - 1) as f64;
            let (i, frac) = (x.floor() as usize, x.fract());
            if i + 1 < v.len() { v[i] + frac * (v[i + 1] - v[i]) } else { v[i] }
        };
        Some(Self {
            min: v[0],
            q1: q(0.25),
            median: q(0.5),
            q3: q(0.75),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        })
    }
}

/// The 95 % Wilson score interval of a success rate of `successes` in `n` trials ([0, 1] when
/// `n` is 0).
#[must_use]
pub fn wilson95(successes: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054;
    let (k, n) = (successes as f64, n as f64);
    let p = k / n;
    let z2n = z * z / n;
    let centre = (p + 0.5 * z2n) / (1.0 + z2n);
    let half = z * (p * (1.0 - p) / n + z2n / (4.0 * n)).sqrt() / (1.0 + z2n);
    // The interval holds the observed rate, also where rounding would put an end past it.
    [(centre - half).clamp(0.0, p), (centre + half).clamp(p, 1.0)]
}

/// Failure counts by kind.
pub type Failures = std::collections::BTreeMap<Failure, u64>;

/// One planned hop's landings over all runs, open loop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Landing {
    /// Hop number, from 1.
    pub hop: usize,
    /// The planned landing, m.
    #[serde(serialize_with = "serialize_point")]
    pub planned: Point3<f64>,
    /// Distance of every trajectory's contact from the planned landing, m; `None` when no
    /// trajectory met the terrain.
    pub error_m: Option<Stats>,
    /// Trajectories flown.
    pub trajectories: usize,
}

/// The open-loop replay.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OpenLoop {
    /// One entry per planned hop, in order.
    pub landings: Vec<Landing>,
    /// Failures of all trajectories, by kind.
    pub failures: Failures,
    /// The trajectories the replay followed (the worst of each hop), by run, then hop, m.
    #[serde(skip)]
    pub traces: Vec<Vec<Vec<Point3<f64>>>>,
    /// Every trajectory's contact with the terrain, by hop (runs in order): the landing clouds.
    #[serde(skip)]
    pub contacts: Vec<Vec<Touchdown>>,
    /// Every failed trajectory, in run order.
    #[serde(skip)]
    pub events: Vec<Event>,
}

/// Where one trajectory of the open-loop replay met the terrain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touchdown {
    /// The run, from 0.
    pub run: usize,
    /// The contact point, m.
    pub point: Point3<f64>,
    /// Distance from the planned landing, m.
    pub error_m: f64,
    /// Why the landing failed its limits; `None` when it passed.
    pub failure: Option<Failure>,
}

/// One failed trajectory of the open-loop replay, or the end of a failed closed-loop run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// The run, from 0.
    pub run: usize,
    /// The hop, from 1.
    pub hop: usize,
    /// How it failed.
    pub failure: Failure,
    /// Where the trajectory met the terrain, m; `None` when it never did.
    pub point: Option<Point3<f64>>,
}

/// A point as the JSON outputs have always written it: `[x, y, z]`.
fn serialize_point<S: serde::Serializer>(p: &Point3<f64>, s: S) -> Result<S::Ok, S::Error> {
    <[f64; 3]>::from(*p).serialize(s)
}

fn run_seed(seed: u64, run: usize) -> u64 {
    // SplitMix64 of (seed, run): independent streams per run.
    let mut z = seed ^ (run as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The open-loop replay of `hops` (a lifted plan), `config.runs` times; `progress` is called
/// once per finished run, from any thread.
///
/// # Errors
/// [`ReplayError::Judge`] of the first run (in run order) that could not judge a landing.
pub fn open_loop(
    world: &World<'_>,
    hops: &[Hop3d],
    config: &Config,
    progress: &(dyn Fn() + Sync),
) -> Result<OpenLoop, ReplayError> {
    let runs: Vec<Result<OpenRun, ReplayError>> = (0..config.runs)
        .into_par_iter()
        .map(|run| {
            let result = open_run(world, hops, config, run)?;
            progress();
            Ok(result)
        })
        .collect();
    let mut failures = Failures::new();
    let mut traces = Vec::with_capacity(runs.len());
    let mut events = Vec::new();
    let mut all: Vec<Vec<f64>> = vec![Vec::new(); hops.len()];
    let mut contacts: Vec<Vec<Touchdown>> = vec![Vec::new(); hops.len()];
    for r in runs {
        let r = r?;
        for e in &r.events {
            *failures.entry(e.failure).or_default() += 1;
        }
        events.extend(r.events);
        for (i, e) in r.errors.into_iter().enumerate() {
            all[i].extend(e);
        }
        for (i, c) in r.contacts.into_iter().enumerate() {
            contacts[i].extend(c);
        }
        traces.push(r.traces);
    }
    let landings = hops
        .iter()
        .zip(all)
        .enumerate()
        .map(|(i, (h, e))| Landing {
            hop: i + 1,
            planned: h.landing,
            error_m: Stats::of(&e),
            trajectories: e.len(),
        })
        .collect();
    Ok(OpenLoop { landings, failures, traces, contacts, events })
}

/// What run `run` of the open loop found: each hop's landing errors and touchdowns, its
/// failures, and the trajectory of each hop flown (the worst of its drifted take-offs).
struct OpenRun {
    errors: Vec<Vec<f64>>,
    contacts: Vec<Vec<Touchdown>>,
    events: Vec<Event>,
    traces: Vec<Vec<Point3<f64>>>,
}

/// Run `run` of the open-loop replay of `hops`: each hop from the worst landing of the one
/// before, until no take-off of a hop lands.
fn open_run(
    world: &World<'_>,
    hops: &[Hop3d],
    config: &Config,
    run: usize,
) -> Result<OpenRun, ReplayError> {
    let mut rng = ChaCha12Rng::seed_from_u64(run_seed(config.seed, run));
    let mut errors = vec![Vec::new(); hops.len()];
    let mut contacts = vec![Vec::new(); hops.len()];
    let mut events = Vec::new();
    let mut traces = Vec::with_capacity(hops.len());
    let (mut trace, mut worst_trace) = (Vec::new(), Vec::new());
    let mut from = hops.first().map_or(Point3::origin(), |h| h.takeoff);
    for (i, hop) in hops.iter().enumerate() {
        let mut worst: Option<(Point3<f64>, f64)> = None;
        for _ in 0..config.drift.samples.max(1) {
            let takeoff =
                if i == 0 { from } else { drift_point(world, from, &config.drift, &mut rng) };
            let v0 = hop.takeoff_velocity;
            let t = hop.flight_time_s;
            match fly_traced(world, (takeoff, v0), t, &config.noise, &mut rng, &mut trace) {
                Some(c) => {
                    let failure = judge(world, &c, hop.flight_time_s)
                        .map_err(|source| ReplayError::Judge { run, hop: i + 1, source })?;
                    if let Some(failure) = failure {
                        events.push(Event { run, hop: i + 1, failure, point: Some(c.point) });
                    }
                    let e = (c.point - hop.landing).norm();
                    errors[i].push(e);
                    contacts[i].push(Touchdown { run, point: c.point, error_m: e, failure });
                    if worst.is_none_or(|(_, w)| e > w) {
                        worst = Some((c.point, e));
                        std::mem::swap(&mut trace, &mut worst_trace);
                    }
                }
                None => {
                    events.push(Event { run, hop: i + 1, failure: Failure::Lost, point: None });
                }
            }
        }
        let Some((p, _)) = worst else { break };
        traces.push(std::mem::take(&mut worst_trace));
        from = p;
    }
    Ok(OpenRun { errors, contacts, events, traces })
}

/// The closed-loop replay.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClosedLoop {
    /// Share of runs that reached the goal.
    pub success_rate: f64,
    /// Hops of the runs that reached the goal.
    pub hops: Option<Stats>,
    /// Horizontal distance to the goal where each run ended, m.
    pub final_error_m: Option<Stats>,
    /// Why runs failed, by kind (one per failed run).
    pub failures: Failures,
    /// Replans made, over all runs.
    pub replans: u64,
    /// Every failed replan, in run order (present when there is one).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub replan_errors: Vec<FailedReplan>,
    /// Every run, in order.
    #[serde(skip)]
    pub runs: Vec<ClosedRun>,
}

/// A replan that failed ([`Failure::ReplanError`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FailedReplan {
    /// The run, from 0.
    pub run: usize,
    /// The replan, from 1.
    pub replan: u64,
    /// Where the robot was, m.
    #[serde(serialize_with = "serialize_point")]
    pub at: Point3<f64>,
    /// Why it failed.
    pub message: String,
}

/// One closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedRun {
    /// Where the robot stood: at the start, then after each hop (landed and drifted), m.
    pub path: Vec<Point3<f64>>,
    /// Horizontal distance to the goal where the run ended, m.
    pub final_error_m: f64,
    /// Why the run failed; `None` when it reached the goal.
    pub failure: Option<Failure>,
    /// The message of a [`Failure::ReplanError`].
    pub message: Option<String>,
    /// Replans made.
    pub replans: u64,
}

impl ClosedRun {
    /// Hops flown.
    #[must_use]
    pub fn hops(&self) -> usize {
        self.path.len().saturating_sub(1)
    }
}

/// The closed-loop replay: from the start, fly the first hop of a fresh plan (`replan` from
/// where the robot is with the hops left of the budget: [`Replanned`]), land with noise, and
/// unless that landing is within the goal tolerance of `goal` (success) drift once and replan,
/// until the goal or a limit; `progress` is called once per finished run, from
/// any thread. A replan with [`ReplanError::Failed`] ends its run as
/// [`Failure::ReplanError`], message kept.
///
/// # Errors
/// The first [`ReplayError`] in run order: a landing that cannot be judged, or a replan with
/// [`ReplanError::Internal`].
pub fn closed_loop(
    world: &World<'_>,
    ends: (Point3<f64>, Point3<f64>),
    replan: &(dyn Fn(Point3<f64>, usize) -> Replanned + Sync),
    config: &Config,
    progress: &(dyn Fn() + Sync),
) -> Result<ClosedLoop, ReplayError> {
    let replan = |at, left, (): &mut ()| replan(at, left);
    closed_loop_with(world, ends, &replan, config, progress).map(|(closed, _)| closed)
}

/// [`closed_loop`] with a state of each run that its replans keep (the rest of the plan the
/// robot follows, say): each run starts with `C::default()`, every replan of the run is handed
/// the run's state, and the states come back in run order, beside the runs.
///
/// # Errors
/// As [`closed_loop`].
pub fn closed_loop_with<C: Default + Send>(
    world: &World<'_>,
    (start, goal): (Point3<f64>, Point3<f64>),
    replan: &(dyn Fn(Point3<f64>, usize, &mut C) -> Replanned + Sync),
    config: &Config,
    progress: &(dyn Fn() + Sync),
) -> Result<(ClosedLoop, Vec<C>), ReplayError> {
    let runs: Vec<Result<(ClosedRun, C), ReplayError>> = (0..config.runs)
        .into_par_iter()
        .map(|run| {
            let mut state = C::default();
            let replan = |at: Point3<f64>, left: usize| replan(at, left, &mut state);
            let result = closed_run(world, (start, goal), replan, config, run);
            progress();
            result.map(|r| (r, state))
        })
        .collect();
    let (runs, states) = runs.into_iter().collect::<Result<(Vec<_>, Vec<_>), _>>()?;
    Ok((summarise(runs, config.runs), states))
}

fn closed_run(
    world: &World<'_>,
    (start, goal): (Point3<f64>, Point3<f64>),
    mut replan: impl FnMut(Point3<f64>, usize) -> Replanned,
    config: &Config,
    run: usize,
) -> Result<ClosedRun, ReplayError> {
    let mut rng = ChaCha12Rng::seed_from_u64(run_seed(config.seed ^ 0xC105_ED10_0000_0000, run));
    let to_goal = |p: Point3<f64>| (p.x - goal.x).hypot(p.y - goal.y);
    let mut path = vec![start];
    let end = |path: Vec<Point3<f64>>, at: Point3<f64>, failure: Option<Failure>, replans: u64| {
        Ok(ClosedRun { path, final_error_m: to_goal(at), failure, message: None, replans })
    };
    loop {
        let at = path[path.len() - 1];
        let hops = path.len() - 1;
        if hops == 0 && to_goal(at) <= config.goal_tolerance_m {
            return end(path, at, None, 0);
        }
        if hops == config.max_hops {
            return end(path, at, Some(Failure::TooManyHops), hops as u64);
        }
        let replans = hops as u64 + 1;
        let hop = match replan(at, config.max_hops - hops) {
            Ok(Some(hop)) => hop,
            Ok(None) => return end(path, at, Some(Failure::NoReplan), replans),
            Err(ReplanError::Failed(message)) => {
                return Ok(ClosedRun {
                    final_error_m: to_goal(at),
                    path,
                    failure: Some(Failure::ReplanError),
                    message: Some(message),
                    replans,
                });
            }
            Err(ReplanError::Internal(message)) => {
                return Err(ReplayError::Replan { run, replan: replans, at, message });
            }
        };
        let (v0, t) = (hop.takeoff_velocity, hop.flight_time_s);
        let Some(c) = fly(world, hop.takeoff, v0, t, &config.noise, &mut rng) else {
            return end(path, at, Some(Failure::Lost), replans);
        };
        let judged = judge(world, &c, t).map_err(|source| ReplayError::Judge {
            run,
            hop: hops + 1,
            source,
        })?;
        if let Some(f) = judged {
            path.push(c.point);
            return end(path, c.point, Some(f), replans);
        }
        // A landing within the tolerance reaches the goal; the drift draws the take-off point
        // of a next hop, and there is none.
        if to_goal(c.point) <= config.goal_tolerance_m {
            path.push(c.point);
            return end(path, c.point, None, replans);
        }
        path.push(drift_point(world, c.point, &config.drift, &mut rng));
    }
}

fn summarise(runs: Vec<ClosedRun>, n: usize) -> ClosedLoop {
    let mut failures = Failures::new();
    let (mut hops, mut finals, mut ok, mut replans) = (Vec::new(), Vec::new(), 0usize, 0u64);
    let mut replan_errors = Vec::new();
    for (run, r) in runs.iter().enumerate() {
        replans += r.replans;
        if let (Some(Failure::ReplanError), Some(message), Some(at)) =
            (r.failure, &r.message, r.path.last())
        {
            replan_errors.push(FailedReplan {
                run,
                replan: r.replans,
                at: *at,
                message: message.clone(),
            });
        }
        if r.final_error_m.is_finite() {
            finals.push(r.final_error_m);
        }
        match r.failure {
            None => {
                ok += 1;
                hops.push(r.hops() as f64);
            }
            Some(f) => *failures.entry(f).or_default() += 1,
        }
    }
    ClosedLoop {
        success_rate: if n == 0 { 0.0 } else { ok as f64 / n as f64 },
        hops: Stats::of(&hops),
        final_error_m: Stats::of(&finals),
        failures,
        replans,
        replan_errors,
        runs,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_wilson_interval_matches_its_closed_form() {
        // 8 of 10: the textbook interval [0.4902, 0.9433].
        let [lo, hi] = super::wilson95(8, 10);
        assert!((lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4, "{lo} {hi}");
        let [lo, hi] = super::wilson95(0, 0);
        assert!(lo.abs() < 1e-15 && (hi - 1.0).abs() < 1e-15);
        // All successes: the upper end is exactly 1 (the rate itself), the lower above 0.96.
        let [lo, hi] = super::wilson95(100, 100);
        assert!((hi - 1.0).abs() < 1e-15 && lo > 0.96, "{lo}");
    }
}
