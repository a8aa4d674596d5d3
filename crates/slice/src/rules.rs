//! The scenario's rules (the `saltus-rules` crate, re-exported) applied to a slice: the chain
//! with each segment's limits.

use saltus_geom::{Chain, Point2};
pub use saltus_rules::*;

use crate::Slice;

/// The chain of `slice` with limits from `rules`, `gravity` (m/s^2) and `clearance` (m).
///
/// # Errors
/// [`RuleError`] for a rule that does not give limits or names an unknown material.
pub fn chain(
    slice: &Slice,
    rules: &Rules,
    material_names: &[String],
    gravity: f64,
    clearance: f64,
) -> Result<Chain, RuleError> {
    for m in &rules.materials {
        if !material_names.contains(&m.name) {
            return Err(RuleError::UnknownMaterial {
                name: m.name.clone(),
                known: if material_names.is_empty() {
                    "none".to_owned()
                } else {
                    material_names.join(", ")
                },
            });
        }
    }
    let mut segments = Vec::with_capacity(slice.materials.len());
    for (i, w) in slice.vertices.windows(2).enumerate() {
        let alpha = (w[1].z - w[0].z).atan2(w[1].x - w[0].x);
        let material =
            slice.materials.get(i).copied().flatten().and_then(|m| material_names.get(m as usize));
        let over = material.and_then(|m| rules.materials.iter().find(|r| &r.name == m));
        segments.push(rules.segment_limits(over, alpha)?);
    }
    let vertices: Vec<Point2> = slice.vertices.clone();
    Ok(Chain::new(gravity, clearance, vertices, segments)?)
}
