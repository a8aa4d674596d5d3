//! Helpers shared by the readers' tests.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
#![allow(clippy::float_cmp, reason = "the radius read is the one written")]

use std::path::{Path, PathBuf};

use crate::grid::{FormatProblem, Grid, TerrainError};

pub(crate) fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

pub(crate) fn message(e: &TerrainError) -> String {
    problem(e).to_string()
}

/// The problem of a format error.
pub(crate) fn problem(e: &TerrainError) -> &FormatProblem {
    match e {
        TerrainError::Format { problem, .. } => problem,
        TerrainError::Io { .. } => panic!("expected a format error, got {e}"),
    }
}

/// The problem of the format error naming `path` that a reader must fail with.
pub(crate) fn format_problem(path: &Path, r: Result<impl Sized, TerrainError>) -> FormatProblem {
    let e = r.err().unwrap_or_else(|| panic!("{} should not load", path.display()));
    assert!(e.to_string().contains(&*path.display().to_string()), "{e} should name the file");
    problem(&e).clone()
}

/// The error of a reader that must fail with a format error naming `path`.
pub(crate) fn format_error(path: &Path, r: Result<Grid, TerrainError>) -> String {
    format_problem(path, r).to_string()
}

/// The problem of the format error, naming `path`, that [`crate::Dem::open`] must give.
pub(crate) fn load_dem_problem(path: &Path) -> FormatProblem {
    format_problem(path, crate::Dem::open(path, &crate::LoadOptions::default(), None))
}

/// The message of the format error, naming `path`, that [`crate::Dem::open`] must give.
pub(crate) fn load_dem_error(path: &Path) -> String {
    load_dem_problem(path).to_string()
}

/// That `problem` is a [`FormatProblem::Missing`] of keyword or element `name` in a `label`,
/// and says so.
pub(crate) fn assert_missing(problem: &FormatProblem, label: &str, name: &str) {
    assert!(
        matches!(problem, FormatProblem::Missing { label: l, name: n, .. } if *l == label && n == name),
        "{problem:?} should be {label} missing {name}"
    );
    assert!(problem.to_string().contains(&format!("has no {name}; expected it")), "{problem}");
}

/// That `problem` is a [`FormatProblem::Value`] of `keyword` in a `label`, whose value `value`
/// is not the `expected` kind, and says so.
pub(crate) fn assert_value(
    problem: &FormatProblem,
    label: &str,
    keyword: &str,
    value: &str,
    expected: crate::Expected,
) {
    assert!(
        matches!(problem, FormatProblem::Value { label: l, keyword: k, value: v, expected: e, .. }
            if *l == label && k == keyword && v == value && *e == expected),
        "{problem:?} should be {label}'s {keyword} = {value}, not {expected}"
    );
    let says = format!("{keyword} is {value}; expected {expected}");
    assert!(problem.to_string().contains(&says), "{problem}");
}

