//! `saltus-tilegen`: a deterministic, seeded generator of a synthetic Mars-like terrain tile.
//!
//! The paper's Mars Trek tile is not available, so saltus ships one made by this tool:
//! - craters with a power-law size-frequency distribution, N(>D) = N2 (D / 2 m)^-b, with a
//!   parabolic bowl of depth/diameter `depth_ratio` below a raised rim of `rim_ratio` D that
//!   falls off as r^-3 outside (ejecta);
//! - fractal roughness: octaves of value noise with Hurst exponent H, scaled to a target RMS
//!   slope at the 1 m baseline;
//! - scattered rocks: hemispheres with an exponential size distribution;
//! - a smooth correction that puts the mission's start and goal on the surface exactly.
//!
//! The output is a 16-bit PNG heightmap (z = z_offset + value * z_scale, row 0 north, 1 m
//! cells) and a TOML file beside it with every parameter, the seed and the scale, so the
//! tile can be made again byte for byte.

use std::path::PathBuf;

use anyhow::{Context as _, ensure};
use clap::Parser;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

/// The generator's parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// Random seed.
    seed: u64,
    /// Samples per row and per column.
    size: usize,
    /// m.
    cell_size: f64,
    /// Mean height before the correction, m.
    base_height: f64,
    /// Regional slope, m per m, in x and y.
    regional_slope: [f64; 2],
    /// Craters with D >= 2 m per km^2.
    craters_per_km2_over_2m: f64,
    /// Power-law exponent b of the cumulative size-frequency distribution.
    sfd_exponent: f64,
    /// Crater diameters, m.
    crater_diameter_range: [f64; 2],
    /// Rim-to-floor depth over diameter.
    depth_ratio: f64,
    /// Rim height over diameter.
    rim_ratio: f64,
    /// Hurst exponent of the roughness.
    hurst: f64,
    /// RMS slope of the roughness at the 1 m baseline, deg.
    rms_slope_deg: f64,
    /// Rocks of diameter >= 1 m per km^2.
    rocks_per_km2: f64,
    /// Mean rock diameter above 1 m (exponential), m.
    rock_mean_excess_m: f64,
    /// Points [x, y, z] the surface must pass through, m (the mission's start and goal).
    pins: Vec<[f64; 3]>,
    /// Radius of the smooth correction around each pin, m.
    pin_radius_m: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            seed: 1,
            size: 1024,
            cell_size: 1.0,
            base_height: 32.14,
            regional_slope: [0.0, 0.0609],
            craters_per_km2_over_2m: 250.0,
            sfd_exponent: 2.0,
            crater_diameter_range: [2.0, 120.0],
            depth_ratio: 0.2,
            rim_ratio: 0.04,
            hurst: 0.8,
            rms_slope_deg: 4.0,
            rocks_per_km2: 2000.0,
            rock_mean_excess_m: 0.4,
            pins: vec![[923.0, 369.0, 54.61], [923.0, 445.0, 59.24]],
            pin_radius_m: 12.0,
        }
    }
}

#[derive(Parser)]
#[command(about = "Generate the synthetic Mars-like tile of assets/mars")]
struct Args {
    /// Parameters (TOML); absent: the defaults (which `--write-params` prints).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Seed, overriding the parameters'.
    #[arg(long)]
    seed: Option<u64>,
    /// Output PNG; its parameters and scale go beside it with the extension .toml.
    #[arg(long, default_value = "assets/mars/tile.png")]
    out: PathBuf,
}

