//! Recordings of saltus missions: a rerun `.rrd` and an MCAP file for Foxglove, from the same
//! scene.
//!
//! Everything is drawn in the **mission frame**: the terrain's own x (east), y (north) and z
//! (up), in metres, shifted so that s's (x, y) is the origin (z is kept). That keeps
//! single-precision viewers exact to the millimetre on projected DEM coordinates. The shift is
//! in the recordings: the `/tf` transform `world` -> `mission` and the `/saltus/plan` message
//! of the MCAP file, the first `events` line of the .rrd.
//!
//! Both files are written atomically (a temporary file beside the target, renamed once
//! complete), and an .rrd is decoded again, footer included, before it is renamed.
//!
//! ```
//! use saltus_record::{RecordedLeg, RecordedMission, RecordOptions, Recording};
//! use saltus_slice::rules::{RuleSet, Rules, chain};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 40 m x 16 m ramp, 1 m cells.
//! let heights = (0..16).flat_map(|_| (0..41).map(|c| Some(0.05 * f64::from(c))));
//! let grid = saltus_terrain::Grid::new(41, 16, (0.0, 15.0), (1.0, 1.0), heights)?;
//! let terrain = saltus_terrain::Terrain::from_grid(grid);
//! let tol = saltus_slice::SliceTolerances::default();
//! let slice = saltus_slice::slice(&terrain, [2.0, 7.0, 0.1], [38.0, 7.0, 1.9], &tol)?;
//! let rules = Rules { forward: RuleSet::paper_mars(), reverse: None, materials: Vec::new() };
//! let chain = chain(&slice, &rules, terrain.material_names(), 3.711, 0.05)?;
//! let (s, g) = (slice.chain_start(), slice.chain_goal());
//! let plan = saltus_chta::plan(&chain, s, g, &saltus_chta::Options::default())?;
//! let hops = saltus_lift::lift(&plan, &slice, chain.gravity());
//! let mission = RecordedMission {
//!     name: "ramp",
//!     terrain: &terrain,
//!     legs: vec![RecordedLeg { slice: &slice, chain: &chain, plan: &plan }],
//!     hops: &hops,
//!     replay: None,
//!     epoch_unix_ns: saltus_record::DEFAULT_EPOCH_UNIX_NS,
//! };
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("ramp.mcap");
//! Recording::new(&mission, &RecordOptions::default())?.write_mcap(&path)?;
//! let summary = saltus_record::inspect::mcap(&path, |_, _, _, _| {})?;
//! assert_eq!(summary.channels["/saltus/hop"].messages, plan.hops().len() as u64);
//! # Ok(())
//! # }
//! ```

use std::path::{Path, PathBuf};

use saltus_chta::Plan;
use saltus_geom::Chain;
use saltus_lift::Hop3d;
use saltus_montecarlo::{ClosedLoop, Config, OpenLoop};
use saltus_slice::Slice;
use saltus_terrain::Terrain;

mod foxglove;
pub mod inspect;
mod layout;
mod mcap_file;
pub mod mesh;
mod rrd;
mod scene;
mod schema;

pub use mcap_file::{HOPPER_FRAME, MISSION_FRAME, TOPICS, WORLD_FRAME, schemas};
pub use mesh::MeshOptions;
pub use rrd::{CLOSED_LOOP_COLORS, HOP, RUN, SIM_TIME};

/// A mission to record: the terrain, its legs (one along the line, each of a route's) and,
/// after a replay, the Monte-Carlo results.
pub struct RecordedMission<'a> {
    /// The mission's name.
    pub name: &'a str,
    /// The terrain.
    pub terrain: &'a Terrain,
    /// The legs from s to g, in order, at least one: the s-g slice and its plan along the line.
    pub legs: Vec<RecordedLeg<'a>>,
    /// Every leg's plan lifted into the world, in order (empty when infeasible).
    pub hops: &'a [Hop3d],
    /// The Monte-Carlo replay, when one was run.
    pub replay: Option<Replay<'a>>,
    /// The mission's epoch, ns since the Unix epoch: the MCAP file's log and publish times are
    /// this plus `sim_time` ([`DEFAULT_EPOCH_UNIX_NS`] unless the scenario sets `epoch`).
    pub epoch_unix_ns: u64,
}

