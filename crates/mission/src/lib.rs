//! One mission from a scenario, the way `saltus plan` and `saltus run` make it: the terrain
//! (only the mission's corridor of a large GeoTIFF; a DEM in longitude and latitude converted
//! into a local east-north-up frame about the mission), the slice along the s-g plane and its
//! chain with the scenario's limits, a plan for the scenario's objective that has passed the
//! independent 2-D check and the 3-D terrain check, lifted into the world; and the closed
//! loop's [`Replanner`], which plans and checks every replan the same way.
//!
//! ```no_run
//! use saltus_mission::Mission;
//!
//! let scenario = saltus_format::scenario::read("configs/mars.toml".as_ref())?;
//! let mission = Mission::prepare(scenario)?;
//! let plan = mission.plan(false)?;
//! for hop in mission.lift(&plan) {
//!     println!("take off at {:?} with {:?} m/s", hop.takeoff, hop.takeoff_velocity);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod figures;
mod replanner;
pub mod replay;

use std::path::{Path, PathBuf};

use saltus_chta::risk::{Objective, RiskOptions};
use saltus_chta::{Options, Plan, PlanError, Resolution};
use saltus_collision::{CheckError, TerrainCheck, TerrainCheckTolerances};
use saltus_format::chain::ChainFile;
use saltus_format::plan::{FrameFile, PlanFile, SliceFile, TerrainCoordinates};
use saltus_format::scenario::Scenario;
use saltus_geom::Chain;
use saltus_lift::{Hop3d, lift};
use saltus_montecarlo::World;
use saltus_montecarlo::success::{SliceModel, SuccessModel};
use saltus_slice::rules::RuleError;
use saltus_slice::{MissionEnd, Slice, SliceError, SliceTolerances};
use saltus_terrain::{
    Dem, DemWindow, EnuFrame, GeoExtent, GeographicDem, Grid, LoadOptions, MAX_MESH_SAMPLES, Seam,
    Terrain, TerrainError, great_circle_m,
};
use saltus_verify::{CheckTolerances, HopClaim, check_path};

pub use replanner::{
    Course, Next, Planner, REJOIN_HOPS, Repair, Replanner, RouteLeg, Scores, Waypoints,
};

/// Why a mission could not be prepared or planned.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The terrain file could not be used.
    #[error("cannot load the terrain")]
    Terrain(#[source] TerrainError),
    /// The s-g slice could not be cut (it leaves the terrain, say).
    #[error("cannot slice {} from start to goal", terrain.display())]
    Slice {
        /// The terrain file.
        terrain: PathBuf,
        /// Why.
        #[source]
        source: SliceError,
    },
    /// The scenario's rules give no limits somewhere on the chain.
    #[error("the scenario's rules do not give limits")]
    Rules(#[source] RuleError),
    /// The analysis refused the chain, or (for [`PlanError::Inconsistent`]) broke its own
    /// promise.
    #[error("cannot plan on the slice")]
    Plan(#[source] PlanError),
    /// The deprecated margins' loop's cone margin leaves nothing of a cone of the rules.
    #[error(
        "montecarlo.robust_cone_margin_deg = {margin_deg}{}: the robust closed loop's margin is \
         too wide for a cone of the rules",
        if *default { " (the default)" } else { "" }
    )]
    Margin {
        /// The margin, deg.
        margin_deg: f64,
        /// Whether it is the default, the scenario setting only the speed margin.
        default: bool,
        /// The rule it empties.
        #[source]
        source: RuleError,
    },
    /// A plan failed the independent 2-D check or the 3-D terrain check, the terrain's
    /// triangles for the check could not be built, or a replay broke saltus's own promise: a
    /// bug of saltus, never the input's fault.
    #[error("internal error (please report): {0}")]
    Internal(String),
}

impl MissionError {
    /// Whether this is saltus's fault (exit 3), not the input's.
    #[must_use]
    pub fn is_internal(&self) -> bool {
        matches!(self, Self::Internal(_) | Self::Plan(PlanError::Inconsistent(_)))
    }
}

/// The frame of a mission on a DEM in longitude and latitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geographic {
    /// The local east-north-up frame the mission is planned in, about the midpoint of s and g
    /// on the body's sphere.
    pub frame: EnuFrame,
    /// s as the scenario gives it: [longitude deg, latitude deg, height m].
    pub start_geographic: [f64; 3],
    /// g as the scenario gives it: [longitude deg, latitude deg, height m].
    pub goal_geographic: [f64; 3],
}

