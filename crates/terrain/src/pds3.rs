//! PDS3 `.IMG` DEMs (HiRISE and CTX DTMs, LOLA polar products) read into a [`Grid`], with an
//! attached label or a detached `.LBL`.
//!
//! The label is parsed by [`crate::odl`]; the reader then takes, from the first `IMAGE` object:
//! `LINES`, `LINE_SAMPLES`, `BANDS` (1 if absent), `SAMPLE_TYPE`, `SAMPLE_BITS`,
//! `SCALING_FACTOR` (1) and `OFFSET` (0), `MISSING_CONSTANT`, `VALID_MINIMUM`, `VALID_MAXIMUM`,
//! `LINE_PREFIX_BYTES` and `LINE_SUFFIX_BYTES` (0); from the root, `^IMAGE` and
//! `RECORD_BYTES`; and from the first `IMAGE_MAP_PROJECTION` object: `MAP_PROJECTION_TYPE`,
//! `MAP_SCALE`, `LINE_PROJECTION_OFFSET`, `SAMPLE_PROJECTION_OFFSET`, `CENTER_LATITUDE`,
//! `CENTER_LONGITUDE`, `A_AXIS_RADIUS` and `MAP_PROJECTION_ROTATION` (0).
//!
//! Positions are the product's projected metres (equirectangular or polar stereographic), as
//! GDAL's PDS driver gives them: the centre of sample s of line l (both 0-based) stands at
//! x = (s - `SAMPLE_PROJECTION_OFFSET`) * `MAP_SCALE`, y = (`LINE_PROJECTION_OFFSET` - l) *
//! `MAP_SCALE`: the offsets are the projection origin's position in pixels from the centre of
//! the first pixel. Heights are `raw * SCALING_FACTOR + OFFSET`, m.
//!
//! A `SIMPLE CYLINDRICAL` map (MOLA MEGDR, LOLA LDEM) is in longitude and latitude degrees,
//! read by [`read_pds3_dem`] (what [`crate::Dem::open`] uses) as a
//! [`crate::Dem::Geographic`] on the sphere of `A_AXIS_RADIUS` (`<KM>`, or `<M>`). The
//! offsets count pixels from the first pixel's centre as above, so the centre of sample s of
//! line l (0-based) stands at lon = `CENTER_LONGITUDE` + (s - `SAMPLE_PROJECTION_OFFSET`) /
//! `MAP_RESOLUTION`, lat = (`LINE_PROJECTION_OFFSET` - l) / `MAP_RESOLUTION`, degrees, with
//! `MAP_RESOLUTION` in `<PIX/DEG>` and positive. `POSITIVE_LONGITUDE_DIRECTION` is `EAST`
//! (when absent too) or `WEST`: then `CENTER_LONGITUDE` is a west longitude, converted to the
//! east longitude -`CENTER_LONGITUDE` mod 360, and the samples still run eastward.
//! [`read_pds3`], which gives metres, refuses such a map, naming why.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use crate::geographic::GeoExtent;
use crate::grid::{Expected, Extent, FormatProblem, Grid, GridError, TerrainError, sample_range};
use crate::odl::{self, Block, Value};
use crate::reader::{check_size, grid_error, io_error};
use crate::{Dem, DemWindow};

/// The most bytes read as a label: labels of real products are a few kilobytes.
pub const MAX_LABEL_BYTES: usize = 1 << 20;

/// How samples are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SampleKind {
    /// IEEE 754 floats.
    Real,
    /// Two's complement integers.
    Signed,
    /// Unsigned integers.
    Unsigned,
}

/// The layout of one sample: kind, bytes and byte order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SampleFormat {
    pub(crate) kind: SampleKind,
    pub(crate) bytes: usize,
    pub(crate) little_endian: bool,
}

impl SampleFormat {
    /// The sample at the start of `b` (at least `self.bytes` long), and whether it is an ISIS
    /// special pixel value (null, low or high saturation).
    pub(crate) fn decode(&self, b: &[u8]) -> Option<(f64, bool)> {
        let le = self.little_endian;
        Some(match (self.kind, self.bytes) {
            (SampleKind::Real, 4) => {
                let bits = u32::from_le_bytes(le_bytes(b, le)?);
                // ISIS's 4-byte specials: NULL 0xFF7FFFFB to HRS 0xFF7FFFFF.
                (f64::from(f32::from_bits(bits)), (0xFF7F_FFFB..=0xFF7F_FFFF).contains(&bits))
            }
            (SampleKind::Real, 8) => {
                let bits = u64::from_le_bytes(le_bytes(b, le)?);
                // ISIS's 8-byte specials: NULL 0xFFEFFFFFFFFFFFFB to HRS 0xFFEFFFFFFFFFFFFF.
                (
                    f64::from_bits(bits),
                    (0xFFEF_FFFF_FFFF_FFFB..=0xFFEF_FFFF_FFFF_FFFF).contains(&bits),
                )
            }
            (SampleKind::Signed, 1) => (f64::from(i8::from_ne_bytes([*b.first()?])), false),
            (SampleKind::Unsigned, 1) => (f64::from(*b.first()?), false),
            (SampleKind::Signed, 2) => (f64::from(i16::from_le_bytes(le_bytes(b, le)?)), false),
            (SampleKind::Unsigned, 2) => (f64::from(u16::from_le_bytes(le_bytes(b, le)?)), false),
            (SampleKind::Signed, 4) => (f64::from(i32::from_le_bytes(le_bytes(b, le)?)), false),
            (SampleKind::Unsigned, 4) => (f64::from(u32::from_le_bytes(le_bytes(b, le)?)), false),
            _ => return None,
        })
    }
}

/// The first `N` bytes of `b` in little-endian order: reversed unless `le`, they are in
/// big-endian order; `None` when `b` is shorter.
fn le_bytes<const N: usize>(b: &[u8], le: bool) -> Option<[u8; N]> {
    let mut a: [u8; N] = b.get(..N)?.try_into().ok()?;
    if !le {
        a.reverse();
    }
    Some(a)
}

/// The sample types of PDS3 (the Standards Reference, appendix C) and their layouts.
fn sample_format(sample_type: &str, bits: i128) -> Option<SampleFormat> {
    let t = sample_type.to_ascii_uppercase().replace(' ', "_");
    let (kind, little_endian) = match t.as_str() {
        "PC_REAL" => (SampleKind::Real, true),
        "IEEE_REAL" | "REAL" | "MAC_REAL" | "SUN_REAL" | "FLOAT" => (SampleKind::Real, false),
        "LSB_INTEGER" | "PC_INTEGER" | "VAX_INTEGER" | "LSB_SIGNED_INTEGER" => {
            (SampleKind::Signed, true)
        }
        "MSB_INTEGER" | "INTEGER" | "MAC_INTEGER" | "SUN_INTEGER" | "MSB_SIGNED_INTEGER" => {
            (SampleKind::Signed, false)
        }
        "LSB_UNSIGNED_INTEGER" | "PC_UNSIGNED_INTEGER" | "VAX_UNSIGNED_INTEGER" => {
            (SampleKind::Unsigned, true)
        }
        "MSB_UNSIGNED_INTEGER"
        | "UNSIGNED_INTEGER"
        | "MAC_UNSIGNED_INTEGER"
        | "SUN_UNSIGNED_INTEGER" => (SampleKind::Unsigned, false),
        _ => return None,
    };
    let supported = match kind {
        SampleKind::Real => matches!(bits, 32 | 64),
        SampleKind::Signed | SampleKind::Unsigned => matches!(bits, 8 | 16 | 32),
    };
    let bytes = usize::try_from(bits / 8).ok().filter(|_| supported)?;
    Some(SampleFormat { kind, bytes, little_endian })
}

/// A label, where it came from, and the errors that name its keywords.
pub(crate) struct Ctx<'a> {
    /// The label's file.
    pub(crate) path: &'a Path,
    /// What the label is, to start each message: "PDS3 label".
    pub(crate) what: &'static str,
}

