//! Limits from the terrain: each segment's cones and speed bounds from its slope alpha and
//! material, by the scenario's rules.
//!
//! A rule gives cones relative to the slope (take-off [alpha + a, alpha + b], landing
//! [alpha + c, alpha + d], global angles), absolute cones, or a friction coefficient mu (both
//! cones are the surface normal +- atan(mu), pointing out of the surface at take-off and into
//! it at landing), and the two speed bounds. Reverse limits default to the mirror image of the
//! forward ones about the segment's normal (phi -> pi + 2 alpha - phi). A material's rules
//! override keys on the faces of that material ([`Rules::segment_limits`] says in which
//! order); a table that sets cones replaces the friction under it and one that sets friction
//! replaces the cones under it ([`RuleSet::overlay`]); one table with both is an error.
//!
//! This crate is the rule language only (the scenario's `[rules]` tables, serde, and the limits
//! they give a segment of slope alpha); `saltus_slice::rules::chain` applies it to a slice.

use std::borrow::Cow;
use std::f64::consts::PI;

use saltus_geom::{Cone, HopLimits, SegmentLimits};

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

    /// Whether the rule sets a key of the cones given as angles (`takeoff_deg`,
    /// `landing_deg`, `relative_to_slope`).
    #[must_use]
    pub fn sets_cones(&self) -> bool {
        self.takeoff_deg.is_some() || self.landing_deg.is_some() || self.relative_to_slope.is_some()
    }

    /// Whether the rule sets no key at all.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// Checks one table of a scenario (named `name`) on its own: it gives its cones one way,
    /// by `friction` or by angles, not both.
    ///
    /// # Errors
    /// [`RuleError::Conflict`] naming the table.
    pub fn check_table(&self, name: &str) -> Result<(), RuleError> {
        if self.friction.is_some() && self.sets_cones() {
            Err(RuleError::Conflict { rule: name.to_owned() })
        } else {
            Ok(())
        }
    }

    /// A stricter rule: both cones narrowed by `angle_deg` at each end (a friction cone by
    /// that much in its half-angle) and both speed bounds scaled by `1 - speed_share`, so that
    /// plans keep away from the limits. Keys `self` does not set stay unset.
    ///
    /// # Errors
    /// [`RuleError::Margin`], naming `name` and the key, when a cone is narrower than twice
    /// `angle_deg` (nothing of it would be left).
    pub fn with_margin(
        &self,
        name: &str,
        angle_deg: f64,
        speed_share: f64,
    ) -> Result<Self, RuleError> {
        let too_wide = |key: &'static str, width_deg: f64| RuleError::Margin {
            rule: name.to_owned(),
            key,
            margin_deg: angle_deg,
            width_deg,
        };
        let narrow = |key: &'static str, c: Option<[f64; 2]>| match c {
            Some([lo, hi]) if !(hi - lo >= 2.0 * angle_deg) => Err(too_wide(key, hi - lo)),
            c => Ok(c.map(|[lo, hi]| [lo + angle_deg, hi - angle_deg])),
        };
        let friction = match self.friction {
            Some(mu) if !(mu.atan().to_degrees() >= angle_deg) => {
                return Err(too_wide("friction", 2.0 * mu.atan().to_degrees()));
            }
            f => f.map(|mu| (mu.atan() - angle_deg.to_radians()).tan()),
        };
        Ok(Self {
            takeoff_deg: narrow("takeoff_deg", self.takeoff_deg)?,
            landing_deg: narrow("landing_deg", self.landing_deg)?,
            relative_to_slope: self.relative_to_slope,
            friction,
            max_takeoff_speed: self.max_takeoff_speed.map(|v| v * (1.0 - speed_share)),
            max_landing_speed: self.max_landing_speed.map(|v| v * (1.0 - speed_share)),
        })
    }

    /// `self` under `over`: the speed bounds `over` sets replace those of `self`, and so do
    /// its cones, as a whole kind: when `over` sets `friction`, the angle keys of `self` are
    /// dropped; when it sets any angle key (`takeoff_deg`, `landing_deg`,
    /// `relative_to_slope`), the `friction` of `self` is dropped and its other angle keys are
    /// kept.
    #[must_use]
    pub fn overlay(&self, over: &Self) -> Self {
        let (takeoff_deg, landing_deg, relative_to_slope, friction) = if over.friction.is_some() {
            (over.takeoff_deg, over.landing_deg, over.relative_to_slope, over.friction)
        } else if over.sets_cones() {
            (
                over.takeoff_deg.or(self.takeoff_deg),
                over.landing_deg.or(self.landing_deg),
                over.relative_to_slope.or(self.relative_to_slope),
                None,
            )
        } else {
            (self.takeoff_deg, self.landing_deg, self.relative_to_slope, self.friction)
        };
        Self {
            takeoff_deg,
            landing_deg,
            relative_to_slope,
            friction,
            max_takeoff_speed: over.max_takeoff_speed.or(self.max_takeoff_speed),
            max_landing_speed: over.max_landing_speed.or(self.max_landing_speed),
        }
    }
}

