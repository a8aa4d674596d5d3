//! The file formats of saltus, exactly as other programs read and write them.
//!
//! - [`chain`]: the chain JSON (a polygonal chain with its limits, start and goal), read with
//!   validation that names the offending field, and written back.
//! - [`plan`]: the plan JSON.
//! - [`route`]: the route JSON (a plan through waypoints).
//! - [`batch`]: the record of a sharded batch beside its shard outputs.
//! - [`write_atomically`]: every file saltus writes appears whole or not at all.
//!
//! Angles are degrees in files and radians in memory; the conversion happens here only.
//!
//! ```
//! let text = r#"{
//!   "gravity": 3.711, "clearance": 0.05,
//!   "vertices": [[0.0, 0.0], [76.0, 0.0]],
//!   "segments": [{"forward": {"takeoff_deg": [60, 90], "max_takeoff_speed": 10,
//!                             "landing_deg": [-90, -60], "max_landing_speed": 10}}],
//!   "start": [0.0, 0.0], "goal": [76.0, 0.0]
//! }"#;
//! let spec = saltus_format::chain::parse(text).unwrap();
//! assert_eq!(spec.chain.vertices().len(), 2);
//! let err = saltus_format::chain::parse(&text.replace("3.711", "-1")).unwrap_err();
//! assert!(err.to_string().starts_with("gravity:"));
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used, reason = "a failing test should stop loudly"))]

pub mod batch;
pub mod chain;
pub mod manifest;
pub mod plan;
pub mod route;
pub mod scenario;
pub mod table;

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that does not hold what its format says.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// Not valid JSON, or a value of the wrong type or shape.
    #[error("{}{source}", path_prefix(.path))]
    Syntax {
        /// Where in the document, as a path like `segments[2].forward`; empty at the top.
        path: String,
        /// What the parser said (with line and column).
        source: serde_json::Error,
    },
    /// Well-formed, but a value breaks a rule of the format.
    #[error("{}{problem}", path_prefix(.field))]
    Invalid {
        /// The field, as a path like `segments[2].forward.takeoff_deg`.
        field: String,
        /// What is wrong and what was expected.
        problem: Problem,
    },
    /// The limit rules of a scenario do not give limits (the message names the table).
    #[error(transparent)]
    Rule(#[from] saltus_rules::RuleError),
    /// The file could not be read.
    #[error("{}cannot read it: {error}", path_prefix(.field))]
    Read {
        /// The scenario's path; empty for a manifest (its path comes before the error).
        field: String,
        /// Why.
        error: std::io::Error,
    },
    /// Not valid TOML, or keys and values that do not fit the format (unknown keys, wrong
    /// types), with the line.
    #[error("{}", .0.to_string().trim_end())]
    Toml(Box<toml::de::Error>),
    /// A `[materials.NAME]` table whose keys for both directions are not a rule table.
    #[error("materials.{name}: {}", .error.message())]
    Material {
        /// The material.
        name: String,
        /// What TOML said.
        error: Box<toml::de::Error>,
    },
    /// The scenario a manifest names is not valid.
    #[error("scenario: {}: {error}", .path.display())]
    Scenario {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        error: Box<FormatError>,
    },
    /// The chain of a chain file is not valid.
    #[error("{}{}", path_prefix(&chain::chain_field(.0)), chain::chain_message(.0))]
    Chain(saltus_geom::ChainError),
    /// The start or goal of a chain file is not on its chain.
    #[error("{field}: [{}, {}] is not on the chain: {error}", .point[0], .point[1])]
    OffChain {
        /// `start` or `goal`.
        field: &'static str,
        /// The point, [x, z], m.
        point: [f64; 2],
        /// How far off.
        error: saltus_geom::OffChain,
    },
}

fn path_prefix(path: &str) -> String {
    if path.is_empty() || path == "." { String::new() } else { format!("{path}: ") }
}

