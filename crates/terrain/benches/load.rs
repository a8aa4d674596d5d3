//! Loading float32 GeoTIFF DEMs of 1000 x 1000 and 4000 x 4000 samples (uncompressed strips,
//! ModelPixelScale plus ModelTiepoint, a GDAL_NODATA value), written once into a temporary
//! directory before the measurements.

#![allow(clippy::unwrap_used, reason = "a failing benchmark should stop loudly")]

use std::hint::black_box;
use std::path::Path;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use saltus_terrain::{Dem, Grid, LoadOptions, Terrain};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

/// Writes an n x n float32 GeoTIFF of rolling terrain with a few no-data samples.
fn write_dem(path: &Path, n: u32) {
    let heights: Vec<f32> = (0..n * n)
        .map(|i| {
            let (c, r) = ((i % n) as f32, (i / n) as f32);
            if i % 9973 == 0 {
                -3.402_822_7e38
            } else {
                -4600.0 + 20.0 * (c * 0.01).sin() + 15.0 * (r * 0.013).cos()
            }
        })
        .collect();
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut tiff = TiffEncoder::new(file).unwrap();
    let mut image = tiff.new_image::<colortype::Gray32Float>(n, n).unwrap();
    let e = image.encoder();
    e.write_tag(Tag::ModelPixelScaleTag, &[1.0059208577691023, 1.0059208577691023, 0.0][..])
        .unwrap();
    e.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 1_143_259.735, 280_610.174, 0.0][..])
        .unwrap();
    e.write_tag(Tag::GdalNodata, "-3.4028227e+38").unwrap();
    image.write_data(&heights).unwrap();
}

/// The GeoTIFF at `path`, read whole.
fn read_geotiff(path: &std::path::Path) -> Grid {
    match Dem::open(path, &LoadOptions::default(), None).unwrap() {
        Dem::Projected(Terrain::Grid(g)) => g,
        _ => panic!("the benchmark's DEM is a grid in metres"),
    }
}

fn load(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("read_geotiff");
    group.sample_size(10);
    for n in [1000u32, 4000] {
        let path = dir.path().join(format!("dem_{n}.tif"));
        write_dem(&path, n);
        let grid = read_geotiff(&path);
        assert_eq!((grid.cols, grid.rows), (n as usize, n as usize));
        assert_eq!(grid.height(0, 0), None);
        group.bench_with_input(BenchmarkId::new("float32", format!("{n}x{n}")), &path, |b, p| {
            b.iter(|| read_geotiff(black_box(p)));
        });
    }
    group.finish();
}

criterion_group!(benches, load);
criterion_main!(benches);
