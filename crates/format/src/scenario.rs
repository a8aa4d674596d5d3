//! The scenario TOML: terrain, start and goal, physics, resolution, objective, limit rules
//! and the Monte-Carlo settings. Every key, commented, is in `configs/example.toml` (the
//! README's example, checked word for word by a test).
//!
//! Unknown keys are errors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use saltus_chta::Split;
use saltus_chta::risk::Objective;
use saltus_rules::{MaterialRules, RuleSet, Rules};
use saltus_terrain::PngScale;
use serde::Deserialize;

use crate::{FormatError, Problem};

/// `[rules]`, as in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RulesFile {
    /// Toward +u.
    pub forward: RuleSet,
    /// Toward -u.
    pub reverse: Option<RuleSet>,
}

/// `[materials.NAME]`, as in the file: rule keys for both directions, and optional
/// `[materials.NAME.forward]` and `[materials.NAME.reverse]` tables for one each.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct MaterialFile {
    /// Toward +u, over the keys for both.
    pub forward: Option<RuleSet>,
    /// Toward -u, over the keys for both.
    pub reverse: Option<RuleSet>,
    /// The keys for both directions (checked as a [`RuleSet`] when validated).
    #[serde(flatten)]
    pub both: toml::Table,
}

/// `[raster]`, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RasterFile {
    /// m.
    pub cell_size: f64,
    /// m per unit.
    pub z_scale: f64,
    /// m.
    pub z_offset: f64,
}

impl RasterFile {
    /// The PNG heightmap scale of `[raster]`, validated.
    ///
    /// # Errors
    /// [`FormatError::Invalid`] naming `raster.cell_size`, `raster.z_scale` or
    /// `raster.z_offset`.
    pub fn scale(&self) -> Result<PngScale, FormatError> {
        let cell_size_m = positive("raster.cell_size", self.cell_size, false)?;
        if !(self.z_scale.is_finite() && self.z_scale != 0.0) {
            return Err(FormatError::invalid("raster.z_scale", Problem::ZScale(self.z_scale)));
        }
        if !self.z_offset.is_finite() {
            return Err(FormatError::invalid("raster.z_offset", Problem::NotFinite));
        }
        Ok(PngScale { cell_size_m, z_scale_m: self.z_scale, z_offset_m: self.z_offset })
    }
}

/// `points_per_segment`: "auto" or k.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ResolutionFile {
    /// k.
    Fixed(usize),
    /// Must be "auto".
    Word(String),
}

/// The scenario file, as in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (names the output folder).
    pub name: String,
    /// Terrain path, relative to the scenario file.
    pub terrain: PathBuf,
    /// m, world.
    pub start: [f64; 3],
    /// m, world.
    pub goal: [f64; 3],
    /// m/s^2.
    pub gravity: f64,
    /// m.
    pub clearance: f64,
    /// m.
    pub snap_tolerance: f64,
    /// "auto" or k.
    pub points_per_segment: Option<ResolutionFile>,
    /// Automatic resolution: rounds in a row without fewer hops before it stops (default 2).
    pub resolution_patience: Option<usize>,
    /// "equal" or "paper".
    pub split: Option<String>,
    /// "fewest_hops" or "safest".
    pub objective: Option<String>,
    /// With it, the fewest hops whose predicted success reaches it, in (0, 1).
    pub min_success: Option<f64>,
    /// The mission's epoch, UTC, `YYYY-MM-DDTHH:MM:SSZ`: where the recordings' clocks start.
    pub epoch: Option<String>,
    /// PNG heightmap scale.
    pub raster: Option<RasterFile>,
    /// Limit rules.
    pub rules: RulesFile,
    /// Per-material overrides.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialFile>,
    /// Monte-Carlo replay settings.
    pub montecarlo: Option<MonteCarloFile>,
    /// "line" (the s-g plane only) or "waypoints" (routes across the terrain).
    pub routing: Option<String>,
    /// The route search's corridor, lattice and budgets.
    pub waypoints: Option<WaypointsFile>,
}

