//! Terrain for saltus: triangle meshes from Wavefront OBJ (with per-face materials) and height
//! fields from raster DEMs (GeoTIFF, PDS3 `.IMG`, ISIS3 `.cub`, PDS4, ESRI ASCII grid, PNG), in
//! metres, world frame x east, y north, z up, in f64 throughout.
//!
//! ```
//! use saltus_terrain::{Grid, Terrain};
//!
//! // A 3 x 3 ramp rising 1 m per metre eastward.
//! let heights = (0..3).flat_map(|_row| (0..3).map(|col| Some(f64::from(col))));
//! let grid = Grid::new(3, 3, (0.0, 2.0), (1.0, 1.0), heights).unwrap();
//! let terrain = Terrain::from_grid(grid);
//! assert_eq!(terrain.height_at(1.5, 0.5), Some(1.5));
//! ```

mod asc;
mod bins;
mod geographic;
mod geotiff;
mod grid;
mod isis3;
mod mesh;
mod odl;
mod pds3;
mod pds4;
mod png_heightmap;
mod raster;
mod reader;
#[cfg(test)]
mod test_support;

use std::path::Path;

pub use geographic::{EnuFrame, GeoExtent, GeographicDem, MAX_MESH_SAMPLES, Seam, great_circle_m};
pub use geotiff::{GeoTiffHeader, read_geotiff_header};
pub use grid::{Expected, Extent, FormatProblem, Grid, GridError, TerrainError};
pub use mesh::{Mesh, MeshError};
pub use raster::{MAX_SAMPLES, PngScale};

/// A terrain surface: a height field or a triangle mesh.
#[derive(Clone, Debug)]
pub enum Terrain {
    /// A raster DEM, triangulated two triangles per cell (see [`Grid`]).
    Grid(Grid),
    /// A triangle mesh.
    Mesh(Mesh),
}

/// A DEM as read for a mission: terrain in metres, or a DEM in longitude and latitude.
#[derive(Clone, Debug)]
pub enum Dem {
    /// Projected metres (or a mesh): the world frame as it is.
    Projected(Terrain),
    /// Longitude and latitude degrees on a sphere.
    Geographic(GeographicDem),
}

/// The part of a DEM a mission needs, in the DEM's own coordinates.
pub struct DemWindow<'a> {
    /// For a DEM in projected metres.
    pub projected: Extent,
    /// For a DEM in degrees: the region, from the body's radius (m) and the whole DEM's
    /// extent (deg).
    pub geographic: &'a dyn Fn(f64, &GeoExtent) -> GeoExtent,
}

/// How a raster terrain file is read: PNG heightmaps need their scale, the others describe
/// themselves.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadOptions {
    /// Scale of a 16-bit PNG heightmap.
    pub png: Option<raster::PngScale>,
}

impl Terrain {
    /// Terrain from a height field.
    #[must_use]
    pub fn from_grid(grid: Grid) -> Self {
        Self::Grid(grid)
    }

    /// Loads a terrain file by its extension: `.obj`, `.tif`/`.tiff`, `.asc`, `.png`, and
    /// `.img`/`.lbl` (PDS3), `.cub` (ISIS3), `.xml` (PDS4 label).
    ///
    /// # Errors
    /// [`TerrainError`] naming the file and what is wrong.
    pub(crate) fn load(path: &Path, options: &LoadOptions) -> Result<Self, TerrainError> {
        match lower_extension(path).as_deref() {
            Some("obj") => Mesh::read_obj(path).map(Self::Mesh),
            Some("tif" | "tiff") => raster::read_geotiff(path).map(Self::Grid),
            Some("asc") => raster::read_asc(path).map(Self::Grid),
            Some("img" | "lbl") => pds3::read_pds3(path).map(Self::Grid),
            Some("png") => {
                let scale = options.png.ok_or_else(|| {
                    TerrainError::format(
                        path,
                        "a PNG heightmap needs its cell size, z scale and z offset ([raster] in the scenario)",
                    )
                })?;
                raster::read_png(path, &scale).map(Self::Grid)
            }
            Some("cub") => isis3::read_isis3(path).map(Self::Grid),
            Some("xml") => pds4::read_pds4(path).map(Self::Grid),
            _ => Err(TerrainError::format(
                path,
                "unknown terrain format: expected .obj, .tif, .tiff, .asc, .png, .img or .lbl \
                 (PDS3), .cub (ISIS3), or .xml (a PDS4 label)",
            )),
        }
    }

