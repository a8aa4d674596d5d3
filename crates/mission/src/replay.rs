//! The main job's replay of a planned mission: the open loop of its hops, the closed loop of
//! each planner (fewest hops, safest, min_success; and the deprecated margins' loop when the
//! scenario sets a margin), and their results as montecarlo.json holds them
//! ([`Replay::file`]).
//!
//! ```no_run
//! use saltus_mission::Mission;
//! use saltus_mission::replay::{Request, replay};
//!
//! let scenario = saltus_format::scenario::read("configs/mars.toml".as_ref())?;
//! let mission = Mission::prepare(scenario)?;
//! let plan = mission.plan(false)?;
//! let done = replay(&mission, &plan, &Request { seed: Some(7), runs: Some(50) }, &())?;
//! for entry in done.file().closed_loops {
//!     println!("{}: {:.1} %", entry.planner.name(), 100.0 * entry.success_rate);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use nalgebra::Point3;
use saltus_chta::Plan;
use saltus_chta::risk::Objective;
use saltus_format::scenario::Scenario;
use saltus_montecarlo::{
    ClosedLoop, Config, Drift, FailedReplan, Failures, LoopPrediction, Noise, OpenLoop,
    ReplayError, Stats, World, closed_loop_with, open_loop, predict_closed_loop, wilson95,
};
use saltus_slice::rules::{RuleError, Rules};
use serde::Serialize;

pub use saltus_montecarlo::{RELIABILITY_EDGES, ReliabilityBin};

use saltus_collision::TerrainCheck;
use saltus_lift::Hop3d;

use crate::{
    Course, Mission, MissionError, Planner, Repair, Replanner, Waypoints, plan_checked,
    risk_options,
};

/// The deprecated margins' loop by default: plans keep this far from the cone limits, deg.
pub const ROBUST_MARGIN_DEG: f64 = 5.0;
/// The deprecated margins' loop by default: share of each speed bound kept in reserve.
pub const ROBUST_SPEED_SHARE: f64 = 0.05;
/// The threshold of the `min_success` closed loop when the scenario sets none.
pub const DEFAULT_MIN_SUCCESS: f64 = 0.95;
/// Plan repair of the risk-aware closed loops by default: a take-off this close to the
/// planned one keeps the plan ([`Repair::within_m`]), m.
pub const DEFAULT_REPAIR_WITHIN_M: f64 = 3.0;
/// Plan repair: how much less likely than planned the aimed hop may be ([`Repair::slack`]).
pub const REPAIR_SLACK: f64 = 0.01;

/// What a replay is asked for beyond the scenario: `None` takes the scenario's value, else
/// the default of [`saltus_montecarlo::Config`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Request {
    /// Seed of the draws.
    pub seed: Option<u64>,
    /// Runs of each loop.
    pub runs: Option<usize>,
}

/// What a replay tells as it goes, from any thread.
pub trait Progress: Sync {
    /// A loop begins ("open loop", "closed loop, safest", ...).
    fn stage(&self, _name: &str) {}
    /// One run of the current loop is done.
    fn run_done(&self) {}
}

/// No progress told.
impl Progress for () {}

/// The margins of the deprecated loop and the rules they narrow.
#[derive(Clone, Debug)]
pub struct Margins {
    /// Cones narrowed by this at each end, deg.
    pub cone_margin_deg: f64,
    /// Share of each speed bound kept in reserve.
    pub speed_margin_share: f64,
    /// The scenario's rules narrowed by both.
    pub rules: Rules,
}

/// The deprecated margins' loop's margins, when the scenario sets one, with the rules they
/// narrow: checked before any work, since a margin that empties a cone would fail every
/// replan.
///
/// # Errors
/// [`MissionError::Margin`] when a margin leaves nothing of a cone.
pub fn margins(scenario: &Scenario) -> Result<Option<Margins>, MissionError> {
    if !sets_margin(scenario) {
        return Ok(None);
    }
    let mc = scenario.montecarlo;
    let cone_margin_deg = mc.robust_cone_margin_deg.unwrap_or(ROBUST_MARGIN_DEG);
    let speed_margin_share = mc.robust_speed_margin.unwrap_or(ROBUST_SPEED_SHARE);
    let rules = scenario.rules.with_margin(cone_margin_deg, speed_margin_share).map_err(
        |source: RuleError| MissionError::Margin {
            margin_deg: cone_margin_deg,
            default: mc.robust_cone_margin_deg.is_none(),
            source,
        },
    )?;
    Ok(Some(Margins { cone_margin_deg, speed_margin_share, rules }))
}

