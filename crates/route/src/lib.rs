//! Routes across the terrain: from s to g through waypoints, each leg a CHTA plan on its own
//! vertical slice.
//!
//! The nodes are s, g and the points of a lattice over a corridor around the s-g line (see
//! [`Budget`]); the corridor widens while no route is found. A leg between two nodes is what
//! `saltus plan` makes of those two ends: the slice, its chain, the plan for the fewest hops,
//! checked in 2-D and 3-D. Legs are solved lazily by an A* over the nodes (`search`), with an
//! admissible bound on each leg's hops: its horizontal length over the longest reach any hop
//! can have on the terrain, the fall included ([`reach_m`]). The direct leg s -> g is the
//! line's own plan, solved first: it bounds the search, so a route never has more hops than
//! the line. Every other leg is planned for the search with one round at the automatic
//! resolution's second k and no window passes; the legs of the route found are planned again
//! as `saltus plan` plans them. The route has the fewest hops of any through the lattice's
//! nodes with those search legs (among routes of as many hops, the first found).
//!
//! ```no_run
//! let scenario = saltus_format::scenario::read("configs/mars.toml".as_ref())?;
//! let route = saltus_route::plan(&scenario)?;
//! if let saltus_route::Outcome::Found(legs) = &route.outcome {
//!     for leg in legs {
//!         println!("{:?} -> {:?}: {} hops", leg.slice.start, leg.slice.goal, leg.plan.hops().len());
//!     }
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod job;
pub mod lattice;
pub mod map;
mod risk;
mod search;
mod table;

use std::collections::{HashMap, HashSet};

use saltus_chta::risk::{Objective, RiskOptions};
use saltus_chta::{Plan, PlanError, Resolution};
use saltus_format::plan::{HopFile, ObjectiveFile, RoundFile};
use saltus_format::route::{CorridorFile, LegFile, RouteFile, RouteInfeasible, RouteSearchFile};
use saltus_format::scenario::{Routing, Scenario, WaypointsFile};
use saltus_geom::Chain;
use saltus_mission::{Geographic, MissionError, plan_checked, slice_and_chain};
use saltus_slice::Slice;
use saltus_terrain::{Dem, DemWindow, Extent, LoadOptions, Terrain};

pub use lattice::NodeKey;
pub use saltus_format::route::CorridorEnd;
pub use search::Cost;
use search::{Ended, Graph};

/// Why no route could be planned at all (an infeasible route is an [`Outcome`], not this).
#[derive(Debug, thiserror::Error)]
pub enum RouteError {
    /// The terrain, the slice of a leg's rules or a check failed as a mission would.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// s and g are at the same horizontal position: there is no line to route around.
    #[error("start and goal are at the same horizontal position: no route to plan")]
    SamePosition,
}

impl RouteError {
    /// Whether this is saltus's fault (exit 3), not the input's.
    #[must_use]
    pub fn is_internal(&self) -> bool {
        matches!(self, Self::Mission(e) if e.is_internal())
    }
}

/// The route search's corridor, lattice and budgets, with the defaults filled in for one
/// mission of horizontal length L.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Half-width of the first corridor, m (default L / 4, at least the spacing).
    pub corridor_m: f64,
    /// Half-width the corridor widens to, doubling, while no route is found, m (default L,
    /// at least the first corridor).
    pub max_corridor_m: f64,
    /// Lattice spacing, m (default L / 8).
    pub spacing_m: f64,
    /// Most nodes in one corridor, s and g included (default 1 000): a wider corridor with
    /// more is not searched.
    pub max_nodes: usize,
    /// Most legs solved in one route search, over every corridor (default 2 000).
    pub max_legs: usize,
}

/// Default most nodes in one corridor.
pub const DEFAULT_MAX_NODES: usize = 1_000;
/// Default most legs solved in one route search.
pub const DEFAULT_MAX_LEGS: usize = 2_000;

impl Budget {
    /// The scenario's `[waypoints]` settings for a mission of horizontal length `length_m`.
    #[must_use]
    pub fn new(file: &WaypointsFile, length_m: f64) -> Self {
        let spacing_m = file.spacing_m.unwrap_or(length_m / 8.0);
        let corridor_m = file.corridor_m.unwrap_or((length_m / 4.0).max(spacing_m));
        let max_corridor_m = file.max_corridor_m.unwrap_or(length_m.max(corridor_m));
        Self {
            corridor_m,
            max_corridor_m,
            spacing_m,
            max_nodes: file.max_nodes.unwrap_or(DEFAULT_MAX_NODES),
            max_legs: file.max_legs.unwrap_or(DEFAULT_MAX_LEGS),
        }
    }

