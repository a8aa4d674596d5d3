//! The fixtures several saltus tests build by hand otherwise (issue 36). A dev-dependency only,
//! with no saltus crate among its dependencies, so any crate's tests can use it.

use std::path::{Path, PathBuf};

/// The repository's root (where `configs/` and `assets/` are), from this crate's own directory
/// `crates/testkit`.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The header of the rule tests' scenario: mission `m1` on `ground.obj` from (1, 0, 0) to
/// (19, 0, 0) under Mars gravity, each line ending in a newline.
pub const SCENARIO_HEAD: &str = r#"name = "m1"
terrain = "ground.obj"
start = [1.0, 0.0, 0.0]
goal = [19.0, 0.0, 0.0]
gravity = 3.711
clearance = 0.05
snap_tolerance = 0.5
"#;

/// The forward rule of the rule tests' scenario: friction 0.5 (its cones from the friction
/// angle), both speed bounds 10 m/s.
pub const FRICTION_RULES: &str =
    "[rules.forward]\nfriction = 0.5\nmax_takeoff_speed = 10.0\nmax_landing_speed = 10.0\n";

/// A TIFF tag's value: its type, its count and its little-endian bytes.
pub type TiffField = (u16, u32, Vec<u8>);

/// Where [`tiff_file`] puts its data for these `entries`: after the 8-byte header, the IFD and
/// the values longer than 4 bytes.
pub fn tiff_data_offset(entries: &[(u16, TiffField)]) -> u32 {
    let ifd_len = 2 + 12 * entries.len() + 4;
    let values_len: usize = entries.iter().map(|e| e.1.2.len()).filter(|&l| l > 4).sum();
    (8 + ifd_len + values_len) as u32
}

/// A little-endian TIFF: the header, one IFD of `entries` (in the caller's order, which TIFF
/// wants sorted by tag; values of at most 4 bytes inline), the longer values, then `data`, at
/// [`tiff_data_offset`].
pub fn tiff_file(entries: &[(u16, TiffField)], data: &[u8]) -> Vec<u8> {
    let ifd_len = 2 + 12 * entries.len() + 4;
    let mut out = b"II*\0\x08\0\0\0".to_vec();
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    let mut values = Vec::new();
    for (tag, (ty, count, bytes)) in entries {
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
    out.extend_from_slice(data);
    out
}
