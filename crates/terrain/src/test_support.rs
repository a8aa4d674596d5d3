//! Helpers shared by the readers' tests.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
#![allow(clippy::float_cmp, reason = "the radius read is the one written")]

use std::path::{Path, PathBuf};

use crate::grid::{Grid, TerrainError};

pub(crate) fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

pub(crate) fn message(e: &TerrainError) -> String {
    match e {
        TerrainError::Format { message, .. } => message.clone(),
        TerrainError::Io { .. } => panic!("expected a format error, got {e}"),
    }
}

/// The error of a reader that must fail with a format error naming `path`.
pub(crate) fn format_error(path: &Path, r: Result<Grid, TerrainError>) -> String {
    let e = r.err().unwrap_or_else(|| panic!("{} should not load", path.display()));
    assert!(e.to_string().contains(&*path.display().to_string()), "{e} should name the file");
    message(&e)
}

/// The message of the format error, naming `path`, that [`crate::Terrain::load_dem`] must give.
pub(crate) fn load_dem_error(path: &Path) -> String {
    let r = crate::Terrain::load_dem(path, &crate::LoadOptions::default(), None);
    let e = r.err().unwrap_or_else(|| panic!("{} should not load", path.display()));
    assert!(e.to_string().contains(&*path.display().to_string()), "{e} should name the file");
    message(&e)
}

/// Writes `bytes` to `name` in `d`.
pub(crate) fn save(d: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
    let path = d.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Mars' radius, m, as the IAU 2000 sphere and the test files give it.
pub(crate) const MARS_M: f64 = 3_396_190.0;

/// Checks a geographic DEM read from a file against the surface it was written from: sample
/// (column c, row r) at (`first.0` + c `spacing_deg`, `first.1` - r `spacing_deg`) with height
/// `height(lon, lat)`, on Mars. In the ENU frame about its middle sample every mesh vertex is
/// that sample exactly, the surface under the origin is the middle sample's height, and the
/// first column (where `height` must be 0) is a line on the sphere R times its angle long.
pub(crate) fn check_geographic(
    d: &crate::GeographicDem,
    first: (f64, f64),
    spacing_deg: f64,
    height: &dyn Fn(f64, f64) -> f64,
) {
    assert_eq!(d.radius_m, MARS_M);
    let g = &d.grid;
    let at =
        |c: usize, r: usize| (first.0 + c as f64 * spacing_deg, first.1 - r as f64 * spacing_deg);
    let (mc, mr) = (g.cols / 2, g.rows / 2);
    let mid = at(mc, mr);
    let frame = crate::EnuFrame::new(mid.0.to_radians(), mid.1.to_radians(), MARS_M);
    let mesh = d.to_mesh(&frame).unwrap();
    assert_eq!(mesh.vertices().len(), g.cols * g.rows);
    for r in 0..g.rows {
        for c in 0..g.cols {
            let (lon, lat) = at(c, r);
            let (x, y) = g.position(c, r);
            assert!((x - lon).abs() < 1e-12 && (y - lat).abs() < 1e-12, "({c}, {r}): {x} {y}");
            let h = g.height(c, r).unwrap();
            assert!((h - height(lon, lat)).abs() < 1e-5, "({c}, {r}): {h}");
            let v = frame.to_geographic_deg(mesh.vertices()[r * g.cols + c]);
            assert!((v[0] - lon).abs() < 1e-11 && (v[1] - lat).abs() < 1e-11, "{v:?}");
            assert!((v[2] - h).abs() < 1e-6, "{v:?} vs {h}");
        }
    }
    let z = mesh.height_at(0.0, 0.0).unwrap();
    assert!((z - height(mid.0, mid.1)).abs() < 1e-4, "{z} under the origin");
    let (a, b) = (mesh.vertices()[0], mesh.vertices()[(g.rows - 1) * g.cols]);
    let length = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let arc = MARS_M * ((g.rows - 1) as f64 * spacing_deg).to_radians();
    assert!((length - arc).abs() <= 1e-6 * arc, "{length} m vs {arc} m");
}

/// The spacing, deg, of `n` samples spanning 100 m of latitude on Mars, and the height of the
/// test surface: a slope of 5 % eastward from longitude `lon0_deg` on the sphere.
pub(crate) fn mars_slope(n: usize, lon0_deg: f64) -> (f64, impl Fn(f64, f64) -> f64) {
    let spacing_deg = (100.0 / MARS_M / (n - 1) as f64).to_degrees();
    let height = move |lon: f64, lat: f64| {
        0.05 * MARS_M * lat.to_radians().cos() * (lon - lon0_deg).to_radians()
    };
    (spacing_deg, height)
}

/// The `n` x `n` samples of `height` as float32, row-major from (`lon0`, `lat0`) (the
/// north-west sample) at `step` deg, rows going south.
pub(crate) fn samples(
    n: usize,
    (lon0, lat0): (f64, f64),
    step: f64,
    height: &dyn Fn(f64, f64) -> f64,
) -> Vec<f32> {
    (0..n * n)
        .map(|k| {
            let (c, r) = ((k % n) as f64, (k / n) as f64);
            height(lon0 + c * step, lat0 - r * step) as f32
        })
        .collect()
}
