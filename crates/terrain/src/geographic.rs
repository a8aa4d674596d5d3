//! Geographic DEMs (longitude and latitude in degrees, heights in metres above a sphere) and the
//! local east-north-up (ENU) frame saltus plans them in.
//!
//! saltus plans in a flat frame with gravity along -z. For a geographic DEM that frame is the
//! local ENU frame about an origin on the body's sphere (radius R, from the file): x east, y
//! north, z up along the sphere's normal at the origin, metres. Each DEM sample (longitude
//! lon, latitude lat, height h) is the point at radius R + h along the sphere's normal at
//! (lon, lat), expressed in that frame exactly (no map projection, no small-angle series), so
//! distances, heights and slopes near the mission are the sphere's own. Gravity stays along
//! -z of the frame: at a distance d from the origin the true vertical is tilted from it by
//! d / R rad (3e-5 rad, 0.0017 deg, 50 m from the origin on Mars, R = 3 396 190 m).
//!
//! Latitudes are taken as on the sphere of the file's semi-major radius: a DEM on an ellipsoid
//! of flattening f is placed with scale errors of the order of f (0.6 % for Mars' IAU 2000
//! ellipsoid, 0.3 % for Earth's WGS 84); Mars DEMs of PDS and USGS are usually on the sphere of
//! 3 396 190 m, where this is exact.

use std::path::{Path, PathBuf};

use crate::grid::{Extent, Grid, TerrainError};
use crate::mesh::Mesh;

/// A region in longitude and latitude, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoExtent {
    /// Westernmost longitude, deg.
    pub lon_min_deg: f64,
    /// Easternmost longitude, deg.
    pub lon_max_deg: f64,
    /// Southernmost latitude, deg.
    pub lat_min_deg: f64,
    /// Northernmost latitude, deg.
    pub lat_max_deg: f64,
}

impl std::fmt::Display for GeoExtent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "longitude from {} to {} deg, latitude from {} to {} deg",
            self.lon_min_deg, self.lon_max_deg, self.lat_min_deg, self.lat_max_deg
        )
    }
}

impl GeoExtent {
    /// The extent of a grid whose x is the longitude and y the latitude, in degrees.
    #[must_use]
    pub fn of_grid(e: &Extent) -> Self {
        Self {
            lon_min_deg: e.x_min_m,
            lon_max_deg: e.x_max_m,
            lat_min_deg: e.y_min_m,
            lat_max_deg: e.y_max_m,
        }
    }

    /// The same region as an [`Extent`] of a grid in degrees (x the longitude, y the latitude).
    #[must_use]
    pub fn as_grid_extent(&self) -> Extent {
        Extent {
            x_min_m: self.lon_min_deg,
            x_max_m: self.lon_max_deg,
            y_min_m: self.lat_min_deg,
            y_max_m: self.lat_max_deg,
        }
    }

    /// Whether (longitude, latitude), degrees, is inside (on the edge counts as inside).
    #[must_use]
    pub fn contains(&self, lon_deg: f64, lat_deg: f64) -> bool {
        (self.lon_min_deg..=self.lon_max_deg).contains(&lon_deg)
            && (self.lat_min_deg..=self.lat_max_deg).contains(&lat_deg)
    }

    /// `lon_deg` shifted by whole turns into the extent's longitudes: itself when inside, else
    /// the first of `lon_deg + 360 k` at or east of the western edge (a DEM written from 179.5
    /// to 180.5 deg holds -179.8 deg as 180.2). Shifting by 360 deg is exact for longitudes
    /// of a few turns at most.
    #[must_use]
    pub fn wrap_lon_deg(&self, lon_deg: f64) -> f64 {
        if (self.lon_min_deg..=self.lon_max_deg).contains(&lon_deg) {
            return lon_deg;
        }
        let turns = ((self.lon_min_deg - lon_deg) / 360.0).ceil();
        if turns.is_finite() { lon_deg + 360.0 * turns } else { lon_deg }
    }
}

