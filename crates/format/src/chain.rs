//! The chain JSON:
//!
//! ```text
//! {
//!   "gravity": 3.711,                          // m/s^2, > 0
//!   "clearance": 0.05,                         // eps in m, >= 0
//!   "vertices": [[0.0, 0.0], [12.5, 1.2]],     // [x, z] in m, x strictly increasing, >= 2
//!   "segments": [                              // one per consecutive vertex pair
//!     {"forward": {"takeoff_deg": [55, 85], "max_takeoff_speed": 2.5,
//!                  "landing_deg": [-85, -55], "max_landing_speed": 2.5},
//!      "reverse": {...}}                       // optional: absent = no reverse hops there
//!   ],
//!   "start": [0.0, 0.0], "goal": [12.5, 1.2],  // on the chain within 1e-6 m
//!   "points_per_segment": 2                    // optional; absent = automatic
//! }
//! ```
//!
//! A cone is [min, max] in degrees, min <= max, max - min <= 180, taken modulo 360.

use saltus_geom::{
    Chain, ChainError, Cone, ConeError, Direction, HopLimits, LimitField, Point2, SegmentLimits,
};
use serde::{Deserialize, Serialize};

use crate::{FormatError, Problem, from_json};

/// How far the start and goal may lie from the chain, m.
pub const ON_CHAIN_TOLERANCE_M: f64 = 1e-6;

/// One direction's limits, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// Take-off cone [min, max], deg.
    pub takeoff_deg: [f64; 2],
    /// m/s.
    pub max_takeoff_speed: f64,
    /// Landing cone [min, max], deg.
    pub landing_deg: [f64; 2],
    /// m/s.
    pub max_landing_speed: f64,
}

/// One segment's limits, as in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentFile {
    /// Limits of hops toward +x.
    pub forward: LimitsFile,
    /// Limits of hops toward -x; absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reverse: Option<LimitsFile>,
}

/// The chain file, as in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainFile {
    /// m/s^2.
    pub gravity: f64,
    /// eps, m.
    pub clearance: f64,
    /// [x, z], m.
    pub vertices: Vec<[f64; 2]>,
    /// One per consecutive vertex pair.
    pub segments: Vec<SegmentFile>,
    /// [x, z], m.
    pub start: [f64; 2],
    /// [x, z], m.
    pub goal: [f64; 2],
    /// k; absent: automatic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points_per_segment: Option<usize>,
}

/// A valid chain file in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainSpec {
    /// The chain.
    pub chain: Chain,
    /// Start, on the chain.
    pub start: Point2,
    /// Goal, on the chain.
    pub goal: Point2,
    /// k, when the file gives it.
    pub points_per_segment: Option<usize>,
}

fn direction_key(d: Direction) -> &'static str {
    match d {
        Direction::Forward => "forward",
        Direction::Reverse => "reverse",
    }
}

fn cone(deg: [f64; 2], field: impl Fn() -> String) -> Result<Cone, FormatError> {
    Cone::new(deg[0].to_radians(), deg[1].to_radians()).map_err(|e| {
        let problem = match e {
            ConeError::NotFinite => Problem::ConeNotFinite,
            ConeError::MinAboveMax { .. } => Problem::ConeOrder(deg),
            ConeError::TooWide { .. } => Problem::ConeWidth(deg),
        };
        FormatError::invalid(field(), problem)
    })
}

/// The limits of `file`; `at` names its table, for an error only.
fn limits(file: &LimitsFile, at: impl Fn() -> String) -> Result<HopLimits, FormatError> {
    Ok(HopLimits {
        takeoff: cone(file.takeoff_deg, || format!("{}.takeoff_deg", at()))?,
        max_takeoff_speed: file.max_takeoff_speed,
        landing: cone(file.landing_deg, || format!("{}.landing_deg", at()))?,
        max_landing_speed: file.max_landing_speed,
    })
}