/// The loops a replay of `scenario` flies after its open loop: the three planners', and the
/// margins' loop when the scenario sets a margin.
#[must_use]
pub fn closed_loop_count(scenario: &Scenario) -> usize {
    3 + usize::from(sets_margin(scenario))
}

fn sets_margin(scenario: &Scenario) -> bool {
    let mc = scenario.montecarlo;
    mc.robust_cone_margin_deg.is_some() || mc.robust_speed_margin.is_some()
}

/// The hops a closed loop flew, over every run: the failures its planner's model predicted for
/// them against the failures observed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PerHop {
    /// Hops flown.
    pub flown: u64,
    /// The sum over them of 1 - p, p the model's probability that the hop succeeds, flown from
    /// where its replan started.
    pub predicted_failures: f64,
    /// Hops that failed: a landing outside its cone or too fast, a contact mid-arc, or lost.
    pub observed_failures: u64,
    /// (observed - predicted) / sqrt(predicted), the Poisson z of the difference.
    pub z: f64,
}

/// Hops flown, each with the model's probability that it succeeds and whether it did.
type ScoredHops = Vec<(f64, bool)>;

/// Each hop of each run, in run order, with the model's probability that it succeeds and
/// whether it did; `None` when a hop is not scored. A run's hops all succeeded but its last,
/// when the run ended at a failed hop.
fn scored_hops(runs: &[saltus_montecarlo::ClosedRun], courses: &[Course]) -> Option<ScoredHops> {
    let mut out = Vec::new();
    for (run, course) in runs.iter().zip(courses) {
        let flown = course.flown();
        let failed_last = run.failure.is_some_and(saltus_montecarlo::Failure::of_the_hop);
        for (i, p) in flown.iter().enumerate() {
            out.push(((*p)?, !(failed_last && i + 1 == flown.len())));
        }
    }
    Some(out)
}

impl PerHop {
    fn of(hops: &[(f64, bool)]) -> Self {
        let predicted_failures: f64 = hops.iter().map(|(p, _)| 1.0 - p).sum();
        let observed_failures = hops.iter().filter(|(_, ok)| !ok).count() as u64;
        let z =
            (observed_failures as f64 - predicted_failures) / predicted_failures.max(1e-12).sqrt();
        Self { flown: hops.len() as u64, predicted_failures, observed_failures, z }
    }
}

/// One planner's closed loop.
#[derive(Clone, Debug)]
pub struct PlannerLoop {
    /// The planner it replans with.
    pub planner: Planner,
    /// What its runs came to.
    pub closed: ClosedLoop,
    /// The model's prediction of the loop ([`predict_closed_loop`]).
    pub prediction: LoopPrediction,
    /// The predicted mission success of its first plan, from the start.
    pub first_plan_predicted_success: Option<f64>,
    /// `MinSuccess` only: its replans where no plan reached the threshold and the safest flew.
    pub replans_below_min_success: u64,
    /// Its hops' predicted failures against those observed (`None` where the replans are not
    /// scored: the margins' loop, planned by stricter rules than the replay judges by).
    pub per_hop: Option<PerHop>,
    /// Its hops binned by predicted success (empty where they are not scored).
    pub reliability: Vec<ReliabilityBin>,
    /// Hops flown on a repaired plan instead of a replan's; `None` for a loop that does not
    /// repair.
    pub repairs: Option<u64>,
}

/// A mission replayed: its configuration, the open loop, each planner's closed loop and the
/// margins' loop.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The draws' configuration.
    pub config: Config,
    /// The plan's hops flown open loop.
    pub open_loop: OpenLoop,
    /// Fewest hops, safest and min_success, in that order.
    pub closed_loops: Vec<PlannerLoop>,
    /// The deprecated margins' loop, when the scenario sets a margin.
    pub robust: Option<(Margins, ClosedLoop)>,
}

/// Replays `plan` of `m` (feasible: it has hops) for `request`, telling `progress`.
///
/// # Errors
/// [`MissionError::Margin`] as [`margins`]; [`MissionError::Internal`] when the plan has no
/// hop, a replay cannot judge a landing or a replan breaks saltus's own promise; the
/// [`MissionError`] of the fewest-hops plan whose prediction the first loop reports.
pub fn replay(
    m: &Mission,
    plan: &Plan,
    request: &Request,
    progress: &dyn Progress,
) -> Result<Replay, MissionError> {
    let cast = m.replay_cast().map_err(|e| MissionError::Internal(e.to_string()))?;
    replay_way(m, &m.lift(plan), Way::Line(plan), &cast, request, progress)
}

