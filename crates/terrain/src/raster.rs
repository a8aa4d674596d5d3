//! The limits and error helpers every raster reader shares, and the readers under one name.
//!
//! Each format has its own module: GeoTIFF in [`crate::geotiff`], ESRI ASCII grids in
//! [`crate::asc`], PNG heightmaps in [`crate::png_heightmap`], PDS3 in [`crate::pds3`], ISIS3
//! in [`crate::isis3`] and PDS4 in [`crate::pds4`]; the first three are re-exported here.
//!
//! Every reader returns a [`TerrainError`] naming the file, what is wrong with it and what was
//! expected; none panics on any file content. Heights are metres; positions are the projected
//! x (east) and y (north) of each sample, in metres, exactly as the file's geo-referencing gives
//! them (f64 throughout, so UTM-sized origins keep sub-millimetre positions).
//!
//! Rasters are limited to [`MAX_SAMPLES`] samples, so that a corrupt header cannot ask for an
//! unbounded allocation.

use std::io;
use std::path::Path;

pub use crate::asc::read_asc;
pub use crate::geotiff::read_geotiff;
use crate::grid::{GridError, TerrainError};
pub use crate::png_heightmap::{PngScale, read_png};

/// The most samples (columns x rows) a raster may hold: 2^28, e.g. 16 384 x 16 384, which is
/// 2 GiB of heights in memory.
pub const MAX_SAMPLES: usize = 1 << 28;

pub(crate) fn io_error(path: &Path, source: io::Error) -> TerrainError {
    TerrainError::Io { path: path.to_owned(), source }
}

pub(crate) fn grid_error(path: &Path, error: GridError) -> TerrainError {
    TerrainError::format(path, format!("not a usable height grid: {error}"))
}

/// Whether `cols` x `rows` samples are within [`MAX_SAMPLES`].
pub(crate) fn check_size(path: &Path, cols: usize, rows: usize) -> Result<usize, TerrainError> {
    match cols.checked_mul(rows) {
        Some(n) if n <= MAX_SAMPLES => Ok(n),
        _ => Err(TerrainError::format(
            path,
            format!(
                "the raster is {cols} x {rows} samples; at most {MAX_SAMPLES} samples are read \
                 (e.g. 16384 x 16384)"
            ),
        )),
    }
}

/// Whether a sample equals a no-data value given in text (exact, as both are parsed from text).
#[expect(clippy::float_cmp, reason = "no-data values are compared exactly, as GDAL does")]
pub(crate) fn same_text_value(v: f64, nodata: f64) -> bool {
    v == nodata
}