/// The field of the chain file that `e` is about.
pub(crate) fn chain_field(e: &ChainError) -> String {
    match e {
        ChainError::Gravity(_) => "gravity".to_owned(),
        ChainError::Clearance(_) => "clearance".to_owned(),
        ChainError::TooFewVertices(_) => "vertices".to_owned(),
        ChainError::VertexNotFinite { index, .. } | ChainError::XNotIncreasing { index, .. } => {
            format!("vertices[{index}]")
        }
        ChainError::SegmentCount { .. } => "segments".to_owned(),
        ChainError::Speed { segment, direction, field, .. } => {
            let key = match field {
                LimitField::MaxTakeoffSpeed => "max_takeoff_speed",
                LimitField::MaxLandingSpeed => "max_landing_speed",
                LimitField::TakeoffCone => "takeoff_deg",
                LimitField::LandingCone => "landing_deg",
            };
            format!("segments[{segment}].{}.{key}", direction_key(*direction))
        }
    }
}

/// What is wrong with [`chain_field`] of `e`.
pub(crate) fn chain_message(e: &ChainError) -> String {
    match e {
        ChainError::Speed { value, .. } => format!("must be a finite number > 0 m/s, got {value}"),
        other => other.to_string(),
    }
}

impl ChainFile {
    /// Validates the file into a [`ChainSpec`].
    ///
    /// # Errors
    /// [`FormatError::Invalid`] naming the first offending field.
    pub fn validate(&self) -> Result<ChainSpec, FormatError> {
        let mut segments = Vec::with_capacity(self.segments.len());
        for (i, s) in self.segments.iter().enumerate() {
            segments.push(SegmentLimits {
                forward: limits(&s.forward, || format!("segments[{i}].forward"))?,
                reverse: s
                    .reverse
                    .as_ref()
                    .map(|r| limits(r, || format!("segments[{i}].reverse")))
                    .transpose()?,
            });
        }
        let vertices = self.vertices.iter().map(|v| Point2::new(v[0], v[1])).collect();
        let chain = Chain::new(self.gravity, self.clearance, vertices, segments)
            .map_err(FormatError::Chain)?;
        let on_chain = |p: [f64; 2], field: &'static str| {
            let point = Point2::new(p[0], p[1]);
            chain
                .locate(point, ON_CHAIN_TOLERANCE_M)
                .map(|_| point)
                .map_err(|error| FormatError::OffChain { field, point: p, error })
        };
        let start = on_chain(self.start, "start")?;
        let goal = on_chain(self.goal, "goal")?;
        Ok(ChainSpec { chain, start, goal, points_per_segment: self.points_per_segment })
    }
}

/// Parses and validates a chain file.
///
/// # Errors
/// [`FormatError`] naming the line and column, or the field, at fault.
pub fn parse(text: &str) -> Result<ChainSpec, FormatError> {
    from_json::<ChainFile>(text)?.validate()
}

/// The most bytes of a chain file [`read`] reads: about 500 000 segments, a quarter of what
/// the planner takes at its least resolution (its limit is 2 000 000 nodes). Parsing holds a
/// few times the file's size, so a larger file is refused before it is read.
pub const MAX_CHAIN_BYTES: u64 = 64 << 20;

/// Why a chain file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read.
    #[error("cannot read the chain file {}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Larger than [`MAX_CHAIN_BYTES`]: refused before it is read.
    #[error(
        "invalid chain file {}: it has {bytes} bytes; at most {MAX_CHAIN_BYTES} are read (about \
         500 000 segments; the planner takes at most 2 000 000 nodes)",
        path.display()
    )]
    TooLarge {
        /// The file.
        path: std::path::PathBuf,
        /// Its size.
        bytes: u64,
    },
    /// Read, but not a valid chain file.
    #[error("invalid chain file {}", path.display())]
    Invalid {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        #[source]
        source: FormatError,
    },
}

