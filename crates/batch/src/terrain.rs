//! The terrains of a batch: each loaded once and shared by its missions, except a GeoTIFF too
//! large to hold whole, which each mission reads by its own corridor; a DEM in longitude and
//! latitude becomes, for each mission, its corridor in the local ENU frame about the mission.

use std::path::PathBuf;

use saltus_format::manifest::TerrainEntry;
use saltus_format::scenario::Scenario;
use saltus_geom::Chain;
use saltus_mission::{Geographic, MissionError, slice_and_chain};
use saltus_slice::Slice;
use saltus_terrain::{
    Dem, DemWindow, Extent, GeoExtent, GeographicDem, Grid, LoadOptions, Seam, Terrain,
    TerrainError,
};
use saltus_terrain::{GeoTiffHeader, PngScale, read_geotiff_header};

/// A GeoTIFF of more samples than this is read by each mission's corridor, never whole: the
/// limit of a whole read (2^28). (A corridor keeps the whole grid's indices, so its lines are
/// a whole load's byte for byte; a DEM a whole read holds is shared, not read per mission.)
pub const CORRIDOR_ABOVE_SAMPLES: usize = saltus_terrain::MAX_SAMPLES;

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
    /// Its size and geo-referencing (in degrees, with the body's radius, for a geographic
    /// GeoTIFF).
    pub header: GeoTiffHeader,
}

/// A terrain of a batch.
#[derive(Debug)]
pub enum BatchTerrain {
    /// Loaded whole, shared by every mission on it.
    Whole(Terrain),
    /// A GeoTIFF of which each mission reads only its corridor, as `saltus plan` does.
    Corridor(CorridorDem),
    /// A DEM in longitude and latitude loaded whole (a geographic GeoTIFF under the rule, a
    /// PDS4 product): each mission converts its corridor into the local ENU frame about it.
    Geographic(GeographicDem),
}

