//! The vertical slice: terrain cut along the plane through the start s and the goal g,
//! projected to (u, z) with u the horizontal distance from s toward g, and reduced to its
//! upper envelope (what a hopper meets from above) between s and g.
//!
//! A height field is sliced by an exact walk along the cells the line crosses (cost in
//! proportion to those cells, not the grid); a mesh by cutting every triangle with the plane,
//! in f64 relative to s (no f32 anywhere, so UTM-sized coordinates keep their millimetres).
//!
//! ```
//! use saltus_slice::{slice, SliceTolerances};
//! use saltus_terrain::{Grid, Terrain};
//!
//! let heights = (0..5).flat_map(|_row| (0..5).map(|col| Some(0.5 * f64::from(col))));
//! let terrain = Terrain::from_grid(Grid::new(5, 5, (0.0, 4.0), (1.0, 1.0), heights).unwrap());
//! let s = slice(&terrain, [0.0, 2.0, 0.0], [4.0, 2.0, 2.0], &SliceTolerances::default()).unwrap();
//! assert_eq!(s.chain_start().z, 0.0);
//! assert!((s.length_m - 4.0).abs() < 1e-12);
//! ```

mod envelope;
pub mod rules;
mod walk;

use saltus_geom::Point2;
use saltus_terrain::{Extent, GeoExtent, Terrain, great_circle_m};

/// Tolerances of the slice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliceTolerances {
    /// Slice vertices closer than this in u are merged, m.
    pub merge_m: f64,
    /// How far s or g may sit above or below the surface, m.
    pub snap_m: f64,
    /// A first or last piece of the slice shorter than this (s or g this close to a DEM
    /// cell's edge) is merged into its neighbour, m: a take-off or landing so near a slope's
    /// break is judged by the slope it stands on beyond the break, not by a sliver of the cell
    /// before it, which would force a millimetre hop across the break.
    pub end_piece_m: f64,
}

/// [`SliceTolerances::end_piece_m`] by default, m.
pub const END_PIECE_M: f64 = 0.01;

impl Default for SliceTolerances {
    fn default() -> Self {
        Self { merge_m: 1e-6, snap_m: 1.0, end_piece_m: END_PIECE_M }
    }
}

/// Which end of the mission.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MissionEnd {
    /// The start s.
    Start,
    /// The goal g.
    Goal,
}

impl std::fmt::Display for MissionEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Start => "start",
            Self::Goal => "goal",
        })
    }
}

/// Why no slice could be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SliceError {
    /// A coordinate of s or g is not finite.
    #[error("start and goal must be finite")]
    NotFinite,
    /// s and g share their horizontal position: no vertical plane through both.
    #[error(
        "start and goal are at the same horizontal position: no vertical plane passes through both"
    )]
    SameHorizontalPosition,
    /// The line leaves the terrain.
    #[error("the line from start to goal leaves the terrain at u = {u_m:.3} m from the start")]
    OffTerrain {
        /// Where, m from s along s -> g.
        u_m: f64,
    },
    /// The start or the goal lies outside a height field's extent (checked before any walk,
    /// so that a far-away end costs nothing).
    #[error(
        "the {which} ({x_m}, {y_m}) is outside the terrain, which spans {extent}{}",
        match leaves_at_u_m {
            Some(u) => format!(
                ": the line from start to goal leaves the terrain at u = {u:.3} m from the start"
            ),
            None => String::new(),
        }
    )]
    OutsideExtent {
        /// Which end.
        which: MissionEnd,
        /// Its x, m.
        x_m: f64,
        /// Its y, m.
        y_m: f64,
        /// Where the line from s leaves the terrain, m from s along s -> g (for the goal only).
        leaves_at_u_m: Option<f64>,
        /// The terrain's extent, in its own units.
        extent: Extent,
    },
    /// The start or the goal lies outside a geographic DEM's extent (in its own degrees).
    #[error(
        "the {which} (longitude {lon_deg} deg, latitude {lat_deg} deg) is outside the terrain, which spans {extent}"
    )]
    OutsideGeographicExtent {
        /// Which end.
        which: MissionEnd,
        /// Its longitude, deg.
        lon_deg: f64,
        /// Its latitude, deg.
        lat_deg: f64,
        /// The DEM's extent, deg.
        extent: GeoExtent,
    },
    /// A mission on a geographic DEM whose ends are on it only the long way round: the
    /// shorter way crosses the DEM's western or eastern edge (the seam of a DEM all round the
    /// body), and the corridor cannot be cut across it.
    #[error(
        "the mission from longitude {start_lon_deg} deg to {goal_lon_deg} deg crosses the DEM's \
         edge at longitude {edge_lon_deg} deg ({extent}): its shorter way round is off the DEM, \
         and a corridor is cut from the DEM's longitudes without wrapping across its edges"
    )]
    AcrossLongitudeEdge {
        /// The start's longitude in the DEM's range, deg.
        start_lon_deg: f64,
        /// The goal's, deg.
        goal_lon_deg: f64,
        /// The edge the shorter way crosses, deg.
        edge_lon_deg: f64,
        /// The DEM's extent, deg.
        extent: GeoExtent,
    },
    /// The line crosses a hole (no data).
    #[error(
        "the line from start to goal crosses a hole (no data) at u = {u_m:.3} m from the start"
    )]
    Hole {
        /// Where, m from s along s -> g.
        u_m: f64,
    },
    /// s or g is farther from the surface than the tolerance.
    #[error(
        "the {which} is {offset_m:.3} m off the surface (z {z_m:.3} m, surface {surface_m:.3} m), more than the snap tolerance {tolerance_m} m"
    )]
    Snap {
        /// Which end.
        which: MissionEnd,
        /// Its z minus the surface's, m.
        offset_m: f64,
        /// Its z, m.
        z_m: f64,
        /// The surface's z there, m.
        surface_m: f64,
        /// The tolerance, m.
        tolerance_m: f64,
    },
}