/// One leg of a recorded mission: a slice, its chain (with the limits of every segment) and the
/// plan on it.
#[derive(Clone, Copy)]
pub struct RecordedLeg<'a> {
    /// The leg's slice.
    pub slice: &'a Slice,
    /// Its chain.
    pub chain: &'a Chain,
    /// Its plan.
    pub plan: &'a Plan,
}

impl RecordedMission<'_> {
    /// Every leg's planned hops, in order, each with its leg.
    fn plan_hops(&self) -> impl Iterator<Item = (&RecordedLeg<'_>, &saltus_chta::Hop)> {
        self.legs.iter().flat_map(|l| l.plan.hops().iter().map(move |h| (l, h)))
    }

    /// Whether every leg has a plan.
    fn feasible(&self) -> bool {
        self.legs.iter().all(|l| l.plan.is_feasible())
    }
}

/// 2026-12-15T00:00:00Z, the epoch of a scenario that sets none, as ns since the Unix epoch.
pub const DEFAULT_EPOCH_UNIX_NS: u64 = 1_797_292_800_000_000_000;

/// The Monte-Carlo replay of a mission.
pub struct Replay<'a> {
    /// Its configuration (seed, runs, noise).
    pub config: &'a Config,
    /// The open-loop replay.
    pub open_loop: &'a OpenLoop,
    /// The closed-loop replays, the first the one whose runs are logged replan by replan.
    pub closed_loops: Vec<ClosedLoopReplay<'a>>,
}

/// One closed-loop replay with its planner.
pub struct ClosedLoopReplay<'a> {
    /// The planner's name: `fewest_hops`, `safest`, `min_success`...
    pub planner: &'a str,
    /// The replay.
    pub closed: &'a ClosedLoop,
    /// The model's prediction of the closed loop's success, when there is one: plotted
    /// against the observed running success rate.
    pub predicted_success: Option<f64>,
    /// Its hops binned by predicted success: the reliability diagram (empty where the hops are
    /// not scored).
    pub reliability: &'a [saltus_montecarlo::ReliabilityBin],
}

/// A mission drawn once, ready to be written as either file.
pub struct Recording<'a> {
    mission: &'a RecordedMission<'a>,
    scene: scene::Scene,
}

impl<'a> Recording<'a> {
    /// Draws `mission` (terrain mesh, arcs, cones, the replay) with `options`.
    ///
    /// # Errors
    /// [`RecordError::Option`] when an option is out of range.
    pub fn new(
        mission: &'a RecordedMission<'a>,
        options: &RecordOptions,
    ) -> Result<Self, RecordError> {
        options.validate()?;
        let scene = scene::Scene::new(mission, options).ok_or(RecordError::NoLeg)?;
        Ok(Self { mission, scene })
    }

    /// Writes the rerun recording to `path`, atomically: it appears only complete, footer
    /// included.
    ///
    /// # Errors
    /// [`RecordError`] when the file cannot be written, or does not read back whole.
    pub fn write_rrd(&self, path: &Path) -> Result<(), RecordError> {
        rrd::write(self.mission, &self.scene, path)
    }

    /// Writes the MCAP recording to `path`, atomically.
    ///
    /// # Errors
    /// [`RecordError`] when the file cannot be written, or does not read back whole.
    pub fn write_mcap(&self, path: &Path) -> Result<(), RecordError> {
        mcap_file::write(self.mission, &self.scene, path)
    }

    /// Writes a Foxglove layout for the MCAP file to `path` (by convention
    /// [`foxglove_layout_path`] of the MCAP file), atomically: a 3-D panel in frame `mission`
    /// aimed at the s-g corridor, a plot of the open-loop landing errors per hop
    /// (min, q1, median, q3, max of `/saltus/montecarlo/hop`), the `/saltus/hop` messages.
    ///
    /// # Errors
    /// [`RecordError::Io`] when the file cannot be written.
    pub fn write_foxglove_layout(&self, path: &Path) -> Result<(), RecordError> {
        let mut text = serde_json::to_string_pretty(&layout::foxglove(&self.scene))
            .map_err(RecordError::Encode)?;
        text.push('\n');
        with_temporary(path, |tmp| {
            std::fs::write(tmp, text.as_bytes())
                .map_err(|source| RecordError::Io { path: tmp.to_owned(), source })
        })
    }
}

