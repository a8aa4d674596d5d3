//! Slicing DEM grids of 1 000 x 1 000 and 4 000 x 4 000 cells (1 m): one slice at a fixed
//! s-g distance (300 m, off the grid axes) in each, and the full diagonal of each.

#![allow(clippy::unwrap_used, reason = "a failing benchmark should stop loudly")]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use saltus_slice::{SliceTolerances, slice};
use saltus_terrain::{Grid, Terrain};

fn dem(n: usize) -> Terrain {
    let heights = (0..n * n).map(|i| {
        let (c, r) = ((i % n) as f64, (i / n) as f64);
        Some(
            20.0 * (c / 37.0).sin() * (r / 53.0).cos()
                + 0.3 * ((c * 12.9898 + r * 78.233).sin() * 43758.5453).fract(),
        )
    });
    Terrain::from_grid(Grid::new(n, n, (0.0, (n - 1) as f64), (1.0, 1.0), heights).unwrap())
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("slice_dem");
    let tol = SliceTolerances { merge_m: 1e-6, snap_m: 1e3, ..SliceTolerances::default() };
    for n in [1_000usize, 4_000] {
        let t = dem(n);
        let a = 23f64.to_radians();
        let s = [100.3, 200.7, 0.0];
        let g = [s[0] + 300.0 * a.cos(), s[1] + 300.0 * a.sin(), 0.0];
        group.bench_with_input(BenchmarkId::new("300m", n), &t, |b, t| {
            b.iter(|| black_box(slice(t, s, g, &tol).unwrap()))
        });
        let far = [(n - 2) as f64 + 0.4, (n - 3) as f64 + 0.1, 0.0];
        group.bench_with_input(BenchmarkId::new("diagonal", n), &t, |b, t| {
            b.iter(|| black_box(slice(t, [0.6, 1.3, 0.0], far, &tol).unwrap()));
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