/// A slice: the chain vertices in (u, z), the material of each segment, and the frame that
/// maps (u, z) back into the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Slice {
    /// s as given, world frame, m.
    pub start: [f64; 3],
    /// g as given, world frame, m.
    pub goal: [f64; 3],
    /// Heading psi of s -> g in the world x-y plane, rad, atan2(dy, dx).
    pub heading_rad: f64,
    /// Horizontal distance from s to g, m.
    pub length_m: f64,
    /// Chain vertices (u, z), u from 0 at s to `length_m` at g, strictly increasing.
    pub vertices: Vec<Point2>,
    /// The material id of each segment (`None` for a height field or an unnamed face).
    pub materials: Vec<Option<u32>>,
    /// s's z minus the surface's, m.
    pub start_offset_m: f64,
    /// g's z minus the surface's, m.
    pub goal_offset_m: f64,
}

impl Slice {
    /// The world point of chain point (u, z).
    #[must_use]
    pub fn world(&self, p: Point2) -> [f64; 3] {
        let (s, c) = self.heading_rad.sin_cos();
        [self.start[0] + p.x * c, self.start[1] + p.x * s, p.z]
    }

    /// s snapped onto the surface, in chain coordinates.
    #[must_use]
    pub fn chain_start(&self) -> Point2 {
        self.vertices[0]
    }

    /// g snapped onto the surface, in chain coordinates.
    #[must_use]
    pub fn chain_goal(&self) -> Point2 {
        self.vertices[self.vertices.len() - 1]
    }
}

/// How far beyond the s-g line's bounding box the terrain is loaded for a mission, m: room
/// for the 3-D check of each arc and for Monte Carlo flights drifting off the plane.
pub const CORRIDOR_MARGIN_M: f64 = 100.0;

/// The horizontal distance from the line through `start` and `goal` of the farthest of
/// `points`, m (0 for none): how much wider than the line's own a corridor must be to hold them.
#[must_use]
pub fn farthest_off_line_m(start: [f64; 3], goal: [f64; 3], points: &[[f64; 3]]) -> f64 {
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let length_m = dx.hypot(dy).max(f64::MIN_POSITIVE);
    points
        .iter()
        .map(|p| ((p[0] - start[0]) * dy - (p[1] - start[1]) * dx).abs() / length_m)
        .fold(0.0, f64::max)
}

/// How far a mission's corridor reaches beyond the bounding box of its s-g line of
/// `length_m`, m: [`CORRIDOR_MARGIN_M`] plus a quarter of the length.
#[must_use]
pub fn corridor_grow_m(length_m: f64) -> f64 {
    CORRIDOR_MARGIN_M + 0.25 * length_m
}

