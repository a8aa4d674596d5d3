//! ESRI ASCII grids (`.asc`, "Arc/Info ASCII Grid"): a text header, then the heights row by
//! row, the northern row first.

use std::iter::Peekable;
use std::path::Path;

use crate::grid::{Grid, TerrainError};
use crate::reader::{MAX_SAMPLES, grid_error, io_error, same_text_value};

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

    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).peekable();
    let (header, header_lines) = read_header(path, &mut lines)?;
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
    let capacity = total.min(bytes.len() / 2 + 1);
    let z = read_heights(path, lines, (ncols, nrows), header.nodata, header_lines, capacity)?;

    let x0 = if x_corner { xll + dx / 2.0 } else { xll };
    let y_south = if y_corner { yll + dy / 2.0 } else { yll };
    let y0 = y_south + (nrows as f64 - 1.0) * dy;
    Grid::new(ncols, nrows, (x0, y0), (dx, dy), z.iter().map(|&v| (!v.is_nan()).then_some(v)))
        .map_err(|m| grid_error(path, m))
}

/// The error `message` on line `line` of `path`.
fn line_error(path: &Path, line: usize, message: String) -> TerrainError {
    TerrainError::format(path, format!("line {line}: {message}"))
}

/// Reads the header from the numbered `lines`, up to the first line of data (left in
/// `lines`): the keys and the number of the header's last line (0 without a header).
fn read_header<'t>(
    path: &Path,
    lines: &mut Peekable<impl Iterator<Item = (usize, &'t str)>>,
) -> Result<(AscHeader, usize), TerrainError> {
    let mut header = AscHeader::default();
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
        let value = tokens.next().ok_or_else(|| {
            line_error(
                path,
                n,
                format!("header key '{key}' has no value; expected '{key} <number>'"),
            )
        })?;
        if let Some(extra) = tokens.next() {
            return Err(line_error(
                path,
                n,
                format!("header key '{key}' has more than one value ('{extra}'); expected one"),
            ));
        }
        header.set_key(path, n, key, value)?;
    }
    Ok((header, header_lines))
}

impl AscHeader {
    /// Sets header key `key` (any case) to `value`, from line `n`.
    fn set_key(
        &mut self,
        path: &Path,
        n: usize,
        key: &str,
        value: &str,
    ) -> Result<(), TerrainError> {
        let err = |line: usize, message: String| line_error(path, line, message);
        let lower = key.to_ascii_lowercase();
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
            "ncols" => set(&mut self.ncols, count()?).ok_or_else(repeated)?,
            "nrows" => set(&mut self.nrows, count()?).ok_or_else(repeated)?,
            "xllcorner" | "xllcenter" | "xllcentre" | "yllcorner" | "yllcenter" | "yllcentre" => {
                let axis = &lower[..1];
                let corner = lower.ends_with("corner");
                let slot = if axis == "x" { &mut self.x } else { &mut self.y };
                match *slot {
                    Some((_, c)) if c == corner => return Err(repeated()),
                    Some(_) => {
                        return Err(both(&format!("{axis}llcorner"), &format!("{axis}llcenter")));
                    }
                    None => *slot = Some((number()?, corner)),
                }
            }
            "cellsize" => set(&mut self.cellsize, positive()?).ok_or_else(repeated)?,
            "dx" => set(&mut self.dx, positive()?).ok_or_else(repeated)?,
            "dy" => set(&mut self.dy, positive()?).ok_or_else(repeated)?,
            "nodata_value" => {
                let v = value
                    .parse::<f64>()
                    .map_err(|_| err(n, format!("{key} is '{value}'; expected a number")))?;
                set(&mut self.nodata, v).ok_or_else(repeated)?;
            }
            _ => {
                return Err(err(
                    n,
                    format!("unknown header key '{key}'; an ESRI ASCII grid header has {ASC_KEYS}"),
                ));
            }
        }
        Ok(())
    }
}

/// Reads the `ncols x nrows` heights from the numbered `lines` after the header (which ends on
/// line `header_lines`), NaN for holes (`nodata` and `nan`), into a vector of `capacity`.
fn read_heights<'t>(
    path: &Path,
    lines: impl Iterator<Item = (usize, &'t str)>,
    (ncols, nrows): (usize, usize),
    nodata: Option<f64>,
    header_lines: usize,
    capacity: usize,
) -> Result<Vec<f64>, TerrainError> {
    let err = |line: usize, message: String| line_error(path, line, message);
    let total = ncols * nrows;
    let mut z = Vec::with_capacity(capacity);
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
            let hole = v.is_nan() || nodata.is_some_and(|nd| same_text_value(v, nd));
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
    Ok(z)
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
    #![allow(clippy::float_cmp, reason = "the reader's positions and heights are exact")]

    use super::*;
    use crate::test_support::{dir, format_error, save};

    #[test]
    fn asc_corner_and_center_differ_by_half_a_cell() {
        let d = dir();
        let body = "1 2 3\n4 5 6\n";
        let corner = save(
            &d,
            "corner.asc",
            format!("ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 10\n{body}")
                .as_bytes(),
        );
        let center = save(
            &d,
            "center.asc",
            format!("NCOLS 3\nNROWS 2\nXLLCENTER 100\nYLLCENTER 200\nCELLSIZE 10\n{body}")
                .as_bytes(),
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
        let path = save(
            &d,
            "holes.asc",
            "ncols 4\nnrows 3\nxllcenter 0.0\nyllcenter 0.0\ndx 2\ndy 0.5\nNODATA_value -9999\n\
             1 2 -9999\n4\n5 6 7 8 -9999\n\n  nan\t10 12.5\n"
                .as_bytes(),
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
        let short = save(&d, "short.asc", format!("{header}1 2 3\n4 5\n").as_bytes());
        let m = format_error(&short, read_asc(&short));
        assert!(m.starts_with("line 7:") && m.contains("5 of the 6 values"), "{m}");
        let bad = save(&d, "bad.asc", format!("{header}1 2 3\n4 abc 6\n").as_bytes());
        let m = format_error(&bad, read_asc(&bad));
        assert!(m.starts_with("line 7:") && m.contains("expected 6 values") && m.contains("'abc'"));
        let long = save(&d, "long.asc", format!("{header}1 2 3\n4 5 6\n7\n").as_bytes());
        let m = format_error(&long, read_asc(&long));
        assert!(m.starts_with("line 8:") && m.contains("'7'"), "{m}");
        let inf = save(&d, "inf.asc", format!("{header}1 2 3\n4 5 1e999\n").as_bytes());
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
            let path = save(&d, &format!("h{i}.asc"), text.as_bytes());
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
        let path = save(&d, "huge.asc", text.as_bytes());
        assert!(format_error(&path, read_asc(&path)).contains("at most"));
        let text = "ncols 10000\nnrows 10000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n";
        let path = save(&d, "big.asc", text.as_bytes());
        assert!(format_error(&path, read_asc(&path)).contains("truncated"));
    }
}