/// Replays a route of `m`: its `hops` (every leg's, in order, lifted) flown open loop, and
/// closed loops that fly through its `waypoints` ([`Replanner::through`]), each replan planned
/// for the loop's planner to the waypoint of the leg it is on. The flights are cast against the
/// terrain within [`crate::REPLAY_CORRIDOR_M`] of the route ([`crate::route_cast`]); `m`'s slice
/// may be any leg's (the s-g line may cross holes the route goes around).
///
/// # Errors
/// As [`replay`].
pub fn replay_route(
    m: &Mission,
    hops: &[Hop3d],
    waypoints: &Waypoints,
    request: &Request,
    progress: &dyn Progress,
) -> Result<Replay, MissionError> {
    let ends = (m.scenario.start, m.scenario.goal);
    let cast = crate::route_cast(&m.terrain, ends, waypoints.points())
        .map_err(|e| MissionError::Internal(e.to_string()))?;
    replay_way(m, hops, Way::Route(waypoints), &cast, request, progress)
}

/// Which way the closed loops go: along the line of the plan, or through a route's waypoints.
#[derive(Clone, Copy)]
enum Way<'a> {
    Line(&'a Plan),
    Route(&'a Waypoints),
}

fn replay_way(
    m: &Mission,
    hops: &[Hop3d],
    way: Way<'_>,
    cast: &TerrainCheck,
    request: &Request,
    progress: &dyn Progress,
) -> Result<Replay, MissionError> {
    let margins = margins(&m.scenario)?;
    let first = hops
        .first()
        .ok_or_else(|| MissionError::Internal("a replay of a plan without hops".to_owned()))?;
    let world = m.replay_world(cast);
    let config = crate::montecarlo_config(&m.scenario, request.seed, request.runs);
    let tick = || progress.run_done();
    progress.stage("open loop");
    let open = open_loop(&world, hops, &config, &tick).map_err(replay_failed("open loop"))?;
    let goal = match way {
        Way::Line(_) => Point3::from(m.slice.world(m.slice.chain_goal())),
        Way::Route(_) => hops.last().map_or(first.landing, |h| h.landing),
    };
    let loops =
        Loops { m, world: &world, ends: (first.takeoff, goal), config: &config, progress, way };
    let closed_loops = loops.planners()?;
    let robust = match margins {
        Some(margins) => {
            let closed = loops.margins(&margins.rules)?;
            Some((margins, closed))
        }
        None => None,
    };
    Ok(Replay { config, open_loop: open, closed_loops, robust })
}

fn replay_failed(what: &str) -> impl FnOnce(ReplayError) -> MissionError + '_ {
    move |e| MissionError::Internal(format!("{what}: {e}"))
}

/// What every closed loop of a replay flies in.
struct Loops<'a> {
    m: &'a Mission,
    world: &'a World<'a>,
    ends: (Point3<f64>, Point3<f64>),
    config: &'a Config,
    progress: &'a dyn Progress,
    way: Way<'a>,
}

