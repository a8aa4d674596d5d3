//! Batches over GeoTIFFs read by their missions' corridors: the same missions and lines as a
//! whole load, and a DEM far over the whole-load limit planned under a memory limit.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use std::path::{Path, PathBuf};
use std::process::Command;

use saltus_batch::{Batch, BatchError, BatchTerrain, LoadRule, MissionSpec, Status, run_one};

/// A little-endian tiled float32 GeoTIFF of `cols` x `rows` samples in square tiles of `tile`,
/// PixelIsArea, the north-west corner tied at `corner` with pixel size `spacing`; tile k
/// (row-major) stores `tiles[which(k)]`, so tiles may share their bytes.
fn tiled_geotiff(
    size: (u32, u32),
    tile: u32,
    (corner, spacing): ((f64, f64), f64),
    tiles: &[Vec<f32>],
    which: impl Fn(u32) -> usize,
) -> Vec<u8> {
    let (cols, rows) = size;
    let count = cols.div_ceil(tile) * rows.div_ceil(tile);
    let bytes = tile * tile * 4;
    let mut data: Vec<u8> =
        tiles.iter().flat_map(|t| t.iter().flat_map(|z| z.to_le_bytes())).collect();
    data.splice(0..0, *b"II*\0\0\0\0\0");
    let ifd = u32::try_from(data.len()).unwrap();
    data[4..8].copy_from_slice(&ifd.to_le_bytes());
    // (tag, type, count, inline value or the bytes it points to)
    let offsets: Vec<u8> = (0..count)
        .flat_map(|k| (8 + u32::try_from(which(k)).unwrap() * bytes).to_le_bytes())
        .collect();
    let counts: Vec<u8> = (0..count).flat_map(|_| bytes.to_le_bytes()).collect();
    let doubles = |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let keys: Vec<u8> = [1u16, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1]
        .iter()
        .flat_map(|k| k.to_le_bytes())
        .collect();
    let entries: Vec<(u16, u16, u32, Vec<u8>)> = vec![
        (256, 4, 1, cols.to_le_bytes().to_vec()),
        (257, 4, 1, rows.to_le_bytes().to_vec()),
        (258, 3, 1, 32u32.to_le_bytes().to_vec()),
        (259, 3, 1, 1u32.to_le_bytes().to_vec()),
        (262, 3, 1, 1u32.to_le_bytes().to_vec()),
        (277, 3, 1, 1u32.to_le_bytes().to_vec()),
        (322, 3, 1, tile.to_le_bytes().to_vec()),
        (323, 3, 1, tile.to_le_bytes().to_vec()),
        (324, 4, count, offsets),
        (325, 4, count, counts),
        (339, 3, 1, 3u32.to_le_bytes().to_vec()),
        (33550, 12, 3, doubles(&[spacing, spacing, 0.0])),
        (33922, 12, 6, doubles(&[0.0, 0.0, 0.0, corner.0, corner.1, 0.0])),
        (34735, 3, 12, keys),
    ];
    let mut outside = ifd + 2 + 12 * u32::try_from(entries.len()).unwrap() + 4;
    let mut table = u16::try_from(entries.len()).unwrap().to_le_bytes().to_vec();
    let mut values = Vec::new();
    for (tag, kind, n, v) in entries {
        table.extend(tag.to_le_bytes());
        table.extend(kind.to_le_bytes());
        table.extend(n.to_le_bytes());
        if v.len() <= 4 {
            table.extend(&v[..4]);
        } else {
            table.extend(outside.to_le_bytes());
            outside += u32::try_from(v.len()).unwrap();
            values.extend(v);
        }
    }
    table.extend(0u32.to_le_bytes());
    data.extend(table);
    data.extend(values);
    data
}

/// The tiles of a DEM whose height at (column, row) is `z`, each stored once.
fn own_tiles(size: (u32, u32), tile: u32, z: impl Fn(u32, u32) -> f32) -> Vec<Vec<f32>> {
    let across = size.0.div_ceil(tile);
    (0..across * size.1.div_ceil(tile))
        .map(|k| {
            let (tx, ty) = (k % across, k / across);
            (0..tile * tile).map(|i| z(tx * tile + i % tile, ty * tile + i / tile)).collect()
        })
        .collect()
}

