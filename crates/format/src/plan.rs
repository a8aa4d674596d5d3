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

use saltus_chta::{Hop, Outcome, Plan, Split, Unreachable};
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
    /// "forward" or "reverse".
    pub direction: String,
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
    pub binding: Vec<String>,
    /// Margins to every limit.
    pub margins: MarginsFile,
    /// The feasible take-off angles [lowest, highest], deg, global.
    pub takeoff_interval_deg: [f64; 2],
    /// The constraints that set those two ends.
    pub takeoff_interval_set_by: [String; 2],
    /// The take-off in the 3-D world frame, m (plans lifted into 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub takeoff_3d: Option<[f64; 3]>,
    /// The landing in the 3-D world frame, m (plans lifted into 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing_3d: Option<[f64; 3]>,
    /// Heading of the hop in the world X-Y plane, deg (plans lifted into 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
}

/// One resolution tried, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundFile {
    /// k.
    pub points_per_segment: usize,
    /// Graph nodes.
    pub nodes: usize,
    /// Hops of the best path; null when none.
    pub hops: Option<u64>,
    /// Edges the search evaluated.
    pub edges_evaluated: u64,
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
    /// "equal" or "paper".
    pub split: String,
    /// [x, z], m.
    pub start: [f64; 2],
    /// [x, z], m.
    pub goal: [f64; 2],
    /// The hops.
    pub hops: Vec<HopFile>,
    /// Every resolution tried.
    pub resolution: Vec<RoundFile>,
    /// Why no path exists (infeasible plans only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The reachable node nearest the goal (infeasible plans only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nearest_reachable: Option<NearestFile>,
    /// The slice the plan was made on (plans made from terrain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slice: Option<SliceFile>,
    /// The chain the plan was made on (plans made from terrain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainFile>,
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
}

fn xz(p: Point2) -> [f64; 2] {
    [p.x, p.z]
}

/// The name of a direction in files.
#[must_use]
pub fn direction_name(d: Direction) -> &'static str {
    match d {
        Direction::Forward => "forward",
        Direction::Reverse => "reverse",
    }
}

/// The name of a split in files and on the command line.
#[must_use]
pub fn split_name(s: Split) -> &'static str {
    match s {
        Split::Equal => "equal",
        Split::Paper => "paper",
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
            direction: direction_name(h.direction).to_owned(),
            takeoff_angle_deg: h.takeoff_angle_rad.to_degrees(),
            takeoff_speed: h.takeoff_speed,
            landing_angle_deg: h.landing_angle_rad.to_degrees(),
            landing_speed: h.landing_speed,
            flight_time_s: h.flight_time_s,
            apex: xz(h.apex),
            takeoff_segment: h.takeoff_segment,
            landing_segment: h.landing_segment,
            binding: h.binding.iter().map(|c| c.name().to_owned()).collect(),
            margins: MarginsFile {
                takeoff_cone_deg: h.margins.takeoff_cone_rad.to_degrees(),
                landing_cone_deg: h.margins.landing_cone_rad.to_degrees(),
                takeoff_speed: h.margins.takeoff_speed,
                landing_speed: h.margins.landing_speed,
                clearance_m: h.margins.clearance_m,
            },
            takeoff_interval_deg: h.takeoff_interval.map(|(a, _)| a.to_degrees()),
            takeoff_interval_set_by: h.takeoff_interval.map(|(_, c)| c.name().to_owned()),
            takeoff_3d: None,
            landing_3d: None,
            heading_deg: None,
        }
    }
}

/// The readable reason of an infeasible plan.
#[must_use]
pub fn reason(u: &Unreachable, points_per_segment: usize) -> String {
    let gap = u.gap_to.map_or_else(String::new, |p| {
        format!(
            "; no hop reaches the next node toward the goal at [{:.3}, {:.3}] or beyond",
            p.x, p.z
        )
    });
    format!(
        "no constrained hopping path at {points_per_segment} points per segment: the reachable node nearest \
         the goal is {} at [{:.3}, {:.3}], {:.3} m short of it{gap}",
        place_name(u.nearest_place),
        u.nearest.x,
        u.nearest.z,
        u.distance_to_goal_m,
    )
}

impl PlanFile {
    /// The file form of a plan.
    #[must_use]
    pub fn from_plan(plan: &Plan) -> Self {
        let (reason, nearest_reachable) = match &plan.outcome {
            Outcome::Feasible(_) => (None, None),
            Outcome::Infeasible(u) => (
                Some(reason(u, plan.points_per_segment)),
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
            split: split_name(plan.split).to_owned(),
            start: xz(plan.start),
            goal: xz(plan.goal),
            hops: plan.hops().iter().map(HopFile::from_hop).collect(),
            resolution: plan
                .rounds
                .iter()
                .map(|r| RoundFile {
                    points_per_segment: r.points_per_segment,
                    nodes: r.nodes,
                    hops: r.hops,
                    edges_evaluated: r.edges_evaluated,
                })
                .collect(),
            reason,
            nearest_reachable,
            slice: None,
            chain: None,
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