/// A prepared mission: the scenario, its terrain, the slice from start to goal and its chain.
pub struct Mission {
    /// The scenario, its start and goal in the frame the mission is planned in (for a
    /// geographic DEM, the local ENU frame of `geographic`).
    pub scenario: Scenario,
    /// The terrain (for a GeoTIFF, the mission's corridor of it; for a geographic DEM, its
    /// corridor in the ENU frame as a mesh).
    pub terrain: Terrain,
    /// For a DEM in longitude and latitude: the ENU frame, and s and g as given.
    pub geographic: Option<Geographic>,
    /// The slice from the scenario's start to its goal.
    pub slice: Slice,
    /// The slice's chain with the scenario's limits.
    pub chain: Chain,
}

impl Mission {
    /// Loads the terrain, slices it from start to goal and fills in the limits.
    ///
    /// # Errors
    /// [`MissionError::Terrain`], [`MissionError::Slice`] or [`MissionError::Rules`].
    ///
    /// On a DEM in longitude and latitude the scenario's start and goal are [longitude deg,
    /// latitude deg, height m]: the DEM's corridor is converted into the local ENU frame about
    /// their midpoint (a mesh), and the mission is planned there.
    pub fn prepare(mut scenario: Scenario) -> Result<Self, MissionError> {
        // Of a GeoTIFF only the mission's corridor is read: DEMs larger than memory plan too.
        let (s, g) = (scenario.start, scenario.goal);
        let in_degrees = |radius_m, dem: &GeoExtent| geographic_corridor(s, g, radius_m, dem);
        let window = DemWindow { projected: saltus_slice::corridor(s, g), geographic: &in_degrees };
        let dem = Dem::open(&scenario.terrain, &LoadOptions { png: scenario.png }, Some(&window))
            .map_err(MissionError::Terrain)?;
        let (terrain, geographic) = match dem {
            Dem::Projected(terrain) => (terrain, None),
            Dem::Geographic(dem) => {
                let (path, png) = (scenario.terrain.clone(), scenario.png);
                let read = |w: &GeoExtent| {
                    let region = |_: f64, _: &GeoExtent| *w;
                    let projected = saltus_slice::corridor(s, g);
                    let window = DemWindow { projected, geographic: &region };
                    match Dem::open(&path, &LoadOptions { png }, Some(&window))? {
                        Dem::Geographic(west) => Ok(west.grid),
                        Dem::Projected(_) => Err(TerrainError::format(
                            &path,
                            "read once in degrees and once in projected metres",
                        )),
                    }
                };
                let dem = across_seam(s, g, dem, read)?;
                let (mesh, geo) = in_enu(&mut scenario, &dem)?;
                (mesh, Some(geo))
            }
        };
        let (slice, chain) = slice_and_chain(&scenario, &terrain)?;
        Ok(Self { scenario, terrain, geographic, slice, chain })
    }

    /// The mission of `scenario` on `terrain` in projected metres, given in memory rather than
    /// read from the scenario's terrain file (a height field from Python's numpy, say): sliced
    /// from start to goal with the limits filled in, as [`Mission::prepare`] does once it has
    /// read a projected DEM.
    ///
    /// # Errors
    /// [`MissionError::Slice`] or [`MissionError::Rules`].
    pub fn on_terrain(scenario: Scenario, terrain: Terrain) -> Result<Self, MissionError> {
        let (slice, chain) = slice_and_chain(&scenario, &terrain)?;
        Ok(Self { scenario, terrain, geographic: None, slice, chain })
    }

    /// The plan for the scenario's objective (with the frontier when asked), its hops scored by
    /// the success model, checked in 2-D and 3-D.
    ///
    /// # Errors
    /// [`MissionError::Plan`], or [`MissionError::Internal`] when a check fails.
    pub fn plan(&self, frontier: bool) -> Result<Plan, MissionError> {
        let risk = risk_options(&self.scenario, frontier);
        plan_checked(&self.scenario, &self.terrain, &self.slice, &self.chain, Some(risk))
    }

    /// The plan file of `plan` ([`plan_file`] on this mission's slice, chain and frame).
    #[must_use]
    pub fn plan_file(&self, plan: &Plan) -> PlanFile {
        plan_file(&self.scenario.terrain, &self.slice, &self.chain, plan, self.geographic.as_ref())
    }

    /// The plan's hops in the world.
    #[must_use]
    pub fn lift(&self, plan: &Plan) -> Vec<Hop3d> {
        lift(plan, &self.slice, self.chain.gravity())
    }