/// The region of the terrain a mission from `start` to `goal` uses: the bounding box of the
/// s-g line grown by [`CORRIDOR_MARGIN_M`] plus a quarter of the line's length on each side
/// (what `saltus plan` and `saltus run` load of a GeoTIFF).
#[must_use]
pub fn corridor(start: [f64; 3], goal: [f64; 3]) -> Extent {
    let grow = corridor_grow_m((goal[0] - start[0]).hypot(goal[1] - start[1]));
    Extent::around(start, goal, grow)
}

/// [`corridor`] for a DEM in longitude and latitude on a sphere of `radius_m`: `start` and
/// `goal` are [longitude deg, latitude deg, height m], and the bounding box of the two is
/// grown by the same distance in metres, as degrees of latitude and of longitude at the
/// latitude farthest from the equator it reaches (all longitudes when it reaches a pole).
#[must_use]
pub fn corridor_geographic(start: [f64; 3], goal: [f64; 3], radius_m: f64) -> GeoExtent {
    let grow_m = corridor_grow_m(great_circle_m(start, goal, radius_m));
    corridor_geographic_grown(start, goal, radius_m, grow_m)
}

/// [`corridor_geographic`] grown by `grow_m` rather than the mission's own margin (the region
/// of a route search, say).
#[must_use]
pub fn corridor_geographic_grown(
    start: [f64; 3],
    goal: [f64; 3],
    radius_m: f64,
    grow_m: f64,
) -> GeoExtent {
    let grow_rad = grow_m / radius_m;
    let lat_min_deg = start[1].min(goal[1]) - grow_rad.to_degrees();
    let lat_max_deg = start[1].max(goal[1]) + grow_rad.to_degrees();
    let widest_rad = lat_min_deg.abs().max(lat_max_deg.abs()).to_radians();
    let grow_lon_deg = if widest_rad < std::f64::consts::FRAC_PI_2 {
        (grow_rad / widest_rad.cos()).to_degrees()
    } else {
        f64::INFINITY
    };
    GeoExtent {
        lon_min_deg: start[0].min(goal[0]) - grow_lon_deg,
        lon_max_deg: start[0].max(goal[0]) + grow_lon_deg,
        lat_min_deg,
        lat_max_deg,
    }
}

/// Slices `terrain` along the vertical plane through `start` and `goal`.
///
/// # Errors
/// [`SliceError`]: degenerate s and g, a line that leaves the terrain or crosses a hole (with
/// its u), or s or g farther from the surface than `tol.snap_m`.
pub fn slice(
    terrain: &Terrain,
    start: [f64; 3],
    goal: [f64; 3],
    tol: &SliceTolerances,
) -> Result<Slice, SliceError> {
    if !start.iter().chain(goal.iter()).all(|c| c.is_finite()) {
        return Err(SliceError::NotFinite);
    }
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let length_m = dx.hypot(dy);
    if !(length_m > tol.merge_m) {
        return Err(SliceError::SameHorizontalPosition);
    }
    let heading_rad = dy.atan2(dx);
    if let Terrain::Grid(g) = terrain {
        check_extent(g, start, goal, length_m)?;
    }
    let (points, materials) = match terrain {
        Terrain::Grid(g) => walk::walk(g, start, goal, length_m)?,
        Terrain::Mesh(m) => envelope::cut(m, start, heading_rad, length_m, tol.merge_m)?,
    };
    let (vertices, materials) = merge(points, materials, tol.merge_m, length_m);
    let (vertices, materials) = merge_end_pieces(vertices, materials, tol.end_piece_m);
    let mut out = Slice {
        start,
        goal,
        heading_rad,
        length_m,
        start_offset_m: start[2] - vertices[0].z,
        goal_offset_m: goal[2] - vertices[vertices.len() - 1].z,
        vertices,
        materials,
    };
    for (which, offset_m, z_m) in [
        (MissionEnd::Start, out.start_offset_m, start[2]),
        (MissionEnd::Goal, out.goal_offset_m, goal[2]),
    ] {
        if !(offset_m.abs() <= tol.snap_m) {
            return Err(SliceError::Snap {
                which,
                offset_m,
                z_m,
                surface_m: z_m - offset_m,
                tolerance_m: tol.snap_m,
            });
        }
    }
    out.vertices.shrink_to_fit();
    Ok(out)
}

