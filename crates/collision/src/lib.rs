//! The collision world: the terrain near the vertical plane of a slice as parry triangles, the
//! world the 3-D check and the Monte Carlo's flights are cast against. [`TerrainCheck::check`]
//! tests every lifted arc against the real terrain, independent of the 2-D chain, so that it
//! catches slicing errors; [`TerrainCheck::cast`] is the ray cast a flight steps with.
//!
//! parry works in f32: the terrain around the path is recentred on s before conversion, so
//! UTM-sized coordinates lose nothing that matters (f32 resolves 0.1 mm at 1 km from s).
//!
//! A wide corridor is cast against through parry's tree (a `TriMesh`); one at most
//! [`STRIP_MAX_MARGIN_M`] wide each side, as the 3-D check's, through a strip of its triangles
//! ordered along the line, which gives the same times of impact (tested) and costs a sort
//! where the tree's build cost 8 % of a batch.

use std::collections::BTreeMap;

use nalgebra::Point3;
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{TriMesh, TriMeshBuilderError, Triangle};
use saltus_lift::Hop3d;
use saltus_slice::Slice;
use saltus_terrain::Terrain;

/// Tolerances of the 3-D check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainCheckTolerances {
    /// A terrain contact this close to the take-off or the landing point is that contact, m.
    pub end_m: f64,
    /// Longest horizontal step between arc samples, m (chords of a concave arc lie under it,
    /// so the check errs on the safe side by at most the chord's sagitta).
    pub step_m: f64,
}

impl Default for TerrainCheckTolerances {
    fn default() -> Self {
        Self { end_m: 0.02, step_m: 0.25 }
    }
}

/// Why a lifted plan fails the 3-D check.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckError {
    /// The terrain around the path has no triangles (it lies off the terrain).
    #[error("no terrain around the path to check against")]
    NoTerrain,
    /// parry refused the corridor mesh.
    #[error("the terrain around the path does not make a mesh: {0:?}")]
    Mesh(TriMeshBuilderError),
    /// An arc meets the terrain between its ends.
    #[error("hop {hop} meets the terrain mid-flight at [{:.3}, {:.3}, {:.3}] m", .point.x, .point.y, .point.z)]
    Collision {
        /// Hop number, from 1.
        hop: usize,
        /// Where, world frame, m.
        point: Point3<f64>,
    },
    /// An arc does not end where it says.
    #[error("hop {hop} ends {miss_m:.4} m from its landing point")]
    MissesLanding {
        /// Hop number, from 1.
        hop: usize,
        /// Distance, m.
        miss_m: f64,
    },
}

/// The terrain near the vertical plane of a slice as parry triangles, recentred on s.
pub struct TerrainCheck {
    index: Index,
    origin: Point3<f64>,
}

/// Corridors this narrow or narrower, each side of the line, are looked up as a strip of the
/// terrain's triangles around the line.
pub const STRIP_MAX_MARGIN_M: f64 = 2.0;

/// Where a segment's triangles are looked up.
enum Index {
    /// parry's tree, for a wide corridor: the replay's flights wander across it.
    Tree(Box<TriMesh>),
    /// A narrow corridor: parry's tree cost the batch 8 % of its instructions to build.
    Strip(Strip),
}

/// The triangles of a narrow corridor in order of where they start along the s -> g line: a
/// segment can meet only those whose stretch of the line overlaps its own.
struct Strip {
    /// By start: (start, end) along the line, (lowest, highest), m, and the triangle.
    triangles: Vec<(f64, f64, (f64, f64), Triangle)>,
    /// The longest stretch of a triangle along the line, m.
    longest_m: f64,
    /// cos, sin of the line's heading.
    along: (f64, f64),
}

/// Added to each end of a segment's stretch along the line and in height, m: over ten times
/// the spacing of parry's f32 coordinates a kilometre from s (6e-5 m), so that no triangle
/// that parry's own test, rounding included, could find hit is left out.
const STRIP_SLACK_M: f64 = 1e-3;

