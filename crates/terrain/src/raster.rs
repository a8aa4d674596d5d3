//! Raster DEMs read into a [`Grid`]: ESRI ASCII grids and 16-bit PNG heightmaps, and the
//! limits every raster reader shares (GeoTIFF is in [`crate::geotiff`], re-exported here).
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

pub use crate::geotiff::read_geotiff;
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

pub(crate) fn io_error(path: &Path, source: io::Error) -> TerrainError {
    TerrainError::Io { path: path.to_owned(), source }
}

pub(crate) fn grid_error(path: &Path, message: String) -> TerrainError {
    TerrainError::format(path, format!("not a usable height grid: {message}"))
}

/// Whether `cols` x `rows` samples are within [`MAX_SAMPLES`].
pub(crate) fn check_size(path: &Path, cols: usize, rows: usize) -> Result<usize, TerrainError> {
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
pub(crate) fn same_text_value(v: f64, nodata: f64) -> bool {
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the readers' positions and heights are exact")]

    use std::path::PathBuf;

    use super::*;
    use crate::test_support::{dir, format_error};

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
}
