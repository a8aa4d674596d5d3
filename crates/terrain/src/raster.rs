//! Raster DEMs read into a [`Grid`]: GeoTIFF, ESRI ASCII grids and 16-bit PNG heightmaps.
//!
//! Every reader returns a [`TerrainError`] naming the file, what is wrong with it and what was
//! expected; none panics on any file content. Heights are metres; positions are the projected
//! x (east) and y (north) of each sample, in metres, exactly as the file's geo-referencing gives
//! them (f64 throughout, so UTM-sized origins keep sub-millimetre positions).
//!
//! Rasters are limited to [`MAX_SAMPLES`] samples, so that a corrupt header cannot ask for an
//! unbounded allocation.

use std::fs::File;
use std::io::{self, BufReader};
use std::path::Path;

use tiff::decoder::ifd::Value;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

use crate::grid::{Grid, TerrainError};

/// The most samples (columns x rows) a raster may hold: 2^28, e.g. 16 384 x 16 384, which is
/// 2 GiB of heights in memory.
pub const MAX_SAMPLES: usize = 1 << 28;

/// Vertical and horizontal scale of a 16-bit PNG heightmap (PNG files do not describe themselves).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PngScale {
    /// Spacing of the pixels in both x and y, m, finite and > 0.
    pub cell_size_m: f64,
    /// Metres per grey level, finite and non-zero (negative flips the relief).
    pub z_scale_m: f64,
    /// Height of grey level 0, m, finite.
    pub z_offset_m: f64,
}

fn io_error(path: &Path, source: io::Error) -> TerrainError {
    TerrainError::Io { path: path.to_owned(), source }
}

fn grid_error(path: &Path, message: String) -> TerrainError {
    TerrainError::format(path, format!("not a usable height grid: {message}"))
}

