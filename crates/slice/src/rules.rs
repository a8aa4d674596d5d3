//! Limits from the terrain: each segment's cones and speed bounds from its slope alpha and
//! material, by the scenario's rules.
//!
//! A rule gives cones relative to the slope (take-off [alpha + a, alpha + b], landing
//! [alpha + c, alpha + d], global angles), absolute cones, or a friction coefficient mu (both
//! cones are the surface normal +- atan(mu), pointing out of the surface at take-off and into
//! it at landing), and the two speed bounds. Reverse limits default to the mirror image of the
//! forward ones about the segment's normal (phi -> pi + 2 alpha - phi). A material's rule
//! overrides any key of both directions on the faces of that material.

use std::f64::consts::PI;

use saltus_geom::{Chain, Cone, HopLimits, Point2, SegmentLimits};

use crate::Slice;

/// One rule; every key optional so that rules can be layered (material over direction). Its
/// keys are those of a `[rules.forward]` or `[materials.NAME]` table of a scenario.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSet {
    /// Take-off cone [min, max], deg.
    pub takeoff_deg: Option<[f64; 2]>,
    /// Landing cone [min, max], deg.
    pub landing_deg: Option<[f64; 2]>,
    /// The cones are offsets from the slope alpha.
    pub relative_to_slope: Option<bool>,
    /// Friction coefficient mu, instead of the cones.
    pub friction: Option<f64>,
    /// m/s.
    pub max_takeoff_speed: Option<f64>,
    /// m/s.
    pub max_landing_speed: Option<f64>,
}

impl RuleSet {
    /// The paper's Mars case (Section V-B with ERRATA 8): take-off [alpha + 60, alpha + 90]
    /// deg, landing [alpha - 90, alpha - 60] deg, 10 m/s both.
    #[must_use]
    pub fn paper_mars() -> Self {
        Self {
            takeoff_deg: Some([60.0, 90.0]),
            landing_deg: Some([-90.0, -60.0]),
            relative_to_slope: Some(true),
            friction: None,
            max_takeoff_speed: Some(10.0),
            max_landing_speed: Some(10.0),
        }
    }

    /// A stricter rule: both cones narrowed by `angle_deg` at each end (a friction cone by
    /// that much in its half-angle) and both speed bounds scaled by `1 - speed_share`, so that
    /// plans keep away from the limits. Keys `self` does not set stay unset.
    #[must_use]
    pub fn with_margin(&self, angle_deg: f64, speed_share: f64) -> Self {
        let narrow = |c: Option<[f64; 2]>| c.map(|[lo, hi]| [lo + angle_deg, hi - angle_deg]);
        Self {
            takeoff_deg: narrow(self.takeoff_deg),
            landing_deg: narrow(self.landing_deg),
            relative_to_slope: self.relative_to_slope,
            friction: self.friction.map(|mu| (mu.atan() - angle_deg.to_radians()).max(0.0).tan()),
            max_takeoff_speed: self.max_takeoff_speed.map(|v| v * (1.0 - speed_share)),
            max_landing_speed: self.max_landing_speed.map(|v| v * (1.0 - speed_share)),
        }
    }

    /// `self` with every key `over` sets replaced.
    #[must_use]
    pub fn overlay(&self, over: &Self) -> Self {
        Self {
            takeoff_deg: over.takeoff_deg.or(self.takeoff_deg),
            landing_deg: over.landing_deg.or(self.landing_deg),
            relative_to_slope: over.relative_to_slope.or(self.relative_to_slope),
            friction: over.friction.or(self.friction),
            max_takeoff_speed: over.max_takeoff_speed.or(self.max_takeoff_speed),
            max_landing_speed: over.max_landing_speed.or(self.max_landing_speed),
        }
    }
}

/// The rules of a scenario.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rules {
    /// Hops toward +u.
    pub forward: RuleSet,
    /// Hops toward -u; `None`: the mirror image of `forward`.
    pub reverse: Option<RuleSet>,
    /// Per-material overrides, by material name.
    pub materials: Vec<(String, RuleSet)>,
}

impl Rules {
    /// Every rule, material overrides included, with [`RuleSet::with_margin`].
    #[must_use]
    pub fn with_margin(&self, angle_deg: f64, speed_share: f64) -> Self {
        Self {
            forward: self.forward.with_margin(angle_deg, speed_share),
            reverse: self.reverse.as_ref().map(|r| r.with_margin(angle_deg, speed_share)),
            materials: self
                .materials
                .iter()
                .map(|(n, r)| (n.clone(), r.with_margin(angle_deg, speed_share)))
                .collect(),
        }
    }
}

/// A rule that cannot give limits.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RuleError {
    /// A key is missing.
    #[error("{rule}: `{key}` is missing ({expected})")]
    Missing {
        /// Where, like `rules.forward`.
        rule: String,
        /// The key.
        key: &'static str,
        /// What would do.
        expected: &'static str,
    },
    /// A value is out of range.
    #[error("{rule}.{key}: {message}")]
    Invalid {
        /// Where.
        rule: String,
        /// The key.
        key: &'static str,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A material rule names no material of the terrain.
    #[error("materials.{name}: the terrain has no material `{name}` (it has: {known})")]
    UnknownMaterial {
        /// The name.
        name: String,
        /// The terrain's materials, comma separated.
        known: String,
    },
    /// The chain could not be built.
    #[error("the slice does not make a valid chain: {0}")]
    Chain(String),
}

