//! A regular grid of height samples: the common form of every raster DEM.

use std::path::{Path, PathBuf};

/// Why terrain could not be read or used.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// The file could not be read.
    #[error("{}: cannot read it", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not what its format says, or uses a layout saltus does not read.
    #[error("{}: {problem}", .path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, and what was expected.
        problem: Box<FormatProblem>,
    },
}

/// What is wrong with a terrain file: the part of [`TerrainError::Format`] after its path.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FormatProblem {
    /// A label (PDS3, ISIS3, PDS4) has no keyword or element that saltus needs.
    #[error("{label}: {within} has no {name}; expected it")]
    Missing {
        /// What the label is: `PDS3 label`, `ISIS3 label`, `PDS4 label`.
        label: &'static str,
        /// Where it was looked for, in words: `the label`, `OBJECT IMAGE (line 12)`, or an
        /// element's path.
        within: String,
        /// The keyword or element.
        name: String,
    },
    /// A label's keyword or element has a value that is not of the kind saltus needs.
    #[error("{label}: {}{keyword} is {value}; expected {expected}", line_prefix(*.line))]
    Value {
        /// What the label is: `PDS3 label`, `ISIS3 label`, `PDS4 label`.
        label: &'static str,
        /// The line of the keyword (ODL labels; none for an XML element).
        line: Option<usize>,
        /// The keyword, with its object (`IMAGE.LINES`), or the element's path.
        keyword: String,
        /// The value as the label writes it (an element's text in quotes).
        value: String,
        /// What it must be.
        expected: Expected,
    },
    /// A raster of more samples than saltus reads.
    #[error(
        "the raster is {cols} x {rows} samples; at most {max} samples are read (e.g. 16384 x 16384)"
    )]
    TooLarge {
        /// Its columns.
        cols: usize,
        /// Its rows.
        rows: usize,
        /// The most samples read ([`crate::MAX_SAMPLES`]).
        max: usize,
    },
    /// A file too short for the samples its label says it holds.
    #[error("the file has {file_bytes} bytes, too few for {holding}: it is truncated")]
    Truncated {
        /// The file's length, bytes.
        file_bytes: u64,
        /// What it should hold, in words: `a 3 x 4 PC_REAL image from byte 65`.
        holding: String,
    },
    /// Any other fault, in words (still to be given a variant of its own).
    #[error("{0}")]
    Message(
        /// What is wrong, and what was expected.
        String,
    ),
}

/// The kind of value a [`FormatProblem::Value`] expected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Expected {
    /// A number.
    #[error("a number")]
    Number,
    /// A finite number.
    #[error("a finite number")]
    FiniteNumber,
    /// A whole number of at least `min`.
    #[error("a whole number >= {min}")]
    WholeNumber {
        /// The least.
        min: i128,
    },
    /// A name (text, not a number).
    #[error("a name")]
    Name,
    /// One of these names (in any case).
    #[error("{}", one_of(.0))]
    OneOf(
        /// The names, as the format spells them.
        &'static [&'static str],
    ),
}