/// Whether `cols` x `rows` samples are within [`MAX_SAMPLES`].
fn check_size(path: &Path, cols: usize, rows: usize) -> Result<usize, TerrainError> {
    match cols.checked_mul(rows) {
        Some(n) if n <= MAX_SAMPLES => Ok(n),
        _ => Err(TerrainError::format(
            path,
            format!(
                "the raster is {cols} x {rows} samples; at most {MAX_SAMPLES} samples are read \
                 (e.g. 16384 x 16384)"
            ),
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// PNG
// ---------------------------------------------------------------------------------------------

/// Reads a greyscale PNG heightmap.
///
/// Pixel (row r, column c) of an image with H rows stands at x = `c * cell_size_m`,
/// y = `(H - 1 - r) * cell_size_m` (row 0 is north, the south-west pixel is at the origin), with
/// height `z_offset_m + value * z_scale_m`, where value is the grey level: 0 to 65 535 for a
/// 16-bit image. 8-bit greyscale images are accepted too, with grey levels 0 to 255 and the same
/// formula (so 256 height steps only). PNG has no holes: every pixel is a height, and a `tRNS`
/// (transparency) chunk is ignored. The first frame of an animated PNG is read.
///
/// # Errors
/// [`TerrainError::Io`] when the file cannot be opened or read; [`TerrainError::Format`] when
/// `scale` is invalid, the file is not a PNG, is truncated or corrupt, is in colour, has an
/// alpha channel or a palette, has 1, 2 or 4-bit samples, or is smaller than 2 x 2 pixels.
pub fn read_png(path: &Path, scale: &PngScale) -> Result<Grid, TerrainError> {
    let PngScale { cell_size_m, z_scale_m, z_offset_m } = *scale;
    if !(cell_size_m.is_finite() && cell_size_m > 0.0) {
        return Err(TerrainError::format(
            path,
            format!("PNG cell size is {cell_size_m} m; expected a finite size > 0"),
        ));
    }
    if !(z_scale_m.is_finite() && z_scale_m != 0.0) {
        return Err(TerrainError::format(
            path,
            format!("PNG z scale is {z_scale_m} m per grey level; expected finite and non-zero"),
        ));
    }
    if !z_offset_m.is_finite() {
        return Err(TerrainError::format(
            path,
            format!("PNG z offset is {z_offset_m} m; expected a finite height"),
        ));
    }

    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let png_error = |e: png::DecodingError| match e {
        png::DecodingError::IoError(e) if e.kind() != io::ErrorKind::UnexpectedEof => {
            io_error(path, e)
        }
        e => TerrainError::format(path, format!("not a readable PNG image: {e}")),
    };
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder.read_info().map_err(png_error)?;
    let info = reader.info();
    let (width, height, color, depth) = (info.width, info.height, info.color_type, info.bit_depth);
    if color != png::ColorType::Grayscale {
        return Err(TerrainError::format(
            path,
            format!(
                "the PNG is {} ({color:?}); expected a greyscale heightmap (one channel, no \
                 alpha, no palette)",
                match color {
                    png::ColorType::Rgb => "colour",
                    png::ColorType::Rgba => "colour with alpha",
                    png::ColorType::GrayscaleAlpha => "greyscale with alpha",
                    png::ColorType::Indexed => "palette colour",
                    png::ColorType::Grayscale => "greyscale",
                }
            ),
        ));
    }
    let bytes_per_sample = match depth {
        png::BitDepth::Sixteen => 2,
        png::BitDepth::Eight => 1,
        other => {
            return Err(TerrainError::format(
                path,
                format!(
                    "the PNG has {}-bit samples; expected 16-bit (or 8-bit) greyscale",
                    other as u8
                ),
            ));
        }
    };
    let (cols, rows) = (width as usize, height as usize);
    check_size(path, cols, rows)?;
    let size = reader.output_buffer_size().ok_or_else(|| {
        TerrainError::format(path, format!("a {width} x {height} PNG does not fit in memory"))
    })?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(png_error)?;
    let line = frame.line_size;
    if line == 0 || line < cols * bytes_per_sample || buf.len() < line * rows {
        return Err(TerrainError::format(
            path,
            format!("the PNG decoder returned {} bytes for a {width} x {height} image", buf.len()),
        ));
    }
    let z = |v: u16| Some(z_offset_m + f64::from(v) * z_scale_m);
    let origin = (0.0, (rows as f64 - 1.0) * cell_size_m);
    let spacing = (cell_size_m, cell_size_m);
    let rows_of = || buf.chunks_exact(line).take(rows).map(|row| &row[..cols * bytes_per_sample]);
    let grid = if bytes_per_sample == 2 {
        let heights = rows_of()
            .flat_map(|row| row.chunks_exact(2).map(|b| z(u16::from_be_bytes([b[0], b[1]]))));
        Grid::new(cols, rows, origin, spacing, heights)
    } else {
        let heights = rows_of().flat_map(|row| row.iter().map(|&b| z(u16::from(b))));
        Grid::new(cols, rows, origin, spacing, heights)
    };
    grid.map_err(|m| grid_error(path, m))
}

// ---------------------------------------------------------------------------------------------
// ESRI ASCII grid
// ---------------------------------------------------------------------------------------------

/// The header keys of an ESRI ASCII grid, for error messages.
const ASC_KEYS: &str = "ncols, nrows, xllcorner or xllcenter, yllcorner or yllcenter, cellsize \
                        (or dx and dy) and optionally NODATA_value";

#[derive(Default)]
struct AscHeader {
    ncols: Option<usize>,
    nrows: Option<usize>,
    x: Option<(f64, bool)>,
    y: Option<(f64, bool)>,
    cellsize: Option<f64>,
    dx: Option<f64>,
    dy: Option<f64>,
    nodata: Option<f64>,
}

/// Whether a sample equals a no-data value given in text (exact, as both are parsed from text).
#[expect(clippy::float_cmp, reason = "no-data values are compared exactly, as GDAL does")]
fn same_text_value(v: f64, nodata: f64) -> bool {
    v == nodata
}

/// Reads an ESRI ASCII grid (`.asc`, "Arc/Info ASCII Grid").
///
/// The header holds `ncols`, `nrows`, `xllcorner` or `xllcenter`, `yllcorner` or `yllcenter`,
/// `cellsize` (or `dx` and `dy`) and optionally `NODATA_value`, one key and value per line,
/// keys in any case and order. Then come `nrows` rows of `ncols` numbers, the northern row
/// first, separated by any whitespace (rows may wrap over several lines).
///
/// `xllcorner`/`yllcorner` give the lower-left corner of the lower-left cell, and samples stand
/// at cell centres, half a cell in from it; `xllcenter`/`yllcenter` give the centre of the
/// lower-left cell directly. Samples equal to `NODATA_value` (compared exactly) and `nan`
/// samples are holes.
///
/// # Errors
/// [`TerrainError::Io`] when the file cannot be read; [`TerrainError::Format`], naming the line,
/// when a header key is missing, unknown, repeated or has a bad value, when a value is not a
/// number or not finite, or when the file holds fewer or more values than `ncols x nrows`.
pub fn read_asc(path: &Path) -> Result<Grid, TerrainError> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        TerrainError::format(path, format!("line {line}: not text (invalid UTF-8)"))
    })?;
    let err = |line: usize, message: String| {
        TerrainError::format(path, format!("line {line}: {message}"))
    };

    // Header.
    let mut header = AscHeader::default();
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).peekable();
    let mut header_lines = 0;
    while let Some(&(n, line)) = lines.peek() {
        let mut tokens = line.split_whitespace();
        let Some(key) = tokens.next() else {
            lines.next();
            continue;
        };
        if key.parse::<f64>().is_ok() || key.starts_with(['-', '+', '.']) {
            break; // The first line of data.
        }
        lines.next();
        header_lines = n;
        let lower = key.to_ascii_lowercase();
        let value = tokens.next().ok_or_else(|| {
            err(n, format!("header key '{key}' has no value; expected '{key} <number>'"))
        })?;
        if let Some(extra) = tokens.next() {
            return Err(err(
                n,
                format!("header key '{key}' has more than one value ('{extra}'); expected one"),
            ));
        }
        let number = || -> Result<f64, TerrainError> {
            match value.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(n, format!("{key} is '{value}'; expected a finite number"))),
            }
        };
        let positive = || -> Result<f64, TerrainError> {
            match number()? {
                v if v > 0.0 => Ok(v),
                _ => Err(err(n, format!("{key} is '{value}'; expected a number > 0"))),
            }
        };
        let count = || -> Result<usize, TerrainError> {
            match value.parse::<usize>() {
                Ok(v) if v > 0 => Ok(v),
                _ => Err(err(n, format!("{key} is '{value}'; expected a whole number > 0"))),
            }
        };
        let repeated = || err(n, format!("header key '{key}' is given twice"));
        let both =
            |a: &str, b: &str| err(n, format!("the header gives both {a} and {b}; expected one"));
        match lower.as_str() {
            "ncols" => set(&mut header.ncols, count()?).ok_or_else(repeated)?,
            "nrows" => set(&mut header.nrows, count()?).ok_or_else(repeated)?,
            "xllcorner" | "xllcenter" | "xllcentre" => {
                let corner = lower == "xllcorner";
                match header.x {
                    Some((_, c)) if c == corner => return Err(repeated()),
                    Some(_) => return Err(both("xllcorner", "xllcenter")),
                    None => header.x = Some((number()?, corner)),
                }
            }
            "yllcorner" | "yllcenter" | "yllcentre" => {
                let corner = lower == "yllcorner";
                match header.y {
                    Some((_, c)) if c == corner => return Err(repeated()),
                    Some(_) => return Err(both("yllcorner", "yllcenter")),
                    None => header.y = Some((number()?, corner)),
                }
            }
            "cellsize" => set(&mut header.cellsize, positive()?).ok_or_else(repeated)?,
            "dx" => set(&mut header.dx, positive()?).ok_or_else(repeated)?,
            "dy" => set(&mut header.dy, positive()?).ok_or_else(repeated)?,
            "nodata_value" => {
                let v = value
                    .parse::<f64>()
                    .map_err(|_| err(n, format!("{key} is '{value}'; expected a number")))?;
                set(&mut header.nodata, v).ok_or_else(repeated)?;
            }
            _ => {
                return Err(err(
                    n,
                    format!("unknown header key '{key}'; an ESRI ASCII grid header has {ASC_KEYS}"),
                ));
            }
        }
    }

    let missing = |what: &str| {
        let lines = match header_lines {
            0 => "the file has no header".to_owned(),
            n => format!("the header (lines 1 to {n}) has no {what}"),
        };
        TerrainError::format(path, format!("{lines}; an ESRI ASCII grid header has {ASC_KEYS}"))
    };
    let ncols = header.ncols.ok_or_else(|| missing("ncols"))?;
    let nrows = header.nrows.ok_or_else(|| missing("nrows"))?;
    let (xll, x_corner) = header.x.ok_or_else(|| missing("xllcorner or xllcenter"))?;
    let (yll, y_corner) = header.y.ok_or_else(|| missing("yllcorner or yllcenter"))?;
    let (dx, dy) = match (header.cellsize, header.dx, header.dy) {
        (Some(c), None, None) => (c, c),
        (None, Some(dx), Some(dy)) => (dx, dy),
        (None, None, None) => return Err(missing("cellsize (nor dx and dy)")),
        (None, Some(_), None) => return Err(missing("dy to go with dx")),
        (None, None, Some(_)) => return Err(missing("dx to go with dy")),
        (Some(_), _, _) => {
            return Err(TerrainError::format(
                path,
                "the header gives both cellsize and dx/dy; expected cellsize, or dx and dy",
            ));
        }
    };
    let total = ncols.checked_mul(nrows).filter(|&t| t <= MAX_SAMPLES).ok_or_else(|| {
        TerrainError::format(
            path,
            format!("ncols x nrows is {ncols} x {nrows}; at most {MAX_SAMPLES} samples are read"),
        )
    })?;

    // Data: each value takes at least two bytes (a digit and a separator), which bounds the
    // allocation by the file's size whatever the header claims.
    let mut z = Vec::with_capacity(total.min(bytes.len() / 2 + 1));
    let mut last_line = header_lines;
    for (n, line) in lines {
        for token in line.split_whitespace() {
            if z.len() == total {
                return Err(err(
                    n,
                    format!(
                        "found '{token}' after all {total} values of the grid (ncols {ncols} x \
                         nrows {nrows}); expected the end of the file"
                    ),
                ));
            }
            let v = token.parse::<f64>().map_err(|_| {
                err(
                    n,
                    format!(
                        "expected {total} values in the grid (ncols {ncols} x nrows {nrows}), \
                         found '{token}' as value {}",
                        z.len() + 1
                    ),
                )
            })?;
            let hole = v.is_nan() || header.nodata.is_some_and(|nd| same_text_value(v, nd));
            if !hole && !v.is_finite() {
                return Err(err(n, format!("value '{token}' is not a finite height")));
            }
            z.push(if hole { f64::NAN } else { v });
            last_line = n;
        }
    }
    if z.len() < total {
        return Err(err(
            last_line,
            format!(
                "the file ends after {} of the {total} values of the grid (ncols {ncols} x nrows \
                 {nrows}); it is truncated",
                z.len()
            ),
        ));
    }

    let x0 = if x_corner { xll + dx / 2.0 } else { xll };
    let y_south = if y_corner { yll + dy / 2.0 } else { yll };
    let y0 = y_south + (nrows as f64 - 1.0) * dy;
    Grid::new(ncols, nrows, (x0, y0), (dx, dy), z.iter().map(|&v| (!v.is_nan()).then_some(v)))
        .map_err(|m| grid_error(path, m))
}