impl Strip {
    fn new(triangles: &[[Vector; 3]], heading_rad: f64) -> Self {
        let (sn, cs) = heading_rad.sin_cos();
        let along = (cs, sn);
        let range = |v: [f64; 3]| (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]));
        let mut triangles: Vec<(f64, f64, (f64, f64), Triangle)> = triangles
            .iter()
            .map(|&[a, b, c]| {
                let (lo, hi) = range([a, b, c].map(|p| Self::position(along, p)));
                let heights = range([a, b, c].map(|p| f64::from(p.z)));
                (lo, hi, heights, Triangle::new(a, b, c))
            })
            .collect();
        triangles.sort_by(|x, y| x.0.total_cmp(&y.0));
        let longest_m = triangles.iter().map(|t| t.1 - t.0).fold(0.0, f64::max);
        Self { triangles, longest_m, along }
    }

    fn position((cs, sn): (f64, f64), p: Vector) -> f64 {
        f64::from(p.x) * cs + f64::from(p.y) * sn
    }

    /// What parry's tree gives for the same triangles: the least time of impact up to 1 of
    /// any triangle the ray meets (each tested as the tree tests its leaves, with the best so
    /// far as the limit), when it is under 1.
    fn cast(&self, ray: &Ray) -> Option<f32> {
        let (ua, ub) = (
            Self::position(self.along, ray.origin),
            Self::position(self.along, ray.origin + ray.dir),
        );
        let (lo, hi) = (ua.min(ub) - STRIP_SLACK_M, ua.max(ub) + STRIP_SLACK_M);
        let first = self.triangles.partition_point(|t| t.0 < lo - self.longest_m);
        let (za, zb) = (f64::from(ray.origin.z), f64::from(ray.origin.z + ray.dir.z));
        let (low, high) = (za.min(zb) - STRIP_SLACK_M, za.max(zb) + STRIP_SLACK_M);
        let mut best: Option<f32> = None;
        for (start, end, heights, triangle) in &self.triangles[first..] {
            if *start > hi {
                break;
            }
            if *end < lo || heights.1 < low || heights.0 > high {
                continue;
            }
            if let Some(toi) = triangle.cast_local_ray(ray, best.unwrap_or(1.0), false) {
                best = Some(toi);
            }
        }
        best.filter(|&toi| toi < 1.0)
    }
}

/// `p` relative to `origin` in parry's f32: the one place the world's f64 meets parry.
fn parry_local(p: Point3<f64>, origin: Point3<f64>) -> Vector {
    let local = p - origin;
    Vector::new(local.x as f32, local.y as f32, local.z as f32)
}

impl TerrainCheck {
    /// The triangles of `terrain` within `margin_m` of the s -> g line (horizontally).
    ///
    /// # Errors
    /// [`CheckError`] when none are found or parry refuses them.
    pub fn around(terrain: &Terrain, slice: &Slice, margin_m: f64) -> Result<Self, CheckError> {
        Self::between(terrain, (slice.start, slice.goal), margin_m)
    }

    /// The triangles of `terrain` within `margin_m` (horizontally) of the line from `start` to
    /// `goal` (m, world), whether or not a slice can be cut along it (it may cross holes).
    ///
    /// # Errors
    /// As [`TerrainCheck::around`].
    pub fn between(
        terrain: &Terrain,
        (start, goal): ([f64; 3], [f64; 3]),
        margin_m: f64,
    ) -> Result<Self, CheckError> {
        let axis = Axis::between(start, goal);
        Self::indexed(terrain, &axis, margin_m, margin_m <= STRIP_MAX_MARGIN_M)
    }

    /// [`TerrainCheck::between`], looked up as a strip or by parry's tree.
    fn indexed(
        terrain: &Terrain,
        slice: &Axis,
        margin_m: f64,
        strip: bool,
    ) -> Result<Self, CheckError> {
        let origin = Point3::from(slice.start);
        let triangles = near_triangles(terrain, slice, margin_m);
        if triangles.is_empty() {
            return Err(CheckError::NoTerrain);
        }
        // Recentred on s: f32 keeps sub-millimetre detail within kilometres of it.
        let local: Vec<[Vector; 3]> =
            triangles.iter().map(|t| t.map(|p| parry_local(Point3::from(p), origin))).collect();
        if strip {
            return Ok(Self { index: Index::Strip(Strip::new(&local, slice.heading_rad)), origin });
        }
        let vertices: Vec<Vector> = local.iter().flatten().copied().collect();
        let indices: Vec<[u32; 3]> = (0..local.len())
            .map(|i| {
                // Each triangle owns three vertices; u32 holds a corridor of any real DEM.
                let b = (3 * i) as u32;
                [b, b + 1, b + 2]
            })
            .collect();
        let mesh = TriMesh::new(vertices, indices).map_err(CheckError::Mesh)?;
        Ok(Self { index: Index::Tree(Box::new(mesh)), origin })
    }

