//! The terrain as a display mesh: full detail along the s-g corridor, coarser away from it,
//! with the slope of every vertex for colouring.

use std::collections::HashMap;

use saltus_terrain::{Grid, Mesh, Terrain};

/// How much terrain a recording shows, and where it keeps full detail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshOptions {
    /// Half-width of the corridor around the s-g line kept at full detail, m.
    pub corridor_m: f64,
    /// Away from the corridor a grid block of n cells is drawn as two triangles once its
    /// distance from the corridor is at least `detail_ratio` times its width.
    pub detail_ratio: f64,
    /// Largest number of triangles; detail is lowered (grids) or far triangles dropped (meshes)
    /// to stay within it.
    pub max_triangles: usize,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self { corridor_m: 30.0, detail_ratio: 4.0, max_triangles: 400_000 }
    }
}

/// A triangle mesh for display, in the mission frame (metres from the origin).
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayMesh {
    /// Vertex positions, m.
    pub positions: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from above.
    pub triangles: Vec<[u32; 3]>,
    /// Slope of the terrain at each vertex, rad.
    pub slope_rad: Vec<f32>,
    /// Grid cells per triangle edge inside the corridor (1: full detail); 1 for meshes.
    pub corridor_stride: usize,
    /// Triangles of the terrain itself, before decimation.
    pub source_triangles: usize,
}

