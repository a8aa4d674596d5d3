//! ISIS3 cubes (`.cub`, what the USGS ISIS pipelines produce) read into a [`Grid`].
//!
//! The label at the start of the cube is PVL, parsed by [`crate::odl`]. From
//! `Object = IsisCube`, `Object = Core`: `StartByte` (1-based), `Format` (`BandSequential`, or
//! `Tile` with `TileSamples` and `TileLines`: tiles of that size, row of tiles after row of
//! tiles, the edge tiles padded to full size), `Group = Dimensions` (`Samples`, `Lines`,
//! `Bands` = 1) and `Group = Pixels` (`Type` `Real`, `SignedWord` or `UnsignedByte`,
//! `ByteOrder` `Lsb` or `Msb`, `Base`, `Multiplier`: height = Base + Multiplier * raw). ISIS's
//! special pixel values (null, low and high saturation) are holes.
//!
//! Positions come from `Group = Mapping`: `ProjectionName` `Equirectangular` or
//! `PolarStereographic`, in projected metres, `UpperLeftCornerX`/`UpperLeftCornerY` the outer
//! corner of the first pixel and `PixelResolution` its size in metres, so the first sample's
//! centre is half a pixel in from the corner; `EquatorialRadius` must be there and positive.
//!
//! A `SimpleCylindrical` cube is in longitude and latitude degrees, read by [`read_isis3_dem`]
//! (what [`crate::Dem::open`] uses) as a [`crate::Dem::Geographic`] on the sphere of
//! `EquatorialRadius` R: ISIS projects it to x = R (lon - `CenterLongitude`), y = R lat
//! (radians), so the corner is read back to degrees by those formulas and the pixel size is
//! `PixelResolution` / R (or, without `PixelResolution`, 1 / `Scale` in pixels/degree; with
//! both, they must agree within [`SCALE_AGREEMENT`]).
//! `LongitudeDirection` is `PositiveEast` (when absent too) or `PositiveWest` (then
//! `CenterLongitude` is a west longitude, converted to east; the columns still run eastward),
//! and `LatitudeType`, when given, must be `Planetocentric`. [`read_isis3`], which gives
//! metres, refuses such a cube, naming why.

use std::path::Path;

use crate::grid::{Expected, Grid, TerrainError};
use crate::odl::Block;
use crate::pds3::{
    Ctx, Image, Layout, SampleFormat, SampleKind, east_of_west, find, missed, read_head,
};
use crate::reader::check_size;
use crate::{Dem, DemWindow};

/// Whether raw sample `raw` of pixel type `kind` is one of ISIS's special pixel values.
fn is_special(format: SampleFormat, raw: f64, special_bits: bool) -> bool {
    match (format.kind, format.bytes) {
        // NULL, LRS, LIS, HIS and HRS; the decoder tells them by their bit patterns.
        (SampleKind::Real, _) => special_bits || raw.is_nan(),
        // NULL2 -32768 to HRS2 -32764.
        (SampleKind::Signed, 2) => raw <= -32764.0,
        // NULL1 0 and HRS1 255.
        (SampleKind::Unsigned, 1) => raw <= 0.0 || raw >= 255.0,
        _ => false,
    }
}

/// The text of `block.key`.
fn text<'a>(ctx: &Ctx, block: &'a Block, key: &str) -> Result<&'a str, TerrainError> {
    let (v, line) = ctx.need(block, key)?;
    v.as_str()
        .ok_or_else(|| ctx.value(Some(line), format!("{}.{key}", block.name), v, Expected::Name))
}

/// A length in metres: the number with no unit, or `<meters>`.
fn metres(ctx: &Ctx, block: &Block, key: &str) -> Result<f64, TerrainError> {
    let (v, unit) = ctx.need_number(block, key)?;
    match unit.as_deref().map(str::to_ascii_lowercase).as_deref() {
        None | Some("meters" | "meter" | "m" | "meters/pixel" | "meters/pix" | "m/pixel") => Ok(v),
        Some(other) => Err(ctx.err(format!(
            "{}.{key} has unit <{other}>; expected <meters> (or <meters/pixel>)",
            block.name
        ))),
    }
}

/// Reads an ISIS3 cube DEM.
///
/// # Errors
/// [`TerrainError::Io`] when the file cannot be read; [`TerrainError::Format`] naming the
/// keyword (and its line) that is missing or has a value saltus does not read: a pixel type
/// other than Real, SignedWord and UnsignedByte, several bands, a format other than
/// BandSequential and Tile, a detached label (`^Core`), no Mapping group, a projection other
/// than Equirectangular and PolarStereographic (a SimpleCylindrical cube, in degrees, is read
/// by [`read_isis3_dem`]), or a cube that does not fit in its file.
pub fn read_isis3(path: &Path) -> Result<Grid, TerrainError> {
    let (grid, radius_m) = read(path, None)?;
    match radius_m {
        None => Ok(grid),
        Some(_) => Err(Ctx { path, what: "ISIS3 label" }.err(
            "Mapping.ProjectionName is SimpleCylindrical: the cube is in longitude and \
             latitude degrees, not metres, where this reader needs projected metres: `saltus \
             plan`, `saltus run`, `saltus slice` and `saltus batch` read geographic DEMs (in a \
             local east-north-up frame); elsewhere reproject it (map2map to Equirectangular \
             or PolarStereographic)",
        )),
    }
}