    fn cast_local(&self, ray: &Ray) -> Option<f32> {
        match &self.index {
            Index::Tree(mesh) => mesh.cast_local_ray(ray, 1.0, false),
            Index::Strip(strip) => strip.cast(ray),
        }
    }

    fn local(&self, p: Point3<f64>) -> Vector {
        parry_local(p, self.origin)
    }

    /// Where the straight segment from `a` to `b` (world, m) first meets the terrain, as a
    /// fraction of the way from `a`; `None` when it does not.
    #[must_use]
    pub fn cast(&self, a: Point3<f64>, b: Point3<f64>) -> Option<f64> {
        let (pa, pb) = (self.local(a), self.local(b));
        self.cast_local(&Ray::new(pa, pb - pa)).map(f64::from)
    }

    /// Checks that every arc reaches its landing point and meets the terrain only at its
    /// two ends.
    ///
    /// # Errors
    /// The first [`CheckError::Collision`] or [`CheckError::MissesLanding`].
    pub fn check(&self, hops: &[Hop3d], tol: &TerrainCheckTolerances) -> Result<(), CheckError> {
        for (k, hop) in hops.iter().enumerate() {
            let end = hop.at(hop.flight_time_s);
            let miss_m = (end - hop.landing).norm();
            if !(miss_m <= tol.end_m) {
                return Err(CheckError::MissesLanding { hop: k + 1, miss_m });
            }
            let horizontal = (hop.landing.x - hop.takeoff.x).hypot(hop.landing.y - hop.takeoff.y);
            let n = ((horizontal / tol.step_m).ceil() as usize).clamp(16, 100_000);
            let samples = hop.samples(n);
            for w in samples.windows(2) {
                let (a, b) = (self.local(w[0]), self.local(w[1]));
                let ray = Ray::new(a, b - a);
                let Some(toi) = self.cast_local(&ray) else { continue };
                let f = f64::from(toi);
                let q = w[0] + (w[1] - w[0]) * f;
                if (q - hop.takeoff).norm() > tol.end_m && (q - hop.landing).norm() > tol.end_m {
                    return Err(CheckError::Collision { hop: k + 1, point: q });
                }
            }
        }
        Ok(())
    }
}

/// The triangles of `terrain` whose horizontal bounding box, in the frame of the s -> g line,
/// comes within `margin_m` of it; of a grid, those of every cell within `margin_m` plus a cell
/// of the line, in order of row, then column.
/// The horizontal line a corridor is taken about: its ends (m, world), heading and length.
struct Axis {
    start: [f64; 3],
    goal: [f64; 3],
    heading_rad: f64,
    length_m: f64,
}

impl Axis {
    fn between(start: [f64; 3], goal: [f64; 3]) -> Self {
        let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
        Self { start, goal, heading_rad: dy.atan2(dx), length_m: dx.hypot(dy) }
    }
}

