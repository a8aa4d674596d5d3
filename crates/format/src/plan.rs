//! The plan JSON:
//!
//! ```text
//! {"feasible": true, "hop_count": 4, "points_per_segment": 2, "total_takeoff_speed": 38.1,
//!  "split": "equal", "start": [x, z], "goal": [x, z],
//!  "hops": [{"takeoff": [x, z], "landing": [x, z], "direction": "forward",
//!            "takeoff_angle_deg": 62.0, "takeoff_speed": 9.6, "landing_angle_deg": -63.1,
//!            "landing_speed": 9.8, "flight_time_s": 4.4, "apex": [x, z],
//!            "takeoff_segment": 0, "landing_segment": 1,
//!            "binding": ["takeoff_cone", "clearance"],
//!            "takeoff_interval_deg": [60.0, 71.2],
//!            "takeoff_interval_set_by": ["takeoff_cone", "takeoff_speed"],
//!            "margins": {"takeoff_cone_deg": 0.0, "landing_cone_deg": 3.1,
//!                        "takeoff_speed": 0.4, "landing_speed": 0.2, "clearance_m": 0.0}}],
//!  "resolution": [{"points_per_segment": 2, "nodes": 40, "hops": 4, "edges_evaluated": 700}]}
//! ```
//!
//! Angles are global, degrees, in (-180, 180]. `clearance_m` is null for a hop that passes no
//! vertex. When no path exists: `"feasible": false`, `"hops": []`, a readable `"reason"` and
//! `"nearest_reachable"` with the node and the gap beyond it.

use saltus_chta::risk::{Objective, Unsafe};
use saltus_chta::{Constraint, Hop, Infeasibility, Outcome, Plan, Proof, Split, Stop, Unreachable};
use saltus_geom::{ChainPlace, Direction, Point2};
use serde::{Deserialize, Serialize};

use crate::chain::ChainFile;

/// Margins of a hop, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MarginsFile {
    /// deg.
    pub takeoff_cone_deg: f64,
    /// deg.
    pub landing_cone_deg: f64,
    /// m/s.
    pub takeoff_speed: f64,
    /// m/s.
    pub landing_speed: f64,
    /// m; null when the hop passes no vertex.
    pub clearance_m: Option<f64>,
}

/// One hop, as in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HopFile {
    /// [x, z], m.
    pub takeoff: [f64; 2],
    /// [x, z], m.
    pub landing: [f64; 2],
    /// Which way it goes along the chain.
    pub direction: DirectionFile,
    /// deg, global, (-180, 180].
    pub takeoff_angle_deg: f64,
    /// m/s.
    pub takeoff_speed: f64,
    /// deg, global, (-180, 180].
    pub landing_angle_deg: f64,
    /// m/s.
    pub landing_speed: f64,
    /// s.
    pub flight_time_s: f64,
    /// [x, z], m.
    pub apex: [f64; 2],
    /// Segment index of the take-off limits.
    pub takeoff_segment: usize,
    /// Segment index of the landing limits.
    pub landing_segment: usize,
    /// Binding limits.
    pub binding: Vec<ConstraintFile>,
    /// Margins to every limit.
    pub margins: MarginsFile,
    /// The feasible take-off angles [lowest, highest], deg, global.
    pub takeoff_interval_deg: [f64; 2],
    /// The constraints that set those two ends.
    pub takeoff_interval_set_by: [ConstraintFile; 2],
    /// The take-off in the 3-D world frame, m (plans lifted into 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub takeoff_3d: Option<[f64; 3]>,
    /// The landing in the 3-D world frame, m (plans lifted into 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing_3d: Option<[f64; 3]>,
    /// Heading of the hop in the world X-Y plane, deg (plans lifted into 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
    /// The apex in the 3-D world frame, m (plans on a geographic DEM only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub apex_3d: Option<[f64; 3]>,
    /// The take-off as [longitude deg, latitude deg, height m] (plans on a geographic DEM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub takeoff_geographic: Option<[f64; 3]>,
    /// The landing as [longitude deg, latitude deg, height m] (plans on a geographic DEM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing_geographic: Option<[f64; 3]>,
    /// The apex as [longitude deg, latitude deg, height m] (plans on a geographic DEM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub apex_geographic: Option<[f64; 3]>,
    /// The probability that the hop succeeds under the scenario's noise (plans made on
    /// terrain, with its success model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub success_probability: Option<f64>,
}