/// How a mission is routed from s to g; in JSON files by its [`name`](Self::name).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Routing {
    /// Along the vertical plane through s and g only (the paper's method).
    #[default]
    Line,
    /// Across the terrain: legs, each planned on its own vertical slice, between waypoints.
    Waypoints,
}

impl Routing {
    /// The routing named `name` ("line" or "waypoints"), as in the scenario and on the command
    /// line.
    ///
    /// # Errors
    /// [`FormatError::Invalid`] naming `routing`.
    pub fn from_name(name: &str) -> Result<Self, FormatError> {
        match name {
            "line" => Ok(Self::Line),
            "waypoints" => Ok(Self::Waypoints),
            other => Err(FormatError::invalid(
                "routing",
                Problem::NotOneOf { expected: "\"line\" or \"waypoints\"", got: other.to_owned() },
            )),
        }
    }

    /// The name of the routing in files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Line => "line",
            Self::Waypoints => "waypoints",
        }
    }
}

/// `[waypoints]`: every key optional; absent keys take the route search's defaults (see
/// `saltus_route::Budget`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsFile {
    /// Half-width of the first corridor around the s-g line the waypoints are placed in, m.
    pub corridor_m: Option<f64>,
    /// Half-width the corridor may widen to when no route is found, m.
    pub max_corridor_m: Option<f64>,
    /// Spacing of the waypoint lattice, m.
    pub spacing_m: Option<f64>,
    /// Most waypoints (s and g included) in one corridor.
    pub max_nodes: Option<usize>,
    /// Most legs solved in one route search.
    pub max_legs: Option<usize>,
}

/// The largest corridor or spacing a scenario may ask for, m: far beyond any DEM's extent, a
/// guard against a typo that would grow the search without bound.
pub const MAX_WAYPOINT_DISTANCE_M: f64 = 1.0e6;
/// The most waypoints a corridor may hold.
pub const MAX_WAYPOINT_NODES: usize = 100_000;
/// The most legs a route search may solve.
pub const MAX_WAYPOINT_LEGS: usize = 10_000_000;

impl WaypointsFile {
    /// Checks every key on its own and the two widths together.
    ///
    /// # Errors
    /// [`FormatError::Invalid`] naming the key, as `waypoints.KEY`.
    pub fn validate(&self) -> Result<Self, FormatError> {
        let distance = |key: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x > 0.0 && x <= MAX_WAYPOINT_DISTANCE_M) => {
                Err(FormatError::invalid(
                    format!("waypoints.{key}"),
                    Problem::DistanceRange { max_m: MAX_WAYPOINT_DISTANCE_M, got: x },
                ))
            }
            _ => Ok(()),
        };
        distance("corridor_m", self.corridor_m)?;
        distance("max_corridor_m", self.max_corridor_m)?;
        distance("spacing_m", self.spacing_m)?;
        if let (Some(c), Some(m)) = (self.corridor_m, self.max_corridor_m)
            && m < c
        {
            return Err(FormatError::invalid(
                "waypoints.max_corridor_m",
                Problem::NarrowerThanCorridor { max_m: m, corridor_m: c },
            ));
        }
        let count = |key: &str, v: Option<usize>, lo: usize, hi: usize| match v {
            Some(n) if !(lo..=hi).contains(&n) => Err(FormatError::invalid(
                format!("waypoints.{key}"),
                Problem::CountRange { lo, hi, got: n },
            )),
            _ => Ok(()),
        };
        count("max_nodes", self.max_nodes, 2, MAX_WAYPOINT_NODES)?;
        count("max_legs", self.max_legs, 1, MAX_WAYPOINT_LEGS)?;
        Ok(*self)
    }
}

