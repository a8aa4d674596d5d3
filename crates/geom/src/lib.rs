//! Geometry types of saltus: the polygonal chain in the vertical X-Z plane through the start and
//! the goal, the friction cones and speed limits of its segments, and places on the chain.
//!
//! Angles are radians, counter-clockwise from +x in the global X-Z frame (z up). A forward hop
//! moves toward +x, a reverse hop toward -x. Nothing here does I/O; files speak degrees and are
//! converted at their boundary.
//!
//! ```
//! use saltus_geom::{Chain, ChainPlace, Cone, Direction, HopEnd, HopLimits, Point2, SegmentLimits};
//!
//! let deg = f64::to_radians;
//! let forward = HopLimits {
//!     takeoff: Cone::new(deg(60.0), deg(90.0)).unwrap(),
//!     max_takeoff_speed: 10.0,
//!     landing: Cone::new(deg(-90.0), deg(-60.0)).unwrap(),
//!     max_landing_speed: 10.0,
//! };
//! let chain = Chain::new(
//!     3.711,
//!     0.05,
//!     vec![Point2::new(0.0, 0.0), Point2::new(10.0, 1.0), Point2::new(20.0, 0.0)],
//!     vec![SegmentLimits { forward, reverse: None }; 2],
//! )
//! .unwrap();
//! let place = chain.locate(Point2::new(10.0, 1.0), 1e-6).unwrap();
//! assert_eq!(place, ChainPlace::Vertex(1));
//! // A forward take-off from the vertex uses the limits of the segment to its right.
//! assert_eq!(chain.end_limits(place, Direction::Forward, HopEnd::Takeoff).unwrap().0, 1);
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used, reason = "a failing test should stop loudly"))]

use std::f64::consts::{PI, TAU};

/// A point in the vertical X-Z plane, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point2 {
    /// Horizontal coordinate along the chain, m.
    pub x: f64,
    /// Height, m, z up.
    pub z: f64,
}

impl Point2 {
    /// A point at (x, z).
    #[must_use]
    pub const fn new(x: f64, z: f64) -> Self {
        Self { x, z }
    }

    /// Euclidean distance to `other`, m.
    #[must_use]
    pub fn distance(self, other: Self) -> f64 {
        (other.x - self.x).hypot(other.z - self.z)
    }

    /// The mirror image under x -> -x.
    #[must_use]
    pub fn mirrored_x(self) -> Self {
        Self::new(-self.x, self.z)
    }
}

/// Why a cone is not valid.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ConeError {
    /// A limit is NaN or infinite.
    #[error("cone limits must be finite")]
    NotFinite,
    /// The lower limit is above the upper one.
    #[error("cone min {min_rad} rad is above its max {max_rad} rad")]
    MinAboveMax {
        /// Lower limit, rad.
        min_rad: f64,
        /// Upper limit, rad.
        max_rad: f64,
    },
    /// The cone is wider than a half turn.
    #[error("cone is {width_rad} rad wide, more than pi")]
    TooWide {
        /// Width, rad.
        width_rad: f64,
    },
}

/// A closed cone of directions [min, max] (radians, counter-clockwise from +x), taken modulo a
/// full turn and at most a half turn wide: [-150 deg, -90 deg] and [210 deg, 270 deg] are the
/// same cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    min_rad: f64,
    width_rad: f64,
}

impl Cone {
    /// The cone [min_rad, max_rad]; `max_rad - min_rad` must lie in [0, pi].
    ///
    /// # Errors
    /// A [`ConeError`] when the limits are not finite, out of order, or more than pi apart.
    pub fn new(min_rad: f64, max_rad: f64) -> Result<Self, ConeError> {
        if !min_rad.is_finite() || !max_rad.is_finite() {
            return Err(ConeError::NotFinite);
        }
        if min_rad > max_rad {
            return Err(ConeError::MinAboveMax { min_rad, max_rad });
        }
        let width_rad = max_rad - min_rad;
        // One part in 1e12 of slack lets a half turn written in degrees pass its conversion.
        if width_rad > PI * (1.0 + 1e-12) {
            return Err(ConeError::TooWide { width_rad });
        }
        Ok(Self { min_rad: min_rad.rem_euclid(TAU), width_rad: width_rad.min(PI) })
    }

