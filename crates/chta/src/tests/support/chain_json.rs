//! A chain in saltus's chain JSON (degrees at the boundary), read with serde_json alone so
//! that this crate's tests and benchmark need no saltus-format.

use saltus_geom::{Chain, Cone, HopLimits, Point2, SegmentLimits};

/// The chain, start and goal of a chain file's text.
pub fn parse(text: &str) -> (Chain, Point2, Point2) {
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    let point = |p: &serde_json::Value| Point2::new(num(&p[0]), num(&p[1]));
    let limits = |l: &serde_json::Value| {
        let cone = |c: &serde_json::Value| {
            Cone::new(num(&c[0]).to_radians(), num(&c[1]).to_radians()).unwrap()
        };
        HopLimits {
            takeoff: cone(&l["takeoff_deg"]),
            max_takeoff_speed: num(&l["max_takeoff_speed"]),
            landing: cone(&l["landing_deg"]),
            max_landing_speed: num(&l["max_landing_speed"]),
        }
    };
    let vertices = v["vertices"].as_array().unwrap().iter().map(point).collect();
    let segments = v["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| SegmentLimits {
            forward: limits(&s["forward"]),
            reverse: s.get("reverse").filter(|r| !r.is_null()).map(limits),
        })
        .collect();
    let chain = Chain::new(num(&v["gravity"]), num(&v["clearance"]), vertices, segments).unwrap();
    (chain, point(&v["start"]), point(&v["goal"]))
}