/// `[montecarlo]`: every key optional; absent keys take the defaults of `saltus run`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloFile {
    /// Runs (`--runs` overrides).
    pub runs: Option<usize>,
    /// Seed (`--seed` overrides).
    pub seed: Option<u64>,
    /// Power spectral density of the white acceleration noise per axis, m^2/s^3.
    pub process_noise: Option<f64>,
    /// Integration step, s.
    pub step_s: Option<f64>,
    /// Take-off points drawn around each landing.
    pub drift_samples: Option<usize>,
    /// Variances of the drift in x, y, z, m^2.
    pub drift_variance: Option<[f64; 3]>,
    /// Closed loop: landing this close to the goal ends a run, m.
    pub goal_tolerance: Option<f64>,
    /// Closed loop: most hops a run may take.
    pub max_hops: Option<usize>,
    /// Robust hop choice: cones narrowed by this at each end, deg.
    pub robust_cone_margin_deg: Option<f64>,
    /// Robust hop choice: share of each speed bound kept in reserve, in [0, 1).
    pub robust_speed_margin: Option<f64>,
    /// Risk-aware closed loops: a take-off this close to the planned one keeps the plan, its
    /// next hop aimed again; 0 replans after every hop, m.
    pub repair_within_m: Option<f64>,
    /// Runs of each closed loop flown through the success model alone, for its prediction.
    pub prediction_runs: Option<usize>,
}

/// A valid scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Terrain path, resolved against the scenario's folder.
    pub terrain: PathBuf,
    /// s in the terrain's frame, m (lon, lat in degrees on a geographic DEM); finite.
    pub start: [f64; 3],
    /// g, as `start`.
    pub goal: [f64; 3],
    /// Gravity, m/s^2; within [`saltus_geom::MIN_GRAVITY`, `saltus_geom::MAX_GRAVITY`].
    pub gravity_mps2: f64,
    /// Least height of every arc above the chain, m; finite and at least 0.
    pub clearance_m: f64,
    /// How far s or g may sit off the surface, m; finite and at least 0.
    pub snap_tolerance_m: f64,
    /// k, `None` for automatic.
    pub points_per_segment: Option<usize>,
    /// Automatic resolution: rounds in a row without fewer hops before it stops.
    pub resolution_patience: Option<usize>,
    /// Split of hops along a segment.
    pub split: Split,
    /// What plans optimise.
    pub objective: Objective,
    /// PNG heightmap scale.
    pub png: Option<PngScale>,
    /// Limit rules.
    pub rules: Rules,
    /// Monte-Carlo settings, validated.
    pub montecarlo: MonteCarloFile,
    /// The mission's epoch, ns since the Unix epoch ([`DEFAULT_EPOCH`] when the file sets none).
    pub epoch_unix_ns: u64,
    /// How the mission is routed.
    pub routing: Routing,
    /// The route search's settings, validated (used with [`Routing::Waypoints`]).
    pub waypoints: WaypointsFile,
}

impl Scenario {
    /// A scenario of the paper's Mars case on `terrain` from `start` to `goal`: Mars gravity,
    /// 5 cm clearance, the paper's rules, fewest hops along the line, and every other setting
    /// as a scenario file that sets none of them.
    #[must_use]
    pub fn paper_mars(terrain: PathBuf, start: [f64; 3], goal: [f64; 3]) -> Self {
        Self {
            name: "default".to_owned(),
            terrain,
            start,
            goal,
            gravity_mps2: 3.711,
            clearance_m: 0.05,
            snap_tolerance_m: 1.0,
            points_per_segment: None,
            resolution_patience: None,
            split: Split::Equal,
            objective: Objective::FewestHops,
            png: None,
            rules: Rules { forward: RuleSet::paper_mars(), reverse: None, materials: Vec::new() },
            montecarlo: MonteCarloFile::default(),
            epoch_unix_ns: DEFAULT_EPOCH_UNIX_NS,
            routing: Routing::Line,
            waypoints: WaypointsFile::default(),
        }
    }
}

