//! The terrain as a display mesh: full detail along the s-g corridor, coarser away from it,
//! with the slope of every vertex for colouring.

use std::collections::HashMap;

use nalgebra::{Point3, Unit, Vector3};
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
    /// How far the drawn terrain reaches from the s-g line, past the corridor, as a share of the
    /// mission's horizontal length: nothing farther than `corridor_m + margin_ratio * length`
    /// (plus one cell) is drawn.
    pub margin_ratio: f64,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self { corridor_m: 30.0, detail_ratio: 4.0, max_triangles: 400_000, margin_ratio: 0.5 }
    }
}

impl MeshOptions {
    /// The farthest the drawn terrain reaches from the s-g line for a mission `length_m` long
    /// (horizontally), m.
    #[must_use]
    pub fn margin_m(&self, length_m: f64) -> f64 {
        self.corridor_m + self.margin_ratio * length_m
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
    /// Unit normal of the terrain at each vertex, pointing up.
    pub normals: Vec<[f32; 3]>,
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

/// The farthest any point of the rectangle [x0, x1] x [y0, y1] is from the segment a-b: the
/// distance to a segment is convex, so it is greatest at a corner.
fn rect_segment_farthest(rect: [f64; 4], a: [f64; 2], b: [f64; 2]) -> f64 {
    let [x0, x1, y0, y1] = rect;
    [[x0, y0], [x0, y1], [x1, y0], [x1, y1]]
        .iter()
        .map(|&c| rect_segment_distance([c[0], c[0], c[1], c[1]], a, b))
        .fold(0.0, f64::max)
}

/// Builds the display mesh of `terrain` around the line `start`-`goal` (world frame), shifted
/// by `-origin`.
#[must_use]
pub fn display_mesh(
    terrain: &Terrain,
    (start, goal): ([f64; 3], [f64; 3]),
    origin: Point3<f64>,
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
    normals: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
}

impl<K: std::hash::Hash + Eq + Copy> Builder<K> {
    fn new() -> Self {
        Self {
            index: HashMap::new(),
            positions: Vec::new(),
            slope_rad: Vec::new(),
            normals: Vec::new(),
            triangles: Vec::new(),
        }
    }

    fn vertex(&mut self, key: K, make: impl FnOnce() -> ([f32; 3], Vector3<f64>)) -> u32 {
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let i = u32::try_from(self.positions.len()).unwrap_or(u32::MAX);
        let (p, n) = make();
        // Upward unit normal; its tilt from the vertical is the slope.
        let len = n.norm();
        let n = if len > 0.0 { Unit::new_unchecked(n / len) } else { Vector3::z_axis() };
        let n = if n.z < 0.0 { -n } else { n };
        self.positions.push(p);
        self.slope_rad.push(n.x.hypot(n.y).atan2(n.z) as f32);
        self.normals.push(viewer_f32(n.into_inner()));
        self.index.insert(key, i);
        i
    }
}

/// The f32 the viewers take.
fn viewer_f32(v: Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A terrain vertex, m, relative to `origin` in the viewers' f32.
fn local(p: [f64; 3], origin: Point3<f64>) -> [f32; 3] {
    viewer_f32(Point3::from(p) - origin)
}

/// The upward normal (not unit) at sample (col, row) of a grid, by central differences
/// (one-sided at edges and beside holes).
fn grid_normal(g: &Grid, col: usize, row: usize) -> Vector3<f64> {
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
    // Rows run south: dz/dy = -gy.
    Vector3::new(-gx, gy, 1.0)
}

fn grid_mesh(
    g: &Grid,
    (a, b): ([f64; 2], [f64; 2]),
    origin: Point3<f64>,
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
                normals: mesh.normals,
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

/// The grid's blocks drawn: a quadtree of blocks of up to `stride` cells along the corridor,
/// coarser away from it, none beyond the margin. Each block is triangulated to conform with its
/// neighbours: where a smaller block's corner lies on its side, that vertex is on its boundary
/// too (a fan from its centre), so that no T-junction opens a crack.
fn grid_mesh_at(
    g: &Grid,
    (a, b): ([f64; 2], [f64; 2]),
    origin: Point3<f64>,
    options: &MeshOptions,
    (stride, cell_m): (usize, f64),
    holes: &Holes,
) -> Builder<(usize, usize)> {
    let (cells_x, cells_y) = (g.cols - 1, g.rows - 1);
    let length_m = (b[0] - a[0]).hypot(b[1] - a[1]).max(1.0);
    let margin = options.margin_m(length_m);
    let mut top = stride;
    while top < cells_x.max(cells_y) {
        top *= 2;
    }
    // Quadtree over blocks of `size` cells, from (c0, r0): the leaves, as (c0, r0, c1, r1).
    let mut leaves = Vec::new();
    let mut stack = vec![(0usize, 0usize, top)];
    while let Some((c0, r0, size)) = stack.pop() {
        if c0 >= cells_x || r0 >= cells_y {
            continue;
        }
        let (c1, r1) = ((c0 + size).min(cells_x), (r0 + size).min(cells_y));
        let (xa, ya) = g.position(c0, r0);
        let (xb, yb) = g.position(c1, r1);
        let rect = [xa.min(xb), xa.max(xb), ya.min(yb), ya.max(yb)];
        let d = rect_segment_distance(rect, a, b);
        if d > margin {
            continue;
        }
        let coarse_enough = if d <= options.corridor_m {
            size <= stride
        } else {
            d >= options.detail_ratio * size as f64 * cell_m
        };
        // Blocks across the margin are cut down to the corridor's detail, so that the margin
        // bounds the terrain drawn; thin blocks (at the grid's edge) cannot take a centre.
        let within = size <= stride || rect_segment_farthest(rect, a, b) <= margin;
        let thin = c1 - c0 < 2 || r1 - r0 < 2;
        if size == 1 || (coarse_enough && within && !thin && holes.none_in(c0..=c1, r0..=r1)) {
            leaves.push((c0, r0, c1, r1));
        } else {
            let half = size / 2;
            for (dc, dr) in [(0, 0), (half, 0), (0, half), (half, half)] {
                stack.push((c0 + dc, r0 + dr, half));
            }
        }
    }
    let corners: std::collections::HashSet<(usize, usize)> = leaves
        .iter()
        .flat_map(|&(c0, r0, c1, r1)| [(c0, r0), (c1, r0), (c0, r1), (c1, r1)])
        .collect();
    let mut out = Builder::new();
    let v = |out: &mut Builder<(usize, usize)>, c: usize, r: usize| {
        g.height(c, r).map(|z| {
            out.vertex((c, r), || {
                let (x, y) = g.position(c, r);
                (local([x, y, z], origin), grid_normal(g, c, r))
            })
        })
    };
    for &(c0, r0, c1, r1) in &leaves {
        // The boundary, counter-clockwise seen from above (rows run south): down the west
        // side, along the south, up the east, back along the north.
        let mut ring: Vec<(usize, usize)> = Vec::new();
        ring.extend((r0..r1).map(|r| (c0, r)));
        ring.extend((c0..c1).map(|c| (c, r1)));
        ring.extend((r0 + 1..=r1).rev().map(|r| (c1, r)));
        ring.extend((c0 + 1..=c1).rev().map(|c| (c, r0)));
        let is_corner = |&(c, r): &(usize, usize)| (c == c0 || c == c1) && (r == r0 || r == r1);
        ring.retain(|p| is_corner(p) || corners.contains(p));
        if ring.len() == 4 {
            let (nw, se, ne, sw) = (
                v(&mut out, c0, r0),
                v(&mut out, c1, r1),
                v(&mut out, c1, r0),
                v(&mut out, c0, r1),
            );
            for tri in [[nw, se, ne], [nw, sw, se]] {
                if let [Some(p), Some(q), Some(r)] = tri {
                    out.triangles.push([p, q, r]);
                }
            }
        } else {
            // A coarse block (no holes) with neighbours' vertices on its sides.
            let centre = v(&mut out, (c0 + c1) / 2, (r0 + r1) / 2);
            let ids: Vec<Option<u32>> = ring.iter().map(|&(c, r)| v(&mut out, c, r)).collect();
            for k in 0..ids.len() {
                if let (Some(o), Some(p), Some(q)) = (centre, ids[k], ids[(k + 1) % ids.len()]) {
                    out.triangles.push([o, p, q]);
                }
            }
        }
    }
    out
}

fn mesh_mesh(
    m: &Mesh,
    (a, b): ([f64; 2], [f64; 2]),
    origin: Point3<f64>,
    options: &MeshOptions,
) -> DisplayMesh {
    let n = m.triangles().len();
    let margin = options.margin_m((b[0] - a[0]).hypot(b[1] - a[1]).max(1.0));
    let mut order: Vec<(f64, usize)> = (0..n)
        .map(|i| {
            let t = m.triangle(i);
            let xs = t.map(|p| p[0]);
            let ys = t.map(|p| p[1]);
            let lo = |v: [f64; 3]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = |v: [f64; 3]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (rect_segment_distance([lo(xs), hi(xs), lo(ys), hi(ys)], a, b), i)
        })
        .filter(|&(d, _)| d <= margin)
        .collect();
    if order.len() > options.max_triangles {
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        order.truncate(options.max_triangles);
        order.sort_by_key(|x| x.1);
    }
    // Area-weighted vertex normals of the whole mesh, for slopes.
    let mut normals = vec![Vector3::<f64>::zeros(); m.vertices().len()];
    for (i, tri) in m.triangles().iter().enumerate() {
        let [p, q, r] = m.triangle(i).map(Point3::from);
        let nrm = (q - p).cross(&(r - p));
        // Faces may be wound either way: orient every normal upward before summing.
        let s = if nrm.z < 0.0 { -1.0 } else { 1.0 };
        for &k in tri {
            normals[k as usize] += nrm * s;
        }
    }
    let mut out = Builder::new();
    for &(_, i) in &order {
        let tri = m.triangles()[i];
        let [p, q, r] = m.triangle(i);
        let ccw = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]) >= 0.0;
        let ids = tri.map(|k| {
            out.vertex(k, || (local(m.vertices()[k as usize], origin), normals[k as usize]))
        });
        out.triangles.push(if ccw { ids } else { [ids[0], ids[2], ids[1]] });
    }
    DisplayMesh {
        positions: out.positions,
        triangles: out.triangles,
        slope_rad: out.slope_rad,
        normals: out.normals,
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
        let m = display_mesh(
            &t,
            ([0.0, 1.5, 0.0], [4.0, 1.5, 0.0]),
            Point3::origin(),
            &MeshOptions::default(),
        );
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
        let m = display_mesh(&t, (s, e), Point3::origin(), &options);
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
        // The mesh covers the corridor and its margin, no farther: its area lies between the
        // stadium of the margin around the line and that of the margin plus a cell's diagonal.
        let margin = options.margin_m(80.0);
        let stadium = |r: f64| 2.0 * r * 80.0 + std::f64::consts::PI * r * r;
        let area = plan_area(&m);
        assert!(area >= stadium(margin) * 0.99, "{area} < {}", stadium(margin));
        assert!(area <= stadium(margin + 2f64.sqrt()), "{area} > {}", stadium(margin + 1.5));
        for p in &m.positions {
            let d = rect_segment_distance(
                [f64::from(p[0]), f64::from(p[0]), f64::from(p[1]), f64::from(p[1])],
                [s[0], s[1]],
                [e[0], e[1]],
            );
            assert!(d <= margin + 2f64.sqrt() + 1e-6, "{p:?} is {d} m from the line");
        }
    }

    /// Every axis-aligned edge used by one triangle only (a boundary, or one side of a
    /// T-junction) has no vertex strictly inside it: a T-junction would.
    fn assert_conforming(m: &DisplayMesh) {
        let mut uses: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let key = |p: [f32; 3]| (p[0].round() as i64, p[1].round() as i64);
        let at: std::collections::HashSet<(i64, i64)> =
            m.positions.iter().map(|&p| key(p)).collect();
        let mut checked = 0;
        for (&(a, b), &n) in &uses {
            assert!(n <= 2, "edge {a}-{b} in {n} triangles");
            let (p, q) = (key(m.positions[a as usize]), key(m.positions[b as usize]));
            if n == 2 || (p.0 != q.0 && p.1 != q.1) {
                continue;
            }
            checked += 1;
            let steps = (q.0 - p.0).abs().max((q.1 - p.1).abs());
            let (dx, dy) = ((q.0 - p.0).signum(), (q.1 - p.1).signum());
            for k in 1..steps {
                let inner = (p.0 + k * dx, p.1 + k * dy);
                assert!(!at.contains(&inner), "T-junction: {inner:?} inside edge {p:?}-{q:?}");
            }
        }
        assert!(checked > 0);
    }

    #[test]
    fn coarse_and_fine_blocks_meet_without_cracks() {
        let heights = (0..257).flat_map(|r| {
            (0..257).map(move |c| Some((f64::from(c) * 0.07).sin() * 3.0 + f64::from(r) * 0.02))
        });
        let g = Grid::new(257, 257, (0.0, 256.0), (1.0, 1.0), heights).unwrap();
        let t = Terrain::from_grid(g);
        let options = MeshOptions { corridor_m: 5.0, margin_ratio: 1.5, ..MeshOptions::default() };
        let m = display_mesh(
            &t,
            ([100.0, 128.0, 0.0], [150.0, 128.0, 0.0]),
            Point3::origin(),
            &options,
        );
        // Coarse blocks are there (far fewer triangles than full detail) and conform.
        assert!(m.triangles.len() < m.source_triangles / 4, "{}", m.triangles.len());
        assert_conforming(&m);
        let full = display_mesh(
            &t,
            ([100.0, 128.0, 0.0], [150.0, 128.0, 0.0]),
            Point3::origin(),
            &MeshOptions { detail_ratio: 1e-9, corridor_m: 1e6, ..options },
        );
        assert_conforming(&full);
    }

    #[test]
    fn vertex_normals_are_unit_and_tilt_with_the_slope() {
        // z = 0.5 x - 0.25 y (rows run south: y = 3 - row).
        let heights =
            (0..4).flat_map(|r| (0..5).map(move |c| Some(0.5 * c as f64 - 0.25 * (3 - r) as f64)));
        let g = Grid::new(5, 4, (0.0, 3.0), (1.0, 1.0), heights).unwrap();
        let m = display_mesh(
            &Terrain::from_grid(g),
            ([0.0, 1.5, 0.0], [4.0, 1.5, 0.0]),
            Point3::origin(),
            &MeshOptions::default(),
        );
        assert_eq!(m.normals.len(), m.positions.len());
        let want = [-0.5_f32, 0.25, 1.0];
        let len = want.iter().map(|c| c * c).sum::<f32>().sqrt();
        for n in &m.normals {
            for k in 0..3 {
                assert!((n[k] - want[k] / len).abs() < 1e-6, "{n:?}");
            }
        }
    }

    #[test]
    fn coarse_blocks_keep_holes_open() {
        // A 129 x 129 plane with one hole far from the corridor, inside what would be a
        // coarse block: no triangle may touch it, and every other cell stays covered.
        let (n, hole) = (129usize, (100usize, 20usize));
        let heights = (0..n).flat_map(|r| (0..n).map(move |c| ((c, r) != hole).then_some(0.0)));
        let g = Grid::new(n, n, (0.0, (n - 1) as f64), (1.0, 1.0), heights).unwrap();
        let t = Terrain::from_grid(g);
        // A margin wide enough for the whole grid.
        let options = MeshOptions { corridor_m: 5.0, margin_ratio: 10.0, ..MeshOptions::default() };
        let m = display_mesh(&t, ([0.0, 10.0, 0.0], [30.0, 10.0, 0.0]), Point3::origin(), &options);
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
        let options = MeshOptions {
            corridor_m: 50.0,
            detail_ratio: 4.0,
            max_triangles: 2_000,
            margin_ratio: 0.5,
        };
        let m =
            display_mesh(&t, ([0.0, 128.0, 0.0], [256.0, 128.0, 0.0]), Point3::origin(), &options);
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