/// The distance from the rectangle [x0, x1] x [y0, y1] to the segment a-b, in the plane.
fn rect_segment_distance(rect: [f64; 4], a: [f64; 2], b: [f64; 2]) -> f64 {
    let [x0, x1, y0, y1] = rect;
    let point_rect = |p: [f64; 2]| {
        let dx = (x0 - p[0]).max(p[0] - x1).max(0.0);
        let dy = (y0 - p[1]).max(p[1] - y1).max(0.0);
        dx.hypot(dy)
    };
    let point_segment = |p: [f64; 2]| {
        let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = ux * ux + uy * uy;
        let t = if len2 > 0.0 {
            (((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p[0] - a[0] - t * ux).hypot(p[1] - a[1] - t * uy)
    };
    // Liang-Barsky: does the segment enter the rectangle?
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    let d = [b[0] - a[0], b[1] - a[1]];
    let mut inside = true;
    for (p, q) in [(-d[0], a[0] - x0), (d[0], x1 - a[0]), (-d[1], a[1] - y0), (d[1], y1 - a[1])] {
        if p == 0.0 {
            if q < 0.0 {
                inside = false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if inside && t0 <= t1 {
        return 0.0;
    }
    let corners = [[x0, y0], [x0, y1], [x1, y0], [x1, y1]];
    corners
        .iter()
        .map(|&c| point_segment(c))
        .chain([point_rect(a), point_rect(b)])
        .fold(f64::INFINITY, f64::min)
}

/// Builds the display mesh of `terrain` around the line `start`-`goal` (world frame), shifted
/// by `-origin`.
#[must_use]
pub fn display_mesh(
    terrain: &Terrain,
    (start, goal): ([f64; 3], [f64; 3]),
    origin: [f64; 3],
    options: &MeshOptions,
) -> DisplayMesh {
    let (a, b) = ([start[0], start[1]], [goal[0], goal[1]]);
    match terrain {
        Terrain::Grid(g) => grid_mesh(g, (a, b), origin, options),
        Terrain::Mesh(m) => mesh_mesh(m, (a, b), origin, options),
    }
}

/// Builds a mesh by vertex keys, sharing vertices.
struct Builder<K> {
    index: HashMap<K, u32>,
    positions: Vec<[f32; 3]>,
    slope_rad: Vec<f32>,
    triangles: Vec<[u32; 3]>,
}

impl<K: std::hash::Hash + Eq + Copy> Builder<K> {
    fn new() -> Self {
        Self {
            index: HashMap::new(),
            positions: Vec::new(),
            slope_rad: Vec::new(),
            triangles: Vec::new(),
        }
    }

    fn vertex(&mut self, key: K, make: impl FnOnce() -> ([f32; 3], f32)) -> u32 {
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let i = u32::try_from(self.positions.len()).unwrap_or(u32::MAX);
        let (p, s) = make();
        self.positions.push(p);
        self.slope_rad.push(s);
        self.index.insert(key, i);
        i
    }
}

fn local(p: [f64; 3], origin: [f64; 3]) -> [f32; 3] {
    [(p[0] - origin[0]) as f32, (p[1] - origin[1]) as f32, (p[2] - origin[2]) as f32]
}

/// The slope at sample (col, row) of a grid by central differences (one-sided at edges and
/// beside holes), rad.
fn grid_slope(g: &Grid, col: usize, row: usize) -> f32 {
    let h = |c: Option<usize>, r: Option<usize>| c.zip(r).and_then(|(c, r)| g.height(c, r));
    let diff = |lo: Option<f64>, mid: Option<f64>, hi: Option<f64>, step: f64| match (lo, hi) {
        (Some(l), Some(h)) => (h - l) / (2.0 * step),
        (Some(l), None) => mid.map_or(0.0, |m| (m - l) / step),
        (None, Some(h)) => mid.map_or(0.0, |m| (h - m) / step),
        (None, None) => 0.0,
    };
    let mid = g.height(col, row);
    let gx = diff(h(col.checked_sub(1), Some(row)), mid, h(Some(col + 1), Some(row)), g.dx_m);
    let gy = diff(h(Some(col), row.checked_sub(1)), mid, h(Some(col), Some(row + 1)), g.dy_m);
    gx.hypot(gy).atan() as f32
}

fn grid_mesh(
    g: &Grid,
    (a, b): ([f64; 2], [f64; 2]),
    origin: [f64; 3],
    options: &MeshOptions,
) -> DisplayMesh {
    let (cells_x, cells_y) = (g.cols - 1, g.rows - 1);
    let source_triangles = 2 * cells_x * cells_y;
    let cell_m = g.dx_m.max(g.dy_m);
    let holes = Holes::of(g);
    let mut stride = 1;
    loop {
        let mesh = grid_mesh_at(g, (a, b), origin, options, (stride, cell_m), &holes);
        let coarsest = stride >= cells_x.max(cells_y);
        if mesh.triangles.len() <= options.max_triangles || coarsest {
            return DisplayMesh {
                positions: mesh.positions,
                triangles: mesh.triangles,
                slope_rad: mesh.slope_rad,
                corridor_stride: stride,
                source_triangles,
            };
        }
        stride *= 2;
    }
}

/// Counts of holes (no-data samples) over rectangles of a grid, by a summed-area table.
struct Holes {
    cols: usize,
    /// (cols + 1) x (rows + 1) prefix sums; empty when the grid has no hole.
    sums: Vec<u32>,
}

impl Holes {
    fn of(g: &Grid) -> Self {
        let w = g.cols + 1;
        let any = (0..g.rows).any(|r| (0..g.cols).any(|c| g.height(c, r).is_none()));
        if !any {
            return Self { cols: g.cols, sums: Vec::new() };
        }
        let mut sums = vec![0u32; w * (g.rows + 1)];
        for r in 0..g.rows {
            for c in 0..g.cols {
                let hole = u32::from(g.height(c, r).is_none());
                sums[(r + 1) * w + c + 1] =
                    hole + sums[r * w + c + 1] + sums[(r + 1) * w + c] - sums[r * w + c];
            }
        }
        Self { cols: g.cols, sums }
    }

    /// Whether no sample of columns `cs` and rows `rs` is a hole.
    fn none_in(
        &self,
        cs: std::ops::RangeInclusive<usize>,
        rs: std::ops::RangeInclusive<usize>,
    ) -> bool {
        if self.sums.is_empty() {
            return true;
        }
        let w = self.cols + 1;
        let (c0, c1, r0, r1) = (*cs.start(), *cs.end() + 1, *rs.start(), *rs.end() + 1);
        let s = |r: usize, c: usize| i64::from(self.sums[r * w + c]);
        s(r1, c1) - s(r0, c1) - s(r1, c0) + s(r0, c0) == 0
    }
}

fn grid_mesh_at(
    g: &Grid,
    (a, b): ([f64; 2], [f64; 2]),
    origin: [f64; 3],
    options: &MeshOptions,
    (stride, cell_m): (usize, f64),
    holes: &Holes,
) -> Builder<(usize, usize)> {
    let (cells_x, cells_y) = (g.cols - 1, g.rows - 1);
    let mut out = Builder::new();
    let mut top = stride;
    while top < cells_x.max(cells_y) {
        top *= 2;
    }
    // Quadtree over blocks of `size` cells, from (c0, r0).
    let mut stack = vec![(0usize, 0usize, top)];
    while let Some((c0, r0, size)) = stack.pop() {
        if c0 >= cells_x || r0 >= cells_y {
            continue;
        }
        let (c1, r1) = ((c0 + size).min(cells_x), (r0 + size).min(cells_y));
        let (xa, ya) = g.position(c0, r0);
        let (xb, yb) = g.position(c1, r1);
        let d = rect_segment_distance([xa.min(xb), xa.max(xb), ya.min(yb), ya.max(yb)], a, b);
        let coarse_enough = if d <= options.corridor_m {
            size <= stride
        } else {
            d >= options.detail_ratio * size as f64 * cell_m
        };
        if (coarse_enough && holes.none_in(c0..=c1, r0..=r1)) || size == 1 {
            let mut v = |c: usize, r: usize| {
                g.height(c, r).map(|z| {
                    out.vertex((c, r), || {
                        let (x, y) = g.position(c, r);
                        (local([x, y, z], origin), grid_slope(g, c, r))
                    })
                })
            };
            let (nw, se, ne, sw) = (v(c0, r0), v(c1, r1), v(c1, r0), v(c0, r1));
            for tri in [[nw, se, ne], [nw, sw, se]] {
                if let [Some(p), Some(q), Some(r)] = tri {
                    out.triangles.push([p, q, r]);
                }
            }
        } else {
            let half = size / 2;
            for (dc, dr) in [(0, 0), (half, 0), (0, half), (half, half)] {
                stack.push((c0 + dc, r0 + dr, half));
            }
        }
    }
    out
}

fn mesh_mesh(
    m: &Mesh,
    (a, b): ([f64; 2], [f64; 2]),
    origin: [f64; 3],
    options: &MeshOptions,
) -> DisplayMesh {
    let n = m.triangles().len();
    let mut order: Vec<(f64, usize)> = (0..n)
        .map(|i| {
            let t = m.triangle(i);
            let xs = t.map(|p| p[0]);
            let ys = t.map(|p| p[1]);
            let lo = |v: [f64; 3]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = |v: [f64; 3]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (rect_segment_distance([lo(xs), hi(xs), lo(ys), hi(ys)], a, b), i)
        })
        .collect();
    if n > options.max_triangles {
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        order.truncate(options.max_triangles);
        order.sort_by_key(|x| x.1);
    }
    // Area-weighted vertex normals of the whole mesh, for slopes.
    let mut normals = vec![[0.0_f64; 3]; m.vertices().len()];
    for (i, tri) in m.triangles().iter().enumerate() {
        let [p, q, r] = m.triangle(i);
        let (u, v) = ([0, 1, 2].map(|k| q[k] - p[k]), [0, 1, 2].map(|k| r[k] - p[k]));
        let nrm = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        // Faces may be wound either way: orient every normal upward before summing.
        let s = if nrm[2] < 0.0 { -1.0 } else { 1.0 };
        for &k in tri {
            for (acc, c) in normals[k as usize].iter_mut().zip(nrm) {
                *acc += s * c;
            }
        }
    }
    let slope = |k: usize| {
        let [x, y, z] = normals[k];
        x.hypot(y).atan2(z.abs()) as f32
    };
    let mut out = Builder::new();
    for &(_, i) in &order {
        let tri = m.triangles()[i];
        let [p, q, r] = m.triangle(i);
        let ccw = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]) >= 0.0;
        let ids = tri.map(|k| {
            out.vertex(k, || (local(m.vertices()[k as usize], origin), slope(k as usize)))
        });
        out.triangles.push(if ccw { ids } else { [ids[0], ids[2], ids[1]] });
    }
    DisplayMesh {
        positions: out.positions,
        triangles: out.triangles,
        slope_rad: out.slope_rad,
        corridor_stride: 1,
        source_triangles: n,
    }
}

/// The colour of a slope: green on the flat, through yellow at 15 deg and red at 30 deg, to
/// dark red from 45 deg on (RGBA).
#[must_use]
pub fn slope_color(slope_rad: f32) -> [u8; 4] {
    const STOPS: [(f32, [f32; 3]); 4] = [
        (0.0, [0.18, 0.55, 0.27]),
        (15.0, [0.93, 0.82, 0.25]),
        (30.0, [0.85, 0.25, 0.15]),
        (45.0, [0.40, 0.05, 0.05]),
    ];
    let deg = slope_rad.to_degrees().clamp(0.0, 45.0);
    let k = STOPS.iter().rposition(|s| s.0 <= deg).unwrap_or(0).min(STOPS.len() - 2);
    let ((d0, c0), (d1, c1)) = (STOPS[k], STOPS[k + 1]);
    let f = (deg - d0) / (d1 - d0);
    let c = [0, 1, 2].map(|i| ((c0[i] + f * (c1[i] - c0[i])) * 255.0).round() as u8);
    [c[0], c[1], c[2], 255]
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "tests")]

    use super::*;

    /// The area of the mesh seen from above, m^2 (counter-clockwise triangles count positive).
    fn plan_area(m: &DisplayMesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let [p, q, r] = t.map(|i| m.positions[i as usize]);
                0.5 * f64::from((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
            })
            .sum()
    }

    fn plane(cols: usize, rows: usize, slope: f64) -> Grid {
        let heights = (0..rows).flat_map(|_| (0..cols).map(move |c| Some(slope * c as f64)));
        Grid::new(cols, rows, (0.0, (rows - 1) as f64), (1.0, 1.0), heights).unwrap()
    }

    #[test]
    fn small_grid_is_whole_and_counter_clockwise() {
        let g = plane(5, 4, 0.5);
        let t = Terrain::from_grid(g);
        let m =
            display_mesh(&t, ([0.0, 1.5, 0.0], [4.0, 1.5, 0.0]), [0.0; 3], &MeshOptions::default());
        assert_eq!(m.triangles.len(), 2 * 4 * 3);
        assert_eq!(m.positions.len(), 20);
        for tri in &m.triangles {
            let [p, q, r] = tri.map(|i| m.positions[i as usize]);
            let cross = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
            assert!(cross > 0.0, "{tri:?}");
        }
        let expected = 0.5_f32.atan();
        assert!(m.slope_rad.iter().all(|s| (s - expected).abs() < 1e-6));
    }

    #[test]
    fn big_grid_is_decimated_away_from_the_corridor_only() {
        let g = plane(513, 513, 0.1);
        let t = Terrain::from_grid(g);
        let options = MeshOptions { corridor_m: 10.0, ..MeshOptions::default() };
        let (s, e) = ([100.0, 250.0, 0.0], [180.0, 250.0, 0.0]);
        let m = display_mesh(&t, (s, e), [0.0; 3], &options);
        assert!(m.triangles.len() < m.source_triangles / 20, "{}", m.triangles.len());
        assert_eq!(m.corridor_stride, 1);
        // Every cell along the line is at full detail: a vertex at every sample there.
        let near: std::collections::HashSet<(i64, i64)> =
            m.positions.iter().map(|p| (p[0].round() as i64, p[1].round() as i64)).collect();
        for x in 100..=180 {
            for y in 245..=255 {
                assert!(near.contains(&(x, y)), "({x}, {y}) missing");
            }
        }
        // The mesh covers the whole grid: its area is that of the terrain's footprint.
        let area = plan_area(&m);
        assert!((area - 512.0 * 512.0).abs() < 1e-3, "{area}");
    }

    #[test]
    fn coarse_blocks_keep_holes_open() {
        // A 129 x 129 plane with one hole far from the corridor, inside what would be a
        // coarse block: no triangle may touch it, and every other cell stays covered.
        let (n, hole) = (129usize, (100usize, 20usize));
        let heights = (0..n).flat_map(|r| (0..n).map(move |c| ((c, r) != hole).then_some(0.0)));
        let g = Grid::new(n, n, (0.0, (n - 1) as f64), (1.0, 1.0), heights).unwrap();
        let t = Terrain::from_grid(g);
        let options = MeshOptions { corridor_m: 5.0, ..MeshOptions::default() };
        let m = display_mesh(&t, ([0.0, 10.0, 0.0], [30.0, 10.0, 0.0]), [0.0; 3], &options);
        let at_hole = [hole.0 as f32, (n - 1 - hole.1) as f32];
        let near =
            |p: &[f32; 3]| (p[0] - at_hole[0]).abs() < 1e-3 && (p[1] - at_hole[1]).abs() < 1e-3;
        assert!(!m.positions.iter().any(near));
        let area = plan_area(&m);
        // The four cells around the hole lose their six triangles touching it (3 cells' worth).
        let full = ((n - 1) * (n - 1)) as f64;
        assert!((area - (full - 3.0)).abs() < 1e-3, "{area} vs {full}");
    }

    #[test]
    fn the_budget_coarsens_the_corridor() {
        let g = plane(257, 257, 0.1);
        let t = Terrain::from_grid(g);
        let options = MeshOptions { corridor_m: 50.0, detail_ratio: 4.0, max_triangles: 2_000 };
        let m = display_mesh(&t, ([0.0, 128.0, 0.0], [256.0, 128.0, 0.0]), [0.0; 3], &options);
        assert!(m.triangles.len() <= 2_000, "{}", m.triangles.len());
        assert!(m.corridor_stride > 1);
    }

    #[test]
    fn rectangle_distance() {
        let r = [0.0, 1.0, 0.0, 1.0];
        assert!((rect_segment_distance(r, [-1.0, 0.5], [2.0, 0.5])).abs() < 1e-12);
        assert!((rect_segment_distance(r, [3.0, 0.0], [3.0, 1.0]) - 2.0).abs() < 1e-12);
        assert!((rect_segment_distance(r, [2.0, 2.0], [2.0, 2.0]) - 2f64.sqrt()).abs() < 1e-12);
        assert!((rect_segment_distance(r, [0.5, 0.5], [0.6, 0.6])).abs() < 1e-12);
    }

    #[test]
    fn slope_colours_run_green_to_red() {
        assert_eq!(slope_color(0.0), [46, 140, 69, 255]);
        assert_eq!(slope_color(30f32.to_radians()), [217, 64, 38, 255]);
        assert_eq!(slope_color(1.5), slope_color(45f32.to_radians()));
    }
}