    /// The terrain the replay's flights are cast against ([`replay_cast`]).
    ///
    /// # Errors
    /// As [`replay_cast`].
    pub fn replay_cast(&self) -> Result<TerrainCheck, CheckError> {
        replay_cast(&self.terrain, &self.slice)
    }

    /// The world the replay flies in ([`replay_world`]), with `cast` from
    /// [`Mission::replay_cast`].
    #[must_use]
    pub fn replay_world<'a>(&'a self, cast: &'a TerrainCheck) -> World<'a> {
        replay_world(&self.scenario, &self.terrain, cast)
    }
}

/// A mission on a geographic DEM (of it, at least the mission's corridor under
/// `saltus_slice::corridor_geographic`) in the local ENU frame about it: the scenario's start
/// and goal, [longitude deg, latitude deg, height m], become ENU points, and the DEM a mesh in
/// that frame. What [`Mission::prepare`] does with a geographic DEM, and `saltus batch` with
/// each mission on one.
///
/// # Errors
/// [`MissionError::Slice`] for an end outside the DEM, [`MissionError::Terrain`] for antipodal
/// ends or a DEM that cannot be converted.
pub fn in_enu(
    scenario: &mut Scenario,
    dem: &GeographicDem,
) -> Result<(Terrain, Geographic), MissionError> {
    let (geo, s, g) = geographic_frame(scenario, dem)?;
    (scenario.start, scenario.goal) = (geo.frame.to_enu_deg(s), geo.frame.to_enu_deg(g));
    polar_corridor_fits(s, g, dem).map_err(MissionError::Terrain)?;
    let mesh = dem.to_mesh(&geo.frame).map_err(MissionError::Terrain)?;
    Ok((Terrain::Mesh(mesh), geo))
}

/// The start and goal of a mission on a geographic DEM of `extent` (deg), on the sphere of
/// `radius_m`, with their longitudes in the DEM's own numbers: each shifted by whole turns into
/// the DEM's longitudes (-179.9 deg is 180.1 on a DEM from 179.5 to 180.5), so that the
/// corridor in degrees and the DEM's indices need no wrapping.
///
/// # Errors
/// [`SliceError::OutsideGeographicExtent`] for an end off the DEM (its longitude as given);
/// [`SliceError::AcrossLongitudeEdge`] when both are on it but only the long way round (more
/// than 180 deg apart in the DEM's longitudes), unless the corridor reaches a pole, where it
/// takes every longitude of the DEM and the shorter way is inside it.
pub fn on_dem_longitudes(
    start: [f64; 3],
    goal: [f64; 3],
    extent: &GeoExtent,
    radius_m: f64,
) -> Result<([f64; 3], [f64; 3]), SliceError> {
    let mut ends = [start, goal];
    for (which, p) in [MissionEnd::Start, MissionEnd::Goal].into_iter().zip(&mut ends) {
        let lon_deg = extent.wrap_lon_deg(p[0]);
        if !extent.contains(lon_deg, p[1]) {
            let (lon_deg, lat_deg, extent) = (p[0], p[1], *extent);
            return Err(SliceError::OutsideGeographicExtent { which, lon_deg, lat_deg, extent });
        }
        p[0] = lon_deg;
    }
    let [s, g] = ends;
    let reaches_pole =
        || saltus_slice::corridor_geographic(s, g, radius_m).lon_min_deg == f64::NEG_INFINITY;
    if (g[0] - s[0]).abs() > 180.0 && !reaches_pole() {
        let edge_lon_deg = if g[0] > s[0] { extent.lon_min_deg } else { extent.lon_max_deg };
        return Err(SliceError::AcrossLongitudeEdge {
            start_lon_deg: s[0],
            goal_lon_deg: g[0],
            edge_lon_deg,
            extent: *extent,
        });
    }
    Ok((s, g))
}