    /// Whether a corridor `half_width_m` either side of a line `length_m` long holds at most
    /// `max_nodes` nodes, s and g included.
    fn holds(&self, length_m: f64, half_width_m: f64) -> bool {
        lattice::lattice_size(length_m, half_width_m, self.spacing_m) + 2 <= self.max_nodes as u128
    }

    /// The corridors' half-widths: the first, doubling, the last the widest.
    #[must_use]
    pub fn corridors_m(&self) -> Vec<f64> {
        let mut widths = vec![self.corridor_m];
        while let Some(&w) = widths.last().filter(|&&w| w < self.max_corridor_m) {
            widths.push((2.0 * w).min(self.max_corridor_m));
        }
        widths
    }
}

/// The longest horizontal reach, m, of any hop on a terrain whose heights span `height_span_m`
/// under take-off and landing speed bounds `vt`, `vl` (m/s) and gravity `gravity`: a hop that
/// takes off at v and lands at v_l, a drop of h lower, reaches at most v v_l / g (the range of
/// the best angle), with v <= vt and v_l <= min(vl, sqrt(vt^2 + 2 g h_max)).
#[must_use]
pub fn reach_m(vt: f64, vl: f64, gravity: f64, height_span_m: f64) -> f64 {
    let fall = (vt * vt + 2.0 * gravity * height_span_m.max(0.0)).sqrt();
    vt * vl.min(fall) / gravity
}

/// One leg of a route: a plan on the slice between two nodes.
pub struct Leg {
    /// Its slice, from where the leg starts (`slice.start`, m, world) to where it ends
    /// (`slice.goal`).
    pub slice: Slice,
    /// The slice's chain with the scenario's limits.
    pub chain: Chain,
    /// The plan, checked in 2-D and 3-D.
    pub plan: Plan,
}

/// How the route search went, whatever it found.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Hops any route needs at least: the s-g distance over the reach.
    pub lower_bound_hops: u64,
    /// What was searched, as the route file writes it: the settings searched with, the longest
    /// reach of any hop ([`reach_m`]), the hops of the plan along the line (the direct leg),
    /// each corridor searched (narrowest first), the legs solved and those with a plan.
    pub search: RouteSearchFile,
}

impl Report {
    /// The report of a search with `budget` and hops that reach `reach_m` at most, before any
    /// corridor is searched.
    fn before_search(budget: &Budget, reach_m: f64, lower_bound_hops: u64) -> Self {
        Self {
            lower_bound_hops,
            search: RouteSearchFile {
                reach_m,
                spacing_m: budget.spacing_m,
                max_corridor_m: budget.max_corridor_m,
                max_nodes: budget.max_nodes,
                max_legs: budget.max_legs,
                line_hops: None,
                legs_solved: 0,
                legs_with_plan: 0,
                corridors: Vec::new(),
            },
        }
    }
}

/// What the route search found.
pub enum Outcome {
    /// The legs of the route, in order.
    Found(Vec<Leg>),
    /// No route through the nodes of any corridor searched; the last corridor's end says why
    /// the search stopped (every corridor searched, or a budget spent).
    NotFound,
}

/// A route and how it was found.
pub struct Route {
    /// The route, or none.
    pub outcome: Outcome,
    /// How the search went.
    pub report: Report,
    /// What it was searched for.
    pub objective: Objective,
}

/// Plans a route for `scenario`, loading the part of its terrain the widest corridor needs
/// ([`load`]); on a DEM in longitude and latitude the route is in the local ENU frame of
/// [`Loaded::geographic`].
///
/// # Errors
/// [`RouteError`].
pub fn plan(scenario: &Scenario) -> Result<Route, RouteError> {
    let loaded = load(scenario)?;
    plan_on(&loaded.scenario, &loaded.terrain)
}

/// A routed mission's scenario and the terrain its route is planned on.
pub struct Loaded {
    /// The scenario, its start and goal in the frame the route is planned in: as given on a
    /// projected DEM or a mesh, in the local ENU frame of `geographic` on a DEM in longitude
    /// and latitude.
    pub scenario: Scenario,
    /// The part of the terrain the widest corridor needs, with the replay's margin (on a
    /// geographic DEM, converted into the ENU frame as a mesh).
    pub terrain: Terrain,
    /// For a DEM in longitude and latitude: the ENU frame, and s and g as given.
    pub geographic: Option<Geographic>,
}

