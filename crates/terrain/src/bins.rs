//! A uniform grid of bins over a mesh's x-y extent, each listing the triangles whose x-y
//! bounding box (padded) meets it: where [`crate::Mesh::height_at`] looks a point up, so that
//! it tests the few triangles near the point instead of every one.

/// At most this many bins along x and along y.
const MAX_BINS_PER_SIDE: usize = 1024;

/// The bins hold at most this many entries per triangle (for at least 1024 triangles).
const ENTRIES_PER_TRIANGLE: usize = 16;

/// Each triangle's box is padded by this share of its own x-y size: far more than the
/// 1e-12 of the barycentric slack of [`crate::Mesh::height_at`], so that every point it may
/// accept lies in one of the triangle's bins.
const PAD: f64 = 1e-6;

/// Triangles by bin, in compressed rows: bin k holds `items[starts[k]..starts[k + 1]]`.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct Bins {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    starts: Vec<usize>,
    items: Vec<u32>,
}

/// The padded x-y box (x min, x max, y min, y max) of a triangle.
fn padded_box(t: &[[f64; 3]; 3]) -> [f64; 4] {
    let (x_lo, x_hi) = (t[0][0].min(t[1][0]).min(t[2][0]), t[0][0].max(t[1][0]).max(t[2][0]));
    let (y_lo, y_hi) = (t[0][1].min(t[1][1]).min(t[2][1]), t[0][1].max(t[1][1]).max(t[2][1]));
    let pad = PAD * (x_hi - x_lo).max(y_hi - y_lo);
    [x_lo - pad, x_hi + pad, y_lo - pad, y_hi + pad]
}

impl Bins {
    /// The bins of the `n` triangles `triangle(0)` .. `triangle(n - 1)` (finite points).
    pub(crate) fn build(n: usize, triangle: impl Fn(usize) -> [[f64; 3]; 3]) -> Self {
        let boxes: Vec<[f64; 4]> = (0..n).map(|i| padded_box(&triangle(i))).collect();
        let mut b = Self {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
            ..Self::default()
        };
        for e in &boxes {
            (b.x0, b.x1, b.y0, b.y1) =
                (b.x0.min(e[0]), b.x1.max(e[1]), b.y0.min(e[2]), b.y1.max(e[3]));
        }
        let (w, h) = (b.x1 - b.x0, b.y1 - b.y0);
        let side = MAX_BINS_PER_SIDE as f64;
        b.cell = (w * h / n.max(1) as f64).sqrt().max(w / side).max(h / side);
        if !(b.cell > 0.0 && b.cell.is_finite()) {
            b.cell = 1.0;
        }
        // Many large triangles would each fill many bins: coarser bins until the entries stay
        // within a budget (one bin holding every triangle at worst), so memory stays bounded.
        let budget = ENTRIES_PER_TRIANGLE * n.max(1024);
        let ranges = loop {
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped")]
            let count = |len: f64| ((len / b.cell).floor().clamp(0.0, side - 1.0) as usize) + 1;
            (b.nx, b.ny) = (count(w), count(h));
            let ranges: Vec<[usize; 4]> = boxes
                .iter()
                .map(|e| {
                    let ([c0, r0], [c1, r1]) = (b.bin(e[0], e[2]), b.bin(e[1], e[3]));
                    [c0, c1, r0, r1]
                })
                .collect();
            let entries = ranges
                .iter()
                .fold(0usize, |sum, r| sum.saturating_add((r[1] - r[0] + 1) * (r[3] - r[2] + 1)));
            if entries <= budget || b.nx * b.ny == 1 {
                break ranges;
            }
            b.cell *= 2.0;
        };
        let mut counts = vec![0usize; b.nx * b.ny + 1];
        for &[c0, c1, r0, r1] in &ranges {
            for r in r0..=r1 {
                for c in c0..=c1 {
                    counts[r * b.nx + c + 1] += 1;
                }
            }
        }
        for k in 1..counts.len() {
            counts[k] += counts[k - 1];
        }
        let mut next = counts.clone();
        b.items = vec![0; counts[counts.len() - 1]];
        for (i, &[c0, c1, r0, r1]) in ranges.iter().enumerate() {
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let slot = &mut next[r * b.nx + c];
                    // Fewer than 2^32 triangles: the mesh indexes its vertices with u32.
                    b.items[*slot] = u32::try_from(i).unwrap_or(u32::MAX);
                    *slot += 1;
                }
            }
        }
        b.starts = counts;
        b
    }

    /// How many entries the bins hold.
    #[cfg(test)]
    pub(crate) fn entries(&self) -> usize {
        self.items.len()
    }

    /// The (column, row) of the bin holding (x, y), clamped to the grid.
    fn bin(&self, x: f64, y: f64) -> [usize; 2] {
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped")]
        let at = |v: f64, v0: f64, n: usize| {
            ((v - v0) / self.cell).floor().clamp(0.0, (n - 1) as f64) as usize
        };
        [at(x, self.x0, self.nx), at(y, self.y0, self.ny)]
    }

    /// The triangles whose padded box may hold (x, y): none outside every box (or for NaN).
    pub(crate) fn near(&self, x: f64, y: f64) -> &[u32] {
        if !(x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1) || self.nx == 0 {
            return &[];
        }
        let [c, r] = self.bin(x, y);
        let k = r * self.nx + c;
        &self.items[self.starts[k]..self.starts[k + 1]]
    }
}
