//! PDS4 products (an XML label, `.xml`, beside its data file) read into a [`Grid`].
//!
//! From the label, parsed as XML by `roxmltree`: the first `File_Area_Observational`, its
//! `File/file_name` (the data file, beside the label) and its first `Array_2D_Image` (or
//! `Array_2D_Map`, or an `Array_3D_Image` of one band, as GDAL's PDS4 driver writes by
//! default): `offset` (bytes), `axes` = 2 (3), `axis_index_order` = `Last Index Fastest`,
//! two `Axis_Array`s (`axis_name` `Line` and `Sample`, `elements`, `sequence_number`; and
//! `Band` of 1 element in a 3-D array, anywhere in the order: one band lays out as 2-D),
//! `Element_Array` (`data_type`: `IEEE754LSBSingle`, `IEEE754MSBSingle`, `IEEE754LSBDouble`,
//! `IEEE754MSBDouble`, `SignedByte`, `UnsignedByte`, `SignedLSB2`/`MSB2`/`LSB4`/`MSB4`,
//! `UnsignedLSB2`/`MSB2`/`LSB4`/`MSB4`; `scaling_factor` (1) and `value_offset` (0): height =
//! raw * `scaling_factor` + `value_offset`) and `Special_Constants`: every constant in it
//! (`missing_constant`, `invalid_constant`, `saturated_constant`, the high and low instrument
//! and representation saturations) marks a hole, and so does a raw value outside
//! `valid_minimum` .. `valid_maximum`; the constants are raw (stored) values.
//!
//! Positions come from the cartography class (`cart:Cartography`): under
//! `Spatial_Reference_Information/Horizontal_Coordinate_System_Definition/Planar`,
//! `Map_Projection/map_projection_name` `Equirectangular` or `Polar Stereographic`,
//! `Planar_Coordinate_Information/Coordinate_Representation/pixel_resolution_x` (and `_y`, the
//! same if absent) in m/pixel or km/pixel, and `Geo_Transformation/upperleft_corner_x` and
//! `_y` in m or km: the outer corner of the first pixel, as GDAL's PDS4 driver reads it, so the
//! first sample's centre is half a pixel in from it. `Geodetic_Model/a_axis_radius` (or
//! `semi_major_radius`) must be there and positive.
//!
//! A product in longitude and latitude ([`read_pds4_dem_window`]): `Planar` with `pixel_resolution_x`
//! in deg/pixel (the corner then in deg), or `Geographic` with `longitude_resolution` and
//! `latitude_resolution` (deg) and the first pixel's outer corner at the cartography's
//! `Spatial_Domain/Bounding_Coordinates/west_bounding_coordinate` and
//! `north_bounding_coordinate`; `Geodetic_Model/longitude_direction`, when given, must be
//! Positive East.

use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use crate::grid::{Expected, Extent, FormatProblem, Grid, TerrainError};
use crate::pds3::{
    Image, Layout, MAX_LABEL_BYTES, SampleFormat, SampleKind, data_file, missed, read_head,
};
use crate::{Dem, DemWindow};

/// What a PDS4 label is, to start each message.
const LABEL: &str = "PDS4 label";

/// The element path of `node` from the root: `Product_Observational/File_Area_Observational/…`.
fn element_path(node: Node) -> String {
    let mut names: Vec<&str> =
        node.ancestors().filter(Node::is_element).map(|n| n.tag_name().name()).collect();
    names.reverse();
    names.join("/")
}

/// The label being read, to build errors that name its elements.
struct Label<'a> {
    path: &'a Path,
}

impl Label<'_> {
    fn err(&self, message: impl Into<String>) -> TerrainError {
        TerrainError::format(self.path, format!("{LABEL}: {}", message.into()))
    }

    /// A [`FormatProblem::Value`]: element `node`, whose text is `text`, is not what was
    /// `expected`.
    fn value(&self, node: Node, text: &str, expected: Expected) -> TerrainError {
        TerrainError::problem(
            self.path,
            FormatProblem::Value {
                label: LABEL,
                line: None,
                keyword: element_path(node),
                value: format!("\"{text}\""),
                expected,
            },
        )
    }

    /// The first child element of `node` named `name` (any namespace).
    fn child<'a, 'i>(&self, node: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
        node.children().find(|c| c.is_element() && c.tag_name().name() == name)
    }

    /// The child element `name` of `node`, or an error naming where it was expected.
    fn need<'a, 'i>(&self, node: Node<'a, 'i>, name: &str) -> Result<Node<'a, 'i>, TerrainError> {
        self.child(node, name).ok_or_else(|| {
            TerrainError::problem(
                self.path,
                FormatProblem::Missing {
                    label: LABEL,
                    within: element_path(node),
                    name: name.to_owned(),
                },
            )
        })
    }

    /// The trimmed text of element `node`.
    fn text<'a>(&self, node: Node<'a, '_>) -> &'a str {
        node.text().unwrap_or_default().trim()
    }

    /// The number in element `node`.
    fn number(&self, node: Node) -> Result<f64, TerrainError> {
        let t = self.text(node);
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.value(node, t, Expected::FiniteNumber))
    }

    /// The whole number in element `node`, at least `min`.
    fn count(&self, node: Node, min: usize) -> Result<usize, TerrainError> {
        let t = self.text(node);
        t.parse::<usize>()
            .ok()
            .filter(|&n| n >= min)
            .ok_or_else(|| self.value(node, t, Expected::WholeNumber { min: min as i128 }))
    }

    /// The length in element `node` (attribute `unit` `m` or `km`, or `per_pixel` units
    /// `m/pixel`, `km/pixel`), in metres.
    fn metres(&self, node: Node, per_pixel: bool) -> Result<f64, TerrainError> {
        let v = self.number(node)?;
        let unit = node.attribute("unit").unwrap_or("m").trim().to_ascii_lowercase();
        let unit = if per_pixel { unit.trim_end_matches("/pixel").to_owned() } else { unit };
        let factor = match unit.as_str() {
            "m" | "meters" | "metres" => 1.0,
            "km" | "kilometers" | "kilometres" => 1000.0,
            _ => {
                return Err(self.err(format!(
                    "{} has unit \"{}\"; expected {}",
                    element_path(node),
                    node.attribute("unit").unwrap_or_default(),
                    if per_pixel { "m/pixel or km/pixel" } else { "m or km" }
                )));
            }
        };
        Ok(v * factor)
    }

    /// The angle in element `node` (attribute `unit` `deg`, or with `per_pixel` `deg/pixel`;
    /// absent is degrees), in degrees.
    fn degrees(&self, node: Node, per_pixel: bool) -> Result<f64, TerrainError> {
        let v = self.number(node)?;
        if is_degrees(node, per_pixel) || node.attribute("unit").is_none() {
            return Ok(v);
        }
        Err(self.err(format!(
            "{} has unit \"{}\"; expected {} (the product is in longitude and latitude)",
            element_path(node),
            node.attribute("unit").unwrap_or_default(),
            if per_pixel { "deg/pixel" } else { "deg" }
        )))
    }
}