/// The part of the scenario's terrain the widest corridor of its route search needs (with the
/// replay's margin around it): a projected DEM's window or a mesh as it is; of a DEM in
/// longitude and latitude, the same distance around s and g in degrees, converted into the
/// local ENU frame about them as a mission on it is ([`saltus_mission::in_enu`]). Across the
/// seam of a DEM all round the body, only the DEM's side of the seam is read.
///
/// # Errors
/// [`RouteError::Mission`] for a terrain that cannot be loaded or converted, or ends off it.
pub fn load(scenario: &Scenario) -> Result<Loaded, RouteError> {
    let (s, g) = (scenario.start, scenario.goal);
    let in_degrees = |radius_m, dem: &saltus_terrain::GeoExtent| {
        let grow_m = region_grow_m(scenario, saltus_terrain::great_circle_m(s, g, radius_m));
        saltus_mission::geographic_corridor_grown(s, g, (radius_m, grow_m), dem)
    };
    let window = DemWindow { projected: region(scenario), geographic: &in_degrees };
    let options = LoadOptions { png: scenario.png };
    match Dem::open(&scenario.terrain, &options, Some(&window)).map_err(MissionError::Terrain)? {
        Dem::Projected(terrain) => {
            Ok(Loaded { scenario: scenario.clone(), terrain, geographic: None })
        }
        Dem::Geographic(dem) => {
            let mut in_enu = scenario.clone();
            let (terrain, geo) = saltus_mission::in_enu(&mut in_enu, &dem)?;
            Ok(Loaded { scenario: in_enu, terrain, geographic: Some(geo) })
        }
    }
}

/// How far around the s-g box a route search of `scenario` of horizontal length `length_m`
/// may reach: every lattice point of the widest corridor (at most sqrt(2) times its half-width
/// from the box, along and across the line at once), a spacing and the replay's margin, m.
fn region_grow_m(scenario: &Scenario, length_m: f64) -> f64 {
    let budget = Budget::new(&scenario.waypoints, length_m);
    std::f64::consts::SQRT_2 * budget.max_corridor_m
        + budget.spacing_m
        + saltus_mission::REPLAY_CORRIDOR_M
}

/// The part of a projected terrain a route search for `scenario` may use: the bounding box of
/// s and g grown by what holds every lattice point of the widest corridor (at most sqrt(2)
/// times its half-width from the box, along and across the line at once), a spacing and the
/// replay's margin.
#[must_use]
pub fn region(scenario: &Scenario) -> Extent {
    let grow = region_grow_m(scenario, horizontal_m(scenario.start, scenario.goal));
    Extent::around(scenario.start, scenario.goal, grow)
}