fn invalid(rule: &str, key: &'static str, message: String) -> RuleError {
    RuleError::Invalid { rule: rule.to_owned(), key, message }
}

fn speed(rule: &str, key: &'static str, v: Option<f64>) -> Result<f64, RuleError> {
    let v =
        v.ok_or(RuleError::Missing { rule: rule.to_owned(), key, expected: "a speed in m/s > 0" })?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(rule, key, format!("must be a finite speed > 0 m/s, got {v}")))
    }
}

fn cone(rule: &str, key: &'static str, deg: [f64; 2], offset_rad: f64) -> Result<Cone, RuleError> {
    if !(deg[0] <= deg[1]) {
        return Err(invalid(
            rule,
            key,
            format!("min {} deg is above max {} deg; expected [min, max]", deg[0], deg[1]),
        ));
    }
    if !(deg[1] - deg[0] <= 180.0) {
        return Err(invalid(
            rule,
            key,
            format!("[{}, {}] deg is wider than 180 deg", deg[0], deg[1]),
        ));
    }
    Cone::new(offset_rad + deg[0].to_radians(), offset_rad + deg[1].to_radians())
        .map_err(|e| invalid(rule, key, e.to_string()))
}

/// Checks `rule` (named `name` in messages) for every key it must have.
///
/// # Errors
/// The first [`RuleError`].
pub fn validate(name: &str, rule: &RuleSet) -> Result<(), RuleError> {
    limits(name, rule, 0.0).map(|_| ())
}

/// The limits `rule` gives on a segment of slope `alpha_rad`, global frame.
///
/// # Errors
/// [`RuleError`] naming `name` and the key.
pub fn limits(name: &str, rule: &RuleSet, alpha_rad: f64) -> Result<HopLimits, RuleError> {
    let max_takeoff_speed = speed(name, "max_takeoff_speed", rule.max_takeoff_speed)?;
    let max_landing_speed = speed(name, "max_landing_speed", rule.max_landing_speed)?;
    let (takeoff, landing) = if let Some(mu) = rule.friction {
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(invalid(
                name,
                "friction",
                format!("must be a finite coefficient >= 0, got {mu}"),
            ));
        }
        let half = mu.atan();
        let normal = alpha_rad + 0.5 * PI;
        let c = |center: f64| {
            Cone::new(center - half, center + half)
                .map_err(|e| invalid(name, "friction", e.to_string()))
        };
        (c(normal)?, c(normal - PI)?)
    } else {
        let missing = |key| RuleError::Missing {
            rule: name.to_owned(),
            key,
            expected: "a cone [min, max] in deg, or `friction`",
        };
        let offset = if rule.relative_to_slope.unwrap_or(false) { alpha_rad } else { 0.0 };
        (
            cone(
                name,
                "takeoff_deg",
                rule.takeoff_deg.ok_or_else(|| missing("takeoff_deg"))?,
                offset,
            )?,
            cone(
                name,
                "landing_deg",
                rule.landing_deg.ok_or_else(|| missing("landing_deg"))?,
                offset,
            )?,
        )
    };
    Ok(HopLimits { takeoff, max_takeoff_speed, landing, max_landing_speed })
}

/// The mirror image of `c` about the normal of a segment of slope `alpha_rad`.
fn reflect(c: &Cone, alpha_rad: f64) -> Cone {
    let axis = PI + 2.0 * alpha_rad;
    Cone::new(axis - c.max_rad(), axis - c.min_rad()).unwrap_or(*c)
}

/// The mirror image of forward limits about the normal of a segment of slope `alpha_rad`.
#[must_use]
pub fn mirror_about_normal(l: &HopLimits, alpha_rad: f64) -> HopLimits {
    HopLimits {
        takeoff: reflect(&l.takeoff, alpha_rad),
        landing: reflect(&l.landing, alpha_rad),
        ..*l
    }
}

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
    for (name, _) in &rules.materials {
        if !material_names.contains(name) {
            return Err(RuleError::UnknownMaterial {
                name: name.clone(),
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
        let over = material.and_then(|m| rules.materials.iter().find(|(n, _)| n == m));
        let (forward_rule, forward_name) = match over {
            Some((n, r)) => (rules.forward.overlay(r), format!("materials.{n} over rules.forward")),
            None => (rules.forward.clone(), "rules.forward".to_owned()),
        };
        let forward = limits(&forward_name, &forward_rule, alpha)?;
        let reverse = match &rules.reverse {
            Some(r) => {
                let rule = over.map_or_else(|| r.clone(), |(_, m)| r.overlay(m));
                limits("rules.reverse", &rule, alpha)?
            }
            None => mirror_about_normal(&forward, alpha),
        };
        segments.push(SegmentLimits { forward, reverse: Some(reverse) });
    }
    let vertices: Vec<Point2> = slice.vertices.clone();
    Chain::new(gravity, clearance, vertices, segments).map_err(|e| RuleError::Chain(e.to_string()))
}