/// One resolution tried, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundFile {
    /// k.
    pub points_per_segment: usize,
    /// Graph nodes.
    pub nodes: usize,
    /// Of those, nodes placed inside take-off or landing windows.
    #[serde(default)]
    pub window_nodes: usize,
    /// The round looked only for paths of fewer hops than this (one with this many is known
    /// from an earlier node set); null for a search without a bound.
    #[serde(default)]
    pub fewer_than: Option<u64>,
    /// Hops of the best path; null when none.
    pub hops: Option<u64>,
    /// Edges the search evaluated.
    pub edges_evaluated: u64,
    /// Times the search looked again because a hop of an edge it took could not be printed
    /// (see `saltus_chta::Round::unprintable_edges`); absent when none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub unprintable_edges: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The finest node set an infeasible plan tried, as in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinestFile {
    /// Its points per segment.
    pub points_per_segment: usize,
    /// Its nodes, window nodes included.
    pub nodes: usize,
    /// What stopped the refinement.
    pub stopped_by: StopFile,
    /// The limit that stopped it, where one did.
    pub limit: Option<usize>,
}

/// What ended a search over resolutions, as in the file (see [`Stop`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopFile {
    /// The resolution was fixed by the caller.
    FixedResolution,
    /// Infeasibility was proven: nothing to refine.
    Proven,
    /// The plan reached the lower bound on the hop count.
    LowerBound,
    /// The hop count stopped falling.
    Patience,
    /// The most rounds of uniform refinement (the limit).
    MaxRounds,
    /// The next node set would exceed the limit on nodes.
    MaxNodes,
    /// The next node set would exceed the limit on node pairs along segments.
    MaxPairsAlongSegments,
    /// A window pass spent its budget of evaluations (the limit) without finding a window.
    WindowBudget,
    /// The most window passes (the limit).
    WindowPasses,
    /// A window pass found no new window.
    NoWindows,
    /// Two rounds in a row without a path reached no node not reached before.
    NoProgress,
}

impl From<Stop> for StopFile {
    fn from(stop: Stop) -> Self {
        match stop {
            Stop::FixedResolution => Self::FixedResolution,
            Stop::Proven => Self::Proven,
            Stop::LowerBound => Self::LowerBound,
            Stop::Patience => Self::Patience,
            Stop::MaxRounds(_) => Self::MaxRounds,
            Stop::MaxNodes(_) => Self::MaxNodes,
            Stop::MaxPairsAlongSegments(_) => Self::MaxPairsAlongSegments,
            Stop::WindowBudget(_) => Self::WindowBudget,
            Stop::WindowPasses(_) => Self::WindowPasses,
            Stop::NoWindows => Self::NoWindows,
            Stop::NoProgress => Self::NoProgress,
        }
    }
}

/// The limit that stopped a resolution search, where one did.
#[must_use]
pub fn stop_limit(stop: Stop) -> Option<usize> {
    match stop {
        Stop::MaxRounds(n)
        | Stop::MaxNodes(n)
        | Stop::MaxPairsAlongSegments(n)
        | Stop::WindowPasses(n) => Some(n),
        Stop::WindowBudget(n) => usize::try_from(n).ok(),
        Stop::FixedResolution
        | Stop::Proven
        | Stop::LowerBound
        | Stop::Patience
        | Stop::NoWindows
        | Stop::NoProgress => None,
    }
}