/// The horizontal distance from `a` to `b` (x and y only), m.
#[must_use]
pub fn horizontal_m(a: [f64; 3], b: [f64; 3]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// Plans a route for `scenario` on `terrain` (which must hold the widest corridor).
///
/// # Errors
/// [`RouteError`].
pub fn plan_on(scenario: &Scenario, terrain: &Terrain) -> Result<Route, RouteError> {
    let (s, g) = (scenario.start, scenario.goal);
    let length_m = horizontal_m(s, g);
    if length_m <= 0.0 {
        return Err(RouteError::SamePosition);
    }
    let budget = Budget::new(&scenario.waypoints, length_m);
    let (vt, vl) = scenario.rules.fastest_m_s().map_err(MissionError::Rules)?;
    // Heights within the search's region only: the same bound on a DEM read whole (a batch)
    // as on the window `plan` reads of it.
    let (z_lo, z_hi) = terrain.height_range_m(&region(scenario));
    // The bound must never undercut a leg: its reach is rounded up a little.
    let reach = reach_m(vt, vl, scenario.gravity_mps2, z_hi - z_lo) * (1.0 + 1e-9);
    let mut legs =
        Legs { scenario, terrain, known: HashMap::new(), solved: 0, with_plan: 0, line: None };
    let mut report = Report::before_search(&budget, reach, hops_bound(length_m, reach));
    if !matches!(scenario.objective, Objective::FewestHops) {
        return legs.risk_route(&budget, report);
    }
    let search = &mut report.search;
    let mut found = None;
    for half_width_m in budget.corridors_m() {
        let before = legs.solved;
        if !budget.holds(length_m, half_width_m) {
            search.corridors.push(corridor(half_width_m, 0, 0, CorridorEnd::NodeBudget));
            break;
        }
        let nodes = lattice::nodes(terrain, s, g, half_width_m, budget.spacing_m);
        let left = budget.max_legs.saturating_sub(legs.solved);
        let ended = corridor_search(&nodes, &mut legs, reach, scenario, left)?;
        if search.line_hops.is_none() {
            search.line_hops = legs.cost(NodeKey::Start, NodeKey::Goal).map(|c| c.hops);
        }
        let (end, path) = match ended {
            Ended::Found(f) => (CorridorEnd::Found, Some(f)),
            Ended::NoPath => (CorridorEnd::NoRoute, None),
            Ended::Budget(best) => (CorridorEnd::LegBudget, best),
        };
        search.corridors.push(CorridorFile {
            half_width_m,
            nodes: nodes.keys.len(),
            legs_solved: legs.solved - before,
            ended: end,
        });
        if let Some(f) = path {
            found =
                Some(f.path.iter().map(|&i| (nodes.keys[i], nodes.points[i])).collect::<Vec<_>>());
        }
        if found.is_some() || end == CorridorEnd::LegBudget {
            break;
        }
    }
    search.legs_solved = legs.solved;
    search.legs_with_plan = legs.with_plan;
    let objective = scenario.objective;
    let Some(path) = found else {
        return Ok(Route { outcome: Outcome::NotFound, report, objective });
    };
    let mut route: Vec<Leg> =
        path.windows(2).map(|w| legs.route_leg(w[0], w[1])).collect::<Result<_, _>>()?;
    // The legs planned again at the full resolution have at most the hops the search found,
    // except where that resolution starts coarser (a chain over the node budget): the line
    // itself is the route then, when it has fewer.
    let hops: u64 = route.iter().map(|l| l.plan.hops().len() as u64).sum();
    if report.search.line_hops.is_some_and(|h| h < hops) && path.len() > 2 {
        route = vec![legs.route_leg((NodeKey::Start, s), (NodeKey::Goal, g))?];
    }
    Ok(Route { outcome: Outcome::Found(route), report, objective })
}

fn leg_lost(a: NodeKey, b: NodeKey) -> RouteError {
    RouteError::Mission(MissionError::Internal(format!(
        "the leg {a:?} -> {b:?} had a plan in the search and none when solved again"
    )))
}

/// Hops a leg of horizontal length `d_m` needs at least, at least one.
fn hops_bound(d_m: f64, reach_m: f64) -> u64 {
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a hop count")]
    let hops = (d_m / reach_m).ceil() as u64;
    hops.max(1)
}

/// One corridor's search, with at most `max_legs` legs solved anew.
fn corridor_search(
    nodes: &lattice::Nodes,
    legs: &mut Legs<'_>,
    reach_m: f64,
    scenario: &Scenario,
    max_legs: usize,
) -> Result<Ended, RouteError> {
    let (points, keys) = (&nodes.points, &nodes.keys);
    let gravity = scenario.gravity_mps2;
    let snap = scenario.snap_tolerance_m;
    // Each hop's speed v meets v^2 >= g (dz + R) over its rise dz and line of sight R, so a
    // leg's speeds sum to at least sqrt(g (d + z_b - z_a)) (sqrt is subadditive), its ends'
    // heights taken within the snap tolerance.
    let bound = |a: usize, b: usize| {
        let (p, q) = (points[a], points[b]);
        let d = horizontal_m(p, q);
        let rise = q[2] - p[2] - 2.0 * snap;
        Cost { hops: hops_bound(d, reach_m), speed_sum: (gravity * (d + rise).max(0.0)).sqrt() }
    };
    // Legs known from a narrower corridor take nothing from the budget (within one corridor
    // the search asks for each leg once).
    let solved_before: HashSet<(NodeKey, NodeKey)> = legs
        .known
        .iter()
        .filter_map(|(k, v)| matches!(v, Known::Solved(_)).then_some(*k))
        .collect();
    let mut graph = Graph {
        nodes: keys.len(),
        start: 0,
        goal: 1,
        bound,
        solve: |a: usize, b: usize, within: Option<u64>| {
            legs.cost_solving((keys[a], points[a]), (keys[b], points[b]), within)
        },
        known: |a: usize, b: usize| solved_before.contains(&(keys[a], keys[b])),
        least_speed: false,
    };
    Ok(graph.search(max_legs)?.0)
}

/// What the search knows of a leg.
#[derive(Clone, Copy, Debug)]
enum Known {
    /// Planned for the search: its cost, `None` when it has no plan.
    Solved(Option<Cost>),
    /// No plan of at most this many hops at the search's resolution; one may have more.
    NoneWithin(u64),
}

/// The legs solved so far, by their ends' keys.
struct Legs<'a> {
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    known: HashMap<(NodeKey, NodeKey), Known>,
    solved: usize,
    with_plan: usize,
    /// The direct leg, planned in full in the search, kept for the route when it is the line.
    line: Option<Leg>,
}

