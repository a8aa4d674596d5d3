//! The raster readers under one name, and the limit on their samples.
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
//!
//! [`TerrainError`]: crate::TerrainError

pub use crate::asc::read_asc;
pub use crate::geotiff::read_geotiff;
pub use crate::png_heightmap::{PngScale, read_png};
pub use crate::reader::MAX_SAMPLES;