/// The epoch of a scenario that sets none: fixed, so that recordings stay byte-reproducible.
pub const DEFAULT_EPOCH: &str = "2026-12-15T00:00:00Z";
/// [`DEFAULT_EPOCH`] in ns since the Unix epoch.
pub const DEFAULT_EPOCH_UNIX_NS: u64 = 1_797_292_800_000_000_000;

/// `YYYY-MM-DDTHH:MM:SSZ` (UTC, from 1970 on) as ns since the Unix epoch.
///
/// # Errors
/// [`FormatError::Invalid`] naming `epoch` when the text is not such a time.
pub fn parse_epoch(text: &str) -> Result<u64, FormatError> {
    let bad = || {
        FormatError::invalid(
            "epoch",
            Problem::Epoch { example: DEFAULT_EPOCH, got: text.to_owned() },
        )
    };
    let b = text.as_bytes();
    let shape_ok = b.len() == 20
        && b.iter().enumerate().all(|(i, &c)| match i {
            4 | 7 => c == b'-',
            10 => c == b'T',
            13 | 16 => c == b':',
            19 => c == b'Z',
            _ => c.is_ascii_digit(),
        });
    if !shape_ok {
        return Err(bad());
    }
    let num = |r: std::ops::Range<usize>| text[r].parse::<i64>().map_err(|_| bad());
    let (y, mo, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (h, mi, sec) = (num(11..13)?, num(14..16)?, num(17..19)?);
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let month_days = [31, if leap { 29 } else { 28 }, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let days_in = usize::try_from(mo - 1).ok().and_then(|m| month_days.get(m)).ok_or_else(bad)?;
    if y < 1970 || d < 1 || d > *days_in || h > 23 || mi > 59 || sec > 59 {
        return Err(bad());
    }
    // Days from 1970-01-01 to y-mo-d (Howard Hinnant's days_from_civil).
    let (yy, mm) = if mo <= 2 { (y - 1, mo + 9) } else { (y, mo - 3) };
    let era = yy.div_euclid(400);
    let yoe = yy - era * 400;
    let doy = (153 * mm + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    let secs = days * 86_400 + h * 3600 + mi * 60 + sec;
    u64::try_from(secs).ok().and_then(|s| s.checked_mul(1_000_000_000)).ok_or_else(bad)
}

fn positive(field: &str, v: f64, allow_zero: bool) -> Result<f64, FormatError> {
    if v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0)) {
        Ok(v)
    } else {
        let bound = if allow_zero { ">= 0" } else { "> 0" };
        Err(FormatError::invalid(field, Problem::NotPositive { bound, got: v }))
    }
}

/// Checks that `name` can name a folder inside `out/`: a plain file name, not a path.
fn plain_name(name: &str) -> Result<(), FormatError> {
    let bad = name.is_empty()
        || name == "."
        || name == ".."
        || name.chars().any(|c| c == '/' || c == '\\' || c.is_control());
    if bad {
        Err(FormatError::invalid("name", Problem::NotPlainName(name.to_owned())))
    } else {
        Ok(())
    }
}

/// Parses a scenario; relative paths in it are resolved against `dir` (the scenario's
/// folder).
///
/// # Errors
/// [`FormatError`] naming the line (syntax, unknown keys, wrong types) or the key.
pub fn parse(text: &str, dir: &Path) -> Result<Scenario, FormatError> {
    let file: ScenarioFile = toml::from_str(text).map_err(|e| FormatError::Toml(Box::new(e)))?;
    file.validate(dir)
}

impl ScenarioFile {
    /// Validates the file.
    ///
    /// # Errors
    /// [`FormatError::Invalid`] naming the key.
    pub fn validate(&self, dir: &Path) -> Result<Scenario, FormatError> {
        plain_name(&self.name)?;
        let gravity = self.checked_gravity()?;
        let clearance = positive("clearance", self.clearance, true)?;
        let snap = positive("snap_tolerance", self.snap_tolerance, true)?;
        for (key, p) in [("start", self.start), ("goal", self.goal)] {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(FormatError::invalid(key, Problem::NotFiniteXyz));
            }
        }
        let points_per_segment = self.fixed_points_per_segment()?;
        let split = self.split_rule()?;
        let png = self.png_scale()?;
        let rules = self.checked_rules()?;
        let montecarlo = self.montecarlo.unwrap_or_default();
        montecarlo.validate()?;
        let objective = self.objective()?;
        let resolution_patience = match self.resolution_patience {
            Some(0) => {
                return Err(FormatError::invalid("resolution_patience", Problem::AtLeastOne));
            }
            p => p,
        };
        Ok(Scenario {
            name: self.name.clone(),
            terrain: dir.join(&self.terrain),
            start: self.start,
            goal: self.goal,
            gravity_mps2: gravity,
            clearance_m: clearance,
            snap_tolerance_m: snap,
            points_per_segment,
            resolution_patience,
            split,
            objective,
            png,
            rules,
            montecarlo,
            epoch_unix_ns: parse_epoch(self.epoch.as_deref().unwrap_or(DEFAULT_EPOCH))?,
            routing: self.routing.as_deref().map_or(Ok(Routing::Line), Routing::from_name)?,
            waypoints: self.waypoints.unwrap_or_default().validate()?,
        })
    }

    /// The gravity, m/s^2: positive and within the range the planner handles.
    fn checked_gravity(&self) -> Result<f64, FormatError> {
        let gravity = positive("gravity", self.gravity, false)?;
        if !(saltus_geom::MIN_GRAVITY..=saltus_geom::MAX_GRAVITY).contains(&gravity) {
            return Err(FormatError::invalid(
                "gravity",
                Problem::GravityRange {
                    got: gravity,
                    min: saltus_geom::MIN_GRAVITY,
                    max: saltus_geom::MAX_GRAVITY,
                },
            ));
        }
        Ok(gravity)
    }

    /// `points_per_segment`: a fixed count, or None for "auto" (and when absent).
    fn fixed_points_per_segment(&self) -> Result<Option<usize>, FormatError> {
        Ok(match &self.points_per_segment {
            None => None,
            Some(ResolutionFile::Fixed(k)) => Some(*k),
            Some(ResolutionFile::Word(w)) if w == "auto" => None,
            Some(ResolutionFile::Word(w)) => {
                return Err(FormatError::invalid(
                    "points_per_segment",
                    Problem::NotOneOf { expected: "\"auto\" or a whole number", got: w.clone() },
                ));
            }
        })
    }

    /// `split`: how a hop's budget is shared, equal when absent.
    fn split_rule(&self) -> Result<Split, FormatError> {
        match self.split.as_deref() {
            None | Some("equal") => Ok(Split::Equal),
            Some("paper") => Ok(Split::Paper),
            Some(other) => Err(FormatError::invalid(
                "split",
                Problem::NotOneOf { expected: "\"equal\" or \"paper\"", got: other.to_owned() },
            )),
        }
    }

    /// `[raster]`: the scale of a PNG heightmap, if given.
    fn png_scale(&self) -> Result<Option<PngScale>, FormatError> {
        self.raster.as_ref().map(RasterFile::scale).transpose()
    }

    /// `[rules]` and `[materials.*]`, validated together.
    fn checked_rules(&self) -> Result<Rules, FormatError> {
        let mut materials = Vec::new();
        for (name, m) in &self.materials {
            let both: RuleSet = toml::Value::Table(m.both.clone()).try_into().map_err(|error| {
                FormatError::Material { name: name.clone(), error: Box::new(error) }
            })?;
            materials.push(MaterialRules {
                name: name.clone(),
                both,
                forward: m.forward.clone().unwrap_or_default(),
                reverse: m.reverse.clone().unwrap_or_default(),
            });
        }
        let rules = Rules {
            forward: self.rules.forward.clone(),
            reverse: self.rules.reverse.clone(),
            materials,
        };
        rules.validate()?;
        Ok(rules)
    }

    /// `objective` and `min_success`: the fewest hops (to a success probability, if given) or
    /// the safest plan.
    fn objective(&self) -> Result<Objective, FormatError> {
        objective(self.objective.as_deref(), self.min_success)
    }
}