impl Legs<'_> {
    fn cost(&self, a: NodeKey, b: NodeKey) -> Option<Cost> {
        match self.known.get(&(a, b)) {
            Some(Known::Solved(c)) => *c,
            Some(Known::NoneWithin(_)) | None => None,
        }
    }

    /// The cost of leg `a -> b` for the search, planned when not known; with `within`, only a
    /// plan of at most that many hops is looked for.
    fn cost_solving(
        &mut self,
        (a, pa): (NodeKey, [f64; 3]),
        (b, pb): (NodeKey, [f64; 3]),
        within: Option<u64>,
    ) -> Result<Option<Cost>, RouteError> {
        match (self.known.get(&(a, b)), within) {
            (Some(Known::Solved(c)), _) => return Ok(*c),
            (Some(Known::NoneWithin(m)), Some(w)) if w <= *m => return Ok(None),
            _ => {}
        }
        // The direct leg is the line's own plan; every other leg is first planned quickly.
        let quick;
        let plan = if (a, b) == (NodeKey::Start, NodeKey::Goal) {
            self.line = self.leg(pa, pb)?;
            self.line.as_ref().map(|leg| &leg.plan)
        } else {
            quick = self.quick(pa, pb, within)?;
            quick.as_ref()
        };
        let cost =
            plan.map(|p| Cost { hops: p.hops().len() as u64, speed_sum: p.total_takeoff_speed() });
        self.solved += 1;
        self.with_plan += usize::from(cost.is_some());
        let known = match (cost, within) {
            (None, Some(m)) => Known::NoneWithin(m),
            _ => Known::Solved(cost),
        };
        self.known.insert((a, b), known);
        Ok(cost)
    }

    /// The leg of the route from node `a` to node `b` (key and point), planned as `saltus
    /// plan` plans it: the direct leg as the search planned it, any other again.
    fn route_leg(
        &mut self,
        (a, pa): (NodeKey, [f64; 3]),
        (b, pb): (NodeKey, [f64; 3]),
    ) -> Result<Leg, RouteError> {
        let kept = if (a, b) == (NodeKey::Start, NodeKey::Goal) { self.line.take() } else { None };
        match kept {
            Some(leg) => Ok(leg),
            None => self.leg(pa, pb)?.ok_or_else(|| leg_lost(a, b)),
        }
    }

    /// The scenario of the leg from `start` to `goal`, its slice and chain; `None` when the
    /// slice cannot be cut (it leaves the terrain or crosses a hole).
    fn cut(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<Option<(Scenario, Slice, Chain)>, RouteError> {
        let mut scenario = self.scenario.clone();
        (scenario.start, scenario.goal) = (start, goal);
        match slice_and_chain(&scenario, self.terrain) {
            Ok((slice, chain)) => Ok(Some((scenario, slice, chain))),
            Err(MissionError::Slice { .. }) => Ok(None),
            Err(e) => Err(e.into()),
        }
    }

    /// The leg from `start` to `goal` planned for the search, unchecked: one search at the k
    /// of the automatic resolution's second round (the scenario's k when it fixes one), with
    /// no window passes; with `within`, plans of at most that many hops only. Its hops are an
    /// upper bound on the leg's: the full resolution's rounds hold these nodes.
    fn quick(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
        within: Option<u64>,
    ) -> Result<Option<Plan>, RouteError> {
        let Some((scenario, slice, chain)) = self.cut(start, goal)? else { return Ok(None) };
        let options = quick_options(&scenario, &chain, within);
        match saltus_chta::plan(&chain, slice.chain_start(), slice.chain_goal(), &options) {
            Ok(plan) => Ok(plan.is_feasible().then_some(plan)),
            Err(PlanError::Inconsistent(e)) => {
                Err(MissionError::Plan(PlanError::Inconsistent(e)).into())
            }
            Err(_) => Ok(None),
        }
    }

    /// The leg from `start` to `goal` as `saltus plan` makes it: `None` when its slice cannot
    /// be cut (it leaves the terrain or crosses a hole) or its chain has no plan.
    fn leg(&self, start: [f64; 3], goal: [f64; 3]) -> Result<Option<Leg>, RouteError> {
        // As `saltus plan` makes it: for the scenario's objective, its hops scored.
        self.leg_for(start, goal, saltus_mission::risk_options(self.scenario, false))
    }

    /// The leg from `start` to `goal` planned and checked as `saltus plan` plans with `risk`:
    /// `None` when its slice cannot be cut or its chain has no plan.
    fn leg_for(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
        risk: RiskOptions,
    ) -> Result<Option<Leg>, RouteError> {
        let Some((scenario, slice, chain)) = self.cut(start, goal)? else { return Ok(None) };
        match plan_checked(&scenario, self.terrain, &slice, &chain, Some(risk)) {
            Ok(plan) if plan.is_feasible() => Ok(Some(Leg { slice, chain, plan })),
            Ok(_) => Ok(None),
            Err(e) if e.is_internal() => Err(e.into()),
            Err(MissionError::Plan(_)) => Ok(None),
            Err(e) => Err(e.into()),
        }
    }
}

