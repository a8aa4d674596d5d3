//! One mission run to its result line.

use std::collections::BTreeMap;
use std::time::Instant;

use saltus_format::plan::FrameFile;
use saltus_format::scenario::{Routing, Scenario};
use saltus_mission::{objective_risk, plan_checked};
use saltus_terrain::{EnuFrame, Terrain};
use serde::{Deserialize, Serialize};

use crate::missions::{Batch, MissionSpec};
use crate::terrain::BatchTerrain;

/// The open-loop replay of a mission, as its line gives it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloSummary {
    /// Flights per hop.
    pub runs: usize,
    /// The replay's seed.
    pub seed: u64,
    /// Median landing error of every hop, in order, m.
    pub median_error_m: Vec<Option<f64>>,
    /// The distribution of the last landing's error, m.
    pub final_error_m: Option<saltus_montecarlo::Stats>,
    /// Failed flights by kind.
    pub failures: BTreeMap<String, u64>,
}

/// What came of a mission, as its line gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A plan or route was found.
    Feasible,
    /// None exists, or none was found (the line's `reason` says which).
    Infeasible,
    /// The mission could not be planned (the line's `reason` says why).
    Error,
}

impl Status {
    /// Its name in lines and summaries.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Feasible => "feasible",
            Self::Infeasible => "infeasible",
            Self::Error => "error",
        }
    }
}

/// One line of the results: a mission and what came of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Line {
    /// The mission's id.
    pub id: String,
    /// Its terrain's id.
    pub terrain: String,
    /// As the manifest gives it: m, world; on a geographic DEM [longitude deg, latitude deg,
    /// height m].
    pub start: [f64; 3],
    /// As `start`.
    pub goal: [f64; 3],
    /// On a geographic DEM, the local ENU frame the mission is planned in (about the midpoint
    /// of s and g on the body's sphere), as the plan JSON's `frame`.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub frame: Option<FrameFile>,
    /// What came of it.
    pub status: Status,
    /// The plan's hops, when feasible.
    pub hop_count: Option<usize>,
    /// The sum of the plan's take-off speeds, m/s, when feasible.
    pub total_takeoff_speed: Option<f64>,
    /// The resolution the plan was found at.
    pub points_per_segment: Option<usize>,
    /// Wall time of the mission, s.
    pub time_s: f64,
    /// Why it is infeasible or an error.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub reason: Option<String>,
    /// The open-loop replay (`--montecarlo`), when feasible.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub montecarlo: Option<MonteCarloSummary>,
    /// [`Routing::Waypoints`] in a routed batch; absent along the line.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub routing: Option<Routing>,
    /// The route's legs, when feasible (routed batches).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub legs: Option<usize>,
    /// The hops of the plan along the line, when it has one (routed batches).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub line_hop_count: Option<u64>,
}

impl Line {
    /// The horizontal start-goal distance, m: on a geographic DEM (a line with a `frame`) the
    /// great-circle distance on the body's sphere.
    #[must_use]
    pub fn distance_m(&self) -> f64 {
        match &self.frame {
            None => (self.goal[0] - self.start[0]).hypot(self.goal[1] - self.start[1]),
            Some(f) => saltus_terrain::great_circle_m(self.start, self.goal, f.body_radius_m),
        }
    }
}

