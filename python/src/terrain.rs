//! `saltus.Terrain`: a raster DEM read by saltus's own readers, or a height field from a numpy
//! array; its heights as GDAL reads them (row 0 the northern row, holes NaN).

use std::path::PathBuf;
use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray as _, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use saltus_format::scenario::RasterFile;
use saltus_terrain::{Dem, Grid, LoadOptions, PngScale};

use crate::{Failure, Kind, detached};

/// A height field: its samples, where they stand and in which frame.
#[pyclass(module = "saltus", frozen)]
pub struct Terrain {
    /// The samples.
    pub(crate) grid: Arc<Grid>,
    /// The body's radius, m, of a DEM in longitude and latitude; `None` in projected metres.
    radius_m: Option<f64>,
    /// The file it was read from; `None` for an array.
    pub(crate) path: Option<PathBuf>,
    /// The PNG heightmap scale it was read with.
    pub(crate) png: Option<PngScale>,
}

/// The PNG scale of `Terrain.open`'s keywords: all three or none.
fn png_scale(
    cell_size: Option<f64>,
    z_scale: Option<f64>,
    z_offset: Option<f64>,
) -> Result<Option<PngScale>, Failure> {
    match (cell_size, z_scale, z_offset) {
        (None, None, None) => Ok(None),
        (Some(cell_size), Some(z_scale), Some(z_offset)) => {
            RasterFile { cell_size, z_scale, z_offset }
                .scale()
                .map(Some)
                .map_err(|e| Failure::of(Kind::Input, &e))
        }
        _ => Err(Failure::input(
            "raster: cell_size, z_scale and z_offset go together (a PNG heightmap's scale, as \
             the scenario's [raster] table)",
        )),
    }
}

/// The heights of `array` as f64, checked: two dimensions, real numbers, not empty. Integer,
/// float32 and non-contiguous arrays are converted.
fn heights_f64<'py>(array: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let np = array.py().import("numpy")?;
    let a = np
        .call_method1("asarray", (array,))
        .map_err(|e| Failure::input(format!("heights: not an array of numbers: {e}")))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let dtype = a.getattr("dtype")?.str()?.to_string();
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(Failure::input(format!(
            "heights: dtype {dtype} is not real numbers: expected floats or integers"
        ))
        .into());
    }
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 2 {
        return Err(Failure::input(format!(
            "heights: {ndim} dimensions, expected 2 (rows from north to south, columns from \
             west to east)"
        ))
        .into());
    }
    let size: usize = a.getattr("size")?.extract()?;
    if size == 0 {
        let shape = a.getattr("shape")?.str()?.to_string();
        return Err(Failure::input(format!("heights: empty, shape {shape}")).into());
    }
    let kwargs = pyo3::types::PyDict::new(array.py());
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let f = np.call_method("ascontiguousarray", (a,), Some(&kwargs))?;
    f.extract()
}

/// The cell size of `Terrain.from_array`: one number, or (dx, dy).
fn spacing(cell_size: &Bound<'_, PyAny>) -> Result<(f64, f64), Failure> {
    if let Ok(d) = cell_size.extract::<f64>() {
        return Ok((d, d));
    }
    cell_size.extract::<(f64, f64)>().map_err(|_| {
        Failure::input(format!(
            "cell_size: expected a number of m, or (dx, dy), got {}",
            cell_size.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string())
        ))
    })
}