/// A mission's terrain, slice and chain: what `saltus_mission::Mission::prepare` makes of
/// it, on the batch's shared terrain where it has one.
pub struct Prepared<'a> {
    /// The scenario, its start and goal in the frame the mission is planned in.
    pub scenario: Scenario,
    /// The terrain it is planned on.
    pub terrain: Held<'a>,
    /// On a geographic DEM: the ENU frame, and s and g as given.
    pub geographic: Option<Geographic>,
    /// The slice from start to goal.
    pub slice: Slice,
    /// Its chain with the scenario's limits.
    pub chain: Chain,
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
                let c = CorridorDem { path: path.clone(), header };
                let e = header.extent();
                c.read_cell(0.5 * (e.x_min_m + e.x_max_m), 0.5 * (e.y_min_m + e.y_max_m))?;
                return Ok(Self::Corridor(c));
            }
        }
        let png = entry.raster.map(|r| PngScale {
            cell_size_m: r.cell_size,
            z_scale_m: r.z_scale,
            z_offset_m: r.z_offset,
        });
        Ok(match Dem::open(path, &LoadOptions { png }, None)? {
            Dem::Projected(t) => Self::Whole(t),
            Dem::Geographic(d) => Self::Geographic(d),
        })
    }

    /// The body's radius, m, of a DEM in longitude and latitude; `None` for one in metres.
    #[must_use]
    pub fn radius_m(&self) -> Option<f64> {
        match self {
            Self::Whole(_) => None,
            Self::Corridor(c) => c.header.radius_m,
            Self::Geographic(d) => Some(d.radius_m),
        }
    }

    /// The horizontal extent (x min, x max, y min, y max), m, or for a geographic DEM
    /// (longitude min, max, latitude min, max), deg: of a corridor DEM from its header, the
    /// same numbers as the whole grid's.
    #[must_use]
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let e = match self {
            Self::Whole(t) => return t.extent(),
            Self::Corridor(c) => c.header.extent(),
            Self::Geographic(d) => d.grid.extent(),
        };
        (e.x_min_m, e.x_max_m, e.y_min_m, e.y_max_m)
    }

    /// Of a DEM in longitude and latitude, `start` and `goal` with their longitudes in the
    /// DEM's own numbers as a mission on it takes them (`saltus_mission::on_dem_short_way`),
    /// or, for ends it refuses, each shifted by whole turns into the DEM's longitudes; `None`
    /// for a terrain in metres.
    #[must_use]
    pub fn geographic_ends(&self, start: [f64; 3], goal: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        let radius_m = self.radius_m()?;
        let (extent, lon_step_deg) = match self {
            Self::Whole(_) => return None,
            Self::Corridor(c) => (GeoExtent::of_grid(&c.header.extent()), c.header.spacing_m.0),
            Self::Geographic(d) => (d.extent(), d.grid.dx_m),
        };
        let seam = Seam::of(&extent, lon_step_deg);
        let ends = saltus_mission::on_dem_short_way(start, goal, &extent, seam, radius_m);
        Some(ends.unwrap_or_else(|_| {
            let on_dem = |p: [f64; 3]| [extent.wrap_lon_deg(p[0]), p[1], p[2]];
            (on_dem(start), on_dem(goal))
        }))
    }

    /// The height of the surface at (x, y) (for a geographic DEM longitude and latitude, deg),
    /// `None` off the terrain or over a hole: of a corridor DEM from the few samples around
    /// the point, bit for bit what the whole grid gives.
    ///
    /// # Errors
    /// The [`TerrainError`] of a window that cannot be read.
    pub fn height_at(&self, x: f64, y: f64) -> Result<Option<f64>, TerrainError> {
        match self {
            Self::Whole(t) => Ok(t.height_at(x, y)),
            Self::Corridor(c) => Ok(c.read_cell(x, y)?.height_at(x, y)),
            Self::Geographic(d) => Ok(d.grid.height_at(x, y)),
        }
    }

    /// The terrain, slice and chain of the mission of `scenario` (its start and goal in the
    /// terrain's coordinates), exactly what `saltus_mission::Mission::prepare` makes of it for
    /// `saltus plan`: on the shared terrain; on a corridor DEM's window under the mission's
    /// corridor, read for it; on a geographic DEM, its corridor converted into the local ENU
    /// frame about the mission (the scenario's start and goal then in that frame).
    ///
    /// # Errors
    /// The [`MissionError`] of the window, the frame, the slice or the rules.
    pub fn prepare(&self, mut scenario: Scenario) -> Result<Prepared<'_>, MissionError> {
        let (terrain, geographic) = match self {
            Self::Whole(t) => (Held::Shared(t), None),
            Self::Corridor(_) => {
                let m = saltus_mission::Mission::prepare(scenario)?;
                let terrain = Held::Own(m.terrain);
                let (scenario, geographic, slice, chain) =
                    (m.scenario, m.geographic, m.slice, m.chain);
                return Ok(Prepared { scenario, terrain, geographic, slice, chain });
            }
            Self::Geographic(dem) => {
                let (s, g, r) = (scenario.start, scenario.goal, dem.radius_m);
                let w = saltus_mission::geographic_corridor(s, g, r, &dem.extent());
                let grid = dem.cut(&w).map_err(MissionError::Terrain)?;
                let part = GeographicDem { grid, radius_m: dem.radius_m, path: dem.path.clone() };
                let part = saltus_mission::across_seam(s, g, part, |west| dem.cut(west))?;
                let (mesh, geo) = saltus_mission::in_enu(&mut scenario, &part)?;
                (Held::Own(mesh), Some(geo))
            }
        };
        let (slice, chain) = slice_and_chain(&scenario, &terrain)?;
        Ok(Prepared { scenario, terrain, geographic, slice, chain })
    }
}

impl CorridorDem {
    /// The window of the cell that holds (x, y) (the whole grid's cell, clamped as it clamps:
    /// far off the raster the window of its edge cell), which keeps the whole grid's indices:
    /// its height at (x, y) is the whole grid's.
    fn read_cell(&self, x: f64, y: f64) -> Result<Grid, TerrainError> {
        let h = &self.header;
        let ((x0, y0), (dx, dy)) = (h.origin_m, h.spacing_m);
        let (i, j) = ((x - x0) / dx, (y0 - y) / dy);
        let (i, j) = (if i.is_finite() { i } else { 0.0 }, if j.is_finite() { j } else { 0.0 });
        let c = i.floor().clamp(0.0, (h.cols - 2) as f64);
        let r = j.floor().clamp(0.0, (h.rows - 2) as f64);
        let cell = Extent {
            x_min_m: x0 + c * dx,
            x_max_m: x0 + (c + 1.0) * dx,
            y_min_m: y0 - (r + 1.0) * dy,
            y_max_m: y0 - r * dy,
        };
        let region = |_: f64, _: &GeoExtent| GeoExtent::of_grid(&cell);
        let window = DemWindow { projected: cell, geographic: &region };
        Ok(match Dem::open(&self.path, &LoadOptions::default(), Some(&window))? {
            Dem::Projected(Terrain::Grid(g)) => g,
            Dem::Geographic(d) => d.grid,
            Dem::Projected(Terrain::Mesh(_)) => {
                return Err(TerrainError::format(&self.path, "a GeoTIFF read as a mesh"));
            }
        })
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