/// `names` as a choice in words: `A or B`, `A, B or C`.
fn one_of(names: &[&str]) -> String {
    match names.split_last() {
        None => String::new(),
        Some((last, [])) => (*last).to_owned(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

fn line_prefix(line: Option<usize>) -> String {
    line.map_or_else(String::new, |l| format!("line {l}: "))
}

/// Why [`Grid::new`] refused its samples.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// Fewer than 2 columns or 2 rows.
    #[error("a grid needs at least 2 x 2 samples, got {cols} x {rows}")]
    TooSmall {
        /// Columns given.
        cols: usize,
        /// Rows given.
        rows: usize,
    },
    /// A spacing is not finite or not > 0.
    #[error("cell size must be finite and > 0, got {dx_m} x {dy_m}")]
    Spacing {
        /// Column spacing given, m.
        dx_m: f64,
        /// Row spacing given, m.
        dy_m: f64,
    },
    /// The origin is not finite.
    #[error("origin must be finite, got ({x0_m}, {y0_m})")]
    Origin {
        /// x of column 0 given, m.
        x0_m: f64,
        /// y of row 0 given, m.
        y0_m: f64,
    },
    /// A sample is infinite or NaN (holes are `None`, not NaN).
    #[error("sample at row {row}, column {col} is {value_m}, not a finite height")]
    NotFinite {
        /// Row of the sample.
        row: usize,
        /// Column of the sample.
        col: usize,
        /// The value, m.
        value_m: f64,
    },
    /// The samples do not number `cols * rows`.
    #[error("{cols} x {rows} grid needs {} samples, got {got}", cols.saturating_mul(*rows))]
    SampleCount {
        /// Columns.
        cols: usize,
        /// Rows.
        rows: usize,
        /// Samples given.
        got: usize,
    },
    /// No sample has a height.
    #[error("every sample is a hole (no data)")]
    AllHoles,
}

impl TerrainError {
    /// A [`TerrainError::Format`] for `path`, with the fault in words
    /// ([`FormatProblem::Message`]).
    pub fn format(path: &Path, message: impl Into<String>) -> Self {
        Self::problem(path, FormatProblem::Message(message.into()))
    }

    /// A [`TerrainError::Format`] for `path` with `problem`.
    pub fn problem(path: &Path, problem: FormatProblem) -> Self {
        Self::Format { path: path.to_owned(), problem: Box::new(problem) }
    }
}

/// Height samples on a regular grid, x east and y north, in metres.
///
/// Sample (row r, column c) stands at x = `x0_m + c * dx_m`, y = `y0_m - r * dy_m`: row 0 is the
/// northern row, as in images and GeoTIFF. Holes (no data) are `None` through [`Grid::height`].
///
/// A grid that is a window of a larger DEM ([`Grid::window`], a GeoTIFF's corridor) keeps the
/// DEM's origin and its own first sample's index in it: its positions and its fractional
/// indices ([`Grid::to_index`], of the DEM's samples) are computed by the same expressions as
/// the DEM's, so a window gives the DEM's heights, slices and triangles bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Columns, >= 2.
    pub cols: usize,
    /// Rows, >= 2.
    pub rows: usize,
    /// x of column 0, m.
    pub x0_m: f64,
    /// y of row 0 (the northern row), m.
    pub y0_m: f64,
    /// Column spacing, m, > 0.
    pub dx_m: f64,
    /// Row spacing, m, > 0 (y decreases by it from one row to the next).
    pub dy_m: f64,
    /// Heights, row-major, m; NaN marks a hole and never leaves this type.
    heights_m: Vec<f64>,
    /// The extent of the whole DEM when this grid is a window of it.
    dem: Option<Extent>,
    /// The whole DEM's sample (0, 0), m (`(x0_m, y0_m)` unless this grid is a window).
    dem_origin_m: (f64, f64),
    /// This grid's sample (0, 0) as (column, row) of the whole DEM.
    first: (usize, usize),
}

impl Grid {
    /// A grid of `cols` x `rows` samples; `heights_m` row-major with `None` for holes.
    ///
    /// # Errors
    /// [`GridError`] when the sizes do not match, the grid is smaller than 2 x 2, a spacing or
    /// origin is not finite and positive, a height is not finite, or every sample is a hole.
    pub fn new(
        cols: usize,
        rows: usize,
        origin_m: (f64, f64),
        spacing_m: (f64, f64),
        heights_m: impl IntoIterator<Item = Option<f64>>,
    ) -> Result<Self, GridError> {
        let (x0_m, y0_m) = origin_m;
        let (dx_m, dy_m) = spacing_m;
        if cols < 2 || rows < 2 {
            return Err(GridError::TooSmall { cols, rows });
        }
        if !(dx_m.is_finite() && dx_m > 0.0 && dy_m.is_finite() && dy_m > 0.0) {
            return Err(GridError::Spacing { dx_m, dy_m });
        }
        if !(x0_m.is_finite() && y0_m.is_finite()) {
            return Err(GridError::Origin { x0_m, y0_m });
        }
        let mut z = Vec::with_capacity(cols * rows);
        let mut any = false;
        for (i, h) in heights_m.into_iter().enumerate() {
            match h {
                Some(v) if v.is_finite() => {
                    any = true;
                    z.push(v);
                }
                Some(value_m) => {
                    return Err(GridError::NotFinite { row: i / cols, col: i % cols, value_m });
                }
                None => z.push(f64::NAN),
            }
        }
        if z.len() != cols * rows {
            return Err(GridError::SampleCount { cols, rows, got: z.len() });
        }
        if !any {
            return Err(GridError::AllHoles);
        }
        Ok(Self {
            cols,
            rows,
            x0_m,
            y0_m,
            dx_m,
            dy_m,
            heights_m: z,
            dem: None,
            dem_origin_m: (x0_m, y0_m),
            first: (0, 0),
        })
    }

    /// The height at (column, row), `None` for a hole or outside the grid.
    #[must_use]
    pub fn height(&self, col: usize, row: usize) -> Option<f64> {
        if col >= self.cols || row >= self.rows {
            return None;
        }
        self.sample(row * self.cols + col)
    }

    /// The height of the sample at `k` in row-major order, `None` for a hole (NaN).
    fn sample(&self, k: usize) -> Option<f64> {
        let z = self.heights_m[k];
        (!z.is_nan()).then_some(z)
    }

    /// The world (x, y) of sample (column, row), computed from the whole DEM's origin and the
    /// sample's index in it.
    #[must_use]
    pub fn position(&self, col: usize, row: usize) -> (f64, f64) {
        let (x0, y0) = self.dem_origin_m;
        let (c, r) = (self.first.0 + col, self.first.1 + row);
        (x0 + c as f64 * self.dx_m, y0 - r as f64 * self.dy_m)
    }

    /// The columns and rows whose samples may lie within `region` (a sample's margin wider
    /// on each side, within the grid): what a scan of the region needs to visit.
    #[must_use]
    pub fn index_window(
        &self,
        region: &Extent,
    ) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        match self.samples_within(region) {
            Some(((c0, c1), (r0, r1))) => {
                let f = self.first;
                (c0 - f.0..c1 - f.0 + 1, r0 - f.1..r1 - f.1 + 1)
            }
            None => (0..0, 0..0),
        }
    }

    /// [`sample_range_within`] this grid's samples: the DEM's columns and rows (first, last)
    /// covering `w` and one more on each side; `None` when `w` misses the grid.
    fn samples_within(&self, w: &Extent) -> Option<((usize, usize), (usize, usize))> {
        let (f, last) = (self.first, (self.first.0 + self.cols - 1, self.first.1 + self.rows - 1));
        sample_range_within(
            ((f.0, last.0), (f.1, last.1)),
            self.dem_origin_m,
            (self.dx_m, self.dy_m),
            w,
        )
    }

    /// This grid's sample (0, 0) as (column, row) of the whole DEM ((0, 0) unless a window).
    #[must_use]
    pub fn first_sample(&self) -> (usize, usize) {
        self.first
    }
}