    /// The height of the top surface at (x, y), `None` off the terrain or over a hole.
    #[must_use]
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        match self {
            Self::Grid(g) => g.height_at(x, y),
            Self::Mesh(m) => m.height_at(x, y),
        }
    }

    /// The lowest and highest heights, m, of the terrain's samples or vertices that lie in
    /// `region` (the same whether the terrain is a DEM read whole or a window of it that holds
    /// the region); (inf, -inf) when none does.
    #[must_use]
    pub fn height_range_m(&self, region: &Extent) -> (f64, f64) {
        let widen = |r: (f64, f64), z: f64| (r.0.min(z), r.1.max(z));
        let empty = (f64::INFINITY, f64::NEG_INFINITY);
        let inside = |x: f64, y: f64| {
            (region.x_min_m..=region.x_max_m).contains(&x)
                && (region.y_min_m..=region.y_max_m).contains(&y)
        };
        match self {
            Self::Grid(g) => {
                let (cols, rows) = g.index_window(region);
                rows.flat_map(move |r| cols.clone().map(move |c| (c, r)))
                    .filter(|&(c, r)| {
                        let (x, y) = g.position(c, r);
                        inside(x, y)
                    })
                    .filter_map(|(c, r)| g.height(c, r))
                    .fold(empty, widen)
            }
            Self::Mesh(m) => {
                m.vertices().iter().filter(|v| inside(v[0], v[1])).map(|v| v[2]).fold(empty, widen)
            }
        }
    }

    /// Names of the materials, indexed by material id.
    #[must_use]
    pub fn material_names(&self) -> &[String] {
        match self {
            Self::Grid(_) => &[],
            Self::Mesh(m) => m.material_names(),
        }
    }
}

impl Dem {
    /// Opens a terrain file of any format saltus reads, by its extension: `.obj` (a mesh),
    /// `.tif`/`.tiff`, `.asc`, `.png` (16-bit, with `options.png`), `.img`/`.lbl` (PDS3),
    /// `.cub` (ISIS3), `.xml` (a PDS4 label). Projected terrain comes whole, of a GeoTIFF only
    /// `window`'s [`DemWindow::projected`] part (its tiles or strips only are read, so a DEM
    /// larger than memory can be planned on); a DEM in longitude and
    /// latitude degrees (a GeoTIFF with GTModelTypeGeoKey = 2, a PDS4 product with Geographic
    /// coordinates or degrees per pixel, a PDS3 or ISIS3 simple cylindrical map) as a
    /// [`GeographicDem`] with its body's radius, of it only the part under
    /// [`DemWindow::geographic`] of that radius (of a PDS3, ISIS3 or PDS4 product only the
    /// samples under the window are read, of any of them in metres only those under
    /// [`DemWindow::projected`]).
    ///
    /// # Errors
    /// [`TerrainError`] naming the file and what is wrong (the tag, keyword or line it could not
    /// use); a [`TerrainError::Format`] giving the DEM's extent when the window misses it; for a
    /// geographic DEM, a [`TerrainError::Format`] naming
    /// the key when the body's radius cannot be found, and giving the DEM's extent in degrees
    /// when the window misses it.
    pub fn open(
        path: &Path,
        options: &LoadOptions,
        window: Option<&DemWindow>,
    ) -> Result<Dem, TerrainError> {
        match lower_extension(path).as_deref() {
            Some("tif" | "tiff") => geotiff::read_dem_window(path, window),
            Some("xml") => pds4::read_pds4_dem_window(path, window),
            Some("img" | "lbl") => pds3::read_pds3_dem(path, window),
            Some("cub") => isis3::read_isis3_dem(path, window),
            _ => Terrain::load(path, options).map(Dem::Projected),
        }
    }
}