/// The objective of a scenario's `objective` (`"fewest_hops"`, `"safest"` or none) and
/// `min_success`, as the scenario file gives them.
///
/// # Errors
/// [`FormatError::Invalid`] naming `objective` or `min_success`.
pub fn objective(name: Option<&str>, min_success: Option<f64>) -> Result<Objective, FormatError> {
    match (name, min_success) {
        (_, Some(p)) if !(p > 0.0 && p < 1.0) => {
            Err(FormatError::invalid("min_success", Problem::NotProbability(p)))
        }
        (None | Some("fewest_hops"), Some(p)) => Ok(Objective::MinSuccess(p)),
        (None | Some("fewest_hops"), None) => Ok(Objective::FewestHops),
        (Some("safest"), None) => Ok(Objective::Safest),
        (Some("safest"), Some(_)) => {
            Err(FormatError::invalid("objective", Problem::SafestWithMinSuccess))
        }
        (Some(other), _) => {
            Err(FormatError::invalid("objective", Problem::UnknownObjective(other.to_owned())))
        }
    }
}

impl MonteCarloFile {
    /// Checks each key given against its range.
    fn validate(&self) -> Result<(), FormatError> {
        let check = |key: &str, ok: bool, expected: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(FormatError::invalid(format!("montecarlo.{key}"), Problem::Expected(expected)))
            }
        };
        let finite_at_least = |v: Option<f64>, lo: f64, strict: bool| {
            v.is_none_or(|v| v.is_finite() && if strict { v > lo } else { v >= lo })
        };
        check(
            "process_noise",
            finite_at_least(self.process_noise, 0.0, false),
            "a finite density >= 0 m^2/s^3",
        )?;
        check("step_s", finite_at_least(self.step_s, 0.0, true), "a finite step > 0 s")?;
        check(
            "goal_tolerance",
            finite_at_least(self.goal_tolerance, 0.0, true),
            "a finite distance > 0 m",
        )?;
        check(
            "drift_variance",
            self.drift_variance.is_none_or(|v| v.iter().all(|x| x.is_finite() && *x >= 0.0)),
            "three finite variances >= 0 m^2",
        )?;
        check(
            "robust_cone_margin_deg",
            finite_at_least(self.robust_cone_margin_deg, 0.0, false),
            "a finite angle >= 0 deg",
        )?;
        check(
            "robust_speed_margin",
            self.robust_speed_margin.is_none_or(|v| (0.0..1.0).contains(&v)),
            "a share in [0, 1)",
        )?;
        check(
            "repair_within_m",
            finite_at_least(self.repair_within_m, 0.0, false),
            "a finite distance >= 0 m",
        )?;
        check("drift_samples", self.drift_samples.is_none_or(|n| n >= 1), "at least 1")?;
        check("prediction_runs", self.prediction_runs.is_none_or(|n| n >= 2), "at least 2 runs")
    }
}