    /// The lower limit, in [0, 2 pi).
    #[must_use]
    pub fn min_rad(&self) -> f64 {
        self.min_rad
    }

    /// The width, in [0, pi].
    #[must_use]
    pub fn width_rad(&self) -> f64 {
        self.width_rad
    }

    /// The upper limit, `min_rad() + width_rad()`.
    #[must_use]
    pub fn max_rad(&self) -> f64 {
        self.min_rad + self.width_rad
    }

    /// The mirror image under x -> -x: every direction phi becomes pi - phi.
    #[must_use]
    pub fn mirrored_x(&self) -> Self {
        Self { min_rad: (PI - self.max_rad()).rem_euclid(TAU), width_rad: self.width_rad }
    }

    /// Signed angular margin of `angle_rad` inside the cone: the distance to the nearer limit,
    /// positive inside, zero on a limit, negative outside (minus the distance to the nearer
    /// limit).
    #[must_use]
    pub fn margin_rad(&self, angle_rad: f64) -> f64 {
        let from_min = (angle_rad - self.min_rad).rem_euclid(TAU);
        if from_min <= self.width_rad {
            from_min.min(self.width_rad - from_min)
        } else {
            -(from_min - self.width_rad).min(TAU - from_min)
        }
    }

    /// The part of the cone inside the open interval (lo, hi) with `hi - lo <= pi`, as a
    /// closed interval [a, b] with lo <= a <= b <= hi, or `None` when they do not meet.
    /// The result is closed even where the interval is open; callers that need the open
    /// ends keep them by their own constraints.
    #[must_use]
    pub fn clip_to(&self, lo: f64, hi: f64) -> Option<(f64, f64)> {
        // The representative of the lower limit in [lo - pi, lo + pi): with both arcs at most
        // a half turn wide, only this one can overlap (lo, hi).
        let shift = ((lo - PI - self.min_rad) / TAU).ceil();
        let mut candidates = [self.min_rad + shift * TAU, self.min_rad + (shift + 1.0) * TAU];
        candidates.sort_by(f64::total_cmp);
        for min in candidates {
            let a = min.max(lo);
            let b = (min + self.width_rad).min(hi);
            if a <= b {
                return Some((a, b));
            }
        }
        None
    }
}

/// The direction of a hop along the chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Toward +x.
    Forward,
    /// Toward -x.
    Reverse,
}

impl Direction {
    /// The direction from `from` to `to` by their x, `None` when they share it.
    #[must_use]
    pub fn between(from: Point2, to: Point2) -> Option<Self> {
        match to.x.partial_cmp(&from.x) {
            Some(std::cmp::Ordering::Greater) => Some(Self::Forward),
            Some(std::cmp::Ordering::Less) => Some(Self::Reverse),
            _ => None,
        }
    }
}

/// Which end of a hop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HopEnd {
    /// The take-off.
    Takeoff,
    /// The landing.
    Landing,
}

impl std::fmt::Display for HopEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Takeoff => "take-off",
            Self::Landing => "landing",
        })
    }
}

/// One hop as a plan states it: what a planner claims and an independent checker evaluates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopClaim {
    /// Take-off point, on the chain.
    pub takeoff: Point2,
    /// Landing point, on the chain.
    pub landing: Point2,
    /// Global take-off angle, rad, counter-clockwise from +x.
    pub takeoff_angle_rad: f64,
    /// Take-off speed, m/s, > 0.
    pub takeoff_speed: f64,
}

/// The limits of one direction of hops on a segment (the paper's E_f or E_r): take-off and
/// landing friction cones in the global frame, and speed bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopLimits {
    /// Allowed take-off directions.
    pub takeoff: Cone,
    /// Largest take-off speed, m/s, > 0.
    pub max_takeoff_speed: f64,
    /// Allowed landing directions (of the velocity at touch-down).
    pub landing: Cone,
    /// Largest landing speed, m/s, > 0.
    pub max_landing_speed: f64,
}