/// Writes `bytes` to `name` in `d`.
pub(crate) fn save(d: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
    let path = d.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Writes `full` to `path` once for each byte of `full[..label_len]` and each of a few masks,
/// that byte flipped by the mask, and reads it with `read`: errors or DEMs, never a panic.
pub(crate) fn read_flipped<T>(
    path: &Path,
    full: &[u8],
    label_len: usize,
    read: impl Fn(&Path) -> T,
) {
    let mut bytes = full.to_vec();
    for i in 0..label_len {
        for flip in [0xff, 0x80, 0x20, 0x01] {
            bytes[i] = full[i] ^ flip;
            std::fs::write(path, &bytes).unwrap();
            let _ = read(path);
        }
        bytes[i] = full[i];
    }
}

/// Checks a grid of 4 x 3 samples of 1 m whose first sample's centre is at
/// (-10 000.5, -1 789 482.5) m: its heights are `z`, row-major, but for the `missing` samples.
pub(crate) fn check_4x3_grid(g: &Grid, z: &[f32], missing: [usize; 2]) {
    assert_eq!((g.cols, g.rows, g.dx_m, g.dy_m), (4, 3, 1.0, 1.0));
    assert_eq!(g.position(0, 0), (-10_000.5, -1_789_482.5));
    assert_eq!(g.position(3, 2), (-9_997.5, -1_789_484.5));
    for (k, &h) in z.iter().enumerate() {
        let want = if missing.contains(&k) { None } else { Some(f64::from(h)) };
        assert_eq!(g.height(k % 4, k / 4), want, "sample {k}");
    }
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
fn mars_slope(n: usize, lon0_deg: f64) -> (f64, impl Fn(f64, f64) -> f64) {
    let spacing_deg = (100.0 / MARS_M / (n - 1) as f64).to_degrees();
    let height = move |lon: f64, lat: f64| {
        0.05 * MARS_M * lat.to_radians().cos() * (lon - lon0_deg).to_radians()
    };
    (spacing_deg, height)
}

/// The `n` x `n` samples of [`mars_slope`] from (137.4, -4.6) deg: that first sample's
/// longitude and latitude, deg, the spacing, deg, the height, and the samples.
#[expect(clippy::type_complexity, reason = "each test takes the tuple apart at once")]
pub(crate) fn mars_samples(n: usize) -> ((f64, f64), f64, impl Fn(f64, f64) -> f64, Vec<f32>) {
    let first = (137.4, -4.6);
    let (step, height) = mars_slope(n, first.0);
    let z = samples(n, first, step, &height);
    (first, step, height, z)
}

/// The `n` x `n` samples of `height` as float32, row-major from (`lon0`, `lat0`) (the
/// north-west sample) at `step` deg, rows going south.
fn samples(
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

/// A xorshift64* generator: the tests' random windows, the same on every run.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    /// A number in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The grid of a DEM read by [`crate::Dem::open`] with the window `part` (its
/// projected and geographic region alike).
pub(crate) fn load_window(path: &Path, part: crate::Extent) -> Result<Grid, TerrainError> {
    let region = move |_: f64, _: &crate::GeoExtent| crate::GeoExtent::of_grid(&part);
    let window = crate::DemWindow { projected: part, geographic: &region };
    crate::Dem::open(path, &crate::LoadOptions::default(), Some(&window)).map(grid_of)
}

/// The grid of a DEM read from a raster.
fn grid_of(dem: crate::Dem) -> Grid {
    match dem {
        crate::Dem::Geographic(g) => g.grid,
        crate::Dem::Projected(crate::Terrain::Grid(g)) => g,
        crate::Dem::Projected(_) => panic!("a raster read as a mesh"),
    }
}

/// Reads the DEM at `path` whole, checks its sample (column c, row r) against `height(c, r)`
/// (`None` a hole), then `n` random windows of it ([`check_random_windows`]); returns how
/// many windows held samples.
pub(crate) fn check_whole_and_windows(
    path: &Path,
    height: &dyn Fn(usize, usize) -> Option<f64>,
    n: usize,
    seed: u64,
) -> usize {
    let r = crate::Dem::open(path, &crate::LoadOptions::default(), None);
    let whole = grid_of(r.unwrap_or_else(|e| panic!("{e}")));
    for r in 0..whole.rows {
        for c in 0..whole.cols {
            assert_eq!(whole.height(c, r), height(c, r), "{} ({c}, {r})", path.display());
        }
    }
    check_random_windows(path, &whole, n, seed)
}

/// Checks that `n` random windows of the DEM at `path` (regions from 30 % beyond its west
/// and south edges to 30 % beyond its east and north ones) read as `whole` (its whole grid)
/// cut to them, bit for bit (holes too), and that those missing it are refused; returns how
/// many windows held samples.
fn check_random_windows(path: &Path, whole: &Grid, n: usize, seed: u64) -> usize {
    let e = whole.extent();
    let (w, h) = (e.x_max_m - e.x_min_m, e.y_max_m - e.y_min_m);
    let mut rng = Rng(seed);
    let mut hits = 0;
    for _ in 0..n {
        let (x, y) =
            (e.x_min_m + (rng.unit() * 1.6 - 0.3) * w, e.y_min_m + (rng.unit() * 1.6 - 0.3) * h);
        let part = crate::Extent {
            x_min_m: x,
            x_max_m: x + rng.unit() * 0.7 * w,
            y_min_m: y,
            y_max_m: y + rng.unit() * 0.7 * h,
        };
        match (load_window(path, part), whole.window(&part)) {
            (Ok(got), Some(want)) => {
                // Debug prints every f64 so that it reads back to the same bits.
                assert_eq!(format!("{got:?}"), format!("{want:?}"), "{part}");
                for r in 0..got.rows {
                    for c in 0..got.cols {
                        let bits = |g: &Grid| g.height(c, r).map(f64::to_bits);
                        assert_eq!(bits(&got), bits(&want), "({c}, {r}) of {part}");
                    }
                }
                hits += 1;
            }
            (Err(e), None) => assert!(message(&e).contains("outside the DEM"), "{e}"),
            (got, want) => panic!("{part}: read {got:?}, cut {want:?}"),
        }
    }
    hits
}

/// Reads the window `part` of the large sparse DEM at `path` and checks that it holds
/// `size` (columns, rows) samples from sample `first` of the DEM, each `height` of its
/// (column, row) in the DEM; returns the window.
pub(crate) fn check_corridor(
    path: &Path,
    part: crate::Extent,
    (first, size): ((usize, usize), (usize, usize)),
    height: &dyn Fn(usize, usize) -> f32,
) -> Grid {
    let g = load_window(path, part).unwrap();
    assert_eq!((g.cols, g.rows, g.first_sample()), (size.0, size.1, first), "{part}");
    for r in 0..g.rows {
        for c in 0..g.cols {
            let (dc, dr) = (first.0 + c, first.1 + r);
            assert_eq!(g.height(c, r), Some(f64::from(height(dc, dr))), "({dc}, {dr})");
        }
    }
    g
}

/// The first sample (north-west) of [`check_west_twin`]'s products, deg east and north.
pub(crate) const TWIN_FIRST_DEG: (f64, f64) = (137.4, -4.6);

/// Checks a reader's west-positive longitudes: `write(samples, step, west)` writes the 11 x 11
/// float32 `samples` (row-major from [`TWIN_FIRST_DEG`], `step` deg apart, rows going south),
/// about the meridian 90 deg east, written as 90 east-positive or, with `west`, as 270
/// west-positive. The west-positive product must read at the same east longitudes, latitudes
/// and heights ([`check_geographic`]; the heights grow eastward, so reversed columns would
/// show) and equal its east-positive twin to the bit, whole and windowed.
pub(crate) fn check_west_twin(write: &dyn Fn(&[f32], f64, bool) -> PathBuf) {
    let n = 11;
    let (step, height) = mars_slope(n, TWIN_FIRST_DEG.0);
    let z = samples(n, TWIN_FIRST_DEG, step, &height);
    let (east, west) = (write(&z, step, false), write(&z, step, true));
    let whole =
        |path: &Path| match crate::Dem::open(path, &crate::LoadOptions::default(), None).unwrap() {
            crate::Dem::Geographic(g) => g,
            crate::Dem::Projected(_) => panic!("{} read as projected", path.display()),
        };
    let west_dem = whole(&west);
    check_geographic(&west_dem, TWIN_FIRST_DEG, step, &height);
    assert_eq!(format!("{:?}", west_dem.grid), format!("{:?}", whole(&east).grid));
    let e = west_dem.grid.extent();
    let part = crate::Extent {
        x_min_m: e.x_min_m + 2.5 * step,
        x_max_m: e.x_min_m + 6.5 * step,
        y_min_m: e.y_min_m + 1.5 * step,
        y_max_m: e.y_min_m + 4.5 * step,
    };
    let (a, b) = (load_window(&west, part).unwrap(), load_window(&east, part).unwrap());
    assert_eq!((a.cols, a.rows, a.first_sample()), (8, 7, (1, 4)));
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}