/// Reads and parses the scenario file at `path`.
///
/// # Errors
/// [`FormatError`]; an unreadable file is [`FormatError::Read`] on its path.
pub fn read(path: &Path) -> Result<Scenario, FormatError> {
    parse(&read_text(path)?, folder(path))
}

/// The text of the scenario file at `path`; an unreadable file is [`FormatError::Read`] on its
/// path.
fn read_text(path: &Path) -> Result<String, FormatError> {
    std::fs::read_to_string(path)
        .map_err(|error| FormatError::Read { field: path.display().to_string(), error })
}

/// The folder relative paths in the scenario file at `path` are resolved against.
fn folder(path: &Path) -> &Path {
    path.parent().unwrap_or(Path::new("."))
}

/// Reads the scenario file at `path` with some of its top-level keys replaced by `overrides`
/// (the whole value of each key: a table replaces the table), then parses it as [`read`] does.
///
/// # Errors
/// As [`read`]; a key that is not a scenario key, or a value of the wrong type, is a
/// [`FormatError::Invalid`] naming it.
pub fn read_with(path: &Path, overrides: toml::Table) -> Result<Scenario, FormatError> {
    let mut table: toml::Table = toml::from_str(&read_text(path)?)
        .map_err(|e| FormatError::invalid("", e.to_string().trim_end().to_owned()))?;
    table.extend(overrides);
    let file: ScenarioFile = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| FormatError::invalid("", e.message().to_owned()))?;
    file.validate(folder(path))
}