impl StopFile {
    /// Its name in files and in reasons.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::FixedResolution => "fixed_resolution",
            Self::Proven => "proven",
            Self::LowerBound => "lower_bound",
            Self::Patience => "patience",
            Self::MaxRounds => "max_rounds",
            Self::MaxNodes => "max_nodes",
            Self::MaxPairsAlongSegments => "max_pairs_along_segments",
            Self::WindowBudget => "window_budget",
            Self::WindowPasses => "window_passes",
            Self::NoWindows => "no_windows",
            Self::NoProgress => "no_progress",
        }
    }
}

/// The nearest reachable node of an infeasible plan, as in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearestFile {
    /// [x, z], m.
    pub point: [f64; 2],
    /// "vertex 3" or "segment 2 at 0.333".
    pub place: String,
    /// Horizontal distance to the goal, m.
    pub distance_to_goal_m: f64,
    /// The next node toward the goal, which no hop reaches; null when none.
    pub gap_to: Option<[f64; 2]>,
    /// Nodes reachable from the start.
    pub reachable_nodes: usize,
}

/// The plan file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// Whether a path exists.
    pub feasible: bool,
    /// Number of hops (0 when infeasible).
    pub hop_count: usize,
    /// k used.
    pub points_per_segment: usize,
    /// Sum of take-off speeds, m/s.
    pub total_takeoff_speed: f64,
    /// How edges of several hops along a segment are split.
    pub split: SplitFile,
    /// [x, z], m.
    pub start: [f64; 2],
    /// [x, z], m.
    pub goal: [f64; 2],
    /// The hops.
    pub hops: Vec<HopFile>,
    /// Every resolution tried.
    pub resolution: Vec<RoundFile>,
    /// Hops any path needs at least (from the longest reach of any hop): a plan with this
    /// many has provably the fewest.
    #[serde(default)]
    pub lower_bound_hops: u64,
    /// Which kind of "no" it is (infeasible plans, and plans that miss their min_success).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<InfeasibleFile>,
    /// For "resolution": the finest node set tried and what stopped the refinement.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finest: Option<FinestFile>,
    /// Why no path exists (infeasible plans only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The reachable node nearest the goal (infeasible plans only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nearest_reachable: Option<NearestFile>,
    /// The frame the plan's 3-D points are in, when it is not the DEM's own (plans on a
    /// geographic DEM: the local ENU frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<FrameFile>,
    /// The slice the plan was made on (plans made from terrain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slice: Option<SliceFile>,
    /// The chain the plan was made on (plans made from terrain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainFile>,
    /// What the plan was made for (plans made with a success model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<ObjectiveFile>,
    /// The threshold of "min_success".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_success: Option<f64>,
    /// The product of the hops' success probabilities; for a plan that misses its
    /// min_success, the best found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predicted_success: Option<f64>,
    /// The best predicted success with at most N hops, N from the fewest up to six more.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frontier: Option<Vec<FrontierFile>>,
}

/// One point of the frontier, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontierFile {
    /// Hops, at most.
    pub hops: u64,
    /// Best predicted mission success found with at most that many hops.
    pub predicted_success: f64,
}

/// What a plan is made for, as in the file (see [`Objective`]; its threshold is a field of its
/// own).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveFile {
    /// The fewest hops (the paper's plan).
    FewestHops,
    /// The highest predicted mission success.
    Safest,
    /// The fewest hops reaching the threshold `min_success`.
    MinSuccess,
}

impl From<Objective> for ObjectiveFile {
    fn from(o: Objective) -> Self {
        match o {
            Objective::FewestHops => Self::FewestHops,
            Objective::Safest => Self::Safest,
            Objective::MinSuccess(_) => Self::MinSuccess,
        }
    }
}

impl ObjectiveFile {
    /// Its name in files and messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::FewestHops => "fewest_hops",
            Self::Safest => "safest",
            Self::MinSuccess => "min_success",
        }
    }
}

/// Which kind of "no" a plan without a path is, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InfeasibleFile {
    /// No hop sequence exists at any resolution.
    Proven,
    /// None found up to the finest node set tried (the plan's `finest`).
    Resolution,
    /// Paths exist, but none within the hop budget reaches the min_success asked for.
    MinSuccess,
}