/// The overrides of one material: `[materials.NAME]` for both directions, then
/// `[materials.NAME.forward]` and `[materials.NAME.reverse]` for one direction each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialRules {
    /// The material's name in the terrain.
    pub name: String,
    /// `[materials.NAME]`: both directions.
    pub both: RuleSet,
    /// `[materials.NAME.forward]`: hops toward +u, over `both`.
    pub forward: RuleSet,
    /// `[materials.NAME.reverse]`: hops toward -u, over `both`.
    pub reverse: RuleSet,
}

impl MaterialRules {
    /// Overrides of both directions only.
    #[must_use]
    pub fn both(name: impl Into<String>, both: RuleSet) -> Self {
        Self { name: name.into(), both, ..Self::default() }
    }

    fn with_margin(&self, angle_deg: f64, speed_share: f64) -> Result<Self, RuleError> {
        let n = &self.name;
        Ok(Self {
            name: n.clone(),
            both: self.both.with_margin(&format!("materials.{n}"), angle_deg, speed_share)?,
            forward: self.forward.with_margin(
                &format!("materials.{n}.forward"),
                angle_deg,
                speed_share,
            )?,
            reverse: self.reverse.with_margin(
                &format!("materials.{n}.reverse"),
                angle_deg,
                speed_share,
            )?,
        })
    }
}

/// The rules of a scenario.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rules {
    /// Hops toward +u.
    pub forward: RuleSet,
    /// Hops toward -u; `None`: the mirror image of `forward`.
    pub reverse: Option<RuleSet>,
    /// Per-material overrides.
    pub materials: Vec<MaterialRules>,
}

/// `base` with the non-empty `layers` over it, in order, and the name of the result, like
/// `materials.rock over rules.forward`.
fn layered<'a>(
    base: (&'a str, &RuleSet),
    layers: &[(String, &RuleSet)],
) -> (Cow<'a, str>, RuleSet) {
    let (mut name, mut rule) = (Cow::Borrowed(base.0), base.1.clone());
    for (n, r) in layers.iter().filter(|(_, r)| !r.is_empty()) {
        name = Cow::Owned(format!("{n} over {name}"));
        rule = rule.overlay(r);
    }
    (name, rule)
}

impl Rules {
    /// Every rule, material overrides included, with [`RuleSet::with_margin`].
    ///
    /// # Errors
    /// [`RuleError::Margin`] naming the first table whose cone the margin would empty.
    pub fn with_margin(&self, angle_deg: f64, speed_share: f64) -> Result<Self, RuleError> {
        Ok(Self {
            forward: self.forward.with_margin("rules.forward", angle_deg, speed_share)?,
            reverse: self
                .reverse
                .as_ref()
                .map(|r| r.with_margin("rules.reverse", angle_deg, speed_share))
                .transpose()?,
            materials: self
                .materials
                .iter()
                .map(|m| m.with_margin(angle_deg, speed_share))
                .collect::<Result<_, _>>()?,
        })
    }

    /// Checks every table on its own ([`RuleSet::check_table`]) and the limits of every
    /// combination: without a material and on each material's faces, both directions.
    ///
    /// # Errors
    /// The first [`RuleError`].
    pub fn validate(&self) -> Result<(), RuleError> {
        self.forward.check_table("rules.forward")?;
        if let Some(r) = &self.reverse {
            r.check_table("rules.reverse")?;
        }
        for m in &self.materials {
            let n = &m.name;
            m.both.check_table(&format!("materials.{n}"))?;
            m.forward.check_table(&format!("materials.{n}.forward"))?;
            m.reverse.check_table(&format!("materials.{n}.reverse"))?;
        }
        self.segment_limits(None, 0.0)?;
        for m in &self.materials {
            self.segment_limits(Some(m), 0.0)?;
        }
        Ok(())
    }