/// One file of a recording that could not be written ([`Recording::write_files`]).
#[derive(Debug)]
pub struct FileFailed {
    /// What it is: "rerun", "MCAP" or "Foxglove layout".
    pub kind: &'static str,
    /// Where it was to be written.
    pub path: PathBuf,
    /// Why.
    pub error: Box<RecordError>,
}

/// Turns an error writing `path`, a `kind` file, into a [`FileFailed`].
fn failed(kind: &'static str, path: &Path) -> impl FnOnce(RecordError) -> FileFailed {
    let path = path.to_owned();
    move |error| FileFailed { kind, path, error: Box::new(error) }
}

impl Recording<'_> {
    /// Writes the .rrd to `rrd` and the MCAP file to `mcap` (its Foxglove layout beside it,
    /// [`foxglove_layout_path`]), side by side: each encodes the whole scene on its own.
    ///
    /// # Errors
    /// The first file that could not be written, the .rrd's first.
    pub fn write_files(&self, rrd: Option<&Path>, mcap: Option<&Path>) -> Result<(), FileFailed> {
        std::thread::scope(|scope| {
            let rrd = rrd.map(|path| {
                scope.spawn(move || self.write_rrd(path).map_err(failed("rerun", path)))
            });
            let mcap = mcap.map_or(Ok(()), |path| {
                self.write_mcap(path).map_err(failed("MCAP", path))?;
                let layout = foxglove_layout_path(path);
                self.write_foxglove_layout(&layout).map_err(failed("Foxglove layout", &layout))
            });
            if let Some(written) = rrd {
                written.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
            }
            mcap
        })
    }
}

/// Where the Foxglove layout of the MCAP file `mcap` goes: beside it, `NAME.layout.json` for
/// `NAME.mcap`.
#[must_use]
pub fn foxglove_layout_path(mcap: &Path) -> PathBuf {
    let stem = mcap.file_stem().map_or_else(|| "recording".into(), |s| s.to_string_lossy());
    mcap.with_file_name(format!("{stem}.layout.json"))
}

/// What recordings show, and how finely.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordOptions {
    /// The terrain mesh.
    pub mesh: MeshOptions,
    /// Step of the planned hopper's poses along the replay, s.
    pub pose_step_s: f64,
    /// Samples per planned arc.
    pub arc_samples: usize,
    /// Rays drawn per friction cone.
    pub cone_rays: usize,
    /// Length of those rays, m.
    pub cone_length_m: f64,
}

impl RecordOptions {
    /// Checks every option.
    ///
    /// # Errors
    /// [`RecordError::Option`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), RecordError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RecordError::Option { name, problem: OptionProblem::NotPositive(v) })
            }
        };
        positive("pose_step_s", self.pose_step_s)?;
        positive("cone_length_m", self.cone_length_m)?;
        positive("mesh.detail_ratio", self.mesh.detail_ratio)?;
        for (name, v) in [
            ("mesh.corridor_m", self.mesh.corridor_m),
            ("mesh.margin_ratio", self.mesh.margin_ratio),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RecordError::Option { name, problem: OptionProblem::Negative(v) });
            }
        }
        for (name, n) in [
            ("arc_samples", self.arc_samples),
            ("cone_rays", self.cone_rays),
            ("mesh.max_triangles", self.mesh.max_triangles),
        ] {
            if n == 0 {
                return Err(RecordError::Option { name, problem: OptionProblem::Zero });
            }
        }
        Ok(())
    }
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            mesh: MeshOptions::default(),
            pose_step_s: 0.04,
            arc_samples: 64,
            cone_rays: 7,
            cone_length_m: 2.0,
        }
    }
}

