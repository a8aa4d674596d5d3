//! GeoTIFF DEMs read into a [`Grid`].

use std::fs::File;
use std::io::{self, BufReader};
use std::path::Path;

use tiff::decoder::ifd::Value;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

use crate::geographic::GeoExtent;
use crate::grid::{Extent, Grid, GridError, TerrainError, sample_range};
use crate::reader::{MAX_SAMPLES, check_size, grid_error, io_error, same_text_value};
use crate::{Dem, DemWindow, Terrain};

/// GeoKey id of GTModelTypeGeoKey.
const GT_MODEL_TYPE_GEO_KEY: u16 = 1024;
/// GeoKey id of GTRasterTypeGeoKey.
const GT_RASTER_TYPE_GEO_KEY: u16 = 1025;
/// GeoKey id of GeographicTypeGeoKey (the geographic coordinate system's EPSG code).
const GEOGRAPHIC_TYPE_GEO_KEY: u16 = 2048;
/// GeoKey id of GeogLinearUnitsGeoKey (the unit of the ellipsoid's axes).
const GEOG_LINEAR_UNITS_GEO_KEY: u16 = 2052;
/// GeoKey id of GeogAngularUnitsGeoKey (the unit of longitude and latitude).
const GEOG_ANGULAR_UNITS_GEO_KEY: u16 = 2054;
/// GeoKey id of GeogEllipsoidGeoKey (the ellipsoid's EPSG code).
const GEOG_ELLIPSOID_GEO_KEY: u16 = 2056;
/// GeoKey id of GeogSemiMajorAxisGeoKey (a DOUBLE in GeoDoubleParams).
const GEOG_SEMI_MAJOR_AXIS_GEO_KEY: u16 = 2057;
/// The tag of the GeoKeys' DOUBLE values.
const GEO_DOUBLE_PARAMS: u16 = 34736;
/// GDAL's metadata tag: XML with, among others, each band's scale and offset.
const GDAL_METADATA: u16 = 42112;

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

/// Geo-referencing of a north-up raster: the position of sample (0, 0) and the spacing, in
/// projected metres, or for a geographic raster in degrees of longitude and latitude.
struct GeoRef {
    origin: (f64, f64),
    spacing: (f64, f64),
    /// For a geographic raster (GTModelTypeGeoKey = 2), the body's radius in metres, or why
    /// the file does not give it.
    geographic: Option<Result<f64, TerrainError>>,
}

/// Reads a single-band GeoTIFF DEM.
///
/// The band may hold 32 or 64-bit floats, or 8, 16, 32 or 64-bit signed or unsigned integers,
/// in strips or tiles, uncompressed or compressed with LZW, Deflate, PackBits or ZSTD (with or
/// without predictors). Other compressions (LERC, LZMA, WebP, JPEG, JPEG 2000) are refused by
/// name with the `gdal_translate -co COMPRESS=DEFLATE` line that converts the file. Heights
/// are the sample values times band 1's SCALE plus its OFFSET from GDAL's metadata tag
/// (GDAL_METADATA, 42112; 1 and 0 when absent), in metres: the z scale of ModelPixelScaleTag
/// is ignored, as GDAL does.
///
/// Geo-referencing comes from ModelPixelScaleTag plus a single ModelTiepointTag, or else from
/// ModelTransformationTag (north-up only: rotated or sheared rasters are rejected). The
/// GTRasterTypeGeoKey of the GeoKeyDirectoryTag says what the tie point refers to: PixelIsArea
/// (1, the default when absent) ties the corner of a pixel, so sample (column c, row r) stands at
/// x = X + (c - i + 0.5) sx, y = Y - (r - j + 0.5) sy, at the pixel centre; PixelIsPoint (2)
/// ties the sample itself, without the half pixel. A file without geo-referencing tags is an
/// error rather than silently placed at the origin. The projection is not interpreted, but a
/// GTModelTypeGeoKey other than 1 (projected) is refused here: a geographic DEM (2, longitude
/// and latitude in degrees) would otherwise be read as if degrees were metres; it is read by
/// [`read_dem_window`] (and [`crate::Dem::open`]).
///
/// Samples whose raw value equals the GDAL_NODATA tag's value are holes: exactly for integer samples, within
/// 1e-6 relative for floats (the text "-3.4028227e+38" is not exactly the float32 value it
/// stands for). NaN samples are holes too.
///
/// # Errors
/// [`TerrainError::Io`] when the file cannot be opened or read; [`TerrainError::Format`] when it
/// is not a TIFF, is truncated or corrupt, uses a compression or layout the decoder does not
/// read, has more than one sample per pixel, has no or bad geo-referencing, is rotated, or holds
/// an infinite sample that is not no-data.
pub fn read_geotiff(path: &Path) -> Result<Grid, TerrainError> {
    read_geotiff_window(path, None)
}

/// Reads the part of a GeoTIFF DEM under `window` (the whole file when `None`), decoding only
/// the tiles or strips that hold its samples: the grid holds the samples covering the window
/// and one more on each side, clamped to the file, with their own positions. The size limit
/// applies to that part, not to the file.
///
/// # Errors
/// As [`read_geotiff`], and a [`TerrainError::Format`] giving the DEM's extent when the window
/// misses the DEM.
pub fn read_geotiff_window(path: &Path, window: Option<&Extent>) -> Result<Grid, TerrainError> {
    let (grid, _) = read_window(path, |geographic, _| match geographic {
        None => Ok(window.copied()),
        Some(_) => Err(refuse_geographic(path)),
    })?;
    Ok(grid)
}

/// Reads a GeoTIFF DEM in projected metres or, with GTModelTypeGeoKey = 2, in longitude and
/// latitude degrees, of it only the part under `window` (the whole file when `None`): its
/// [`DemWindow::projected`] for a projected DEM, its [`DemWindow::geographic`] of the body's
/// radius for a geographic one.
///
/// The body's radius of a geographic DEM is GeogSemiMajorAxisGeoKey (2057, in the unit of
/// GeogLinearUnitsGeoKey, 2052: metres or kilometres), or the semi-major axis of a known
/// GeogEllipsoidGeoKey (2056: 7030 WGS 84, 7019 GRS 1980, 7043 WGS 72, 7035 the sphere of
/// 6 371 000 m) or GeographicTypeGeoKey (2048: 4326, 4269, 4258, 4322). Angles must be in
/// degrees (GeogAngularUnitsGeoKey, 2054, absent, 9102 or 9122).
///
/// # Errors
/// As [`read_geotiff_window`], and for a geographic DEM a [`TerrainError::Format`] naming the
/// key when the radius or the angular unit is missing or not usable.
pub fn read_dem_window(path: &Path, window: Option<&DemWindow>) -> Result<Dem, TerrainError> {
    let (grid, radius_m) = read_window(path, |geographic, dem| {
        Ok(match (geographic, window) {
            (_, None) => None,
            (None, Some(w)) => Some(w.projected),
            (Some(r), Some(w)) => {
                Some((w.geographic)(r, &GeoExtent::of_grid(dem)).as_grid_extent())
            }
        })
    })?;
    Ok(match radius_m {
        None => Dem::Projected(Terrain::Grid(grid)),
        Some(r) => Dem::Geographic(crate::geographic::dem(path, grid, r)?),
    })
}