/// How far 360 deg may be from a whole number of a DEM's longitude spacings, in spacings, for
/// its columns to be taken as a whole turn.
pub const TURN_TOLERANCE_COLUMNS: f64 = 1e-6;

/// Where the columns of a DEM covering every longitude meet (its seam), in one of the two
/// ways such DEMs are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seam {
    /// The columns of one turn, 360 deg / the longitude spacing.
    pub turn_columns: usize,
    /// `false`: the DEM has `turn_columns` columns, its samples the centres of cells that
    /// tile the turn (MOLA MEGDR, LOLA LDEM, a PixelIsArea GeoTIFF from 0 or -180 deg), and the
    /// column after its last is its first, 360 deg east. `true`: it has one column more, the
    /// last on the first's meridian 360 deg east (samples on the cells' corners, a PixelIsPoint
    /// GeoTIFF from -180 to 180 deg), and the column after its last is its second.
    pub last_repeats_first: bool,
}

impl Seam {
    /// The seam of a DEM whose samples span `extent` every `lon_step_deg` of longitude: `None`
    /// unless its columns make one turn in either way [`Seam`] describes, to within
    /// `TURN_TOLERANCE_COLUMNS`.
    #[must_use]
    pub fn of(extent: &GeoExtent, lon_step_deg: f64) -> Option<Self> {
        let turn = 360.0 / lon_step_deg;
        let spans = (extent.lon_max_deg - extent.lon_min_deg) / lon_step_deg;
        let whole = turn.round();
        if !((turn - whole).abs() <= TURN_TOLERANCE_COLUMNS && whole >= 2.0 && spans.is_finite()) {
            return None;
        }
        let extra = spans.round() + 1.0 - whole;
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "checked >= 2")]
        let turn_columns = whole as usize;
        let last_repeats_first = match extra {
            e if e.abs() < 0.5 => false,
            e if (e - 1.0).abs() < 0.5 => true,
            _ => return None,
        };
        Some(Self { turn_columns, last_repeats_first })
    }
}

/// The most samples of a geographic DEM converted into a mesh: 2^22 (2048 x 2048), about
/// 0.5 GB of vertices, triangles and bins.
pub const MAX_MESH_SAMPLES: usize = 1 << 22;

/// A DEM in longitude and latitude: its samples and the body's radius.
#[derive(Clone, Debug, PartialEq)]
pub struct GeographicDem {
    /// The samples, x the longitude and y the latitude, both in **degrees** (the grid's `_m`
    /// fields hold degrees here), heights in metres above the sphere of `radius_m`.
    pub grid: Grid,
    /// The body's radius, m (the semi-major axis the file gives).
    pub radius_m: f64,
    /// The file.
    pub path: PathBuf,
}

impl GeographicDem {
    /// The extent of the whole DEM (also when `grid` is a window of it), degrees.
    #[must_use]
    pub fn extent(&self) -> GeoExtent {
        GeoExtent::of_grid(&self.grid.dem_extent())
    }

    /// The part of the DEM under `w` (the samples covering it and one more on each side).
    ///
    /// # Errors
    /// A [`TerrainError::Format`] giving the DEM's extent when `w` misses it or holds only
    /// holes.
    pub fn window(self, w: &GeoExtent) -> Result<Self, TerrainError> {
        let grid = self.cut(w)?;
        Ok(Self { grid, ..self })
    }

    /// [`GeographicDem::window`] of a DEM kept whole: the window's grid (a window of the same
    /// DEM, its samples at the same positions, bit for bit).
    ///
    /// # Errors
    /// As [`GeographicDem::window`].
    pub fn cut(&self, w: &GeoExtent) -> Result<Grid, TerrainError> {
        self.grid.window(&w.as_grid_extent()).ok_or_else(|| {
            TerrainError::format(
                &self.path,
                format!(
                    "the mission's corridor ({w}) is outside the DEM ({}) or holds only holes",
                    self.extent()
                ),
            )
        })
    }