/// The horizontal extent of a grid's samples, in the grid's own units (projected metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    /// x of the western column, m.
    pub x_min_m: f64,
    /// x of the eastern column, m.
    pub x_max_m: f64,
    /// y of the southern row, m.
    pub y_min_m: f64,
    /// y of the northern row, m.
    pub y_max_m: f64,
}

impl Extent {
    /// The bounding box of the horizontal positions `a` and `b`, m, grown by `grow_m` on
    /// each side.
    #[must_use]
    pub fn around(a: [f64; 3], b: [f64; 3], grow_m: f64) -> Self {
        Self {
            x_min_m: a[0].min(b[0]) - grow_m,
            x_max_m: a[0].max(b[0]) + grow_m,
            y_min_m: a[1].min(b[1]) - grow_m,
            y_max_m: a[1].max(b[1]) + grow_m,
        }
    }
}

impl std::fmt::Display for Extent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "x from {} to {} m, y from {} to {} m",
            self.x_min_m, self.x_max_m, self.y_min_m, self.y_max_m
        )
    }
}

/// The columns and rows (first, last) of the samples of a `cols` x `rows` grid (first sample at
/// `origin`, spacing `spacing`, rows going south) that cover `w`, one sample beyond each side
/// so that every cell under the window is whole, clamped to the grid; `None` when the window
/// misses the grid (or is not finite).
pub(crate) fn sample_range(
    cols: usize,
    rows: usize,
    origin: (f64, f64),
    spacing: (f64, f64),
    w: &Extent,
) -> Option<((usize, usize), (usize, usize))> {
    let last = (cols.checked_sub(1)?, rows.checked_sub(1)?);
    sample_range_within(((0, last.0), (0, last.1)), origin, spacing, w)
}