/// A corridor from `s` to `g` (in the DEM's longitudes) that reaches a pole takes every
/// longitude of the DEM: when that is more than [`MAX_MESH_SAMPLES`], an error saying so, with
/// the latitude it reaches and what to plan on instead.
fn polar_corridor_fits(s: [f64; 3], g: [f64; 3], dem: &GeographicDem) -> Result<(), TerrainError> {
    let c = saltus_slice::corridor_geographic(s, g, dem.radius_m);
    let (cols, rows) = (dem.grid.cols, dem.grid.rows);
    let samples = cols.saturating_mul(rows);
    if !c.lon_min_deg.is_infinite() || samples <= MAX_MESH_SAMPLES {
        return Ok(());
    }
    let (lat_deg, pole) =
        if c.lat_max_deg >= 90.0 { (c.lat_max_deg, "north") } else { (c.lat_min_deg, "south") };
    let grow_m = saltus_slice::corridor_grow_m(great_circle_m(s, g, dem.radius_m));
    Err(TerrainError::format(
        &dem.path,
        format!(
            "the mission's corridor (the box of its start and goal grown by {grow_m:.0} m) \
             reaches latitude {lat_deg:.6} deg, past the {pole} pole, so it takes every \
             longitude of the DEM ({}): {cols} x {rows} = {samples} samples, more than the \
             {MAX_MESH_SAMPLES} converted into the mission's frame; plan a mission this near \
             the pole on a polar stereographic DEM of the region (read in projected metres), or \
             on a coarser geographic one",
            dem.extent()
        ),
    ))
}

/// [`on_dem_longitudes`] on a DEM whose columns meet at `seam` when they cover every
/// longitude: there every longitude is the DEM's (those between its last column and its
/// first, 360 deg east, too), each end's taken within a turn east of the western edge, and
/// ends whose shorter way crosses the seam are taken that way, the western of the two 360 deg
/// east, so that the corridor runs past the eastern edge onto the DEM's first columns
/// continued there ([`across_seam`]). Ends whose corridor reaches past the western edge
/// without crossing it are both taken 360 deg east, so that their corridor too is continued
/// past the eastern edge, not cut at the western.
///
/// # Errors
/// As [`on_dem_longitudes`] (with the DEM's `extent`), except
/// [`SliceError::AcrossLongitudeEdge`] on a DEM all round the body.
pub fn on_dem_short_way(
    start: [f64; 3],
    goal: [f64; 3],
    extent: &GeoExtent,
    seam: Option<Seam>,
    radius_m: f64,
) -> Result<([f64; 3], [f64; 3]), SliceError> {
    if seam.is_none() {
        return on_dem_longitudes(start, goal, extent, radius_m);
    }
    let turn = GeoExtent { lon_max_deg: extent.lon_min_deg + 360.0, ..*extent };
    match on_dem_longitudes(start, goal, &turn, radius_m) {
        Err(SliceError::AcrossLongitudeEdge { start_lon_deg, goal_lon_deg, .. }) => {
            Ok(east_of_seam(start, goal, start_lon_deg, goal_lon_deg))
        }
        Err(SliceError::OutsideGeographicExtent { which, lon_deg, lat_deg, .. }) => {
            Err(SliceError::OutsideGeographicExtent { which, lon_deg, lat_deg, extent: *extent })
        }
        Ok((mut s, mut g)) => {
            // A polar corridor takes every longitude already (its edges are infinite).
            let c = saltus_slice::corridor_geographic(s, g, radius_m);
            if c.lon_min_deg.is_finite() && c.lon_min_deg < extent.lon_min_deg {
                s[0] += 360.0;
                g[0] += 360.0;
            }
            Ok((s, g))
        }
        ends => ends,
    }
}

/// `start` and `goal` at longitudes `start_lon_deg` and `goal_lon_deg` (the DEM's, more than
/// 180 deg apart), the western one shifted 360 deg east: the shorter way between them.
fn east_of_seam(
    start: [f64; 3],
    goal: [f64; 3],
    start_lon_deg: f64,
    goal_lon_deg: f64,
) -> ([f64; 3], [f64; 3]) {
    let (mut s, mut g) = ([start_lon_deg, start[1], start[2]], [goal_lon_deg, goal[1], goal[2]]);
    if s[0] < g[0] {
        s[0] += 360.0;
    } else {
        g[0] += 360.0;
    }
    (s, g)
}