/// The readable reason of a plan whose paths all miss their min_success.
#[must_use]
pub fn unsafe_reason(u: &Unsafe) -> String {
    format!(
        "no plan of at most {} hops reaches the predicted success of {:.3} asked for \
         (min_success); the best found has {} hops and {:.3}",
        u.max_hops, u.min_success, u.best_hops, u.best_success
    )
}

/// Where a plan made from terrain stands in the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SliceFile {
    /// The terrain file.
    pub terrain: String,
    /// s as given, m, world.
    pub start_3d: [f64; 3],
    /// g as given, m, world.
    pub goal_3d: [f64; 3],
    /// Heading of s -> g, deg, atan2(dy, dx).
    pub heading_deg: f64,
    /// Horizontal distance s -> g, m.
    pub length_m: f64,
    /// s's z minus the surface's, m (s is snapped onto the surface).
    pub start_offset_m: f64,
    /// g's z minus the surface's, m.
    pub goal_offset_m: f64,
    /// The terrain's own coordinates; absent in plans written before it was added.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain_coordinates: Option<TerrainCoordinates>,
    /// s as given, [longitude deg, latitude deg, height m] (geographic terrain only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_geographic: Option<[f64; 3]>,
    /// g as given, [longitude deg, latitude deg, height m] (geographic terrain only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_geographic: Option<[f64; 3]>,
}

/// The coordinates of a plan's terrain, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerrainCoordinates {
    /// A projected DEM or a mesh: x east, y north, z up, m, the frame of every 3-D point.
    Metres,
    /// Longitude and latitude degrees: planned in the plan's `frame`.
    Geographic,
}

/// The kind of a plan's local frame, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrameKind {
    /// "local ENU": x east, y north, z up along the sphere's normal at the origin, m.
    #[serde(rename = "local ENU")]
    LocalEnu,
}

/// The local frame of a plan on a geographic DEM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameFile {
    /// The kind of frame.
    pub kind: FrameKind,
    /// The origin's longitude, deg.
    pub origin_lon_deg: f64,
    /// The origin's latitude, deg.
    pub origin_lat_deg: f64,
    /// The origin's height above the body's sphere, m.
    pub origin_height_m: f64,
    /// The body's radius, m.
    pub body_radius_m: f64,
}

impl FrameFile {
    /// The local ENU frame `frame` (its origin on the sphere), in degrees.
    #[must_use]
    pub fn local_enu(frame: &saltus_terrain::EnuFrame) -> Self {
        Self {
            kind: FrameKind::LocalEnu,
            origin_lon_deg: frame.origin_lon_rad.to_degrees(),
            origin_lat_deg: frame.origin_lat_rad.to_degrees(),
            origin_height_m: 0.0,
            body_radius_m: frame.radius_m,
        }
    }
}

fn xz(p: Point2) -> [f64; 2] {
    [p.x, p.z]
}

/// The direction of a hop along the chain, as in the file (see [`Direction`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DirectionFile {
    /// Toward +x.
    Forward,
    /// Toward -x.
    Reverse,
}

impl From<Direction> for DirectionFile {
    fn from(d: Direction) -> Self {
        match d {
            Direction::Forward => Self::Forward,
            Direction::Reverse => Self::Reverse,
        }
    }
}

/// A limit of a hop, as in the file: its [`Constraint::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConstraintFile(pub Constraint);

impl From<Constraint> for ConstraintFile {
    fn from(c: Constraint) -> Self {
        Self(c)
    }
}

impl Serialize for ConstraintFile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0.name())
    }
}

impl<'de> Deserialize<'de> for ConstraintFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Constraint::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .map(Self)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown constraint {name:?}")))
    }
}

/// How an edge of several hops along a segment is split, as in the file (see [`Split`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SplitFile {
    /// N hops of R/N each.
    Equal,
    /// N - 1 hops of the longest range, then the remainder (Algorithm 4).
    Paper,
}

