//! A plan's hops as numpy arrays, one row per hop, from the plan file's hops (the numbers
//! `saltus plan --json` prints).

use numpy::ndarray::Array2;
use numpy::{IntoPyArray as _, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use saltus_format::plan::{DirectionFile, HopFile};

/// A column of the hops: its name, and a hop's value.
type Column<T> = (&'static str, fn(&HopFile) -> T);

/// The columns of one number per hop: float64, NaN where the file has none.
const SCALARS: [Column<Option<f64>>; 8] = [
    ("takeoff_speed", |h| Some(h.takeoff_speed)),
    ("landing_speed", |h| Some(h.landing_speed)),
    ("takeoff_angle_deg", |h| Some(h.takeoff_angle_deg)),
    ("landing_angle_deg", |h| Some(h.landing_angle_deg)),
    ("flight_time_s", |h| Some(h.flight_time_s)),
    ("heading_deg", |h| h.heading_deg),
    ("success_probability", |h| h.success_probability),
    ("clearance_m", |h| h.margins.clearance_m),
];

/// The columns of a point per hop: (n, 3) float64, NaN where the file has none.
const POINTS_3D: [Column<Option<[f64; 3]>>; 6] = [
    ("takeoff_3d", |h| h.takeoff_3d),
    ("landing_3d", |h| h.landing_3d),
    ("apex_3d", |h| h.apex_3d),
    ("takeoff_geographic", |h| h.takeoff_geographic),
    ("landing_geographic", |h| h.landing_geographic),
    ("apex_geographic", |h| h.apex_geographic),
];

/// The columns of a point in the slice plane per hop: (n, 2) float64, [u, z] m.
const POINTS_2D: [Column<[f64; 2]>; 3] =
    [("takeoff", |h| h.takeoff), ("landing", |h| h.landing), ("apex", |h| h.apex)];

/// Every column of `hops`, by name.
pub fn arrays<'py>(py: Python<'py>, hops: &[HopFile]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (name, of) in SCALARS {
        let column: Vec<f64> = hops.iter().map(|h| of(h).unwrap_or(f64::NAN)).collect();
        out.set_item(name, PyArray1::from_vec(py, column))?;
    }
    for (name, of) in POINTS_3D {
        let column = Array2::from_shape_fn((hops.len(), 3), |(i, k)| {
            of(&hops[i]).map_or(f64::NAN, |p| p[k])
        });
        out.set_item(name, column.into_pyarray(py))?;
    }
    for (name, of) in POINTS_2D {
        let column = Array2::from_shape_fn((hops.len(), 2), |(i, k)| of(&hops[i])[k]);
        out.set_item(name, column.into_pyarray(py))?;
    }
    let segments = |of: fn(&HopFile) -> usize| -> Vec<i64> {
        hops.iter().map(|h| i64::try_from(of(h)).unwrap_or(i64::MAX)).collect()
    };
    out.set_item("takeoff_segment", PyArray1::from_vec(py, segments(|h| h.takeoff_segment)))?;
    out.set_item("landing_segment", PyArray1::from_vec(py, segments(|h| h.landing_segment)))?;
    let reverse: Vec<bool> = hops.iter().map(|h| h.direction == DirectionFile::Reverse).collect();
    out.set_item("reverse", PyArray1::from_vec(py, reverse))?;
    Ok(out)
}