/// What is wrong with a value of a file, and what was expected: the part of
/// [`FormatError::Invalid`] after its field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    /// A cone's limits are not finite.
    #[error("cone limits must be finite numbers of degrees")]
    ConeNotFinite,
    /// A cone's min is above its max.
    #[error("cone min {} deg is above its max {} deg; expected [min, max]", .0[0], .0[1])]
    ConeOrder(
        /// [min, max] as given, deg.
        [f64; 2],
    ),
    /// A cone spans more than 180 degrees.
    #[error("cone [{}, {}] deg is {} deg wide; a cone spans at most 180 deg", .0[0], .0[1], .0[1] - .0[0])]
    ConeWidth(
        /// [min, max] as given, deg.
        [f64; 2],
    ),
    /// A batch record of no shards.
    #[error("expected at least 1 shard, got 0")]
    NoShards,
    /// A path that should be absolute is not.
    #[error("expected an absolute path, got {}", .0.display())]
    RelativePath(
        /// The path given.
        PathBuf,
    ),
    /// An id given to two entries.
    #[error("`{0}` is used twice")]
    UsedTwice(
        /// The id.
        String,
    ),
    /// A terrain id that no `[[terrain]]` of the manifest has.
    #[error("names no [[terrain]]: `{0}`")]
    NoSuchTerrain(
        /// The id.
        String,
    ),
    /// A point with a coordinate that is not finite.
    #[error("must be three finite coordinates")]
    NotFinitePoint,
    /// A `[[generate]]` whose count takes the manifest over its most missions.
    #[error(
        "{count} makes {total} missions; a manifest makes at most {max}: split the batch into \
         several manifests"
    )]
    TooManyMissions {
        /// Its count.
        count: usize,
        /// The missions with it.
        total: usize,
        /// The most a manifest makes.
        max: usize,
    },
    /// A `[[generate]]` whose distances are not 0 < min <= max.
    #[error("expected 0 < min_distance <= max_distance, got {min} and {max}")]
    Distances {
        /// min_distance, m.
        min: f64,
        /// max_distance, m.
        max: f64,
    },
    /// A raster's `z_scale` that is not finite or is 0.
    #[error("must be a finite, non-zero number of m per unit, got {0}")]
    ZScale(
        /// As given.
        f64,
    ),
    /// A number that is not finite.
    #[error("must be finite")]
    NotFinite,
    /// A number that is not finite or not above (or at least) 0.
    #[error("must be a finite number {bound}, got {got}")]
    NotPositive {
        /// `"> 0"` or `">= 0"`.
        bound: &'static str,
        /// As given.
        got: f64,
    },
    /// A word that is none of the words the key takes.
    #[error("expected {expected}, got {got:?}")]
    NotOneOf {
        /// The words, as a sentence (`"\"line\" or \"waypoints\""`).
        expected: &'static str,
        /// As given.
        got: String,
    },
    /// A distance outside (0, `max_m`].
    #[error("expected a finite distance in (0, {max_m}] m, got {got}")]
    DistanceRange {
        /// The largest distance taken, m.
        max_m: f64,
        /// As given, m.
        got: f64,
    },
    /// A corridor's widest narrower than its first.
    #[error("{max_m} m is narrower than waypoints.corridor_m ({corridor_m} m)")]
    NarrowerThanCorridor {
        /// `max_corridor_m`, m.
        max_m: f64,
        /// `corridor_m`, m.
        corridor_m: f64,
    },
    /// A count outside [`lo`, `hi`].
    #[error("expected a whole number in [{lo}, {hi}], got {got}")]
    CountRange {
        /// The least taken.
        lo: usize,
        /// The most taken.
        hi: usize,
        /// As given.
        got: usize,
    },
    /// A count of 0 where at least 1 is needed.
    #[error("expected a whole number >= 1")]
    AtLeastOne,
    /// Not a UTC time of the form of `example`.
    #[error("expected a UTC time like {example:?} (from 1970 on), got {got:?}")]
    Epoch {
        /// A time of the right form.
        example: &'static str,
        /// As given.
        got: String,
    },
    /// A name that cannot name a folder of `out/`.
    #[error(
        "{0:?} is not a plain file name (it names the output folder out/<name>/): expected a \
         non-empty name without `/`, `\\` or control characters, other than `.` and `..`"
    )]
    NotPlainName(
        /// As given.
        String,
    ),
    /// A point with a coordinate that is not finite, in metres.
    #[error("must be three finite coordinates [x, y, z] in m")]
    NotFiniteXyz,
    /// Gravity outside what the planner handles.
    #[error("{got} m/s^2 is outside [{min}, {max}] m/s^2 (a 100 m asteroid pulls about 1e-5)")]
    GravityRange {
        /// As given, m/s^2.
        got: f64,
        /// The least taken, m/s^2.
        min: f64,
        /// The most taken, m/s^2.
        max: f64,
    },
    /// A probability outside (0, 1).
    #[error("{0} is not a probability in (0, 1)")]
    NotProbability(
        /// As given.
        f64,
    ),
    /// `objective = "safest"` beside `min_success`.
    #[error(
        "\"safest\" with min_success: expected one of the two (min_success asks for the fewest \
         hops that reach it)"
    )]
    SafestWithMinSuccess,
    /// An objective saltus does not know.
    #[error("unknown objective {0:?}; expected \"fewest_hops\" or \"safest\"")]
    UnknownObjective(
        /// As given.
        String,
    ),
    /// A value outside its range, with what was expected.
    #[error("expected {0}")]
    Expected(
        /// What was expected, as a phrase.
        &'static str,
    ),
    /// Any other rule, in words (TOML's own messages for keys given beside a file).
    #[error("{0}")]
    Other(
        /// What is wrong and what was expected.
        String,
    ),
}

