//! Foxglove's well-known messages, as JSON: only what saltus publishes, every field present.

use serde::Serialize;

/// A time since the start of the replay.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub(crate) struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    pub(crate) fn from_ns(ns: u64) -> Self {
        Self {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A duration; zero keeps an entity until it is replaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub(crate) struct Duration {
    pub sec: i32,
    pub nsec: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<nalgebra::Point3<f64>> for Vector3 {
    fn from(p: nalgebra::Point3<f64>) -> Self {
        Self { x: p.x, y: p.y, z: p.z }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

pub(crate) const IDENTITY: Quaternion = Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    pub(crate) fn at(p: nalgebra::Point3<f64>) -> Self {
        Self { position: p.into(), orientation: IDENTITY }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl From<[u8; 4]> for Color {
    fn from(c: [u8; 4]) -> Self {
        let f = |v: u8| f64::from(v) / 255.0;
        Self { r: f(c[0]), g: f(c[1]), b: f(c[2]), a: f(c[3]) }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct KeyValuePair {
    pub key: String,
    pub value: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct SpherePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

/// `foxglove.LineType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LineType {
    Strip,
    List,
}

impl Serialize for LineType {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(match self {
            Self::Strip => 0,
            Self::List => 2,
        })
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct LinePrimitive {
    #[serde(rename = "type")]
    pub kind: LineType,
    pub pose: Pose,
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

impl LinePrimitive {
    pub(crate) fn new(
        kind: LineType,
        points: Vec<Vector3>,
        color: [u8; 4],
        thickness: f64,
    ) -> Self {
        Self {
            kind,
            pose: Pose::at(nalgebra::Point3::origin()),
            thickness,
            scale_invariant: false,
            points,
            color: color.into(),
            colors: Vec::new(),
            indices: Vec::new(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct TriangleListPrimitive {
    pub pose: Pose,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

/// An always-empty primitive list: saltus draws no arrows, cubes, cylinders, texts or models,
/// but every entity carries the arrays.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Unused;

impl Serialize for Unused {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq as _;
        s.serialize_seq(Some(0))?.end()
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: Unused,
    pub cubes: Unused,
    pub spheres: Vec<SpherePrimitive>,
    pub cylinders: Unused,
    pub lines: Vec<LinePrimitive>,
    pub triangles: Vec<TriangleListPrimitive>,
    pub texts: Unused,
    pub models: Unused,
}

impl SceneEntity {
    /// An empty entity `id` in `frame_id`, kept until replaced.
    pub(crate) fn new(timestamp: Time, frame_id: &str, id: &str) -> Self {
        Self {
            timestamp,
            frame_id: frame_id.to_owned(),
            id: id.to_owned(),
            lifetime: Duration { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Unused,
            cubes: Unused,
            spheres: Vec::new(),
            cylinders: Unused,
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Unused,
            models: Unused,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct SceneUpdate {
    pub deletions: Unused,
    pub entities: Vec<SceneEntity>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct FrameTransform {
    pub timestamp: Time,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}