/// Sets `slot` to `value` if it was empty; `None` if it was already set.
fn set<T>(slot: &mut Option<T>, value: T) -> Option<()> {
    match slot {
        Some(_) => None,
        None => {
            *slot = Some(value);
            Some(())
        }
    }
}

// ---------------------------------------------------------------------------------------------
// GeoTIFF
// ---------------------------------------------------------------------------------------------

/// GeoKey id of GTRasterTypeGeoKey.
const GT_RASTER_TYPE_GEO_KEY: u16 = 1025;

/// Numbers of a tag of any numeric type, `None` for text and other kinds.
fn numbers(value: Value) -> Option<Vec<f64>> {
    fn one(v: Value, out: &mut Vec<f64>) -> Option<()> {
        out.push(match v {
            Value::Double(x) => x,
            Value::Float(x) => f64::from(x),
            Value::Byte(x) => f64::from(x),
            Value::Short(x) => f64::from(x),
            Value::Unsigned(x) => f64::from(x),
            Value::SignedByte(x) => f64::from(x),
            Value::SignedShort(x) => f64::from(x),
            Value::Signed(x) => f64::from(x),
            Value::UnsignedBig(x) => x as f64,
            Value::SignedBig(x) => x as f64,
            _ => return None,
        });
        Some(())
    }
    let mut out = Vec::new();
    match value {
        Value::List(list) => {
            for v in list {
                one(v, &mut out)?;
            }
        }
        v => one(v, &mut out)?,
    }
    Some(out)
}

/// Geo-referencing of a north-up raster: the position of sample (0, 0) and the spacing.
struct GeoRef {
    origin: (f64, f64),
    spacing: (f64, f64),
}

/// Reads a single-band GeoTIFF DEM.
///
/// The band may hold 32 or 64-bit floats, or 8, 16, 32 or 64-bit signed or unsigned integers,
/// in strips or tiles, uncompressed or with any compression the `tiff` crate decodes (LZW,
/// Deflate, PackBits, predictors). Heights are the raw sample values in metres: the z scale
/// of ModelPixelScaleTag is ignored, as GDAL does.
///
/// Geo-referencing comes from ModelPixelScaleTag plus a single ModelTiepointTag, or else from
/// ModelTransformationTag (north-up only: rotated or sheared rasters are rejected). The
/// GTRasterTypeGeoKey of the GeoKeyDirectoryTag says what the tie point refers to: PixelIsArea
/// (1, the default when absent) ties the corner of a pixel, so sample (column c, row r) stands at
/// x = X + (c - i + 0.5) sx, y = Y - (r - j + 0.5) sy, at the pixel centre; PixelIsPoint (2)
/// ties the sample itself, without the half pixel. A file without geo-referencing tags is an
/// error rather than silently placed at the origin. The projection is not interpreted.
///
/// Samples equal to the GDAL_NODATA tag's value are holes: exactly for integer samples, within
/// 1e-6 relative for floats (the text "-3.4028227e+38" is not exactly the float32 value it
/// stands for). NaN samples are holes too.
///
/// # Errors
/// [`TerrainError::Io`] when the file cannot be opened or read; [`TerrainError::Format`] when it
/// is not a TIFF, is truncated or corrupt, uses a compression or layout the decoder does not
/// read, has more than one sample per pixel, has no or bad geo-referencing, is rotated, or holds
/// an infinite sample that is not no-data.
pub fn read_geotiff(path: &Path) -> Result<Grid, TerrainError> {
    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let tiff_error = |e: tiff::TiffError| match e {
        tiff::TiffError::IoError(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
            TerrainError::format(path, "the TIFF file ends early (truncated)")
        }
        tiff::TiffError::IoError(e) => io_error(path, e),
        e => TerrainError::format(path, format!("not a readable TIFF: {e}")),
    };
    let mut limits = Limits::default();
    limits.decoding_buffer_size = MAX_SAMPLES * 8;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(tiff_error)?.with_limits(limits);

    let samples = decoder.find_tag_unsigned::<u16>(Tag::SamplesPerPixel).map_err(tiff_error)?;
    let samples = samples.unwrap_or(1);
    if samples != 1 {
        return Err(TerrainError::format(
            path,
            format!(
                "the TIFF has {samples} samples per pixel (bands); expected 1, a single-band DEM"
            ),
        ));
    }
    match decoder.colortype().map_err(tiff_error)? {
        tiff::ColorType::Gray(8 | 16 | 32 | 64) => {}
        tiff::ColorType::Gray(bits) => {
            return Err(TerrainError::format(
                path,
                format!("the TIFF has {bits}-bit samples; expected 8, 16, 32 or 64-bit samples"),
            ));
        }
        other => {
            return Err(TerrainError::format(
                path,
                format!("the TIFF is {other:?}; expected a single-band (greyscale) DEM"),
            ));
        }
    }
    let photometric =
        decoder.find_tag_unsigned::<u16>(Tag::PhotometricInterpretation).map_err(tiff_error)?;
    if photometric == Some(0) {
        return Err(TerrainError::format(
            path,
            "the TIFF's photometric interpretation is WhiteIsZero (inverted values); expected \
             BlackIsZero for a DEM",
        ));
    }
    let (width, height) = decoder.dimensions().map_err(tiff_error)?;
    let (cols, rows) = (width as usize, height as usize);
    let total = check_size(path, cols, rows)?;

    let geo = georeference(path, &mut decoder, tiff_error)?;
    let nodata = match decoder.find_tag(Tag::GdalNodata).map_err(tiff_error)? {
        None => None,
        Some(Value::Ascii(s)) => {
            let text = s.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            Some(text.parse::<f64>().map_err(|_| {
                TerrainError::format(
                    path,
                    format!("the GDAL_NODATA tag (42113) is '{text}'; expected a number"),
                )
            })?)
        }
        Some(_) => {
            return Err(TerrainError::format(
                path,
                "the GDAL_NODATA tag (42113) is not text; expected an ASCII number",
            ));
        }
    };

    let data = decoder.read_image().map_err(tiff_error)?;
    let (origin, spacing) = (geo.origin, geo.spacing);
    let float_hole = |z: f64| z.is_nan() || nodata.is_some_and(|nd| float_nodata(z, nd));
    let int_hole = |z: f64| nodata.is_some_and(|nd| same_text_value(z, nd));
    // One pass from the decoded samples into the grid, monomorphised per sample type.
    macro_rules! convert {
        ($v:expr, $hole:expr, $to_f64:expr) => {{
            let v = $v;
            if v.len() < total {
                return Err(TerrainError::format(
                    path,
                    format!(
                        "the TIFF decoder returned {} samples; expected {width} x {height} = \
                         {total}",
                        v.len()
                    ),
                ));
            }
            let heights = v[..total].iter().map(|&s| {
                let z = $to_f64(s);
                (!$hole(z)).then_some(z)
            });
            Grid::new(cols, rows, origin, spacing, heights).map_err(|m| grid_error(path, m))
        }};
    }
    match data {
        DecodingResult::F32(v) => convert!(v, float_hole, f64::from),
        DecodingResult::F64(v) => convert!(v, float_hole, |s: f64| s),
        DecodingResult::F16(v) => convert!(v, float_hole, f64::from),
        DecodingResult::U8(v) => convert!(v, int_hole, f64::from),
        DecodingResult::I8(v) => convert!(v, int_hole, f64::from),
        DecodingResult::U16(v) => convert!(v, int_hole, f64::from),
        DecodingResult::I16(v) => convert!(v, int_hole, f64::from),
        DecodingResult::U32(v) => convert!(v, int_hole, f64::from),
        DecodingResult::I32(v) => convert!(v, int_hole, f64::from),
        DecodingResult::U64(v) => convert!(v, int_hole, |s: u64| s as f64),
        DecodingResult::I64(v) => convert!(v, int_hole, |s: i64| s as f64),
    }
}