    /// The largest take-off and landing speeds, m/s, any segment may have under these rules:
    /// the bounds of both directions, without a material and on each material's faces (the
    /// speeds do not depend on the slope). What bounds the reach of every hop on a terrain.
    ///
    /// # Errors
    /// The first [`RuleError`] of [`Rules::segment_limits`].
    pub fn fastest_m_s(&self) -> Result<(f64, f64), RuleError> {
        let mut fastest = (0.0_f64, 0.0_f64);
        let materials = std::iter::once(None).chain(self.materials.iter().map(Some));
        for m in materials {
            let l = self.segment_limits(m, 0.0)?;
            for h in std::iter::once(&l.forward).chain(l.reverse.as_ref()) {
                fastest = (fastest.0.max(h.max_takeoff_speed), fastest.1.max(h.max_landing_speed));
            }
        }
        Ok(fastest)
    }

    /// The limits on a segment of slope `alpha_rad` whose faces are of the material with
    /// overrides `material` (`None`: none).
    ///
    /// Forward: `rules.forward`, then `[materials.NAME]`, then `[materials.NAME.forward]`
    /// over it ([`RuleSet::overlay`]). Reverse with `rules.reverse`: the same with it and
    /// `[materials.NAME.reverse]`. Reverse without it: the mirror image about the segment's
    /// normal of the limits of `rules.forward` and `[materials.NAME]` (not of the
    /// forward-only table), then each key `[materials.NAME.reverse]` sets replaces its part
    /// of them (its `relative_to_slope` applies to its own cones only).
    ///
    /// # Errors
    /// [`RuleError`] naming the tables.
    pub fn segment_limits(
        &self,
        material: Option<&MaterialRules>,
        alpha_rad: f64,
    ) -> Result<SegmentLimits, RuleError> {
        let layers = |dir: &str| match material {
            Some(m) => vec![
                (format!("materials.{}", m.name), &m.both),
                (
                    format!("materials.{}.{dir}", m.name),
                    if dir == "forward" { &m.forward } else { &m.reverse },
                ),
            ],
            None => Vec::new(),
        };
        let (name, rule) = layered(("rules.forward", &self.forward), &layers("forward"));
        let forward = limits(&name, &rule, alpha_rad)?;
        let reverse = match &self.reverse {
            Some(r) => {
                let (name, rule) = layered(("rules.reverse", r), &layers("reverse"));
                limits(&name, &rule, alpha_rad)?
            }
            None => {
                // The mirror image of the limits for both directions: without the material's
                // forward-only table.
                let mut both = layers("forward");
                both.truncate(1);
                let (name, rule) = layered(("rules.forward", &self.forward), &both);
                let mirrored = mirror_about_normal(&limits(&name, &rule, alpha_rad)?, alpha_rad);
                match material.filter(|m| !m.reverse.is_empty()) {
                    Some(m) => replace(
                        &mirrored,
                        &format!("materials.{}.reverse", m.name),
                        &m.reverse,
                        alpha_rad,
                    )?,
                    None => mirrored,
                }
            }
        };
        Ok(SegmentLimits { forward, reverse: Some(reverse) })
    }
}