/// `dem`, the part of a DEM read for the mission from `start` to `goal` under
/// [`geographic_corridor`], continued across the seam of a DEM all round the body when the
/// mission's corridor ([`on_dem_short_way`]) runs past its eastern edge: `read` reads that
/// corridor's part on the DEM (unless `dem` is it already) and the rest, 360 deg west, from
/// the DEM's first columns, which [`GeographicDem::continued`] puts past the eastern edge. A
/// corridor that reaches a pole holds every column already; on a DEM of cell centres (whose
/// last column is not on its first's meridian) its first column is put past the last, so
/// that the cells between them close the ring around the pole. Any other DEM or mission:
/// `dem` itself (a corridor past the western edge runs past the eastern one here: the
/// short way takes such ends 360 deg east).
///
/// # Errors
/// [`MissionError::Terrain`] of a read or of the continuation.
pub fn across_seam(
    start: [f64; 3],
    goal: [f64; 3],
    dem: GeographicDem,
    read: impl Fn(&GeoExtent) -> Result<Grid, TerrainError>,
) -> Result<GeographicDem, MissionError> {
    let (extent, r) = (dem.extent(), dem.radius_m);
    let Some(seam) = dem.seam() else { return Ok(dem) };
    let Ok((s, g)) = on_dem_short_way(start, goal, &extent, Some(seam), r) else {
        return Ok(dem);
    };
    let c = saltus_slice::corridor_geographic(s, g, r);
    let (dem, west, most_columns) = if c.lon_min_deg.is_infinite() {
        if seam.last_repeats_first {
            return Ok(dem);
        }
        let first = extent.lon_min_deg;
        (dem, GeoExtent { lon_min_deg: first, lon_max_deg: first, ..c }, 1)
    } else if c.lon_max_deg > extent.lon_max_deg {
        let dem = if geographic_corridor(start, goal, r, &extent) == c {
            dem
        } else {
            GeographicDem { grid: read(&c).map_err(MissionError::Terrain)?, ..dem }
        };
        let (lon_min_deg, lon_max_deg) = (c.lon_min_deg - 360.0, c.lon_max_deg - 360.0);
        (dem, GeoExtent { lon_min_deg, lon_max_deg, ..c }, usize::MAX)
    } else {
        return Ok(dem);
    };
    let piece = read(&west).map_err(MissionError::Terrain)?;
    dem.continued(&piece, most_columns).map_err(MissionError::Terrain)
}

/// The part of a geographic DEM (its extent `dem`, deg, on the sphere of `radius_m`) that a
/// mission from `start` to `goal` reads: `saltus_slice::corridor_geographic` of the ends in
/// the DEM's longitudes ([`on_dem_longitudes`]); for ends whose shorter way crosses the DEM's
/// edge, the corridor of that way ([`on_dem_short_way`]), of which a read holds the part on
/// the DEM up to its eastern edge (the rest, on a DEM all round the body, is
/// [`across_seam`]'s; on any other the mission is refused by [`in_enu`]); for ends off the
/// DEM, the corridor of the ends as given, so that the refusal comes after a small read.
#[must_use]
pub fn geographic_corridor(
    start: [f64; 3],
    goal: [f64; 3],
    radius_m: f64,
    dem: &GeoExtent,
) -> GeoExtent {
    let grow_m = saltus_slice::corridor_grow_m(great_circle_m(start, goal, radius_m));
    geographic_corridor_grown(start, goal, (radius_m, grow_m), dem)
}

/// [`geographic_corridor`] grown by `grow_m` (on the sphere of `radius_m`) rather than by the
/// mission's own margin: what a route search reads.
#[must_use]
pub fn geographic_corridor_grown(
    start: [f64; 3],
    goal: [f64; 3],
    (radius_m, grow_m): (f64, f64),
    dem: &GeoExtent,
) -> GeoExtent {
    let grown = |s, g| saltus_slice::corridor_geographic_grown(s, g, radius_m, grow_m);
    match on_dem_longitudes(start, goal, dem, radius_m) {
        Ok((s, g)) => grown(s, g),
        Err(SliceError::AcrossLongitudeEdge { start_lon_deg, goal_lon_deg, .. }) => {
            let (s, g) = east_of_seam(start, goal, start_lon_deg, goal_lon_deg);
            grown(s, g)
        }
        Err(_) => grown(start, goal),
    }
}

/// The ENU frame of a mission on a geographic DEM once s and g are known to be on it, and s
/// and g in the DEM's longitudes.
fn geographic_frame(
    scenario: &Scenario,
    dem: &GeographicDem,
) -> Result<(Geographic, [f64; 3], [f64; 3]), MissionError> {
    let (start, goal, r) = (scenario.start, scenario.goal, dem.radius_m);
    let (a, b) = on_dem_short_way(start, goal, &dem.extent(), dem.seam(), r)
        .map_err(|source| MissionError::Slice { terrain: scenario.terrain.clone(), source })?;
    let [s, g] = [a, b].map(|p| (p[0].to_radians(), p[1].to_radians()));
    let frame = EnuFrame::about(s, g, dem.radius_m).ok_or_else(|| {
        MissionError::Terrain(TerrainError::format(
            &dem.path,
            "the start and goal are antipodal on the body: no midpoint for the mission's frame",
        ))
    })?;
    let geo =
        Geographic { frame, start_geographic: scenario.start, goal_geographic: scenario.goal };
    Ok((geo, a, b))
}