/// [`sample_range`] clamped to the columns and rows `within` (first, last) of a DEM.
fn sample_range_within(
    within: ((usize, usize), (usize, usize)),
    origin: (f64, f64),
    spacing: (f64, f64),
    w: &Extent,
) -> Option<((usize, usize), (usize, usize))> {
    let ((x0, y0), (dx, dy)) = (origin, spacing);
    let c_lo = ((w.x_min_m - x0) / dx).floor() - 1.0;
    let c_hi = ((w.x_max_m - x0) / dx).ceil() + 1.0;
    let r_lo = ((y0 - w.y_max_m) / dy).floor() - 1.0;
    let r_hi = ((y0 - w.y_min_m) / dy).ceil() + 1.0;
    let ((first_c, last_c), (first_r, last_r)) = within;
    let (first_c, last_c, first_r, last_r) =
        (first_c as f64, last_c as f64, first_r as f64, last_r as f64);
    // Written so that NaN fails every test.
    if !(c_hi >= first_c
        && r_hi >= first_r
        && c_lo <= last_c
        && r_lo <= last_r
        && c_lo <= c_hi
        && r_lo <= r_hi)
    {
        return None;
    }
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped")]
    let clamp = |v: f64, first: f64, last: f64| v.clamp(first, last) as usize;
    Some((
        (clamp(c_lo, first_c, last_c), clamp(c_hi, first_c, last_c)),
        (clamp(r_lo, first_r, last_r), clamp(r_hi, first_r, last_r)),
    ))
}

impl Grid {
    /// The part of the grid under `w`: the samples covering it and one more on each side,
    /// clamped to the grid, a window of the same DEM (what
    /// [`crate::Dem::open`] reads from a GeoTIFF, the same samples with the
    /// same positions); `None` when `w` misses the grid or the part holds only holes.
    #[must_use]
    pub fn window(&self, w: &Extent) -> Option<Self> {
        let f = self.first;
        let ((c0, c1), (r0, r1)) = self.samples_within(w)?;
        let heights = (r0..=r1)
            .flat_map(|r| (c0..=c1).map(move |c| (r - f.1, c - f.0)))
            .map(|(r, c)| self.height(c, r));
        let part = Self::new(c1 - c0 + 1, r1 - r0 + 1, (0.0, 0.0), (self.dx_m, self.dy_m), heights);
        Some(part.ok()?.cut_from(self.dem_extent(), self.dem_origin_m, (c0, r0)))
    }

    /// This grid as the window from sample `first` (column, row) of a DEM whose sample (0, 0)
    /// is at `dem_origin_m` and whose samples span `dem`.
    #[must_use]
    pub(crate) fn cut_from(
        mut self,
        dem: Extent,
        dem_origin_m: (f64, f64),
        first: (usize, usize),
    ) -> Self {
        self.dem = Some(dem);
        self.dem_origin_m = dem_origin_m;
        self.first = first;
        (self.x0_m, self.y0_m) = self.position(0, 0);
        self
    }

    /// This window of a DEM followed to the east by the columns `taken` of `next`, a window of
    /// the same rows: one window of the DEM continued past this one's last column, every
    /// position from the DEM's origin and the continued column's index (what a DEM all round
    /// the body continued across its seam by its first columns is). `None` when `next` has
    /// other rows or `taken` is empty or not within its columns.
    pub(crate) fn followed_by(&self, next: &Self, taken: std::ops::Range<usize>) -> Option<Self> {
        let rows_match = next.rows == self.rows && next.first.1 == self.first.1;
        if !(rows_match && taken.start < taken.end && taken.end <= next.cols) {
            return None;
        }
        let cols = self.cols + taken.len();
        let heights = (0..self.rows).flat_map(|r| {
            let taken = taken.clone();
            (0..self.cols)
                .map(move |c| self.height(c, r))
                .chain(taken.map(move |c| next.height(c, r)))
        });
        let joined =
            Self::new(cols, self.rows, (0.0, 0.0), (self.dx_m, self.dy_m), heights).ok()?;
        Some(joined.cut_from(self.dem_extent(), self.dem_origin_m, self.first))
    }

