//! 16-bit (or 8-bit) greyscale PNG heightmaps, which do not describe themselves: the caller
//! gives their scale ([`PngScale`]).

use std::fs::File;
use std::io::{self, BufReader};
use std::path::Path;

use crate::grid::{Grid, TerrainError};
use crate::reader::{check_size, grid_error, io_error};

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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the reader's positions and heights are exact")]

    use super::*;
    use crate::test_support::{dir, format_error};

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
}