/// The slice of `terrain` from the scenario's start to its goal, and its chain.
///
/// # Errors
/// [`MissionError::Slice`] or [`MissionError::Rules`].
pub fn slice_and_chain(
    scenario: &Scenario,
    terrain: &Terrain,
) -> Result<(Slice, Chain), MissionError> {
    let tol = SliceTolerances { snap_m: scenario.snap_tolerance_m, ..SliceTolerances::default() };
    let cut = saltus_slice::slice(terrain, scenario.start, scenario.goal, &tol)
        .map_err(|source| MissionError::Slice { terrain: scenario.terrain.clone(), source })?;
    let chain = saltus_slice::rules::chain(
        &cut,
        &scenario.rules,
        terrain.material_names(),
        scenario.gravity_mps2,
        scenario.clearance_m,
    )
    .map_err(MissionError::Rules)?;
    Ok((cut, chain))
}

/// The planning options of a scenario.
#[must_use]
pub fn options(scenario: &Scenario) -> Options {
    let resolution = match (scenario.points_per_segment, Options::default().resolution) {
        (Some(k), _) => Resolution::Fixed(k),
        (None, Resolution::Auto { patience, max_rounds, max_pairs_along_segments }) => {
            Resolution::Auto {
                patience: scenario.resolution_patience.unwrap_or(patience),
                max_rounds,
                max_pairs_along_segments,
            }
        }
        (None, fixed) => fixed,
    };
    Options { resolution, split: scenario.split, ..Options::default() }
}

/// The risk-aware options of a scenario: its objective, and the closed loop's hop budget
/// (`montecarlo.max_hops`) as the budget of every plan.
#[must_use]
pub fn risk_options(scenario: &Scenario, frontier: bool) -> RiskOptions {
    let max_hops =
        scenario.montecarlo.max_hops.unwrap_or(saltus_montecarlo::Config::default().max_hops);
    RiskOptions { objective: scenario.objective, max_hops: max_hops as u64, frontier }
}

/// [`risk_options`] where the scenario's objective needs the success model, `None` for the
/// paper's fewest hops (whose plans then carry no success probabilities).
#[must_use]
pub fn objective_risk(scenario: &Scenario) -> Option<RiskOptions> {
    (!matches!(scenario.objective, Objective::FewestHops)).then(|| risk_options(scenario, false))
}

/// The Monte-Carlo configuration of a scenario's `[montecarlo]` table, with `seed` and `runs`
/// overriding it.
#[must_use]
pub fn montecarlo_config(
    scenario: &Scenario,
    seed: Option<u64>,
    runs: Option<usize>,
) -> saltus_montecarlo::Config {
    let mc = scenario.montecarlo;
    let d = saltus_montecarlo::Config::default();
    saltus_montecarlo::Config {
        seed: seed.or(mc.seed).unwrap_or(d.seed),
        runs: runs.or(mc.runs).unwrap_or(d.runs),
        noise: saltus_montecarlo::Noise {
            accel_psd: mc.process_noise.unwrap_or(d.noise.accel_psd),
            step_s: mc.step_s.unwrap_or(d.noise.step_s),
            ..d.noise
        },
        drift: saltus_montecarlo::Drift {
            samples: mc.drift_samples.unwrap_or(d.drift.samples),
            variance_m2: mc.drift_variance.unwrap_or(d.drift.variance_m2),
        },
        goal_tolerance_m: mc.goal_tolerance.unwrap_or(d.goal_tolerance_m),
        max_hops: mc.max_hops.unwrap_or(d.max_hops),
    }
}

/// How far around the slice the replay's flights are cast against the terrain, m: noisy
/// trajectories drift metres off the plane.
pub const REPLAY_CORRIDOR_M: f64 = 30.0;

/// The terrain the replay's flights are cast against: [`REPLAY_CORRIDOR_M`] around `cut`.
///
/// # Errors
/// The [`CheckError`] of a corridor with no terrain or one parry refuses.
pub fn replay_cast(terrain: &Terrain, cut: &Slice) -> Result<TerrainCheck, CheckError> {
    TerrainCheck::around(terrain, cut, REPLAY_CORRIDOR_M)
}