impl Terrain {
    /// The horizontal extent (x min, x max, y min, y max), m.
    #[must_use]
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        match self {
            Self::Grid(g) => {
                let e = g.extent();
                (e.x_min_m, e.x_max_m, e.y_min_m, e.y_max_m)
            }
            Self::Mesh(m) => m.vertices().iter().fold(
                (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY),
                |e, v| (e.0.min(v[0]), e.1.max(v[0]), e.2.min(v[1]), e.3.max(v[1])),
            ),
        }
    }
}

/// The extension of `path` in lower case, by which a terrain file's format is told.
fn lower_extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the heights compared are the samples themselves")]

    use super::*;

    #[test]
    fn the_height_range_of_a_region_is_the_same_on_a_window_of_the_dem() {
        // Heights x * y on 40 x 30 samples of 2 m: the region holds x in [10, 30], y in [5, 21].
        let (cols, rows) = (40, 30);
        let heights = (0..rows).flat_map(|r| {
            (0..cols).map(move |c| Some(f64::from(c) * 2.0 * (f64::from(rows - 1 - r) * 2.0)))
        });
        let grid = Grid::new(40, 30, (0.0, 58.0), (2.0, 2.0), heights).unwrap();
        let region = Extent { x_min_m: 9.0, x_max_m: 31.0, y_min_m: 5.0, y_max_m: 21.0 };
        let whole = Terrain::from_grid(grid.clone());
        assert_eq!(whole.height_range_m(&region), (10.0 * 6.0, 30.0 * 20.0));
        let wide = Extent { x_min_m: 3.0, x_max_m: 40.0, y_min_m: 0.0, y_max_m: 30.0 };
        let window = Terrain::from_grid(grid.window(&wide).unwrap());
        assert_eq!(window.height_range_m(&region), whole.height_range_m(&region));
        let nowhere = Extent { x_min_m: 500.0, x_max_m: 600.0, y_min_m: 0.0, y_max_m: 1.0 };
        assert_eq!(whole.height_range_m(&nowhere), (f64::INFINITY, f64::NEG_INFINITY));
    }

    /// The scan of a region's index window finds what a scan of every sample finds: regions
    /// with edges on samples, between them, across the grid's edges and outside it, on a grid
    /// and on a window of it.
    #[test]
    fn the_height_range_scans_only_the_regions_window_and_misses_no_sample() {
        let heights =
            (0..23).flat_map(|r| (0..31).map(move |c| Some(f64::from((c * 7 + r * 13) % 17))));
        let grid = Grid::new(31, 23, (100.0, 200.0), (0.5, 0.75), heights).unwrap();
        let wide = Extent { x_min_m: 102.0, x_max_m: 114.0, y_min_m: 186.0, y_max_m: 199.0 };
        for g in [grid.clone(), grid.window(&wide).unwrap()] {
            let every = |r: &Extent| {
                let mut range = (f64::INFINITY, f64::NEG_INFINITY);
                for row in 0..g.rows {
                    for col in 0..g.cols {
                        let (x, y) = g.position(col, row);
                        let inside = (r.x_min_m..=r.x_max_m).contains(&x)
                            && (r.y_min_m..=r.y_max_m).contains(&y);
                        if let (true, Some(z)) = (inside, g.height(col, row)) {
                            range = (range.0.min(z), range.1.max(z));
                        }
                    }
                }
                range
            };
            let t = Terrain::from_grid(g.clone());
            for (x0, x1) in
                [(100.0, 100.0), (100.5, 103.0), (99.0, 101.26), (107.3, 120.0), (90.0, 95.0)]
            {
                for (y0, y1) in [(200.0, 200.0), (190.25, 191.5), (180.0, 199.9), (183.0, 230.0)] {
                    let r = Extent { x_min_m: x0, x_max_m: x1, y_min_m: y0, y_max_m: y1 };
                    assert_eq!(t.height_range_m(&r), every(&r), "{r:?}");
                }
            }
        }
    }
}
