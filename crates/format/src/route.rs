//! The route JSON, what `saltus plan` prints with `routing = "waypoints"`:
//!
//! ```text
//! {"routing": "waypoints", "feasible": true, "hop_count": 7, "total_takeoff_speed": 64.2,
//!  "objective": "fewest_hops", "lower_bound_hops": 5,
//!  "legs": [{"start_3d": [x, y, z], "goal_3d": [x, y, z], "heading_deg": 31.0,
//!            "length_m": 60.2, "hops": [0, 1, 2], "points_per_segment": 2,
//!            "lower_bound_hops": 3, "resolution": [...]}, ...],
//!  "hops": [{... as in the plan JSON, with takeoff_3d, landing_3d and heading_deg}, ...],
//!  "search": {"reach_m": 26.9, "spacing_m": 15.0, "max_corridor_m": 120.0,
//!             "max_nodes": 1000, "max_legs": 2000, "line_hops": null,
//!             "legs_solved": 41, "legs_with_plan": 17,
//!             "corridors": [{"half_width_m": 30.0, "nodes": 62, "legs_solved": 41,
//!                            "ended": "found"}]}}
//! ```
//!
//! `hops` is every hop of the route in order; each leg lists the indices of its own. A hop's
//! `takeoff` and `landing` are [u, z] on its leg's slice. When no route is found:
//! `"feasible": false`, no legs or hops, `"infeasible"` ("not_found": every corridor searched;
//! "budget": a budget was spent first) and a readable `"reason"`.

use serde::{Deserialize, Serialize};

use crate::plan::{HopFile, ObjectiveFile, RoundFile};
use crate::scenario::Routing;

/// The route file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RouteFile {
    /// How the mission was routed: [`Routing::Waypoints`].
    pub routing: Routing,
    /// The local frame the route is in, on a DEM in longitude and latitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<crate::plan::FrameFile>,
    /// Whether a route was found.
    pub feasible: bool,
    /// Hops of the whole route (0 when none).
    pub hop_count: usize,
    /// Sum of its take-off speeds, m/s.
    pub total_takeoff_speed: f64,
    /// What the route was searched for.
    pub objective: ObjectiveFile,
    /// The predicted mission success of the route, the product over its hops (routes for
    /// `safest` and `min_success` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predicted_success: Option<f64>,
    /// Hops any route needs at least: the s-g distance over the longest reach of any hop.
    pub lower_bound_hops: u64,
    /// The legs, in order.
    pub legs: Vec<LegFile>,
    /// Every hop of the route, in order.
    pub hops: Vec<HopFile>,
    /// What was searched.
    pub search: RouteSearchFile,
    /// Why no route was found (routes not found only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<RouteInfeasible>,
    /// What was searched and why it stopped (routes not found only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// One leg of a route: a plan on its own slice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegFile {
    /// Where it starts, m, world.
    pub start_3d: [f64; 3],
    /// Where it ends, m, world.
    pub goal_3d: [f64; 3],
    /// Its slice's heading, deg, atan2(dy, dx).
    pub heading_deg: f64,
    /// Its horizontal length, m.
    pub length_m: f64,
    /// The indices of its hops in the route's `hops`.
    pub hops: Vec<usize>,
    /// k of its plan.
    pub points_per_segment: usize,
    /// Hops the leg needs at least, by its own chain's reach.
    pub lower_bound_hops: u64,
    /// Every resolution its plan tried.
    pub resolution: Vec<RoundFile>,
}

/// What the route search did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RouteSearchFile {
    /// The longest reach of any hop on the terrain, m (the bound of each leg's hops).
    pub reach_m: f64,
    /// The waypoint lattice's spacing, m.
    pub spacing_m: f64,
    /// The widest corridor allowed, m either side of the s-g line.
    pub max_corridor_m: f64,
    /// The node budget of one corridor.
    pub max_nodes: usize,
    /// The leg budget.
    pub max_legs: usize,
    /// Hops of the plan along the line, null when it has none.
    pub line_hops: Option<u64>,
    /// Legs solved.
    pub legs_solved: usize,
    /// Of them, legs with a plan.
    pub legs_with_plan: usize,
    /// Each corridor searched, narrowest first.
    pub corridors: Vec<CorridorFile>,
}

/// One corridor of the search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CorridorFile {
    /// Half-width, m.
    pub half_width_m: f64,
    /// Nodes, s and g included (0: over the node budget, not searched).
    pub nodes: usize,
    /// Legs solved in it, not counting those known from a narrower one.
    pub legs_solved: usize,
    /// How its search ended.
    pub ended: CorridorEnd,
}

/// Why no route was found, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RouteInfeasible {
    /// Every corridor was searched.
    NotFound,
    /// A budget was spent first.
    Budget,
}

/// How one corridor's search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CorridorEnd {
    /// A route with the fewest hops through its nodes.
    Found,
    /// Every leg that could lie on a route was solved: none through its nodes.
    NoRoute,
    /// The leg budget ran out.
    LegBudget,
    /// Its lattice holds more nodes than the budget allows: not searched.
    NodeBudget,
}