/// Reads, parses and validates the chain file at `path`, of at most [`MAX_CHAIN_BYTES`].
///
/// # Errors
/// [`ReadError`] by variant.
pub fn read(path: &std::path::Path) -> Result<ChainSpec, ReadError> {
    let io = |source| ReadError::Io { path: path.to_owned(), source };
    let bytes = std::fs::metadata(path).map_err(io)?.len();
    if bytes > MAX_CHAIN_BYTES {
        return Err(ReadError::TooLarge { path: path.to_owned(), bytes });
    }
    let mut text = String::new();
    let file = std::fs::File::open(path).map_err(io)?;
    std::io::Read::read_to_string(&mut std::io::Read::take(file, MAX_CHAIN_BYTES), &mut text)
        .map_err(io)?;
    parse(&text).map_err(|source| ReadError::Invalid { path: path.to_owned(), source })
}

/// A cone in degrees with its min in (-180, 180], the readable representative.
fn cone_deg(c: &Cone) -> [f64; 2] {
    let mut min = c.min_rad().to_degrees();
    if min > 180.0 {
        min -= 360.0;
    }
    [min, min + c.width_rad().to_degrees()]
}

fn limits_file(l: &HopLimits) -> LimitsFile {
    LimitsFile {
        takeoff_deg: cone_deg(&l.takeoff),
        max_takeoff_speed: l.max_takeoff_speed,
        landing_deg: cone_deg(&l.landing),
        max_landing_speed: l.max_landing_speed,
    }
}