/// Whether element `node`'s unit is degrees (per pixel with `per_pixel`).
fn is_degrees(node: Node, per_pixel: bool) -> bool {
    let unit = node.attribute("unit").unwrap_or_default().trim().to_ascii_lowercase();
    let unit = if per_pixel { unit.trim_end_matches("/pixel") } else { unit.as_str() };
    matches!(unit, "deg" | "degree" | "degrees")
}

/// The data types of the PDS4 `Element_Array` and their layouts.
fn data_type(name: &str) -> Option<SampleFormat> {
    use SampleKind::{Real, Signed, Unsigned};
    let (kind, bytes, little_endian) = match name {
        "IEEE754LSBSingle" => (Real, 4, true),
        "IEEE754MSBSingle" => (Real, 4, false),
        "IEEE754LSBDouble" => (Real, 8, true),
        "IEEE754MSBDouble" => (Real, 8, false),
        "SignedByte" => (Signed, 1, true),
        "UnsignedByte" => (Unsigned, 1, true),
        "SignedLSB2" => (Signed, 2, true),
        "SignedMSB2" => (Signed, 2, false),
        "UnsignedLSB2" => (Unsigned, 2, true),
        "UnsignedMSB2" => (Unsigned, 2, false),
        "SignedLSB4" => (Signed, 4, true),
        "SignedMSB4" => (Signed, 4, false),
        "UnsignedLSB4" => (Unsigned, 4, true),
        "UnsignedMSB4" => (Unsigned, 4, false),
        _ => return None,
    };
    Some(SampleFormat { kind, bytes, little_endian })
}

/// The `Special_Constants` elements that mark a single raw value as a hole.
const HOLE_CONSTANTS: [&str; 7] = [
    "missing_constant",
    "invalid_constant",
    "saturated_constant",
    "high_instrument_saturation",
    "high_representation_saturation",
    "low_instrument_saturation",
    "low_representation_saturation",
];

/// The raw values that are holes.
struct Specials {
    values: Vec<f64>,
    valid_min: Option<f64>,
    valid_max: Option<f64>,
}

impl Specials {
    fn read(label: &Label, array: Node) -> Result<Self, TerrainError> {
        let mut s = Self { values: Vec::new(), valid_min: None, valid_max: None };
        let Some(sc) = label.child(array, "Special_Constants") else { return Ok(s) };
        for name in HOLE_CONSTANTS {
            if let Some(n) = label.child(sc, name) {
                s.values.push(special_number(label, n)?);
            }
        }
        s.valid_min =
            label.child(sc, "valid_minimum").map(|n| special_number(label, n)).transpose()?;
        s.valid_max =
            label.child(sc, "valid_maximum").map(|n| special_number(label, n)).transpose()?;
        Ok(s)
    }

    fn is_hole(&self, raw: f64) -> bool {
        raw.is_nan()
            || self.values.iter().any(|&v| same_value(raw, v))
            || self.valid_min.is_some_and(|m| raw < m)
            || self.valid_max.is_some_and(|m| raw > m)
    }
}

/// A special constant: a decimal number, or a hexadecimal bit pattern of the sample
/// (`0xFF7FFFFB` for a float), as the PDS4 schema allows.
fn special_number(label: &Label, node: Node) -> Result<f64, TerrainError> {
    let t = label.text(node);
    if let Some(hex) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        return u64::from_str_radix(hex, 16)
            .ok()
            .map(|bits| match hex.len() {
                // A 4-byte pattern is a float32; others are read as a float64's bits.
                8 => u32::try_from(bits).map_or(f64::NAN, |b| f64::from(f32::from_bits(b))),
                _ => f64::from_bits(bits),
            })
            .ok_or_else(|| {
                label.err(format!(
                    "{} is \"{t}\"; expected a number or a 0x bit pattern",
                    element_path(node)
                ))
            });
    }
    label.number(node)
}

/// Whether a raw sample equals a label's constant: exactly, or within 1e-6 relative (a decimal
/// constant is rarely the exact float32 it stands for).
#[expect(clippy::float_cmp, reason = "exact equality first, then the relative tolerance")]
fn same_value(raw: f64, constant: f64) -> bool {
    raw == constant || (constant.is_finite() && (raw - constant).abs() <= 1e-6 * constant.abs())
}

/// Where the grid stands: the first sample's centre and the spacing, m (degrees of longitude
/// and latitude for a geographic product), and the body's radius, m.
struct Geo {
    origin: (f64, f64),
    cell: (f64, f64),
    radius_m: f64,
    /// For a product in longitude and latitude degrees, the element that says so.
    degrees: Option<String>,
}

impl Geo {
    /// The body's radius for a product in degrees, m; `None` for one in metres (what the
    /// shared image reader and `geographic::as_dem` take).
    fn degrees_radius_m(&self) -> Option<f64> {
        self.degrees.as_ref().map(|_| self.radius_m)
    }
}

/// The georeferencing of the cartography class.
fn cartography(label: &Label, doc: &Document) -> Result<Geo, TerrainError> {
    let cart = doc
        .descendants()
        .find(|n| n.is_element() && n.tag_name().name() == "Cartography")
        .ok_or_else(|| {
        label.err(
            "no Cartography element (the cart namespace's class, in \
                 Observation_Area/Discipline_Area): the DEM is not map-projected, so its \
                 samples have no positions; expected cart:Cartography",
        )
    })?;
    let sri = label.need(cart, "Spatial_Reference_Information")?;
    let hcsd = label.need(sri, "Horizontal_Coordinate_System_Definition")?;
    let model = label.need(hcsd, "Geodetic_Model")?;
    let radius_m = body_radius(label, model)?;
    let Some(planar) = label.child(hcsd, "Planar") else {
        let Some(geographic) = label.child(hcsd, "Geographic") else {
            return Err(label.err(format!(
                "{} has no Planar or Geographic; expected a map-projected product (Planar with \
                 Map_Projection) or one in longitude and latitude (Geographic)",
                element_path(hcsd)
            )));
        };
        return geographic_cartography(label, cart, geographic, model, radius_m);
    };
    check_projection(label, planar)?;
    let pci = label.need(planar, "Planar_Coordinate_Information")?;
    let method = label.child(pci, "planar_coordinate_encoding_method");
    check_optional_text(label, method, "Coordinate Pair")?;
    let rep = label.need(pci, "Coordinate_Representation")?;
    let rx_node = label.need(rep, "pixel_resolution_x")?;
    // Pixel sizes in degrees: the map is in longitude and latitude (a "projection" that is
    // the identity), its corner in degrees too.
    let in_degrees = is_degrees(rx_node, true);
    let size = |n: Node, per_pixel: bool| {
        if in_degrees { label.degrees(n, per_pixel) } else { label.metres(n, per_pixel) }
    };
    let rx = size(rx_node, true)?;
    let ry = match label.child(rep, "pixel_resolution_y") {
        Some(n) => size(n, true)?,
        None => rx,
    };
    check_pixel_sizes(label, rep, "pixel_resolution", rx, ry)?;
    let gt = label.need(planar, "Geo_Transformation")?;
    let ulx = size(label.need(gt, "upperleft_corner_x")?, false)?;
    let uly = size(label.need(gt, "upperleft_corner_y")?, false)?;
    if in_degrees {
        check_positive_east(label, model)?;
    }
    Ok(Geo {
        origin: (ulx + rx / 2.0, uly - ry / 2.0),
        cell: (rx, ry),
        radius_m,
        degrees: in_degrees.then(|| format!("{} in deg/pixel", element_path(rx_node))),
    })
}