/// The refusal of a geographic GeoTIFF where projected metres are needed.
fn refuse_geographic(path: &Path) -> TerrainError {
    TerrainError::format(
        path,
        "GeoKeyDirectory (34735): GTModelTypeGeoKey (1024) is 2 (geographic: longitude and \
         latitude in degrees), not metres, where this reader needs projected metres: \
         `saltus plan`, `saltus run`, `saltus slice` and `saltus batch` read geographic DEMs \
         (in a local east-north-up frame); elsewhere reproject it to a local projection first, \
         e.g. `gdalwarp -t_srs \"+proj=eqc +lat_ts=<latitude> +lon_0=<longitude> \
         +R=<body radius in m>\" in.tif out.tif` (3396190 m for Mars)",
    )
}

/// Reads the part of a GeoTIFF under the window `window` gives for the file's model (`None`
/// for projected metres, the body's radius in metres for a geographic DEM), and that radius.
fn read_window(
    path: &Path,
    window: impl FnOnce(Option<f64>, &Extent) -> Result<Option<Extent>, TerrainError>,
) -> Result<(Grid, Option<f64>), TerrainError> {
    let tiff_error = tiff_error(path);
    let tiff_error = &tiff_error;
    let mut decoder = open(path)?;

    check_sample_format(path, &mut decoder, tiff_error)?;
    let (width, height) = decoder.dimensions().map_err(tiff_error)?;
    let (cols, rows) = (width as usize, height as usize);
    if cols < 2 || rows < 2 {
        return Err(grid_error(path, GridError::TooSmall { cols, rows }));
    }

    let geo = georeference(path, &mut decoder, tiff_error)?;
    let nodata = nodata_value(path, &mut decoder, tiff_error)?;
    let (z_scale, z_offset) = gdal_scale_and_offset(path, &mut decoder, tiff_error)?;
    let compression = decoder.find_tag_unsigned::<u16>(Tag::Compression).map_err(tiff_error)?;
    check_compression(path, compression)?;
    let radius_m = geo.geographic.transpose()?;
    let placement = (geo.origin, geo.spacing);
    let dem = dem_extent(placement, cols, rows);
    let window = window(radius_m, &dem)?;
    let window = window.as_ref();
    let ranges = window_ranges(path, (cols, rows), placement, window, radius_m)?;
    let (c_range, r_range) = ranges;
    let (wc, wr) = (c_range.1 - c_range.0 + 1, r_range.1 - r_range.0 + 1);
    let z = read_samples(path, &mut decoder, tiff_error, (cols, rows), ranges, &Holes { nodata })?;
    // No-data is a raw value; GDAL's scale and offset then give the height.
    let heights = z.into_iter().map(|v| (!v.is_nan()).then_some(v * z_scale + z_offset));
    let grid =
        Grid::new(wc, wr, geo.origin, geo.spacing, heights).map_err(|m| grid_error(path, m))?;
    Ok((
        if window.is_some() {
            grid.cut_from(dem, geo.origin, (c_range.0, r_range.0))
        } else {
            grid
        },
        radius_m,
    ))
}

/// Where a raster stands: the (x, y) of sample (column 0, row 0) and the column and row
/// spacing (y decreasing by the row spacing from one row to the next).
type Placement = ((f64, f64), (f64, f64));

/// The (first, last) columns and the (first, last) rows of a part of a raster.
type SampleRanges = ((usize, usize), (usize, usize));

/// The extent of the samples of a `cols` x `rows` raster placed by (origin, spacing).
fn dem_extent((origin, spacing): Placement, cols: usize, rows: usize) -> Extent {
    Extent {
        x_min_m: origin.0,
        x_max_m: origin.0 + (cols - 1) as f64 * spacing.0,
        y_min_m: origin.1 - (rows - 1) as f64 * spacing.1,
        y_max_m: origin.1,
    }
}

/// Checks that the TIFF holds one band of 8, 16, 32 or 64-bit greyscale samples, black at zero.
fn check_sample_format(
    path: &Path,
    decoder: &mut Decoder<BufReader<File>>,
    tiff_error: &impl Fn(tiff::TiffError) -> TerrainError,
) -> Result<(), TerrainError> {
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
    Ok(())
}

/// The raw no-data value of the GDAL_NODATA tag, if any.
fn nodata_value(
    path: &Path,
    decoder: &mut Decoder<BufReader<File>>,
    tiff_error: &impl Fn(tiff::TiffError) -> TerrainError,
) -> Result<Option<f64>, TerrainError> {
    match decoder.find_tag(Tag::GdalNodata).map_err(tiff_error)? {
        None => Ok(None),
        Some(Value::Ascii(s)) => {
            let text = s.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            Ok(Some(text.parse::<f64>().map_err(|_| {
                TerrainError::format(
                    path,
                    format!("the GDAL_NODATA tag (42113) is '{text}'; expected a number"),
                )
            })?))
        }
        Some(_) => Err(TerrainError::format(
            path,
            "the GDAL_NODATA tag (42113) is not text; expected an ASCII number",
        )),
    }
}

/// The (scale, offset) from raw values to heights in GDAL's metadata; (1, 0) without it.
fn gdal_scale_and_offset(
    path: &Path,
    decoder: &mut Decoder<BufReader<File>>,
    tiff_error: &impl Fn(tiff::TiffError) -> TerrainError,
) -> Result<(f64, f64), TerrainError> {
    match decoder.find_tag(Tag::Unknown(GDAL_METADATA)).map_err(tiff_error)? {
        None => Ok((1.0, 0.0)),
        Some(Value::Ascii(xml)) => gdal_scale_offset(path, &xml),
        Some(_) => Err(TerrainError::format(
            path,
            "the GDAL_METADATA tag (42112) is not text; expected GDAL's XML metadata",
        )),
    }
}