/// Whether a float sample is the no-data value: equal, or within 1e-6 relative.
#[expect(clippy::float_cmp, reason = "exact equality first, then the relative tolerance")]
fn float_nodata(z: f64, nodata: f64) -> bool {
    z == nodata || (nodata.is_finite() && (z - nodata).abs() <= 1e-6 * nodata.abs())
}

/// Position and spacing from the GeoTIFF tags.
fn georeference<R: io::Read + io::Seek>(
    path: &Path,
    decoder: &mut Decoder<R>,
    tiff_error: impl Fn(tiff::TiffError) -> TerrainError,
) -> Result<GeoRef, TerrainError> {
    let mut tag = |t: Tag, name: &str| -> Result<Option<Vec<f64>>, TerrainError> {
        match decoder.find_tag(t).map_err(&tiff_error)? {
            None => Ok(None),
            Some(v) => numbers(v).map(Some).ok_or_else(|| {
                TerrainError::format(path, format!("the {name} tag is not numeric"))
            }),
        }
    };
    let scale = tag(Tag::ModelPixelScaleTag, "ModelPixelScale (33550)")?;
    let tiepoints = tag(Tag::ModelTiepointTag, "ModelTiepoint (33922)")?;
    let transform = tag(Tag::ModelTransformationTag, "ModelTransformation (34264)")?;
    let keys = match decoder.find_tag(Tag::GeoKeyDirectoryTag).map_err(&tiff_error)? {
        None => None,
        Some(v) => Some(v.into_u16_vec().map_err(|_| {
            TerrainError::format(
                path,
                "the GeoKeyDirectory tag (34735) does not hold SHORT values; expected 16-bit keys",
            )
        })?),
    };
    let point = pixel_is_point(path, keys.as_deref())?;
    let half = if point { 0.0 } else { 0.5 };
    let bad = |m: String| TerrainError::format(path, m);

    // Tie point plus pixel scale.
    if let (Some(scale), Some(tie)) = (&scale, &tiepoints) {
        let &[sx, sy, ..] = scale.as_slice() else {
            return Err(bad(format!(
                "ModelPixelScale (33550) has {} values; expected 3 (sx, sy, sz)",
                scale.len()
            )));
        };
        if tie.len() != 6 {
            return Err(bad(if tie.len() > 6 && tie.len() % 6 == 0 {
                format!(
                    "ModelTiepoint (33922) holds {} tie points (ground control points); expected \
                     one tie point with ModelPixelScale",
                    tie.len() / 6
                )
            } else {
                format!(
                    "ModelTiepoint (33922) has {} values; expected 6 (i, j, k, X, Y, Z)",
                    tie.len()
                )
            }));
        }
        let (i, j, x, y) = (tie[0], tie[1], tie[3], tie[4]);
        if !(sx.is_finite() && sx > 0.0 && sy.is_finite() && sy > 0.0) {
            return Err(bad(format!(
                "ModelPixelScale (33550) is sx = {sx}, sy = {sy}; expected both finite and > 0 \
                 (a north-up raster)"
            )));
        }
        if ![i, j, x, y].iter().all(|v| v.is_finite()) {
            return Err(bad(format!(
                "ModelTiepoint (33922) is pixel ({i}, {j}) at ({x}, {y}); expected finite values"
            )));
        }
        return Ok(GeoRef {
            origin: (x + (half - i) * sx, y - (half - j) * sy),
            spacing: (sx, sy),
        });
    }

    // Affine transformation.
    if let Some(m) = &transform {
        let &[a, b, _, d, e, f, _, h, ..] = m.as_slice() else {
            return Err(bad(format!(
                "ModelTransformation (34264) has {} values; expected 16 (a 4 x 4 matrix)",
                m.len()
            )));
        };
        if m.len() != 16 {
            return Err(bad(format!(
                "ModelTransformation (34264) has {} values; expected 16 (a 4 x 4 matrix)",
                m.len()
            )));
        }
        if ![a, b, d, e, f, h].iter().all(|v| v.is_finite()) {
            return Err(bad("ModelTransformation (34264) holds non-finite values".to_owned()));
        }
        let tiny = 1e-10 * a.abs().max(f.abs());
        if b.abs() > tiny || e.abs() > tiny {
            return Err(bad(format!(
                "ModelTransformation (34264) has rotation/shear terms ({b}, {e}): rotated or \
                 sheared rasters are not supported"
            )));
        }
        let (sx, sy) = (a, -f);
        if !(sx > 0.0 && sy > 0.0) {
            return Err(bad(format!(
                "ModelTransformation (34264) has pixel sizes {a} (x) and {f} (y); expected x > 0 \
                 and y < 0 (a north-up raster)"
            )));
        }
        return Ok(GeoRef { origin: (d + half * sx, h - half * sy), spacing: (sx, sy) });
    }

    Err(bad(match (scale.is_some(), tiepoints.is_some()) {
        (true, false) => {
            "ModelPixelScale (33550) is present but ModelTiepoint (33922) is missing; \
                          expected both, or ModelTransformation (34264)"
                .to_owned()
        }
        (false, true) => {
            "ModelTiepoint (33922) is present but ModelPixelScale (33550) is missing; \
                          expected both, or ModelTransformation (34264)"
                .to_owned()
        }
        _ => "no geo-referencing: expected ModelPixelScale (33550) and ModelTiepoint (33922), or \
              ModelTransformation (34264)"
            .to_owned(),
    }))
}