/// A hash of lattice point (i, j) of octave `o` to [-1, 1].
fn lattice(seed: u64, o: u32, i: i64, j: i64) -> f64 {
    let mut h = seed
        ^ (u64::from(o) << 56)
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^= h >> 33;
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Value noise of octave `o` at (x, y) in lattice units, smoothly interpolated.
fn value_noise(seed: u64, o: u32, x: f64, y: f64) -> f64 {
    let (i, j) = (x.floor(), y.floor());
    let (fx, fy) = (x - i, y - j);
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let (i, j) = (i as i64, j as i64);
    let a = lattice(seed, o, i, j) + sx * (lattice(seed, o, i + 1, j) - lattice(seed, o, i, j));
    let b = lattice(seed, o, i, j + 1)
        + sx * (lattice(seed, o, i + 1, j + 1) - lattice(seed, o, i, j + 1));
    a + sy * (b - a)
}

/// Heights, row-major, row 0 north, before pinning.
fn generate(p: &Params) -> Vec<f64> {
    let n = p.size;
    let mut rng = ChaCha12Rng::seed_from_u64(p.seed);
    let xy = |c: usize, r: usize| (c as f64 * p.cell_size, (n - 1 - r) as f64 * p.cell_size);
    // Fractal roughness: octaves from 64 m down to 2 m wavelength, amplitude ~ lambda^H.
    let octaves: Vec<(u32, f64)> = (0..6).map(|o| (o, 64.0 / f64::from(1u32 << o))).collect();
    let mut rough = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            let (x, y) = xy(c, r);
            rough[r * n + c] = octaves
                .iter()
                .map(|&(o, lambda)| {
                    lambda.powf(p.hurst) * value_noise(p.seed, o, x / lambda, y / lambda)
                })
                .sum();
        }
    }
    // Scale the roughness to its target RMS slope over 1-sample baselines.
    let mut sum_sq = 0.0;
    let mut count = 0.0;
    for r in 0..n {
        for c in 0..n - 1 {
            let d = (rough[r * n + c + 1] - rough[r * n + c]) / p.cell_size;
            sum_sq += d * d;
            count += 1.0;
        }
    }
    let rms = (sum_sq / count).sqrt().max(1e-12);
    let k = p.rms_slope_deg.to_radians().tan() / rms;
    let mut z: Vec<f64> = (0..n * n)
        .map(|i| {
            let (x, y) = xy(i % n, i / n);
            p.base_height + p.regional_slope[0] * x + p.regional_slope[1] * y + k * rough[i]
        })
        .collect();
    let area_km2 = (n as f64 * p.cell_size / 1000.0).powi(2);
    // Craters: D from the truncated power law by inverse transform.
    let count = (p.craters_per_km2_over_2m * area_km2).round() as usize;
    let [dmin, dmax] = p.crater_diameter_range;
    let (lo, hi) = ((dmax / dmin).powf(-p.sfd_exponent), 1.0);
    let extent = n as f64 * p.cell_size;
    for _ in 0..count {
        let u: f64 = rng.random_range(lo..hi);
        let d = dmin * u.powf(-1.0 / p.sfd_exponent);
        let (cx, cy) = (rng.random_range(0.0..extent), rng.random_range(0.0..extent));
        let (radius, depth, rim) = (0.5 * d, p.depth_ratio * d, p.rim_ratio * d);
        let reach = 3.0 * radius;
        let (c0, c1) = (
            ((cx - reach) / p.cell_size).floor().max(0.0) as usize,
            (((cx + reach) / p.cell_size).ceil() as usize).min(n - 1),
        );
        let (y0, y1) = (cy - reach, cy + reach);
        let r0 = (((n - 1) as f64 - y1 / p.cell_size).floor().max(0.0)) as usize;
        let r1 = (((n - 1) as f64 - y0 / p.cell_size).ceil().max(0.0) as usize).min(n - 1);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let (x, y) = xy(c, r);
                let q = (x - cx).hypot(y - cy) / radius;
                let dz = if q < 1.0 {
                    rim - depth * (1.0 - q * q)
                } else if q < 3.0 {
                    rim * q.powi(-3)
                } else {
                    0.0
                };
                z[r * n + c] += dz;
            }
        }
    }
    // Rocks: hemispheres of diameter 1 m + exponential excess.
    let rocks = (p.rocks_per_km2 * area_km2).round() as usize;
    for _ in 0..rocks {
        let e: f64 = rng.random_range(f64::EPSILON..1.0);
        let d = 1.0 - p.rock_mean_excess_m * e.ln();
        let (cx, cy) = (rng.random_range(0.0..extent), rng.random_range(0.0..extent));
        let radius = 0.5 * d;
        let (c0, c1) = (
            ((cx - radius) / p.cell_size).floor().max(0.0) as usize,
            (((cx + radius) / p.cell_size).ceil() as usize).min(n - 1),
        );
        let r0 = (((n - 1) as f64 - (cy + radius) / p.cell_size).floor().max(0.0)) as usize;
        let r1 =
            (((n - 1) as f64 - (cy - radius) / p.cell_size).ceil().max(0.0) as usize).min(n - 1);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let (x, y) = xy(c, r);
                let q = (x - cx).hypot(y - cy) / radius;
                if q < 1.0 {
                    z[r * n + c] += radius * (1.0 - q * q).sqrt();
                }
            }
        }
    }
    z
}