/// The terrain the replay of a route from `start` to `goal` through `waypoints` is cast
/// against: within [`REPLAY_CORRIDOR_M`] of the route, as a corridor about the s-g line (which
/// may cross holes the route goes around) widened by the farthest waypoint from it.
///
/// # Errors
/// As [`replay_cast`].
pub fn route_cast(
    terrain: &Terrain,
    (start, goal): ([f64; 3], [f64; 3]),
    waypoints: &[[f64; 3]],
) -> Result<TerrainCheck, CheckError> {
    let off_m = saltus_slice::farthest_off_line_m(start, goal, waypoints);
    TerrainCheck::between(terrain, (start, goal), REPLAY_CORRIDOR_M + off_m)
}

/// The world a scenario's replay flies in: the terrain, the flights' cast, gravity and the rule
/// that judges landings (the forward rule, along the motion).
#[must_use]
pub fn replay_world<'a>(
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    cast: &'a TerrainCheck,
) -> World<'a> {
    World { terrain, cast, gravity: scenario.gravity_mps2, rule: &scenario.rules.forward }
}

/// The success model of a scenario on a slice of `terrain`.
#[must_use]
pub fn success_model<'a>(
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    cut: &'a Slice,
) -> SliceModel<'a> {
    let noise = scenario
        .montecarlo
        .process_noise
        .unwrap_or(saltus_montecarlo::Config::default().noise.accel_psd);
    SliceModel {
        model: SuccessModel {
            terrain,
            rule: &scenario.rules.forward,
            gravity: scenario.gravity_mps2,
            accel_psd: noise,
        },
        slice: cut,
    }
}

/// Plans on the chain of a slice of `terrain` and checks the plan as every printed plan is
/// checked: the independent 2-D check, and for a feasible plan the 3-D check on the terrain
/// itself. With `risk`, the plan is made for its objective with the scenario's success model
/// and carries success probabilities.
///
/// # Errors
/// [`MissionError::Plan`]; [`MissionError::Internal`] when a check fails.
pub fn plan_checked(
    scenario: &Scenario,
    terrain: &Terrain,
    cut: &Slice,
    chain: &Chain,
    risk: Option<RiskOptions>,
) -> Result<Plan, MissionError> {
    let (s, g, options) = (cut.chain_start(), cut.chain_goal(), options(scenario));
    let plan = match risk {
        Some(r) => {
            let model = success_model(scenario, terrain, cut);
            saltus_chta::risk::plan_with_risk(chain, s, g, &options, &model, &r)
        }
        None => saltus_chta::plan(chain, s, g, &options),
    }
    .map_err(MissionError::Plan)?;
    check_plan(chain, &plan)?;
    if plan.is_feasible() {
        check_3d(terrain, cut, &plan, chain.gravity())?;
    }
    Ok(plan)
}

/// [`plan_checked`] for each of `objectives` at once, within `max_hops`: one risk-aware search
/// ([`saltus_chta::risk::plan_with_risks`]), each plan the one `plan_checked` makes for its
/// objective alone, each checked in 2-D and 3-D.
///
/// # Errors
/// As [`plan_checked`].
pub fn plans_checked(
    scenario: &Scenario,
    terrain: &Terrain,
    cut: &Slice,
    chain: &Chain,
    max_hops: u64,
    objectives: &[Objective],
) -> Result<Vec<Plan>, MissionError> {
    let (s, g, options) = (cut.chain_start(), cut.chain_goal(), options(scenario));
    let model = success_model(scenario, terrain, cut);
    let plans = saltus_chta::risk::plan_with_risks(
        chain,
        s,
        g,
        &options,
        &model,
        (max_hops, false),
        objectives,
    )
    .map_err(MissionError::Plan)?;
    let mut check = None;
    for (i, plan) in plans.iter().enumerate() {
        // Objectives often agree: the same hops are checked once.
        if plans[..i].iter().any(|q| q.outcome == plan.outcome) {
            continue;
        }
        check_plan(chain, plan)?;
        if plan.is_feasible() {
            if check.is_none() {
                check = Some(terrain_check(terrain, cut)?);
            }
            if let Some(c) = &check {
                check_lifted(c, cut, plan, chain.gravity())?;
            }
        }
    }
    Ok(plans)
}