impl ChainFile {
    /// The file as pretty JSON with a final newline.
    ///
    /// # Errors
    /// When serde cannot encode it (a bug).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        crate::pretty_json(self)
    }

    /// The file of a chain with its start, goal and resolution.
    #[must_use]
    pub fn from_chain(
        chain: &Chain,
        start: Point2,
        goal: Point2,
        points_per_segment: Option<usize>,
    ) -> Self {
        Self {
            gravity: chain.gravity(),
            clearance: chain.clearance(),
            vertices: chain.vertices().iter().map(|v| [v.x, v.z]).collect(),
            segments: chain
                .segments()
                .iter()
                .map(|s| SegmentFile {
                    forward: limits_file(&s.forward),
                    reverse: s.reverse.as_ref().map(limits_file),
                })
                .collect(),
            start: [start.x, start.z],
            goal: [goal.x, goal.z],
            points_per_segment,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{
      "gravity": 3.711, "clearance": 0.05,
      "vertices": [[0.0, 0.0], [12.5, 1.2], [20.0, 0.0]],
      "segments": [
        {"forward": {"takeoff_deg": [55, 85], "max_takeoff_speed": 2.5,
                     "landing_deg": [-85, -55], "max_landing_speed": 2.5},
         "reverse": {"takeoff_deg": [95, 130], "max_takeoff_speed": 2.5,
                     "landing_deg": [210, 265], "max_landing_speed": 2.5}},
        {"forward": {"takeoff_deg": [55, 85], "max_takeoff_speed": 2.5,
                     "landing_deg": [-85, -55], "max_landing_speed": 2.5}}
      ],
      "start": [0.0, 0.0], "goal": [20.0, 0.0], "points_per_segment": 2
    }"#;

    fn field_of(text: &str) -> String {
        match parse(text).unwrap_err() {
            FormatError::Invalid { field, .. } => field,
            FormatError::Chain(e) => chain_field(&e),
            FormatError::OffChain { field, .. } => field.to_owned(),
            FormatError::Syntax { path, source } => format!("syntax {path} {source}"),
            other => format!("other {other}"),
        }
    }

    #[test]
    fn a_good_file_round_trips() {
        let spec = parse(GOOD).unwrap();
        assert_eq!(spec.points_per_segment, Some(2));
        let file =
            ChainFile::from_chain(&spec.chain, spec.start, spec.goal, spec.points_per_segment);
        let again = file.validate().unwrap();
        assert_eq!(again.chain.vertices(), spec.chain.vertices());
        let reverse = file.segments[0].reverse.unwrap();
        assert!((reverse.landing_deg[0] - -150.0).abs() < 1e-9, "{reverse:?}");
    }

    #[test]
    fn a_value_of_the_wrong_type_is_named_by_its_path() {
        let of = |text: &str| match parse(text).unwrap_err() {
            FormatError::Syntax { path, .. } => path,
            e => panic!("not a syntax error: {e}"),
        };
        assert_eq!(of(&GOOD.replace("[12.5, 1.2]", "[12.5, \"a\"]")), "vertices[1][1]");
        assert_eq!(
            of(&GOOD.replace("\"max_takeoff_speed\": 2.5,", "\"max_takeoff_speed\": [],")),
            "segments[0].forward.max_takeoff_speed"
        );
    }

    #[test]
    fn bad_cones_are_told_by_problem_and_in_words() {
        let of = |text: &str| match parse(text).unwrap_err() {
            FormatError::Invalid { field, problem } => (field, problem),
            e => panic!("not an invalid value: {e}"),
        };
        let (field, problem) = of(&GOOD.replace("[95, 130]", "[130, 95]"));
        assert_eq!(
            (field.as_str(), &problem),
            ("segments[0].reverse.takeoff_deg", &Problem::ConeOrder([130.0, 95.0]))
        );
        assert_eq!(
            problem.to_string(),
            "cone min 130 deg is above its max 95 deg; expected [min, max]"
        );
        let (field, problem) = of(&GOOD.replace("[-85, -55]", "[-85, 125]"));
        assert_eq!(
            (field.as_str(), &problem),
            ("segments[0].forward.landing_deg", &Problem::ConeWidth([-85.0, 125.0]))
        );
        assert_eq!(
            problem.to_string(),
            "cone [-85, 125] deg is 210 deg wide; a cone spans at most 180 deg"
        );
    }

    #[test]
    fn errors_name_the_field() {
        assert_eq!(
            field_of(&GOOD.replace("[95, 130]", "[130, 95]")),
            "segments[0].reverse.takeoff_deg"
        );
        assert_eq!(field_of(&GOOD.replace("[12.5, 1.2]", "[-1.0, 1.2]")), "vertices[1]");
        assert_eq!(
            field_of(&GOOD.replace("\"start\": [0.0, 0.0]", "\"start\": [0.0, 3.0]")),
            "start"
        );
        assert_eq!(
            field_of(&GOOD.replacen(
                "\"max_landing_speed\": 2.5}}",
                "\"max_landing_speed\": -2.5}}",
                1
            )),
            "segments[0].reverse.max_landing_speed"
        );
        assert_eq!(
            field_of(&GOOD.replace("[-85, -55]", "[-85, 125]")),
            "segments[0].forward.landing_deg"
        );
        let syntax = field_of(&GOOD.replace("3.711", "NaN"));
        assert!(syntax.contains("line 2"), "{syntax}");
        let wrong_type = field_of(&GOOD.replacen(
            "\"max_takeoff_speed\": 2.5",
            "\"max_takeoff_speed\": \"fast\"",
            1,
        ));
        assert!(wrong_type.contains("segments[0].forward.max_takeoff_speed"), "{wrong_type}");
        let unknown = field_of(&GOOD.replace("\"clearance\"", "\"clearence\""));
        assert!(unknown.contains("clearence"), "{unknown}");
    }

    /// Numbers are read as the nearest f64, as the standard library reads them: serde_json's
    /// default (best effort) reads -9.217602628948965 as -9.217602628948963, two ulps off,
    /// and so does this crate built alone without `float_roundtrip`.
    #[test]
    fn numbers_are_read_to_the_nearest_f64() {
        let z = "-9.217602628948965";
        let spec = parse(&GOOD.replace("[12.5, 1.2]", &format!("[12.5, {z}]"))).unwrap();
        let nearest: f64 = z.parse().unwrap();
        assert_eq!(spec.chain.vertices()[1].z.to_bits(), nearest.to_bits());
    }
}
