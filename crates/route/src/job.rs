//! The main job on a route: the route planned, then replayed as `saltus run` replays a plan,
//! its closed loops flying through the route's waypoints.

use saltus_format::scenario::Scenario;
use saltus_lift::{Hop3d, lift};
use saltus_mission::MissionError;
use saltus_mission::replay::{Progress, Replay, Request, replay_route};
use saltus_mission::{Mission, RouteLeg, Waypoints};

use crate::{Leg, Loaded, Outcome, Route, RouteError, load, plan_on};

/// A routed mission, planned and (when a route was found) replayed.
pub struct RoutedJob {
    /// The mission: the scenario, the terrain the route search loaded, the s-g slice.
    pub mission: Mission,
    /// The route and how it was found.
    pub route: Route,
    /// Every hop of the route in order, in the world.
    pub hops: Vec<Hop3d>,
    /// The replay; `None` when no route was found.
    pub replay: Option<Replay>,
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
/// [`RouteError`]: as [`crate::plan`], a line from s to g that cannot be sliced (the replay
/// judges against the s-g slice's frame), and the replay's [`saltus_mission::MissionError`].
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
    let mut mission = Mission::on_terrain(scenario, terrain)?;
    mission.geographic = geographic;
    let Outcome::Found(legs) = &route.outcome else {
        return Ok(RoutedJob { mission, route, hops: Vec::new(), replay: None });
    };
    let hops = hops(legs);
    let config = saltus_mission::montecarlo_config(&mission.scenario, request.seed, request.runs);
    let through = waypoints(legs, config.max_hops);
    let replay = replay_route(&mission, &hops, &through, request, progress)?;
    Ok(RoutedJob { mission, route, hops, replay: Some(replay) })
}

impl RoutedJob {
    /// The job's outputs by file name: the route (plan.json, as `saltus plan --json` prints
    /// it) and its map (plan.svg); after a replay, montecarlo.json and the replay's figures.
    ///
    /// # Errors
    /// [`MissionError::Internal`] when a file cannot be encoded (a bug).
    pub fn files(&self) -> Result<Vec<(&'static str, String)>, MissionError> {
        let m = &self.mission;
        let route = self.route.to_json(&m.scenario.terrain, m.geographic.as_ref())?;
        let ends = [m.scenario.start, m.scenario.goal];
        let map = crate::map::map_svg(&m.scenario.name, &m.terrain, ends, self.route.legs());
        let mut files = vec![("plan.json", route), ("plan.svg", map)];
        if let Some(done) = &self.replay {
            files.push(("montecarlo.json", done.to_json()?));
            files.extend(saltus_mission::figures::replay_svgs(m, None, &self.hops, done));
        }
        Ok(files)
    }

    /// What `saltus run` prints: the route's table, then the replay's summary.
    #[must_use]
    pub fn summary(&self) -> String {
        let replayed = self.replay.as_ref().map(Replay::replay_summary).unwrap_or_default();
        self.route.table() + &replayed
    }
}