impl Loops<'_> {
    /// A replanner for `planners` by `rules`, through the route's waypoints when there is one.
    fn replanner(&self, rules: &Rules, planners: &[Planner]) -> Replanner<'_> {
        let m = self.m;
        let replanner = Replanner::new(&m.scenario, &m.terrain, rules.clone(), planners);
        match self.way {
            Way::Line(_) => replanner,
            Way::Route(waypoints) => replanner.through(waypoints.clone()),
        }
    }

    /// The closed loop of each planner, with the predicted success of its first plan.
    fn planners(&self) -> Result<Vec<PlannerLoop>, MissionError> {
        let m = self.m;
        let threshold = match m.scenario.objective {
            Objective::MinSuccess(p) => p,
            _ => DEFAULT_MIN_SUCCESS,
        };
        // The risk-aware planners share one replanner: they plan from one search, and their
        // loops draw the same noise, so they often stand on the same spot. The replay always
        // judges landings by the scenario's own limits.
        let rules = &m.scenario.rules;
        let paper = self.replanner(rules, &[Planner::FewestHops]);
        let risk_aware = [Planner::Safest, Planner::MinSuccess(threshold)];
        let mut risk = self.replanner(rules, &risk_aware);
        let within_m = m.scenario.montecarlo.repair_within_m.unwrap_or(DEFAULT_REPAIR_WITHIN_M);
        if within_m > 0.0 {
            risk = risk.with_repair(Repair { within_m, slack: REPAIR_SLACK });
        }
        let mut closed = Vec::new();
        for planner in [Planner::FewestHops, Planner::Safest, Planner::MinSuccess(threshold)] {
            let replanner = if planner.objective().is_some() { &risk } else { &paper };
            let stage = format!("closed loop, {}", planner.name());
            let (result, scored, repairs) = self.fly(&stage, "closed loop", replanner, planner)?;
            let replans_below_min_success = replanner.below_min_success(planner);
            let prediction = self.predict(&stage, replanner, planner)?;
            let first_plan_predicted_success = match (planner.objective(), self.way) {
                (None, Way::Line(plan)) => fewest_hops_prediction(m, plan)?,
                // The loops fly this plan first; the replanner made it already.
                _ => replanner
                    .first_plan_success(planner, self.ends.0, self.config.max_hops)
                    .map_err(|e| {
                        MissionError::Internal(format!(
                            "closed loop, {}: the first plan: {e}",
                            planner.name()
                        ))
                    })?,
            };
            closed.push(PlannerLoop {
                planner,
                closed: result,
                prediction,
                first_plan_predicted_success,
                replans_below_min_success,
                per_hop: scored.as_deref().map(PerHop::of),
                reliability: scored.as_deref().map(ReliabilityBin::of).unwrap_or_default(),
                repairs: (within_m > 0.0 && planner.objective().is_some()).then_some(repairs),
            });
        }
        Ok(closed)
    }

    /// The model's closed loop of `planner` with `replanner`, told as `stage`'s prediction:
    /// `montecarlo.prediction_runs` runs, as many as the replay's by default.
    fn predict(
        &self,
        stage: &str,
        replanner: &Replanner<'_>,
        planner: Planner,
    ) -> Result<LoopPrediction, MissionError> {
        let m = self.m;
        let model = crate::success_model(&m.scenario, &m.terrain, &m.slice).model;
        let runs = m.scenario.montecarlo.prediction_runs.unwrap_or(self.config.runs);
        self.progress.stage(&format!("{stage}, prediction"));
        let next = |at: Point3<f64>, left: usize, course: &mut Course| {
            replanner.next(planner, at, left, course).hop
        };
        predict_closed_loop(self.world, &model, self.ends, &next, self.config, runs)
            .map_err(|e| MissionError::Internal(format!("{stage}, its prediction: {e}")))
    }

    /// The margins' closed loop, replanning the fewest hops by `rules`.
    fn margins(&self, rules: &Rules) -> Result<ClosedLoop, MissionError> {
        let replanner = self.replanner(rules, &[Planner::FewestHops]);
        self.fly("closed loop, margins", "robust closed loop", &replanner, Planner::FewestHops)
            .map(|(closed, _, _)| closed)
    }

    /// The closed loop of `planner` with `replanner`, told as `stage`, its hops scored (when
    /// the planner scores them), and the hops it flew on a repaired plan; a failure says it
    /// was `what`'s.
    fn fly(
        &self,
        stage: &str,
        what: &str,
        replanner: &Replanner<'_>,
        planner: Planner,
    ) -> Result<(ClosedLoop, Option<ScoredHops>, u64), MissionError> {
        self.progress.stage(stage);
        let tick = || self.progress.run_done();
        let next = |at: Point3<f64>, left: usize, course: &mut Course| {
            replanner.next(planner, at, left, course).hop
        };
        let (closed, courses) = closed_loop_with(self.world, self.ends, &next, self.config, &tick)
            .map_err(replay_failed(what))?;
        let hops = scored_hops(&closed.runs, &courses);
        Ok((closed, hops, courses.iter().map(Course::repairs).sum()))
    }
}

/// The predicted mission success of the paper's plan from the start: the main plan's when it
/// was made for that objective, else a plan for it.
fn fewest_hops_prediction(m: &Mission, main: &Plan) -> Result<Option<f64>, MissionError> {
    if let Some(r) = main.risk.as_ref().filter(|r| r.objective == Objective::FewestHops) {
        return Ok(Some(r.predicted_success));
    }
    let mut risk = risk_options(&m.scenario, false);
    risk.objective = Objective::FewestHops;
    let plan = plan_checked(&m.scenario, &m.terrain, &m.slice, &m.chain, Some(risk))?;
    Ok(plan.risk.map(|r| r.predicted_success))
}