#[pymethods]
impl Terrain {
    /// Reads a DEM of any raster format saltus reads (GeoTIFF, PDS3, ISIS3, PDS4, ESRI ASCII
    /// grid, 16-bit PNG with its scale).
    #[staticmethod]
    #[pyo3(signature = (path, *, cell_size=None, z_scale=None, z_offset=None))]
    fn open(
        py: Python<'_>,
        path: PathBuf,
        cell_size: Option<f64>,
        z_scale: Option<f64>,
        z_offset: Option<f64>,
    ) -> PyResult<Self> {
        let png = png_scale(cell_size, z_scale, z_offset)?;
        detached(py, move |_| {
            let dem = Dem::open(&path, &LoadOptions { png }, None)
                .map_err(|e| Failure::of(Kind::Input, &e))?;
            let (grid, radius_m) = match dem {
                Dem::Projected(saltus_terrain::Terrain::Grid(grid)) => (grid, None),
                Dem::Geographic(dem) => (dem.grid, Some(dem.radius_m)),
                Dem::Projected(saltus_terrain::Terrain::Mesh(_)) => {
                    return Err(Failure::input(format!(
                        "{}: a triangle mesh, not a raster DEM (a scenario plans on it by its \
                         path)",
                        path.display()
                    )));
                }
            };
            Ok(Self { grid: Arc::new(grid), radius_m, path: Some(path), png })
        })
    }

    /// A height field in projected metres from a 2-D array: row 0 the northern row, NaN for
    /// holes; `origin` the (x, y) of the centre of sample [0, 0], m.
    #[staticmethod]
    #[pyo3(signature = (heights, cell_size, origin=(0.0, 0.0)))]
    fn from_array(
        heights: &Bound<'_, PyAny>,
        cell_size: &Bound<'_, PyAny>,
        origin: (f64, f64),
    ) -> PyResult<Self> {
        let spacing = spacing(cell_size)?;
        let array = heights_f64(heights)?;
        let view = array.as_array();
        let (rows, cols) = view.dim();
        let samples = view.iter().map(|&z| (!z.is_nan()).then_some(z));
        let grid = Grid::new(cols, rows, origin, spacing, samples)
            .map_err(|e| Failure::input(format!("heights: {e}")))?;
        Ok(Self { grid: Arc::new(grid), radius_m: None, path: None, png: None })
    }

    /// The heights, (rows, columns) float64, row 0 the northern row, NaN for holes.
    #[getter]
    fn heights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = &self.grid;
        let array =
            Array2::from_shape_fn((g.rows, g.cols), |(r, c)| g.height(c, r).unwrap_or(f64::NAN));
        Ok(array.into_pyarray(py))
    }

    /// (rows, columns).
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.grid.rows, self.grid.cols)
    }

    /// GDAL's geotransform of the samples' cells: (x of the western edge, dx, 0, y of the
    /// northern edge, 0, -dy), in m (in degrees on a geographic DEM).
    #[getter]
    fn transform(&self) -> (f64, f64, f64, f64, f64, f64) {
        let g = &self.grid;
        (g.x0_m - 0.5 * g.dx_m, g.dx_m, 0.0, g.y0_m + 0.5 * g.dy_m, 0.0, -g.dy_m)
    }

    /// The (x, y) of the centre of sample [0, 0].
    #[getter]
    fn origin(&self) -> (f64, f64) {
        (self.grid.x0_m, self.grid.y0_m)
    }

    /// (dx, dy), the spacing of columns and rows.
    #[getter]
    fn cell_size(&self) -> (f64, f64) {
        (self.grid.dx_m, self.grid.dy_m)
    }

    /// "projected" (metres, x east, y north) or "geographic" (longitude and latitude degrees).
    #[getter]
    fn frame(&self) -> &'static str {
        if self.radius_m.is_some() { "geographic" } else { "projected" }
    }

    /// The body's radius, m, of a geographic DEM; None in projected metres.
    #[getter]
    fn radius_m(&self) -> Option<f64> {
        self.radius_m
    }

    /// The file it was read from; None for an array.
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.as_ref().map(|p| p.display().to_string())
    }

    fn __repr__(&self) -> String {
        let from = self.path.as_ref().map_or_else(|| "an array".to_owned(), |p| format!("{p:?}"));
        format!(
            "Terrain({} x {} samples, {}, from {from})",
            self.grid.rows,
            self.grid.cols,
            self.frame()
        )
    }
}
