//! Writes the 20 000 x 20 000 float32 tiled GeoTIFF (1.6 GB) of the larger-than-memory
//! benchmark (BENCHMARKS.md). Ignored: run it by hand, with the output path in
//! `SALTUS_BIG_DEM` (under /tmp; never commit the file):
//!
//! ```sh
//! SALTUS_BIG_DEM=/tmp/big.tif cargo test --release -p saltus-terrain --test big_geotiff -- --ignored
//! ```
//!
//! Samples are 1 m apart, x from 0.5 to 19 999.5 m, y from 19 999.5 down to 0.5 m (the tie
//! point ties the north-west corner at (0, 20 000)); the height is a smooth swell,
//! z = 3 sin(x / 40) + 2 cos(y / 55) + x / 1000, m.

#![allow(clippy::unwrap_used, reason = "a generator that fails should stop loudly")]

use std::io::{BufWriter, Seek, Write};

const SIZE: u32 = 20_000;
const TILE: u32 = 256;

fn height(x: f64, y: f64) -> f32 {
    (3.0 * (x / 40.0).sin() + 2.0 * (y / 55.0).cos() + x / 1000.0) as f32
}

/// One IFD entry: tag, type, count, value or offset (little-endian).
fn entry(out: &mut Vec<u8>, tag: u16, kind: u16, count: u32, value: u32) {
    out.extend(tag.to_le_bytes());
    out.extend(kind.to_le_bytes());
    out.extend(count.to_le_bytes());
    out.extend(value.to_le_bytes());
}

#[test]
#[ignore = "writes a 1.6 GB file; run by hand for BENCHMARKS.md"]
fn write_the_big_tiled_geotiff() {
    let path = std::env::var_os("SALTUS_BIG_DEM").expect("set SALTUS_BIG_DEM to the output path");
    let mut f = BufWriter::with_capacity(1 << 22, std::fs::File::create(path).unwrap());
    let across = SIZE.div_ceil(TILE);
    let tiles = across * across;
    let tile_bytes = TILE * TILE * 4;
    let data_end = 8 + u64::from(tiles) * u64::from(tile_bytes);
    let ifd_at = u32::try_from(data_end).unwrap();
    f.write_all(b"II\x2a\x00").unwrap();
    f.write_all(&ifd_at.to_le_bytes()).unwrap();
    let mut tile = vec![0u8; tile_bytes as usize];
    for ty in 0..across {
        for tx in 0..across {
            for r in 0..TILE {
                for c in 0..TILE {
                    let (col, row) = (tx * TILE + c, ty * TILE + r);
                    let z = if col < SIZE && row < SIZE {
                        height(f64::from(col) + 0.5, f64::from(SIZE - row) - 0.5)
                    } else {
                        0.0
                    };
                    let k = ((r * TILE + c) * 4) as usize;
                    tile[k..k + 4].copy_from_slice(&z.to_le_bytes());
                }
            }
            f.write_all(&tile).unwrap();
        }
    }
    // The IFD, then its arrays.
    let n_entries = 14u16;
    let ifd_len = 2 + 12 * u32::from(n_entries) + 4;
    let offsets_at = ifd_at + ifd_len;
    let counts_at = offsets_at + 4 * tiles;
    let scale_at = counts_at + 4 * tiles;
    let tie_at = scale_at + 24;
    let keys_at = tie_at + 48;
    let mut ifd = Vec::new();
    ifd.extend(n_entries.to_le_bytes());
    entry(&mut ifd, 256, 4, 1, SIZE);
    entry(&mut ifd, 257, 4, 1, SIZE);
    entry(&mut ifd, 258, 3, 1, 32);
    entry(&mut ifd, 259, 3, 1, 1);
    entry(&mut ifd, 262, 3, 1, 1);
    entry(&mut ifd, 277, 3, 1, 1);
    entry(&mut ifd, 322, 3, 1, TILE);
    entry(&mut ifd, 323, 3, 1, TILE);
    entry(&mut ifd, 324, 4, tiles, offsets_at);
    entry(&mut ifd, 325, 4, tiles, counts_at);
    entry(&mut ifd, 339, 3, 1, 3);
    entry(&mut ifd, 33550, 12, 3, scale_at);
    entry(&mut ifd, 33922, 12, 6, tie_at);
    entry(&mut ifd, 34735, 3, 12, keys_at);
    ifd.extend(0u32.to_le_bytes());
    for k in 0..tiles {
        ifd.extend((8 + k * tile_bytes).to_le_bytes());
    }
    for _ in 0..tiles {
        ifd.extend(tile_bytes.to_le_bytes());
    }
    for v in [1.0f64, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, f64::from(SIZE), 0.0] {
        ifd.extend(v.to_le_bytes());
    }
    for v in [1u16, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1] {
        ifd.extend(v.to_le_bytes());
    }
    f.write_all(&ifd).unwrap();
    f.flush().unwrap();
    assert_eq!(f.stream_position().unwrap(), u64::from(keys_at) + 24);
}

/// The baseline of BENCHMARKS.md: the whole-file read of the big file against the corridor's
/// window (what `saltus plan` reads), each timed.
#[test]
#[ignore = "reads the 1.6 GB file written by write_the_big_tiled_geotiff"]
fn whole_file_against_window_on_the_big_geotiff() {
    let path = std::path::PathBuf::from(std::env::var_os("SALTUS_BIG_DEM").unwrap());
    let t = std::time::Instant::now();
    let open = |window: Option<&saltus_terrain::DemWindow>| match saltus_terrain::Dem::open(
        &path,
        &saltus_terrain::LoadOptions::default(),
        window,
    ) {
        Ok(saltus_terrain::Dem::Projected(saltus_terrain::Terrain::Grid(g))) => Ok(g),
        Ok(_) => panic!("the big GeoTIFF is a grid in metres"),
        Err(e) => Err(e),
    };
    let whole = open(None);
    println!("whole file: {:?} in {:?}", whole.as_ref().map(|g| (g.cols, g.rows)), t.elapsed());
    let window = saltus_terrain::Extent {
        x_min_m: 9_860.0,
        x_max_m: 10_290.0,
        y_min_m: 9_860.0,
        y_max_m: 10_140.0,
    };
    let t = std::time::Instant::now();
    let any = |_: f64, e: &saltus_terrain::GeoExtent| *e;
    let part =
        open(Some(&saltus_terrain::DemWindow { projected: window, geographic: &any })).unwrap();
    println!("window: {} x {} in {:?}", part.cols, part.rows, t.elapsed());
    for (c, r) in [(0, 0), (part.cols - 1, part.rows - 1), (100, 50)] {
        let (x, y) = part.position(c, r);
        assert_eq!(part.height(c, r).map(|z| z as f32), Some(height(x, y)), "({x}, {y})");
    }
}