/// Checks the map projection of `planar`: equirectangular, or polar stereographic about a pole.
fn check_projection(label: &Label, planar: Node) -> Result<(), TerrainError> {
    let projection = label.need(planar, "Map_Projection")?;
    let name_node = label.need(projection, "map_projection_name")?;
    let name = label.text(name_node);
    let polar = match name.to_ascii_lowercase().replace('_', " ").as_str() {
        "equirectangular" => false,
        "polar stereographic" => true,
        _ => {
            return Err(label.err(format!(
                "{} is \"{name}\"; expected Equirectangular or Polar Stereographic (reproject \
                 with gdalwarp to one of them, or to a GeoTIFF)",
                element_path(name_node)
            )));
        }
    };
    if polar && let Some(ps) = label.child(projection, "Polar_Stereographic") {
        let lat = label.need(ps, "latitude_of_projection_origin")?;
        let v = label.number(lat)?;
        if (v.abs() - 90.0).abs() > 1e-9 {
            return Err(label.err(format!(
                "{} is {v} in a Polar Stereographic map; expected 90 or -90",
                element_path(lat)
            )));
        }
    }
    Ok(())
}

/// Both pixel sizes (`{prefix}_x`, `_y` of `node`) > 0.
fn check_pixel_sizes(
    label: &Label,
    node: Node,
    prefix: &str,
    x: f64,
    y: f64,
) -> Result<(), TerrainError> {
    for (v, axis) in [(x, "x"), (y, "y")] {
        if !(v > 0.0) {
            return Err(label.err(format!(
                "{}/{prefix}_{axis} is {v}; expected a pixel size > 0",
                element_path(node)
            )));
        }
    }
    Ok(())
}

/// The body's radius of `Geodetic_Model`, m: `a_axis_radius`, or `semi_major_radius`.
fn body_radius(label: &Label, model: Node) -> Result<f64, TerrainError> {
    let radius_node = label
        .child(model, "a_axis_radius")
        .or_else(|| label.child(model, "semi_major_radius"))
        .ok_or_else(|| {
            label.err(format!(
                "{} has no a_axis_radius (or semi_major_radius); expected the body's radius",
                element_path(model)
            ))
        })?;
    let radius = label.metres(radius_node, false)?;
    if !(radius > 0.0) {
        return Err(label.err(format!(
            "{} is {radius}; expected the body's radius > 0",
            element_path(radius_node)
        )));
    }
    Ok(radius)
}

/// Longitudes must grow eastward (`longitude_direction` absent or Positive East).
fn check_positive_east(label: &Label, model: Node) -> Result<(), TerrainError> {
    match label.child(model, "longitude_direction") {
        Some(n) if !label.text(n).eq_ignore_ascii_case("Positive East") => Err(label.err(format!(
            "{} is \"{}\"; expected Positive East (longitudes growing eastward)",
            element_path(n),
            label.text(n)
        ))),
        _ => Ok(()),
    }
}

/// The georeferencing of a `Geographic` product: `latitude_resolution` and
/// `longitude_resolution` (deg per pixel), the first pixel's outer corner at the
/// `Spatial_Domain/Bounding_Coordinates`' `west_bounding_coordinate` and
/// `north_bounding_coordinate` (deg).
fn geographic_cartography(
    label: &Label,
    cart: Node,
    geographic: Node,
    model: Node,
    radius_m: f64,
) -> Result<Geo, TerrainError> {
    let lon_res = label.degrees(label.need(geographic, "longitude_resolution")?, false)?;
    let lat_res = label.degrees(label.need(geographic, "latitude_resolution")?, false)?;
    check_pixel_sizes(label, geographic, "resolution", lon_res, lat_res)?;
    let bounds = label.need(label.need(cart, "Spatial_Domain")?, "Bounding_Coordinates")?;
    let west = label.degrees(label.need(bounds, "west_bounding_coordinate")?, false)?;
    let north = label.degrees(label.need(bounds, "north_bounding_coordinate")?, false)?;
    check_positive_east(label, model)?;
    Ok(Geo {
        origin: (west + lon_res / 2.0, north - lat_res / 2.0),
        cell: (lon_res, lat_res),
        radius_m,
        degrees: Some(element_path(geographic)),
    })
}

/// Reads a PDS4 DEM from its XML label (the data file is named in the label).
///
/// # Errors
/// [`TerrainError::Io`] when a file cannot be read; [`TerrainError::Format`] naming the XML
/// element (by its path from the root) that is missing or has a value saltus does not read: a
/// label that is not XML or larger than 1 MiB, no 2-D image array, a data type other than those
/// above, an axis order other than Last Index Fastest, a map projection other than
/// equirectangular and polar stereographic, geographic coordinates, or an image that does not
/// fit in its data file.
pub fn read_pds4(path: &Path) -> Result<Grid, TerrainError> {
    let (grid, geo) = read(path, None)?;
    match geo.degrees {
        None => Ok(grid),
        Some(why) => Err(Label { path }.err(format!(
            "{why}: the product is in longitude and latitude degrees, not metres, where this \
             reader needs projected metres: `saltus plan`, `saltus run`, `saltus slice` and \
             `saltus batch` read geographic DEMs (in a local east-north-up frame); elsewhere \
             reproject it (gdalwarp -t_srs with an equirectangular or polar stereographic SRS)"
        ))),
    }
}

/// Reads a PDS4 DEM in projected metres or in longitude and latitude degrees (a `Geographic`
/// coordinate system, or a `Planar` one whose pixel sizes are in deg/pixel, its corner then in
/// degrees too) with the body's radius of its `Geodetic_Model`, of only the part under
/// `window`: its [`DemWindow::projected`] for a product in metres, its
/// [`DemWindow::geographic`] for one in degrees. Only the image's rows under it are read, and
/// of each only its columns (a window of the DEM, as a GeoTIFF's corridor is: the samples of
/// the whole product at the same positions, bit for bit).
///
/// # Errors
/// As [`read_pds4`], except that degrees are read, and a [`TerrainError::Format`] giving the
/// DEM's extent when the window misses it.
pub fn read_pds4_dem_window(path: &Path, window: Option<&DemWindow>) -> Result<Dem, TerrainError> {
    let (grid, geo) = read(path, window)?;
    crate::geographic::as_dem(path, grid, geo.degrees_radius_m())
}