fn near_triangles(terrain: &Terrain, slice: &Axis, margin_m: f64) -> Vec<[[f64; 3]; 3]> {
    let near = near_line(slice, margin_m);
    let mut triangles: Vec<[[f64; 3]; 3]> = Vec::new();
    match terrain {
        Terrain::Mesh(m) => {
            triangles.extend((0..m.triangles().len()).map(|i| m.triangle(i)).filter(|t| near(t)));
        }
        Terrain::Grid(g) => {
            // Every cell within margin_m of the line: walk it in half-cell steps and take
            // the square of cells around each step.
            let (i0, j0) = g.to_index(slice.start[0], slice.start[1]);
            let (i1, j1) = g.to_index(slice.goal[0], slice.goal[1]);
            let steps = ((i1 - i0).abs().max((j1 - j0).abs()) * 2.0).ceil().max(1.0) as usize;
            let reach = (margin_m / g.dx_m.min(g.dy_m)).ceil() as i64 + 1;
            // The cell of (i + di, j + dj) is the column of i + di and the row of j + dj. A
            // step's columns are one run (column_of is monotone), and so are a row's over all
            // steps: the steps that reach a row are consecutive, each run spans 2 reach + 1
            // columns and the next is at most half a cell along, so consecutive runs overlap.
            let mut columns_by_row: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
            for k in 0..=steps {
                let f = k as f64 / steps as f64;
                let (i, j) = (i0 + f * (i1 - i0), j0 + f * (j1 - j0));
                let mut columns = (-reach..=reach).filter_map(|di| g.column_of(i + di as f64));
                let Some(first) = columns.next() else { continue };
                let run = (first, columns.next_back().unwrap_or(first));
                for r in (-reach..=reach).filter_map(|dj| g.row_of(j + dj as f64)) {
                    let e = columns_by_row.entry(r).or_insert(run);
                    *e = (e.0.min(run.0), e.1.max(run.1));
                }
            }
            for (r, (first, last)) in columns_by_row {
                for c in first..=last {
                    triangles
                        .extend(g.cell_triangles(c, r).into_iter().flatten().filter(|t| near(t)));
                }
            }
        }
    }
    triangles
}

