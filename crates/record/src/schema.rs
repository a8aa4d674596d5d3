//! JSON Schema, built from small parts: Foxglove's well-known schemas and saltus's own, every
//! property required, as Foxglove marks them.

use serde_json::{Map, Value, json};

/// An object titled `title` whose properties are all required.
pub(crate) fn object(title: &str, description: &str, properties: &[(&str, Value)]) -> Value {
    let props: Map<String, Value> =
        properties.iter().map(|(k, v)| ((*k).to_owned(), v.clone())).collect();
    let required: Vec<&str> = properties.iter().map(|(k, _)| *k).collect();
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required,
    })
}

/// Adds `description` to a property schema.
pub(crate) fn describe(mut schema: Value, description: &str) -> Value {
    if let Value::Object(m) = &mut schema {
        m.insert("description".to_owned(), Value::from(description));
    }
    schema
}

pub(crate) fn number() -> Value {
    json!({"type": "number"})
}

pub(crate) fn nonnegative_integer() -> Value {
    json!({"type": "integer", "minimum": 0})
}

pub(crate) fn string() -> Value {
    json!({"type": "string"})
}

pub(crate) fn boolean() -> Value {
    json!({"type": "boolean"})
}

pub(crate) fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

/// `schema` or null.
pub(crate) fn nullable(schema: &Value) -> Value {
    json!({"oneOf": [schema, {"type": "null"}]})
}

/// An enumeration of integer constants.
pub(crate) fn constants(title: &str, values: &[(&str, u8)]) -> Value {
    let one_of: Vec<Value> =
        values.iter().map(|(name, v)| json!({"title": name, "const": v})).collect();
    json!({"title": title, "oneOf": one_of})
}

/// Foxglove's well-known schemas (<https://docs.foxglove.dev/docs/visualization/message-schemas>).
pub(crate) mod foxglove {
    use serde_json::{Value, json};

    use super::{array, boolean, constants, describe, nonnegative_integer, number, object, string};