/// Whether GTRasterTypeGeoKey says PixelIsPoint (`true`) or PixelIsArea (`false`, the default).
fn pixel_is_point(path: &Path, keys: Option<&[u16]>) -> Result<bool, TerrainError> {
    let Some(dir) = keys else { return Ok(false) };
    let bad = |m: String| TerrainError::format(path, format!("GeoKeyDirectory (34735): {m}"));
    let &[_, _, _, count, ..] = dir else {
        return Err(bad(format!("{} values; expected a 4-value header", dir.len())));
    };
    let count = usize::from(count);
    let entries = dir.get(4..).unwrap_or_default();
    if entries.len() < count.saturating_mul(4) {
        return Err(bad(format!(
            "the header announces {count} keys but only {} values follow; expected 4 per key",
            entries.len()
        )));
    }
    for key in entries.chunks_exact(4).take(count) {
        let &[id, location, _, value] = key else { continue };
        if id != GT_RASTER_TYPE_GEO_KEY {
            continue;
        }
        let raster_type = match location {
            0 => value,
            34735 => *dir.get(usize::from(value)).ok_or_else(|| {
                bad(format!("GTRasterTypeGeoKey points at value {value}, past the directory"))
            })?,
            other => {
                return Err(bad(format!(
                    "GTRasterTypeGeoKey is stored in tag {other}; expected a SHORT value"
                )));
            }
        };
        return match raster_type {
            1 => Ok(false),
            2 => Ok(true),
            _ => Err(bad(format!(
                "GTRasterTypeGeoKey (1025) is {raster_type}; expected 1 (PixelIsArea) or 2 \
                 (PixelIsPoint)"
            ))),
        };
    }
    Ok(false)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the readers' positions and heights are exact")]

    use std::io::Cursor;
    use std::path::PathBuf;

    use tiff::encoder::{TiffEncoder, colortype};

    use super::*;

    fn dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    fn message(e: &TerrainError) -> String {
        match e {
            TerrainError::Format { message, .. } => message.clone(),
            TerrainError::Io { .. } => panic!("expected a format error, got {e}"),
        }
    }

    /// The error of a reader that must fail with a format error naming `path`.
    fn format_error(path: &Path, r: Result<Grid, TerrainError>) -> String {
        let e = r.err().unwrap_or_else(|| panic!("{} should not load", path.display()));
        assert!(e.to_string().contains(&*path.display().to_string()), "{e} should name the file");
        message(&e)
    }

    // --- PNG ----------------------------------------------------------------------------

    fn write_png(
        path: &Path,
        w: u32,
        h: u32,
        color: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
    ) {
        let file = File::create(path).unwrap();
        let mut enc = png::Encoder::new(io::BufWriter::new(file), w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        let mut writer = enc.write_header().unwrap();
        writer.write_image_data(data).unwrap();
        writer.finish().unwrap();
    }

    #[test]
    fn png_16_bit_positions_and_heights_are_exact() {
        let d = dir();
        let path = d.path().join("h.png");
        // 3 columns x 2 rows, row 0 (north) first.
        let values: [u16; 6] = [0, 1, 65535, 1000, 2, 40000];
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        write_png(&path, 3, 2, png::ColorType::Grayscale, png::BitDepth::Sixteen, &bytes);
        let scale = PngScale { cell_size_m: 0.5, z_scale_m: 0.25, z_offset_m: -100.0 };
        let g = read_png(&path, &scale).unwrap();
        assert_eq!((g.cols, g.rows, g.dx_m, g.dy_m), (3, 2, 0.5, 0.5));
        assert_eq!(g.position(0, 0), (0.0, 0.5)); // north-west: y = (H - 1) * cell
        assert_eq!(g.position(2, 1), (1.0, 0.0)); // south-east
        assert_eq!(g.height(0, 0), Some(-100.0));
        assert_eq!(g.height(1, 0), Some(-99.75));
        assert_eq!(g.height(2, 0), Some(-100.0 + 65535.0 * 0.25));
        assert_eq!(g.height(0, 1), Some(150.0));
        assert_eq!(g.height(1, 1), Some(-99.5));
        assert_eq!(g.height(2, 1), Some(9900.0));
    }

    #[test]
    fn png_8_bit_greyscale_is_read_with_the_same_formula() {
        let d = dir();
        let path = d.path().join("h8.png");
        write_png(&path, 2, 2, png::ColorType::Grayscale, png::BitDepth::Eight, &[0, 255, 10, 20]);
        let scale = PngScale { cell_size_m: 2.0, z_scale_m: 0.5, z_offset_m: 1.0 };
        let g = read_png(&path, &scale).unwrap();
        assert_eq!(g.position(0, 0), (0.0, 2.0));
        assert_eq!((g.height(1, 0), g.height(0, 1)), (Some(128.5), Some(6.0)));
    }

    #[test]
    fn png_colour_alpha_and_bad_scales_are_rejected() {
        let d = dir();
        let scale = PngScale { cell_size_m: 1.0, z_scale_m: 1.0, z_offset_m: 0.0 };
        let rgb = d.path().join("rgb.png");
        write_png(&rgb, 2, 2, png::ColorType::Rgb, png::BitDepth::Eight, &[7; 12]);
        let m = format_error(&rgb, read_png(&rgb, &scale));
        assert!(m.contains("colour") && m.contains("expected a greyscale"), "{m}");
        let ga = d.path().join("ga.png");
        write_png(&ga, 2, 2, png::ColorType::GrayscaleAlpha, png::BitDepth::Sixteen, &[7; 16]);
        let m = format_error(&ga, read_png(&ga, &scale));
        assert!(m.contains("alpha"), "{m}");

        let grey = d.path().join("g.png");
        write_png(&grey, 2, 2, png::ColorType::Grayscale, png::BitDepth::Eight, &[1, 2, 3, 4]);
        for bad in [
            PngScale { cell_size_m: 0.0, ..scale },
            PngScale { cell_size_m: f64::NAN, ..scale },
            PngScale { z_scale_m: 0.0, ..scale },
            PngScale { z_scale_m: f64::INFINITY, ..scale },
            PngScale { z_offset_m: f64::NAN, ..scale },
        ] {
            let m = format_error(&grey, read_png(&grey, &bad));
            assert!(m.contains("PNG"), "{m}");
        }
        assert!(read_png(&grey, &scale).is_ok());
    }

    #[test]
    fn png_truncated_or_missing_files_fail_cleanly() {
        let d = dir();
        let path = d.path().join("t.png");
        let bytes: Vec<u8> = (0..64u16 * 64).flat_map(|v| (v * 7).to_be_bytes()).collect();
        write_png(&path, 64, 64, png::ColorType::Grayscale, png::BitDepth::Sixteen, &bytes);
        let full = std::fs::read(&path).unwrap();
        let scale = PngScale { cell_size_m: 1.0, z_scale_m: 1.0, z_offset_m: 0.0 };
        for len in (0..full.len()).step_by(37) {
            std::fs::write(&path, &full[..len]).unwrap();
            format_error(&path, read_png(&path, &scale));
        }
        let gone = d.path().join("missing.png");
        assert!(matches!(read_png(&gone, &scale), Err(TerrainError::Io { .. })));
    }

    // --- ESRI ASCII grid --------------------------------------------------------------------

    fn write_text(d: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
        let path = d.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn asc_corner_and_center_differ_by_half_a_cell() {
        let d = dir();
        let body = "1 2 3\n4 5 6\n";
        let corner = write_text(
            &d,
            "corner.asc",
            &format!("ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 10\n{body}"),
        );
        let center = write_text(
            &d,
            "center.asc",
            &format!("NCOLS 3\nNROWS 2\nXLLCENTER 100\nYLLCENTER 200\nCELLSIZE 10\n{body}"),
        );
        let a = read_asc(&corner).unwrap();
        let b = read_asc(&center).unwrap();
        // Corner: the south-west cell centre is half a cell in from the corner.
        assert_eq!(a.position(0, 1), (105.0, 205.0));
        assert_eq!(a.position(0, 0), (105.0, 215.0));
        assert_eq!(a.position(2, 0), (125.0, 215.0));
        // Centre: given directly.
        assert_eq!(b.position(0, 1), (100.0, 200.0));
        assert_eq!(b.position(0, 0), (100.0, 210.0));
        // Row 0 of the data is the north row.
        assert_eq!((a.height(0, 0), a.height(2, 1)), (Some(1.0), Some(6.0)));
        assert_eq!(a.height(1, 1), b.height(1, 1));
    }

    #[test]
    fn asc_dx_dy_wrapped_rows_and_nodata_holes() {
        let d = dir();
        let path = write_text(
            &d,
            "holes.asc",
            "ncols 4\nnrows 3\nxllcenter 0.0\nyllcenter 0.0\ndx 2\ndy 0.5\nNODATA_value -9999\n\
             1 2 -9999\n4\n5 6 7 8 -9999\n\n  nan\t10 12.5\n",
        );
        let g = read_asc(&path).unwrap();
        assert_eq!((g.dx_m, g.dy_m), (2.0, 0.5));
        assert_eq!(g.position(3, 0), (6.0, 1.0));
        assert_eq!((g.height(1, 0), g.height(2, 0), g.height(3, 0)), (Some(2.0), None, Some(4.0)));
        assert_eq!((g.height(0, 2), g.height(1, 2), g.height(2, 2)), (None, None, Some(10.0)));
        assert_eq!(g.height(3, 2), Some(12.5));
    }

    #[test]
    fn asc_truncated_or_overlong_data_names_the_line() {
        let d = dir();
        let header = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n";
        let short = write_text(&d, "short.asc", &format!("{header}1 2 3\n4 5\n"));
        let m = format_error(&short, read_asc(&short));
        assert!(m.starts_with("line 7:") && m.contains("5 of the 6 values"), "{m}");
        let bad = write_text(&d, "bad.asc", &format!("{header}1 2 3\n4 abc 6\n"));
        let m = format_error(&bad, read_asc(&bad));
        assert!(m.starts_with("line 7:") && m.contains("expected 6 values") && m.contains("'abc'"));
        let long = write_text(&d, "long.asc", &format!("{header}1 2 3\n4 5 6\n7\n"));
        let m = format_error(&long, read_asc(&long));
        assert!(m.starts_with("line 8:") && m.contains("'7'"), "{m}");
        let inf = write_text(&d, "inf.asc", &format!("{header}1 2 3\n4 5 1e999\n"));
        let m = format_error(&inf, read_asc(&inf));
        assert!(m.starts_with("line 7:") && m.contains("finite"), "{m}");
    }

    #[test]
    fn asc_bad_headers_name_the_key() {
        let d = dir();
        let cases = [
            ("nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n", "no ncols"),
            ("ncols 2\nnrows 2\nyllcorner 0\ncellsize 1\n1 2\n3 4\n", "no xllcorner or xllcenter"),
            ("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2\n3 4\n", "no cellsize"),
            ("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ndx 1\n1 2\n3 4\n", "no dy"),
            (
                "ncols two\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n",
                "line 1: ncols",
            ),
            (
                "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2\n3 4\n",
                "line 5: cellsize",
            ),
            ("ncols 2\nnrows 2\nxllcorner 0\nxllcenter 0\n", "line 4: the header gives both"),
            ("ncols 2\nncols 2\n", "line 2: header key 'ncols' is given twice"),
            ("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncelsize 1\n1 2\n3 4\n", "'celsize'"),
            ("ncols\n", "line 1: header key 'ncols' has no value"),
            ("1 2\n3 4\n", "the file has no header"),
        ];
        for (i, (text, expected)) in cases.iter().enumerate() {
            let path = write_text(&d, &format!("h{i}.asc"), text);
            let m = format_error(&path, read_asc(&path));
            assert!(m.contains(expected), "case {i}: '{m}' should contain '{expected}'");
        }
        let path = d.path().join("latin1.asc");
        std::fs::write(&path, b"ncols 2\nnrows \xff\n").unwrap();
        assert!(format_error(&path, read_asc(&path)).starts_with("line 2:"));
    }

    #[test]
    fn asc_huge_header_counts_fail_without_allocating() {
        let d = dir();
        let text = "ncols 4000000000\nnrows 4000000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n";
        let path = write_text(&d, "huge.asc", text);
        assert!(format_error(&path, read_asc(&path)).contains("at most"));
        let text = "ncols 10000\nnrows 10000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n";
        let path = write_text(&d, "big.asc", text);
        assert!(format_error(&path, read_asc(&path)).contains("truncated"));
    }

    // --- GeoTIFF ----------------------------------------------------------------------------

    /// Geo tags of a test GeoTIFF.
    #[derive(Clone, Default)]
    struct Geo<'a> {
        scale: Option<&'a [f64]>,
        tiepoint: Option<&'a [f64]>,
        transform: Option<&'a [f64]>,
        keys: Option<&'a [u16]>,
        nodata: Option<&'a str>,
    }

    fn write_tiff<C>(w: u32, h: u32, data: &[C::Inner], geo: &Geo) -> Vec<u8>
    where
        C: colortype::ColorType,
        [C::Inner]: tiff::encoder::TiffValue,
    {
        let mut out = Cursor::new(Vec::new());
        {
            let mut enc = TiffEncoder::new(&mut out).unwrap();
            let mut image = enc.new_image::<C>(w, h).unwrap();
            let e = image.encoder();
            if let Some(s) = geo.scale {
                e.write_tag(Tag::ModelPixelScaleTag, s).unwrap();
            }
            if let Some(t) = geo.tiepoint {
                e.write_tag(Tag::ModelTiepointTag, t).unwrap();
            }
            if let Some(m) = geo.transform {
                e.write_tag(Tag::ModelTransformationTag, m).unwrap();
            }
            if let Some(k) = geo.keys {
                e.write_tag(Tag::GeoKeyDirectoryTag, k).unwrap();
            }
            if let Some(n) = geo.nodata {
                e.write_tag(Tag::GdalNodata, n).unwrap();
            }
            image.write_data(data).unwrap();
        }
        out.into_inner()
    }

    fn save(d: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
        let path = d.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }

    const SCALE: &[f64] = &[2.0, 0.5, 0.0];
    const TIE: &[f64] = &[0.0, 0.0, 0.0, 1000.0, 5000.0, 0.0];

    fn geo() -> Geo<'static> {
        Geo { scale: Some(SCALE), tiepoint: Some(TIE), ..Geo::default() }
    }

    /// A GeoKeyDirectory with GTModelTypeGeoKey = 1 and GTRasterTypeGeoKey = `raster_type`.
    fn keys(raster_type: u16) -> [u16; 12] {
        [1, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, raster_type]
    }

    const F32_3X2: [f32; 6] = [1.0, 2.0, 3.0, 4.5, -5.25, 6.0];

    #[test]
    fn geotiff_pixel_is_area_and_pixel_is_point_differ_by_half_a_pixel() {
        let d = dir();
        let area = save(&d, "a.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &geo()));
        let k = keys(1);
        let area_keys = Geo { keys: Some(&k), ..geo() };
        let area2 =
            save(&d, "a2.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &area_keys));
        let k = keys(2);
        let point_keys = Geo { keys: Some(&k), ..geo() };
        let point =
            save(&d, "p.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &point_keys));

        let a = read_geotiff(&area).unwrap();
        assert_eq!((a.cols, a.rows, a.dx_m, a.dy_m), (3, 2, 2.0, 0.5));
        assert_eq!(a.position(0, 0), (1001.0, 4999.75)); // centre of the tied corner pixel
        assert_eq!(a.position(2, 1), (1005.0, 4999.25));
        assert_eq!(read_geotiff(&area2).unwrap(), a); // PixelIsArea is the default
        let p = read_geotiff(&point).unwrap();
        assert_eq!(p.position(0, 0), (1000.0, 5000.0));
        assert_eq!(p.position(2, 1), (1004.0, 4999.5));
        for g in [&a, &p] {
            assert_eq!((g.height(0, 0), g.height(2, 0)), (Some(1.0), Some(3.0)));
            assert_eq!((g.height(0, 1), g.height(1, 1)), (Some(4.5), Some(-5.25)));
        }
    }

    #[test]
    fn geotiff_tiepoint_away_from_pixel_zero() {
        let d = dir();
        let tie = [10.0, 4.0, 0.0, 1000.0, 5000.0, 0.0];
        let g = Geo { tiepoint: Some(&tie), ..geo() };
        let path = save(&d, "t.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        let a = read_geotiff(&path).unwrap();
        // Pixel (10, 4)'s corner is at (1000, 5000): pixel (0, 0)'s centre is 9.5 px west and
        // 3.5 px north of it.
        assert_eq!(a.position(0, 0), (1000.0 - 9.5 * 2.0, 5000.0 + 3.5 * 0.5));
    }

    #[test]
    fn geotiff_integer_samples() {
        let d = dir();
        let u: [u16; 4] = [0, 1, 65535, 300];
        let path = save(&d, "u16.tif", &write_tiff::<colortype::Gray16>(2, 2, &u, &geo()));
        let g = read_geotiff(&path).unwrap();
        assert_eq!(
            (g.height(0, 0), g.height(0, 1), g.height(1, 1)),
            (Some(0.0), Some(65535.0), Some(300.0))
        );
        let i: [i16; 4] = [-32768, -1, 32767, 5];
        let nd = Geo { nodata: Some("-32768"), ..geo() };
        let path = save(&d, "i16.tif", &write_tiff::<colortype::GrayI16>(2, 2, &i, &nd));
        let g = read_geotiff(&path).unwrap();
        assert_eq!(
            (g.height(0, 0), g.height(1, 0), g.height(0, 1)),
            (None, Some(-1.0), Some(32767.0))
        );
        let i: [i32; 4] = [-7, 1_000_000, 3, 4];
        let path = save(&d, "i32.tif", &write_tiff::<colortype::GrayI32>(2, 2, &i, &geo()));
        assert_eq!(read_geotiff(&path).unwrap().height(1, 0), Some(1_000_000.0));
        let b: [u8; 4] = [9, 0, 255, 1];
        let nd = Geo { nodata: Some("0"), ..geo() };
        let path = save(&d, "u8.tif", &write_tiff::<colortype::Gray8>(2, 2, &b, &nd));
        let g = read_geotiff(&path).unwrap();
        assert_eq!(
            (g.height(0, 0), g.height(1, 0), g.height(0, 1)),
            (Some(9.0), None, Some(255.0))
        );
        let f: [f64; 4] = [0.125, -1e6, 3.0, 4.0];
        let path = save(&d, "f64.tif", &write_tiff::<colortype::Gray64Float>(2, 2, &f, &geo()));
        assert_eq!(read_geotiff(&path).unwrap().height(1, 0), Some(-1e6));
    }

    #[test]
    fn geotiff_gdal_nodata_and_nan_are_holes() {
        let d = dir();
        let nd = -3.402_822_7e38_f32;
        let data = [nd, 1.0, f32::NAN, 2.0, 3.0, f32::MIN];
        for text in ["-3.4028227e+38", "-3.40282269999999997e+38", " -3.4028227e+38 "] {
            let g = Geo { nodata: Some(text), ..geo() };
            let path = save(&d, "nd.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &data, &g));
            let g = read_geotiff(&path).unwrap();
            assert_eq!((g.height(0, 0), g.height(1, 0), g.height(2, 0)), (None, Some(1.0), None));
            // f32::MIN (-3.4028235e38) is within 1e-6 relative of the no-data value too.
            assert_eq!((g.height(0, 1), g.height(2, 1)), (Some(2.0), None));
        }
        // Without the tag, only NaN is a hole and the huge values are heights.
        let path = save(&d, "no.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &data, &geo()));
        let g = read_geotiff(&path).unwrap();
        assert_eq!((g.height(0, 0), g.height(2, 0)), (Some(f64::from(nd)), None));
        // "nan" as the no-data value.
        let g = Geo { nodata: Some("nan"), ..geo() };
        let path = save(&d, "nan.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &data, &g));
        assert_eq!(read_geotiff(&path).unwrap().height(2, 0), None);
        // A bad no-data value is an error.
        let g = Geo { nodata: Some("none"), ..geo() };
        let path = save(&d, "bad.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &data, &g));
        assert!(format_error(&path, read_geotiff(&path)).contains("GDAL_NODATA"));
        // All holes is an error, not an empty grid.
        let g = Geo { nodata: Some("7"), ..geo() };
        let path = save(&d, "all.tif", &write_tiff::<colortype::Gray32Float>(2, 2, &[7.0; 4], &g));
        assert!(format_error(&path, read_geotiff(&path)).contains("hole"));
        // Infinity that is not no-data is an error.
        let inf = [1.0, f32::INFINITY, 2.0, 3.0];
        let path = save(&d, "inf.tif", &write_tiff::<colortype::Gray32Float>(2, 2, &inf, &geo()));
        assert!(format_error(&path, read_geotiff(&path)).contains("inf"));
    }

    #[test]
    fn geotiff_model_transformation() {
        let d = dir();
        #[rustfmt::skip]
        let m = [
            2.0, 0.0, 0.0, 1000.0,
            0.0, -0.5, 0.0, 5000.0,
            0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
        ];
        let g = Geo { transform: Some(&m), ..Geo::default() };
        let path = save(&d, "m.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        let a = read_geotiff(&path).unwrap();
        assert_eq!((a.dx_m, a.dy_m), (2.0, 0.5));
        assert_eq!(a.position(0, 0), (1001.0, 4999.75));
        let k = keys(2);
        let g = Geo { transform: Some(&m), keys: Some(&k), ..Geo::default() };
        let path = save(&d, "mp.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        assert_eq!(read_geotiff(&path).unwrap().position(0, 0), (1000.0, 5000.0));

        let mut rotated = m;
        rotated[1] = 0.1;
        let g = Geo { transform: Some(&rotated), ..Geo::default() };
        let path = save(&d, "r.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        let msg = format_error(&path, read_geotiff(&path));
        assert!(msg.contains("rotated or sheared rasters are not supported"), "{msg}");
        let mut south_up = m;
        south_up[5] = 0.5;
        let g = Geo { transform: Some(&south_up), ..Geo::default() };
        let path = save(&d, "s.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        assert!(format_error(&path, read_geotiff(&path)).contains("north-up"));
        let g = Geo { transform: Some(&m[..12]), ..Geo::default() };
        let path = save(&d, "12.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        assert!(format_error(&path, read_geotiff(&path)).contains("expected 16"));
    }

    #[test]
    fn geotiff_missing_or_bad_georeferencing_is_an_error() {
        let d = dir();
        let none = Geo::default();
        let path = save(&d, "n.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &none));
        let m = format_error(&path, read_geotiff(&path));
        assert!(m.contains("ModelPixelScale") && m.contains("ModelTiepoint"), "{m}");
        let only_scale = Geo { scale: Some(SCALE), ..Geo::default() };
        let path =
            save(&d, "s.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &only_scale));
        assert!(
            format_error(&path, read_geotiff(&path)).contains("ModelTiepoint (33922) is missing")
        );
        let two = [0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 5.0, 6.0, 0.0];
        let gcps = Geo { tiepoint: Some(&two), ..geo() };
        let path = save(&d, "g.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &gcps));
        assert!(format_error(&path, read_geotiff(&path)).contains("2 tie points"));
        let negative = Geo { scale: Some(&[1.0, -1.0, 0.0]), ..geo() };
        let path =
            save(&d, "neg.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &negative));
        assert!(format_error(&path, read_geotiff(&path)).contains("north-up"));
        let k = keys(3);
        let bad_type = Geo { keys: Some(&k), ..geo() };
        let path =
            save(&d, "k.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &bad_type));
        assert!(
            format_error(&path, read_geotiff(&path)).contains("GTRasterTypeGeoKey (1025) is 3")
        );
        let short_keys = Geo { keys: Some(&[1, 1, 0, 5, 1025, 0, 1, 2]), ..geo() };
        let path =
            save(&d, "ks.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &short_keys));
        assert!(format_error(&path, read_geotiff(&path)).contains("announces 5 keys"));
    }

    #[test]
    fn geotiff_utm_origin_keeps_positions_exact() {
        let d = dir();
        let tie = [0.0, 0.0, 0.0, 500_000.0, 4_000_000.0, 0.0];
        let g = Geo { scale: Some(&[0.5, 0.5, 0.0]), tiepoint: Some(&tie), ..Geo::default() };
        let path = save(&d, "utm.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        let a = read_geotiff(&path).unwrap();
        assert_eq!(a.position(0, 0), (500_000.25, 3_999_999.75));
        assert_eq!(a.position(2, 1), (500_001.25, 3_999_999.25));
    }

    #[test]
    fn geotiff_with_three_samples_per_pixel_is_rejected() {
        let d = dir();
        let rgb = [1.0_f32; 3 * 2 * 2];
        let path = save(&d, "rgb.tif", &write_tiff::<colortype::RGB32Float>(2, 2, &rgb, &geo()));
        let m = format_error(&path, read_geotiff(&path));
        assert!(m.contains("3 samples per pixel") && m.contains("expected 1"), "{m}");
    }

    #[test]
    fn geotiff_truncated_or_corrupt_files_fail_without_panicking() {
        let d = dir();
        let data: Vec<f32> = (0..32 * 32).map(|i| i as f32 * 0.5).collect();
        let k = keys(1);
        let g = Geo { keys: Some(&k), nodata: Some("-9999"), ..geo() };
        let full = write_tiff::<colortype::Gray32Float>(32, 32, &data, &g);
        assert!(read_geotiff(&save(&d, "full.tif", &full)).is_ok());
        let half = save(&d, "half.tif", &full[..full.len() / 2]);
        let m = format_error(&half, read_geotiff(&half));
        assert!(m.contains("TIFF"), "{m}");
        // Every cut, and every single-byte corruption of the header and tags (the encoder puts
        // the directory after the image data; the hand-written tiled file puts it first):
        // errors or grids, never a panic.
        let path = d.path().join("cut.tif");
        for len in 0..full.len() {
            std::fs::write(&path, &full[..len]).unwrap();
            format_error(&path, read_geotiff(&path));
        }
        let image = 32 * 32 * 4;
        let tiled = raw_tiff(32, 32, Some(16), &data);
        let tags = [
            (&full, (0..8).chain(8 + image..full.len())),
            (&tiled, (0..tiled.len() - image).chain(0..0)),
        ];
        for (file, corrupt) in tags {
            let mut bytes = file.clone();
            for i in corrupt {
                for flip in [0xff, 0x80, 0x01] {
                    bytes[i] = file[i] ^ flip;
                    std::fs::write(&path, &bytes).unwrap();
                    let _ = read_geotiff(&path);
                }
                bytes[i] = file[i];
            }
        }
        let text = save(&d, "text.tif", b"ncols 3\n");
        assert!(format_error(&text, read_geotiff(&text)).contains("not a readable TIFF"));
    }

    /// A TIFF field: type, count and value bytes.
    type Field = (u16, u32, Vec<u8>);

    /// A little-endian float32 TIFF written by hand with its directory first (so a cut file
    /// keeps its tags but loses image data), in strips of one row or in `tile` x `tile` tiles.
    fn raw_tiff(w: u32, h: u32, tile: Option<u32>, data: &[f32]) -> Vec<u8> {
        let (cw, ch) = tile.map_or((w, 1), |t| (t, t));
        let (across, down) = (w.div_ceil(cw), h.div_ceil(ch));
        let mut chunks = Vec::new();
        for tr in 0..down {
            for tc in 0..across {
                let mut bytes = Vec::new();
                for r in tr * ch..(tr + 1) * ch {
                    for c in tc * cw..(tc + 1) * cw {
                        let v = if r < h && c < w { data[(r * w + c) as usize] } else { 0.0 };
                        bytes.extend_from_slice(&v.to_le_bytes());
                    }
                }
                chunks.push(bytes);
            }
        }
        let short = |v: u16| (3u16, 1u32, v.to_le_bytes().to_vec());
        let long = |v: u32| (4u16, 1u32, v.to_le_bytes().to_vec());
        let doubles =
            |v: &[f64]| (12u16, v.len() as u32, v.iter().flat_map(|x| x.to_le_bytes()).collect());
        let n = chunks.len() as u32;
        let counts: Vec<u8> = chunks.iter().flat_map(|c| (c.len() as u32).to_le_bytes()).collect();
        let mut entries: Vec<(u16, Field)> = vec![
            (256, long(w)),
            (257, long(h)),
            (258, short(32)),
            (259, short(1)),
            (262, short(1)),
            (277, short(1)),
            (339, short(3)),
            (33550, doubles(SCALE)),
            (33922, doubles(TIE)),
        ];
        let offsets_tag = if let Some(t) = tile {
            entries.extend([(322, long(t)), (323, long(t)), (325, (4, n, counts))]);
            324
        } else {
            entries.extend([(278, long(1)), (279, (4, n, counts))]);
            273
        };
        entries.push((offsets_tag, (4, n, vec![0; 4 * n as usize])));
        entries.sort_by_key(|e| e.0);
        let ifd_len = 2 + 12 * entries.len() + 4;
        let values_len: usize = entries.iter().map(|e| e.1.2.len()).filter(|&l| l > 4).sum();
        let mut at = (8 + ifd_len + values_len) as u32;
        let offsets: Vec<u8> = chunks
            .iter()
            .flat_map(|c| {
                let o = at;
                at += c.len() as u32;
                o.to_le_bytes()
            })
            .collect();
        for e in &mut entries {
            if e.0 == offsets_tag {
                e.1.2 = offsets.clone();
            }
        }
        let mut out = b"II*\0\x08\0\0\0".to_vec();
        out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        let mut values = Vec::new();
        for (tag, (ty, count, bytes)) in &entries {
            out.extend_from_slice(&tag.to_le_bytes());
            out.extend_from_slice(&ty.to_le_bytes());
            out.extend_from_slice(&count.to_le_bytes());
            if bytes.len() <= 4 {
                let mut inline = bytes.clone();
                inline.resize(4, 0);
                out.extend_from_slice(&inline);
            } else {
                out.extend_from_slice(&((8 + ifd_len + values.len()) as u32).to_le_bytes());
                values.extend_from_slice(bytes);
            }
        }
        out.extend_from_slice(&[0; 4]);
        out.extend_from_slice(&values);
        for c in &chunks {
            out.extend_from_slice(c);
        }
        out
    }

    #[test]
    fn geotiff_tiles_and_strips_read_the_same_grid() {
        let d = dir();
        let (w, h) = (40u32, 24u32);
        let data: Vec<f32> = (0..w * h).map(|i| (i % w) as f32 + 0.25 * (i / w) as f32).collect();
        let strips = read_geotiff(&save(&d, "s.tif", &raw_tiff(w, h, None, &data))).unwrap();
        let tiles = read_geotiff(&save(&d, "t.tif", &raw_tiff(w, h, Some(16), &data))).unwrap();
        assert_eq!(strips, tiles);
        assert_eq!((tiles.cols, tiles.rows), (40, 24));
        assert_eq!(tiles.height(39, 23), Some(39.0 + 0.25 * 23.0)); // in a partial edge tile
        assert_eq!(tiles.height(17, 5), Some(17.0 + 1.25));
        assert_eq!(tiles.position(0, 0), (1001.0, 4999.75));
    }

    #[test]
    fn geotiff_with_tags_but_cut_image_data_is_a_truncation_error() {
        let d = dir();
        let data: Vec<f32> = (0..32 * 32).map(|i| i as f32).collect();
        let path = d.path().join("cut.tif");
        for tile in [None, Some(16)] {
            let full = raw_tiff(32, 32, tile, &data);
            assert!(read_geotiff(&save(&d, "ok.tif", &full)).is_ok());
            let data_start = full.len() - 32 * 32 * 4;
            for len in (data_start..full.len()).step_by(61).chain([full.len() / 2, full.len() - 1])
            {
                std::fs::write(&path, &full[..len]).unwrap();
                let m = format_error(&path, read_geotiff(&path));
                assert!(m.contains("truncated"), "{tile:?} cut at {len}: {m}");
            }
        }
    }
}