/// Whether a triangle's horizontal bounding box, in the frame of the s -> g line, comes within
/// `margin_m` of the line.
fn near_line(slice: &Axis, margin_m: f64) -> impl Fn(&[[f64; 3]; 3]) -> bool + '_ {
    let origin = slice.start;
    let (sn, cs) = slice.heading_rad.sin_cos();
    move |t: &[[f64; 3]; 3]| {
        let local = t.map(|p| {
            let (x, y) = (p[0] - origin[0], p[1] - origin[1]);
            (x * cs + y * sn, -x * sn + y * cs)
        });
        let (ulo, uhi) = local
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0)));
        let (wlo, whi) = local
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        uhi >= -margin_m && ulo <= slice.length_m + margin_m && whi >= -margin_m && wlo <= margin_m
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use std::collections::BTreeSet;

    use rand::{Rng as _, SeedableRng as _};
    use saltus_slice::SliceTolerances;
    use saltus_terrain::{Grid, Terrain};

    use super::{Axis, TerrainCheck, near_line, near_triangles};

    /// The cells of a grid's corridor as they were gathered before: every (row, column) of
    /// `cell_of` at each offset of the square around each half-cell step, in a set.
    fn cells_before(g: &Grid, slice: &saltus_slice::Slice, margin_m: f64) -> Vec<(usize, usize)> {
        let (i0, j0) = g.to_index(slice.start[0], slice.start[1]);
        let (i1, j1) = g.to_index(slice.goal[0], slice.goal[1]);
        let steps = ((i1 - i0).abs().max((j1 - j0).abs()) * 2.0).ceil().max(1.0) as usize;
        let reach = (margin_m / g.dx_m.min(g.dy_m)).ceil() as i64 + 1;
        let mut cells = BTreeSet::new();
        for k in 0..=steps {
            let f = k as f64 / steps as f64;
            let (i, j) = (i0 + f * (i1 - i0), j0 + f * (j1 - j0));
            for di in -reach..=reach {
                for dj in -reach..=reach {
                    if let Some((c, r, _, _)) = g.cell_of(i + di as f64, j + dj as f64) {
                        cells.insert((r, c));
                    }
                }
            }
        }
        cells.into_iter().collect()
    }

    #[test]
    fn a_grids_corridor_holds_the_triangles_it_always_held_in_the_same_order() {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(5);
        let mut compared = 0;
        for _ in 0..300 {
            let (cols, rows) = (rng.random_range(3..60), rng.random_range(3..60));
            let (dx, dy) = (rng.random_range(0.3..2.0), rng.random_range(0.3..2.0));
            let z: Vec<Option<f64>> = (0..cols * rows)
                .map(|_| rng.random_bool(0.998).then(|| rng.random_range(0.0..3.0)))
                .collect();
            let grid = Grid::new(cols, rows, (10.0, 50.0), (dx, dy), z).unwrap();
            let (w, h) = ((cols - 1) as f64 * dx, (rows - 1) as f64 * dy);
            let point = |rng: &mut rand_chacha::ChaCha12Rng| {
                [10.0 + rng.random_range(0.0..w), 50.0 - rng.random_range(0.0..h), 0.0]
            };
            let terrain = Terrain::from_grid(grid.clone());
            let (s, g) = (point(&mut rng), point(&mut rng));
            let on_surface = |p: [f64; 3]| terrain.height_at(p[0], p[1]).map(|z| [p[0], p[1], z]);
            let (Some(s), Some(g)) = (on_surface(s), on_surface(g)) else { continue };
            let Ok(cut) = saltus_slice::slice(&terrain, s, g, &SliceTolerances::default()) else {
                continue;
            };
            let margin_m = rng.random_range(0.5..6.0);
            let axis = Axis::between(cut.start, cut.goal);
            let near = near_line(&axis, margin_m);
            let want: Vec<[[f64; 3]; 3]> = cells_before(&grid, &cut, margin_m)
                .into_iter()
                .flat_map(|(r, c)| grid.cell_triangles(c, r).into_iter().flatten())
                .filter(|t| near(t))
                .collect();
            assert_eq!(near_triangles(&terrain, &axis, margin_m), want);
            compared += 1;
        }
        assert!(compared > 200, "{compared} corridors compared");
    }

    /// A narrow corridor's strip gives every segment the time of impact parry's tree gives,
    /// to the bit: segments along and across the line, from above the ground to under it,
    /// over rough grids at many headings.
    #[test]
    fn the_strip_casts_as_the_tree_does() {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(16);
        let (mut hits, mut casts) = (0, 0);
        for _ in 0..60 {
            let (cols, rows) = (rng.random_range(20..50), rng.random_range(20..50));
            let (dx, dy) = (rng.random_range(0.4..1.5), rng.random_range(0.4..1.5));
            let z: Vec<Option<f64>> =
                (0..cols * rows).map(|_| Some(rng.random_range(0.0..2.0))).collect();
            let grid = Grid::new(cols, rows, (10.0, 50.0), (dx, dy), z).unwrap();
            let terrain = Terrain::from_grid(grid);
            let (w, h) = ((cols - 1) as f64 * dx, (rows - 1) as f64 * dy);
            let point = |rng: &mut rand_chacha::ChaCha12Rng| {
                let (x, y) = (10.0 + rng.random_range(0.0..w), 50.0 - rng.random_range(0.0..h));
                terrain.height_at(x, y).map(|z| [x, y, z])
            };
            let (Some(s), Some(g)) = (point(&mut rng), point(&mut rng)) else { continue };
            let Ok(cut) = saltus_slice::slice(&terrain, s, g, &SliceTolerances::default()) else {
                continue;
            };
            let margin_m = rng.random_range(0.1..2.0);
            let axis = Axis::between(cut.start, cut.goal);
            let strip = TerrainCheck::indexed(&terrain, &axis, margin_m, true).unwrap();
            let tree = TerrainCheck::indexed(&terrain, &axis, margin_m, false).unwrap();
            let (sn, cs) = cut.heading_rad.sin_cos();
            for _ in 0..400 {
                // Ends within the corridor, at heights around the ground's.
                let end = |rng: &mut rand_chacha::ChaCha12Rng| {
                    let u = rng.random_range(-0.5..cut.length_m + 0.5);
                    let v = rng.random_range(-margin_m..margin_m);
                    nalgebra::Point3::new(
                        s[0] + u * cs - v * sn,
                        s[1] + u * sn + v * cs,
                        rng.random_range(-1.0..3.0),
                    )
                };
                let (a, b) = (end(&mut rng), end(&mut rng));
                // Short steps too, as the check and the flights take them.
                let b = if rng.random_bool(0.5) { a + (b - a) * 0.05 } else { b };
                let (x, y) = (strip.cast(a, b), tree.cast(a, b));
                assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits), "{a:?} -> {b:?}");
                casts += 1;
                hits += usize::from(y.is_some());
            }
        }
        assert!(casts > 10_000 && hits > casts / 5, "{hits} hits of {casts} casts");
    }
}