/// Reads an ISIS3 cube DEM in projected metres (as [`read_isis3`]) or, for a
/// `SimpleCylindrical` one, in longitude and latitude degrees with the body's radius
/// (`EquatorialRadius`); with `window`, only the part under its [`DemWindow::projected`]
/// (metres) or [`DemWindow::geographic`] (degrees): of a BandSequential cube only the lines
/// under it are read, and of each only its samples; of a tiled cube only the tiles it
/// touches, and of each only the samples under it (a window of the DEM, the samples of the
/// whole cube at the same positions, bit for bit).
///
/// # Errors
/// As [`read_isis3`], except that simple cylindrical cubes are read; a
/// [`TerrainError::Format`] giving the DEM's extent when the window misses the DEM or holds
/// only holes.
pub fn read_isis3_dem(path: &Path, window: Option<&DemWindow>) -> Result<Dem, TerrainError> {
    let (grid, radius_m) = read(path, window)?;
    crate::geographic::as_dem(path, grid, radius_m)
}

/// The grid of a cube (with `window`, of only the part under it: its
/// [`DemWindow::projected`] for a cube in metres, its [`DemWindow::geographic`] for one in
/// degrees), and the body's radius, m, when the grid is in degrees.
fn read(path: &Path, window: Option<&DemWindow>) -> Result<(Grid, Option<f64>), TerrainError> {
    let ctx = Ctx { path, what: "ISIS3 label" };
    let (head, _) = read_head(path)?;
    let label = ctx.parse(&head)?;
    let root = &label.root;
    let cube = root.block("IsisCube").ok_or_else(|| {
        ctx.err("no Object = IsisCube; expected an ISIS3 cube label (is this an ISIS2 cube?)")
    })?;
    let core = cube
        .block("Core")
        .ok_or_else(|| ctx.err("Object = IsisCube has no Object = Core; expected it"))?;
    if let Some((v, line)) = core.get("^Core") {
        return Err(ctx.err(format!(
            "line {line}: Core.^Core is {v}: cubes with detached data are not read; expected \
             the data in the cube (cubeit or cp with the attached option)"
        )));
    }
    let start = ctx.count(core, "StartByte", None, 1)? as u64 - 1;
    let dims = find(core, "Dimensions")
        .ok_or_else(|| ctx.err("Object = Core has no Group = Dimensions; expected it"))?;
    let cols = ctx.count(dims, "Samples", None, 1)?;
    let rows = ctx.count(dims, "Lines", None, 1)?;
    let bands = ctx.count(dims, "Bands", Some(1), 1)?;
    if bands != 1 {
        return Err(ctx.err(format!("Dimensions.Bands is {bands}; expected 1, a single-band DEM")));
    }
    let pixels = find(core, "Pixels")
        .ok_or_else(|| ctx.err("Object = Core has no Group = Pixels; expected it"))?;
    let type_name = text(&ctx, pixels, "Type")?;
    let (kind, bytes) = match type_name.to_ascii_lowercase().as_str() {
        "real" => (SampleKind::Real, 4),
        "signedword" => (SampleKind::Signed, 2),
        "unsignedbyte" => (SampleKind::Unsigned, 1),
        _ => {
            let line = pixels.get("Type").map_or(0, |t| t.1);
            let expected = Expected::OneOf(&["Real", "SignedWord", "UnsignedByte"]);
            return Err(ctx.value(Some(line), "Pixels.Type", type_name, expected));
        }
    };
    let order = text(&ctx, pixels, "ByteOrder")?;
    let little_endian = match order.to_ascii_lowercase().as_str() {
        "lsb" => true,
        "msb" => false,
        _ => {
            return Err(ctx.value(
                None,
                "Pixels.ByteOrder",
                order,
                Expected::OneOf(&["Lsb", "Msb"]),
            ));
        }
    };
    let format = SampleFormat { kind, bytes, little_endian };
    let base = ctx.opt_number(pixels, "Base")?.unwrap_or(0.0);
    let multiplier = ctx.opt_number(pixels, "Multiplier")?.unwrap_or(1.0);
    if multiplier == 0.0 {
        return Err(ctx.err("Pixels.Multiplier is 0; expected a non-zero factor"));
    }

    let layout = text(&ctx, core, "Format")?;
    let (tile_cols, tile_rows) = match layout.to_ascii_lowercase().as_str() {
        "bandsequential" => (cols, 1),
        "tile" => {
            (ctx.count(core, "TileSamples", None, 1)?, ctx.count(core, "TileLines", None, 1)?)
        }
        _ => {
            let expected = Expected::OneOf(&["BandSequential", "Tile"]);
            return Err(ctx.value(None, "Core.Format", layout, expected));
        }
    };
    let geo = mapping(&ctx, cube)?;
    if window.is_none() {
        check_size(path, cols, rows)?;
    }
    let tiles = Layout::tiles(start, (cols, rows), bytes, (tile_cols, tile_rows))
        .ok_or_else(|| ctx.err("a tile does not fit in memory"))?;
    let image = Image { label: path, path, layout: tiles, origin: geo.0, cell: (geo.1, geo.1) };
    let what =
        || format!("a {cols} x {rows} {layout} cube of {type_name} from StartByte {}", start + 1);
    let part = image.part(window, geo.2);
    let grid = image.grid(part.as_ref(), &what, &|w, dem| ctx.err(missed(w, dem, geo.2)), |b| {
        let (raw, special) = format.decode(b)?;
        (!is_special(format, raw, special)).then_some(base + multiplier * raw)
    })?;
    Ok((grid, geo.2))
}

