//! The terrains of a batch: each loaded once and shared by its missions, except a GeoTIFF too
//! large to hold whole, which each mission reads by its own corridor.

use std::path::PathBuf;

use saltus_format::manifest::TerrainEntry;
use saltus_terrain::geotiff::{GeoTiffHeader, read_geotiff_header, read_geotiff_window};
use saltus_terrain::raster::PngScale;
use saltus_terrain::{Extent, LoadOptions, Terrain, TerrainError};

/// A GeoTIFF of more samples than this is read by each mission's corridor, never whole: the
/// limit of a whole read (2^28). (A corridor keeps the whole grid's indices, so its lines are
/// a whole load's byte for byte; a DEM a whole read holds is shared, not read per mission.)
pub const CORRIDOR_ABOVE_SAMPLES: usize = saltus_terrain::raster::MAX_SAMPLES;

/// Which terrains a batch reads by their missions' corridors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadRule {
    /// A GeoTIFF whose header counts more samples than this is read by corridors; every
    /// other terrain is loaded whole. `0`: every GeoTIFF by corridors (memory bounded by the
    /// corridors in flight whatever the size; lines as `saltus plan`'s and a whole load's,
    /// byte for byte); `usize::MAX`: none.
    pub corridor_above_samples: usize,
}

impl Default for LoadRule {
    fn default() -> Self {
        Self { corridor_above_samples: CORRIDOR_ABOVE_SAMPLES }
    }
}

/// A GeoTIFF read by corridors: its path and its header, nothing of its samples.
#[derive(Clone, Debug, PartialEq)]
pub struct CorridorDem {
    /// The file.
    pub path: PathBuf,
    /// Its size and geo-referencing.
    pub header: GeoTiffHeader,
}

/// A terrain of a batch.
#[derive(Debug)]
pub enum BatchTerrain {
    /// Loaded whole, shared by every mission on it.
    Whole(Terrain),
    /// A GeoTIFF of which each mission reads only its corridor, as `saltus plan` does.
    Corridor(CorridorDem),
}

impl BatchTerrain {
    /// The terrain of `entry` by `rule`: a GeoTIFF over the rule's sample count is checked
    /// (its header, and the samples of one small window at its centre, so that a file saltus
    /// cannot read stops the batch before any mission) but not read.
    ///
    /// # Errors
    /// The [`TerrainError`] of the load or of the checks.
    pub fn load(entry: &TerrainEntry, rule: &LoadRule) -> Result<Self, TerrainError> {
        let path = &entry.path;
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if matches!(ext.as_deref(), Some("tif" | "tiff")) {
            // A file whose header cannot be read is refused by the whole read below, with the
            // message `saltus plan` and earlier batches give for it.
            if let Ok(header) = read_geotiff_header(path)
                && header.samples() > rule.corridor_above_samples
            {
                let e = header.extent();
                let (x, y) = (0.5 * (e.x_min_m + e.x_max_m), 0.5 * (e.y_min_m + e.y_max_m));
                let centre = Extent { x_min_m: x, x_max_m: x, y_min_m: y, y_max_m: y };
                read_geotiff_window(path, Some(&centre))?;
                return Ok(Self::Corridor(CorridorDem { path: path.clone(), header }));
            }
        }
        let png = entry.raster.map(|r| PngScale {
            cell_size_m: r.cell_size,
            z_scale_m: r.z_scale,
            z_offset_m: r.z_offset,
        });
        Terrain::load(path, &LoadOptions { png }).map(Self::Whole)
    }

    /// The horizontal extent (x min, x max, y min, y max), m: of a corridor DEM from its
    /// header, the same numbers as the whole grid's.
    #[must_use]
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        match self {
            Self::Whole(t) => t.extent(),
            Self::Corridor(c) => {
                let e = c.header.extent();
                (e.x_min_m, e.x_max_m, e.y_min_m, e.y_max_m)
            }
        }
    }

    /// The height of the surface at (x, y), `None` off the terrain or over a hole: of a
    /// corridor DEM from the few samples around the point, bit for bit what the whole grid
    /// gives.
    ///
    /// # Errors
    /// The [`TerrainError`] of a window that cannot be read.
    pub fn height_at(&self, x: f64, y: f64) -> Result<Option<f64>, TerrainError> {
        match self {
            Self::Whole(t) => Ok(t.height_at(x, y)),
            Self::Corridor(c) => c.height_at(x, y),
        }
    }

    /// The terrain a mission from `start` to `goal` plans on: the shared one, or a corridor
    /// DEM's window under `saltus_slice::corridor(start, goal)`, exactly what
    /// `saltus_mission::Mission::prepare` reads for `saltus plan`.
    ///
    /// # Errors
    /// The [`TerrainError`] of the window (one that misses the DEM gives its extent).
    pub fn for_mission(&self, start: [f64; 3], goal: [f64; 3]) -> Result<Held<'_>, TerrainError> {
        match self {
            Self::Whole(t) => Ok(Held::Shared(t)),
            Self::Corridor(c) => {
                let corridor = saltus_slice::corridor(start, goal);
                let window =
                    Terrain::load_window(&c.path, &LoadOptions { png: None }, Some(&corridor))?;
                Ok(Held::Own(window))
            }
        }
    }
}

impl CorridorDem {
    /// The height at (x, y) from the window of the cell that holds it: a window keeps the
    /// whole grid's indices, so the cell, its fractions and its four samples are the whole
    /// grid's.
    fn height_at(&self, x: f64, y: f64) -> Result<Option<f64>, TerrainError> {
        let h = &self.header;
        let ((x0, y0), (dx, dy)) = (h.origin_m, h.spacing_m);
        let (i, j) = ((x - x0) / dx, (y0 - y) / dy);
        if !(i.is_finite() && j.is_finite()) {
            return Ok(None);
        }
        // The cell the whole grid would use (clamped as it clamps); far off the raster the
        // window of its edge cell answers None as the whole grid does.
        let c = i.floor().clamp(0.0, (h.cols - 2) as f64);
        let r = j.floor().clamp(0.0, (h.rows - 2) as f64);
        let cell = Extent {
            x_min_m: x0 + c * dx,
            x_max_m: x0 + (c + 1.0) * dx,
            y_min_m: y0 - (r + 1.0) * dy,
            y_max_m: y0 - r * dy,
        };
        Ok(read_geotiff_window(&self.path, Some(&cell))?.height_at(x, y))
    }
}

/// A mission's terrain: shared by the batch, or its own corridor window, dropped with it.
#[derive(Debug)]
pub enum Held<'a> {
    /// The batch's.
    Shared(&'a Terrain),
    /// The mission's own.
    Own(Terrain),
}

impl std::ops::Deref for Held<'_> {
    type Target = Terrain;

    fn deref(&self) -> &Terrain {
        match self {
            Self::Shared(t) => t,
            Self::Own(t) => t,
        }
    }
}