fn manifest(dir: &Path, dem: &str, missions: &str, generate: &str) -> PathBuf {
    let root = saltus_testkit::repo_root().display().to_string();
    let path = dir.join(format!("{dem}.toml"));
    std::fs::write(
        &path,
        format!(
            "scenario = \"{root}/configs/demo.toml\"\n\
             terrain = [{{ id = \"dem\", path = \"{dem}\" }}]\n\
             mission = [{missions}]\n\
             generate = [{generate}]\n"
        ),
    )
    .unwrap();
    path
}

fn missions(batch: &Batch) -> Vec<MissionSpec> {
    batch.missions().iter().map(|m| m.unwrap()).collect()
}

/// Every mission's line as JSON, its wall time zeroed.
fn lines(batch: &Batch, montecarlo: Option<usize>) -> Vec<String> {
    missions(batch)
        .iter()
        .map(|m| {
            let mut line = run_one(batch, m, montecarlo);
            line.time_s = 0.0;
            serde_json::to_string(&line).unwrap()
        })
        .collect()
}

const EVERY_GEOTIFF: LoadRule = LoadRule { corridor_above_samples: 0 };
const NONE: LoadRule = LoadRule { corridor_above_samples: usize::MAX };

#[test]
fn corridors_give_the_missions_and_lines_of_a_whole_load() {
    let dir = tempfile::tempdir().unwrap();
    // 700 x 520 samples of hills in 64-sample tiles, 1 m and 0.5 m apart.
    let size = (700, 520);
    let z = |c: u32, r: u32| {
        let (x, y) = (f64::from(c), f64::from(r));
        (2.5 * (x / 23.0).sin() * (y / 31.0).cos() + 0.8 * (x / 7.0 + y / 11.0).sin()) as f32
    };
    let tiles = own_tiles(size, 64, z);
    for (name, spacing) in [("one.tif", 1.0), ("half.tif", 0.5)] {
        let corner = (421_000.0, 4_107_520.0);
        std::fs::write(
            dir.path().join(name),
            tiled_geotiff(size, 64, (corner, spacing), &tiles, |k| k as usize),
        )
        .unwrap();
        let (x, y) = (corner.0 + 200.0 * spacing, corner.1 - 260.0 * spacing);
        let explicit = format!(
            "{{ id = \"a\", terrain = \"dem\", start = [{x}, {y}, 0.0], goal = [{}, {}, 0.0] }},\n\
             {{ id = \"off\", terrain = \"dem\", start = [{x}, {y}, 0.0], goal = [{}, {y}, 0.0] }}",
            x + 60.0 * spacing,
            y + 25.0 * spacing,
            x + 5000.0,
        );
        let generate =
            "{ terrain = \"dem\", count = 50, seed = 3, min_distance = 20.0, max_distance = 90.0 }";
        let path = manifest(dir.path(), name, &explicit, generate);
        let whole = Batch::load_with(&path, &NONE).unwrap();
        let corridors = Batch::load_with(&path, &EVERY_GEOTIFF).unwrap();
        assert!(matches!(whole.terrains[0], BatchTerrain::Whole(_)));
        assert!(matches!(corridors.terrains[0], BatchTerrain::Corridor(_)));
        assert_eq!(whole.terrains[0].extent(), corridors.terrains[0].extent(), "{name}");
        assert_eq!(missions(&whole), missions(&corridors), "{name}: the same missions drawn");
        // Every line byte for byte: a window keeps the whole grid's indices.
        let (a, b) = (lines(&whole, Some(4)), lines(&corridors, Some(4)));
        assert_eq!(a.len(), 52);
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p, q, "{name}");
        }
        let feasible = a.iter().filter(|l| l.contains("\"status\":\"feasible\"")).count();
        assert!(feasible >= 20, "{name}: {feasible} feasible of 52: {a:#?}");
        assert!(a[1].contains("\"status\":\"error\""), "{}", a[1]);
    }
}