#[cfg(test)]
mod tests {
    use saltus_rules::RuleError;
    use saltus_testkit::{FRICTION_RULES as FRICTION, SCENARIO_HEAD as HEAD};

    use super::*;

    #[test]
    fn read_with_replaces_whole_keys_and_names_what_it_cannot_use() {
        let dir = std::env::temp_dir().join(format!("saltus-read-with-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.toml");
        std::fs::write(&path, format!("{HEAD}{FRICTION}")).unwrap();
        let mut overrides = toml::Table::new();
        overrides.insert("name".to_owned(), toml::Value::String("m2".to_owned()));
        let goal = [toml::Value::Integer(18), toml::Value::Float(0.0), toml::Value::Float(0.0)];
        overrides.insert("goal".to_owned(), toml::Value::Array(goal.to_vec()));
        let s = read_with(&path, overrides).unwrap();
        assert_eq!((s.name.as_str(), s.goal), ("m2", [18.0, 0.0, 0.0]));
        // Relative paths as `read` resolves them: against the scenario's folder.
        assert_eq!(s.terrain, dir.join("ground.obj"));
        assert_eq!(read_with(&path, toml::Table::new()).unwrap(), read(&path).unwrap());
        let mut unknown = toml::Table::new();
        unknown.insert("colour".to_owned(), toml::Value::String("red".to_owned()));
        let e = read_with(&path, unknown).unwrap_err().to_string();
        assert!(e.contains("unknown field `colour`"), "{e}");
        let mut bad = toml::Table::new();
        bad.insert("gravity".to_owned(), toml::Value::Float(-1.0));
        assert!(read_with(&path, bad).unwrap_err().to_string().starts_with("gravity: "));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_default_epoch_in_ns_is_the_default_epoch() {
        assert_eq!(parse_epoch(DEFAULT_EPOCH).unwrap(), DEFAULT_EPOCH_UNIX_NS);
    }

    #[test]
    fn epochs_parse_as_utc_and_bad_ones_name_the_key() {
        assert_eq!(parse_epoch("1970-01-01T00:00:00Z").unwrap(), 0);
        assert_eq!(parse_epoch(DEFAULT_EPOCH).unwrap(), 1_797_292_800_000_000_000);
        assert_eq!(parse_epoch("2000-02-29T12:34:56Z").unwrap(), 951_827_696_000_000_000);
        for bad in ["2026-02-29T00:00:00Z", "2026-12-15 00:00:00Z", "1969-12-31T23:59:59Z", "x"] {
            let e = parse_epoch(bad).unwrap_err().to_string();
            assert!(e.contains("epoch"), "{bad}: {e}");
        }
    }

    fn scenario(rest: &str) -> Result<Scenario, FormatError> {
        parse(&format!("{HEAD}{rest}"), Path::new("."))
    }

    /// Bad values of the scenario's keys come as [`Problem`] variants under their key, with the
    /// words the CLI prints.
    #[test]
    fn bad_keys_are_told_by_problem_and_in_words() {
        let with = |key: &str, value: &str| {
            let prefix = format!("{key} =");
            let head: Vec<&str> = HEAD.lines().filter(|l| !l.starts_with(&prefix)).collect();
            let text = format!("{key} = {value}\n{}\n{FRICTION}", head.join("\n"));
            parse(&text, Path::new(".")).unwrap_err()
        };
        let cases: [(&str, &str, Problem, &str); 5] = [
            (
                "gravity",
                "4000.0",
                Problem::GravityRange {
                    got: 4000.0,
                    min: saltus_geom::MIN_GRAVITY,
                    max: saltus_geom::MAX_GRAVITY,
                },
                "4000 m/s^2 is outside",
            ),
            (
                "routing",
                "\"zigzag\"",
                Problem::NotOneOf {
                    expected: "\"line\" or \"waypoints\"",
                    got: "zigzag".to_owned(),
                },
                "expected \"line\" or \"waypoints\", got \"zigzag\"",
            ),
            (
                "objective",
                "\"fastest\"",
                Problem::UnknownObjective("fastest".to_owned()),
                "unknown objective \"fastest\"",
            ),
            ("min_success", "1.5", Problem::NotProbability(1.5), "1.5 is not a probability"),
            (
                "name",
                "\"a/b\"",
                Problem::NotPlainName("a/b".to_owned()),
                "is not a plain file name",
            ),
        ];
        for (key, value, problem, words) in cases {
            let e = with(key, value);
            match &e {
                FormatError::Invalid { field, problem: p } => {
                    assert_eq!((field.as_str(), p), (key, &problem), "{e}");
                }
                other => panic!("{key}: {other:?}"),
            }
            let text = e.to_string();
            assert!(text.starts_with(&format!("{key}: ")) && text.contains(words), "{text}");
        }
    }

    #[test]
    fn friction_and_cones_in_one_table_is_a_rule_conflict_naming_it() {
        let both = format!("{FRICTION}takeoff_deg = [30.0, 60.0]\n");
        match scenario(&both) {
            Err(FormatError::Rule(RuleError::Conflict { rule })) => {
                assert_eq!(rule, "rules.forward")
            }
            other => panic!("{other:?}"),
        }
        let material =
            format!("{FRICTION}[materials.rock]\nfriction = 0.2\nlanding_deg = [-60.0, -30.0]\n");
        match scenario(&material) {
            Err(FormatError::Rule(RuleError::Conflict { rule })) => {
                assert_eq!(rule, "materials.rock")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn material_tables_for_both_and_each_direction_are_read() {
        let text = format!(
            "{FRICTION}[materials.rock]\ntakeoff_deg = [30.0, 60.0]\nlanding_deg = [-60.0, -30.0]\n\
             [materials.rock.forward]\nmax_landing_speed = 3\n[materials.rock.reverse]\nfriction = 1.0\n"
        );
        let s = scenario(&text).unwrap();
        let rock = &s.rules.materials[0];
        assert_eq!(rock.name, "rock");
        assert_eq!(rock.both.takeoff_deg, Some([30.0, 60.0]));
        assert_eq!(rock.forward.max_landing_speed, Some(3.0));
        assert_eq!(rock.reverse.friction, Some(1.0));
        // Unknown keys are errors naming the table.
        match scenario(&format!("{FRICTION}[materials.rock]\ncolour = 1\n")) {
            Err(FormatError::Material { name, error }) => {
                assert_eq!(name, "rock");
                assert!(error.message().contains("colour"), "{error}");
            }
            other => panic!("{other:?}"),
        }
        assert!(scenario(&format!("{FRICTION}[materials.rock.reverse]\ncolour = 1\n")).is_err());
    }

    #[test]
    fn a_name_that_is_not_a_plain_file_name_is_refused() {
        for bad in ["../../x", "a/b", "a\\\\b", "..", ".", ""] {
            let text =
                format!("{HEAD}{FRICTION}").replace("name = \"m1\"", &format!("name = \"{bad}\""));
            match parse(&text, Path::new(".")) {
                Err(FormatError::Invalid { field, .. }) => assert_eq!(field, "name", "{bad}"),
                other => panic!("{bad}: {other:?}"),
            }
        }
        assert_eq!(scenario(FRICTION).unwrap().name, "m1");
    }
}
