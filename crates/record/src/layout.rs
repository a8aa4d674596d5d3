//! A Foxglove layout for the MCAP file: a 3-D panel in frame `mission` aimed at the corridor,
//! a plot of the open-loop landing errors, the hop messages.

use serde_json::{Value, json};

use crate::mcap_file::MISSION_FRAME;
use crate::scene::Scene;

/// The layout as Foxglove's "Import layout" reads it (`configById`, `layout`...).
pub(crate) fn foxglove(scene: &Scene) -> Value {
    let [s, g] = scene.ends;
    let mid = [0, 1, 2].map(|k| 0.5 * (s[k] + g[k]));
    // The heading of s-g, so that the camera looks along the corridor from its side.
    let heading_deg = (g[1] - s[1]).atan2(g[0] - s[0]).to_degrees();
    let errors: Vec<Value> = ["min", "q1", "median", "q3", "max"]
        .iter()
        .map(|stat| {
            json!({
                "value": format!("/saltus/montecarlo/hop.error_m.{stat}"),
                "label": format!("landing error {stat}, m"),
                "enabled": true,
                "timestampMethod": "receiveTime",
            })
        })
        .collect();
    json!({
        "configById": {
            "3D!mission": {
                "followTf": MISSION_FRAME,
                "followMode": "follow-none",
                "cameraState": {
                    "perspective": true,
                    "distance": 1.3 * scene.length_m,
                    "phi": 55.0,
                    "thetaOffset": heading_deg - 90.0,
                    "target": [0.0, 0.0, 0.0],
                    "targetOffset": mid,
                    "targetOrientation": [0.0, 0.0, 0.0, 1.0],
                    "fovy": 45.0,
                    "near": 0.01 * scene.length_m,
                    "far": 50.0 * scene.length_m,
                },
                "scene": { "enableStats": false },
                "topics": { "/scene": { "visible": true } },
                "transforms": {},
                "layers": {},
                "publish": { "type": "point" },
            },
            "Plot!landing-errors": {
                // The panel's title, under the key the app keeps every panel's title in (a
                // Plot's own `title` is the form of old, which the SDK's PlotConfig lacks).
                "foxglovePanelTitle": "open-loop landing error per hop, m",
                "paths": errors,
                "showLegend": true,
                "legendDisplay": "floating",
                "showXAxisLabels": true,
                "showYAxisLabels": true,
                "isSynced": true,
                "xAxisVal": "timestamp",
            },
            "RawMessages!hops": {
                "topicPath": "/saltus/hop",
                "diffEnabled": false,
                "diffMethod": "custom",
                "diffTopicPath": "",
                "showFullMessageForDiff": false,
            },
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1.0 },
        "layout": {
            "direction": "row",
            "first": "3D!mission",
            "second": {
                "direction": "column",
                "first": "Plot!landing-errors",
                "second": "RawMessages!hops",
                "splitPercentage": 50,
            },
            "splitPercentage": 62,
        },
    })
}