impl HopLimits {
    /// The mirror image under x -> -x (cones mirrored, speeds kept).
    #[must_use]
    pub fn mirrored_x(&self) -> Self {
        Self {
            takeoff: self.takeoff.mirrored_x(),
            max_takeoff_speed: self.max_takeoff_speed,
            landing: self.landing.mirrored_x(),
            max_landing_speed: self.max_landing_speed,
        }
    }
}

/// The limits of a segment for both directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentLimits {
    /// Limits of hops toward +x.
    pub forward: HopLimits,
    /// Limits of hops toward -x; `None`: no reverse hop takes off or lands on this segment.
    pub reverse: Option<HopLimits>,
}

impl SegmentLimits {
    /// The limits of hops in `direction`.
    #[must_use]
    pub fn get(&self, direction: Direction) -> Option<&HopLimits> {
        match direction {
            Direction::Forward => Some(&self.forward),
            Direction::Reverse => self.reverse.as_ref(),
        }
    }
}

/// Which limit of a segment a [`ChainError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitField {
    /// The take-off cone.
    TakeoffCone,
    /// The take-off speed bound.
    MaxTakeoffSpeed,
    /// The landing cone.
    LandingCone,
    /// The landing speed bound.
    MaxLandingSpeed,
}

/// Why a chain is not valid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// Gravity is not a finite positive number.
    #[error(
        "gravity must be a finite number in [1e-6, 1e3] m/s^2 (a 100 m asteroid pulls about 1e-5), got {0}"
    )]
    Gravity(f64),
    /// The clearance is not a finite non-negative number.
    #[error("clearance must be a finite number >= 0 m, got {0}")]
    Clearance(f64),
    /// Fewer than two vertices.
    #[error("a chain needs at least 2 vertices, got {0}")]
    TooFewVertices(usize),
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {index} is not finite: [{x}, {z}]")]
    VertexNotFinite {
        /// Vertex index.
        index: usize,
        /// Its x.
        x: f64,
        /// Its z.
        z: f64,
    },
    /// x does not increase strictly from a vertex to the next.
    #[error("vertex {index} has x = {x}, not above the previous vertex's x = {previous_x}")]
    XNotIncreasing {
        /// Index of the offending vertex.
        index: usize,
        /// Its x.
        x: f64,
        /// The previous vertex's x.
        previous_x: f64,
    },
    /// The number of segments is not one less than the number of vertices.
    #[error("{vertices} vertices need {} segments, got {segments}", vertices - 1)]
    SegmentCount {
        /// Number of vertices.
        vertices: usize,
        /// Number of segments given.
        segments: usize,
    },
    /// A speed bound is not a finite positive number.
    #[error(
        "segment {segment} {direction:?} {field:?} must be a finite number > 0 m/s, got {value}"
    )]
    Speed {
        /// Segment index.
        segment: usize,
        /// Which direction's limits.
        direction: Direction,
        /// Which limit.
        field: LimitField,
        /// The value given.
        value: f64,
    },
}

/// A place on the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChainPlace {
    /// The vertex with this index: between segments `index - 1` and `index`.
    Vertex(usize),
    /// Strictly inside a segment, at `fraction` in (0, 1) of the way along it.
    OnSegment {
        /// Segment index.
        segment: usize,
        /// Position along the segment, in (0, 1).
        fraction: f64,
    },
}

/// Why a point is not on the chain.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum OffChain {
    /// A coordinate is NaN or infinite.
    #[error("the point is not finite")]
    NotFinite,
    /// x lies outside the chain's x range.
    #[error("x = {x} m is outside the chain's x range [{min_x}, {max_x}] m")]
    OutsideRange {
        /// The point's x.
        x: f64,
        /// The chain's first x.
        min_x: f64,
        /// The chain's last x.
        max_x: f64,
    },
    /// The point is farther from the chain than the tolerance.
    #[error("the point is {distance_m} m from the chain, more than the tolerance {tolerance_m} m")]
    TooFar {
        /// Distance to the nearest segment, m.
        distance_m: f64,
        /// The tolerance, m.
        tolerance_m: f64,
    },
}