/// Adds smooth bumps so that the surface passes through every pin (solved jointly: the bumps
/// overlap), each pin on a sample so that the triangulated surface meets it exactly.
fn pin(p: &Params, z: &mut [f64]) -> anyhow::Result<()> {
    let n = p.size;
    let index = |q: &[f64; 3]| -> anyhow::Result<(usize, usize)> {
        let (c, r) = (q[0] / p.cell_size, (n - 1) as f64 - q[1] / p.cell_size);
        ensure!(
            c.fract() == 0.0
                && r.fract() == 0.0
                && c >= 0.0
                && r >= 0.0
                && (c as usize) < n
                && (r as usize) < n,
            "pin {q:?} is not on a sample of the tile"
        );
        Ok((c as usize, r as usize))
    };
    let at: Vec<(usize, usize)> = p.pins.iter().map(index).collect::<anyhow::Result<_>>()?;
    let w = |a: &[f64; 3], x: f64, y: f64| {
        (-((x - a[0]).powi(2) + (y - a[1]).powi(2)) / (2.0 * p.pin_radius_m.powi(2))).exp()
    };
    // Solve W a = target - z at the pins (a small dense system, Gaussian elimination).
    let m = p.pins.len();
    let mut a = vec![vec![0.0; m + 1]; m];
    for (i, (pi, &(c, r))) in p.pins.iter().zip(&at).enumerate() {
        for (j, pj) in p.pins.iter().enumerate() {
            a[i][j] = w(pj, pi[0], pi[1]);
        }
        a[i][m] = pi[2] - z[r * n + c];
    }
    for col in 0..m {
        let pivot =
            (col..m).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs())).unwrap_or(col);
        a.swap(col, pivot);
        ensure!(a[col][col].abs() > 1e-12, "pins too close together to pin independently");
        let pivot_row = a[col].clone();
        for (row, line) in a.iter_mut().enumerate() {
            if row != col {
                let f = line[col] / pivot_row[col];
                for (x, p) in line[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let coef: Vec<f64> = (0..m).map(|i| a[i][m] / a[i][i]).collect();
    for r in 0..n {
        for c in 0..n {
            let (x, y) = (c as f64 * p.cell_size, (n - 1 - r) as f64 * p.cell_size);
            z[r * n + c] += p.pins.iter().zip(&coef).map(|(q, k)| k * w(q, x, y)).sum::<f64>();
        }
    }
    Ok(())
}

/// The scale of the 16-bit encoding: the finest of 1, 2, 5 or 10 mm steps that holds the
/// relief, from a whole-centimetre offset below the lowest point, so that every pin, given in
/// centimetres, is a sample value exactly.
fn encode(z: &[f64]) -> anyhow::Result<(f64, f64, Vec<u16>)> {
    let (lo, hi) =
        z.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| (a.0.min(v), a.1.max(v)));
    let z_offset = (lo * 100.0).floor() / 100.0 - 0.01;
    let z_scale =
        [0.001, 0.002, 0.005, 0.01]
            .into_iter()
            .find(|s| (hi - z_offset) / s < 65535.0)
            .with_context(|| format!("relief {:.1} m does not fit 16 bits at 1 cm", hi - lo))?;
    let values = z.iter().map(|&v| ((v - z_offset) / z_scale).round() as u16).collect();
    Ok((z_scale, z_offset, values))
}

#[derive(Serialize)]
struct Output<'a> {
    /// How to read the tile: the `[raster]` table of a scenario.
    raster: Raster,
    params: &'a Params,
}

