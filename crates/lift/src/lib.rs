//! The 3-D lift: a 2-D plan on the slice back into the world by the heading psi of s -> g
//! (the paper's Remark 3), as [`Hop3d`] arcs in f64. The terrain those arcs are checked and
//! flown against is `saltus-collision`'s.
//!
//! ```
//! use nalgebra::{Point3, Vector3};
//! use saltus_lift::Hop3d;
//!
//! let hop = Hop3d { takeoff: Point3::origin(), landing: Point3::new(2.0, 0.0, 0.0),
//!     takeoff_velocity: Vector3::new(1.0, 0.0, 3.711 / 1.0), heading_rad: 0.0, flight_time_s: 2.0, gravity: 3.711 };
//! let end = hop.at(2.0);
//! assert!((end.x - 2.0).abs() < 1e-12 && end.z.abs() < 1e-12);
//! ```

use nalgebra::{Point3, Unit, Vector3};
use saltus_chta::Plan;
use saltus_chta::risk::Candidate;
use saltus_geom::Direction;
use saltus_slice::Slice;

/// One hop in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hop3d {
    /// Take-off point, m.
    pub takeoff: Point3<f64>,
    /// Landing point, m.
    pub landing: Point3<f64>,
    /// Velocity at take-off, m/s.
    pub takeoff_velocity: Vector3<f64>,
    /// Heading of the horizontal motion, rad, atan2(dy, dx).
    pub heading_rad: f64,
    /// Flight time, s.
    pub flight_time_s: f64,
    /// Gravity, m/s^2.
    pub gravity: f64,
}

impl Hop3d {
    /// The position `t` seconds after take-off.
    #[must_use]
    pub fn at(&self, t: f64) -> Point3<f64> {
        let mut p = self.takeoff + self.takeoff_velocity * t;
        p.z -= 0.5 * self.gravity * t * t;
        p
    }

    /// `n + 1` points evenly spaced in time from take-off to landing.
    #[must_use]
    pub fn samples(&self, n: usize) -> Vec<Point3<f64>> {
        let n = n.max(1);
        (0..=n).map(|k| self.at(self.flight_time_s * k as f64 / n as f64)).collect()
    }
}

/// Lifts every hop of `plan`, made on the chain of `slice`, into the world.
#[must_use]
pub fn lift(plan: &Plan, slice: &Slice, gravity: f64) -> Vec<Hop3d> {
    plan.hops()
        .iter()
        .map(|h| {
            let arc = h.candidate();
            lift_arc(&arc, slice, gravity)
        })
        .collect()
}

/// The horizontal unit direction of s -> g, the heading of the slice's plane.
#[must_use]
pub fn slice_heading(slice: &Slice) -> Unit<Vector3<f64>> {
    let (sp, cp) = slice.heading_rad.sin_cos();
    Unit::new_unchecked(Vector3::new(cp, sp, 0.0))
}

/// One arc on the slice's plane (global chain frame) in the world.
#[must_use]
pub fn lift_arc(arc: &Candidate, slice: &Slice, gravity: f64) -> Hop3d {
    let (st, ct) = arc.takeoff_angle_rad.sin_cos();
    let horizontal_mps = slice_heading(slice).into_inner() * (arc.takeoff_speed * ct);
    let heading_rad = match arc.direction {
        Direction::Forward => slice.heading_rad,
        Direction::Reverse => slice.heading_rad + std::f64::consts::PI,
    };
    Hop3d {
        takeoff: Point3::from(slice.world(arc.takeoff)),
        landing: Point3::from(slice.world(arc.landing)),
        takeoff_velocity: Vector3::new(horizontal_mps.x, horizontal_mps.y, arc.takeoff_speed * st),
        heading_rad: heading_rad.sin().atan2(heading_rad.cos()),
        flight_time_s: arc.flight_time_s,
        gravity,
    }
}