/// The grid of a PDS4 product (with `window`, of only the part under it: its
/// [`DemWindow::projected`] for a product in metres, its [`DemWindow::geographic`] for one in
/// degrees), and its georeferencing.
fn read(path: &Path, window: Option<&DemWindow>) -> Result<(Grid, Geo), TerrainError> {
    let label = Label { path };
    let (head, len) = read_head(path)?;
    if len > MAX_LABEL_BYTES as u64 {
        return Err(label.err(format!(
            "the label has {len} bytes; at most {MAX_LABEL_BYTES} are read (is this the data \
             file? open the .xml label)"
        )));
    }
    let xml = std::str::from_utf8(&head)
        .map_err(|e| label.err(format!("not UTF-8 text ({e}); expected an XML label")))?;
    let doc = Document::parse(xml).map_err(|e| label.err(format!("not well-formed XML: {e}")))?;
    let root = doc.root_element();
    if !root.tag_name().name().starts_with("Product_") {
        return Err(label.err(format!(
            "the root element is {}; expected a PDS4 product (Product_Observational)",
            root.tag_name().name()
        )));
    }
    let area = label.need(root, "File_Area_Observational")?;
    let data_path = data_path_of(&label, area)?;
    let (array, offset) = image_array(&label, area)?;
    let (rows, cols) = axis_sizes(&label, array)?;
    let element = label.need(array, "Element_Array")?;
    let type_node = label.need(element, "data_type")?;
    let format = data_type(label.text(type_node)).ok_or_else(|| {
        label.err(format!(
            "{} is \"{}\"; expected IEEE754LSBSingle, IEEE754MSBSingle, IEEE754LSBDouble, \
             IEEE754MSBDouble, SignedByte, UnsignedByte, or Signed/Unsigned LSB2, MSB2, LSB4, \
             MSB4",
            element_path(type_node),
            label.text(type_node)
        ))
    })?;
    let scale = label.child(element, "scaling_factor").map(|n| label.number(n)).transpose()?;
    let add = label.child(element, "value_offset").map(|n| label.number(n)).transpose()?;
    let (scale, add) = (scale.unwrap_or(1.0), add.unwrap_or(0.0));
    if scale == 0.0 {
        return Err(label.err(format!(
            "{}/scaling_factor is 0; expected a non-zero factor",
            element_path(element)
        )));
    }
    let special = Specials::read(&label, array)?;
    let geo = cartography(&label, &doc)?;
    let lines = Layout::lines(offset, (cols, rows), format.bytes, (0, 0))
        .ok_or_else(|| label.err("a line of the image does not fit in memory"))?;
    let image =
        Image { label: path, path: &data_path, layout: lines, origin: geo.origin, cell: geo.cell };
    let radius = geo.degrees_radius_m();
    let part = image.part(window, radius);
    let what = || {
        format!(
            "a {cols} x {rows} image of {} from byte {offset} ({}/offset)",
            label.text(type_node),
            element_path(array)
        )
    };
    let missed = |w: &Extent, dem: &Extent| label.err(missed(w, dem, radius));
    let grid = image.grid(part.as_ref(), &what, &missed, |b| {
        // The ISIS special flag of `decode` is not PDS4's: Special_Constants says which values
        // are holes.
        let raw = format.decode(b).map_or(f64::NAN, |(v, _)| v);
        (!special.is_hole(raw)).then_some(raw * scale + add)
    })?;
    Ok((grid, geo))
}

/// Checks that `node`, if given, reads `expected` (in any case).
fn check_optional_text(
    label: &Label,
    node: Option<Node>,
    expected: &str,
) -> Result<(), TerrainError> {
    match node {
        Some(n) if !label.text(n).eq_ignore_ascii_case(expected) => Err(label.err(format!(
            "{} is \"{}\"; expected {expected}",
            element_path(n),
            label.text(n)
        ))),
        _ => Ok(()),
    }
}

/// The data file that `area`'s File names, beside the label.
fn data_path_of(label: &Label, area: Node) -> Result<PathBuf, TerrainError> {
    let file = label.need(area, "File")?;
    let name_node = label.need(file, "file_name")?;
    let name = label.text(name_node);
    if name.is_empty() || name.contains(['/', '\\']) {
        return Err(label.err(format!(
            "{} is \"{name}\"; expected the name of a file beside the label",
            element_path(name_node)
        )));
    }
    Ok(data_file(label.path, name))
}

/// The 2-D image array of `area`, checked to have two axes, the last index fastest, and the
/// byte offset of its data.
fn image_array<'a, 'i>(
    label: &Label,
    area: Node<'a, 'i>,
) -> Result<(Node<'a, 'i>, u64), TerrainError> {
    let array = ["Array_2D_Image", "Array_2D_Map", "Array_3D_Image"]
        .into_iter()
        .find_map(|n| label.child(area, n))
        .ok_or_else(|| {
            let other = area
                .children()
                .find(|c| c.is_element() && c.tag_name().name().starts_with("Array"))
                .map(|c| format!(" (it has {}, which is not read)", c.tag_name().name()))
                .unwrap_or_default();
            label.err(format!(
                "{} has no Array_2D_Image{other}; expected a single-band 2-D image",
                element_path(area)
            ))
        })?;
    let offset = label.count(label.need(array, "offset")?, 0)? as u64;
    let axes = label.need(array, "axes")?;
    let want = if array.tag_name().name() == "Array_3D_Image" { 3 } else { 2 };
    if label.count(axes, 0)? != want {
        return Err(label.err(format!(
            "{} is {}; expected {want}",
            element_path(axes),
            label.text(axes)
        )));
    }
    let order = label.child(array, "axis_index_order");
    check_optional_text(label, order, "Last Index Fastest")?;
    Ok((array, offset))
}