/// Why a recording was not written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file could not be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The rerun SDK failed.
    #[error("rerun: {0}")]
    Rerun(rerun::RecordingStreamError),
    /// The rerun SDK could not flush the recording to its file.
    #[error("rerun: {0}")]
    RerunFlush(rerun::sink::SinkFlushError),
    /// The rerun SDK's blueprint messages lack what saltus adds its eye to.
    #[error("rerun: {0}")]
    Blueprint(BlueprintGap),
    /// The MCAP writer failed.
    #[error("mcap: {0}")]
    Mcap(mcap::McapError),
    /// A message, schema or layout of the MCAP file could not be encoded as JSON.
    #[error("mcap: {0}")]
    Encode(serde_json::Error),
    /// The mission has no leg to draw.
    #[error("a recorded mission needs at least one leg")]
    NoLeg,
    /// A recording option is out of range.
    #[error("recording option {name}: {problem}")]
    Option {
        /// The option.
        name: &'static str,
        /// What is wrong with it.
        problem: OptionProblem,
    },
    /// A recording read back incomplete or invalid.
    #[error("{}: incomplete recording: {gap}", path.display())]
    Incomplete {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        gap: Gap,
    },
}

/// What is wrong with a recording read back ([`RecordError::Incomplete`]).
#[derive(Debug, thiserror::Error)]
pub enum Gap {
    /// The .rrd does not start as one.
    #[error("not an .rrd: {0}")]
    NotRrd(re_log_encoding::DecodeError),
    /// A message of the .rrd does not decode.
    #[error("cannot decode: {0}")]
    Decode(re_log_encoding::DecodeError),
    /// A message of the .rrd is not a valid chunk.
    #[error("bad chunk: {0}")]
    Chunk(rerun::log::ChunkError),
    /// The footer of the .rrd does not decode.
    #[error("bad footer: {0}")]
    Footer(re_log_encoding::DecodeError),
    /// The .rrd holds no rows.
    #[error("no data")]
    NoData,
    /// The .rrd has no footer.
    #[error("no footer")]
    NoFooter,
    /// The MCAP reader refused the file.
    #[error("{0}")]
    Mcap(mcap::McapError),
    /// The MCAP file has no summary section.
    #[error("no summary")]
    NoSummary,
    /// The MCAP summary has no statistics.
    #[error("no statistics")]
    NoStatistics,
    /// An MCAP channel has no schema.
    #[error("channel without schema")]
    NoSchema,
}

/// What the rerun SDK's blueprint messages lack ([`RecordError::Blueprint`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BlueprintGap {
    /// The blueprint has no 3-D view to place the eye in.
    #[error("the 3-D view has no path")]
    No3dView,
    /// The blueprint's messages came without their activation command.
    #[error("the blueprint came without its activation")]
    NoActivation,
}

/// What is wrong with a recording option ([`RecordError::Option`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum OptionProblem {
    /// Not finite, or not above 0.
    #[error("must be finite and > 0, got {0}")]
    NotPositive(f64),
    /// Not finite, or below 0.
    #[error("must be finite and >= 0, got {0}")]
    Negative(f64),
    /// A count of 0.
    #[error("must be at least 1")]
    Zero,
}

/// Runs `write` on a temporary file beside `path`, then renames it to `path`; the temporary
/// file is removed when `write` fails.
fn with_temporary(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), RecordError>,
) -> Result<(), RecordError> {
    static WRITES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path.file_name().map_or_else(|| "recording".into(), |n| n.to_string_lossy());
    let tmp = path.with_file_name(format!(".{name}.{}-{n}.partial", std::process::id()));
    let io = |source| RecordError::Io { path: path.to_owned(), source };
    let result = write(&tmp).and_then(|()| {
        std::fs::File::open(&tmp).and_then(|f| f.sync_all()).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    });
    if result.is_err() {
        // The error being reported matters more than a failure to clean up.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_option_out_of_range_is_named_with_its_problem() {
        let options = RecordOptions { cone_rays: 0, ..RecordOptions::default() };
        let Err(e) = options.validate() else { panic!("0 cone rays validated") };
        assert!(matches!(
            e,
            RecordError::Option { name: "cone_rays", problem: OptionProblem::Zero }
        ));
        assert_eq!(e.to_string(), "recording option cone_rays: must be at least 1");
    }
}