/// Re-verifies `plan` by evaluating each arc directly (`saltus-verify`).
///
/// # Errors
/// [`MissionError::Internal`] when a hop fails.
pub fn check_plan(chain: &Chain, plan: &Plan) -> Result<(), MissionError> {
    if !plan.is_feasible() {
        return Ok(());
    }
    let claims: Vec<HopClaim> = plan.hops().iter().map(saltus_chta::Hop::claim).collect();
    check_path(chain, plan.start, plan.goal, &claims, &CheckTolerances::default())
        .map(|_| ())
        .map_err(|v| {
            MissionError::Internal(format!("the plan failed the independent ballistic check: {v}"))
        })
}

/// The 3-D check of a feasible plan on the terrain itself.
///
/// # Errors
/// [`MissionError::Internal`] when a hop meets the terrain or misses its landing.
pub fn check_3d(
    terrain: &Terrain,
    cut: &Slice,
    plan: &Plan,
    gravity: f64,
) -> Result<(), MissionError> {
    check_lifted(&terrain_check(terrain, cut)?, cut, plan, gravity)
}

/// How far from the s -> g line the 3-D check keeps the terrain's triangles, m. The lifted
/// arcs lie in the slice's vertical plane (to rounding far below a millimetre, in f32 within
/// kilometres of s), so no triangle beyond it can meet them; the rest only slowed the check.
/// Being under `saltus_collision::STRIP_MAX_MARGIN_M`, it is looked up as a strip, not through
/// parry's tree. saltus-collision's tests cast in the plane through this corridor and one of
/// 4 m.
const CHECK_CORRIDOR_M: f64 = 0.5;

/// The terrain around `cut` that the 3-D check flies through.
fn terrain_check(terrain: &Terrain, cut: &Slice) -> Result<TerrainCheck, MissionError> {
    TerrainCheck::around(terrain, cut, CHECK_CORRIDOR_M)
        .map_err(|e| MissionError::Internal(e.to_string()))
}

fn check_lifted(
    check: &TerrainCheck,
    cut: &Slice,
    plan: &Plan,
    gravity: f64,
) -> Result<(), MissionError> {
    check
        .check(&lift(plan, cut, gravity), &TerrainCheckTolerances::default())
        .map_err(|e| MissionError::Internal(format!("the plan failed the 3-D terrain check: {e}")))
}

/// The plan file of a plan made on the slice `cut` of the terrain file `terrain` (its chain
/// `chain`): every hop with its 3-D points and heading (on a geographic DEM its apex and its
/// points in degrees too, and the local frame), the slice and the chain.
#[must_use]
pub fn plan_file(
    terrain: &Path,
    cut: &Slice,
    chain: &Chain,
    plan: &Plan,
    geo: Option<&Geographic>,
) -> PlanFile {
    let mut file = PlanFile::from_plan(plan);
    for ((h, l), hop) in file.hops.iter_mut().zip(lift(plan, cut, chain.gravity())).zip(plan.hops())
    {
        h.takeoff_3d = Some(l.takeoff.into());
        h.landing_3d = Some(l.landing.into());
        h.heading_deg = Some(l.heading_rad.to_degrees());
        if let Some(g) = geo {
            let apex = cut.world(hop.apex);
            h.apex_3d = Some(apex);
            h.apex_geographic = Some(g.frame.to_geographic_deg(apex));
            h.takeoff_geographic = h.takeoff_3d.map(|p| g.frame.to_geographic_deg(p));
            h.landing_geographic = h.landing_3d.map(|p| g.frame.to_geographic_deg(p));
        }
    }
    file.frame = geo.map(|g| FrameFile::local_enu(&g.frame));
    file.slice = Some(SliceFile {
        terrain: terrain.display().to_string(),
        start_3d: cut.start,
        goal_3d: cut.goal,
        heading_deg: cut.heading_rad.to_degrees(),
        length_m: cut.length_m,
        start_offset_m: cut.start_offset_m,
        goal_offset_m: cut.goal_offset_m,
        terrain_coordinates: Some(if geo.is_some() {
            TerrainCoordinates::Geographic
        } else {
            TerrainCoordinates::Metres
        }),
        start_geographic: geo.map(|g| g.start_geographic),
        goal_geographic: geo.map(|g| g.goal_geographic),
    });
    file.chain = Some(ChainFile::from_chain(
        chain,
        cut.chain_start(),
        cut.chain_goal(),
        Some(plan.points_per_segment),
    ));
    file
}

/// `err` and its sources, each after `: `, on one line: what the CLI prints after `saltus:
/// error:` (anyhow's `{:#}`), a batch's line gives as its reason and Python's errors carry.
#[must_use]
pub fn error_chain(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}