/// The first sample's centre, the pixel size, and the body's radius, m, when they are degrees.
type Georef = ((f64, f64), f64, Option<f64>);

/// The first sample's centre and the pixel size, m (deg for a SimpleCylindrical cube, which
/// has the body's radius, m), from the Mapping group.
fn mapping(ctx: &Ctx, cube: &Block) -> Result<Georef, TerrainError> {
    let map = find(cube, "Mapping").ok_or_else(|| {
        ctx.err(
            "no Group = Mapping: the cube is not map-projected, so its samples have no \
             positions; expected a map-projected DEM (cam2map or the DTM pipeline's output)",
        )
    })?;
    let name = text(ctx, map, "ProjectionName")?;
    let simple = name.eq_ignore_ascii_case("simplecylindrical");
    if !simple
        && !matches!(name.to_ascii_lowercase().as_str(), "equirectangular" | "polarstereographic")
    {
        let line = map.get("ProjectionName").map_or(0, |t| t.1);
        return Err(ctx.err(format!(
            "line {line}: Mapping.ProjectionName is {name}; expected Equirectangular, \
             PolarStereographic or SimpleCylindrical (reproject with map2map)"
        )));
    }
    let radius = metres(ctx, map, "EquatorialRadius")?;
    if !(radius > 0.0) {
        return Err(ctx
            .err(format!("Mapping.EquatorialRadius is {radius}; expected the body's radius > 0")));
    }
    if simple {
        return simple_cylindrical(ctx, map, radius);
    }
    let cell = metres(ctx, map, "PixelResolution")?;
    if !(cell > 0.0) {
        return Err(ctx.err(format!("Mapping.PixelResolution is {cell}; expected a size > 0")));
    }
    let x = metres(ctx, map, "UpperLeftCornerX")?;
    let y = metres(ctx, map, "UpperLeftCornerY")?;
    Ok(((x + cell / 2.0, y - cell / 2.0), cell, None))
}

/// How far, relative, a SimpleCylindrical cube's `PixelResolution` (m/pixel) may differ from
/// the one its `Scale` (pixels/degree) gives on the equatorial radius R, 2 pi R / 360 / `Scale`
/// (ISIS writes both from one another, to 15 digits or more).
pub const SCALE_AGREEMENT: f64 = 1e-6;

/// `Mapping.Scale`, pixels/degree, > 0.
fn pixels_per_degree(ctx: &Ctx, map: &Block) -> Result<f64, TerrainError> {
    let (scale, unit) = ctx.need_number(map, "Scale")?;
    match unit.as_deref().map(str::to_ascii_lowercase).as_deref() {
        None | Some("pixels/degree" | "pixel/degree" | "pix/deg") => {}
        Some(other) => {
            return Err(
                ctx.err(format!("Mapping.Scale has unit <{other}>; expected <pixels/degree>"))
            );
        }
    }
    if !(scale > 0.0) {
        return Err(ctx.err(format!("Mapping.Scale is {scale}; expected pixels/degree > 0")));
    }
    Ok(scale)
}

/// That `PixelResolution` `m` (m/pixel) and `Scale` `scale` (pixels/degree) agree on the
/// sphere of `radius` (m) within [`SCALE_AGREEMENT`].
fn check_scale_agrees(ctx: &Ctx, m: f64, scale: f64, radius: f64) -> Result<(), TerrainError> {
    let from_scale_m = std::f64::consts::TAU * radius / 360.0 / scale;
    let relative = (m - from_scale_m).abs() / m;
    if relative <= SCALE_AGREEMENT {
        return Ok(());
    }
    Err(ctx.err(format!(
        "Mapping.PixelResolution is {m} m/pixel and Mapping.Scale {scale} pixels/degree, which \
         on the EquatorialRadius of {radius} m is {from_scale_m} m/pixel: they differ by \
         {relative:e} of it, more than {SCALE_AGREEMENT:e}; expected PixelResolution = 2 pi \
         EquatorialRadius / 360 / Scale"
    )))
}