impl Ctx<'_> {
    pub(crate) fn err(&self, message: impl Into<String>) -> TerrainError {
        TerrainError::format(self.path, format!("{}: {}", self.what, message.into()))
    }

    /// A [`TerrainError::Format`] of this label's file for `problem`.
    pub(crate) fn problem(&self, problem: FormatProblem) -> TerrainError {
        TerrainError::problem(self.path, problem)
    }

    /// A [`FormatProblem::Value`]: `keyword` (on line `line`, when the message gives it) is
    /// `value`, not what was `expected`.
    pub(crate) fn value(
        &self,
        line: Option<usize>,
        keyword: impl Into<String>,
        value: impl std::fmt::Display,
        expected: Expected,
    ) -> TerrainError {
        self.problem(FormatProblem::Value {
            label: self.what,
            line,
            keyword: keyword.into(),
            value: value.to_string(),
            expected,
        })
    }

    /// The label at the start of `head` (the first bytes of the file, up to
    /// [`MAX_LABEL_BYTES`]).
    pub(crate) fn parse(&self, head: &[u8]) -> Result<odl::Label, TerrainError> {
        odl::parse(head).map_err(|e| {
            let cap = if head.len() == MAX_LABEL_BYTES {
                format!(" (only the first {MAX_LABEL_BYTES} bytes are read as the label)")
            } else {
                String::new()
            };
            self.err(format!("{e}{cap}"))
        })
    }

    /// `block.key`, which must be there.
    pub(crate) fn need<'b>(
        &self,
        block: &'b Block,
        key: &str,
    ) -> Result<(&'b Value, usize), TerrainError> {
        block.get(key).ok_or_else(|| {
            let at = if block.name.is_empty() {
                "the label".to_owned()
            } else {
                format!("{} {} (line {})", block.kind, block.name, block.line)
            };
            self.problem(FormatProblem::Missing {
                label: self.what,
                within: at,
                name: key.to_owned(),
            })
        })
    }

    /// A number of `block.key`, with its unit.
    pub(crate) fn number(
        &self,
        block: &Block,
        key: &str,
        value: &Value,
        line: usize,
    ) -> Result<(f64, Option<String>), TerrainError> {
        match value.as_number() {
            Some((v, unit)) if v.is_finite() => Ok((v, unit.map(str::to_owned))),
            _ => Err(self.value(
                Some(line),
                format!("{}{key}", prefix(block)),
                value,
                Expected::Number,
            )),
        }
    }

    pub(crate) fn need_number(
        &self,
        block: &Block,
        key: &str,
    ) -> Result<(f64, Option<String>), TerrainError> {
        let (v, line) = self.need(block, key)?;
        self.number(block, key, v, line)
    }

    pub(crate) fn opt_number(&self, block: &Block, key: &str) -> Result<Option<f64>, TerrainError> {
        match block.get(key) {
            None => Ok(None),
            Some((v, line)) => self.number(block, key, v, line).map(|n| Some(n.0)),
        }
    }

    /// A whole number of `block.key` in `min..=max`.
    pub(crate) fn count(
        &self,
        block: &Block,
        key: &str,
        default: Option<i128>,
        min: i128,
    ) -> Result<usize, TerrainError> {
        let (value, line) = match (block.get(key), default) {
            (Some(v), _) => v,
            (None, Some(d)) => return usize::try_from(d).map_err(|_| self.err("bad default")),
            (None, None) => self.need(block, key)?,
        };
        let integer = match value {
            Value::Number { integer: Some(i), radix: None, .. } => Some(*i),
            _ => None,
        };
        match integer.filter(|&i| i >= min).and_then(|i| usize::try_from(i).ok()) {
            Some(n) => Ok(n),
            None => Err(self.value(
                Some(line),
                format!("{}{key}", prefix(block)),
                value,
                Expected::WholeNumber { min },
            )),
        }
    }
}

/// `IMAGE.` for a key of the IMAGE object, nothing for the root.
fn prefix(block: &Block) -> String {
    if block.name.is_empty() { String::new() } else { format!("{}.", block.name) }
}

/// The first block named `name`, depth first.
pub(crate) fn find<'a>(block: &'a Block, name: &str) -> Option<&'a Block> {
    block.blocks().find_map(
        |b| {
            if b.name.eq_ignore_ascii_case(name) { Some(b) } else { find(b, name) }
        },
    )
}

/// Whether `bytes` start like a PDS3 label.
fn looks_like_label(bytes: &[u8]) -> bool {
    let start = bytes.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(bytes.len());
    bytes[start..].get(..14).is_some_and(|b| b.eq_ignore_ascii_case(b"PDS_VERSION_ID"))
}

/// Reads up to [`MAX_LABEL_BYTES`] from the start of `path`, and the file's length.
pub(crate) fn read_head(path: &Path) -> Result<(Vec<u8>, u64), TerrainError> {
    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let len = file.metadata().map_err(|e| io_error(path, e))?.len();
    let mut head = Vec::new();
    file.take(MAX_LABEL_BYTES as u64).read_to_end(&mut head).map_err(|e| io_error(path, e))?;
    Ok((head, len))
}

/// The sibling of `path` with extension `ext` in either case, if it exists.
fn sibling(path: &Path, ext: &str) -> Option<PathBuf> {
    [ext.to_ascii_uppercase(), ext.to_ascii_lowercase()]
        .into_iter()
        .map(|e| path.with_extension(e))
        .find(|p| p.is_file())
}

/// The file in the same directory as the label named `name`, matched case-insensitively when
/// the exact name is absent (PDS3 names are upper case; downloads are often lower case).
pub(crate) fn data_file(label: &Path, name: &str) -> PathBuf {
    let dir = label.parent().unwrap_or_else(|| Path::new(""));
    let exact = dir.join(name);
    if exact.is_file() {
        return exact;
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().eq_ignore_ascii_case(name) {
                return e.path();
            }
        }
    }
    exact
}

/// Reads a PDS3 DEM: an `.IMG` with an attached label, an `.IMG` whose label is in a sibling
/// `.LBL`, or the `.LBL` itself.
///
/// # Errors
/// [`TerrainError::Io`] when a file cannot be read; [`TerrainError::Format`] naming the label
/// keyword (and its line) that is missing or has a value saltus does not read: a sample type
/// or size other than those above, several bands, compressed data (`ENCODING_TYPE`), a map
/// projection other than equirectangular and polar stereographic (a simple cylindrical map,
/// in degrees, is read by [`read_pds3_dem`]), a rotated map, or an image that does not fit in
/// the file.
pub fn read_pds3(path: &Path) -> Result<Grid, TerrainError> {
    let (grid, geo, label_path) = read(path, None)?;
    match geo.radius_m {
        None => Ok(grid),
        Some(_) => Err(Ctx { path: &label_path, what: "PDS3 label" }.err(
            "IMAGE_MAP_PROJECTION.MAP_PROJECTION_TYPE is SIMPLE CYLINDRICAL: the product is in \
             longitude and latitude degrees, not metres, where this reader needs projected \
             metres: `saltus plan`, `saltus run`, `saltus slice` and `saltus batch` read \
             geographic DEMs (in a local east-north-up frame); elsewhere reproject it \
             (gdalwarp -t_srs with an equirectangular or polar stereographic SRS)",
        )),
    }
}

/// Reads a PDS3 DEM in projected metres (as [`read_pds3`]) or, for a `SIMPLE CYLINDRICAL`
/// map, in longitude and latitude degrees with the body's radius (`A_AXIS_RADIUS`); with
/// `window`, only the part under its [`DemWindow::projected`] (metres) or
/// [`DemWindow::geographic`] (degrees): only the image's lines under it are read, and of each
/// only its samples (a window of the DEM, the samples of the whole product at the same
/// positions, bit for bit).
///
/// # Errors
/// As [`read_pds3`], except that simple cylindrical maps are read; a [`TerrainError::Format`]
/// giving the DEM's extent when the window misses the DEM or holds only holes.
pub fn read_pds3_dem(path: &Path, window: Option<&DemWindow>) -> Result<Dem, TerrainError> {
    let (grid, geo, label_path) = read(path, window)?;
    crate::geographic::as_dem(&label_path, grid, geo.radius_m)
}

/// The grid of a PDS3 product (with `window`, of only the part under it: its
/// [`DemWindow::projected`] for a product in metres, its [`DemWindow::geographic`] for one in
/// degrees), its georeferencing and its label's path.
fn read(path: &Path, window: Option<&DemWindow>) -> Result<(Grid, MapGeo, PathBuf), TerrainError> {
    let (label_path, head, is_lbl) = find_label(path)?;
    let lp = label_path.as_path();
    let ctx = Ctx { path: lp, what: "PDS3 label" };
    let label = ctx.parse(&head)?;
    let root = &label.root;
    match root.get("PDS_VERSION_ID") {
        Some((v, _)) if v.as_str().is_some_and(|s| s.eq_ignore_ascii_case("PDS3")) => {}
        Some((v, line)) => {
            return Err(ctx.err(format!("line {line}: PDS_VERSION_ID is {v}; expected PDS3")));
        }
        None => return Err(ctx.err("no PDS_VERSION_ID; expected PDS_VERSION_ID = PDS3")),
    }

    // Where the image is.
    let (data_path, offset, pointer_line) = image_location(&ctx, root, path, is_lbl)?;

    // The image.
    let image = find(root, "IMAGE").ok_or_else(|| {
        ctx.err("no IMAGE object; expected OBJECT = IMAGE ... END_OBJECT = IMAGE")
    })?;
    if let Some((v, line)) = image.get("ENCODING_TYPE")
        && !v.as_str().is_some_and(|s| s.eq_ignore_ascii_case("N/A"))
    {
        return Err(ctx.err(format!(
            "line {line}: IMAGE.ENCODING_TYPE is {v}: compressed images are not read; expected \
             uncompressed samples (no ENCODING_TYPE)"
        )));
    }
    let rows = ctx.count(image, "LINES", None, 1)?;
    let cols = ctx.count(image, "LINE_SAMPLES", None, 1)?;
    let bands = ctx.count(image, "BANDS", Some(1), 1)?;
    if bands != 1 {
        let line = image.get("BANDS").map_or(0, |b| b.1);
        return Err(
            ctx.err(format!("line {line}: IMAGE.BANDS is {bands}; expected 1, a single-band DEM"))
        );
    }
    let format = image_sample_format(&ctx, image)?;
    let prefix_bytes = ctx.count(image, "LINE_PREFIX_BYTES", Some(0), 0)?;
    let suffix_bytes = ctx.count(image, "LINE_SUFFIX_BYTES", Some(0), 0)?;
    let scale = ctx.opt_number(image, "SCALING_FACTOR")?.unwrap_or(1.0);
    let add = ctx.opt_number(image, "OFFSET")?.unwrap_or(0.0);
    if scale == 0.0 {
        return Err(ctx.err("IMAGE.SCALING_FACTOR is 0; expected a non-zero factor"));
    }
    let special = Specials::from_label(&ctx, image, format)?;

    let geo = map_projection(&ctx, root)?;
    if window.is_none() {
        check_size(path, cols, rows)?;
    }
    let layout = Layout::lines(offset, (cols, rows), format.bytes, (prefix_bytes, suffix_bytes))
        .ok_or_else(|| ctx.err("a line of the image does not fit in memory"))?;
    let image = Image {
        label: lp,
        path: &data_path,
        layout,
        origin: geo.origin,
        cell: (geo.cell, geo.cell),
    };
    let what = || {
        format!(
            "a {cols} x {rows} image of {}-byte samples from byte {offset} (^IMAGE, line \
             {pointer_line})",
            format.bytes
        )
    };
    let part = image.part(window, geo.radius_m);
    let grid =
        image.grid(part.as_ref(), &what, &|w, dem| ctx.err(missed(w, dem, geo.radius_m)), |b| {
            let (raw, isis_special) = format.decode(b).unwrap_or((f64::NAN, true));
            (!(isis_special || special.is_hole(raw))).then_some(raw * scale + add)
        })?;
    Ok((grid, geo, label_path))
}