    /// The extent of the whole DEM this grid was read from: its own extent, or the DEM's when
    /// the grid is a window of it (what errors about ends outside the terrain give).
    #[must_use]
    pub fn dem_extent(&self) -> Extent {
        self.dem.unwrap_or_else(|| self.extent())
    }

    /// The extent of the samples: the first and last column's x, the last and first row's y.
    #[must_use]
    pub fn extent(&self) -> Extent {
        let (x_max_m, y_min_m) = self.position(self.cols - 1, self.rows - 1);
        Extent { x_min_m: self.x0_m, x_max_m, y_min_m, y_max_m: self.y0_m }
    }

    /// Whether world (x, y) is inside the grid (on its outer edge counts as inside).
    #[must_use]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (i, j) = self.to_index(x, y);
        self.cell_of(i, j).is_some()
    }

    /// The largest t in [0, 1] such that the segment from world `a` to world `a + t (b - a)`
    /// stays inside the grid's edges, for `a` inside; `None` when `a` is outside.
    #[must_use]
    pub fn exit_parameter(&self, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
        if !self.contains(a.0, a.1) {
            return None;
        }
        let (i0, j0) = self.local_index(self.to_index(a.0, a.1));
        let (i1, j1) = self.local_index(self.to_index(b.0, b.1));
        let mut t_out = 1.0_f64;
        for (v0, v1, max) in [(i0, i1, (self.cols - 1) as f64), (j0, j1, (self.rows - 1) as f64)] {
            let d = v1 - v0;
            // The exact edge: the slack only decides whether an end counts as inside.
            let (lo, hi) = (0.0, max);
            if d > 0.0 {
                t_out = t_out.min((hi - v0) / d);
            } else if d < 0.0 {
                t_out = t_out.min((lo - v0) / d);
            }
        }
        Some(t_out.clamp(0.0, 1.0))
    }
}

/// Slack, in cells, for a point on the outer edge of a grid to count as inside.
const EDGE_SLACK_CELLS: f64 = 1e-9;

/// The cell, along an axis of `samples` samples, holding fractional index `v`, and `v`
/// clamped onto the axis: the last cell holds the far edge; `None` outside (beyond the slack)
/// or for NaN.
fn cell_on_axis(v: f64, samples: usize) -> Option<(usize, f64)> {
    let max = (samples - 1) as f64;
    if !(v >= -EDGE_SLACK_CELLS && v <= max + EDGE_SLACK_CELLS) {
        return None;
    }
    let v = v.clamp(0.0, max);
    // Not negative, so the cast is the floor (a call to libm's `floor` where the target has no
    // rounding instruction).
    Some(((v as usize).min(samples - 2), v))
}

impl Grid {
    /// Fractional coordinates (column, row) of world (x, y) among the whole DEM's samples (of
    /// a window too: the numbers the DEM gives). [`Grid::cell_of`] and
    /// [`Grid::height_at_index`] take them.
    #[must_use]
    pub fn to_index(&self, x: f64, y: f64) -> (f64, f64) {
        let (x0, y0) = self.dem_origin_m;
        ((x - x0) / self.dx_m, (y0 - y) / self.dy_m)
    }

    /// A fractional index of the DEM as one of this grid's: shifted by whole numbers, exactly
    /// (for indices below 2^52).
    fn local_index(&self, (i, j): (f64, f64)) -> (f64, f64) {
        (i - self.first.0 as f64, j - self.first.1 as f64)
    }

    /// The cell (column, row of this grid) of its north-west corner holding fractional index
    /// (i, j) of the DEM ([`Grid::to_index`]), and the fractions inside it; `None` outside the
    /// grid.
    #[must_use]
    pub fn cell_of(&self, i: f64, j: f64) -> Option<(usize, usize, f64, f64)> {
        let (i, j) = self.local_index((i, j));
        let (c, i) = cell_on_axis(i, self.cols)?;
        let (r, j) = cell_on_axis(j, self.rows)?;
        Some((c, r, i - c as f64, j - r as f64))
    }

    /// The column (of this grid) of the cells holding fractional column index `i` of the DEM
    /// ([`Grid::cell_of`]'s); `None` outside the grid.
    #[must_use]
    pub fn column_of(&self, i: f64) -> Option<usize> {
        cell_on_axis(self.local_index((i, 0.0)).0, self.cols).map(|(c, _)| c)
    }