/// The georeferencing of a SimpleCylindrical cube, degrees, as ISIS projects it: x =
/// `EquatorialRadius` (lon - `CenterLongitude`), y = `EquatorialRadius` lat (radians),
/// `UpperLeftCornerX`/`Y` the first pixel's outer corner, m, and the pixel size
/// `PixelResolution`, m (or, without it, 1 / `Scale`, pixels/degree). Latitudes must be
/// `Planetocentric` (when given). With `LongitudeDirection = PositiveWest`, `CenterLongitude`
/// is a west longitude: ISIS then projects x = R (lon_east - centre_east) (it negates both), so
/// the corner and the columns are east-positive already and only the centre is converted
/// ([`east_of_west`]).
fn simple_cylindrical(ctx: &Ctx, map: &Block, radius: f64) -> Result<Georef, TerrainError> {
    let west = match map.get("LongitudeDirection") {
        None => false,
        Some((v, line)) => match v.as_str().map(str::to_ascii_lowercase).as_deref() {
            Some("positiveeast") => false,
            Some("positivewest") => true,
            _ => {
                let expected = Expected::OneOf(&["PositiveEast", "PositiveWest"]);
                return Err(ctx.value(Some(line), "Mapping.LongitudeDirection", v, expected));
            }
        },
    };
    if let Some((v, line)) = map.get("LatitudeType")
        && !v.as_str().is_some_and(|s| s.eq_ignore_ascii_case("Planetocentric"))
    {
        return Err(ctx.err(format!(
            "line {line}: Mapping.LatitudeType is {v}: planetographic latitudes are not read; \
             expected Planetocentric"
        )));
    }
    let degrees = |m: f64| (m / radius).to_degrees();
    let resolution_m = match map.get("PixelResolution") {
        None => None,
        Some(_) => {
            let m = metres(ctx, map, "PixelResolution")?;
            if !(m > 0.0) {
                return Err(ctx.err(format!("Mapping.PixelResolution is {m}; expected a size > 0")));
            }
            Some(m)
        }
    };
    let cell = match resolution_m {
        None => 1.0 / pixels_per_degree(ctx, map)?,
        Some(m) => {
            if map.get("Scale").is_some() {
                check_scale_agrees(ctx, m, pixels_per_degree(ctx, map)?, radius)?;
            }
            degrees(m)
        }
    };
    let (center_lon, _) = ctx.need_number(map, "CenterLongitude")?;
    let center_lon = if west { east_of_west(center_lon) } else { center_lon };
    let x = metres(ctx, map, "UpperLeftCornerX")?;
    let y = metres(ctx, map, "UpperLeftCornerY")?;
    let origin = (center_lon + degrees(x) + cell / 2.0, degrees(y) - cell / 2.0);
    if !(cell.is_finite() && origin.0.is_finite() && origin.1.is_finite()) {
        return Err(ctx.err(
            "Mapping's corner and pixel size put the first sample at no finite longitude and \
             latitude",
        ));
    }
    Ok((origin, cell, Some(radius)))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the readers' positions and heights are exact")]

    use super::*;
    use crate::grid::FormatProblem;
    use crate::test_support::{dir, format_error, save};

    const LABEL_BYTES: usize = 4096;

    /// A cube label with its data at byte `LABEL_BYTES + 1`.
    fn label(cols: usize, rows: usize, format: &str, pixel: &str, mapping: &str) -> String {
        format!(
            "Object = IsisCube\n  Object = Core\n    StartByte   = {}\n    {format}\n\n    \
             Group = Dimensions\n      Samples = {cols}\n      Lines   = {rows}\n      Bands   \
             = 1\n    End_Group\n\n    Group = Pixels\n      {pixel}\n    End_Group\n  \
             End_Object\n\n{mapping}End_Object\n\nObject = Label\n  Bytes = {LABEL_BYTES}\n\
             End_Object\nEnd\n",
            LABEL_BYTES + 1
        )
    }

    const REAL_LSB: &str = "Type       = Real\n      ByteOrder  = Lsb\n      Base       = 0.0\n      \
                            Multiplier = 1.0";

    fn mapping(projection: &str) -> String {
        format!(
            "  Group = Mapping\n    ProjectionName     = {projection}\n    CenterLongitude    = \
             77.5\n    TargetName         = Mars\n    EquatorialRadius   = 3396190.0 <meters>\n    \
             PolarRadius        = 3376200.0 <meters>\n    LatitudeType       = Planetocentric\n    \
             UpperLeftCornerX   = 4000.0 <meters>\n    UpperLeftCornerY   = 1091000.0 <meters>\n    \
             PixelResolution    = 2.0 <meters/pixel>\n    CenterLatitude     = 18.4\n  End_Group\n"
        )
    }

    /// A cube: the label padded to `LABEL_BYTES`, then `data`.
    fn cube(label: &str, data: &[u8]) -> Vec<u8> {
        let mut out = label.as_bytes().to_vec();
        assert!(out.len() <= LABEL_BYTES);
        out.resize(LABEL_BYTES, 0);
        out.extend_from_slice(data);
        out
    }

    /// Height of sample (c, r) in the tests' 5 x 3 DEM.
    fn height(c: usize, r: usize) -> f32 {
        -2500.0 + c as f32 * 0.25 - r as f32 * 1.5
    }

    /// The 5 x 3 DEM as Real samples in 2 x 2 tiles (3 across, 2 down, edges padded).
    fn tiled_reals(little: bool) -> Vec<u8> {
        let mut out = Vec::new();
        for tr in 0..2 {
            for tc in 0..3 {
                for r in tr * 2..tr * 2 + 2 {
                    for c in tc * 2..tc * 2 + 2 {
                        let v = if c < 5 && r < 3 {
                            if (c, r) == (4, 1) {
                                f32::from_bits(0xFF7F_FFFB)
                            } else {
                                height(c, r)
                            }
                        } else {
                            f32::from_bits(0xFF7F_FFFB) // ISIS pads with NULL
                        };
                        out.extend(if little { v.to_le_bytes() } else { v.to_be_bytes() });
                    }
                }
            }
        }
        out
    }

    #[test]
    fn a_tiled_real_cube_reads_sample_for_sample() {
        let d = dir();
        let tile = "Format      = Tile\n    TileSamples = 2\n    TileLines   = 2";
        for little in [true, false] {
            let pixel = if little { REAL_LSB.to_owned() } else { REAL_LSB.replace("Lsb", "Msb") };
            let l = label(5, 3, tile, &pixel, &mapping("Equirectangular"));
            let path = save(&d, "dem.cub", &cube(&l, &tiled_reals(little)));
            let g = read_isis3(&path).unwrap();
            assert_eq!((g.cols, g.rows, g.dx_m, g.dy_m), (5, 3, 2.0, 2.0));
            assert_eq!(g.position(0, 0), (4001.0, 1_090_999.0));
            for r in 0..3 {
                for c in 0..5 {
                    let want = if (c, r) == (4, 1) { None } else { Some(f64::from(height(c, r))) };
                    assert_eq!(g.height(c, r), want, "sample ({c}, {r}), little {little}");
                }
            }
        }
    }

    #[test]
    fn band_sequential_signed_words_and_bytes_use_base_multiplier_and_specials() {
        let d = dir();
        let words: [i16; 6] = [-32768, -32764, -32763, 0, 1, 32767];
        let data: Vec<u8> = words.iter().flat_map(|v| v.to_le_bytes()).collect();
        let pixel = "Type = SignedWord\n ByteOrder = Lsb\n Base = -4000.0\n Multiplier = 0.5";
        let l = label(3, 2, "Format = BandSequential", pixel, &mapping("PolarStereographic"));
        let g = read_isis3(&save(&d, "w.cub", &cube(&l, &data))).unwrap();
        let want =
            [None, None, Some(-4000.0 - 16381.5), Some(-4000.0), Some(-3999.5), Some(12383.5)];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(g.height(k % 3, k / 3), *w, "word {k}");
        }
        let bytes = [0u8, 1, 254, 255, 7, 9];
        let pixel = "Type = UnsignedByte\n ByteOrder = Msb\n Base = 10\n Multiplier = 2";
        let l = label(3, 2, "Format = BandSequential", pixel, &mapping("Equirectangular"));
        let g = read_isis3(&save(&d, "b.cub", &cube(&l, &bytes))).unwrap();
        let want = [None, Some(12.0), Some(518.0), None, Some(24.0), Some(28.0)];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(g.height(k % 3, k / 3), *w, "byte {k}");
        }
    }

    /// A SimpleCylindrical Mapping group whose first pixel's outer corner is at (`lon`,
    /// `lat`), deg, its pixels `step` deg, about `CenterLongitude` 180, with `extra` lines.
    fn simple_mapping(corner: (f64, f64), step: f64, extra: &str) -> String {
        simple_mapping_about(180.0, corner, step, extra)
    }

    /// [`simple_mapping`] about `CenterLongitude` `centre`, deg east.
    fn simple_mapping_about(centre: f64, corner: (f64, f64), step: f64, extra: &str) -> String {
        let r = crate::test_support::MARS_M;
        let (x, y) = ((corner.0 - centre).to_radians() * r, corner.1.to_radians() * r);
        let res = step.to_radians() * r;
        format!(
            "  Group = Mapping\n    ProjectionName     = SimpleCylindrical\n    \
             CenterLongitude    = {centre:?} <degrees>\n    TargetName         = Mars\n    \
             EquatorialRadius   = 3396190.0 <meters>\n    PolarRadius        = 3376200.0 \
             <meters>\n    LatitudeType       = Planetocentric\n    LongitudeDirection = \
             PositiveEast\n    LongitudeDomain    = 360\n    UpperLeftCornerX   = {x:?} \
             <meters>\n    UpperLeftCornerY   = {y:?} <meters>\n    PixelResolution    = \
             {res:?} <meters/pixel>\n    Scale              = {:?} <pixels/degree>\n{extra}  \
             End_Group\n",
            1.0 / step
        )
    }

    /// `text` without its lines that hold `key`.
    fn without_key(text: &str, key: &str) -> String {
        text.lines().filter(|l| !l.contains(key)).map(|l| format!("{l}\n")).collect()
    }

    #[test]
    fn a_simple_cylindrical_cube_reads_in_degrees_with_the_body_radius() {
        use crate::test_support::{check_geographic, mars_samples};
        let d = dir();
        let n = 11;
        let ((lon0, lat0), step, height, z) = mars_samples(n);
        let data: Vec<u8> = z.iter().flat_map(|v| v.to_le_bytes()).collect();
        let corner = (lon0 - step / 2.0, lat0 + step / 2.0);
        let options = crate::LoadOptions::default();
        let good = simple_mapping(corner, step, "");
        // By PixelResolution, and by Scale alone.
        let scale_only = without_key(&good, "PixelResolution");
        for m in [good.clone(), scale_only] {
            let l = label(n, n, "Format = BandSequential", REAL_LSB, &m);
            let path = save(&d, "sc.cub", &cube(&l, &data));
            let Ok(Dem::Geographic(dem)) = crate::Dem::open(&path, &options, None) else {
                panic!("{l}")
            };
            check_geographic(&dem, (lon0, lat0), step, &height);
            // The projected reader refuses it, naming why.
            let e = format_error(&path, read_isis3(&path));
            assert!(e.contains("SimpleCylindrical") && e.contains("saltus plan"), "{e}");
        }
        // Equirectangular cubes stay projected through the loader.
        let l = label(5, 3, "Format = BandSequential", REAL_LSB, &mapping("Equirectangular"));
        let path = save(&d, "eq.cub", &cube(&l, &[0; 60]));
        assert!(matches!(
            crate::Dem::open(&path, &options, None),
            Ok(Dem::Projected(crate::Terrain::Grid(_)))
        ));
    }

    /// A `cols` x `rows` image in tiles of `tile` samples (row of tiles after row of tiles,
    /// the edge tiles padded with `pad`), each sample `encode(c, r)`.
    fn tiled(
        (cols, rows): (usize, usize),
        tile: (usize, usize),
        pad: &[u8],
        encode: &dyn Fn(usize, usize) -> Vec<u8>,
    ) -> Vec<u8> {
        let mut out = Vec::new();
        for tr in 0..rows.div_ceil(tile.1) {
            for tc in 0..cols.div_ceil(tile.0) {
                for r in tr * tile.1..(tr + 1) * tile.1 {
                    for c in tc * tile.0..(tc + 1) * tile.0 {
                        if c < cols && r < rows {
                            out.extend(encode(c, r));
                        } else {
                            out.extend_from_slice(pad);
                        }
                    }
                }
            }
        }
        out
    }

    /// A sample's bytes from its (column, row).
    type Encode<'a> = dyn Fn(usize, usize) -> Vec<u8> + 'a;

    #[test]
    fn windows_of_band_sequential_and_tiled_cubes_equal_the_whole_cube_cut() {
        use crate::test_support::check_whole_and_windows;
        let d = dir();
        let (cols, rows) = (13, 11);
        // Distinct per column and row, a NULL at a few.
        let raw = |c: usize, r: usize| {
            (!(c + 3 * r).is_multiple_of(7))
                .then(|| ((c * 5 + r * 19) % 97) as f64 - 40.0 + 0.5 * c as f64)
        };
        let real = |c: usize, r: usize| match raw(c, r) {
            Some(v) => (v as f32).to_le_bytes().to_vec(),
            None => 0xFF7F_FFFBu32.to_le_bytes().to_vec(),
        };
        let word =
            |c: usize, r: usize| raw(c, r).map_or(-32768, |v| v as i16).to_be_bytes().to_vec();
        let word_pixel = "Type = SignedWord\n ByteOrder = Msb\n Base = -4000.0\n Multiplier = 0.5";
        let maps = [simple_mapping((137.0, -4.0), 0.01, ""), mapping("Equirectangular")];
        let mut hits = 0;
        for (k, m) in maps.iter().enumerate() {
            for (i, tile) in [(cols, 1), (4, 4), (5, 3), (16, 2)].into_iter().enumerate() {
                let format = if tile == (cols, 1) {
                    "Format = BandSequential".to_owned()
                } else {
                    format!("Format = Tile\n TileSamples = {}\n TileLines = {}", tile.0, tile.1)
                };
                let cases: [(&str, &[u8], &Encode<'_>); 2] =
                    [(REAL_LSB, &[0xFF; 4], &real), (word_pixel, &[0x80, 0], &word)];
                for (j, (pixel, pad, encode)) in cases.into_iter().enumerate() {
                    let l = label(cols, rows, &format, pixel, m);
                    let data = tiled((cols, rows), tile, pad, encode);
                    let path = save(&d, &format!("w{k}{i}{j}.cub"), &cube(&l, &data));
                    let height = |c: usize, r: usize| {
                        raw(c, r).map(|v| if j == 0 { v } else { -4000.0 + 0.5 * v.trunc() })
                    };
                    let seed = 11 + (k * 8 + i * 2 + j) as u64;
                    hits += check_whole_and_windows(&path, &height, 50, seed);
                }
            }
        }
        assert!(hits > 2 * 4 * 2 * 25, "{hits}");
    }

    #[test]
    #[cfg(unix)]
    fn a_corridor_of_a_large_tiled_cube_reads_its_tiles_only() {
        use crate::test_support::check_corridor;
        use std::os::unix::fs::FileExt;
        let d = dir();
        // 16384 x 16384 Real samples (1 GiB) in 128 x 128 tiles, the file sparse: only the
        // corridor's tiles are written, with their samples' heights.
        let (n, t) = (1usize << 14, 128usize);
        let tile = format!("Format = Tile\n TileSamples = {t}\n TileLines = {t}");
        let l = label(n, n, &tile, REAL_LSB, &simple_mapping((0.0, 60.0), 1.0 / 256.0, ""));
        let path = d.path().join("big.cub");
        let file = std::fs::File::create(&path).unwrap();
        file.set_len((LABEL_BYTES + n * n * 4) as u64).unwrap();
        file.write_all_at(&cube(&l, &[]), 0).unwrap();
        let height = |c: usize, r: usize| (c as f32) * 0.25 - (r as f32) * 0.5;
        // The corridor crosses the boundary of tile columns 39 and 40.
        let (c0, r0) = (5115usize, 3000usize);
        let across = n / t;
        for (tc, tr) in [(c0 / t, r0 / t), ((c0 + 12) / t, r0 / t)] {
            let bytes: Vec<u8> = (0..t * t)
                .flat_map(|k| height(tc * t + k % t, tr * t + k / t).to_le_bytes())
                .collect();
            file.write_all_at(&bytes, (LABEL_BYTES + (tr * across + tc) * t * t * 4) as u64)
                .unwrap();
        }
        // From halfway between samples c0 and c0 + 1 (lines r0 and r0 + 1) to halfway past
        // c0 + 9 (r0 + 8): samples c0 - 1 ..= c0 + 11 of lines r0 - 1 ..= r0 + 10.
        let at = |c: f64, r: f64| ((c + 0.5) / 256.0, 60.0 - (r + 0.5) / 256.0);
        let (west, north) = at(c0 as f64 + 0.5, r0 as f64 + 0.5);
        let (east, south) = at(c0 as f64 + 9.5, r0 as f64 + 8.5);
        let part = crate::Extent { x_min_m: west, x_max_m: east, y_min_m: south, y_max_m: north };
        check_corridor(&path, part, ((c0 - 1, r0 - 1), (13, 12)), &height);
    }

    #[test]
    fn a_positive_west_cube_reads_as_its_positive_east_twin() {
        use crate::test_support::{TWIN_FIRST_DEG, check_west_twin};
        let d = dir();
        check_west_twin(&|z, step, west| {
            let (lon0, lat0) = TWIN_FIRST_DEG;
            let corner = (lon0 - step / 2.0, lat0 + step / 2.0);
            let east_map = simple_mapping_about(90.0, corner, step, "");
            let m = if west {
                east_map
                    .replace("CenterLongitude    = 90.0", "CenterLongitude    = 270.0")
                    .replace("PositiveEast", "PositiveWest")
            } else {
                east_map
            };
            let data: Vec<u8> = z.iter().flat_map(|v| v.to_le_bytes()).collect();
            let l = label(11, 11, "Format = BandSequential", REAL_LSB, &m);
            save(&d, if west { "w.cub" } else { "e.cub" }, &cube(&l, &data))
        });
    }

    #[test]
    fn pixel_resolution_and_scale_must_agree_on_the_equatorial_radius() {
        let d = dir();
        let step = 0.01;
        let data = vec![0u8; 60];
        let good = simple_mapping((137.0, -4.0), step, "");
        let with_scale = |scale: f64| {
            let m: String = good
                .lines()
                .map(|l| {
                    if l.contains("Scale") {
                        format!("    Scale = {scale:?} <pixels/degree>\n")
                    } else {
                        format!("{l}\n")
                    }
                })
                .collect();
            label(5, 3, "Format = BandSequential", REAL_LSB, &m)
        };
        // 1e-7 apart: taken, the pixel size PixelResolution's.
        let path = save(&d, "near.cub", &cube(&with_scale(100.0 * (1.0 + 1e-7)), &data));
        let Ok(Dem::Geographic(dem)) = read_isis3_dem(&path, None) else { panic!("refused") };
        let from_resolution = (step.to_radians() * crate::test_support::MARS_M
            / crate::test_support::MARS_M)
            .to_degrees();
        assert_eq!(dem.grid.dx_m, from_resolution);
        // 1e-5 apart: refused, naming both keywords and values.
        for scale in [100.0 * (1.0 + 1e-5), 100.0 * (1.0 - 1e-5), 50.0] {
            let path = save(&d, "far.cub", &cube(&with_scale(scale), &data));
            let m = crate::test_support::load_dem_error(&path);
            let want = format!("Mapping.Scale {scale} pixels/degree");
            assert!(m.contains("Mapping.PixelResolution is") && m.contains(&want), "{m}");
            assert!(m.contains("more than 1e-6"), "{m}");
        }
    }

    #[test]
    fn bad_simple_cylindrical_cubes_name_the_keyword_and_never_panic() {
        let d = dir();
        let step = 0.01;
        let good_map = simple_mapping((137.0, -4.0), step, "");
        let good = label(5, 3, "Format = BandSequential", REAL_LSB, &good_map);
        let data = vec![0u8; 60];
        let no_res = without_key(&good, "PixelResolution");
        let cases: Vec<(String, &str)> = vec![
            (
                good.replace("= Planetocentric", "= Planetographic"),
                "Mapping.LatitudeType is Planetographic",
            ),
            (no_res.replace("<pixels/degree>", "<meters/pixel>"), "Mapping.Scale has unit"),
            (no_res.replace("= 100.0 <pixels", "= 0.0 <pixels"), "Mapping.Scale is 0"),
            (no_res.replace("= 100.0 <pixels", "= -100.0 <pixels"), "Mapping.Scale is -100"),
            (
                good.lines()
                    .map(|l| {
                        if l.contains("PixelResolution") {
                            "    PixelResolution = -5.0 <meters/pixel>\n".to_owned()
                        } else {
                            format!("{l}\n")
                        }
                    })
                    .collect(),
                "Mapping.PixelResolution is -5",
            ),
            (
                good.replace("EquatorialRadius   = 3396190.0", "EquatorialRadius = 0"),
                "EquatorialRadius is 0",
            ),
        ];
        for (i, (l, needle)) in cases.iter().enumerate() {
            let path = save(&d, &format!("s{i}.cub"), &cube(l, &data));
            let m = crate::test_support::load_dem_error(&path);
            assert!(m.contains(needle), "case {i}: '{m}' should contain '{needle}'");
        }
        let centre = good.replace("CenterLongitude    = 180.0 <degrees>\n", "");
        for (i, (l, key)) in [(without_key(&no_res, "Scale"), "Scale"), (centre, "CenterLongitude")]
            .iter()
            .enumerate()
        {
            let path = save(&d, &format!("m{i}.cub"), &cube(l, &data));
            let problem = crate::test_support::load_dem_problem(&path);
            crate::test_support::assert_missing(&problem, "ISIS3 label", key);
        }
        let path = save(&d, "east.cub", &cube(&good.replace("PositiveEast", "PositiveUp"), &data));
        let problem = crate::test_support::load_dem_problem(&path);
        let expected = Expected::OneOf(&["PositiveEast", "PositiveWest"]);
        let keyword = "Mapping.LongitudeDirection";
        crate::test_support::assert_value(&problem, "ISIS3 label", keyword, "PositiveUp", expected);
        // Truncations and flipped label bytes: errors or DEMs, never a panic.
        let full = cube(&good, &data);
        let path = d.path().join("cut.cub");
        std::fs::write(&path, &full).unwrap();
        assert!(matches!(read_isis3_dem(&path, None), Ok(Dem::Geographic(_))));
        for len in (0..full.len()).step_by(3) {
            std::fs::write(&path, &full[..len]).unwrap();
            assert!(read_isis3_dem(&path, None).is_err(), "{len}");
        }
        crate::test_support::read_flipped(&path, &full, good.len(), |p| read_isis3_dem(p, None));
    }

    #[test]
    fn bad_cubes_name_the_keyword_and_never_panic() {
        let d = dir();
        let tile = "Format = Tile\n TileSamples = 2\n TileLines = 2";
        let good = label(5, 3, tile, REAL_LSB, &mapping("Equirectangular"));
        let data = tiled_reals(true);
        let cases: Vec<(String, &str)> = vec![
            (good.replace("Bands   = 1", "Bands = 3"), "Dimensions.Bands is 3"),
            (label(5, 3, tile, REAL_LSB, ""), "no Group = Mapping"),
            (
                label(5, 3, tile, REAL_LSB, &mapping("Sinusoidal")),
                "Mapping.ProjectionName is Sinusoidal",
            ),
            (
                good.replace("PixelResolution    = 2.0", "PixelResolution = -2.0"),
                "PixelResolution is -2",
            ),
            (good.replace("<meters/pixel>", "<degrees/pixel>"), "unit <degrees/pixel>"),
            (good.replace("StartByte   = 4097", "StartByte = 0"), "StartByte is 0"),
            (good.replace("Object = IsisCube", "Object = Cube"), "no Object = IsisCube"),
            (
                good.replace("End_Group\n\n    Group = Pixels", "\n    Group = Pixels"),
                "expected END_GROUP",
            ),
        ];
        let path = save(&d, "tiles.cub", &cube(&good.replace(" TileLines = 2", ""), &data));
        let problem = crate::test_support::format_problem(&path, read_isis3(&path));
        crate::test_support::assert_missing(&problem, "ISIS3 label", "TileLines");
        let path =
            save(&d, "short.cub", &cube(&good.replace("Samples = 5", "Samples = 500"), &data));
        let problem = crate::test_support::format_problem(&path, read_isis3(&path));
        assert!(matches!(problem, FormatProblem::Truncated { .. }), "{problem:?}");
        assert!(problem.to_string().contains("truncated"), "{problem}");
        let values = [
            ("Type       = Real", "Type = Double", "Pixels.Type", "Double"),
            ("ByteOrder  = Lsb", "ByteOrder = Vax", "Pixels.ByteOrder", "Vax"),
            ("Format = Tile", "Format = BandInterleaved", "Core.Format", "BandInterleaved"),
        ];
        let choices: [&[&str]; 3] =
            [&["Real", "SignedWord", "UnsignedByte"], &["Lsb", "Msb"], &["BandSequential", "Tile"]];
        for (i, ((from, to, keyword, value), names)) in values.iter().zip(choices).enumerate() {
            let path = save(&d, &format!("v{i}.cub"), &cube(&good.replace(from, to), &data));
            let problem = crate::test_support::format_problem(&path, read_isis3(&path));
            let expected = Expected::OneOf(names);
            crate::test_support::assert_value(&problem, "ISIS3 label", keyword, value, expected);
        }
        for (i, (l, needle)) in cases.iter().enumerate() {
            let path = save(&d, &format!("c{i}.cub"), &cube(l, &data));
            let m = format_error(&path, read_isis3(&path));
            assert!(m.contains(needle), "case {i}: '{m}' should contain '{needle}'");
        }
        // Truncations and flipped label bytes: errors or grids, never a panic.
        let full = cube(&good, &data);
        assert!(read_isis3(&save(&d, "ok.cub", &full)).is_ok());
        let path = d.path().join("cut.cub");
        for len in (0..full.len()).step_by(3) {
            std::fs::write(&path, &full[..len]).unwrap();
            format_error(&path, read_isis3(&path));
        }
        crate::test_support::read_flipped(&path, &full, good.len(), read_isis3);
        // A huge cube claimed by a short file is refused before any allocation.
        let huge =
            good.replace("Samples = 5", "Samples = 16384").replace("Lines   = 3", "Lines = 16384");
        let path = save(&d, "huge.cub", &cube(&huge, &data));
        assert!(format_error(&path, read_isis3(&path)).contains("truncated"));
    }
}