/// The label of the PDS3 product at `path`: its path (`path` itself for an attached label or
/// a .LBL file, else the detached .LBL beside it), its first bytes, and whether `path` is a
/// .LBL file.
fn find_label(path: &Path) -> Result<(PathBuf, Vec<u8>, bool), TerrainError> {
    let (head, _) = read_head(path)?;
    let is_lbl = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("lbl"));
    if is_lbl || looks_like_label(&head) {
        return Ok((path.to_owned(), head, is_lbl));
    }
    match sibling(path, "lbl") {
        Some(l) => {
            let (h, _) = read_head(&l)?;
            Ok((l, h, is_lbl))
        }
        None => Err(TerrainError::format(
            path,
            "not a PDS3 product: the file does not start with PDS_VERSION_ID (an attached \
             label) and there is no detached .LBL label beside it",
        )),
    }
}

/// Where the image of the label `root` (read for the product at `path`, a .LBL file if
/// `is_lbl`) is: its file, its byte offset there and the line of `^IMAGE`.
fn image_location(
    ctx: &Ctx,
    root: &Block,
    path: &Path,
    is_lbl: bool,
) -> Result<(PathBuf, u64, usize), TerrainError> {
    let lp = ctx.path;
    let (pointer, pointer_line) = ctx.need(root, "^IMAGE")?;
    let record_bytes = |ctx: &Ctx| -> Result<u64, TerrainError> {
        ctx.count(root, "RECORD_BYTES", None, 1).map(|n| n as u64).map_err(|e| match e {
            TerrainError::Format { problem, .. } => ctx.err(format!(
                "{} (^IMAGE on line {pointer_line} counts records)",
                problem.to_string().trim_start_matches(ctx.what).trim_start_matches(": ")
            )),
            e @ TerrainError::Io { .. } => e,
        })
    };
    let location = |v: &Value| -> Option<Result<u64, TerrainError>> {
        match v {
            Value::Number { integer: Some(n), radix: None, unit, .. } if *n >= 1 => {
                let n = u64::try_from(*n).ok()?;
                Some(match unit.as_deref() {
                    Some(u) if u.eq_ignore_ascii_case("BYTES") => Ok(n - 1),
                    None => record_bytes(ctx).and_then(|rb| {
                        (n - 1).checked_mul(rb).ok_or_else(|| ctx.err("^IMAGE is past any file"))
                    }),
                    Some(_) => return None,
                })
            }
            _ => None,
        }
    };
    let bad_pointer = || {
        ctx.err(format!(
            "line {pointer_line}: ^IMAGE is {pointer}; expected a record number (^IMAGE = 3), a \
             byte (^IMAGE = 1025 <BYTES>), a file name (^IMAGE = \"X.IMG\") or both \
             (^IMAGE = (\"X.IMG\", 3))"
        ))
    };
    let (data_path, offset) = match pointer {
        Value::Text(name) => (data_file(lp, name), 0),
        Value::List(items) => match items.as_slice() {
            [Value::Text(name)] => (data_file(lp, name), 0),
            [Value::Text(name), at] => {
                (data_file(lp, name), location(at).ok_or_else(bad_pointer)??)
            }
            _ => return Err(bad_pointer()),
        },
        v => {
            let offset = location(v).ok_or_else(bad_pointer)??;
            if is_lbl || lp != path {
                // A detached label locates its data by file name; the .IMG beside it then.
                let img = sibling(lp, "img").ok_or_else(|| {
                    ctx.err(format!(
                        "line {pointer_line}: ^IMAGE = {pointer} gives no file name, and there \
                         is no .IMG beside the detached label"
                    ))
                })?;
                (img, offset)
            } else {
                (lp.to_owned(), offset)
            }
        }
    };
    Ok((data_path, offset, pointer_line))
}

/// The format of the samples of the `image` object: `SAMPLE_TYPE` and `SAMPLE_BITS`.
fn image_sample_format(ctx: &Ctx, image: &Block) -> Result<SampleFormat, TerrainError> {
    let (type_value, type_line) = ctx.need(image, "SAMPLE_TYPE")?;
    let (bits_value, bits_line) = ctx.need(image, "SAMPLE_BITS")?;
    let bits = match bits_value {
        Value::Number { integer: Some(b), radix: None, .. } => *b,
        _ => {
            return Err(ctx.err(format!(
                "line {bits_line}: IMAGE.SAMPLE_BITS is {bits_value}; expected 8, 16, 32 or 64"
            )));
        }
    };
    let sample_type = type_value.as_str().unwrap_or_default();
    sample_format(sample_type, bits).ok_or_else(|| {
        ctx.err(format!(
            "line {type_line}: IMAGE.SAMPLE_TYPE {type_value} with SAMPLE_BITS {bits} (line \
             {bits_line}) is not read; expected PC_REAL or IEEE_REAL with 32 or 64 bits, or \
             LSB_INTEGER, MSB_INTEGER, LSB_UNSIGNED_INTEGER or MSB_UNSIGNED_INTEGER with 8, 16 \
             or 32 bits"
        ))
    })
}

/// Why window `w` gives no grid of a DEM of extent `dem` (degrees when it has a radius).
pub(crate) fn missed(w: &Extent, dem: &Extent, radius_m: Option<f64>) -> String {
    let describe = |e: &Extent| match radius_m {
        None => e.to_string(),
        Some(_) => GeoExtent::of_grid(e).to_string(),
    };
    format!(
        "the mission's corridor ({}) is outside the DEM ({}) or holds only holes",
        describe(w),
        describe(dem)
    )
}

/// The east longitude, deg, in [0, 360), of west longitude `west_deg`: -`west_deg` mod 360.
///
/// Checked against ISIS's SimpleCylindrical (`isis/src/base/objs/SimpleCylindrical`): for
/// `LongitudeDirection = PositiveWest` it negates both the centre longitude and every
/// longitude before projecting, x = R (lon_east - centre_east), so x, and the sample index,
/// grow eastward in either direction; GDAL's PDS3 driver does the same with
/// `POSITIVE_LONGITUDE_DIRECTION = WEST`. Only the centre longitude changes sign then.
pub(crate) fn east_of_west(west_deg: f64) -> f64 {
    (-west_deg).rem_euclid(360.0)
}

/// Reads `len` bytes from `offset` of `path`, after checking that the file holds them.
pub(crate) fn read_span(
    path: &Path,
    offset: u64,
    len: u64,
    what: impl Fn() -> String,
) -> Result<Vec<u8>, TerrainError> {
    let mut file = File::open(path).map_err(|e| io_error(path, e))?;
    check_holds(path, &file, offset.checked_add(len), &what)?;
    let mut data = vec![
        0u8;
        usize::try_from(len).map_err(|_| {
            TerrainError::format(path, format!("{} does not fit in memory", what()))
        })?
    ];
    file.seek(SeekFrom::Start(offset)).map_err(|e| io_error(path, e))?;
    file.read_exact(&mut data).map_err(|e| io_error(path, e))?;
    Ok(data)
}

/// That `file` (at `path`) reaches byte `end` (`None`: past any file).
fn check_holds(
    path: &Path,
    file: &File,
    end: Option<u64>,
    what: &dyn Fn() -> String,
) -> Result<(), TerrainError> {
    let file_len = file.metadata().map_err(|e| io_error(path, e))?.len();
    if end.is_none_or(|end| end > file_len) {
        return Err(TerrainError::problem(
            path,
            FormatProblem::Truncated { file_bytes: file_len, holding: what() },
        ));
    }
    Ok(())
}

/// How an image's samples lie in its file: tiles of `tile` (columns, rows) samples from byte
/// `start`, row of tiles after row of tiles, each tile row after row and `tile_bytes` long
/// with `lead` bytes before its samples. Lines of a PDS3 image (with their prefix and suffix
/// bytes) are tiles one line high and the image wide; the edge tiles of a tiled cube are
/// padded to full size.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Layout {
    pub(crate) start: u64,
    pub(crate) cols: usize,
    pub(crate) rows: usize,
    pub(crate) sample: usize,
    pub(crate) tile: (usize, usize),
    pub(crate) tile_bytes: u64,
    pub(crate) lead: u64,
}

impl Layout {
    /// Lines one after the other, each `prefix` bytes, the samples, then `suffix` bytes;
    /// `None` when a line's size overflows.
    pub(crate) fn lines(
        start: u64,
        (cols, rows): (usize, usize),
        sample: usize,
        (prefix, suffix): (usize, usize),
    ) -> Option<Self> {
        let tile_bytes = cols.checked_mul(sample)?.checked_add(prefix)?.checked_add(suffix)?;
        Some(Self {
            start,
            cols,
            rows,
            sample,
            tile: (cols, 1),
            tile_bytes: u64::try_from(tile_bytes).ok()?,
            lead: u64::try_from(prefix).ok()?,
        })
    }