/// Legs of a route for the success model's objectives reach this many lattice spacings at most
/// (the direct leg aside): the lattice's neighbours, diagonals included.
pub const RISK_LEG_SPACINGS: f64 = 1.5;

/// Why a route search for the success model's objectives stopped before its end.
enum Stop {
    /// The leg budget ran out.
    Spent,
    /// A leg could not be solved.
    Failed(RouteError),
}

impl Legs<'_> {
    /// The route for the scenario's objective (safest or min_success) through the nodes of the
    /// corridors ([`risk`]): each leg from a node to one nearer g within [`RISK_LEG_SPACINGS`]
    /// spacings, or s -> g, known by its frontier. The corridor widens, doubling, while the
    /// best route gets better and the budgets allow; the route's legs are then planned as
    /// `saltus plan` plans them, each the safest within the hops the programme gave it, and the
    /// line's own plan is the route when it is at least as good.
    fn risk_route(&mut self, budget: &Budget, mut report: Report) -> Result<Route, RouteError> {
        let (objective, (s, g)) =
            (self.scenario.objective, (self.scenario.start, self.scenario.goal));
        let mut known: HashMap<(NodeKey, NodeKey), risk::Frontier> = HashMap::new();
        let mut best: Option<(lattice::Nodes, risk::Found)> = None;
        for half_width_m in budget.corridors_m() {
            if !budget.holds(horizontal_m(s, g), half_width_m) {
                report.search.corridors.push(corridor(half_width_m, 0, 0, CorridorEnd::NodeBudget));
                break;
            }
            let nodes = lattice::nodes(self.terrain, s, g, half_width_m, budget.spacing_m);
            let before = self.solved;
            let searched = self.risk_corridor(&nodes, budget, &mut known);
            let ended = match &searched {
                Err(Stop::Failed(_)) | Ok(None) => CorridorEnd::NoRoute,
                Err(Stop::Spent) => CorridorEnd::LegBudget,
                Ok(Some(_)) => CorridorEnd::Found,
            };
            let solved = self.solved - before;
            report.search.corridors.push(corridor(half_width_m, nodes.keys.len(), solved, ended));
            let found = match searched {
                Err(Stop::Failed(e)) => return Err(e),
                Err(Stop::Spent) => break,
                Ok(found) => found,
            };
            let gain = |f: &risk::Found| {
                best.as_ref().is_none_or(|(_, b)| {
                    risk::better(
                        objective,
                        (f.leg_hops.iter().sum(), f.product),
                        (b.leg_hops.iter().sum(), b.product),
                    )
                })
            };
            match found.filter(gain) {
                Some(f) => best = Some((nodes, f)),
                None if best.is_some() => break,
                None => {}
            }
        }
        report.search.line_hops = known
            .get(&(NodeKey::Start, NodeKey::Goal))
            .and_then(|f| f.iter().max_by(|x, y| x.1.total_cmp(&y.1)).map(|p| p.0));
        report.search.legs_solved = self.solved;
        report.search.legs_with_plan = self.with_plan;
        let Some((nodes, found)) = best else {
            return Ok(Route { outcome: Outcome::NotFound, report, objective });
        };
        let mut legs = Vec::new();
        for (w, &k) in found.path.windows(2).zip(&found.leg_hops) {
            let (a, b) = (nodes.points[w[0]], nodes.points[w[1]]);
            let leg = self.safest_leg(a, b, k)?;
            legs.push(leg.ok_or_else(|| leg_lost(nodes.keys[w[0]], nodes.keys[w[1]]))?);
        }
        // Planned again at the full resolution, the line's own plan (`saltus plan`'s) may be
        // the better; it is the route when the route is the direct leg.
        if let Some(line) = self.leg(s, g)? {
            let direct = found.path.len() == 2;
            if direct
                || risk::better(objective, summary(std::slice::from_ref(&line)), summary(&legs))
            {
                legs = vec![line];
            }
        }
        Ok(Route { outcome: Outcome::Found(legs), report, objective })
    }

    /// The best route through `nodes` for the scenario's objective, each leg's frontier solved
    /// once over every corridor (`known`, by the legs' keys).
    fn risk_corridor(
        &mut self,
        nodes: &lattice::Nodes,
        budget: &Budget,
        known: &mut HashMap<(NodeKey, NodeKey), risk::Frontier>,
    ) -> Result<Option<risk::Found>, Stop> {
        let max_hops = saltus_mission::risk_options(self.scenario, false).max_hops;
        let graph = risk::Graph {
            points: &nodes.points,
            start: 0,
            goal: 1,
            leg_m: RISK_LEG_SPACINGS * budget.spacing_m,
            max_hops,
        };
        graph.search(self.scenario.objective, |a, b| {
            let key = (nodes.keys[a], nodes.keys[b]);
            if let Some(f) = known.get(&key) {
                return Ok(f.clone());
            }
            if self.solved == budget.max_legs {
                return Err(Stop::Spent);
            }
            let frontier = self.frontier(nodes.points[a], nodes.points[b], max_hops);
            let frontier = frontier.map_err(Stop::Failed)?;
            known.insert(key, frontier.clone());
            Ok(frontier)
        })
    }

    /// The frontier of the leg from `start` to `goal` for the search (planned as
    /// [`Legs::quick`] plans, unchecked): the best predicted success for each count of hops
    /// from its fewest to six more, and its safest plan within `max_hops`; empty when it has no
    /// plan.
    fn frontier(
        &mut self,
        start: [f64; 3],
        goal: [f64; 3],
        max_hops: u64,
    ) -> Result<risk::Frontier, RouteError> {
        self.solved += 1;
        let Some((scenario, slice, chain)) = self.cut(start, goal)? else { return Ok(Vec::new()) };
        let options = quick_options(&scenario, &chain, None);
        let model = saltus_mission::success_model(&scenario, self.terrain, &slice);
        let risk = RiskOptions { objective: Objective::Safest, max_hops, frontier: true };
        let (s, g) = (slice.chain_start(), slice.chain_goal());
        let plan = match saltus_chta::risk::plan_with_risk(&chain, s, g, &options, &model, &risk) {
            Ok(plan) => plan,
            Err(PlanError::Inconsistent(e)) => {
                return Err(MissionError::Plan(PlanError::Inconsistent(e)).into());
            }
            Err(_) => return Ok(Vec::new()),
        };
        let Some(r) = plan.risk.as_ref().filter(|_| plan.is_feasible()) else {
            return Ok(Vec::new());
        };
        self.with_plan += 1;
        let mut points: risk::Frontier =
            r.frontier.iter().map(|p| (p.hops, p.predicted_success)).collect();
        points.push((plan.hops().len() as u64, r.predicted_success));
        Ok(risk::normalised(points))
    }

    /// The safest leg from `start` to `goal` of at most `max_hops` hops, as `saltus plan` plans
    /// and checks it; `None` when it has none.
    fn safest_leg(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
        max_hops: u64,
    ) -> Result<Option<Leg>, RouteError> {
        let risk = RiskOptions { objective: Objective::Safest, max_hops, frontier: false };
        self.leg_for(start, goal, risk)
    }
}

