//! What every raster reader shares: the limit on a raster's samples and the errors naming the
//! file (the readers themselves are under one name in [`crate::raster`]).

use std::io;
use std::path::Path;

use crate::grid::{FormatProblem, GridError, TerrainError};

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
        _ => Err(TerrainError::problem(
            path,
            FormatProblem::TooLarge { cols, rows, max: MAX_SAMPLES },
        )),
    }
}

/// Whether a sample equals a no-data value given in text (exact, as both are parsed from text).
#[expect(clippy::float_cmp, reason = "no-data values are compared exactly, as GDAL does")]
pub(crate) fn same_text_value(v: f64, nodata: f64) -> bool {
    v == nodata
}