    /// Tiles of `tile` samples; `None` when a tile's size overflows.
    pub(crate) fn tiles(
        start: u64,
        (cols, rows): (usize, usize),
        sample: usize,
        tile: (usize, usize),
    ) -> Option<Self> {
        let tile_bytes = tile.0.checked_mul(tile.1)?.checked_mul(sample)?;
        Some(Self {
            start,
            cols,
            rows,
            sample,
            tile,
            tile_bytes: u64::try_from(tile_bytes).ok()?,
            lead: 0,
        })
    }

    /// The bytes of the whole image, its padding included; `None` past any file.
    fn bytes(&self) -> Option<u64> {
        let across = self.cols.div_ceil(self.tile.0) as u64;
        let down = self.rows.div_ceil(self.tile.1) as u64;
        across.checked_mul(down)?.checked_mul(self.tile_bytes)
    }

    /// Where sample (column `c`, row `r`) starts, from `start` (within [`Layout::bytes`]).
    fn at(&self, c: usize, r: usize) -> u64 {
        let (tc, tr) = self.tile;
        let tile = ((r / tr) * self.cols.div_ceil(tc) + c / tc) as u64;
        let within = ((r % tr) * tc + c % tc) as u64;
        tile * self.tile_bytes + self.lead + within * self.sample as u64
    }

    /// The runs of samples of columns `c0..=c1` of rows `r0..=r1` (one per row and tile
    /// they touch): where each starts from `start`, where it goes in the window's samples
    /// (row after row), and its length, bytes.
    fn runs(
        &self,
        ((c0, c1), (r0, r1)): ((usize, usize), (usize, usize)),
    ) -> impl Iterator<Item = (u64, usize, usize)> {
        let (tc, wc, sample) = (self.tile.0, c1 - c0 + 1, self.sample);
        (r0..=r1).flat_map(move |r| {
            let firsts = std::iter::successors(Some(c0), move |&c| {
                Some((c / tc + 1) * tc).filter(|&next| next <= c1)
            });
            firsts.map(move |c| {
                let last = c1.min((c / tc + 1) * tc - 1);
                (self.at(c, r), ((r - r0) * wc + c - c0) * sample, (last - c + 1) * sample)
            })
        })
    }

    /// The samples of columns `c0..=c1` of rows `r0..=r1`, row after row, `sample` bytes
    /// each. The whole image must be in the file (as a whole read needs it); of a window
    /// only its runs of samples are read.
    fn read(
        &self,
        path: &Path,
        range: ((usize, usize), (usize, usize)),
        what: &dyn Fn() -> String,
    ) -> Result<Vec<u8>, TerrainError> {
        let ((c0, c1), (r0, r1)) = range;
        let len = (c1 - c0 + 1) * (r1 - r0 + 1) * self.sample;
        let bytes = self.bytes().ok_or_else(|| {
            TerrainError::format(path, format!("{} does not fit in any file", what()))
        })?;
        if (c1 - c0 + 1, r1 - r0 + 1) == (self.cols, self.rows) {
            let mut data = read_span(path, self.start, bytes, what)?;
            let row_major = self.tile.0 == self.cols
                && self.lead == 0
                && self.tile_bytes == (self.cols * self.tile.1 * self.sample) as u64;
            if row_major {
                data.truncate(len);
                return Ok(data);
            }
            let mut out = vec![0u8; len];
            for (from, to, n) in self.runs(range) {
                out[to..to + n].copy_from_slice(&data[from as usize..from as usize + n]);
            }
            return Ok(out);
        }
        let mut file = File::open(path).map_err(|e| io_error(path, e))?;
        check_holds(path, &file, self.start.checked_add(bytes), what)?;
        let mut out = vec![0u8; len];
        for (from, to, n) in self.runs(range) {
            file.seek(SeekFrom::Start(self.start + from)).map_err(|e| io_error(path, e))?;
            file.read_exact(&mut out[to..to + n]).map_err(|e| io_error(path, e))?;
        }
        Ok(out)
    }
}

/// A DEM's image in its data file and where its samples stand: sample (0, 0)'s centre at
/// `origin`, `cell` apart (x growing with the column, y falling with the row).
pub(crate) struct Image<'a> {
    /// The label, which a window too large to read names.
    pub(crate) label: &'a Path,
    /// The data file.
    pub(crate) path: &'a Path,
    pub(crate) layout: Layout,
    pub(crate) origin: (f64, f64),
    pub(crate) cell: (f64, f64),
}

impl Image<'_> {
    /// The part of the image `window` asks for: its [`DemWindow::projected`] for an image in
    /// metres (`radius_m` `None`), its [`DemWindow::geographic`] on the sphere of `radius_m`
    /// for one in degrees.
    pub(crate) fn part(&self, window: Option<&DemWindow>, radius_m: Option<f64>) -> Option<Extent> {
        window.map(|w| match radius_m {
            None => w.projected,
            Some(r) => (w.geographic)(r, &GeoExtent::of_grid(&self.extent())).as_grid_extent(),
        })
    }

    /// The extent of the whole DEM's samples.
    pub(crate) fn extent(&self) -> Extent {
        let l = &self.layout;
        Extent {
            x_min_m: self.origin.0,
            x_max_m: self.origin.0 + (l.cols - 1) as f64 * self.cell.0,
            y_min_m: self.origin.1 - (l.rows - 1) as f64 * self.cell.1,
            y_max_m: self.origin.1,
        }
    }

    /// The DEM's grid, or with `window` only the part under it (the samples covering it and
    /// one more on each side, a window of the same DEM: [`Grid::window`] of the whole grid,
    /// bit for bit), reading only those samples; each decoded from its bytes by `height`
    /// (`None` a hole). `missed` is the error when the window misses the DEM or holds only
    /// holes, from the window and the DEM's extent; `what` describes the image for an error.
    pub(crate) fn grid(
        &self,
        window: Option<&Extent>,
        what: &dyn Fn() -> String,
        missed: &dyn Fn(&Extent, &Extent) -> TerrainError,
        height: impl Fn(&[u8]) -> Option<f64>,
    ) -> Result<Grid, TerrainError> {
        let (cols, rows) = (self.layout.cols, self.layout.rows);
        let dem = self.extent();
        let range = match window {
            None => ((0, cols - 1), (0, rows - 1)),
            Some(w) => sample_range(cols, rows, self.origin, self.cell, w)
                .ok_or_else(|| missed(w, &dem))?,
        };
        let ((c0, c1), (r0, r1)) = range;
        check_size(self.label, c1 - c0 + 1, r1 - r0 + 1)?;
        let data = self.layout.read(self.path, range, what)?;
        let heights = data.chunks_exact(self.layout.sample).map(height);
        let grid = Grid::new(c1 - c0 + 1, r1 - r0 + 1, self.origin, self.cell, heights);
        match (grid, window) {
            (Ok(g), None) => Ok(g),
            (Ok(g), Some(_)) => Ok(g.cut_from(dem, self.origin, (c0, r0))),
            // As [`Grid::window`]: too few samples, or only holes, is no window.
            (Err(GridError::AllHoles | GridError::TooSmall { .. }), Some(w)) => {
                Err(missed(w, &dem))
            }
            (Err(e), _) => Err(grid_error(self.path, e)),
        }
    }
}

/// The values of the label that mark holes.
struct Specials {
    missing: Option<f64>,
    valid_min: Option<f64>,
    valid_max: Option<f64>,
}

impl Specials {
    fn from_label(ctx: &Ctx, image: &Block, format: SampleFormat) -> Result<Self, TerrainError> {
        let value = |key: &str| -> Result<Option<f64>, TerrainError> {
            let Some((v, line)) = image.get(key) else { return Ok(None) };
            match v {
                // A based integer is the bit pattern of the sample (16#FF7FFFFB# for HiRISE).
                Value::Number { integer: Some(bits), radix: Some(_), .. } => {
                    let bytes = bits.to_be_bytes();
                    let sample = &bytes[16 - format.bytes..];
                    let mut ordered = sample.to_vec();
                    if format.little_endian {
                        ordered.reverse();
                    }
                    match format.decode(&ordered) {
                        Some((v, _))
                            if u128::try_from(*bits)
                                .is_ok_and(|b| b >> (8 * format.bytes) == 0) =>
                        {
                            Ok(Some(v))
                        }
                        _ => Err(ctx.err(format!(
                            "line {line}: IMAGE.{key} is {v}, wider than the {}-byte samples",
                            format.bytes
                        ))),
                    }
                }
                _ => ctx.number(image, key, v, line).map(|n| Some(n.0)),
            }
        };
        Ok(Self {
            missing: value("MISSING_CONSTANT")?,
            valid_min: value("VALID_MINIMUM")?,
            valid_max: value("VALID_MAXIMUM")?,
        })
    }

    fn is_hole(&self, raw: f64) -> bool {
        raw.is_nan()
            || self.missing.is_some_and(|m| same_sample(raw, m))
            || self.valid_min.is_some_and(|m| raw < m)
            || self.valid_max.is_some_and(|m| raw > m)
    }
}

/// Whether a sample equals a label's constant: exactly, or within 1e-6 relative (a decimal
/// constant is rarely the exact float32 it stands for).
#[expect(clippy::float_cmp, reason = "exact equality first, then the relative tolerance")]
fn same_sample(raw: f64, constant: f64) -> bool {
    raw == constant || (constant.is_finite() && (raw - constant).abs() <= 1e-6 * constant.abs())
}

/// Where the grid stands: the first sample's centre and the spacing, m (deg for a simple
/// cylindrical map, which has the body's radius, m).
struct MapGeo {
    origin: (f64, f64),
    cell: f64,
    radius_m: Option<f64>,
}