    /// Where the DEM's columns meet, when they cover every longitude ([`Seam::of`]).
    #[must_use]
    pub fn seam(&self) -> Option<Seam> {
        Seam::of(&self.extent(), self.grid.dx_m)
    }

    /// This window, which reaches the DEM's eastern edge, continued eastward across the seam
    /// of a DEM all round the body by `west`, a window of the same DEM and rows from its first
    /// column: at most `most_columns` of `west`'s columns 360 deg east (the meridian a
    /// repeated last column holds only once, from this window), at the DEM's origin plus their
    /// continued index times the spacing, so that the corridor's mesh is continuous across
    /// the seam.
    ///
    /// # Errors
    /// A [`TerrainError::Format`] naming the file when the DEM is not all round the body, this
    /// window stops short of its eastern edge, or `west` does not start at its first column
    /// of the same rows.
    pub fn continued(self, west: &Grid, most_columns: usize) -> Result<Self, TerrainError> {
        let last = self.grid.first_sample().0 + self.grid.cols - 1;
        let joined = self.seam().and_then(|seam| {
            let skip = (last + 1).checked_sub(seam.turn_columns)?;
            let west_first = west.first_sample().0 == 0;
            let at_edge = skip == usize::from(seam.last_repeats_first);
            let taken = skip..west.cols.min(skip.saturating_add(most_columns));
            (west_first && at_edge).then(|| self.grid.followed_by(west, taken)).flatten()
        });
        let grid = joined.ok_or_else(|| {
            TerrainError::format(
                &self.path,
                format!(
                    "the mission's corridor cannot be continued across the DEM's seam ({}): \
                     its columns do not make one turn of longitude, or the two pieces read \
                     do not meet there",
                    self.extent()
                ),
            )
        })?;
        Ok(Self { grid, ..self })
    }

    /// The DEM in the ENU frame `frame` as a triangle mesh: every sample converted exactly
    /// ([`EnuFrame::to_enu`]), two triangles per cell split along the north-west to
    /// south-east diagonal as a projected [`Grid`] is, none where a corner is a hole.
    ///
    /// # Errors
    /// A [`TerrainError::Format`] naming the file when no triangle is left.
    pub fn to_mesh(&self, frame: &EnuFrame) -> Result<Mesh, TerrainError> {
        let g = &self.grid;
        if g.cols.saturating_mul(g.rows) > MAX_MESH_SAMPLES {
            return Err(TerrainError::format(
                &self.path,
                format!(
                    "the mission's corridor covers {} x {} samples of the geographic DEM ({}); \
                     at most {MAX_MESH_SAMPLES} are converted into the mission's frame: is the \
                     start or the goal outside the DEM, or the mission too long for its \
                     resolution?",
                    g.cols,
                    g.rows,
                    self.extent()
                ),
            ));
        }
        let mut index = vec![u32::MAX; g.cols * g.rows];
        let mut vertices = Vec::new();
        for r in 0..g.rows {
            for c in 0..g.cols {
                if let Some(h) = g.height(c, r) {
                    let (lon, lat) = g.position(c, r);
                    // A pole is one point whatever the longitude: every sample of the row is
                    // put there exactly, so that the cells around it close.
                    #[expect(clippy::float_cmp, reason = "only a sample exactly at the pole")]
                    let lon = if lat.abs() == 90.0 { 0.0 } else { lon };
                    index[r * g.cols + c] = u32::try_from(vertices.len()).map_err(|_| {
                        TerrainError::format(&self.path, "too many samples for a mesh")
                    })?;
                    vertices.push(frame.to_enu(lon.to_radians(), lat.to_radians(), h));
                }
            }
        }
        let mut triangles = Vec::new();
        let at = |c: usize, r: usize| Some(index[r * g.cols + c]).filter(|&i| i != u32::MAX);
        for r in 0..g.rows - 1 {
            for c in 0..g.cols - 1 {
                let (nw, ne, sw, se) = (at(c, r), at(c + 1, r), at(c, r + 1), at(c + 1, r + 1));
                if let (Some(a), Some(b), Some(d)) = (nw, se, ne) {
                    triangles.push([a, b, d]);
                }
                if let (Some(a), Some(b), Some(d)) = (nw, sw, se) {
                    triangles.push([a, b, d]);
                }
            }
        }
        let materials = vec![None; triangles.len()];
        Mesh::new(vertices, triangles, materials, Vec::new()).map_err(|e| {
            TerrainError::format(&self.path, format!("the mission's corridor has no surface: {e}"))
        })
    }
}