    /// The row (of this grid) of the cells holding fractional row index `j` of the DEM
    /// ([`Grid::cell_of`]'s); `None` outside the grid.
    #[must_use]
    pub fn row_of(&self, j: f64) -> Option<usize> {
        cell_on_axis(self.local_index((0.0, j)).1, self.rows).map(|(r, _)| r)
    }

    /// The height of the triangulated surface at fractional index (i, j) of the DEM
    /// ([`Grid::to_index`]). Each cell splits
    /// along its north-west to south-east diagonal into the triangles (NW, SE, NE) and
    /// (NW, SW, SE); `None` outside the grid or where a corner of the triangle is a hole.
    #[must_use]
    pub fn height_at_index(&self, i: f64, j: f64) -> Option<f64> {
        let (c, r, fi, fj) = self.cell_of(i, j)?;
        // The cell's corners are samples: c + 1 < cols and r + 1 < rows.
        let nw_at = r * self.cols + c;
        let nw = self.sample(nw_at)?;
        let se = self.sample(nw_at + self.cols + 1)?;
        if fi >= fj {
            let ne = self.sample(nw_at + 1)?;
            Some(nw + fi * (ne - nw) + fj * (se - ne))
        } else {
            let sw = self.sample(nw_at + self.cols)?;
            Some(nw + fj * (sw - nw) + fi * (se - sw))
        }
    }

    /// The height of the triangulated surface at world (x, y); see [`Grid::height_at_index`].
    #[must_use]
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let (i, j) = self.to_index(x, y);
        self.height_at_index(i, j)
    }

    /// The two triangles of cell (column, row), as world points, each `None` where a corner
    /// is a hole: (NW, SE, NE) and (NW, SW, SE).
    #[must_use]
    pub fn cell_triangles(&self, col: usize, row: usize) -> [Option<[[f64; 3]; 3]>; 2] {
        let corner = |c: usize, r: usize| {
            self.height(c, r).map(|z| {
                let (x, y) = self.position(c, r);
                [x, y, z]
            })
        };
        let (nw, ne) = (corner(col, row), corner(col + 1, row));
        let (sw, se) = (corner(col, row + 1), corner(col + 1, row + 1));
        [
            nw.zip(se).zip(ne).map(|((a, b), c)| [a, b, c]),
            nw.zip(sw).zip(se).map(|((a, b), c)| [a, b, c]),
        ]
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the values compared are the ones given")]

    use super::*;

    fn ramp(n: usize) -> impl Iterator<Item = Option<f64>> {
        (0..n).map(|i| Some(i as f64))
    }

    #[test]
    fn bad_grids_are_refused_by_variant() {
        let new = |cols, rows, origin, spacing, z: Vec<Option<f64>>| {
            Grid::new(cols, rows, origin, spacing, z).unwrap_err()
        };
        let z4: Vec<_> = ramp(4).collect();
        assert_eq!(
            new(1, 4, (0.0, 0.0), (1.0, 1.0), z4.clone()),
            GridError::TooSmall { cols: 1, rows: 4 }
        );
        assert!(matches!(
            new(2, 2, (0.0, 0.0), (0.0, 1.0), z4.clone()),
            GridError::Spacing { dx_m, .. } if dx_m == 0.0
        ));
        assert!(matches!(
            new(2, 2, (f64::NAN, 0.0), (1.0, 1.0), z4.clone()),
            GridError::Origin { x0_m, .. } if x0_m.is_nan()
        ));
        let mut inf = z4.clone();
        inf[3] = Some(f64::INFINITY);
        assert!(matches!(
            new(2, 2, (0.0, 0.0), (1.0, 1.0), inf),
            GridError::NotFinite { row: 1, col: 1, value_m } if value_m == f64::INFINITY
        ));
        let e = new(2, 3, (0.0, 0.0), (1.0, 1.0), z4);
        assert_eq!(e, GridError::SampleCount { cols: 2, rows: 3, got: 4 });
        assert_eq!(e.to_string(), "2 x 3 grid needs 6 samples, got 4");
        assert_eq!(new(2, 2, (0.0, 0.0), (1.0, 1.0), vec![None; 4]), GridError::AllHoles);
        assert!(Grid::new(2, 2, (0.0, 0.0), (1.0, 1.0), ramp(4)).is_ok());
    }
}