impl FormatError {
    /// A [`FormatError::Invalid`] of `field` for `problem`.
    pub(crate) fn invalid(field: impl Into<String>, problem: impl Into<Problem>) -> Self {
        Self::Invalid { field: field.into(), problem: problem.into() }
    }
}

impl From<String> for Problem {
    fn from(message: String) -> Self {
        Self::Other(message)
    }
}

impl From<&str> for Problem {
    fn from(message: &str) -> Self {
        Self::Other(message.to_owned())
    }
}

/// `value` as pretty JSON with a final newline, the way saltus writes every JSON file.
///
/// # Errors
/// When serde cannot encode it (a bug: saltus's files are plain data).
pub fn pretty_json(value: &impl serde::Serialize) -> Result<String, serde_json::Error> {
    let mut s = serde_json::to_string_pretty(value)?;
    s.push('\n');
    Ok(s)
}

/// Parses JSON into `T`, naming the path of a value that does not fit.
///
/// # Errors
/// [`FormatError::Syntax`].
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, FormatError> {
    from_json_at(text).map_err(|(path, source)| FormatError::Syntax { path, source })
}

/// Parses JSON into `T`.
///
/// # Errors
/// The path of the value that does not fit, like `status` or `segments[2].forward` (empty
/// at the top), and what the parser said.
pub fn from_json_at<T: serde::de::DeserializeOwned>(
    text: &str,
) -> Result<T, (String, serde_json::Error)> {
    // Tracking the path costs a tenth of reading a large chain: it is tracked only to name the
    // place of an error, in a second pass over the text, which fails where the first did.
    if let Ok(value) = T::deserialize(&mut serde_json::Deserializer::from_str(text)) {
        return Ok(value);
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| (e.path().to_string(), e.into_inner()))
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so
/// that readers see the whole file or none; an error leaves no partial file behind.
///
/// # Errors
/// The I/O error.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        // Best effort: the temporary may not exist if creating it failed.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