/// A local east-north-up frame on a sphere: the origin on the sphere (height 0), x east, y
/// north, z up, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnuFrame {
    /// The origin's longitude, rad.
    pub origin_lon_rad: f64,
    /// The origin's latitude, rad.
    pub origin_lat_rad: f64,
    /// The sphere's radius, m.
    pub radius_m: f64,
    east: [f64; 3],
    north: [f64; 3],
    up: [f64; 3],
}

/// The unit normal of the sphere at (lon, lat), rad, in body-fixed coordinates.
fn normal(lon_rad: f64, lat_rad: f64) -> [f64; 3] {
    let ((so, co), (sa, ca)) = (lon_rad.sin_cos(), lat_rad.sin_cos());
    [ca * co, ca * so, sa]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl EnuFrame {
    /// The frame about (lon, lat), rad, on the sphere of `radius_m`.
    #[must_use]
    pub fn new(origin_lon_rad: f64, origin_lat_rad: f64, radius_m: f64) -> Self {
        let ((so, co), (sa, ca)) = (origin_lon_rad.sin_cos(), origin_lat_rad.sin_cos());
        Self {
            origin_lon_rad,
            origin_lat_rad,
            radius_m,
            east: [-so, co, 0.0],
            north: [-sa * co, -sa * so, ca],
            up: [ca * co, ca * so, sa],
        }
    }

    /// The frame about the midpoint of `a` and `b` (longitude, latitude, rad) on the sphere:
    /// the point halfway along the great circle between them; `None` when they are antipodal
    /// or not finite. Its longitude is kept within 180 deg of `a`'s.
    #[must_use]
    pub fn about(a: (f64, f64), b: (f64, f64), radius_m: f64) -> Option<Self> {
        let (na, nb) = (normal(a.0, a.1), normal(b.0, b.1));
        let m = [na[0] + nb[0], na[1] + nb[1], na[2] + nb[2]];
        let len = dot(m, m).sqrt();
        if !(len > 1e-9) {
            return None;
        }
        let lat = (m[2] / len).clamp(-1.0, 1.0).asin();
        let lon = a.0 + wrap_pi(m[1].atan2(m[0]) - a.0);
        Some(Self::new(lon, lat, radius_m))
    }

    /// The ENU point of (lon, lat) rad at height `h_m` above the sphere, m.
    #[must_use]
    pub fn to_enu(&self, lon_rad: f64, lat_rad: f64, h_m: f64) -> [f64; 3] {
        let n = normal(lon_rad, lat_rad);
        // (R + h) n - R up, written so that no 3e6 m coordinates cancel.
        let r = self.radius_m + h_m;
        let d = [
            r * (n[0] - self.up[0]) + h_m * self.up[0],
            r * (n[1] - self.up[1]) + h_m * self.up[1],
            r * (n[2] - self.up[2]) + h_m * self.up[2],
        ];
        [dot(d, self.east), dot(d, self.north), dot(d, self.up)]
    }

    /// The longitude and latitude (rad) and height (m) of ENU point `p`; the longitude within
    /// 180 deg of the origin's.
    #[must_use]
    pub fn to_geographic(&self, p: [f64; 3]) -> (f64, f64, f64) {
        let z = self.radius_m + p[2];
        let body = [
            p[0] * self.east[0] + p[1] * self.north[0] + z * self.up[0],
            p[0] * self.east[1] + p[1] * self.north[1] + z * self.up[1],
            p[0] * self.east[2] + p[1] * self.north[2] + z * self.up[2],
        ];
        let horizontal = body[0].hypot(body[1]);
        let lat = body[2].atan2(horizontal);
        let lon = self.origin_lon_rad + wrap_pi(body[1].atan2(body[0]) - self.origin_lon_rad);
        // |p + R up| - R, without cancelling R: (|q|^2 - R^2) / (|q| + R).
        let q2 = dot(p, p) + 2.0 * self.radius_m * p[2];
        let h = q2 / (dot(body, body).sqrt() + self.radius_m);
        (lon, lat, h)
    }

    /// [`EnuFrame::to_enu`] of [longitude deg, latitude deg, height m].
    #[must_use]
    pub fn to_enu_deg(&self, p: [f64; 3]) -> [f64; 3] {
        self.to_enu(p[0].to_radians(), p[1].to_radians(), p[2])
    }

    /// [`EnuFrame::to_geographic`] as [longitude deg, latitude deg, height m].
    #[must_use]
    pub fn to_geographic_deg(&self, p: [f64; 3]) -> [f64; 3] {
        let (lon, lat, h) = self.to_geographic(p);
        [lon.to_degrees(), lat.to_degrees(), h]
    }
}

/// An angle brought into [-pi, pi).
fn wrap_pi(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// A [`GeographicDem`] from a grid in degrees and the radius the file gives.
///
/// # Errors
/// A [`TerrainError::Format`] when a row of samples lies past a pole (a latitude beyond +-90 deg
/// by more than [`POLE_SLACK_DEG`]): the file's geo-referencing is wrong, and no point there
/// exists to plan on.
pub(crate) fn dem(path: &Path, grid: Grid, radius_m: f64) -> Result<GeographicDem, TerrainError> {
    let e = GeoExtent::of_grid(&grid.dem_extent());
    if !(e.lat_min_deg >= -90.0 - POLE_SLACK_DEG && e.lat_max_deg <= 90.0 + POLE_SLACK_DEG) {
        return Err(TerrainError::format(
            path,
            format!(
                "its samples span latitudes {} to {} deg, past a pole: the geo-referencing \
                 (pixel size or corner in degrees) puts rows where no latitude is",
                e.lat_min_deg, e.lat_max_deg
            ),
        ));
    }
    Ok(GeographicDem { grid, radius_m, path: path.to_owned() })
}

/// How far past +-90 deg a row of samples may lie and still be taken as the pole's (the
/// rounding of a corner and a pixel size in degrees), deg.
pub const POLE_SLACK_DEG: f64 = 1e-9;

/// The great-circle distance between [longitude deg, latitude deg, ..] points `a` and `b` on
/// the sphere of `radius_m`, m (the haversine).
#[must_use]
pub fn great_circle_m(a: [f64; 3], b: [f64; 3], radius_m: f64) -> f64 {
    let (lon_a, lat_a) = (a[0].to_radians(), a[1].to_radians());
    let (lon_b, lat_b) = (b[0].to_radians(), b[1].to_radians());
    let hav = ((lat_b - lat_a) / 2.0).sin().powi(2)
        + lat_a.cos() * lat_b.cos() * ((lon_b - lon_a) / 2.0).sin().powi(2);
    2.0 * radius_m * hav.sqrt().clamp(0.0, 1.0).asin()
}

/// The [`crate::Dem`] of a grid a reader gave (the whole DEM or a window of it): in projected
/// metres when `radius_m` is `None`, else in degrees on the sphere of `radius_m`.
///
/// # Errors
/// As [`dem`], for a grid in degrees.
pub(crate) fn as_dem(
    path: &Path,
    grid: Grid,
    radius_m: Option<f64>,
) -> Result<crate::Dem, TerrainError> {
    Ok(match radius_m {
        None => crate::Dem::Projected(crate::Terrain::Grid(grid)),
        Some(r) => crate::Dem::Geographic(dem(path, grid, r)?),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use super::*;

    const MARS_M: f64 = 3_396_190.0;

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }

    #[test]
    fn the_origin_is_zero_and_points_go_back_to_where_they_came_from() {
        let f = EnuFrame::new(137.4_f64.to_radians(), (-4.6_f64).to_radians(), MARS_M);
        let o = f.to_enu(f.origin_lon_rad, f.origin_lat_rad, 0.0);
        assert!(o.iter().all(|v| v.abs() < 1e-9), "{o:?}");
        let up = f.to_enu(f.origin_lon_rad, f.origin_lat_rad, -2500.0);
        assert!(up[0].abs() < 1e-9 && up[1].abs() < 1e-9 && (up[2] + 2500.0).abs() < 1e-9);
        for p in [[137.401, -4.6, 10.0], [137.399, -4.602, -3000.5], [137.4, -4.59, 0.0]] {
            let back = f.to_geographic_deg(f.to_enu_deg(p));
            assert!((back[0] - p[0]).abs() < 1e-12 && (back[1] - p[1]).abs() < 1e-12, "{back:?}");
            assert!((back[2] - p[2]).abs() < 1e-8, "{back:?} vs {p:?}");
        }
        // East is +x and north +y.
        let e = f.to_enu_deg([137.401, -4.6, 0.0]);
        let n = f.to_enu_deg([137.4, -4.599, 0.0]);
        assert!(e[0] > 50.0 && e[1].abs() < 1e-3 && n[1] > 50.0 && n[0].abs() < 1e-9);
    }

    #[test]
    fn a_100_m_line_on_mars_is_r_times_its_central_angle() {
        // Two points 100 m apart along a great circle, heading north-east, about their midpoint.
        let angle = 100.0 / MARS_M;
        let (lat0, lon0) = ((-4.6_f64).to_radians(), 137.4_f64.to_radians());
        let along = |t: f64| {
            let (dn, de) = (t * angle * 0.6, t * angle * 0.8);
            (lon0 + de / lat0.cos(), lat0 + dn)
        };
        let (a, b) = (along(-0.5), along(0.5));
        let f = EnuFrame::about(a, b, MARS_M).unwrap();
        let (pa, pb) = (f.to_enu(a.0, a.1, 0.0), f.to_enu(b.0, b.1, 0.0));
        // The central angle, by the haversine.
        let hav = ((b.1 - a.1) / 2.0).sin().powi(2)
            + a.1.cos() * b.1.cos() * ((b.0 - a.0) / 2.0).sin().powi(2);
        let central = 2.0 * hav.sqrt().asin();
        let arc = MARS_M * central;
        assert!((dist(pa, pb) - arc).abs() <= 1e-6 * arc, "{} vs {arc}", dist(pa, pb));
        // The ends are symmetric about the origin, both the sphere's drop below it.
        let drop = MARS_M * (1.0 - (central / 2.0).cos());
        for p in [pa, pb] {
            assert!((p[2] + drop).abs() < 1e-9, "{p:?} {drop}");
        }
        assert!((pa[0] + pb[0]).abs() < 1e-8 && (pa[1] + pb[1]).abs() < 1e-8, "{pa:?} {pb:?}");
        assert!(EnuFrame::about((0.0, 0.0), (std::f64::consts::PI, 0.0), MARS_M).is_none());
    }

    #[test]
    fn rows_past_a_pole_are_refused_and_the_pole_itself_is_not() {
        // Rows 0.5 deg apart from 89 deg north: the third is the pole, the fourth past it.
        let rows = |n: usize| {
            Grid::new(2, n, (10.0, 89.0 + 0.5 * (n - 1) as f64), (0.5, 0.5), vec![Some(0.0); 2 * n])
                .unwrap()
        };
        assert!(dem(Path::new("cap.img"), rows(3), MARS_M).is_ok());
        let Err(TerrainError::Format { path, problem }) =
            dem(Path::new("cap.img"), rows(4), MARS_M)
        else {
            panic!("rows past the pole were taken");
        };
        assert_eq!(path, Path::new("cap.img"));
        let message = problem.to_string();
        assert!(message.contains("latitudes 89 to 90.5 deg, past a pole"), "{message}");
    }

    /// A DEM of `cols` x 3 samples from longitude `lon0_deg` every `step_deg`, latitude 1 to
    /// -1 deg, each height 10 x its column plus its row.
    fn band(cols: usize, lon0_deg: f64, step_deg: f64) -> GeographicDem {
        let z = (0..3).flat_map(|r| (0..cols).map(move |c| Some((10 * c + r) as f64)));
        let g = Grid::new(cols, 3, (lon0_deg, 1.0), (step_deg, 1.0), z).unwrap();
        dem(Path::new("band.img"), g, MARS_M).unwrap()
    }

    #[test]
    fn a_dem_all_round_the_body_is_known_by_its_columns_in_either_pixel_convention() {
        let seam = |cols, lon0, step| band(cols, lon0, step).seam();
        // Sample centres of cells tiling the turn (MEGDR), from 0 or from -180 deg.
        let centres = Seam { turn_columns: 4, last_repeats_first: false };
        assert_eq!(seam(4, 45.0, 90.0), Some(centres));
        assert_eq!(seam(4, -135.0, 90.0), Some(centres));
        assert_eq!(seam(1440, 0.125, 0.25), Some(Seam { turn_columns: 1440, ..centres }));
        // Samples on the corners: the last column on the first's meridian.
        assert_eq!(seam(5, -180.0, 90.0), Some(Seam { turn_columns: 4, last_repeats_first: true }));
        // Short of a turn, past it by more than a column, or a spacing that does not divide it.
        assert_eq!(seam(3, 45.0, 90.0), None);
        assert_eq!(seam(6, 0.0, 90.0), None);
        assert_eq!(seam(5, 0.0, 70.0), None);
        assert_eq!(seam(4, 45.0, 90.0 + 1e-3), None);
    }

    #[test]
    fn a_window_at_the_eastern_edge_is_continued_by_the_first_columns_360_deg_east() {
        let cut = |d: &GeographicDem, lon: (f64, f64)| {
            let w = GeoExtent {
                lon_min_deg: lon.0,
                lon_max_deg: lon.1,
                lat_min_deg: -1.0,
                lat_max_deg: 1.0,
            };
            d.cut(&w).unwrap()
        };
        // Centres at 45, 135, 225, 315 deg: columns 1 to 3 (a sample beyond the window on each
        // side), then 0 and 1 at 405 and 495 deg.
        let ring = band(4, 45.0, 90.0);
        let east = GeographicDem { grid: cut(&ring, (300.0, 320.0)), ..ring.clone() };
        assert_eq!(east.grid.first_sample().0, 1);
        let west = cut(&ring, (-50.0, 0.0));
        let joined = east.continued(&west, usize::MAX).unwrap();
        let g = &joined.grid;
        assert_eq!((g.cols, g.rows), (5, 3));
        for (c, (lon, from)) in
            [(135.0, 1), (225.0, 2), (315.0, 3), (405.0, 0), (495.0, 1)].into_iter().enumerate()
        {
            for r in 0..3 {
                assert_eq!(g.position(c, r), (lon, 1.0 - r as f64), "column {c}");
                assert_eq!(g.height(c, r), ring.grid.height(from, r), "column {c}");
            }
        }
        assert_eq!(joined.extent(), ring.extent());
        // At most one column: the first, 360 deg east.
        let east = GeographicDem { grid: cut(&ring, (300.0, 320.0)), ..ring.clone() };
        let one = east.continued(&cut(&ring, (-50.0, 100.0)), 1).unwrap();
        assert_eq!(one.grid.cols, 4);
        assert_eq!((one.grid.position(3, 2), one.grid.height(3, 2)), ((405.0, -1.0), Some(2.0)));
        // Corners at 0, 90, .., 360 deg: 360 deg is held once, from the last column.
        let corners = band(5, 0.0, 90.0);
        let east = GeographicDem { grid: cut(&corners, (300.0, 360.0)), ..corners.clone() };
        let joined = east.continued(&cut(&corners, (-60.0, 0.0)), usize::MAX).unwrap();
        let lons: Vec<f64> = (0..joined.grid.cols).map(|c| joined.grid.position(c, 0).0).collect();
        assert_eq!(lons, [180.0, 270.0, 360.0, 450.0]);
        assert_eq!(joined.grid.height(2, 1), corners.grid.height(4, 1));
        assert_eq!(joined.grid.height(3, 1), corners.grid.height(1, 1));
        // A window short of the eastern edge, or a DEM not all round, is not continued.
        let finer = band(8, 22.5, 45.0);
        let inner = GeographicDem { grid: cut(&finer, (100.0, 150.0)), ..finer.clone() };
        let e = inner.continued(&cut(&finer, (-50.0, 0.0)), usize::MAX).unwrap_err().to_string();
        assert!(
            e.contains("band.img") && e.contains("cannot be continued across the DEM's seam"),
            "{e}"
        );
        let part = band(3, 45.0, 90.0);
        assert!(part.clone().continued(&part.grid, usize::MAX).is_err());
    }

    #[test]
    fn a_dem_on_a_sphere_becomes_a_mesh_on_that_sphere() {
        // 21 x 11 samples, 1e-4 deg apart, all 2000 m below the datum: the mesh's vertices are
        // on the sphere of R - 2000 m, and the frame's up is the sphere's normal at the origin.
        let (cols, rows) = (21, 11);
        let g = Grid::new(cols, rows, (10.0, 45.0), (1e-4, 1e-4), vec![Some(-2000.0); 231]);
        let d = dem(Path::new("sphere.tif"), g.unwrap(), MARS_M).unwrap();
        let f = EnuFrame::new(10.001_f64.to_radians(), 44.9995_f64.to_radians(), MARS_M);
        let mesh = d.to_mesh(&f).unwrap();
        assert_eq!(mesh.vertices().len(), cols * rows);
        let centre = [0.0, 0.0, -MARS_M];
        for v in mesh.vertices() {
            assert!((dist(*v, centre) - (MARS_M - 2000.0)).abs() < 1e-8, "{v:?}");
        }
        let z = mesh.height_at(0.0, 0.0).unwrap();
        // The chord of a 7 m cell sags under 2e-6 m below the sphere.
        assert!((z + 2000.0).abs() < 1e-5, "{z}");
        // A hole drops the triangles that touch it.
        let mut h = vec![Some(0.0); 231];
        h[cols + 1] = None;
        let g = Grid::new(cols, rows, (10.0, 45.0), (1e-4, 1e-4), h).unwrap();
        let holed = dem(Path::new("h.tif"), g, MARS_M).unwrap().to_mesh(&f).unwrap();
        assert_eq!(holed.triangles().len(), mesh.triangles().len() - 6);
        // A corridor too large to convert is refused before any allocation.
        let g = Grid::new(2, 2, (10.0, 45.0), (1e-4, 1e-4), vec![Some(0.0); 4]).unwrap();
        let mut big = dem(Path::new("big.tif"), g, MARS_M).unwrap();
        big.grid.cols = 4096;
        big.grid.rows = 4096;
        let e = big.to_mesh(&f).unwrap_err().to_string();
        assert!(e.contains("big.tif") && e.contains("4096 x 4096 samples"), "{e}");
    }
}
