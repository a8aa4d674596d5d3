//! The slice of a triangle mesh: every triangle cut by the vertical plane, in f64 relative to
//! s, then the upper envelope of the pieces over [0, L].

use saltus_geom::Point2;
use saltus_terrain::Mesh;

use crate::SliceError;

/// A piece of the cut: (u, z) at both ends, u0 < u1, and its material.
#[derive(Clone, Copy, Debug)]
struct Piece {
    u0: f64,
    z0: f64,
    u1: f64,
    z1: f64,
    material: Option<u32>,
}

impl Piece {
    fn z_at(&self, u: f64) -> f64 {
        if self.u1 <= self.u0 {
            return self.z0.max(self.z1);
        }
        self.z0 + (u - self.u0) * (self.z1 - self.z0) / (self.u1 - self.u0)
    }
}

/// Cuts every triangle of `mesh` with the vertical plane through `start` at `heading_rad`.
fn pieces(mesh: &Mesh, start: [f64; 3], heading_rad: f64, length_m: f64) -> Vec<Piece> {
    let (sn, cs) = heading_rad.sin_cos();
    let mut out = Vec::new();
    for i in 0..mesh.triangles().len() {
        let t = mesh.triangle(i);
        // (along, across, z) relative to s: along is u, across the signed distance to the plane.
        let local = t.map(|p| {
            let (x, y) = (p[0] - start[0], p[1] - start[1]);
            (x * cs + y * sn, -x * sn + y * cs, p[2])
        });
        let (lo, hi) = local
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
        if hi < 0.0 || lo > length_m {
            continue;
        }
        let mut hits: Vec<(f64, f64)> = Vec::with_capacity(3);
        for k in 0..3 {
            let (a, b) = (local[k], local[(k + 1) % 3]);
            if a.1 == 0.0 {
                hits.push((a.0, a.2));
            }
            if (a.1 < 0.0 && b.1 > 0.0) || (a.1 > 0.0 && b.1 < 0.0) {
                let f = a.1 / (a.1 - b.1);
                hits.push((a.0 + f * (b.0 - a.0), a.2 + f * (b.2 - a.2)));
            }
        }
        if hits.len() < 2 {
            continue;
        }
        hits.sort_by(|p, q| p.0.total_cmp(&q.0));
        let (first, last) = (hits[0], hits[hits.len() - 1]);
        out.push(Piece {
            u0: first.0,
            z0: first.1,
            u1: last.0,
            z1: last.1,
            material: mesh.material(i),
        });
    }
    out
}

pub(crate) fn cut(
    mesh: &Mesh,
    start: [f64; 3],
    heading_rad: f64,
    length_m: f64,
    merge_m: f64,
) -> Result<(Vec<Point2>, Vec<Option<u32>>), SliceError> {
    let pieces = pieces(mesh, start, heading_rad, length_m);
    // Breakpoints: every piece end inside [0, L], and the ends themselves.
    let mut us: Vec<f64> = pieces
        .iter()
        .flat_map(|p| [p.u0, p.u1])
        .filter(|&u| u > 0.0 && u < length_m)
        .chain([0.0, length_m])
        .collect();
    us.sort_by(f64::total_cmp);
    us.dedup_by(|b, a| *b - *a <= merge_m * 1e-3);
    let top = |u: f64, toward: f64| -> Option<(f64, usize)> {
        // The highest piece over u, preferring the one that also covers the side `toward`.
        let probe = u + toward;
        pieces
            .iter()
            .enumerate()
            .filter(|(_, p)| p.u0 <= probe && probe <= p.u1 && p.u1 > p.u0)
            .map(|(k, p)| (p.z_at(u), k))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    };
    let mut points: Vec<Point2> = Vec::new();
    let mut materials: Vec<Option<u32>> = Vec::new();
    for w in us.windows(2) {
        let (a, b) = (w[0], w[1]);
        let inward = 0.25 * (b - a);
        let (Some((za, ka)), Some((zb, _))) = (top(a, inward), top(b, -inward)) else {
            return Err(SliceError::OffTerrain { u_m: 0.5 * (a + b) });
        };
        match points.last() {
            None => points.push(Point2::new(a, za)),
            // A vertical step at a (a wall in the mesh): a chain cannot hold a vertical
            // segment, so the step is kept 2 merge tolerances wide.
            Some(last) if (last.z - za).abs() > merge_m => {
                points.push(Point2::new(a + 2.0 * merge_m, za));
                materials.push(pieces[ka].material);
            }
            Some(_) => {}
        }
        // Inside (a, b) every covering piece is a straight line: walk the upper envelope of
        // those lines from the top one at a, switching at each crossing where another
        // overtakes it, until b. Any number of pieces may take turns on top.
        let covering: Vec<usize> = (0..pieces.len())
            .filter(|&k| {
                let p = &pieces[k];
                p.u1 > p.u0 && p.u0 <= a + inward && b - inward <= p.u1
            })
            .collect();
        let mut current = ka;
        let mut u = a;
        loop {
            let c = pieces[current];
            let next = covering
                .iter()
                .filter(|&&k| k != current)
                .filter_map(|&k| {
                    let q = pieces[k];
                    // q overtakes c where q - c turns from below to above zero.
                    let (d0, d1) = (q.z_at(u) - c.z_at(u), q.z_at(b) - c.z_at(b));
                    (d0 <= 0.0 && d1 > 0.0).then(|| (u + (b - u) * (-d0) / (d1 - d0), k))
                })
                .filter(|&(x, _)| x > u && x < b)
                .min_by(|p, q| p.0.total_cmp(&q.0));
            let Some((x, k)) = next else { break };
            points.push(Point2::new(x, c.z_at(x)));
            materials.push(c.material);
            (current, u) = (k, x);
        }
        points.push(Point2::new(b, zb.max(pieces[current].z_at(b))));
        materials.push(pieces[current].material);
    }
    Ok((points, materials))
}