/// The weakest gravity a chain may have, m/s^2 (a 100 m rubble-pile asteroid: about 1e-5).
pub const MIN_GRAVITY: f64 = 1e-6;
/// The strongest gravity a chain may have, m/s^2 (a hundred times the Earth's).
pub const MAX_GRAVITY: f64 = 1e3;

/// A polygonal chain in the vertical X-Z plane with its segment limits, gravity and clearance:
/// everything the constrained hopping traversability analysis needs. Valid by construction.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    gravity: f64,
    clearance: f64,
    vertices: Vec<Point2>,
    segments: Vec<SegmentLimits>,
}

impl Chain {
    /// A chain with `gravity` (m/s^2, in [`MIN_GRAVITY`], [`MAX_GRAVITY`]), terrain `clearance` eps (m, >= 0), `vertices` with
    /// strictly increasing x, and one [`SegmentLimits`] per consecutive vertex pair.
    ///
    /// # Errors
    /// The first [`ChainError`] found.
    pub fn new(
        gravity: f64,
        clearance: f64,
        vertices: Vec<Point2>,
        segments: Vec<SegmentLimits>,
    ) -> Result<Self, ChainError> {
        // Outside the bodies a hopper can stand on, the closed forms lose their precision
        // (at 5e-324 m/s^2 a hop's arc misses its landing by metres).
        if !((MIN_GRAVITY..=MAX_GRAVITY).contains(&gravity)) {
            return Err(ChainError::Gravity(gravity));
        }
        if !(clearance.is_finite() && clearance >= 0.0) {
            return Err(ChainError::Clearance(clearance));
        }
        if vertices.len() < 2 {
            return Err(ChainError::TooFewVertices(vertices.len()));
        }
        for (index, v) in vertices.iter().enumerate() {
            if !(v.x.is_finite() && v.z.is_finite()) {
                return Err(ChainError::VertexNotFinite { index, x: v.x, z: v.z });
            }
        }
        for (index, pair) in vertices.windows(2).enumerate() {
            if pair[1].x <= pair[0].x {
                return Err(ChainError::XNotIncreasing {
                    index: index + 1,
                    x: pair[1].x,
                    previous_x: pair[0].x,
                });
            }
        }
        if segments.len() + 1 != vertices.len() {
            return Err(ChainError::SegmentCount {
                vertices: vertices.len(),
                segments: segments.len(),
            });
        }
        for (segment, limits) in segments.iter().enumerate() {
            for direction in [Direction::Forward, Direction::Reverse] {
                let Some(l) = limits.get(direction) else { continue };
                for (field, value) in [
                    (LimitField::MaxTakeoffSpeed, l.max_takeoff_speed),
                    (LimitField::MaxLandingSpeed, l.max_landing_speed),
                ] {
                    if !(value.is_finite() && value > 0.0) {
                        return Err(ChainError::Speed { segment, direction, field, value });
                    }
                }
            }
        }
        Ok(Self { gravity, clearance, vertices, segments })
    }

    /// Gravity, m/s^2.
    #[must_use]
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// Clearance eps over every chain vertex a hop passes, m.
    #[must_use]
    pub fn clearance(&self) -> f64 {
        self.clearance
    }

    /// The vertices, x strictly increasing.
    #[must_use]
    pub fn vertices(&self) -> &[Point2] {
        &self.vertices
    }

    /// The segment limits; segment `i` runs from vertex `i` to vertex `i + 1`.
    #[must_use]
    pub fn segments(&self) -> &[SegmentLimits] {
        &self.segments
    }

    /// The slope angle alpha of segment `i`, in (-pi/2, pi/2).
    ///
    /// # Panics
    /// When `i` is not a segment index.
    #[must_use]
    pub fn slope_rad(&self, i: usize) -> f64 {
        let (a, b) = (self.vertices[i], self.vertices[i + 1]);
        (b.z - a.z).atan2(b.x - a.x)
    }