/// Both ends inside the grid, so that the walk crosses only the grid's cells; otherwise the
/// end that is outside, with the grid's extent and where the line leaves it.
fn check_extent(
    grid: &saltus_terrain::Grid,
    start: [f64; 3],
    goal: [f64; 3],
    length_m: f64,
) -> Result<(), SliceError> {
    let (s, g) = ((start[0], start[1]), (goal[0], goal[1]));
    let outside = |which, p: (f64, f64), leaves_at_u_m| SliceError::OutsideExtent {
        which,
        x_m: p.0,
        y_m: p.1,
        leaves_at_u_m,
        extent: grid.dem_extent(),
    };
    match grid.exit_parameter(s, g) {
        None => Err(outside(MissionEnd::Start, s, None)),
        Some(_) if grid.contains(g.0, g.1) => Ok(()),
        Some(t) => Err(outside(MissionEnd::Goal, g, Some(t * length_m))),
    }
}

/// Drops the vertex after s when the first piece is shorter than `end_m`, and the vertex before
/// g when the last is, while three vertices or more remain; the merged piece takes the material
/// of the longer one.
fn merge_end_pieces(
    mut vertices: Vec<Point2>,
    mut materials: Vec<Option<u32>>,
    end_m: f64,
) -> (Vec<Point2>, Vec<Option<u32>>) {
    if vertices.len() > 2 && vertices[1].x - vertices[0].x < end_m {
        vertices.remove(1);
        materials.remove(0);
    }
    let n = vertices.len();
    if n > 2 && vertices[n - 1].x - vertices[n - 2].x < end_m {
        vertices.remove(n - 2);
        materials.remove(n - 2);
    }
    (vertices, materials)
}

/// Merges vertices closer than `merge_m` in u (keeping the first of a run, and the exact ends
/// 0 and `length_m`), with `materials[i]` the material of the piece from point i to i + 1.
fn merge(
    points: Vec<Point2>,
    materials: Vec<Option<u32>>,
    merge_m: f64,
    length_m: f64,
) -> (Vec<Point2>, Vec<Option<u32>>) {
    let mut vertices: Vec<Point2> = Vec::with_capacity(points.len());
    let mut mats: Vec<Option<u32>> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        match vertices.last() {
            Some(last) if p.x - last.x <= merge_m => {}
            _ => {
                if !vertices.is_empty() {
                    mats.push(materials.get(i - 1).copied().flatten());
                }
                vertices.push(*p);
            }
        }
    }
    // The goal end is exact: the last point replaces a vertex merged into it.
    let several = vertices.len() > 1;
    if let (Some(last), Some(end)) = (vertices.last_mut(), points.last())
        && several
        && end.x >= length_m - merge_m
    {
        *last = Point2::new(length_m, end.z);
    }
    if vertices.len() == 1
        && let Some(end) = points.last()
    {
        vertices.push(Point2::new(length_m, end.z));
        mats.push(materials.last().copied().flatten());
    }
    drop_collinear(vertices, mats, merge_m)
}

/// Drops every vertex within `tol_m` (vertically) of the line through its neighbours where
/// both its segments have one material: it changes nothing a hop meets.
fn drop_collinear(
    vertices: Vec<Point2>,
    mats: Vec<Option<u32>>,
    tol_m: f64,
) -> (Vec<Point2>, Vec<Option<u32>>) {
    let mut kept: Vec<Point2> = Vec::with_capacity(vertices.len());
    let mut kept_mats: Vec<Option<u32>> = Vec::with_capacity(mats.len());
    // Points dropped since the last kept one: each must stay within the tolerance of the
    // chord that finally replaces them, not only of its own neighbours'.
    let mut dropped: Vec<Point2> = Vec::new();
    for (i, &p) in vertices.iter().enumerate() {
        if let (Some(&prev), Some(&next)) = (kept.last(), vertices.get(i + 1)) {
            let near = |q: &Point2| {
                let on_line = prev.z + (q.x - prev.x) * (next.z - prev.z) / (next.x - prev.x);
                (q.z - on_line).abs() <= tol_m
            };
            if mats.get(i - 1) == mats.get(i) && near(&p) && dropped.iter().all(near) {
                dropped.push(p);
                continue;
            }
        }
        if !kept.is_empty() {
            kept_mats.push(mats.get(i - 1).copied().flatten());
        }
        kept.push(p);
        dropped.clear();
    }
    (kept, kept_mats)
}
