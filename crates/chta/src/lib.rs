//! Constrained hopping traversability analysis (CHTA) on a polygonal chain, after Upadhyay and
//! Aguiar, "Constrained Hopping Traversability Analysis on Non-Uniform Polygonal Chains", with
//! the errata of `docs/ERRATA.md` in the repository (cited as "ERRATA N" in this crate).
//!
//! Pure and I/O-free: a [`saltus_geom::Chain`] in, a [`Plan`] out, in f64.
//! - `hop`: one hop, exact. The feasible take-off-angle interval from the take-off cone,
//!   the landing cone, both speed bounds and clearance over the chain vertices between, and
//!   the least-speed angle theta*; hops along a segment (Algorithm 1).
//! - `graph`: the hop graph (Algorithms 2-3), searched lazily with exact pruning.
//! - [`mod@plan`]: path generation (Algorithm 4) and the automatic resolution.
//! - [`risk`]: the risk-aware choice of hops with a success model the caller supplies.
//!
//! Reverse hops are solved in a mirrored frame (x -> -x), so one set of formulas serves both
//! directions; results are reported in the global frame.
//!
//! ```
//! use saltus_chta::{plan, Options, Resolution};
//! use saltus_geom::{Chain, Cone, HopLimits, Point2, SegmentLimits};
//!
//! let deg = f64::to_radians;
//! let forward = HopLimits {
//!     takeoff: Cone::new(deg(60.0), deg(90.0)).unwrap(),
//!     max_takeoff_speed: 10.0,
//!     landing: Cone::new(deg(-90.0), deg(-60.0)).unwrap(),
//!     max_landing_speed: 10.0,
//! };
//! // 76 m of flat Mars: one hop at 60 deg reaches 100 sin(120 deg) / 3.711 = 23.34 m.
//! let chain = Chain::new(
//!     3.711,
//!     0.05,
//!     vec![Point2::new(0.0, 0.0), Point2::new(76.0, 0.0)],
//!     vec![SegmentLimits { forward, reverse: None }],
//! )
//! .unwrap();
//! let options = Options { resolution: Resolution::Fixed(0), ..Options::default() };
//! let plan = plan(&chain, Point2::new(0.0, 0.0), Point2::new(76.0, 0.0), &options).unwrap();
//! assert_eq!(plan.hops().len(), 4);
//! assert!((plan.hops()[0].takeoff_angle_rad - deg(60.0)).abs() < 1e-12);
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used, reason = "a failing test should stop loudly"))]

mod graph;
mod hop;
pub mod plan;
mod proof;
pub mod risk;
mod scoring;
#[cfg(test)]
mod tests;
mod window;

pub use hop::Constraint;
pub use plan::{
    EdgeFault, Hop, Inconsistency, Infeasibility, Margins, Outcome, Plan, PlanError, Proof,
    Refusal, Round, Stop, Unreachable, plan,
};

/// When a limit counts as binding: its margin within these, each in its own unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BindingTolerances {
    /// For cones, rad.
    pub angle_rad: f64,
    /// For speed bounds, m/s.
    pub speed: f64,
    /// For clearance, m.
    pub length_m: f64,
}

/// Every tolerance of the analysis, explicit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Points closer than this are one point; a vertex closer than this in x to an end of a
    /// hop is not between its ends, m.
    pub length_m: f64,
    /// Relative slack when R / R_m is rounded up to a hop count, so that an exact multiple
    /// is not pushed to one hop more by rounding. Kept to a few thousand ulps: each hop of
    /// R / N may exceed R_m by this much, far inside the independent check's 1e-9.
    pub hop_count_rel: f64,
    /// Most hops one edge along a segment may take (a nearly grazing cone needs millions).
    pub max_hops_per_edge: u32,
    /// A point within this distance of a vertex is that vertex, as the independent check
    /// locates points, m: grid and window nodes keep twice this away from every vertex so
    /// that planner and checker use the same limits at every node.
    pub vertex_m: f64,
    /// How far above the required clearance a planned arc keeps over every vertex it passes,
    /// m: an arc set by the clearance bound clears each vertex by eps plus this, so that it
    /// never touches one within rounding (with eps = 0 it would pass through the vertex
    /// itself). The independent check accepts arcs down to 1e-7 m below eps, so planner and
    /// checker agree on what touching means.
    pub clearance_margin_m: f64,
    /// When a limit counts as binding.
    pub binding: BindingTolerances,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            length_m: 1e-9,
            hop_count_rel: 1e-12,
            max_hops_per_edge: 100_000,
            vertex_m: 1e-6,
            clearance_margin_m: 1e-6,
            // Clearance binds within twice the margin the planner keeps above it.
            binding: BindingTolerances { angle_rad: 1e-9, speed: 1e-9, length_m: 2e-6 },
        }
    }
}

/// How an edge of several hops along a segment is split.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Split {
    /// N hops of R/N each: the same N, a lower peak take-off speed.
    #[default]
    Equal,
    /// N - 1 hops of the longest range R_m, then the remainder (Algorithm 4).
    Paper,
}

/// The resolution: points per segment k.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolution {
    /// This k.
    Fixed(usize),
    /// Start from a k derived from the reach and double k + 1 until the hop count stops
    /// falling (for `patience` rounds in a row), within `max_rounds` searches and a budget of
    /// node pairs along segments.
    Auto {
        /// Rounds in a row without fewer hops before the search stops.
        patience: usize,
        /// Most searches.
        max_rounds: usize,
        /// Most node pairs on common segments a round may have, segments x (k + 2)^2: every
        /// such pair is a candidate edge (hops along the segment), so this bounds a round's
        /// work where the reach bound does not.
        max_pairs_along_segments: usize,
    },
}

/// Options of [`plan()`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Points per segment.
    pub resolution: Resolution,
    /// Split of hops along a segment.
    pub split: Split,
    /// Tolerances of the analysis.
    pub tolerances: Tolerances,
    /// How far start and goal may lie from the chain, m; within it of a vertex they are that
    /// vertex.
    pub on_chain_tolerance_m: f64,
    /// Most graph nodes a resolution may make.
    pub max_nodes: usize,
    /// Plans of at most this many hops only: every round looks for paths within it, so a
    /// plan that would need more is not looked for, and "no path" then means none within
    /// it (a proof of infeasibility still holds whatever the hops). `None`: any hops.
    pub max_hops: Option<u64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            resolution: Resolution::Auto {
                patience: 2,
                max_rounds: 10,
                max_pairs_along_segments: 4_000_000,
            },
            split: Split::Equal,
            tolerances: Tolerances::default(),
            on_chain_tolerance_m: 1e-6,
            max_nodes: 2_000_000,
            max_hops: None,
        }
    }
}
