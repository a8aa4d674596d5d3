//! The main job on a route: the route planned, then replayed as `saltus run` replays a plan,
//! its closed loops flying through the route's waypoints.

use saltus_format::scenario::Scenario;
use saltus_lift::{Hop3d, lift};
use saltus_mission::MissionError;
use saltus_mission::replay::{Progress, Replay, Request, replay_route};
use saltus_mission::{Geographic, Mission, RouteLeg, Waypoints};
use saltus_terrain::Terrain;

use crate::{Leg, Loaded, Outcome, Route, RouteError, load, plan_on};

/// A routed mission, planned and (when a route was found) replayed.
pub struct RoutedJob {
    /// The scenario, its start and goal in the terrain's frame ([`Loaded::scenario`]).
    pub scenario: Scenario,
    /// The terrain the route search loaded.
    pub terrain: Terrain,
    /// For a DEM in longitude and latitude: the ENU frame, and s and g as given.
    pub geographic: Option<Geographic>,
    /// The route and how it was found.
    pub route: Route,
    /// Every hop of the route in order, in the world.
    pub hops: Vec<Hop3d>,
    /// The replay and its figures by file name; `None` when no route was found.
    pub replay: Option<(Replay, Vec<(&'static str, String)>)>,
}

/// The waypoints the closed loops fly through on `legs`, within `max_hops` hops.
#[must_use]
pub fn waypoints(legs: &[Leg], max_hops: usize) -> Waypoints {
    let legs: Vec<RouteLeg> = legs
        .iter()
        .map(|l| RouteLeg {
            end: l.slice.goal,
            hops: l.plan.hops().len(),
            length_m: l.slice.length_m,
        })
        .collect();
    Waypoints::new(&legs, max_hops)
}

/// Every hop of `legs` in order, in the world.
#[must_use]
pub fn hops(legs: &[Leg]) -> Vec<Hop3d> {
    legs.iter().flat_map(|l| lift(&l.plan, &l.slice, l.chain.gravity())).collect()
}

/// Plans the route of `scenario` and replays it for `request`, telling `progress`.
///
/// # Errors
/// [`RouteError`]: as [`crate::plan`], an s-g line that cannot be sliced when no route was
/// found either, and the replay's [`saltus_mission::MissionError`].
pub fn run(
    scenario: &Scenario,
    request: &Request,
    progress: &dyn Progress,
) -> Result<RoutedJob, RouteError> {
    run_on(load(scenario)?, request, progress)
}

/// [`run`] on `loaded` (the scenario in the frame of its terrain, which holds the widest
/// corridor), rather than on what [`load`] reads of the scenario's terrain file: a height field
/// from Python's numpy, say.
///
/// # Errors
/// As [`run`].
pub fn run_on(
    loaded: Loaded,
    request: &Request,
    progress: &dyn Progress,
) -> Result<RoutedJob, RouteError> {
    let Loaded { scenario, terrain, geographic } = loaded;
    let route = plan_on(&scenario, &terrain)?;
    let Outcome::Found(legs) = &route.outcome else {
        return Ok(RoutedJob {
            scenario,
            terrain,
            geographic,
            route,
            hops: Vec::new(),
            replay: None,
        });
    };
    // The mission's slice is the s-g line's, or where that crosses a hole the route goes
    // around, its first leg's: the replay is cast about the whole route either way.
    let (slice, chain) = match saltus_mission::slice_and_chain(&scenario, &terrain) {
        Ok(line) => line,
        Err(MissionError::Slice { .. }) => (legs[0].slice.clone(), legs[0].chain.clone()),
        Err(e) => return Err(e.into()),
    };
    let mission = Mission { scenario, terrain, geographic, slice, chain };
    let hops = hops(legs);
    let config = saltus_mission::montecarlo_config(&mission.scenario, request.seed, request.runs);
    let through = waypoints(legs, config.max_hops);
    let done = replay_route(&mission, &hops, &through, request, progress)?;
    let figures = saltus_mission::figures::replay_svgs(&mission, None, &hops, &done).into();
    let Mission { scenario, terrain, geographic, .. } = mission;
    Ok(RoutedJob { scenario, terrain, geographic, route, hops, replay: Some((done, figures)) })
}

impl RoutedJob {
    /// The job's outputs by file name: the route (plan.json, as `saltus plan --json` prints
    /// it) and its map (plan.svg); after a replay, montecarlo.json and the replay's figures.
    ///
    /// # Errors
    /// [`MissionError::Internal`] when a file cannot be encoded (a bug).
    pub fn files(&self) -> Result<Vec<(&'static str, String)>, MissionError> {
        let s = &self.scenario;
        let route = self.route.to_json(&s.terrain, self.geographic.as_ref())?;
        let map = crate::map::map_svg(&s.name, &self.terrain, [s.start, s.goal], self.route.legs());
        let mut files = vec![("plan.json", route), ("plan.svg", map)];
        if let Some((done, figures)) = &self.replay {
            files.push(("montecarlo.json", done.to_json()?));
            files.extend(figures.iter().cloned());
        }
        Ok(files)
    }

    /// What `saltus run` prints: the route's table, then the replay's summary.
    #[must_use]
    pub fn summary(&self) -> String {
        let replayed = self.replay.as_ref().map(|r| r.0.replay_summary()).unwrap_or_default();
        self.route.table() + &replayed
    }
}