#[derive(Serialize)]
struct Raster {
    cell_size: f64,
    z_scale: f64,
    z_offset: f64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut params = match &args.params {
        Some(path) => toml::from_str(
            &std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?,
        )
        .with_context(|| format!("invalid parameters {}", path.display()))?,
        None => Params::default(),
    };
    if let Some(seed) = args.seed {
        params.seed = seed;
    }
    let mut z = generate(&params);
    pin(&params, &mut z)?;
    let (z_scale, z_offset, values) = encode(&z)?;
    let n = params.size;
    let mut bytes = Vec::new();
    {
        let size = u32::try_from(n).context("tile too large")?;
        let mut enc = png::Encoder::new(&mut bytes, size, size);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.set_compression(png::Compression::High);
        let mut w = enc.write_header()?;
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        w.write_image_data(&data)?;
    }
    std::fs::write(&args.out, &bytes)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let meta = Output {
        raster: Raster { cell_size: params.cell_size, z_scale, z_offset },
        params: &params,
    };
    let toml_path = args.out.with_extension("toml");
    std::fs::write(&toml_path, toml::to_string_pretty(&meta)?)?;
    let pins: Vec<String> = params
        .pins
        .iter()
        .map(|q| {
            let (c, r) =
                ((q[0] / params.cell_size) as usize, n - 1 - (q[1] / params.cell_size) as usize);
            format!(
                "[{}, {}] -> {:.4} m",
                q[0],
                q[1],
                z_offset + f64::from(values[r * n + c]) * z_scale
            )
        })
        .collect();
    eprintln!(
        "wrote {} ({} bytes) and {}; pins {}",
        args.out.display(),
        bytes.len(),
        toml_path.display(),
        pins.join(", ")
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use super::*;

    /// The shipped tile is what the default parameters make: decoding the PNG gives the same
    /// samples as generating anew.
    #[test]
    fn the_shipped_tile_is_reproducible() {
        let p = Params::default();
        let mut z = generate(&p);
        pin(&p, &mut z).unwrap();
        let (_, _, values) = encode(&z).unwrap();
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/mars/tile.png");
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        let shipped: Vec<u16> =
            buf.chunks_exact(2).map(|b| u16::from_be_bytes([b[0], b[1]])).collect();
        assert_eq!(shipped.len(), values.len());
        assert!(shipped == values, "assets/mars/tile.png differs from the generator's output");
    }

    #[test]
    fn pins_land_on_samples_exactly() {
        let p = Params {
            size: 128,
            pins: vec![[20.0, 30.0, 41.23], [100.0, 90.0, 38.7]],
            ..Params::default()
        };
        let mut z = generate(&p);
        pin(&p, &mut z).unwrap();
        let (scale, offset, values) = encode(&z).unwrap();
        for q in &p.pins {
            let (c, r) = (q[0] as usize, 127 - q[1] as usize);
            assert!((offset + f64::from(values[r * 128 + c]) * scale - q[2]).abs() < 1e-9);
        }
        let off = Params { pins: vec![[20.5, 30.0, 1.0]], ..p };
        assert!(pin(&off, &mut z).is_err());
    }
}