    pub(crate) fn time() -> Value {
        json!({
            "type": "object",
            "title": "time",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
            },
            "required": ["sec", "nsec"],
        })
    }

    pub(crate) fn duration() -> Value {
        json!({
            "type": "object",
            "title": "duration",
            "properties": {
                "sec": {"type": "integer"},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
            },
            "required": ["sec", "nsec"],
        })
    }

    fn xyz(title: &str, description: &str) -> Value {
        object(title, description, &[("x", number()), ("y", number()), ("z", number())])
    }

    pub(crate) fn vector3() -> Value {
        xyz("foxglove.Vector3", "A vector in 3D space that represents a direction only")
    }

    fn point3() -> Value {
        xyz("foxglove.Point3", "A point representing a position in 3D space")
    }

    pub(crate) fn quaternion() -> Value {
        object(
            "foxglove.Quaternion",
            "A quaternion representing a rotation in 3D space",
            &[("x", number()), ("y", number()), ("z", number()), ("w", number())],
        )
    }

    fn pose() -> Value {
        object(
            "foxglove.Pose",
            "A position and orientation for an object or reference frame in 3D space",
            &[("position", vector3()), ("orientation", quaternion())],
        )
    }

    fn color() -> Value {
        object(
            "foxglove.Color",
            "A color in RGBA format",
            &[("r", number()), ("g", number()), ("b", number()), ("a", number())],
        )
    }

    fn arrow() -> Value {
        object(
            "foxglove.ArrowPrimitive",
            "A primitive representing an arrow",
            &[
                ("pose", pose()),
                ("shaft_length", number()),
                ("shaft_diameter", number()),
                ("head_length", number()),
                ("head_diameter", number()),
                ("color", color()),
            ],
        )
    }

    fn cube() -> Value {
        object(
            "foxglove.CubePrimitive",
            "A primitive representing a cube or rectangular prism",
            &[("pose", pose()), ("size", vector3()), ("color", color())],
        )
    }

    fn sphere() -> Value {
        object(
            "foxglove.SpherePrimitive",
            "A primitive representing a sphere or ellipsoid",
            &[("pose", pose()), ("size", vector3()), ("color", color())],
        )
    }

    fn cylinder() -> Value {
        object(
            "foxglove.CylinderPrimitive",
            "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
            &[
                ("pose", pose()),
                ("size", vector3()),
                ("bottom_scale", number()),
                ("top_scale", number()),
                ("color", color()),
            ],
        )
    }

    fn line() -> Value {
        object(
            "foxglove.LinePrimitive",
            "A primitive representing a series of points connected by lines",
            &[
                (
                    "type",
                    constants(
                        "foxglove.LineType",
                        &[("LINE_STRIP", 0), ("LINE_LOOP", 1), ("LINE_LIST", 2)],
                    ),
                ),
                ("pose", pose()),
                ("thickness", number()),
                ("scale_invariant", boolean()),
                ("points", array(point3())),
                ("color", color()),
                ("colors", array(color())),
                ("indices", array(nonnegative_integer())),
            ],
        )
    }

    fn triangles() -> Value {
        object(
            "foxglove.TriangleListPrimitive",
            "A primitive representing a set of triangles or a surface tiled by triangles",
            &[
                ("pose", pose()),
                ("points", array(point3())),
                ("color", color()),
                ("colors", array(color())),
                ("indices", array(nonnegative_integer())),
            ],
        )
    }

    fn text() -> Value {
        object(
            "foxglove.TextPrimitive",
            "A primitive representing a text label",
            &[
                ("pose", pose()),
                ("billboard", boolean()),
                ("font_size", number()),
                ("scale_invariant", boolean()),
                ("color", color()),
                ("text", string()),
            ],
        )
    }

    fn model() -> Value {
        object(
            "foxglove.ModelPrimitive",
            "A primitive representing a 3D model file loaded from an external URL or embedded data",
            &[
                ("pose", pose()),
                ("scale", vector3()),
                ("color", color()),
                ("override_color", boolean()),
                ("url", string()),
                ("media_type", string()),
                ("data", json!({"type": "string", "contentEncoding": "base64"})),
            ],
        )
    }

    fn key_value() -> Value {
        object(
            "foxglove.KeyValuePair",
            "A key with its associated value",
            &[("key", string()), ("value", string())],
        )
    }

    fn entity() -> Value {
        object(
            "foxglove.SceneEntity",
            "A visual element in a 3D scene. An entity may be composed of multiple primitives \
             which all share the same frame of reference.",
            &[
                ("timestamp", time()),
                ("frame_id", string()),
                ("id", string()),
                ("lifetime", duration()),
                ("frame_locked", boolean()),
                ("metadata", array(key_value())),
                ("arrows", array(arrow())),
                ("cubes", array(cube())),
                ("spheres", array(sphere())),
                ("cylinders", array(cylinder())),
                ("lines", array(line())),
                ("triangles", array(triangles())),
                ("texts", array(text())),
                ("models", array(model())),
            ],
        )
    }

    fn deletion() -> Value {
        object(
            "foxglove.SceneEntityDeletion",
            "Command to remove previously published entities",
            &[
                ("timestamp", time()),
                (
                    "type",
                    constants(
                        "foxglove.SceneEntityDeletionType",
                        &[("MATCHING_ID", 0), ("ALL", 1)],
                    ),
                ),
                ("id", string()),
            ],
        )
    }

    /// `foxglove.SceneUpdate`.
    pub(crate) fn scene_update() -> Value {
        object(
            "foxglove.SceneUpdate",
            "An update to the entities displayed in a 3D scene",
            &[("deletions", array(deletion())), ("entities", array(entity()))],
        )
    }

    /// `foxglove.FrameTransform`.
    pub(crate) fn frame_transform() -> Value {
        object(
            "foxglove.FrameTransform",
            "A transform between two reference frames in 3D space",
            &[
                ("timestamp", describe(time(), "Timestamp of transform")),
                ("parent_frame_id", string()),
                ("child_frame_id", string()),
                ("translation", vector3()),
                ("rotation", quaternion()),
            ],
        )
    }
}