/// A 20 000 x 20 000 float32 DEM (4 x 10^8 samples, over the 2^28 a whole read holds; 3.2 GB
/// as f64) whose tiles all share one 256 x 256 tile of a swell periodic in the tile: a
/// continuous surface in a file of 0.3 MB.
fn huge_dem(dir: &Path) -> PathBuf {
    let tau = std::f64::consts::TAU;
    let z = |c: u32, r: u32| {
        (1.5 * (tau * f64::from(c) / 256.0).sin() + (tau * f64::from(r) / 256.0).cos()) as f32
    };
    let tile = own_tiles((256, 256), 256, z);
    let path = dir.join("huge.tif");
    std::fs::write(
        &path,
        tiled_geotiff((20_000, 20_000), 256, ((0.0, 20_000.0), 1.0), &tile, |_| 0),
    )
    .unwrap();
    path
}

const HUGE: &str =
    "{ terrain = \"dem\", count = 40, seed = 11, min_distance = 50.0, max_distance = 150.0 }";
const HUGE_MISSION: &str = "{ id = \"m\", terrain = \"dem\", start = [10000.5, 10000.5, 1.507], goal = [10150.5, 10000.5, -0.272] }";

#[test]
fn a_dem_over_the_whole_load_limit_is_read_by_corridors() {
    let dir = tempfile::tempdir().unwrap();
    huge_dem(dir.path());
    let path = manifest(dir.path(), "huge.tif", HUGE_MISSION, HUGE);
    match Batch::load_with(&path, &NONE) {
        Err(BatchError::Terrain { id, source }) => {
            assert_eq!(id, "dem");
            assert!(source.to_string().contains("at most 268435456 samples"), "{source}");
        }
        other => panic!("a whole load should be refused, got {other:?}"),
    }
    // Its explicit mission's line is what `saltus plan` plans on the same mission.
    let batch = Batch::load(&path).unwrap();
    let m = &missions(&batch)[0];
    let line = run_one(&batch, m, None);
    let mut s = batch.manifest.scenario.clone();
    (s.start, s.goal, s.terrain) = (m.start, m.goal, batch.manifest.terrains[0].path.clone());
    let plan = saltus_mission::Mission::prepare(s).unwrap().plan(false).unwrap();
    assert_eq!(line.status, Status::Feasible, "{line:?}");
    assert_eq!(line.hop_count, Some(plan.hops().len()));
    assert_eq!(line.total_takeoff_speed, Some(plan.total_takeoff_speed()));
    assert_eq!(line.points_per_segment, Some(plan.points_per_segment));
    // The memory-limited run of the same batch, in a child: this process's other tests would
    // share its address space.
    let exe = std::env::current_exe().unwrap();
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576; exec \"$0\" --exact --ignored --nocapture huge_batch_in_a_child")
        .arg(exe)
        .env("SALTUS_HUGE_BATCH", &path)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("41 lines, 41 feasible"), "{stdout}");
    println!("{}", stdout.lines().find(|l| l.contains("VmHWM")).unwrap_or_default());
}

#[test]
#[ignore = "run by a_dem_over_the_whole_load_limit_is_read_by_corridors under a memory limit"]
fn huge_batch_in_a_child() {
    let path = PathBuf::from(std::env::var_os("SALTUS_HUGE_BATCH").unwrap());
    let batch = Batch::load(&path).unwrap();
    assert!(matches!(batch.terrains[0], BatchTerrain::Corridor(_)));
    let all = lines(&batch, None);
    let feasible = all.iter().filter(|l| l.contains("\"status\":\"feasible\"")).count();
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let peak = status.lines().find(|l| l.starts_with("VmHWM")).unwrap_or("VmHWM: unknown");
    println!("{} lines, {feasible} feasible; {peak}", all.len());
    for l in all.iter().filter(|l| !l.contains("\"status\":\"feasible\"")) {
        println!("{l}");
    }
}

#[test]
fn a_geotiff_saltus_cannot_read_is_refused_as_a_whole_load_refuses_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = huge_dem(dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.tif");
    std::fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
    let manifest = manifest(dir.path(), "cut.tif", "", "");
    let say = |rule: &LoadRule| match Batch::load_with(&manifest, rule) {
        Err(e @ BatchError::Terrain { .. }) => {
            let mut text = e.to_string();
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                text = format!("{text}: {s}");
                source = s.source();
            }
            text
        }
        other => panic!("cut.tif should be refused, got {other:?}"),
    };
    let whole = say(&NONE);
    assert!(whole.contains("cut.tif"), "{whole}");
    assert_eq!(say(&EVERY_GEOTIFF), whole);
}