/// `l` with each part `over` sets replaced (a segment of slope `alpha_rad`).
fn replace(
    l: &HopLimits,
    name: &str,
    over: &RuleSet,
    alpha_rad: f64,
) -> Result<HopLimits, RuleError> {
    over.check_table(name)?;
    let speed_or = |key, v: Option<f64>, old: f64| v.map_or(Ok(old), |v| speed(name, key, Some(v)));
    let (takeoff, landing) = if let Some(mu) = over.friction {
        friction_cones(name, mu, alpha_rad)?
    } else {
        if over.relative_to_slope.is_some()
            && over.takeoff_deg.is_none()
            && over.landing_deg.is_none()
        {
            return Err(invalid(name, "relative_to_slope", Problem::NothingRelative));
        }
        let offset = if over.relative_to_slope.unwrap_or(false) { alpha_rad } else { 0.0 };
        let one = |key, deg: Option<[f64; 2]>, old: Cone| {
            deg.map_or(Ok(old), |d| cone(name, key, d, offset))
        };
        (
            one("takeoff_deg", over.takeoff_deg, l.takeoff)?,
            one("landing_deg", over.landing_deg, l.landing)?,
        )
    };
    Ok(HopLimits {
        takeoff,
        max_takeoff_speed: speed_or(
            "max_takeoff_speed",
            over.max_takeoff_speed,
            l.max_takeoff_speed,
        )?,
        landing,
        max_landing_speed: speed_or(
            "max_landing_speed",
            over.max_landing_speed,
            l.max_landing_speed,
        )?,
    })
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
    #[error("{rule}.{key}: {problem}")]
    Invalid {
        /// Where.
        rule: String,
        /// The key.
        key: &'static str,
        /// What is wrong and what was expected.
        problem: Problem,
    },
    /// A material rule names no material of the terrain.
    #[error("materials.{name}: the terrain has no material `{name}` (it has: {known})")]
    UnknownMaterial {
        /// The name.
        name: String,
        /// The terrain's materials, comma separated.
        known: String,
    },
    /// One table sets both `friction` and cone angles.
    #[error(
        "{rule}: sets both `friction` and cone angles (`takeoff_deg`, `landing_deg`, \
         `relative_to_slope`); a table gives its cones one way: by friction or by angles"
    )]
    Conflict {
        /// The table, like `materials.rock`.
        rule: String,
    },
    /// A robust margin leaves nothing of a cone.
    #[error(
        "{rule}.{key}: a margin of {margin_deg} deg at each end leaves nothing of a cone \
         {width_deg} deg wide (the margin must be at most half the width)"
    )]
    Margin {
        /// The table.
        rule: String,
        /// `takeoff_deg`, `landing_deg` or `friction`.
        key: &'static str,
        /// The margin, deg.
        margin_deg: f64,
        /// The cone's width, deg.
        width_deg: f64,
    },
    /// The chain could not be built.
    #[error("the slice does not make a valid chain: {0}")]
    Chain(#[from] saltus_geom::ChainError),
}

/// What is wrong with the value of a key ([`RuleError::Invalid`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    /// `relative_to_slope` in a table that sets no cone of its own.
    #[error("applies to this table's own `takeoff_deg` or `landing_deg`, and it sets neither")]
    NothingRelative,
    /// A speed bound that is not finite and > 0, m/s.
    #[error("must be a finite speed > 0 m/s, got {0}")]
    Speed(f64),
    /// A cone [min, max] whose min is above its max, deg.
    #[error("min {} deg is above max {} deg; expected [min, max]", .0[0], .0[1])]
    ConeOrder([f64; 2]),
    /// A cone [min, max] wider than 180 deg, deg.
    #[error("[{}, {}] deg is wider than 180 deg", .0[0], .0[1])]
    ConeWidth([f64; 2]),
    /// A cone the geometry refuses.
    #[error("{0}")]
    Cone(saltus_geom::ConeError),
    /// A friction coefficient that is not finite and >= 0.
    #[error("must be a finite coefficient >= 0, got {0}")]
    Friction(f64),
}

fn invalid(rule: &str, key: &'static str, problem: Problem) -> RuleError {
    RuleError::Invalid { rule: rule.to_owned(), key, problem }
}

fn speed(rule: &str, key: &'static str, v: Option<f64>) -> Result<f64, RuleError> {
    let v = v.ok_or_else(|| RuleError::Missing {
        rule: rule.to_owned(),
        key,
        expected: "a speed in m/s > 0",
    })?;
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(invalid(rule, key, Problem::Speed(v))) }
}