/// The (column, row) ranges of the samples of a `cols` x `rows` raster that hold the window
/// (all of them without one), checked against the size limit.
fn window_ranges(
    path: &Path,
    (cols, rows): (usize, usize),
    placement: Placement,
    window: Option<&Extent>,
    radius_m: Option<f64>,
) -> Result<SampleRanges, TerrainError> {
    let describe = |e: &Extent| match radius_m {
        None => e.to_string(),
        Some(_) => GeoExtent::of_grid(e).to_string(),
    };
    let (origin, spacing) = placement;
    let (c_range, r_range) = match window {
        None => ((0, cols - 1), (0, rows - 1)),
        Some(w) => sample_range(cols, rows, origin, spacing, w).ok_or_else(|| {
            TerrainError::format(
                path,
                format!(
                    "the mission's corridor ({}) is outside the DEM ({})",
                    describe(w),
                    describe(&dem_extent(placement, cols, rows))
                ),
            )
        })?,
    };
    let (wc, wr) = (c_range.1 - c_range.0 + 1, r_range.1 - r_range.0 + 1);
    if let Err(e) = check_size(path, wc, wr) {
        return Err(match window {
            None => e,
            Some(w) => TerrainError::format(
                path,
                format!(
                    "the mission's corridor ({}) covers {wc} x {wr} samples of the DEM ({}); \
                     at most {MAX_SAMPLES} samples are read: is the start or the goal outside \
                     the DEM?",
                    describe(w),
                    describe(&dem_extent(placement, cols, rows))
                ),
            ),
        });
    }
    Ok((c_range, r_range))
}

/// The raw samples (NaN for holes) of the (column, row) ranges of a `cols` x `rows` raster, row
/// by row: only the tiles or strips that hold one are read and decoded.
fn read_samples(
    path: &Path,
    decoder: &mut Decoder<BufReader<File>>,
    tiff_error: &impl Fn(tiff::TiffError) -> TerrainError,
    (cols, rows): (usize, usize),
    (c_range, r_range): SampleRanges,
    hole: &Holes,
) -> Result<Vec<f64>, TerrainError> {
    let (wc, wr) = (c_range.1 - c_range.0 + 1, r_range.1 - r_range.0 + 1);
    let (cw, ch) = decoder.chunk_dimensions();
    let (cw, ch) = (cw as usize, ch as usize);
    if cw == 0 || ch == 0 {
        return Err(TerrainError::format(path, "the TIFF's tiles or strips are empty"));
    }
    let across = cols.div_ceil(cw);
    let mut z = vec![f64::NAN; wc * wr];
    for ty in r_range.0 / ch..=r_range.1 / ch {
        for tx in c_range.0 / cw..=c_range.1 / cw {
            let index = u32::try_from(ty * across + tx)
                .map_err(|_| TerrainError::format(path, "the TIFF has too many tiles"))?;
            let chunk = chunk_values(decoder.read_chunk(index).map_err(tiff_error)?, hole);
            let (data_w, data_h) = (cw.min(cols - tx * cw), ch.min(rows - ty * ch));
            let stride = if chunk.len() == data_w * data_h {
                data_w
            } else if chunk.len() == cw * ch {
                cw
            } else {
                return Err(TerrainError::format(
                    path,
                    format!(
                        "the TIFF decoder returned {} samples for chunk {index}; expected \
                         {data_w} x {data_h}",
                        chunk.len()
                    ),
                ));
            };
            for r in (ty * ch).max(r_range.0)..=(ty * ch + data_h - 1).min(r_range.1) {
                let c_lo = (tx * cw).max(c_range.0);
                let c_hi = (tx * cw + data_w - 1).min(c_range.1);
                let from = (r - ty * ch) * stride + (c_lo - tx * cw);
                let to = (r - r_range.0) * wc + (c_lo - c_range.0);
                z[to..=to + (c_hi - c_lo)].copy_from_slice(&chunk[from..=from + (c_hi - c_lo)]);
            }
        }
    }
    Ok(z)
}

/// What a TIFF error says about `path`.
fn tiff_error(path: &Path) -> impl Fn(tiff::TiffError) -> TerrainError + '_ {
    move |e| match e {
        tiff::TiffError::IoError(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
            TerrainError::format(path, "the TIFF file ends early (truncated)")
        }
        tiff::TiffError::IoError(e) => io_error(path, e),
        e => TerrainError::format(path, format!("not a readable TIFF: {e}")),
    }
}

/// The TIFF decoder of `path`, its buffers limited to [`MAX_SAMPLES`] f64 samples.
fn open(path: &Path) -> Result<Decoder<BufReader<File>>, TerrainError> {
    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let mut limits = Limits::default();
    limits.decoding_buffer_size = MAX_SAMPLES * 8;
    Ok(Decoder::new(BufReader::new(file)).map_err(tiff_error(path))?.with_limits(limits))
}

/// The size and geo-referencing of a GeoTIFF DEM, from its header alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoTiffHeader {
    /// Columns of the whole raster.
    pub cols: usize,
    /// Rows of the whole raster.
    pub rows: usize,
    /// World (x, y) of sample (column 0, row 0), m: what [`crate::Dem::open`] gives its grid.
    pub origin_m: (f64, f64),
    /// Column and row spacing, m (y decreases by the row spacing from one row to the next).
    pub spacing_m: (f64, f64),
    /// For a geographic raster (GTModelTypeGeoKey = 2, whose `origin_m` and `spacing_m` are
    /// then longitude and latitude degrees), the body's radius, m; `None` for projected metres.
    pub radius_m: Option<f64>,
}

impl GeoTiffHeader {
    /// The samples of the whole raster (`cols * rows`, saturating).
    #[must_use]
    pub fn samples(&self) -> usize {
        self.cols.saturating_mul(self.rows)
    }

    /// The extent of the whole raster's samples: what [`Grid::extent`] of [`crate::Dem::open`]'s
    /// grid is, computed the same way.
    #[must_use]
    pub fn extent(&self) -> Extent {
        let ((x0, y0), (dx, dy)) = (self.origin_m, self.spacing_m);
        Extent {
            x_min_m: x0,
            x_max_m: x0 + (self.cols - 1) as f64 * dx,
            y_min_m: y0 - (self.rows - 1) as f64 * dy,
            y_max_m: y0,
        }
    }
}

/// The size and geo-referencing of the GeoTIFF DEM at `path`, read from its header (the IFD
/// and its geo tags) without decoding a sample and without the size limit: how a caller learns
/// the extent of a DEM too large to read whole. The samples' type, layout and compression are
/// not checked here; [`crate::Dem::open`] checks them when it reads.
///
/// # Errors
/// [`TerrainError::Io`] when the file cannot be opened or read; [`TerrainError::Format`] when it
/// is not a TIFF, is smaller than 2 x 2 samples, or has no or bad geo-referencing (for a
/// geographic raster, no body radius).
pub fn read_geotiff_header(path: &Path) -> Result<GeoTiffHeader, TerrainError> {
    let mut decoder = open(path)?;
    let (width, height) = decoder.dimensions().map_err(tiff_error(path))?;
    let (cols, rows) = (width as usize, height as usize);
    if cols < 2 || rows < 2 {
        return Err(grid_error(path, GridError::TooSmall { cols, rows }));
    }
    let geo = georeference(path, &mut decoder, tiff_error(path))?;
    let radius_m = geo.geographic.transpose()?;
    Ok(GeoTiffHeader { cols, rows, origin_m: geo.origin, spacing_m: geo.spacing, radius_m })
}