/// Why one mission gave no plan: its line's `reason`.
#[derive(Debug, thiserror::Error)]
enum Failure {
    #[error(transparent)]
    Mission(#[from] saltus_mission::MissionError),
    #[error(transparent)]
    Terrain(#[from] saltus_collision::CheckError),
    /// The replay's own fault; its cause is in the message, as the CLI's internal errors say it.
    #[error("internal error (please report): open loop: {0}")]
    OpenLoop(saltus_montecarlo::ReplayError),
}

/// Plans mission `m` of `batch` (and replays it open loop `montecarlo` times when feasible):
/// its line. A mission that fails is a line with status `error` and the reason, never an error
/// of the batch.
///
/// With `routing = "waypoints"` the mission is routed (and its route's hops replayed open loop,
/// cast against the terrain about the route): its line gains `routing`, the number of `legs`
/// and the hops of the line's own plan.
#[must_use]
pub fn run_one(batch: &Batch, m: &MissionSpec, montecarlo: Option<usize>) -> Line {
    let t0 = Instant::now();
    let entry = &batch.manifest.terrains[m.terrain];
    let mut s = batch.manifest.scenario.clone();
    (s.start, s.goal) = (m.start, m.goal);
    s.terrain.clone_from(&entry.path);
    let mut line = match s.routing {
        Routing::Line => line_of_plan(batch, m, s, montecarlo),
        Routing::Waypoints => line_of_route(batch, m, &s, montecarlo),
    };
    line.time_s = t0.elapsed().as_secs_f64();
    line
}

impl Line {
    /// The line of mission `m` on terrain `terrain` before anything came of it (an error until
    /// a plan or route says otherwise).
    fn of(m: &MissionSpec, terrain: &str, frame: Option<FrameFile>) -> Self {
        Self {
            id: m.id.clone(),
            terrain: terrain.to_owned(),
            start: m.start,
            goal: m.goal,
            frame,
            status: Status::Error,
            hop_count: None,
            total_takeoff_speed: None,
            points_per_segment: None,
            time_s: 0.0,
            reason: None,
            montecarlo: None,
            routing: None,
            legs: None,
            line_hop_count: None,
        }
    }

    /// For the tests: [`Line::of`] mission `id` on terrain "t" from the origin to `goal`.
    #[cfg(test)]
    pub(crate) fn fresh(id: &str, goal: [f64; 3]) -> Self {
        let m = MissionSpec { id: id.to_owned(), terrain: 0, start: [0.0; 3], goal };
        Self::of(&m, "t", None)
    }
}

/// The line of a routed mission (its route replayed open loop `montecarlo` times when found).
fn line_of_route(batch: &Batch, m: &MissionSpec, s: &Scenario, montecarlo: Option<usize>) -> Line {
    let mut line = Line::of(m, &batch.manifest.terrains[m.terrain].id, None);
    line.routing = Some(s.routing);
    // The shared terrain, or what the route search needs of the DEM (in the mission's ENU
    // frame on a DEM in degrees), dropped when the mission ends.
    let mut read = None;
    let (s, terrain) = match &batch.terrains[m.terrain] {
        BatchTerrain::Whole(t) => (s, t),
        BatchTerrain::Corridor(_) | BatchTerrain::Geographic(_) => match saltus_route::load(s) {
            Ok(l) => {
                let l: &saltus_route::Loaded = read.insert(l);
                line.frame = l.geographic.as_ref().map(|g| FrameFile::local_enu(&g.frame));
                (&l.scenario, &l.terrain)
            }
            Err(e) => {
                line.reason = Some(saltus_mission::error_chain(&e));
                return line;
            }
        },
    };
    match saltus_route::plan_on(s, terrain) {
        Ok(r) => {
            line.line_hop_count = r.report.search.line_hops;
            match &r.outcome {
                saltus_route::Outcome::Found(legs) => {
                    line.status = Status::Feasible;
                    line.legs = Some(legs.len());
                    line.hop_count = Some(legs.iter().map(|l| l.plan.hops().len()).sum());
                    line.total_takeoff_speed =
                        Some(legs.iter().map(|l| l.plan.total_takeoff_speed()).sum());
                    if let Some(runs) = montecarlo {
                        match replay_route(s, terrain, legs, runs) {
                            Ok(summary) => line.montecarlo = Some(summary),
                            Err(e) => {
                                line.status = Status::Error;
                                line.reason = Some(saltus_mission::error_chain(&e));
                            }
                        }
                    }
                }
                saltus_route::Outcome::NotFound => {
                    line.status = Status::Infeasible;
                    line.reason = Some(r.not_found_reason());
                }
            }
        }
        Err(e) => {
            line.status = Status::Error;
            line.reason = Some(saltus_mission::error_chain(&e));
        }
    }
    line
}

/// The line of a mission planned along the line (replayed `montecarlo` times when feasible).
fn line_of_plan(batch: &Batch, m: &MissionSpec, s: Scenario, montecarlo: Option<usize>) -> Line {
    let entry = &batch.manifest.terrains[m.terrain];
    let mut summary = None;
    let mut frame = None;
    let result = (|| -> Result<saltus_chta::Plan, Failure> {
        // The shared terrain, or this mission's corridor (dropped when the mission ends).
        let p = batch.terrains[m.terrain].prepare(s)?;
        frame = p.geographic.map(|g| FrameFile::local_enu(&g.frame));
        let (s, terrain) = (&p.scenario, &*p.terrain);
        let plan = plan_checked(s, terrain, &p.slice, &p.chain, objective_risk(s))?;
        if let (true, Some(runs)) = (plan.is_feasible(), montecarlo) {
            summary = Some(replay(s, terrain, &p.slice, &plan, runs)?);
        }
        Ok(plan)
    })();
    let terrain = &batch.terrains[m.terrain];
    // A mission that fails before its frame is made still says where it would have been: about
    // its ends in the DEM's longitudes, as the frame of one that does not fail.
    let frame = frame.or_else(|| {
        let (s, g) = terrain.geographic_ends(m.start, m.goal)?;
        let [a, b] = [s, g].map(|p| (p[0].to_radians(), p[1].to_radians()));
        terrain.radius_m().and_then(|r| EnuFrame::about(a, b, r)).map(|f| FrameFile::local_enu(&f))
    });
    let mut line = Line::of(m, &entry.id, frame);
    match result {
        Ok(plan) => {
            line.points_per_segment = Some(plan.points_per_segment);
            match &plan.outcome {
                saltus_chta::Outcome::Feasible(h) => {
                    line.status = Status::Feasible;
                    line.hop_count = Some(h.len());
                    line.total_takeoff_speed = Some(plan.total_takeoff_speed());
                }
                saltus_chta::Outcome::Infeasible(u) => {
                    line.status = Status::Infeasible;
                    line.reason = Some(saltus_format::plan::reason(u));
                }
                saltus_chta::Outcome::Unsafe(u) => {
                    line.status = Status::Infeasible;
                    line.reason = Some(saltus_format::plan::unsafe_reason(u));
                }
            }
        }
        Err(e) => {
            line.status = Status::Error;
            line.reason = Some(saltus_mission::error_chain(&e));
        }
    }
    line.montecarlo = summary;
    line
}

/// The open-loop replay of one mission's plan.
fn replay(
    s: &Scenario,
    terrain: &Terrain,
    cut: &saltus_slice::Slice,
    plan: &saltus_chta::Plan,
    runs: usize,
) -> Result<MonteCarloSummary, Failure> {
    let hops = saltus_lift::lift(plan, cut, s.gravity_mps2);
    let cast = saltus_mission::replay_cast(terrain, cut)?;
    open_loop_summary(s, terrain, (&hops, &cast), runs)
}

/// The open-loop replay of a route's `legs`, cast against the terrain about the route.
fn replay_route(
    s: &Scenario,
    terrain: &Terrain,
    legs: &[saltus_route::Leg],
    runs: usize,
) -> Result<MonteCarloSummary, Failure> {
    let hops = saltus_route::job::hops(legs);
    let waypoints: Vec<[f64; 3]> = legs.iter().map(|l| l.slice.goal).collect();
    let cast = saltus_mission::route_cast(terrain, (s.start, s.goal), &waypoints)?;
    open_loop_summary(s, terrain, (&hops, &cast), runs)
}

/// `hops` flown open loop `runs` times against `cast`, as a line sums them up.
fn open_loop_summary(
    s: &Scenario,
    terrain: &Terrain,
    (hops, cast): (&[saltus_lift::Hop3d], &saltus_collision::TerrainCheck),
    runs: usize,
) -> Result<MonteCarloSummary, Failure> {
    let config = saltus_mission::montecarlo_config(s, None, Some(runs));
    let world = saltus_mission::replay_world(s, terrain, cast);
    let open =
        saltus_montecarlo::open_loop(&world, hops, &config, &|| {}).map_err(Failure::OpenLoop)?;
    let failures = open.failures.iter().map(|(k, n)| (k.to_string(), *n)).collect();
    Ok(MonteCarloSummary {
        runs,
        seed: config.seed,
        median_error_m: open.landings.iter().map(|l| l.error_m.map(|e| e.median)).collect(),
        final_error_m: open.landings.last().and_then(|l| l.error_m),
        failures,
    })
}

#[cfg(test)]
mod tests {
    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] std::io::Error);

    #[test]
    fn a_reason_names_every_cause_as_the_cli_prints_errors() {
        let e = Outer(std::io::Error::other("inner"));
        assert_eq!(saltus_mission::error_chain(&e), "outer: inner");
    }
}