impl From<Split> for SplitFile {
    fn from(s: Split) -> Self {
        match s {
            Split::Equal => Self::Equal,
            Split::Paper => Self::Paper,
        }
    }
}

impl SplitFile {
    /// Its name in files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Equal => "equal",
            Self::Paper => "paper",
        }
    }
}

fn place_name(p: ChainPlace) -> String {
    match p {
        ChainPlace::Vertex(i) => format!("vertex {i}"),
        ChainPlace::OnSegment { segment, fraction } => {
            format!("segment {segment} at {fraction:.3}")
        }
    }
}

impl HopFile {
    /// The file form of a hop.
    #[must_use]
    pub fn from_hop(h: &Hop) -> Self {
        Self {
            takeoff: xz(h.takeoff),
            landing: xz(h.landing),
            direction: h.direction.into(),
            takeoff_angle_deg: h.takeoff_angle_rad.to_degrees(),
            takeoff_speed: h.takeoff_speed,
            landing_angle_deg: h.landing_angle_rad.to_degrees(),
            landing_speed: h.landing_speed,
            flight_time_s: h.flight_time_s,
            apex: xz(h.apex),
            takeoff_segment: h.takeoff_segment,
            landing_segment: h.landing_segment,
            binding: h.binding.iter().map(|&c| c.into()).collect(),
            margins: MarginsFile {
                takeoff_cone_deg: h.margins.takeoff_cone_rad.to_degrees(),
                landing_cone_deg: h.margins.landing_cone_rad.to_degrees(),
                takeoff_speed: h.margins.takeoff_speed,
                landing_speed: h.margins.landing_speed,
                clearance_m: h.margins.clearance_m,
            },
            takeoff_interval_deg: h.takeoff_interval.map(|(a, _)| a.to_degrees()),
            takeoff_interval_set_by: h.takeoff_interval.map(|(_, c)| c.into()),
            takeoff_3d: None,
            landing_3d: None,
            heading_deg: None,
            apex_3d: None,
            takeoff_geographic: None,
            landing_geographic: None,
            apex_geographic: None,
            success_probability: h.success_probability,
        }
    }
}

/// The readable reason of an infeasible plan: which kind of "no" it is, then where the
/// search stopped.
#[must_use]
pub fn reason(u: &Unreachable) -> String {
    let gap = u.gap_to.map_or_else(String::new, |p| {
        format!(
            "; no hop reaches the next node toward the goal at [{:.3}, {:.3}] or beyond",
            p.x, p.z
        )
    });
    let nearest = format!(
        "the reachable node nearest the goal is {} at [{:.3}, {:.3}], {:.3} m short of it{gap}",
        place_name(u.nearest_place),
        u.nearest.x,
        u.nearest.z,
        u.distance_to_goal_m,
    );
    match u.why {
        Infeasibility::Proven(proof) => {
            let why = match proof {
                Proof::NoTakeoffFromStart => {
                    "no take-off cone at the start holds a direction of a hop either way".to_owned()
                }
                Proof::NoLandingAtGoal => {
                    "no landing cone at the goal holds a direction of a hop arriving either way"
                        .to_owned()
                }
                Proof::NoHopIntoGoal { reach_m } => format!(
                    "no hop lands at the goal from any point within reach ({reach_m:.3} m) that \
                     a hop may take off from: the cones and the clearance over the vertices \
                     between exclude each one"
                ),
                Proof::Gap { from_x_m, to_x_m, reach_m } => format!(
                    "between x = {from_x_m:.3} and {to_x_m:.3} m no point admits both a landing \
                     and a take-off, a stretch of {:.3} m, wider than the longest reach of any \
                     hop, {reach_m:.3} m",
                    to_x_m - from_x_m
                ),
            };
            format!(
                "no constrained hopping path exists at any resolution (proven): {why}; {nearest}"
            )
        }
        Infeasibility::Resolution { points_per_segment, nodes, stopped_by } => {
            let name = StopFile::from(stopped_by).name();
            let limit = stop_limit(stopped_by).map_or_else(String::new, |l| format!(" ({l})"));
            format!(
                "no constrained hopping path found up to the finest node set tried, {nodes} nodes \
                 ({points_per_segment} points per segment and the windows found), stopped by \
                 {name}{limit}; a finer resolution may still find one: {nearest}"
            )
        }
    }
}