/// Which raw samples are holes: NaN, and the GDAL_NODATA value.
struct Holes {
    nodata: Option<f64>,
}

/// The raw samples of a decoded chunk as f64, NaN for holes.
fn chunk_values(data: DecodingResult, hole: &Holes) -> Vec<f64> {
    let float = |z: f64| {
        if z.is_nan() || hole.nodata.is_some_and(|nd| float_nodata(z, nd)) { f64::NAN } else { z }
    };
    let int = |z: f64| {
        if hole.nodata.is_some_and(|nd| same_text_value(z, nd)) { f64::NAN } else { z }
    };
    #[expect(clippy::cast_precision_loss, reason = "64-bit integer heights, as GDAL reads them")]
    match data {
        DecodingResult::F32(v) => v.into_iter().map(|s| float(f64::from(s))).collect(),
        DecodingResult::F64(v) => v.into_iter().map(float).collect(),
        DecodingResult::F16(v) => v.into_iter().map(|s| float(f64::from(s))).collect(),
        DecodingResult::U8(v) => v.into_iter().map(|s| int(f64::from(s))).collect(),
        DecodingResult::I8(v) => v.into_iter().map(|s| int(f64::from(s))).collect(),
        DecodingResult::U16(v) => v.into_iter().map(|s| int(f64::from(s))).collect(),
        DecodingResult::I16(v) => v.into_iter().map(|s| int(f64::from(s))).collect(),
        DecodingResult::U32(v) => v.into_iter().map(|s| int(f64::from(s))).collect(),
        DecodingResult::I32(v) => v.into_iter().map(|s| int(f64::from(s))).collect(),
        DecodingResult::U64(v) => v.into_iter().map(|s| int(s as f64)).collect(),
        DecodingResult::I64(v) => v.into_iter().map(|s| int(s as f64)).collect(),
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
    let doubles = tag(Tag::Unknown(GEO_DOUBLE_PARAMS), "GeoDoubleParams (34736)")?;
    let keys = match decoder.find_tag(Tag::GeoKeyDirectoryTag).map_err(&tiff_error)? {
        None => None,
        Some(v) => Some(v.into_u16_vec().map_err(|_| {
            TerrainError::format(
                path,
                "the GeoKeyDirectory tag (34735) does not hold SHORT values; expected 16-bit keys",
            )
        })?),
    };
    let geographic = match keys.as_deref() {
        Some(k) if model_type(path, k)? => Some(body_radius(path, k, doubles.as_deref())),
        _ => None,
    };
    let point = pixel_is_point(path, keys.as_deref())?;
    let half = if point { 0.0 } else { 0.5 };
    let bad = |m: String| TerrainError::format(path, m);

    // Tie point plus pixel scale.
    if let (Some(scale), Some(tie)) = (&scale, &tiepoints) {
        let (origin, spacing) = tiepoint_placement(path, scale, tie, half)?;
        return Ok(GeoRef { origin, spacing, geographic });
    }

    // Affine transformation.
    if let Some(m) = &transform {
        let (origin, spacing) = transform_placement(path, m, half)?;
        return Ok(GeoRef { origin, spacing, geographic });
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

/// The (origin, spacing) of a raster from its tie point and pixel scale; `half` is the offset of
/// sample centres from the tie point's pixel corner (0.5 for PixelIsArea, 0 for PixelIsPoint).
fn tiepoint_placement(
    path: &Path,
    scale: &[f64],
    tie: &[f64],
    half: f64,
) -> Result<Placement, TerrainError> {
    let bad = |m: String| TerrainError::format(path, m);
    let &[sx, sy, ..] = scale else {
        return Err(bad(format!(
            "ModelPixelScale (33550) has {} values; expected 3 (sx, sy, sz)",
            scale.len()
        )));
    };
    if tie.len() != 6 {
        return Err(bad(if tie.len() > 6 && tie.len().is_multiple_of(6) {
            format!(
                "ModelTiepoint (33922) holds {} tie points (ground control points); expected \
                 one tie point with ModelPixelScale",
                tie.len() / 6
            )
        } else {
            format!("ModelTiepoint (33922) has {} values; expected 6 (i, j, k, X, Y, Z)", tie.len())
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
    Ok(((x + (half - i) * sx, y - (half - j) * sy), (sx, sy)))
}

/// The (origin, spacing) of a raster from its model transformation, a north-up scale and
/// translation; `half` as in [`tiepoint_placement`].
fn transform_placement(path: &Path, m: &[f64], half: f64) -> Result<Placement, TerrainError> {
    let bad = |m: String| TerrainError::format(path, m);
    let &[a, b, _, d, e, f, _, h, ..] = m else {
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
    Ok(((d + half * sx, h - half * sy), (sx, sy)))
}

/// A format error of `path`'s GeoKeyDirectory saying `m`.
fn key_error(path: &Path, m: String) -> TerrainError {
    TerrainError::format(path, format!("GeoKeyDirectory (34735): {m}"))
}

/// The entry (location, count, value) of GeoKey `id` in a GeoKeyDirectory, `None` when absent.
fn geo_key(path: &Path, dir: &[u16], id: u16) -> Result<Option<[u16; 3]>, TerrainError> {
    let &[_, _, _, count, ..] = dir else {
        return Err(key_error(path, format!("{} values; expected a 4-value header", dir.len())));
    };
    let count = usize::from(count);
    let entries = dir.get(4..).unwrap_or_default();
    if entries.len() < count.saturating_mul(4) {
        return Err(key_error(
            path,
            format!(
                "the header announces {count} keys but only {} values follow; expected 4 per key",
                entries.len()
            ),
        ));
    }
    Ok(entries.chunks_exact(4).take(count).find_map(|key| match *key {
        [key_id, location, n, value] if key_id == id => Some([location, n, value]),
        _ => None,
    }))
}

/// The SHORT value of GeoKey `id` (named `name`) in a GeoKeyDirectory, `None` when absent.
fn short_geo_key(
    path: &Path,
    dir: &[u16],
    id: u16,
    name: &str,
) -> Result<Option<u16>, TerrainError> {
    match geo_key(path, dir, id)? {
        None => Ok(None),
        Some([0, _, value]) => Ok(Some(value)),
        Some([34735, _, value]) => {
            dir.get(usize::from(value)).copied().map(Some).ok_or_else(|| {
                key_error(
                    path,
                    format!("{name} ({id}) points at value {value}, past the directory"),
                )
            })
        }
        Some([other, ..]) => Err(key_error(
            path,
            format!("{name} ({id}) is stored in tag {other}; expected a SHORT value"),
        )),
    }
}

/// The DOUBLE value of GeoKey `id` (named `name`), from GeoDoubleParams, `None` when absent.
fn double_geo_key(
    path: &Path,
    dir: &[u16],
    doubles: Option<&[f64]>,
    id: u16,
    name: &str,
) -> Result<Option<f64>, TerrainError> {
    match geo_key(path, dir, id)? {
        None => Ok(None),
        Some([GEO_DOUBLE_PARAMS, _, value]) => {
            doubles.and_then(|d| d.get(usize::from(value))).copied().map(Some).ok_or_else(|| {
                key_error(
                    path,
                    format!(
                        "{name} ({id}) points at value {value} of GeoDoubleParams (34736), which \
                     the file does not hold"
                    ),
                )
            })
        }
        Some([other, ..]) => Err(key_error(
            path,
            format!(
                "{name} ({id}) is stored in tag {other}; expected a DOUBLE in GeoDoubleParams (34736)"
            ),
        )),
    }
}

/// The semi-major axis, m, of the ellipsoids and geographic coordinate systems known by their
/// EPSG code.
fn known_radius_m(code: u16) -> Option<f64> {
    match code {
        // Ellipsoids WGS 84, GRS 1980, WGS 72, the sphere of 6 371 000 m.
        7030 | 7019 => Some(6_378_137.0),
        7043 => Some(6_378_135.0),
        7035 => Some(6_371_000.0),
        // Coordinate systems WGS 84, NAD83 and ETRS89 (GRS 1980), WGS 72.
        4326 | 4269 | 4258 => Some(6_378_137.0),
        4322 => Some(6_378_135.0),
        _ => None,
    }
}

/// The body's radius of a geographic GeoTIFF, m, from its GeoKeys (see [`read_dem_window`]).
fn body_radius(path: &Path, dir: &[u16], doubles: Option<&[f64]>) -> Result<f64, TerrainError> {
    let bad = |m: String| TerrainError::format(path, format!("GeoKeyDirectory (34735): {m}"));
    let angular = short_geo_key(path, dir, GEOG_ANGULAR_UNITS_GEO_KEY, "GeogAngularUnitsGeoKey")?;
    if let Some(unit) = angular.filter(|u| !matches!(u, 9102 | 9122)) {
        return Err(bad(format!(
            "GeogAngularUnitsGeoKey (2054) is {unit}; expected 9102 (degree): longitude and \
             latitude are read in degrees"
        )));
    }
    let axis = double_geo_key(
        path,
        dir,
        doubles,
        GEOG_SEMI_MAJOR_AXIS_GEO_KEY,
        "GeogSemiMajorAxisGeoKey",
    )?;
    if let Some(a) = axis {
        let unit = short_geo_key(path, dir, GEOG_LINEAR_UNITS_GEO_KEY, "GeogLinearUnitsGeoKey")?;
        let factor = match unit {
            None | Some(9001) => 1.0,
            Some(9036) => 1000.0,
            Some(other) => {
                return Err(bad(format!(
                    "GeogLinearUnitsGeoKey (2052) is {other}; expected 9001 (metre) or 9036 \
                     (kilometre) for GeogSemiMajorAxisGeoKey (2057)"
                )));
            }
        };
        let radius = a * factor;
        if !(radius.is_finite() && radius > 0.0) {
            return Err(bad(format!(
                "GeogSemiMajorAxisGeoKey (2057) is {a}; expected the body's radius > 0"
            )));
        }
        return Ok(radius);
    }
    let ellipsoid = short_geo_key(path, dir, GEOG_ELLIPSOID_GEO_KEY, "GeogEllipsoidGeoKey")?;
    let system = short_geo_key(path, dir, GEOGRAPHIC_TYPE_GEO_KEY, "GeographicTypeGeoKey")?;
    if let Some(r) = ellipsoid.or(system).and_then(known_radius_m) {
        return Ok(r);
    }
    let named = |key: &str, code: Option<u16>| {
        code.map_or_else(String::new, |c| format!(", {key} is {c}, which saltus does not know"))
    };
    Err(bad(format!(
        "the DEM is geographic (GTModelTypeGeoKey 2) but gives no body radius: \
         GeogSemiMajorAxisGeoKey (2057) is missing{}{}; expected GeogSemiMajorAxisGeoKey in \
         metres (GDAL writes it, e.g. 3396190 for Mars), or GeogEllipsoidGeoKey (2056) 7030, \
         7019, 7043 or 7035, or GeographicTypeGeoKey (2048) 4326, 4269, 4258 or 4322",
        named("GeogEllipsoidGeoKey (2056)", ellipsoid),
        named("GeographicTypeGeoKey (2048)", system)
    )))
}

/// Whether GTRasterTypeGeoKey says PixelIsPoint (`true`) or PixelIsArea (`false`, the default).
fn pixel_is_point(path: &Path, keys: Option<&[u16]>) -> Result<bool, TerrainError> {
    let Some(dir) = keys else { return Ok(false) };
    match short_geo_key(path, dir, GT_RASTER_TYPE_GEO_KEY, "GTRasterTypeGeoKey")? {
        None | Some(1) => Ok(false),
        Some(2) => Ok(true),
        Some(raster_type) => Err(TerrainError::format(
            path,
            format!(
                "GeoKeyDirectory (34735): GTRasterTypeGeoKey (1025) is {raster_type}; expected 1 \
                 (PixelIsArea) or 2 (PixelIsPoint)"
            ),
        )),
    }
}

/// Whether GTModelTypeGeoKey says the coordinates are geographic (`true`: longitude and
/// latitude) or projected (`false`, also when absent); geocentric and other models are refused.
fn model_type(path: &Path, dir: &[u16]) -> Result<bool, TerrainError> {
    match short_geo_key(path, dir, GT_MODEL_TYPE_GEO_KEY, "GTModelTypeGeoKey")? {
        None | Some(1) => Ok(false),
        Some(2) => Ok(true),
        Some(3) => Err(TerrainError::format(
            path,
            "GeoKeyDirectory (34735): GTModelTypeGeoKey (1024) is 3 (geocentric: x, y, z from \
             the body's centre), not metres on a map or degrees; reproject it to a local \
             projection first, e.g. `gdalwarp -t_srs \"+proj=eqc +lat_ts=<latitude> \
             +lon_0=<longitude> +R=<body radius in m>\" in.tif out.tif` (3396190 m for Mars)",
        )),
        Some(other) => Err(TerrainError::format(
            path,
            format!(
                "GeoKeyDirectory (34735): GTModelTypeGeoKey (1024) is {other}; expected 1 \
                 (projected) or 2 (geographic)"
            ),
        )),
    }
}

/// Refuses compressions the decoder does not read, by name, before any image data is read.
fn check_compression(path: &Path, compression: Option<u16>) -> Result<(), TerrainError> {
    let convert = "convert it with `gdal_translate -co COMPRESS=DEFLATE in.tif out.tif`";
    let name = match compression.unwrap_or(1) {
        // None, LZW, Deflate (both codes), PackBits and ZSTD: read.
        1 | 5 | 8 | 32946 | 32773 | 50000 => return Ok(()),
        34887 => "LERC (34887, Esri's limited error raster compression)",
        34925 => "LZMA (34925)",
        50001 => "WebP (50001)",
        6 | 7 => "JPEG (lossy, for images rather than heights)",
        34712 => "JPEG 2000 (34712)",
        2..=4 => "CCITT fax (for 1-bit images)",
        _ => "",
    };
    let name = if name.is_empty() {
        format!("code {}", compression.unwrap_or(1))
    } else {
        name.to_owned()
    };
    Err(TerrainError::format(
        path,
        format!("the TIFF's compression is {name}, which saltus does not read; {convert}"),
    ))
}

/// The scale and offset of band 1 from GDAL's metadata tag: `<Item name="SCALE" sample="0"
/// role="scale">0.5</Item>` and `<Item name="OFFSET" sample="0" role="offset">-100</Item>`.
fn gdal_scale_offset(path: &Path, xml: &str) -> Result<(f64, f64), TerrainError> {
    let (mut scale, mut offset) = (None, None);
    let mut rest = xml;
    while let Some(start) = rest.find("<Item") {
        rest = &rest[start + 5..];
        let Some(close) = rest.find('>') else { break };
        let (attrs, after) = (&rest[..close], &rest[close + 1..]);
        let Some(end) = after.find("</Item>") else { break };
        let text = after[..end].trim();
        rest = &after[end..];
        let attr = |name: &str| -> Option<&str> {
            let at = attrs.find(&format!("{name}=\""))? + name.len() + 2;
            attrs[at..].split('"').next()
        };
        let item = attr("name").unwrap_or_default().to_ascii_uppercase();
        if !matches!(item.as_str(), "SCALE" | "OFFSET") {
            continue;
        }
        // Band-level items carry the band (sample, from 0); dataset-level ones do not.
        match attr("sample") {
            Some("0") => {}
            Some(other) => {
                return Err(TerrainError::format(
                    path,
                    format!(
                        "GDAL_METADATA (42112) gives {item} for band sample=\"{other}\" of a \
                         single-band TIFF; expected sample=\"0\""
                    ),
                ));
            }
            None => continue,
        }
        let v = text.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
            TerrainError::format(
                path,
                format!("GDAL_METADATA (42112) item {item} is '{text}'; expected a number"),
            )
        })?;
        let slot = if item == "SCALE" { &mut scale } else { &mut offset };
        if slot.replace(v).is_some() {
            return Err(TerrainError::format(
                path,
                format!("GDAL_METADATA (42112) gives {item} of band 1 twice"),
            ));
        }
    }
    let scale = scale.unwrap_or(1.0);
    if scale == 0.0 {
        return Err(TerrainError::format(
            path,
            "GDAL_METADATA (42112) item SCALE is 0; expected a non-zero scale",
        ));
    }
    Ok((scale, offset.unwrap_or(0.0)))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the readers' positions and heights are exact")]

    use std::io::Cursor;

    use tiff::encoder::{TiffEncoder, colortype};

    use super::*;
    use crate::test_support::{dir, format_error, message, save};

    /// Geo tags of a test GeoTIFF.
    #[derive(Clone, Default)]
    struct Geo<'a> {
        scale: Option<&'a [f64]>,
        tiepoint: Option<&'a [f64]>,
        transform: Option<&'a [f64]>,
        keys: Option<&'a [u16]>,
        nodata: Option<&'a str>,
        metadata: Option<&'a str>,
        doubles: Option<&'a [f64]>,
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
            let doubles = [
                (Tag::ModelPixelScaleTag, geo.scale),
                (Tag::ModelTiepointTag, geo.tiepoint),
                (Tag::ModelTransformationTag, geo.transform),
                (Tag::GeoDoubleParamsTag, geo.doubles),
            ];
            for (tag, values) in doubles {
                if let Some(v) = values {
                    e.write_tag(tag, v).unwrap();
                }
            }
            if let Some(k) = geo.keys {
                e.write_tag(Tag::GeoKeyDirectoryTag, k).unwrap();
            }
            for (tag, text) in
                [(Tag::GdalNodata, geo.nodata), (Tag::Unknown(GDAL_METADATA), geo.metadata)]
            {
                if let Some(t) = text {
                    e.write_tag(tag, t).unwrap();
                }
            }
            image.write_data(data).unwrap();
        }
        out.into_inner()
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

    use saltus_testkit::TiffField as Field;

    /// A little-endian float32 TIFF written by hand with its directory first (so a cut file
    /// keeps its tags but loses image data), in strips of one row or in `tile` x `tile` tiles.
    fn raw_tiff(w: u32, h: u32, tile: Option<u32>, data: &[f32]) -> Vec<u8> {
        raw_tiff_compressed(w, h, tile, data, 1, &[])
    }

    /// [`raw_tiff`] with the Compression tag `compression` (its chunks compressed when it is
    /// ZSTD, 50000) and `extra` tags.
    fn raw_tiff_compressed(
        w: u32,
        h: u32,
        tile: Option<u32>,
        data: &[f32],
        compression: u16,
        extra: &[(u16, Field)],
    ) -> Vec<u8> {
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
                if compression == 50000 {
                    bytes = zstd::bulk::compress(&bytes, 3).unwrap();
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
            (259, short(compression)),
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
        entries.extend(extra.iter().cloned());
        entries.sort_by_key(|e| e.0);
        let mut at = saltus_testkit::tiff_data_offset(&entries);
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
        saltus_testkit::tiff_file(&entries, &chunks.concat())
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
    fn a_windowed_read_gives_the_samples_of_the_whole_file_under_the_window() {
        let d = dir();
        let (w, h) = (40u32, 24u32);
        let data: Vec<f32> = (0..w * h).map(|i| (i % w) as f32 + 0.25 * (i / w) as f32).collect();
        let e = |x_min_m, x_max_m, y_min_m, y_max_m| Extent { x_min_m, x_max_m, y_min_m, y_max_m };
        for (name, tile) in [("s.tif", None), ("t.tif", Some(16))] {
            let path = save(&d, name, &raw_tiff(w, h, tile, &data));
            let whole = read_geotiff(&path).unwrap();
            assert_eq!(read_geotiff_window(&path, None).unwrap(), whole);
            // Samples stand at x = 1001 .. 1079 (2 m), y = 4999.75 .. 4988.25 (0.5 m).
            for win in [
                e(1020.3, 1050.9, 4990.1, 4995.0),   // inside, across tile edges
                e(1001.0, 1001.0, 4999.75, 4999.75), // one corner sample
                e(900.0, 1010.0, 4995.0, 6000.0),    // over the north-west edges
                e(1060.0, 2000.0, 0.0, 4990.0),      // over the south-east edges
                e(0.0, 1e9, -1e9, 1e9),              // the whole file
            ] {
                let part = read_geotiff_window(&path, Some(&win)).unwrap();
                assert_eq!(Some(&part), whole.window(&win).as_ref(), "{name} {win}");
                assert!(part.cols * part.rows < 40 * 24 || win.x_max_m > 1e8, "{name} {win}");
                // Every sample under the window is there, at its own position and height.
                let (x0, y0) = part.position(0, 0);
                let (x1, y1) = part.position(part.cols - 1, part.rows - 1);
                assert!(x0 <= win.x_min_m.max(1001.0) && x1 >= win.x_max_m.min(1079.0), "{win}");
                assert!(y0 >= win.y_max_m.min(4999.75) && y1 <= win.y_min_m.max(4988.25), "{win}");
                for r in 0..part.rows {
                    for c in 0..part.cols {
                        let (x, y) = part.position(c, r);
                        let wc = ((x - 1001.0) / 2.0).round() as usize;
                        let wr = ((4999.75 - y) / 0.5).round() as usize;
                        assert_eq!(part.height(c, r), whole.height(wc, wr));
                        assert_eq!(whole.position(wc, wr), (x, y));
                    }
                }
            }
            // A window knows the DEM it was cut from, for errors about ends outside it.
            let part =
                read_geotiff_window(&path, Some(&e(1020.3, 1050.9, 4990.1, 4995.0))).unwrap();
            assert_eq!(part.dem_extent(), whole.extent());
            assert_ne!(part.extent(), whole.extent());
            let m =
                message(&read_geotiff_window(&path, Some(&e(0.0, 10.0, 0.0, 10.0))).unwrap_err());
            assert!(m.contains("outside the DEM") && m.contains("x from 1001 to 1079 m"), "{m}");
            let nan = e(f64::NAN, 1010.0, 4980.0, 4990.0);
            assert!(read_geotiff_window(&path, Some(&nan)).is_err());
        }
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

    /// GDAL_METADATA as GDAL 3.10 writes it for a band with scale and offset (and a
    /// dataset-level item that must not be taken for the band's).
    fn gdal_metadata(scale: &str, offset: &str) -> String {
        format!(
            "<GDALMetadata>\n  <Item name=\"AREA_OR_POINT\">Area</Item>\n  <Item name=\"SCALE\">9</Item>\n  \
             <Item name=\"OFFSET\" sample=\"0\" role=\"offset\">{offset}</Item>\n  \
             <Item name=\"SCALE\" sample=\"0\" role=\"scale\">{scale}</Item>\n</GDALMetadata>\n"
        )
    }

    #[test]
    fn geotiff_gdal_scale_and_offset_give_the_heights() {
        let d = dir();
        let raw: [i16; 6] = [-32768, 0, 1, -2, 32767, 100];
        let meta = gdal_metadata("0.25", "-4100.5");
        let g = Geo { nodata: Some("-32768"), metadata: Some(&meta), ..geo() };
        let path = save(&d, "i16.tif", &write_tiff::<colortype::GrayI16>(3, 2, &raw, &g));
        let grid = read_geotiff(&path).unwrap();
        // No-data is the raw value; the others are raw * 0.25 - 4100.5.
        let want =
            [None, Some(-4100.5), Some(-4100.25), Some(-4101.0), Some(4091.25), Some(-4075.5)];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(grid.height(k % 3, k / 3), *w, "sample {k}");
        }
        // Offset alone, on floats.
        let meta = "<GDALMetadata><Item name=\"OFFSET\" sample=\"0\" role=\"offset\">10</Item></GDALMetadata>";
        let g = Geo { metadata: Some(meta), ..geo() };
        let path = save(&d, "f.tif", &write_tiff::<colortype::Gray32Float>(3, 2, &F32_3X2, &g));
        assert_eq!(read_geotiff(&path).unwrap().height(1, 1), Some(10.0 - 5.25));
        // Bad items are named.
        for (meta, needle) in [
            (gdal_metadata("x", "0"), "item SCALE is 'x'"),
            (gdal_metadata("0", "0"), "SCALE is 0"),
            (
                gdal_metadata("1", "0").replace("sample=\"0\" role=\"scale\"", "sample=\"1\""),
                "sample=\"1\"",
            ),
        ] {
            let g = Geo { metadata: Some(&meta), ..geo() };
            let path = save(&d, "bad.tif", &write_tiff::<colortype::GrayI16>(3, 2, &raw, &g));
            let m = format_error(&path, read_geotiff(&path));
            assert!(m.contains("GDAL_METADATA (42112)") && m.contains(needle), "{m}");
        }
    }

    /// GeoKeys of a geographic GeoTIFF: GTModelTypeGeoKey = 2, PixelIsArea, a user-defined
    /// GeographicTypeGeoKey (32767) and `more` keys (4 values each).
    fn geographic_keys(more: &[u16]) -> Vec<u16> {
        let mut k = vec![1, 1, 0, 3 + (more.len() / 4) as u16];
        k.extend([1024, 0, 1, 2, 1025, 0, 1, 1, 2048, 0, 1, 32767]);
        k.extend_from_slice(more);
        k
    }

    /// GeogSemiMajorAxisGeoKey at value 0 of GeoDoubleParams.
    const SEMI_MAJOR: [u16; 4] = [2057, 34736, 1, 0];

    #[test]
    fn a_geographic_geotiff_reads_in_degrees_with_the_body_radius() {
        use crate::test_support::mars_samples;
        let d = dir();
        let n = 11;
        let ((lon0, lat0), step, height, data) = mars_samples(n);
        // PixelIsArea: the tie point is the outer corner, half a pixel out.
        let tie = [0.0, 0.0, 0.0, lon0 - step / 2.0, lat0 + step / 2.0, 0.0];
        let scale = [step, step, 0.0];
        let k = geographic_keys(&SEMI_MAJOR);
        let g = Geo {
            scale: Some(&scale),
            tiepoint: Some(&tie),
            keys: Some(&k),
            doubles: Some(&[crate::test_support::MARS_M, 169.894_447_223_6]),
            ..Geo::default()
        };
        let tif = |g: &Geo| write_tiff::<colortype::Gray32Float>(n as u32, n as u32, &data, g);
        let path = save(&d, "geo.tif", &tif(&g));
        let Ok(Dem::Geographic(dem)) = read_dem_window(&path, None) else { panic!() };
        crate::test_support::check_geographic(&dem, (lon0, lat0), step, &height);
        // The projected readers refuse it, naming the key and the commands that read it.
        let m = format_error(&path, read_geotiff(&path));
        assert!(m.contains("GTModelTypeGeoKey (1024) is 2 (geographic"), "{m}");
        assert!(m.contains("saltus plan") && m.contains("gdalwarp -t_srs"), "{m}");
        // A corridor in degrees reads its part; one off the DEM names the extent in degrees.
        let corner = GeoExtent {
            lon_min_deg: lon0,
            lon_max_deg: lon0 + step,
            lat_min_deg: lat0 - step,
            lat_max_deg: lat0,
        };
        let window = |w: GeoExtent| {
            read_dem_window(
                &path,
                Some(&DemWindow {
                    projected: Extent { x_min_m: 0.0, x_max_m: 0.0, y_min_m: 0.0, y_max_m: 0.0 },
                    geographic: &move |r, _| {
                        assert_eq!(r, crate::test_support::MARS_M);
                        w
                    },
                }),
            )
        };
        let Ok(Dem::Geographic(part)) = window(corner) else { panic!() };
        // The corner's 2 x 2 samples and one more on each side (rounding may add one).
        assert!((3..=4).contains(&part.grid.cols) && (3..=4).contains(&part.grid.rows));
        assert_eq!(part.grid.position(0, 0), dem.grid.position(0, 0));
        assert_eq!(part.extent(), dem.extent());
        let away = GeoExtent { lon_min_deg: 10.0, lon_max_deg: 11.0, ..corner };
        let m = message(&window(away).unwrap_err());
        assert!(m.contains("outside the DEM (longitude from 137.4 to"), "{m}");
        assert!(m.contains("latitude from -4.6") && m.contains(" deg)"), "{m}");

        // The radius in kilometres (GeogLinearUnitsGeoKey 9036), or from a known system.
        let k = geographic_keys(&[2052, 0, 1, 9036, 2057, 34736, 1, 0]);
        let km = Geo { keys: Some(&k), doubles: Some(&[3396.19]), ..g.clone() };
        let Ok(Dem::Geographic(dem)) = read_dem_window(&save(&d, "km.tif", &tif(&km)), None) else {
            panic!()
        };
        assert!((dem.radius_m - crate::test_support::MARS_M).abs() < 1e-6);
        let k = [1, 1, 0, 2, 1024, 0, 1, 2, 2048, 0, 1, 4326];
        let wgs = Geo { keys: Some(&k), doubles: None, ..g.clone() };
        let Ok(Dem::Geographic(dem)) = read_dem_window(&save(&d, "w.tif", &tif(&wgs)), None) else {
            panic!()
        };
        assert_eq!(dem.radius_m, 6_378_137.0);
        // No radius, a bad one, or radians: errors naming the key.
        for (more, doubles, want) in [
            (vec![], None, "GeogSemiMajorAxisGeoKey (2057) is missing"),
            (vec![2056, 0, 1, 7777], None, "GeogEllipsoidGeoKey (2056) is 7777"),
            (SEMI_MAJOR.to_vec(), None, "GeogSemiMajorAxisGeoKey (2057) points at value 0"),
            (SEMI_MAJOR.to_vec(), Some(-1.0), "GeogSemiMajorAxisGeoKey (2057) is -1"),
            (vec![2054, 0, 1, 9101], None, "GeogAngularUnitsGeoKey (2054) is 9101"),
            (vec![2052, 0, 1, 9002, 2057, 34736, 1, 0], Some(1.0), "GeogLinearUnitsGeoKey (2052)"),
        ] {
            let k = geographic_keys(&more);
            let one = doubles.map(|v| [v]);
            let bad = Geo { keys: Some(&k), doubles: one.as_ref().map(|v| &v[..]), ..g.clone() };
            let path = save(&d, "bad.tif", &tif(&bad));
            let m = format_error(&path, read_dem_window(&path, None).map(|_| dem.grid.clone()));
            assert!(m.contains(want), "{want}: {m}");
        }
        // Geocentric is refused by every reader.
        let k = [1, 1, 0, 1, 1024, 0, 1, 3];
        let gc = Geo { keys: Some(&k), ..g.clone() };
        let path = save(&d, "gc.tif", &tif(&gc));
        assert!(format_error(&path, read_geotiff(&path)).contains("is 3 (geocentric"));
        let m = format_error(&path, read_dem_window(&path, None).map(|_| dem.grid.clone()));
        assert!(m.contains("is 3 (geocentric"), "{m}");
        // Projected (1) reads.
        let k = [1, 1, 0, 1, 1024, 0, 1, 1];
        let p = Geo { keys: Some(&k), ..g };
        assert!(read_geotiff(&save(&d, "p.tif", &tif(&p))).is_ok());
    }

    #[test]
    fn geotiff_zstd_reads_and_lerc_is_refused_with_the_conversion() {
        let d = dir();
        let (w, h) = (40u32, 24u32);
        let data: Vec<f32> = (0..w * h).map(|i| (i % w) as f32 * 0.5 - (i / w) as f32).collect();
        let plain = read_geotiff(&save(&d, "p.tif", &raw_tiff(w, h, Some(16), &data))).unwrap();
        for tile in [None, Some(16)] {
            let zstd = raw_tiff_compressed(w, h, tile, &data, 50000, &[]);
            let z = read_geotiff(&save(&d, "z.tif", &zstd)).unwrap();
            assert_eq!(z, plain, "ZSTD {tile:?}");
            // A cut ZSTD file fails cleanly.
            for len in (0..zstd.len()).step_by(7) {
                let path = save(&d, "zc.tif", &zstd[..len]);
                format_error(&path, read_geotiff(&path));
            }
        }
        let lerc = raw_tiff_compressed(w, h, None, &data, 34887, &[]);
        let path = save(&d, "lerc.tif", &lerc);
        let m = format_error(&path, read_geotiff(&path));
        assert!(m.contains("LERC (34887"), "{m}");
        assert!(m.contains("gdal_translate -co COMPRESS=DEFLATE in.tif out.tif"), "{m}");
        let path = save(&d, "odd.tif", &raw_tiff_compressed(w, h, None, &data, 60000, &[]));
        assert!(format_error(&path, read_geotiff(&path)).contains("compression is code 60000"));
        // GDAL's metadata in a hand-written file: scale applies there too.
        let meta = gdal_metadata("2", "1");
        let mut text = meta.into_bytes();
        text.push(0);
        let extra = [(GDAL_METADATA, (2u16, text.len() as u32, text))];
        let path = save(&d, "m.tif", &raw_tiff_compressed(w, h, None, &data, 50000, &extra));
        let g = read_geotiff(&path).unwrap();
        assert_eq!(g.height(3, 2), Some(f64::from(data[2 * 40 + 3]) * 2.0 + 1.0));
    }
}