/// The (lines, samples) of the array's `Axis_Array`s: `Line` first, `Sample` fastest (in a
/// 3-D array, and a `Band` of 1 element anywhere in the order: the same layout).
fn axis_sizes(label: &Label, array: Node) -> Result<(usize, usize), TerrainError> {
    let three_d = array.tag_name().name() == "Array_3D_Image";
    let (mut line, mut sample, mut band) = (None, None, None);
    for axis in array.children().filter(|c| c.is_element() && c.tag_name().name() == "Axis_Array") {
        let name_node = label.need(axis, "axis_name")?;
        let elements = label.count(label.need(axis, "elements")?, 1)?;
        let seq_node = label.need(axis, "sequence_number")?;
        let seq = label.count(seq_node, 1)?;
        let slot = match label.text(name_node).to_ascii_lowercase().as_str() {
            "line" => &mut line,
            "sample" => &mut sample,
            "band" if three_d && elements == 1 => &mut band,
            "band" if three_d => {
                return Err(label.err(format!(
                    "{} has {elements} bands; expected a single-band image",
                    element_path(array)
                )));
            }
            other => {
                return Err(label.err(format!(
                    "{} is \"{other}\"; expected Line or Sample{}",
                    element_path(name_node),
                    if three_d { " (or a Band of 1 element)" } else { "" }
                )));
            }
        };
        *slot = Some((elements, seq, seq_node, label.text(name_node)));
    }
    let (Some(line), Some(sample), true) = (line, sample, band.is_some() == three_d) else {
        return Err(label.err(format!(
            "{} needs an Axis_Array named Line and one named Sample{}",
            element_path(array),
            if three_d { ", and one named Band (of 1 element)" } else { "" }
        )));
    };
    // Where Line and Sample stand around the band: one band lays out as a 2-D image.
    let band_seq = band.map_or(0, |(_, seq, _, _)| seq);
    let wants = [
        (line, if band_seq == 1 { 2 } else { 1 }),
        (sample, if band_seq == 3 { 2 } else { 3 - usize::from(!three_d) }),
    ];
    for ((_, seq, seq_node, name), want) in wants {
        if seq != want {
            return Err(label.err(format!(
                "{} of axis {name} is {seq}; expected {want} (lines first, samples fastest)",
                element_path(seq_node),
            )));
        }
    }
    Ok((line.0, sample.0))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the readers' positions and heights are exact")]

    use super::*;
    use crate::geographic::GeoExtent;
    use crate::test_support::{dir, format_error, save};

    /// The cartography class of a map-projected product.
    fn cart(projection: &str, res: &str, ulx: &str, uly: &str) -> String {
        let params = if projection == "Polar Stereographic" {
            "<cart:Polar_Stereographic><cart:straight_vertical_longitude_from_pole unit=\"deg\">0\
             </cart:straight_vertical_longitude_from_pole><cart:latitude_of_projection_origin \
             unit=\"deg\">-90</cart:latitude_of_projection_origin></cart:Polar_Stereographic>"
        } else {
            "<cart:Equirectangular><cart:standard_parallel_1 unit=\"deg\">0\
             </cart:standard_parallel_1></cart:Equirectangular>"
        };
        format!(
            "<Discipline_Area><cart:Cartography>\n\
             <cart:Spatial_Domain><cart:Bounding_Coordinates/></cart:Spatial_Domain>\n\
             <cart:Spatial_Reference_Information><cart:Horizontal_Coordinate_System_Definition>\n\
             <cart:Planar><cart:Map_Projection>\n\
             <cart:map_projection_name>{projection}</cart:map_projection_name>{params}\n\
             </cart:Map_Projection><cart:Planar_Coordinate_Information>\n\
             <cart:planar_coordinate_encoding_method>Coordinate Pair\
             </cart:planar_coordinate_encoding_method>\n\
             <cart:Coordinate_Representation>{res}</cart:Coordinate_Representation>\n\
             </cart:Planar_Coordinate_Information><cart:Geo_Transformation>\n\
             <cart:upperleft_corner_x unit=\"m\">{ulx}</cart:upperleft_corner_x>\n\
             <cart:upperleft_corner_y unit=\"km\">{uly}</cart:upperleft_corner_y>\n\
             </cart:Geo_Transformation></cart:Planar>\n\
             <cart:Geodetic_Model><cart:latitude_type>Planetocentric</cart:latitude_type>\n\
             <cart:a_axis_radius unit=\"km\">3396.19</cart:a_axis_radius></cart:Geodetic_Model>\n\
             </cart:Horizontal_Coordinate_System_Definition></cart:Spatial_Reference_Information>\n\
             </cart:Cartography></Discipline_Area>"
        )
    }

    /// A PDS4 label for `lines` x `samples` samples of `data_type` at byte `offset` of
    /// `file`, with `extra` inside the Array_2D_Image and `cartography` in the Observation_Area.
    fn label(
        file: &str,
        offset: usize,
        lines: usize,
        samples: usize,
        element: &str,
        extra: &str,
        cartography: &str,
    ) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <Product_Observational xmlns=\"http://pds.nasa.gov/pds4/pds/v1\" \
             xmlns:cart=\"http://pds.nasa.gov/pds4/cart/v1\">\n\
             <Identification_Area><logical_identifier>urn:nasa:pds:test:dem</logical_identifier>\
             </Identification_Area>\n\
             <Observation_Area>{cartography}</Observation_Area>\n\
             <File_Area_Observational>\n\
             <File><file_name>{file}</file_name></File>\n\
             <Array_2D_Image>\n\
             <offset unit=\"byte\">{offset}</offset>\n<axes>2</axes>\n\
             <axis_index_order>Last Index Fastest</axis_index_order>\n\
             <Element_Array>{element}</Element_Array>\n\
             <Axis_Array><axis_name>Line</axis_name><elements>{lines}</elements>\
             <sequence_number>1</sequence_number></Axis_Array>\n\
             <Axis_Array><axis_name>Sample</axis_name><elements>{samples}</elements>\
             <sequence_number>2</sequence_number></Axis_Array>\n{extra}\
             </Array_2D_Image>\n</File_Area_Observational>\n</Product_Observational>\n"
        )
    }

    /// The data type of float32 little-endian samples.
    const F32_TYPE: &str = "<data_type>IEEE754LSBSingle</data_type>";
    const RES_1M: &str = "<cart:pixel_resolution_x unit=\"m/pixel\">1.0</cart:pixel_resolution_x>\
         <cart:pixel_resolution_y unit=\"m/pixel\">1.0</cart:pixel_resolution_y>";

    #[test]
    fn an_lsb_single_product_reads_sample_for_sample_with_its_special_constants() {
        let d = dir();
        let z: [f32; 12] = [
            -4100.25,
            -4100.5,
            -3.402_822_7e38,
            -4099.75,
            -4102.0,
            -4100.0,
            -4098.5,
            -9999.0,
            -4096.0,
            -4100.125,
            -4101.5,
            -4103.0,
        ];
        let mut data = vec![0xEE; 5]; // bytes before the array
        data.extend(z.iter().flat_map(|v| v.to_le_bytes()));
        save(&d, "dem.img", &data);
        let xml = label(
            "dem.img",
            5,
            3,
            4,
            "<data_type>IEEE754LSBSingle</data_type><unit>m</unit>",
            "<Special_Constants><missing_constant>-3.4028227e+38</missing_constant>\
             <invalid_constant>-9999</invalid_constant></Special_Constants>\n",
            &cart("Equirectangular", RES_1M, "-10001.0", "-1789.482"),
        );
        let path = save(&d, "dem.xml", xml.as_bytes());
        let g = read_pds4(&path).unwrap();
        // The upper-left corner is the first pixel's outer corner; its centre is half in.
        crate::test_support::check_4x3_grid(&g, &z, [2, 7]);
        // Loaded by extension too.
        assert!(matches!(
            crate::Terrain::load(&path, &crate::LoadOptions::default()),
            Ok(crate::Terrain::Grid(_))
        ));
    }

    #[test]
    fn integer_and_double_types_are_scaled_and_polar_km_resolutions_read() {
        let d = dir();
        let raw: [i16; 6] = [-32768, 0, 1, -2, 32767, 100];
        save(&d, "s.dat", &raw.iter().flat_map(|v| v.to_be_bytes()).collect::<Vec<_>>());
        let res = "<cart:pixel_resolution_x unit=\"km/pixel\">0.02</cart:pixel_resolution_x>";
        let xml = label(
            "s.dat",
            0,
            2,
            3,
            "<data_type>SignedMSB2</data_type><scaling_factor>0.5</scaling_factor>\
             <value_offset>-1000</value_offset>",
            "<Special_Constants><missing_constant>-32768</missing_constant>\
             <high_representation_saturation>32767</high_representation_saturation>\
             </Special_Constants>\n",
            &cart("Polar Stereographic", res, "-60", "0.04"),
        );
        let g = read_pds4(&save(&d, "s.xml", xml.as_bytes())).unwrap();
        assert_eq!((g.dx_m, g.dy_m), (20.0, 20.0));
        assert_eq!(g.position(0, 0), (-50.0, 30.0));
        let want = [None, Some(-1000.0), Some(-999.5), Some(-1001.0), None, Some(-950.0)];
        for (k, w) in want.iter().enumerate() {
            assert_eq!(g.height(k % 3, k / 3), *w, "sample {k}");
        }

        for (name, bytes) in [
            (
                "IEEE754MSBDouble",
                [1.5f64, -2.25, 3.0, 4.0].iter().flat_map(|v| v.to_be_bytes()).collect::<Vec<_>>(),
            ),
            (
                "IEEE754LSBDouble",
                [1.5f64, -2.25, 3.0, 4.0].iter().flat_map(|v| v.to_le_bytes()).collect(),
            ),
            (
                "IEEE754MSBSingle",
                [1.5f32, -2.25, 3.0, 4.0].iter().flat_map(|v| v.to_be_bytes()).collect(),
            ),
            ("SignedLSB2", [3i16, -2, 1, 4].iter().flat_map(|v| v.to_le_bytes()).collect()),
            ("UnsignedMSB2", [3u16, 2, 1, 4].iter().flat_map(|v| v.to_be_bytes()).collect()),
            ("SignedMSB4", [3i32, -2, 1, 4].iter().flat_map(|v| v.to_be_bytes()).collect()),
            ("UnsignedByte", vec![3u8, 2, 1, 4]),
            ("SignedByte", vec![3u8, 0xFE, 1, 4]),
        ] {
            save(&d, "t.img", &bytes);
            let xml = label(
                "t.img",
                0,
                2,
                2,
                &format!("<data_type>{name}</data_type>"),
                "",
                &cart("Equirectangular", RES_1M, "0", "0.002"),
            );
            let g = read_pds4(&save(&d, "t.xml", xml.as_bytes())).unwrap();
            let first = if name.starts_with("IEEE") { 1.5 } else { 3.0 };
            let second = match name {
                "UnsignedMSB2" | "UnsignedByte" => 2.0,
                n if n.starts_with("IEEE") => -2.25,
                _ => -2.0,
            };
            assert_eq!(
                (g.height(0, 0), g.height(1, 0), g.height(1, 1)),
                (Some(first), Some(second), Some(4.0)),
                "{name}"
            );
        }
    }

    #[test]
    fn bad_labels_name_the_element() {
        let d = dir();
        save(&d, "b.img", &[0u8; 64]);
        let good_cart = cart("Equirectangular", RES_1M, "0", "0.002");
        let check = |xml: String, wants: &[&str]| {
            let path = save(&d, "b.xml", xml.as_bytes());
            let m = format_error(&path, read_pds4(&path));
            for w in wants {
                assert!(m.contains(w), "{m:?} should contain {w:?}");
            }
        };
        check(
            label("b.img", 0, 2, 2, "<data_type>ComplexLSB8</data_type>", "", &good_cart),
            &[
                "Product_Observational/File_Area_Observational/Array_2D_Image/Element_Array/data_type",
                "ComplexLSB8",
            ],
        );
        check(
            label("b.img", 0, 2, 2, F32_TYPE, "", &cart("Sinusoidal", RES_1M, "0", "0")),
            &[
                "Cartography/Spatial_Reference_Information/Horizontal_Coordinate_System_Definition/Planar/Map_Projection/map_projection_name",
                "Sinusoidal",
            ],
        );
        let deg = "<cart:pixel_resolution_x unit=\"deg/pixel\">0.01</cart:pixel_resolution_x>";
        check(
            label("b.img", 0, 2, 2, F32_TYPE, "", &cart("Equirectangular", deg, "0", "0")),
            &["Geo_Transformation/upperleft_corner_x has unit \"m\"; expected deg"],
        );
        check(label("b.img", 0, 2, 2, F32_TYPE, "", ""), &["no Cartography"]);
        check(label("b.img", 0, 2, 2, "", "", &good_cart), &["Element_Array has no data_type"]);
        check(
            label(
                "b.img",
                0,
                2,
                2,
                F32_TYPE,
                "<Special_Constants><missing_constant>lots</missing_constant></Special_Constants>",
                &good_cart,
            ),
            &["Array_2D_Image/Special_Constants/missing_constant is \"lots\""],
        );
        check(
            label("b.img", 0, 2, 2, F32_TYPE, "", &good_cart)
                .replace("Last Index Fastest", "First Index Fastest"),
            &["axis_index_order"],
        );
        check(
            label("b.img", 0, 2, 2, F32_TYPE, "", &good_cart)
                .replace("<axes>2</axes>", "<axes>3</axes>"),
            &["Array_2D_Image/axes is 3"],
        );
        // A truncated data file: the error names the data file, and the label's element.
        let path = save(&d, "b.xml", label("b.img", 60, 2, 2, F32_TYPE, "", &good_cart).as_bytes());
        let m = format_error(&d.path().join("b.img"), read_pds4(&path));
        assert!(
            m.contains("64 bytes")
                && m.contains("truncated")
                && m.contains("Array_2D_Image/offset"),
            "{m}"
        );
        check("<Product_Observational><unclosed>".to_owned(), &["not well-formed XML"]);
        check("<html/>".to_owned(), &["root element is html"]);
        check(
            label("b.img", 0, 2, 2, F32_TYPE, "", &good_cart)
                .replace("Array_2D_Image", "Array_3D_Spectrum"),
            &[
                "File_Area_Observational has no Array_2D_Image (it has Array_3D_Spectrum, which is not read)",
            ],
        );
        check(
            label("b.img", 0, 2, 2, F32_TYPE, "", &good_cart)
                .replace("Array_2D_Image", "Array_3D_Image"),
            &["Array_3D_Image/axes is 2; expected 3"],
        );
        let three_d = in_3d(&label("b.img", 0, 2, 2, F32_TYPE, "", &good_cart), 1);
        check(
            three_d.replace("<elements>1</elements>", "<elements>2</elements>"),
            &["Array_3D_Image has 2 bands; expected a single-band image"],
        );
        check(
            three_d.replace("<axis_name>Band</axis_name>", "<axis_name>Time</axis_name>"),
            &["axis_name is \"time\"; expected Line or Sample (or a Band of 1 element)"],
        );
    }

    /// `label`, an `Array_2D_Image`, as the `Array_3D_Image` of one band with the band's axis
    /// at `band_seq` (1 first, 3 fastest), as GDAL's PDS4 driver writes it (band first).
    fn in_3d(label: &str, band_seq: usize) -> String {
        let (line, sample) = match band_seq {
            1 => (2, 3),
            2 => (1, 3),
            _ => (1, 2),
        };
        // The first sequence number after the axis's name becomes `seq`.
        let renumber = |text: &str, axis: &str, from: usize, seq: usize| {
            let (before, after) = text.split_once(axis).unwrap();
            let old = format!("<sequence_number>{from}</sequence_number>");
            let new = format!("<sequence_number>{seq}</sequence_number>");
            format!("{before}{axis}{}", after.replacen(&old, &new, 1))
        };
        let band = format!(
            "<Axis_Array><axis_name>Band</axis_name><elements>1</elements>\
             <sequence_number>{band_seq}</sequence_number></Axis_Array>\n<Axis_Array>\
             <axis_name>Line</axis_name>"
        );
        let text = label
            .replace("Array_2D_Image>", "Array_3D_Image>")
            .replace("<axes>2</axes>", "<axes>3</axes>")
            .replace("<Axis_Array><axis_name>Line</axis_name>", &band);
        let text = renumber(&text, "<axis_name>Line</axis_name>", 1, line);
        renumber(&text, "<axis_name>Sample</axis_name>", 2, sample)
    }

    #[test]
    fn a_single_band_array_3d_image_reads_as_its_2d_image() {
        let d = dir();
        let z: [f32; 6] = [1.0, 2.0, -9999.0, 4.0, 5.0, 6.5];
        save(&d, "dem.img", &z.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
        let holes =
            "<Special_Constants><missing_constant>-9999</missing_constant></Special_Constants>\n";
        let two_d = label(
            "dem.img",
            0,
            2,
            3,
            F32_TYPE,
            holes,
            &cart("Equirectangular", RES_1M, "0.0", "0.0"),
        );
        let want = read_pds4(&save(&d, "dem.xml", two_d.as_bytes())).unwrap();
        for band_seq in 1..=3 {
            let xml = in_3d(&two_d, band_seq);
            assert!(xml.contains("<axes>3</axes>") && xml.contains("<axis_name>Band"), "{xml}");
            let path = save(&d, &format!("dem-{band_seq}.xml"), xml.as_bytes());
            let got = read_pds4(&path).unwrap();
            let samples = |g: &Grid| {
                let heights = (0..g.rows).flat_map(|r| (0..g.cols).map(move |c| (c, r)));
                (
                    g.cols,
                    g.rows,
                    g.position(0, 0),
                    g.dx_m,
                    g.dy_m,
                    heights.map(|(c, r)| g.height(c, r)).collect::<Vec<_>>(),
                )
            };
            assert_eq!(samples(&got), samples(&want), "band axis at {band_seq}");
        }
        // The samples' axis out of its place: refused, naming the axis.
        let swapped = in_3d(&two_d, 1).replace(
            "<sequence_number>3</sequence_number>",
            "<sequence_number>4</sequence_number>",
        );
        let path = save(&d, "swapped.xml", swapped.as_bytes());
        let m = format_error(&path, read_pds4(&path));
        assert!(m.contains("of axis Sample is 4; expected 3"), "{m}");
    }

    /// The cartography class of a product in longitude and latitude: `Geographic` with
    /// resolutions of `step` deg, the outer corner at (`west`, `north`), and `model` inside the
    /// Geodetic_Model.
    fn geographic_cart(step: f64, (west, north): (f64, f64), model: &str) -> String {
        format!(
            "<Discipline_Area><cart:Cartography>\n\
             <cart:Spatial_Domain><cart:Bounding_Coordinates>\n\
             <cart:west_bounding_coordinate unit=\"deg\">{west:?}</cart:west_bounding_coordinate>\n\
             <cart:north_bounding_coordinate unit=\"deg\">{north:?}</cart:north_bounding_coordinate>\n\
             </cart:Bounding_Coordinates></cart:Spatial_Domain>\n\
             <cart:Spatial_Reference_Information><cart:Horizontal_Coordinate_System_Definition>\n\
             <cart:Geographic><cart:latitude_resolution unit=\"deg\">{step:?}</cart:latitude_resolution>\n\
             <cart:longitude_resolution unit=\"deg\">{step:?}</cart:longitude_resolution>\n\
             </cart:Geographic><cart:Geodetic_Model>{model}</cart:Geodetic_Model>\n\
             </cart:Horizontal_Coordinate_System_Definition></cart:Spatial_Reference_Information>\n\
             </cart:Cartography></Discipline_Area>"
        )
    }

    #[test]
    fn a_windowed_read_gives_the_window_of_the_whole_product_to_the_bit() {
        use crate::test_support::{mars_samples, message};
        let d = dir();
        let n = 41;
        let ((lon0, lat0), step, _, z) = mars_samples(n);
        let mut bytes = vec![7u8; 24];
        bytes.extend(z.iter().flat_map(|v| v.to_le_bytes()));
        save(&d, "w.img", &bytes);
        let corner = (lon0 - step / 2.0, lat0 + step / 2.0);
        let radius = "<cart:a_axis_radius unit=\"km\">3396.19</cart:a_axis_radius>\
                      <cart:longitude_direction>Positive East</cart:longitude_direction>";
        let geographic = geographic_cart(step, corner, radius);
        let projected = cart("Equirectangular", RES_1M, "-10001.0", "-1789.482");
        for cartography in [geographic, projected] {
            let xml = label("w.img", 24, n, n, F32_TYPE, "", &cartography);
            let path = save(&d, "w.xml", xml.as_bytes());
            let whole = match read_pds4_dem_window(&path, None).unwrap() {
                Dem::Geographic(g) => g.grid,
                Dem::Projected(crate::Terrain::Grid(g)) => g,
                Dem::Projected(_) => panic!("a mesh"),
            };
            let e = whole.extent();
            let (w, h) = (e.x_max_m - e.x_min_m, e.y_max_m - e.y_min_m);
            for (fx, fy, fw, fh) in [
                (0.3, 0.2, 0.2, 0.3),
                (0.0, 0.0, 0.05, 0.05),
                (-0.5, 0.7, 0.9, 0.9),
                (-1.0, -1.0, 3.0, 3.0),
            ] {
                let part = Extent {
                    x_min_m: e.x_min_m + fx * w,
                    x_max_m: e.x_min_m + (fx + fw) * w,
                    y_min_m: e.y_min_m + fy * h,
                    y_max_m: e.y_min_m + (fy + fh) * h,
                };
                let region = move |_: f64, _: &GeoExtent| GeoExtent::of_grid(&part);
                let window = DemWindow { projected: part, geographic: &region };
                let got = match read_pds4_dem_window(&path, Some(&window)).unwrap() {
                    Dem::Geographic(g) => g.grid,
                    Dem::Projected(crate::Terrain::Grid(g)) => g,
                    Dem::Projected(_) => panic!("a mesh"),
                };
                assert_eq!(Some(&got), whole.window(&part).as_ref(), "{part}");
                assert_eq!(got.dem_extent(), whole.extent());
            }
            let away = Extent { x_min_m: e.x_max_m + w, x_max_m: e.x_max_m + 2.0 * w, ..e };
            let region = move |_: f64, _: &GeoExtent| GeoExtent::of_grid(&away);
            let window = DemWindow { projected: away, geographic: &region };
            let Err(err) = read_pds4_dem_window(&path, Some(&window)) else { panic!("missed") };
            assert!(message(&err).contains("is outside the DEM"), "{err}");
        }
        // A window of a truncated product is refused as a whole read refuses it.
        save(&d, "w.img", &bytes[..bytes.len() - 4]);
        let xml =
            label("w.img", 24, n, n, F32_TYPE, "", &cart("Equirectangular", RES_1M, "0", "0"));
        let path = save(&d, "w.xml", xml.as_bytes());
        let e = Extent { x_min_m: 0.0, x_max_m: 1.0, y_min_m: -1.0, y_max_m: 0.0 };
        let region = move |_: f64, _: &GeoExtent| GeoExtent::of_grid(&e);
        let window = DemWindow { projected: e, geographic: &region };
        let Err(err) = read_pds4_dem_window(&path, Some(&window)) else { panic!("truncated") };
        assert!(message(&err).contains("truncated"), "{err}");
    }

    #[test]
    fn a_geographic_product_reads_in_degrees_with_the_body_radius() {
        use crate::test_support::{MARS_M, check_geographic, mars_samples, message};
        let d = dir();
        let n = 11;
        let ((lon0, lat0), step, height, z) = mars_samples(n);
        save(&d, "g.img", &z.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<_>>());
        let corner = (lon0 - step / 2.0, lat0 + step / 2.0);
        let radius = "<cart:a_axis_radius unit=\"km\">3396.19</cart:a_axis_radius>\
                      <cart:longitude_direction>Positive East</cart:longitude_direction>";
        // Geographic, and Planar with its pixel sizes and corner in degrees: the same grid.
        let deg_res = format!(
            "<cart:pixel_resolution_x unit=\"deg/pixel\">{step:?}</cart:pixel_resolution_x>"
        );
        let planar = cart("Equirectangular", &deg_res, &format!("{:?}", corner.0), "0")
            .replace("unit=\"m\">", "unit=\"deg\">")
            .replace(
                "unit=\"km\">0</cart:upperleft_corner_y>",
                &format!("unit=\"deg\">{:?}</cart:upperleft_corner_y>", corner.1),
            );
        for cartography in [geographic_cart(step, corner, radius), planar] {
            let xml = label("g.img", 0, n, n, F32_TYPE, "", &cartography);
            let path = save(&d, "g.xml", xml.as_bytes());
            let Ok(Dem::Geographic(dem)) = read_pds4_dem_window(&path, None) else {
                panic!("{xml}")
            };
            assert!((dem.radius_m - MARS_M).abs() < 1e-6);
            let dem = crate::GeographicDem { radius_m: MARS_M, ..dem };
            check_geographic(&dem, (lon0, lat0), step, &height);
            // The projected reader refuses it, naming why.
            let m = format_error(&path, read_pds4(&path));
            assert!(m.contains("longitude and latitude degrees") && m.contains("saltus plan"));
            // Through the loader.
            let loaded = crate::Dem::open(&path, &crate::LoadOptions::default(), None);
            assert!(matches!(loaded, Ok(Dem::Geographic(_))));
        }
        // No radius, or longitudes growing westward: errors naming the element.
        for (model, want) in [
            (
                "<cart:latitude_type>Planetocentric</cart:latitude_type>",
                "Geodetic_Model has no \
              a_axis_radius (or semi_major_radius)",
            ),
            (
                "<cart:semi_major_radius unit=\"m\">3396190</cart:semi_major_radius>\
                 <cart:longitude_direction>Positive West</cart:longitude_direction>",
                "Geodetic_Model/longitude_direction is \"Positive West\"",
            ),
        ] {
            let xml = label("g.img", 0, n, n, F32_TYPE, "", &geographic_cart(step, corner, model));
            let path = save(&d, "g.xml", xml.as_bytes());
            let e = read_pds4_dem_window(&path, None).err().unwrap();
            assert!(message(&e).contains(want), "{e}");
        }
    }

    #[test]
    fn a_huge_claimed_size_is_refused_before_allocating() {
        let d = dir();
        save(&d, "h.img", &[0u8; 16]);
        let good_cart = cart("Equirectangular", RES_1M, "0", "0.002");
        for (lines, samples, want) in
            [(4_000_000_000usize, 4_000_000_000usize, "at most"), (16_000, 16_000, "truncated")]
        {
            let path = save(
                &d,
                "h.xml",
                label("h.img", 0, lines, samples, F32_TYPE, "", &good_cart).as_bytes(),
            );
            let named = if want == "truncated" { d.path().join("h.img") } else { path.clone() };
            let problem = crate::test_support::format_problem(&named, read_pds4(&path));
            match &problem {
                FormatProblem::TooLarge { cols, rows, max } => {
                    assert_eq!(
                        (*cols, *rows, *max, want),
                        (samples, lines, crate::MAX_SAMPLES, "at most")
                    );
                }
                FormatProblem::Truncated { file_bytes, .. } => {
                    assert_eq!((*file_bytes, want), (16, "truncated"));
                }
                other => panic!("{other:?} for {lines} x {samples}"),
            }
            assert!(problem.to_string().contains(want), "{problem}");
        }
        let path = save(
            &d,
            "h.xml",
            label("h.img", 0, 2, 2, F32_TYPE, "", &good_cart)
                .replace("<elements>2</elements>", "<elements>99999999999999999999999</elements>")
                .as_bytes(),
        );
        assert!(format_error(&path, read_pds4(&path)).contains("elements"));
    }

    #[test]
    fn truncated_and_corrupted_products_never_panic() {
        let d = dir();
        let z: Vec<u8> = (0..16u8).flat_map(|v| f32::from(v).to_le_bytes()).collect();
        save(&d, "c.img", &z);
        let xml = label(
            "c.img",
            0,
            4,
            4,
            "<data_type>IEEE754LSBSingle</data_type>",
            "<Special_Constants><missing_constant>0x7FC00000</missing_constant></Special_Constants>",
            &cart("Equirectangular", RES_1M, "0", "0.004"),
        );
        let xml = xml.as_bytes();
        assert!(read_pds4(&save(&d, "c.xml", xml)).is_ok());
        for cut in (0..xml.len()).step_by(7) {
            let _ = read_pds4(&save(&d, "c.xml", &xml[..cut]));
        }
        for i in 0..xml.len() {
            let mut bad = xml.to_vec();
            bad[i] ^= 0x5A;
            let _ = read_pds4(&save(&d, "c.xml", &bad));
        }
        save(&d, "c.img", &z[..30]);
        assert!(read_pds4(&save(&d, "c.xml", xml)).is_err());
    }
}