/// The deprecated margins' loop, as montecarlo.json holds it.
#[derive(Serialize)]
pub struct RobustEntry<'a> {
    /// As [`Margins::cone_margin_deg`].
    pub cone_margin_deg: f64,
    /// As [`Margins::speed_margin_share`].
    pub speed_margin_share: f64,
    /// What its runs came to.
    pub closed_loop: &'a ClosedLoop,
}

/// One closed loop of `closed_loops`, as montecarlo.json holds it.
#[derive(Serialize)]
pub struct ClosedLoopEntry<'a> {
    /// fewest_hops, safest or min_success.
    pub planner: saltus_format::plan::ObjectiveFile,
    /// The threshold of `min_success`.
    pub min_success: Option<f64>,
    /// Runs flown.
    pub runs: usize,
    /// Share of the runs that reached the goal.
    pub success_rate: f64,
    /// Its 95 % Wilson interval.
    pub wilson95: [f64; 2],
    /// The model's prediction of this closed loop's success.
    pub predicted_success: f64,
    /// The prediction: its standard error, the model's runs and their mean hops.
    pub prediction: LoopPrediction,
    /// The predicted mission success of the planner's first plan (from the start).
    pub first_plan_predicted_success: Option<f64>,
    /// Hops flown by the runs that reached the goal.
    pub hops: Option<Stats>,
    /// Distance to the goal where each run ended, m.
    pub final_error_m: Option<Stats>,
    /// Runs ended by each kind of failure.
    pub failures: &'a Failures,
    /// Replans made, over every run.
    pub replans: u64,
    /// Hops flown on a repaired plan (its next hop aimed again) instead of a replan's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repairs: Option<u64>,
    /// min_success only: replans where no plan reached the threshold and the safest flew.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replans_below_min_success: Option<u64>,
    /// Every failed replan, in run order.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    pub replan_errors: &'a [FailedReplan],
    /// The hops flown, their predicted and observed failures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub per_hop: Option<PerHop>,
    /// The hops flown binned by predicted success: the reliability diagram.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    pub reliability: &'a [ReliabilityBin],
}

/// montecarlo.json.
#[derive(Serialize)]
pub struct MonteCarloFile<'a> {
    /// Seed of the draws.
    pub seed: u64,
    /// Runs of each loop.
    pub runs: usize,
    /// The flight noise.
    pub noise: &'a Noise,
    /// The take-off drift.
    pub drift: &'a Drift,
    /// The plan's hops flown open loop.
    pub open_loop: &'a OpenLoop,
    /// Each planner's closed loop.
    pub closed_loops: Vec<ClosedLoopEntry<'a>>,
    /// Deprecated: the fewest-hops entry of `closed_loops`.
    pub closed_loop: &'a ClosedLoop,
    /// Deprecated: only when the scenario sets a margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustEntry<'a>>,
}

impl Replay {
    /// The replay of `plan` as `saltus run` prints it: the plan's table, then each landing's
    /// open-loop error and each closed loop's success, interval, prediction and failures.
    #[must_use]
    pub fn summary(&self, plan: &Plan) -> String {
        saltus_format::table::plan_table(plan) + &self.replay_summary()
    }