/// The geo-referencing of the `IMAGE_MAP_PROJECTION` object.
fn map_projection(ctx: &Ctx, root: &Block) -> Result<MapGeo, TerrainError> {
    let map = find(root, "IMAGE_MAP_PROJECTION").ok_or_else(|| {
        ctx.err(
            "no IMAGE_MAP_PROJECTION object: the DEM is not map-projected, so its samples have \
             no positions; expected OBJECT = IMAGE_MAP_PROJECTION",
        )
    })?;
    let (kind_value, kind_line) = ctx.need(map, "MAP_PROJECTION_TYPE")?;
    let kind = kind_value.as_str().unwrap_or_default().to_ascii_uppercase().replace('_', " ");
    let polar = match kind.trim() {
        "EQUIRECTANGULAR" => false,
        "POLAR STEREOGRAPHIC" => true,
        "SIMPLE CYLINDRICAL" => return simple_cylindrical(ctx, map),
        _ => {
            return Err(ctx.err(format!(
                "line {kind_line}: IMAGE_MAP_PROJECTION.MAP_PROJECTION_TYPE is {kind_value}; \
                 expected EQUIRECTANGULAR, POLAR STEREOGRAPHIC or SIMPLE CYLINDRICAL \
                 (reproject with gdalwarp to one of them, or to a GeoTIFF)"
            )));
        }
    };
    let (scale, unit) = ctx.need_number(map, "MAP_SCALE")?;
    let per_metre = match unit.as_deref().map(str::to_ascii_uppercase).as_deref() {
        Some(
            "M/PIXEL" | "M/PIX" | "METERS/PIXEL" | "METERS/PIX" | "METRES/PIXEL" | "M" | "METERS",
        ) => 1.0,
        // KM/PIXEL is the data dictionary's unit of MAP_SCALE.
        None | Some("KM/PIXEL" | "KM/PIX" | "KM" | "KILOMETERS/PIXEL") => 1000.0,
        Some(other) => {
            return Err(ctx.err(format!(
                "IMAGE_MAP_PROJECTION.MAP_SCALE has unit <{other}>; expected <METERS/PIXEL> or \
                 <KM/PIXEL>"
            )));
        }
    };
    let cell = scale * per_metre;
    if !(cell > 0.0) {
        return Err(ctx
            .err(format!("IMAGE_MAP_PROJECTION.MAP_SCALE is {scale}; expected a pixel size > 0")));
    }
    check_unrotated(ctx, map)?;
    let (line_offset, _) = ctx.need_number(map, "LINE_PROJECTION_OFFSET")?;
    let (sample_offset, _) = ctx.need_number(map, "SAMPLE_PROJECTION_OFFSET")?;
    let (center_lat, _) = ctx.need_number(map, "CENTER_LATITUDE")?;
    ctx.need_number(map, "CENTER_LONGITUDE")?;
    let (radius, _) = ctx.need_number(map, "A_AXIS_RADIUS")?;
    if !(radius > 0.0) {
        return Err(ctx.err(format!(
            "IMAGE_MAP_PROJECTION.A_AXIS_RADIUS is {radius}; expected the body's radius > 0"
        )));
    }
    if polar && (center_lat.abs() - 90.0).abs() > 1e-9 {
        return Err(ctx.err(format!(
            "IMAGE_MAP_PROJECTION.CENTER_LATITUDE is {center_lat} in a POLAR STEREOGRAPHIC \
             map; expected 90 or -90"
        )));
    }
    Ok(MapGeo { origin: (-sample_offset * cell, line_offset * cell), cell, radius_m: None })
}

/// A map's rotation, which must be 0 when given.
fn check_unrotated(ctx: &Ctx, map: &Block) -> Result<(), TerrainError> {
    if let Some(rotation) = ctx.opt_number(map, "MAP_PROJECTION_ROTATION")?
        && rotation != 0.0
    {
        return Err(ctx.err(format!(
            "IMAGE_MAP_PROJECTION.MAP_PROJECTION_ROTATION is {rotation}: rotated maps are not \
             read; expected 0"
        )));
    }
    Ok(())
}