    /// The point at `place`.
    ///
    /// # Panics
    /// When `place` names a vertex or segment the chain does not have.
    #[must_use]
    pub fn point(&self, place: ChainPlace) -> Point2 {
        match place {
            ChainPlace::Vertex(i) => self.vertices[i],
            ChainPlace::OnSegment { segment, fraction } => {
                let (a, b) = (self.vertices[segment], self.vertices[segment + 1]);
                Point2::new(a.x + fraction * (b.x - a.x), a.z + fraction * (b.z - a.z))
            }
        }
    }

    /// Where `p` lies on the chain: a vertex when within `tolerance_m` of one, else a point
    /// inside the segment below or above it, when within `tolerance_m` of that segment.
    ///
    /// # Errors
    /// [`OffChain`] when `p` is not finite, outside the x range, or too far from the chain.
    pub fn locate(&self, p: Point2, tolerance_m: f64) -> Result<ChainPlace, OffChain> {
        if !(p.x.is_finite() && p.z.is_finite()) {
            return Err(OffChain::NotFinite);
        }
        let (first, last) = (self.vertices[0], self.vertices[self.vertices.len() - 1]);
        if p.x < first.x - tolerance_m || p.x > last.x + tolerance_m {
            return Err(OffChain::OutsideRange { x: p.x, min_x: first.x, max_x: last.x });
        }
        // The segment whose x range holds p.x (clamped to the chain's ends).
        let upper = self.vertices.partition_point(|v| v.x <= p.x);
        let segment = upper.saturating_sub(1).min(self.segments.len() - 1);
        let mut best: Option<(f64, ChainPlace)> = None;
        // Look at this segment and its neighbours: with a tolerance, p may lie just past an end.
        for s in segment.saturating_sub(1)..=(segment + 1).min(self.segments.len() - 1) {
            let (a, b) = (self.vertices[s], self.vertices[s + 1]);
            let (dx, dz) = (b.x - a.x, b.z - a.z);
            let length_sq = dx * dx + dz * dz;
            let along = if length_sq.is_finite() {
                ((p.x - a.x) * dx + (p.z - a.z) * dz) / length_sq
            } else {
                // A wall to z = -1e308 squares to infinity, and inf / inf would make its
                // distance NaN, which no comparison turns away: project on its unit vector.
                let length = dx.hypot(dz);
                ((p.x - a.x) * (dx / length) + (p.z - a.z) * (dz / length)) / length
            };
            let t = along.clamp(0.0, 1.0);
            let q = Point2::new(a.x + t * dx, a.z + t * dz);
            let d = q.distance(p);
            if d.is_nan() {
                continue;
            }
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, ChainPlace::OnSegment { segment: s, fraction: t }));
            }
        }
        let (distance_m, place) = best.unwrap_or((f64::INFINITY, ChainPlace::Vertex(0)));
        if distance_m > tolerance_m {
            return Err(OffChain::TooFar { distance_m, tolerance_m });
        }
        let ChainPlace::OnSegment { segment, fraction } = place else { return Ok(place) };
        for v in [segment, segment + 1] {
            if self.vertices[v].distance(p) <= tolerance_m {
                return Ok(ChainPlace::Vertex(v));
            }
        }
        Ok(ChainPlace::OnSegment { segment, fraction })
    }

    /// The limits a hop in `direction` uses at `place` as its `end`, with their segment index;
    /// `None` where there is no such segment or it has no limits for `direction`. A vertex
    /// takes off with the limits of the segment ahead of it and lands with those of the segment
    /// the hop comes over, behind it in the hop's direction (Definition 2 of the paper): the one
    /// ahead of it toward +x for a forward take-off or a reverse landing, else the one behind.
    #[must_use]
    pub fn end_limits(
        &self,
        place: ChainPlace,
        direction: Direction,
        end: HopEnd,
    ) -> Option<(usize, &HopLimits)> {
        let ahead = (end == HopEnd::Takeoff) == (direction == Direction::Forward);
        let segment = match place {
            ChainPlace::OnSegment { segment, .. } => segment,
            ChainPlace::Vertex(i) if ahead => i,
            ChainPlace::Vertex(i) => i.checked_sub(1)?,
        };
        Some((segment, self.segments.get(segment)?.get(direction)?))
    }

    /// The mirror image under x -> -x: vertices reversed and mirrored, each segment's forward
    /// and reverse limits mirrored and swapped. A segment without reverse limits has no
    /// forward limits in the mirror image, which a [`Chain`] cannot express, so this returns
    /// `None` unless every segment has both.
    #[must_use]
    pub fn mirrored_x(&self) -> Option<Self> {
        let vertices = self.vertices.iter().rev().map(|v| v.mirrored_x()).collect();
        let segments = self
            .segments
            .iter()
            .rev()
            .map(|s| {
                Some(SegmentLimits {
                    forward: s.reverse?.mirrored_x(),
                    reverse: Some(s.forward.mirrored_x()),
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self { gravity: self.gravity, clearance: self.clearance, vertices, segments })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    #[test]
    fn cones_are_taken_modulo_a_full_turn() {
        let a = Cone::new(deg(-150.0), deg(-90.0)).unwrap();
        let b = Cone::new(deg(210.0), deg(270.0)).unwrap();
        assert!((a.min_rad() - b.min_rad()).abs() < 1e-12);
        assert!(a.margin_rad(deg(-100.0)) > 0.0 && b.margin_rad(deg(-100.0)) > 0.0);
        assert!((a.margin_rad(deg(-80.0)) - deg(-10.0)).abs() < 1e-12);
    }

    #[test]
    fn cone_validation_names_the_fault() {
        assert_eq!(Cone::new(1.0, 0.5), Err(ConeError::MinAboveMax { min_rad: 1.0, max_rad: 0.5 }));
        assert!(matches!(Cone::new(0.0, 4.0), Err(ConeError::TooWide { .. })));
        assert_eq!(Cone::new(f64::NAN, 0.5), Err(ConeError::NotFinite));
        assert!(Cone::new(deg(0.0), deg(180.0)).is_ok());
    }

    #[test]
    fn clipping_a_cone_to_the_forward_half_plane() {
        let h = std::f64::consts::FRAC_PI_2;
        let reverse_takeoff = Cone::new(deg(55.0), deg(130.0)).unwrap();
        let (a, b) = reverse_takeoff.clip_to(-h, h).unwrap();
        assert!((a - deg(55.0)).abs() < 1e-12 && (b - h).abs() < 1e-12);
        let landing = Cone::new(deg(-110.0), deg(-70.0)).unwrap();
        let (a, b) = landing.clip_to(-h, h).unwrap();
        assert!((a + h).abs() < 1e-12 && (b - deg(-70.0)).abs() < 1e-12);
        assert_eq!(Cone::new(deg(95.0), deg(130.0)).unwrap().clip_to(-h, h), None);
        let wrapped = Cone::new(deg(350.0), deg(380.0)).unwrap();
        let (a, b) = wrapped.clip_to(-h, h).unwrap();
        assert!((a - deg(-10.0)).abs() < 1e-12 && (b - deg(20.0)).abs() < 1e-12);
    }

    #[test]
    fn mirroring_maps_directions_across_the_vertical() {
        let c = Cone::new(deg(60.0), deg(90.0)).unwrap().mirrored_x();
        assert!(c.margin_rad(deg(105.0)) > 0.0);
        assert!((c.margin_rad(deg(120.0))).abs() < 1e-12);
        let l = Cone::new(deg(-90.0), deg(-60.0)).unwrap().mirrored_x();
        assert!(l.margin_rad(deg(-100.0)) > 0.0);
        assert!(l.margin_rad(deg(-80.0)) < 0.0);
    }

    fn limits() -> HopLimits {
        HopLimits {
            takeoff: Cone::new(deg(45.0), deg(85.0)).unwrap(),
            max_takeoff_speed: 3.0,
            landing: Cone::new(deg(-85.0), deg(-45.0)).unwrap(),
            max_landing_speed: 3.0,
        }
    }

    #[test]
    fn chain_validation() {
        let v = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0)];
        let s = vec![SegmentLimits { forward: limits(), reverse: None }];
        assert!(Chain::new(3.7, 0.0, v.clone(), s.clone()).is_ok());
        assert_eq!(Chain::new(0.0, 0.0, v.clone(), s.clone()), Err(ChainError::Gravity(0.0)));
        let bad = vec![Point2::new(0.0, 0.0), Point2::new(0.0, 1.0)];
        assert!(matches!(
            Chain::new(3.7, 0.0, bad, s.clone()),
            Err(ChainError::XNotIncreasing { index: 1, .. })
        ));
        let mut slow = limits();
        slow.max_landing_speed = -1.0;
        let s2 = vec![SegmentLimits { forward: slow, reverse: None }];
        assert!(matches!(
            Chain::new(3.7, 0.0, v, s2),
            Err(ChainError::Speed { field: LimitField::MaxLandingSpeed, .. })
        ));
    }

    /// Found by `tools/fuzz chain` (seed 91): next to a wall down to z = -1e308 a point on
    /// the segment beyond it was located on the wall, whose distance came out NaN, and the
    /// check judged a hop landing there by the wall's limits (exit 3).
    #[test]
    fn a_point_beside_a_wall_of_1e308_m_is_on_its_own_segment() {
        let v = vec![
            Point2::new(36.0, 0.5),
            Point2::new(36.8, -1e308),
            Point2::new(37.6, 0.6),
            Point2::new(43.0, 0.8),
        ];
        let both = SegmentLimits { forward: limits(), reverse: Some(limits()) };
        let chain = Chain::new(3.7, 0.0, v, vec![both; 3]).unwrap();
        let p = Point2::new(38.3907949790795, 0.6292887029288703);
        match chain.locate(p, 1e-6).unwrap() {
            ChainPlace::OnSegment { segment, fraction } => {
                assert_eq!(segment, 2);
                assert!((fraction - 0.79079497907950 / 5.4).abs() < 1e-9, "{fraction}");
            }
            other @ ChainPlace::Vertex(_) => panic!("{other:?}"),
        }
    }

    #[test]
    fn locating_points_and_choosing_limits() {
        let v = vec![Point2::new(0.0, 0.0), Point2::new(2.0, 2.0), Point2::new(4.0, 0.0)];
        let both = SegmentLimits { forward: limits(), reverse: Some(limits()) };
        let chain = Chain::new(3.7, 0.0, v, vec![both; 2]).unwrap();
        assert_eq!(
            chain.locate(Point2::new(1.0, 1.0), 1e-9).unwrap(),
            ChainPlace::OnSegment { segment: 0, fraction: 0.5 }
        );
        assert_eq!(
            chain.locate(Point2::new(2.0, 2.0 + 1e-7), 1e-6).unwrap(),
            ChainPlace::Vertex(1)
        );
        assert!(matches!(chain.locate(Point2::new(1.0, 1.5), 1e-6), Err(OffChain::TooFar { .. })));
        let top = ChainPlace::Vertex(1);
        assert_eq!(chain.end_limits(top, Direction::Forward, HopEnd::Takeoff).unwrap().0, 1);
        assert_eq!(chain.end_limits(top, Direction::Reverse, HopEnd::Takeoff).unwrap().0, 0);
        assert_eq!(chain.end_limits(top, Direction::Forward, HopEnd::Landing).unwrap().0, 0);
        assert_eq!(chain.end_limits(top, Direction::Reverse, HopEnd::Landing).unwrap().0, 1);
        assert!(
            chain.end_limits(ChainPlace::Vertex(2), Direction::Forward, HopEnd::Takeoff).is_none()
        );
        let m = chain.mirrored_x().unwrap();
        assert_eq!(m.vertices()[0], Point2::new(-4.0, 0.0));
    }
}