/// The hops of `legs` and the product of their successes.
fn summary(legs: &[Leg]) -> (u64, f64) {
    let hops = legs.iter().flat_map(|l| l.plan.hops());
    let product = hops.clone().map(|h| h.success_probability.unwrap_or(0.0)).product();
    (hops.count() as u64, product)
}

fn corridor(
    half_width_m: f64,
    nodes: usize,
    legs_solved: usize,
    ended: CorridorEnd,
) -> CorridorFile {
    CorridorFile { half_width_m, nodes, legs_solved, ended }
}

/// The planning options of a search's leg on `chain` for `scenario`: one round at the k of
/// the automatic resolution's second (the scenario's k when it fixes one), no window passes,
/// and plans of at most `within` hops when given.
fn quick_options(scenario: &Scenario, chain: &Chain, within: Option<u64>) -> saltus_chta::Options {
    let mut options = saltus_mission::options(scenario);
    options.max_hops = within;
    if let Resolution::Auto { .. } = options.resolution {
        let first = saltus_chta::plan::initial_points_per_segment(chain);
        let second = 2 * first + 1;
        let fits = saltus_chta::plan::node_count(chain, second) <= options.max_nodes;
        options.resolution = Resolution::Fixed(if fits { second } else { first });
    }
    options
}

impl Route {
    /// The legs of the route; none when no route was found.
    #[must_use]
    pub fn legs(&self) -> &[Leg] {
        match &self.outcome {
            Outcome::Found(legs) => legs,
            Outcome::NotFound => &[],
        }
    }