impl PlanFile {
    /// The file form of a plan.
    #[must_use]
    pub fn from_plan(plan: &Plan) -> Self {
        let (infeasible, finest) = match &plan.outcome {
            Outcome::Feasible(_) => (None, None),
            Outcome::Unsafe(_) => (Some(InfeasibleFile::MinSuccess), None),
            Outcome::Infeasible(u) => match u.why {
                Infeasibility::Proven(_) => (Some(InfeasibleFile::Proven), None),
                Infeasibility::Resolution { points_per_segment, nodes, stopped_by } => {
                    let finest = FinestFile {
                        points_per_segment,
                        nodes,
                        stopped_by: stopped_by.into(),
                        limit: stop_limit(stopped_by),
                    };
                    (Some(InfeasibleFile::Resolution), Some(finest))
                }
            },
        };
        let (reason, nearest_reachable) = match &plan.outcome {
            Outcome::Feasible(_) => (None, None),
            Outcome::Unsafe(u) => (Some(unsafe_reason(u)), None),
            Outcome::Infeasible(u) => (
                Some(reason(u)),
                Some(NearestFile {
                    point: xz(u.nearest),
                    place: place_name(u.nearest_place),
                    distance_to_goal_m: u.distance_to_goal_m,
                    gap_to: u.gap_to.map(xz),
                    reachable_nodes: u.reachable_nodes,
                }),
            ),
        };
        Self {
            feasible: plan.is_feasible(),
            hop_count: plan.hops().len(),
            points_per_segment: plan.points_per_segment,
            total_takeoff_speed: plan.total_takeoff_speed(),
            split: plan.split.into(),
            start: xz(plan.start),
            goal: xz(plan.goal),
            hops: plan.hops().iter().map(HopFile::from_hop).collect(),
            resolution: plan
                .rounds
                .iter()
                .map(|r| RoundFile {
                    points_per_segment: r.points_per_segment,
                    nodes: r.nodes,
                    window_nodes: r.window_nodes,
                    fewer_than: r.fewer_than,
                    hops: r.hops,
                    edges_evaluated: r.edges_evaluated,
                    unprintable_edges: r.unprintable_edges,
                })
                .collect(),
            lower_bound_hops: plan.lower_bound_hops,
            infeasible,
            finest,
            reason,
            nearest_reachable,
            frame: None,
            slice: None,
            chain: None,
            objective: plan.risk.as_ref().map(|r| r.objective.into()),
            min_success: plan.risk.as_ref().and_then(|r| match r.objective {
                Objective::MinSuccess(p) => Some(p),
                Objective::FewestHops | Objective::Safest => None,
            }),
            predicted_success: plan.risk.as_ref().map(|r| r.predicted_success),
            frontier: plan.risk.as_ref().filter(|r| !r.frontier.is_empty()).map(|r| {
                r.frontier
                    .iter()
                    .map(|f| FrontierFile { hops: f.hops, predicted_success: f.predicted_success })
                    .collect()
            }),
        }
    }

    /// Pretty JSON with a final newline.
    ///
    /// # Errors
    /// The encoder's error. Plain structs of numbers, strings and vectors do not fail to
    /// encode (non-finite numbers become null), so an error here is a bug, reported as one.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        let mut s = serde_json::to_string_pretty(self)?;
        s.push('\n');
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constraint_is_written_by_its_name() {
        for c in Constraint::ALL {
            let file = ConstraintFile::from(c);
            assert_eq!(serde_json::to_value(file).unwrap(), c.name());
            assert_eq!(serde_json::from_value::<ConstraintFile>(c.name().into()).unwrap(), file);
        }
        assert!(serde_json::from_value::<ConstraintFile>("gravity".into()).is_err());
    }
}