/// The geo-referencing of a `SIMPLE CYLINDRICAL` map, in degrees: as the PDS3 Standards'
/// formulas (sample = `SAMPLE_PROJECTION_OFFSET` + `MAP_RESOLUTION` (lon -
/// `CENTER_LONGITUDE`) + 1, line = `LINE_PROJECTION_OFFSET` - `MAP_RESOLUTION` lat + 1, the
/// first sample and line 1 at their centres), the centre of sample s of line l (0-based) at
/// lon = `CENTER_LONGITUDE` + (s - `SAMPLE_PROJECTION_OFFSET`) / `MAP_RESOLUTION`, lat =
/// (`LINE_PROJECTION_OFFSET` - l) / `MAP_RESOLUTION`, degrees.
///
/// `POSITIVE_LONGITUDE_DIRECTION = WEST`: `CENTER_LONGITUDE` is a west longitude, read as the
/// east longitude [`east_of_west`] of it, and the samples still run eastward from the offset:
/// GDAL's PDS driver negates `CENTER_LONGITUDE` for WEST (its `dfLongitudeMulFactor`) and
/// leaves the sample axis as is, as ISIS does (below); so no column is reversed.
fn simple_cylindrical(ctx: &Ctx, map: &Block) -> Result<MapGeo, TerrainError> {
    let west = match map.get("POSITIVE_LONGITUDE_DIRECTION") {
        None => false,
        Some((v, line)) => match v.as_str().map(|s| s.trim().to_ascii_uppercase()).as_deref() {
            Some("EAST") => false,
            Some("WEST") => true,
            _ => {
                return Err(ctx.value(
                    Some(line),
                    "IMAGE_MAP_PROJECTION.POSITIVE_LONGITUDE_DIRECTION",
                    v,
                    Expected::OneOf(&["EAST", "WEST"]),
                ));
            }
        },
    };
    let (resolution, unit) = ctx.need_number(map, "MAP_RESOLUTION")?;
    match unit.as_deref().map(str::to_ascii_uppercase).as_deref() {
        None
        | Some(
            "PIX/DEG" | "PIXEL/DEG" | "PIXELS/DEG" | "PIX/DEGREE" | "PIXEL/DEGREE"
            | "PIXELS/DEGREE",
        ) => {}
        Some(other) => {
            return Err(ctx.err(format!(
                "IMAGE_MAP_PROJECTION.MAP_RESOLUTION has unit <{other}>; expected <PIX/DEG>"
            )));
        }
    }
    if !(resolution > 0.0) {
        return Err(ctx.err(format!(
            "IMAGE_MAP_PROJECTION.MAP_RESOLUTION is {resolution}; expected pixels per degree > 0"
        )));
    }
    check_unrotated(ctx, map)?;
    let (line_offset, _) = ctx.need_number(map, "LINE_PROJECTION_OFFSET")?;
    let (sample_offset, _) = ctx.need_number(map, "SAMPLE_PROJECTION_OFFSET")?;
    let (center_lon, _) = ctx.need_number(map, "CENTER_LONGITUDE")?;
    let center_lon = if west { east_of_west(center_lon) } else { center_lon };
    let (radius, unit) = ctx.need_number(map, "A_AXIS_RADIUS")?;
    // KM is the data dictionary's unit of A_AXIS_RADIUS.
    let per_metre = match unit.as_deref().map(str::to_ascii_uppercase).as_deref() {
        None | Some("KM" | "KILOMETERS" | "KILOMETRES") => 1000.0,
        Some("M" | "METERS" | "METRES") => 1.0,
        Some(other) => {
            return Err(ctx.err(format!(
                "IMAGE_MAP_PROJECTION.A_AXIS_RADIUS has unit <{other}>; expected <KM>"
            )));
        }
    };
    let radius_m = radius * per_metre;
    if !(radius_m > 0.0) {
        return Err(ctx.err(format!(
            "IMAGE_MAP_PROJECTION.A_AXIS_RADIUS is {radius}; expected the body's radius > 0"
        )));
    }
    let origin = (center_lon - sample_offset / resolution, line_offset / resolution);
    if !(origin.0.is_finite() && origin.1.is_finite()) {
        return Err(ctx.err(
            "IMAGE_MAP_PROJECTION's offsets and MAP_RESOLUTION put the first sample at no finite \
             longitude and latitude",
        ));
    }
    Ok(MapGeo { origin, cell: 1.0 / resolution, radius_m: Some(radius_m) })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the readers' positions and heights are exact")]

    use super::*;
    use crate::test_support::{
        assert_missing, assert_value, dir, format_error, format_problem, save,
    };

    /// An IMAGE_MAP_PROJECTION object.
    fn map(kind: &str, scale: &str, line_off: f64, sample_off: f64, lat: f64) -> String {
        format!(
            "OBJECT = IMAGE_MAP_PROJECTION\r\n\
             \x20 ^DATA_SET_MAP_PROJECTION = \"DSMAP.CAT\"\r\n\
             \x20 MAP_PROJECTION_TYPE = \"{kind}\"\r\n\
             \x20 A_AXIS_RADIUS = 3396.19 <KM>\r\n\
             \x20 CENTER_LATITUDE = {lat:?} <DEG>\r\n\
             \x20 CENTER_LONGITUDE = 180.0 <DEG>\r\n\
             \x20 MAP_SCALE = {scale}\r\n\
             \x20 MAP_PROJECTION_ROTATION = 0.0 <DEG>\r\n\
             \x20 LINE_PROJECTION_OFFSET = {line_off:?} <PIXEL>\r\n\
             \x20 SAMPLE_PROJECTION_OFFSET = {sample_off:?} <PIXEL>\r\n\
             END_OBJECT = IMAGE_MAP_PROJECTION\r\n"
        )
    }

    /// An IMAGE object.
    fn image(lines: usize, samples: usize, sample_type: &str, bits: u32, extra: &str) -> String {
        format!(
            "OBJECT = IMAGE\r\n\
             \x20 LINES = {lines}\r\n\
             \x20 LINE_SAMPLES = {samples}\r\n\
             \x20 BANDS = 1\r\n\
             \x20 SAMPLE_TYPE = {sample_type}\r\n\
             \x20 SAMPLE_BITS = {bits}\r\n\
             \x20 UNIT = METER\r\n{extra}\
             END_OBJECT = IMAGE\r\n"
        )
    }

    /// A product with an attached label padded to whole records of `record` bytes, the image
    /// starting at a record (^IMAGE by record), as HiRISE DTMs are.
    fn attached(record: usize, body: &str, data: &[u8]) -> Vec<u8> {
        // The label's own length fixes ^IMAGE; two digits suffice for these tests.
        let mut label_records = 1;
        loop {
            let mut label = format!(
                "PDS_VERSION_ID = PDS3\r\n/* HiRISE-style DTM written by the test */\r\n\
                 RECORD_TYPE = FIXED_LENGTH\r\nRECORD_BYTES = {record}\r\n\
                 LABEL_RECORDS = {label_records}\r\n^IMAGE = {}\r\n{body}END\r\n",
                label_records + 1
            );
            if label.len() <= label_records * record {
                while label.len() < label_records * record {
                    label.push(' ');
                }
                let mut out = label.into_bytes();
                out.extend_from_slice(data);
                return out;
            }
            label_records += 1;
        }
    }

    const HEIGHTS: [f32; 12] = [
        -4100.25, -4100.5, -4101.0, -4099.75, -4102.0, -4100.0, -4098.5, -4097.25, -4096.0,
        -4100.125, -4101.5, -4103.0,
    ];

    fn f32_le(v: &[f32]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    #[test]
    fn a_hirise_style_attached_label_pc_real_dtm_reads_sample_for_sample() {
        let d = dir();
        let mut z = HEIGHTS;
        z[5] = f32::from_bits(0xFF7F_FFFB); // the HiRISE MISSING_CONSTANT
        z[7] = -5000.0; // below VALID_MINIMUM
        let body = image(
            3,
            4,
            "PC_REAL",
            32,
            "  OFFSET = 0.0\r\n  SCALING_FACTOR = 1.0\r\n  MISSING_CONSTANT = 16#FF7FFFFB#\r\n  \
             VALID_MINIMUM = -4500.0\r\n  VALID_MAXIMUM = -3000.0\r\n",
        ) + &map("EQUIRECTANGULAR", "1.0 <METERS/PIXEL>", -1_789_482.5, 10_000.5, -30.0);
        let path = save(&d, "DTEEC_TEST.IMG", &attached(16, &body, &f32_le(&z)));
        let g = read_pds3(&path).unwrap();
        // The first sample's centre is SAMPLE_PROJECTION_OFFSET pixels west of the origin and
        // LINE_PROJECTION_OFFSET pixels north of it.
        crate::test_support::check_4x3_grid(&g, &z, [5, 7]);
    }

    #[test]
    fn a_detached_label_with_byte_pointer_and_msb_integers_scales_heights() {
        let d = dir();
        let raw: [i16; 6] = [-32768, 0, 1, -2, 32767, 100];
        let mut data = vec![0xAB; 7]; // bytes before the image
        data.extend(raw.iter().flat_map(|v| v.to_be_bytes()));
        save(&d, "dem.img", &data);
        let label = format!(
            "PDS_VERSION_ID = PDS3\nRECORD_TYPE = UNDEFINED\n^IMAGE = (\"DEM.IMG\", 8 <BYTES>)\n{}{}END\n",
            image(
                2,
                3,
                "MSB_INTEGER",
                16,
                "  SCALING_FACTOR = 0.5\n  OFFSET = -1000\n  MISSING_CONSTANT = -32768\n"
            ),
            map("POLAR_STEREOGRAPHIC", "0.02 <KM/PIXEL>", 2.5, -1.5, -90.0)
        );
        let lbl = save(&d, "dem.lbl", label.as_bytes());
        let g = read_pds3(&lbl).unwrap();
        assert_eq!((g.cols, g.rows, g.dx_m), (3, 2, 20.0));
        assert_eq!(g.position(0, 0), (30.0, 50.0));
        let want = [None, Some(-1000.0), Some(-999.5), Some(-1001.0), Some(15383.5), Some(-950.0)];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(g.height(k % 3, k / 3), *w, "sample {k}");
        }
        // The .IMG without a label of its own finds its .LBL (Debug: NaN holes differ under ==).
        let via_img = read_pds3(&d.path().join("dem.img")).unwrap();
        assert_eq!(format!("{via_img:?}"), format!("{g:?}"));
    }

    #[test]
    fn every_sample_type_reads_its_values() {
        let d = dir();
        let cases: Vec<(&str, u32, Vec<u8>, [f64; 4])> = vec![
            (
                "IEEE_REAL",
                32,
                [1.5f32, -2.0, 3.25, 4.0].iter().flat_map(|v| v.to_be_bytes()).collect(),
                [1.5, -2.0, 3.25, 4.0],
            ),
            (
                "PC_REAL",
                64,
                [1e-3f64, -2.5, 1e6, 4.0].iter().flat_map(|v| v.to_le_bytes()).collect(),
                [1e-3, -2.5, 1e6, 4.0],
            ),
            (
                "LSB_INTEGER",
                32,
                [-70_000i32, 1, 2, 3].iter().flat_map(|v| v.to_le_bytes()).collect(),
                [-70_000.0, 1.0, 2.0, 3.0],
            ),
            (
                "LSB_INTEGER",
                16,
                [-7i16, 1, 2, 3].iter().flat_map(|v| v.to_le_bytes()).collect(),
                [-7.0, 1.0, 2.0, 3.0],
            ),
            (
                "MSB_UNSIGNED_INTEGER",
                16,
                [65535u16, 1, 2, 3].iter().flat_map(|v| v.to_be_bytes()).collect(),
                [65535.0, 1.0, 2.0, 3.0],
            ),
            ("LSB_UNSIGNED_INTEGER", 8, vec![255, 0, 7, 9], [255.0, 0.0, 7.0, 9.0]),
            (
                "MSB_INTEGER",
                32,
                [i32::MIN + 1, 1, 2, 3].iter().flat_map(|v| v.to_be_bytes()).collect(),
                [f64::from(i32::MIN + 1), 1.0, 2.0, 3.0],
            ),
        ];
        for (t, bits, data, want) in cases {
            let body =
                image(2, 2, t, bits, "") + &map("EQUIRECTANGULAR", "2 <M/PIXEL>", 0.0, 0.0, 0.0);
            let path = save(&d, "t.img", &attached(32, &body, &data));
            let g = read_pds3(&path).unwrap_or_else(|e| panic!("{t} {bits}: {e}"));
            assert_eq!(
                [g.height(0, 0), g.height(1, 0), g.height(0, 1), g.height(1, 1)],
                want.map(Some),
                "{t} {bits}"
            );
        }
    }

    #[test]
    fn bad_labels_name_the_keyword() {
        let d = dir();
        let good_map = map("EQUIRECTANGULAR", "1.0 <METERS/PIXEL>", 0.0, 0.0, 0.0);
        let data = f32_le(&HEIGHTS);
        let cases: Vec<(String, &str)> = vec![
            (
                image(3, 4, "VAX_REAL", 32, "") + &good_map,
                "IMAGE.SAMPLE_TYPE VAX_REAL with SAMPLE_BITS 32",
            ),
            (image(3, 4, "PC_REAL", 16, "") + &good_map, "SAMPLE_BITS 16"),
            (
                image(3, 4, "PC_REAL", 32, "  ENCODING_TYPE = \"DCT\"\r\n") + &good_map,
                "IMAGE.ENCODING_TYPE",
            ),
            (image(0, 4, "PC_REAL", 32, "") + &good_map, "IMAGE.LINES is 0"),
            (
                image(3, 4, "PC_REAL", 32, "").replace("BANDS = 1", "BANDS = 3") + &good_map,
                "IMAGE.BANDS is 3",
            ),
            (image(3, 4, "PC_REAL", 32, ""), "no IMAGE_MAP_PROJECTION"),
            (
                image(3, 4, "PC_REAL", 32, "") + &map("SINUSOIDAL", "1 <M/PIXEL>", 0.0, 0.0, 0.0),
                "MAP_PROJECTION_TYPE is \"SINUSOIDAL\"",
            ),
            (
                image(3, 4, "PC_REAL", 32, "")
                    + &map("POLAR STEREOGRAPHIC", "1 <M/PIXEL>", 0.0, 0.0, 45.0),
                "CENTER_LATITUDE is 45",
            ),
            (
                image(3, 4, "PC_REAL", 32, "")
                    + &map("EQUIRECTANGULAR", "1 <FURLONGS>", 0.0, 0.0, 0.0),
                "MAP_SCALE has unit <FURLONGS>",
            ),
            (
                image(3, 4, "PC_REAL", 32, "")
                    + &map("EQUIRECTANGULAR", "-1 <M/PIXEL>", 0.0, 0.0, 0.0),
                "MAP_SCALE is -1",
            ),
            (
                image(3, 4, "PC_REAL", 32, "")
                    + &good_map
                        .replace("MAP_PROJECTION_ROTATION = 0.0", "MAP_PROJECTION_ROTATION = 90.0"),
                "MAP_PROJECTION_ROTATION is 90",
            ),
            (
                image(3, 4, "PC_REAL", 32, "  MISSING_CONSTANT = 16#FFFFFFFFFF#\r\n") + &good_map,
                "wider than the 4-byte samples",
            ),
            (image(30, 40, "PC_REAL", 32, "") + &good_map, "truncated"),
            (image(3, 4, "PC_REAL", 32, "") + "OBJECT = X\r\n", "before the block opened on line"),
        ];
        for (i, (body, needle)) in cases.iter().enumerate() {
            let path = save(&d, &format!("b{i}.IMG"), &attached(64, body, &data));
            let m = format_error(&path, read_pds3(&path));
            assert!(m.contains(needle), "case {i}: '{m}' should contain '{needle}'");
            assert!(m.starts_with("PDS3 label") || m.contains("truncated"), "{m}");
        }
        let problem_of = |name: &str, body: &str| {
            let path = save(&d, name, &attached(64, body, &data));
            format_problem(&path, read_pds3(&path))
        };
        let no_samples = image(3, 4, "PC_REAL", 32, "").replace("  LINE_SAMPLES = 4\r\n", "");
        assert_missing(
            &problem_of("m0.IMG", &(no_samples + &good_map)),
            "PDS3 label",
            "LINE_SAMPLES",
        );
        let no_radius = good_map.replace("  A_AXIS_RADIUS = 3396.19 <KM>\r\n", "");
        let body = image(3, 4, "PC_REAL", 32, "") + &no_radius;
        assert_missing(&problem_of("m1.IMG", &body), "PDS3 label", "A_AXIS_RADIUS");
        let body = image(3, 4, "PC_REAL", 32, "  SCALING_FACTOR = \"x\"\r\n") + &good_map;
        let problem = problem_of("v0.IMG", &body);
        assert_value(&problem, "PDS3 label", "IMAGE.SCALING_FACTOR", "\"x\"", Expected::Number);
        // Labels that are not PDS3 at all.
        let path = save(&d, "v.IMG", b"PDS_VERSION_ID = PDS4\r\nEND\r\n");
        assert!(format_error(&path, read_pds3(&path)).contains("PDS_VERSION_ID is PDS4"));
        let path = save(&d, "raw.IMG", &data);
        assert!(format_error(&path, read_pds3(&path)).contains("no detached .LBL"));
        let body = image(3, 4, "PC_REAL", 32, "") + &good_map;
        let label = format!("PDS_VERSION_ID = PDS3\r\n^IMAGE = 3\r\n{body}END\r\n");
        let path = save(&d, "nr.IMG", label.as_bytes());
        let m = format_error(&path, read_pds3(&path));
        assert!(m.contains("has no RECORD_BYTES") && m.contains("counts records"), "{m}");
        let label = format!("PDS_VERSION_ID = PDS3\r\n^IMAGE = -3\r\n{body}END\r\n");
        let path = save(&d, "np.IMG", label.as_bytes());
        assert!(format_error(&path, read_pds3(&path)).contains("^IMAGE is -3"));
        // A detached label whose data file is missing is an I/O error naming that file.
        let label = format!("PDS_VERSION_ID = PDS3\r\n^IMAGE = \"GONE.IMG\"\r\n{body}END\r\n");
        let path = save(&d, "gone.lbl", label.as_bytes());
        let e = read_pds3(&path).unwrap_err();
        assert!(matches!(e, TerrainError::Io { .. }) && e.to_string().contains("GONE.IMG"), "{e}");
    }

    /// A SIMPLE CYLINDRICAL IMAGE_MAP_PROJECTION object, as LOLA's and MOLA's global
    /// products write it, with `extra` lines.
    fn simple_map(
        resolution: &str,
        line_off: f64,
        sample_off: f64,
        lon: f64,
        extra: &str,
    ) -> String {
        format!(
            "OBJECT = IMAGE_MAP_PROJECTION\r\n\
             \x20 MAP_PROJECTION_TYPE = \"SIMPLE CYLINDRICAL\"\r\n\
             \x20 A_AXIS_RADIUS = 3396.19 <KM>\r\n\
             \x20 CENTER_LATITUDE = 0.0 <DEG>\r\n\
             \x20 CENTER_LONGITUDE = {lon:?} <DEG>\r\n\
             \x20 MAP_RESOLUTION = {resolution}\r\n\
             \x20 LINE_PROJECTION_OFFSET = {line_off:?} <PIXEL>\r\n\
             \x20 SAMPLE_PROJECTION_OFFSET = {sample_off:?} <PIXEL>\r\n{extra}\
             END_OBJECT = IMAGE_MAP_PROJECTION\r\n"
        )
    }

    #[test]
    fn a_simple_cylindrical_product_reads_in_degrees_with_the_body_radius() {
        use crate::test_support::{check_geographic, mars_samples};
        let d = dir();
        let n = 11;
        let ((lon0, lat0), step, height, z) = mars_samples(n);
        // The first sample's centre from the Standards' formulas: sample 1 at lon0, line 1 at
        // lat0, about a centre longitude of 180 deg.
        let res = 1.0 / step;
        let (line_off, sample_off) = (lat0 * res, (180.0 - lon0) * res);
        let east = "  POSITIVE_LONGITUDE_DIRECTION = \"EAST\"\r\n";
        let body = image(n, n, "PC_REAL", 32, "")
            + &simple_map(&format!("{res:?} <PIX/DEG>"), line_off, sample_off, 180.0, east);
        let path = save(&d, "MEGDR_TEST.IMG", &attached(64, &body, &f32_le(&z)));
        let options = crate::LoadOptions::default();
        let Ok(Dem::Geographic(dem)) = crate::Dem::open(&path, &options, None) else {
            panic!("{body}")
        };
        check_geographic(&dem, (lon0, lat0), step, &height);
        // The projected reader refuses it, naming why.
        let m = format_error(&path, read_pds3(&path));
        assert!(m.contains("SIMPLE CYLINDRICAL") && m.contains("saltus plan"), "{m}");
        // A window of it: the whole DEM's samples under the region.
        let whole = dem.grid.clone();
        let region = |_: f64, e: &crate::GeoExtent| crate::GeoExtent {
            lon_max_deg: e.lon_min_deg + 2.5 * step,
            lat_min_deg: e.lat_max_deg - 3.5 * step,
            ..*e
        };
        let w = crate::DemWindow { projected: whole.extent(), geographic: &region };
        let Ok(Dem::Geographic(part)) = crate::Dem::open(&path, &options, Some(&w)) else {
            panic!("window")
        };
        // The samples covering it and one more on each side, clamped to the DEM.
        assert_eq!((part.grid.cols, part.grid.rows), (5, 6));
        assert_eq!(part.grid.position(0, 0), whole.position(0, 0));
        assert_eq!(part.grid.height(3, 4), whole.height(3, 4));
        // Equirectangular products stay projected through the loader.
        let body =
            image(3, 4, "PC_REAL", 32, "") + &map("EQUIRECTANGULAR", "1 <M/PIXEL>", 0.0, 0.0, 0.0);
        let path = save(&d, "eq.IMG", &attached(64, &body, &f32_le(&HEIGHTS)));
        assert!(matches!(
            crate::Dem::open(&path, &options, None),
            Ok(Dem::Projected(crate::Terrain::Grid(_)))
        ));
    }

    /// The raw sample (column `c`, line `r`) of the windows' test images: distinct per
    /// column and line, 200 (the MISSING_CONSTANT) at a few.
    fn raw_sample(c: usize, r: usize, real: bool) -> f64 {
        if (c + 2 * r).is_multiple_of(11) {
            return 200.0;
        }
        ((c * 3 + r * 17) % 120 + 1) as f64 + if real { 0.25 * (c % 4) as f64 } else { 0.0 }
    }

    #[test]
    fn windows_read_only_their_samples_and_equal_the_whole_product_cut() {
        use crate::test_support::check_whole_and_windows;
        let d = dir();
        let (cols, rows) = (13, 9);
        type Encode = fn(f64) -> Vec<u8>;
        let cases: [(&str, u32, Encode); 5] = [
            ("PC_REAL", 32, |v| (v as f32).to_le_bytes().to_vec()),
            ("IEEE_REAL", 64, |v| v.to_be_bytes().to_vec()),
            ("MSB_INTEGER", 16, |v| (v as i16).to_be_bytes().to_vec()),
            ("LSB_UNSIGNED_INTEGER", 8, |v| vec![v as u8]),
            ("LSB_INTEGER", 32, |v| (v as i32).to_le_bytes().to_vec()),
        ];
        let geographic = simple_map("100.0 <PIX/DEG>", 460.0, -13_700.0, 0.0, "");
        let projected = map("EQUIRECTANGULAR", "2 <M/PIXEL>", 1_000.5, -200.25, 0.0);
        let mut hits = 0;
        for (i, (t, bits, encode)) in cases.iter().enumerate() {
            let real = t.ends_with("REAL");
            // Lines with 2 prefix and 3 suffix bytes, which are not samples.
            let data: Vec<u8> = (0..rows)
                .flat_map(|r| {
                    let samples = (0..cols).flat_map(move |c| encode(raw_sample(c, r, real)));
                    [0xEE; 2].into_iter().chain(samples).chain([0xDD; 3])
                })
                .collect();
            let extra = "  LINE_PREFIX_BYTES = 2\r\n  LINE_SUFFIX_BYTES = 3\r\n  \
                         SCALING_FACTOR = 0.5\r\n  OFFSET = -1000.0\r\n  MISSING_CONSTANT = \
                         200\r\n";
            for (k, m) in [&geographic, &projected].into_iter().enumerate() {
                let body = image(rows, cols, t, *bits, extra) + m;
                let attached_path = save(&d, &format!("a{i}{k}.IMG"), &attached(48, &body, &data));
                // A detached label: the image from byte 6 of its data file.
                let mut detached_data = vec![0xAB; 5];
                detached_data.extend_from_slice(&data);
                save(&d, &format!("D{i}{k}.IMG"), &detached_data);
                let pointer = format!("^IMAGE = (\"D{i}{k}.IMG\", 6 <BYTES>)");
                let label = format!("PDS_VERSION_ID = PDS3\r\n{pointer}\r\n{body}END\r\n");
                let detached_path = save(&d, &format!("d{i}{k}.lbl"), label.as_bytes());
                for path in [attached_path, detached_path] {
                    let height = |c: usize, r: usize| {
                        let raw = raw_sample(c, r, real);
                        (raw != 200.0).then_some(raw * 0.5 - 1000.0)
                    };
                    hits += check_whole_and_windows(&path, &height, 60, 7 + i as u64);
                }
            }
        }
        // Most windows hold samples; the others missed the DEM and were refused.
        assert!(hits > 5 * 2 * 2 * 30, "{hits}");
    }

    /// The bytes-in-use high-water mark of this process (`VmHWM`), bytes.
    #[cfg(target_os = "linux")]
    fn peak_memory_bytes() -> u64 {
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
        let kb: u64 =
            line.trim_start_matches("VmHWM:").trim().trim_end_matches("kB").trim().parse().unwrap();
        kb * 1024
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn a_corridor_of_a_one_gigabyte_product_reads_only_the_corridor() {
        use crate::test_support::check_corridor;
        let d = dir();
        // 16384 x 16384 float32 samples (1 GiB) at 128 pixels/degree, the file sparse: only
        // the corridor's lines are written.
        let n = 1usize << 14;
        let body = image(n, n, "PC_REAL", 32, "")
            + &simple_map("128.0 <PIX/DEG>", 64.0 * 128.0, 0.0, 0.0, "");
        let head = attached(64, &body, &[]);
        let path = d.path().join("BIG.IMG");
        let file = std::fs::File::create(&path).unwrap();
        file.set_len((head.len() + n * n * 4) as u64).unwrap();
        use std::os::unix::fs::FileExt;
        file.write_all_at(&head, 0).unwrap();
        let (c0, r0) = (9000usize, 7000usize);
        let height = |c: usize, r: usize| (c as f32) * 0.5 - (r as f32) * 0.25;
        for r in r0 - 2..r0 + 12 {
            let line: Vec<u8> =
                (c0 - 2..c0 + 12).flat_map(|c| height(c, r).to_le_bytes()).collect();
            file.write_all_at(&line, (head.len() + (r * n + c0 - 2) * 4) as u64).unwrap();
        }
        // The corridor: samples c0 ..= c0 + 9 of lines r0 ..= r0 + 9.
        let at = |c: usize, r: usize| (c as f64 / 128.0, 64.0 - r as f64 / 128.0);
        let (west, north) = at(c0, r0);
        let (east, south) = at(c0 + 9, r0 + 9);
        let part = Extent { x_min_m: west, x_max_m: east, y_min_m: south, y_max_m: north };
        // The samples covering it and one more on each side.
        let g = check_corridor(&path, part, ((c0 - 1, r0 - 1), (12, 12)), &height);
        for r in 0..g.rows {
            for c in 0..g.cols {
                assert_eq!(g.position(c, r), at(c0 - 1 + c, r0 - 1 + r));
            }
        }
        // Reading the whole image would have taken 1 GiB for its bytes alone.
        let peak = peak_memory_bytes();
        assert!(peak < 512 << 20, "peak memory {peak} bytes");
    }

    #[test]
    fn a_west_positive_product_reads_as_its_east_positive_twin() {
        use crate::test_support::{TWIN_FIRST_DEG, check_west_twin};
        let d = dir();
        check_west_twin(&|z, step, west| {
            let (lon0, lat0) = TWIN_FIRST_DEG;
            let res = 1.0 / step;
            let (centre, direction) = if west { (270.0, "WEST") } else { (90.0, "EAST") };
            let extra = format!("  POSITIVE_LONGITUDE_DIRECTION = \"{direction}\"\r\n");
            let (line_off, sample_off) = (lat0 * res, (90.0 - lon0) * res);
            let body = image(11, 11, "PC_REAL", 32, "")
                + &simple_map(&format!("{res:?} <PIX/DEG>"), line_off, sample_off, centre, &extra);
            save(&d, &format!("{direction}.IMG"), &attached(64, &body, &f32_le(z)))
        });
    }

    #[test]
    fn bad_simple_cylindrical_labels_name_the_keyword_and_never_panic() {
        let d = dir();
        let data = f32_le(&HEIGHTS);
        let sc = |res: &str, extra: &str| {
            image(3, 4, "PC_REAL", 32, "") + &simple_map(res, 359.5, 719.5, 180.0, extra)
        };
        let good = sc("4 <PIX/DEG>", "");
        let cases: Vec<(String, &str)> = vec![
            (sc("4 <KM/PIXEL>", ""), "MAP_RESOLUTION has unit <KM/PIXEL>"),
            (sc("0 <PIX/DEG>", ""), "MAP_RESOLUTION is 0"),
            (sc("-4 <PIX/DEG>", ""), "MAP_RESOLUTION is -4"),
            (good.replace("3396.19 <KM>", "0 <KM>"), "A_AXIS_RADIUS is 0"),
            (good.replace("3396.19 <KM>", "3396.19 <FURLONGS>"), "A_AXIS_RADIUS has unit"),
            (
                sc("4 <PIX/DEG>", "  MAP_PROJECTION_ROTATION = 5.0\r\n"),
                "MAP_PROJECTION_ROTATION is 5",
            ),
        ];
        for (i, (body, needle)) in cases.iter().enumerate() {
            let path = save(&d, &format!("s{i}.IMG"), &attached(64, body, &data));
            let m = crate::test_support::load_dem_error(&path);
            assert!(m.contains(needle), "case {i}: '{m}' should contain '{needle}'");
            assert!(m.starts_with("PDS3 label"), "{m}");
        }
        let problem_of = |name: &str, body: &str| {
            let path = save(&d, name, &attached(64, body, &data));
            crate::test_support::load_dem_problem(&path)
        };
        let problem = problem_of("v0.IMG", &sc("\"x\"", ""));
        let keyword = "IMAGE_MAP_PROJECTION.MAP_RESOLUTION";
        assert_value(&problem, "PDS3 label", keyword, "\"x\"", Expected::Number);
        let north = sc("4 <PIX/DEG>", "  POSITIVE_LONGITUDE_DIRECTION = \"NORTH\"\r\n");
        let keyword = "IMAGE_MAP_PROJECTION.POSITIVE_LONGITUDE_DIRECTION";
        let expected = Expected::OneOf(&["EAST", "WEST"]);
        assert_value(&problem_of("v1.IMG", &north), "PDS3 label", keyword, "\"NORTH\"", expected);
        let missing = [("MAP_RESOLUTION", "4 <PIX/DEG>"), ("CENTER_LONGITUDE", "180.0 <DEG>")];
        for (i, (key, value)) in missing.iter().enumerate() {
            let no_key = good.replace(&format!("  {key} = {value}\r\n"), "");
            assert_missing(&problem_of(&format!("m{i}.IMG"), &no_key), "PDS3 label", key);
        }
        // Truncations and flipped label bytes: errors or DEMs, never a panic.
        let full = attached(64, &good, &data);
        let path = d.path().join("cut.IMG");
        let options = crate::LoadOptions::default();
        std::fs::write(&path, &full).unwrap();
        assert!(matches!(read_pds3_dem(&path, None), Ok(Dem::Geographic(_))));
        for len in 0..full.len() {
            std::fs::write(&path, &full[..len]).unwrap();
            assert!(crate::Dem::open(&path, &options, None).is_err(), "{len}");
        }
        let label_len = full.len() - data.len();
        crate::test_support::read_flipped(&path, &full, label_len, |p| read_pds3_dem(p, None));
    }

    #[test]
    fn truncated_and_corrupted_products_never_panic() {
        let d = dir();
        let body = image(
            3,
            4,
            "PC_REAL",
            32,
            "  MISSING_CONSTANT = 16#FF7FFFFB#\r\n  VALID_MINIMUM = -4500\r\n",
        ) + &map("EQUIRECTANGULAR", "1.0 <METERS/PIXEL>", -100.5, 20.5, 10.0);
        let full = attached(64, &body, &f32_le(&HEIGHTS));
        assert!(read_pds3(&save(&d, "ok.IMG", &full)).is_ok());
        let path = d.path().join("cut.IMG");
        for len in 0..full.len() {
            std::fs::write(&path, &full[..len]).unwrap();
            format_error(&path, read_pds3(&path));
        }
        let label_len = full.len() - HEIGHTS.len() * 4;
        crate::test_support::read_flipped(&path, &full, label_len, read_pds3);
        // Huge sizes claimed by a short file are refused before any allocation.
        let body = image(1 << 14, 1 << 14, "PC_REAL", 32, "")
            + &map("EQUIRECTANGULAR", "1 <M>", 0.0, 0.0, 0.0);
        let path = save(&d, "huge.IMG", &attached(64, &body, &[0; 16]));
        assert!(format_error(&path, read_pds3(&path)).contains("truncated"));
        let body = image(1 << 40, 1 << 40, "PC_REAL", 32, "")
            + &map("EQUIRECTANGULAR", "1 <M>", 0.0, 0.0, 0.0);
        let path = save(&d, "huger.IMG", &attached(64, &body, &[0; 16]));
        assert!(format_error(&path, read_pds3(&path)).contains("at most"));
    }
}