    /// The route as its file: the legs, every hop in order with its 3-D points, and the
    /// search; `terrain` names the terrain file.
    #[must_use]
    pub fn to_file(&self, terrain: &std::path::Path, geo: Option<&Geographic>) -> RouteFile {
        let mut hops: Vec<HopFile> = Vec::new();
        let mut legs = Vec::new();
        if let Outcome::Found(found) = &self.outcome {
            for leg in found {
                let file =
                    saltus_mission::plan_file(terrain, &leg.slice, &leg.chain, &leg.plan, geo);
                let first = hops.len();
                hops.extend(file.hops);
                legs.push(leg_file(leg, first..hops.len(), file.resolution, file.lower_bound_hops));
            }
        }
        let r = &self.report;
        let feasible = matches!(self.outcome, Outcome::Found(_));
        let last_end = r.search.corridors.last().map(|c| c.ended);
        RouteFile {
            routing: Routing::Waypoints,
            frame: geo.map(|g| saltus_format::plan::FrameFile::local_enu(&g.frame)),
            feasible,
            hop_count: hops.len(),
            total_takeoff_speed: hops.iter().map(|h| h.takeoff_speed).sum(),
            objective: ObjectiveFile::from(self.objective),
            predicted_success: (!matches!(self.objective, Objective::FewestHops) && feasible)
                .then(|| hops.iter().filter_map(|h| h.success_probability).product()),
            lower_bound_hops: r.lower_bound_hops,
            legs,
            hops,
            search: r.search.clone(),
            infeasible: (!feasible).then_some(match last_end {
                Some(CorridorEnd::LegBudget | CorridorEnd::NodeBudget) => RouteInfeasible::Budget,
                _ => RouteInfeasible::NotFound,
            }),
            reason: (!feasible).then(|| self.not_found_reason()),
        }
    }

    /// The route's file ([`Route::to_file`]) as `saltus plan --json` prints it.
    ///
    /// # Errors
    /// [`MissionError::Internal`] when it cannot be encoded (a bug).
    pub fn to_json(
        &self,
        terrain: &std::path::Path,
        geo: Option<&Geographic>,
    ) -> Result<String, MissionError> {
        saltus_format::pretty_json(&self.to_file(terrain, geo))
            .map_err(|e| MissionError::Internal(format!("cannot encode the route: {e}")))
    }

    /// Why no route was found, in words: what was searched and what stopped it.
    #[must_use]
    pub fn not_found_reason(&self) -> String {
        let r = &self.report.search;
        let widest = r.corridors.iter().rfind(|c| c.nodes > 0);
        let searched = widest.map_or_else(
            || "no corridor was searched".to_owned(),
            |c| {
                format!(
                    "no route through {} nodes of the corridor {:.1} m either side of the line",
                    c.nodes, c.half_width_m
                )
            },
        );
        let stop = match r.corridors.last().map(|c| c.ended) {
            Some(CorridorEnd::LegBudget) => {
                format!(
                    "not found within the budget: {} legs solved (waypoints.max_legs)",
                    r.legs_solved
                )
            }
            Some(CorridorEnd::NodeBudget) => format!(
                "not found within the budget: the next corridor would hold more than {} nodes (waypoints.max_nodes)",
                r.max_nodes
            ),
            _ => format!(
                "every corridor up to waypoints.max_corridor_m = {:.1} m searched",
                r.max_corridor_m
            ),
        };
        format!(
            "{searched}; {stop}; {} legs solved, {} with a plan; any route needs at least {} hops (reach {:.3} m)",
            r.legs_solved, r.legs_with_plan, self.report.lower_bound_hops, r.reach_m
        )
    }
}

fn leg_file(
    leg: &Leg,
    hops: std::ops::Range<usize>,
    resolution: Vec<RoundFile>,
    lower_bound_hops: u64,
) -> LegFile {
    LegFile {
        start_3d: leg.slice.start,
        goal_3d: leg.slice.goal,
        heading_deg: leg.slice.heading_rad.to_degrees(),
        length_m: leg.slice.length_m,
        hops: hops.collect(),
        points_per_segment: leg.plan.points_per_segment,
        lower_bound_hops,
        resolution,
    }
}