    /// [`Replay::summary`] without the plan's table: each landing's open-loop error and each
    /// closed loop's success, interval, prediction and failures.
    #[must_use]
    pub fn replay_summary(&self) -> String {
        use std::fmt::Write as _;
        let done = self;
        let (config, open, file) = (&done.config, &done.open_loop, done.file());
        let mut text = String::new();
        let _ = writeln!(
            text,
            "Monte Carlo: {} runs, seed {}, {} take-off draws per landing",
            config.runs, config.seed, config.drift.samples
        );
        for l in &open.landings {
            if let Some(e) = l.error_m {
                let _ = writeln!(
                    text,
                    "  open loop, landing {}: error median {:.2} m, q3 {:.2} m, max {:.2} m over {} trajectories",
                    l.hop, e.median, e.q3, e.max, l.trajectories
                );
            }
        }
        let _ = writeln!(
            text,
            "  closed loop      success   95 % interval    predicted  median hops  failures"
        );
        for e in &file.closed_loops {
            let name = match e.min_success {
                Some(p) => format!("{} {p}", e.planner.name()),
                None => e.planner.name().to_owned(),
            };
            let failures: Vec<String> =
                e.failures.iter().map(|(k, n)| format!("{k} {n}")).collect();
            let _ = writeln!(
                text,
                "  {name:16} {:6.1} %   [{:5.1}, {:5.1}] %   {:>7}    {:>5}        {}",
                100.0 * e.success_rate,
                100.0 * e.wilson95[0],
                100.0 * e.wilson95[1],
                format!("{:.1} %", 100.0 * e.predicted_success),
                e.hops.map_or_else(|| "-".to_owned(), |h| format!("{}", h.median)),
                if failures.is_empty() { "-".to_owned() } else { failures.join(", ") }
            );
            let p = e.prediction;
            let _ = writeln!(
                text,
                "    predicted by the model's closed loop over {} runs (standard error {:.1} points, {:.1} hops a run); the first plan alone {}",
                p.runs,
                100.0 * p.standard_error,
                p.mean_hops,
                e.first_plan_predicted_success
                    .map_or_else(|| "-".to_owned(), |f| format!("{:.1} %", 100.0 * f)),
            );
            if let Some(h) = e.per_hop {
                let repaired = e.repairs.map_or_else(String::new, |n| format!(" ({n} repaired)"));
                let _ = writeln!(
                    text,
                    "    {} hops flown{repaired}: {:.1} failures predicted by the model, {} observed (z {:+.2})",
                    h.flown, h.predicted_failures, h.observed_failures, h.z
                );
            }
            if let Some(first) = e.replan_errors.first() {
                let _ = writeln!(
                    text,
                    "    {} replans failed (replan_error); the first, run {} replan {}: {}",
                    e.replan_errors.len(),
                    first.run,
                    first.replan,
                    first.message
                );
            }
        }
        if let Some((margins, r)) = &done.robust {
            let _ = writeln!(
                text,
                "  closed loop with {} deg and {:.0} % margins (deprecated): success {:.0} %",
                margins.cone_margin_deg,
                100.0 * margins.speed_margin_share,
                100.0 * r.success_rate
            );
        }
        text
    }

    /// The replay as montecarlo.json holds it.
    ///
    /// # Panics
    /// Never: a [`Replay`] made by [`replay`] has every planner's loop.
    #[must_use]
    pub fn file(&self) -> MonteCarloFile<'_> {
        MonteCarloFile {
            seed: self.config.seed,
            runs: self.config.runs,
            noise: &self.config.noise,
            drift: &self.config.drift,
            open_loop: &self.open_loop,
            closed_loops: self.closed_loops.iter().map(|l| l.entry(self.config.runs)).collect(),
            closed_loop: &self.closed_loops[0].closed,
            robust: self.robust.as_ref().map(|(margins, closed)| RobustEntry {
                cone_margin_deg: margins.cone_margin_deg,
                speed_margin_share: margins.speed_margin_share,
                closed_loop: closed,
            }),
        }
    }

    /// montecarlo.json's text, with its final newline.
    ///
    /// # Errors
    /// [`MissionError::Internal`] when it cannot be encoded (a bug).
    pub fn to_json(&self) -> Result<String, MissionError> {
        let mut json = serde_json::to_string_pretty(&self.file()).map_err(|e| {
            MissionError::Internal(format!("cannot encode the Monte-Carlo results: {e}"))
        })?;
        json.push('\n');
        Ok(json)
    }
}

impl PlannerLoop {
    fn entry(&self, runs: usize) -> ClosedLoopEntry<'_> {
        let c = &self.closed;
        let failed: u64 = c.failures.values().sum();
        let runs_u = runs as u64;
        let min_success = match self.planner {
            Planner::MinSuccess(p) => Some(p),
            _ => None,
        };
        ClosedLoopEntry {
            planner: self.planner.objective_file(),
            min_success,
            runs,
            success_rate: c.success_rate,
            wilson95: wilson95(runs_u.saturating_sub(failed), runs_u),
            predicted_success: self.prediction.success,
            prediction: self.prediction,
            first_plan_predicted_success: self.first_plan_predicted_success,
            hops: c.hops,
            final_error_m: c.final_error_m,
            failures: &c.failures,
            replans: c.replans - self.repairs.unwrap_or(0),
            repairs: self.repairs,
            replans_below_min_success: min_success.map(|_| self.replans_below_min_success),
            replan_errors: &c.replan_errors,
            per_hop: self.per_hop,
            reliability: &self.reliability,
        }
    }
}