fn cone(rule: &str, key: &'static str, deg: [f64; 2], offset_rad: f64) -> Result<Cone, RuleError> {
    if !(deg[0] <= deg[1]) {
        return Err(invalid(rule, key, Problem::ConeOrder(deg)));
    }
    if !(deg[1] - deg[0] <= 180.0) {
        return Err(invalid(rule, key, Problem::ConeWidth(deg)));
    }
    Cone::new(offset_rad + deg[0].to_radians(), offset_rad + deg[1].to_radians())
        .map_err(|e| invalid(rule, key, Problem::Cone(e)))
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
    rule.check_table(name)?;
    let max_takeoff_speed = speed(name, "max_takeoff_speed", rule.max_takeoff_speed)?;
    let max_landing_speed = speed(name, "max_landing_speed", rule.max_landing_speed)?;
    let (takeoff, landing) = if let Some(mu) = rule.friction {
        friction_cones(name, mu, alpha_rad)?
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

/// The take-off and landing cones of friction `mu` on a segment of slope `alpha_rad`: the
/// normal +- atan(mu), out of the surface and into it.
fn friction_cones(name: &str, mu: f64, alpha_rad: f64) -> Result<(Cone, Cone), RuleError> {
    if !(mu.is_finite() && mu >= 0.0) {
        return Err(invalid(name, "friction", Problem::Friction(mu)));
    }
    let half = mu.atan();
    let normal = alpha_rad + 0.5 * PI;
    let c = |center: f64| {
        Cone::new(center - half, center + half)
            .map_err(|e| invalid(name, "friction", Problem::Cone(e)))
    };
    Ok((c(normal)?, c(normal - PI)?))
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

#[cfg(test)]
#[allow(
    clippy::unwrap_used,
    clippy::float_cmp,
    reason = "a failing test should stop loudly; the speeds are copied, exactly"
)]
mod tests {
    use super::*;

    fn speeds() -> RuleSet {
        RuleSet {
            max_takeoff_speed: Some(10.0),
            max_landing_speed: Some(10.0),
            ..RuleSet::default()
        }
    }

    fn deg(c: &Cone) -> [f64; 2] {
        let lo = c.min_rad().to_degrees();
        let lo = if lo > 180.0 { lo - 360.0 } else { lo };
        [lo, lo + c.width_rad().to_degrees()]
    }

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9
    }

    fn cones() -> RuleSet {
        RuleSet {
            takeoff_deg: Some([30.0, 60.0]),
            landing_deg: Some([-60.0, -30.0]),
            relative_to_slope: Some(true),
            ..RuleSet::default()
        }
    }

    #[test]
    fn an_invalid_value_says_its_problem_by_kind() {
        let friction = RuleSet { friction: Some(-1.0), ..speeds() };
        assert!(matches!(
            validate("rules.forward", &friction),
            Err(RuleError::Invalid { key: "friction", problem: Problem::Friction(mu), .. }) if mu == -1.0
        ));
        let reversed = RuleSet {
            takeoff_deg: Some([60.0, 30.0]),
            landing_deg: Some([-60.0, -30.0]),
            ..speeds()
        };
        let e = validate("rules.forward", &reversed).unwrap_err();
        assert_eq!(
            e,
            RuleError::Invalid {
                rule: "rules.forward".to_owned(),
                key: "takeoff_deg",
                problem: Problem::ConeOrder([60.0, 30.0]),
            }
        );
        assert_eq!(
            e.to_string(),
            "rules.forward.takeoff_deg: min 60 deg is above max 30 deg; expected [min, max]"
        );
    }

    #[test]
    fn a_material_that_sets_cones_replaces_the_friction_under_it() {
        let base = RuleSet { friction: Some(0.5), ..speeds() };
        let rules = Rules {
            forward: base,
            reverse: None,
            materials: vec![MaterialRules::both("rock", cones())],
        };
        rules.validate().unwrap();
        let l = rules.segment_limits(Some(&rules.materials[0]), 0.0).unwrap();
        assert!(close(deg(&l.forward.takeoff), [30.0, 60.0]), "{:?}", deg(&l.forward.takeoff));
        assert!(close(deg(&l.forward.landing), [-60.0, -30.0]));
        // Elsewhere the friction cone: 90 +- atan(0.5).
        let half = 0.5_f64.atan().to_degrees();
        let plain = rules.segment_limits(None, 0.0).unwrap();
        assert!(close(deg(&plain.forward.takeoff), [90.0 - half, 90.0 + half]));
    }

    #[test]
    fn a_material_that_sets_friction_replaces_the_cones_under_it() {
        let over = RuleSet { friction: Some(1.0), ..RuleSet::default() };
        let merged = cones().overlay(&speeds()).overlay(&over);
        assert_eq!(merged.friction, Some(1.0));
        assert_eq!(
            (merged.takeoff_deg, merged.landing_deg, merged.relative_to_slope),
            (None, None, None)
        );
        let l = limits("m", &merged, 0.0).unwrap();
        assert!(close(deg(&l.takeoff), [45.0, 135.0]));
    }

    #[test]
    fn one_table_with_friction_and_cones_is_an_error_naming_it() {
        let both = RuleSet { friction: Some(0.5), ..cones() };
        let rules = Rules {
            forward: cones().overlay(&speeds()),
            reverse: None,
            materials: vec![MaterialRules::both("rock", both)],
        };
        assert_eq!(
            rules.validate(),
            Err(RuleError::Conflict { rule: "materials.rock".to_owned() })
        );
        let top = Rules {
            forward: RuleSet { friction: Some(0.5), ..cones().overlay(&speeds()) },
            ..Rules::default()
        };
        assert_eq!(top.validate(), Err(RuleError::Conflict { rule: "rules.forward".to_owned() }));
    }

    #[test]
    fn per_direction_material_tables_reach_their_direction_only() {
        let slow = RuleSet { max_landing_speed: Some(3.0), ..RuleSet::default() };
        let m = MaterialRules {
            name: "sand".to_owned(),
            forward: slow.clone(),
            ..MaterialRules::default()
        };
        let rules =
            Rules { forward: cones().overlay(&speeds()), reverse: None, materials: vec![m] };
        rules.validate().unwrap();
        let l = rules.segment_limits(Some(&rules.materials[0]), 0.0).unwrap();
        assert_eq!(l.forward.max_landing_speed, 3.0);
        assert_eq!(l.reverse.unwrap().max_landing_speed, 10.0, "reverse keeps the mirror image");
        // A reverse table over the mirror image replaces the parts it sets.
        let m = MaterialRules {
            name: "sand".to_owned(),
            reverse: RuleSet { takeoff_deg: Some([100.0, 120.0]), ..slow },
            ..MaterialRules::default()
        };
        let rules = Rules { materials: vec![m], ..rules };
        let l = rules.segment_limits(Some(&rules.materials[0]), 0.0).unwrap();
        let r = l.reverse.unwrap();
        assert_eq!((l.forward.max_landing_speed, r.max_landing_speed), (10.0, 3.0));
        assert!(close(deg(&r.takeoff), [100.0, 120.0]));
        assert!(close(deg(&r.landing), [-150.0, -120.0]), "the mirrored landing cone stays");
        // With rules.reverse, the reverse table goes over it.
        let rules = Rules { reverse: Some(cones().overlay(&speeds())), ..rules };
        let r = rules.segment_limits(Some(&rules.materials[0]), 0.0).unwrap().reverse.unwrap();
        assert!(close(deg(&r.takeoff), [100.0, 120.0]) && close(deg(&r.landing), [-60.0, -30.0]));
    }

    #[test]
    fn a_lone_relative_to_slope_over_the_mirror_image_is_an_error() {
        let m = MaterialRules {
            name: "sand".to_owned(),
            reverse: RuleSet { relative_to_slope: Some(true), ..RuleSet::default() },
            ..MaterialRules::default()
        };
        let rules =
            Rules { forward: cones().overlay(&speeds()), reverse: None, materials: vec![m] };
        assert!(matches!(
            rules.validate(),
            Err(RuleError::Invalid { rule, key: "relative_to_slope", .. }) if rule == "materials.sand.reverse"
        ));
    }

    #[test]
    fn a_margin_wider_than_half_a_cone_is_an_error_naming_the_table_and_key() {
        let narrow = RuleSet { takeoff_deg: Some([60.0, 68.0]), ..cones() }.overlay(&speeds());
        let rules = Rules { forward: narrow, ..Rules::default() };
        assert!(rules.with_margin(4.0, 0.0).is_ok(), "exactly half leaves one angle");
        assert_eq!(
            rules.with_margin(5.0, 0.0),
            Err(RuleError::Margin {
                rule: "rules.forward".to_owned(),
                key: "takeoff_deg",
                margin_deg: 5.0,
                width_deg: 8.0
            })
        );
        let slippery = RuleSet { friction: Some(0.05), ..RuleSet::default() };
        let rules = Rules { materials: vec![MaterialRules::both("ice", slippery)], ..rules };
        assert!(matches!(
            rules.with_margin(4.0, 0.0),
            Err(RuleError::Margin { rule, key: "friction", .. }) if rule == "materials.ice"
        ));
        let ok = rules.with_margin(2.0, 0.1).unwrap();
        assert!((ok.forward.takeoff_deg.unwrap()[0] - 62.0).abs() < 1e-12);
        assert!((ok.forward.max_takeoff_speed.unwrap() - 9.0).abs() < 1e-12);
    }
}
