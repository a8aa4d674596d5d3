//! The standard normal distribution and the standard bivariate normal's quadrants.

use std::f64::consts::{FRAC_1_SQRT_2, TAU};

/// Standard normal cumulative distribution.
pub(crate) fn phi(x: f64) -> f64 {
    0.5 * erfc(-x * FRAC_1_SQRT_2)
}

/// The complementary error function: the Chebyshev fit of Numerical Recipes' `erfcc`,
/// fractional error below 1.2e-7 everywhere.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The negative nodes of the 6-point Gauss-Legendre rule on [-1, 1], with their weights (the
/// rule is symmetric).
const LEGENDRE_6: [(f64, f64); 3] = [
    (-0.932_469_514_203_151_9, 0.171_324_492_379_170_27),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_7),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691_04),
];

/// As [`LEGENDRE_6`], of the 12-point rule.
const LEGENDRE_12: [(f64, f64); 6] = [
    (-0.981_560_634_246_719_2, 0.047_175_336_386_511_41),
    (-0.904_117_256_370_474_8, 0.106_939_325_995_319_07),
    (-0.769_902_674_194_304_7, 0.160_078_328_543_346_42),
    (-0.587_317_954_286_617_5, 0.203_167_426_723_065_73),
    (-0.367_831_498_998_180_2, 0.233_492_536_538_354_6),
    (-0.125_233_408_511_468_9, 0.249_147_045_813_402_7),
];

/// As [`LEGENDRE_6`], of the 20-point rule.
const LEGENDRE_20: [(f64, f64); 10] = [
    (-0.993_128_599_185_095, 0.017_614_007_139_150_893),
    (-0.963_971_927_277_913_8, 0.040_601_429_800_386_446),
    (-0.912_234_428_251_326, 0.062_672_048_334_108_79),
    (-0.839_116_971_822_218_8, 0.083_276_741_576_704_71),
    (-0.746_331_906_460_150_8, 0.101_930_119_817_240_7),
    (-0.636_053_680_726_515, 0.118_194_531_961_518_6),
    (-0.510_867_001_950_827_1, 0.131_688_638_449_176_9),
    (-0.373_706_088_715_419_55, 0.142_096_109_318_382_4),
    (-0.227_785_851_141_645_07, 0.149_172_986_472_604_24),
    (-0.076_526_521_133_497_34, 0.152_753_387_130_726_28),
];

/// Beyond this |correlation| the integral runs from the correlation to 1 instead of from 0.
const NEAR_ONE: f64 = 0.925;

/// The standard bivariate normal of one correlation r, for its upper quadrants
/// P(X > h, Y > k). Genz's method (Statistics and Computing 14, 2004), absolute error about
/// 1e-15 given an exact normal distribution (here [`phi`]'s 1.2e-7 dominates):
/// - below |r| = [`NEAR_ONE`], Plackett's derivative of the quadrant in r (the density)
///   integrated from 0 to r in the angle asin r, by a Gauss-Legendre rule of 6, 12 or 20 nodes
///   as |r| grows;
/// - above it, the integral from |r| to 1 in x = sqrt(1 - r^2), less the expansion of its
///   singular part at x = 0, which is integrated in closed form.
///
/// The nodes depend on r only, so they are set once for all the quadrants of one r.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bivariate {
    r: f64,
    /// Per node: its weight (times the interval's scale) and its sin(angle) below
    /// [`NEAR_ONE`], or its x^2 above.
    nodes: [(f64, f64); 20],
    len: usize,
}

impl Bivariate {
    /// The distribution of correlation `r`, in [-1, 1].
    pub(crate) fn new(r: f64) -> Self {
        let rule: &[(f64, f64)] = if r.abs() < 0.3 {
            &LEGENDRE_6
        } else if r.abs() < 0.75 {
            &LEGENDRE_12
        } else {
            &LEGENDRE_20
        };
        let mut nodes = [(0.0, 0.0); 20];
        let mut len = 0;
        let mut push = |node: (f64, f64)| {
            nodes[len] = node;
            len += 1;
        };
        if r.abs() < NEAR_ONE {
            let angle = r.asin();
            for &(x, w) in rule {
                for t in [1.0 - x, 1.0 + x] {
                    push((w * angle / (2.0 * TAU), (0.5 * angle * t).sin()));
                }
            }
        } else if r.abs() < 1.0 {
            let half = 0.5 * ((1.0 - r) * (1.0 + r)).sqrt();
            for &(x, w) in rule {
                for t in [1.0 - x, 1.0 + x] {
                    push((half * w, (half * t).powi(2)));
                }
            }
        }
        Self { r, nodes, len }
    }

    /// P(X <= x, Y <= y).
    pub(crate) fn lower(&self, x: f64, y: f64) -> f64 {
        self.upper(-x, -y)
    }

    /// P(X > h, Y > k).
    pub(crate) fn upper(&self, h: f64, k: f64) -> f64 {
        let nodes = &self.nodes[..self.len];
        if self.r.abs() < NEAR_ONE {
            let (hk, hs) = (h * k, 0.5 * (h * h + k * k));
            let sum: f64 =
                nodes.iter().map(|&(w, sn)| w * ((sn * hk - hs) / (1.0 - sn * sn)).exp()).sum();
            return sum + phi(-h) * phi(-k);
        }
        // P(X > h, Y > k) for r < 0 follows from the quadrant of (X, -Y), of correlation -r.
        let k = if self.r < 0.0 { -k } else { k };
        let hk = h * k;
        let mut below = 0.0;
        if self.r.abs() < 1.0 {
            let a2 = (1.0 - self.r) * (1.0 + self.r);
            let a = a2.sqrt();
            let b2 = (h - k).powi(2);
            // The integrand's expansion exp(-hk/2) (1 + c x^2 (1 + d x^2)) near x = 0.
            let (c, d) = ((4.0 - hk) / 8.0, (12.0 - hk) / 16.0);
            below = a
                * (-(b2 / a2 + hk) / 2.0).exp()
                * (1.0 - c * (b2 - a2) * (1.0 - d * b2 / 5.0) / 3.0 + c * d * a2 * a2 / 5.0);
            if hk > -160.0 {
                let b = b2.sqrt();
                below -= (-hk / 2.0).exp()
                    * TAU.sqrt()
                    * phi(-b / a)
                    * b
                    * (1.0 - c * b2 * (1.0 - d * b2 / 5.0) / 3.0);
            }
            for &(w, x2) in nodes {
                let rs = (1.0 - x2).sqrt();
                below += w
                    * ((-b2 / (2.0 * x2) - hk / (1.0 + rs)).exp() / rs
                        - (-(b2 / x2 + hk) / 2.0).exp() * (1.0 + c * x2 * (1.0 + d * x2)));
            }
            below /= -TAU;
        }
        if self.r > 0.0 {
            return below + phi(-h.max(k));
        }
        let mut p = -below;
        if k > h {
            p += if h < 0.0 { phi(k) - phi(h) } else { phi(-h) - phi(-k) };
        }
        p
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn the_normal_distribution_is_accurate() {
        for (x, want) in [(0.0, 0.5), (1.0, 0.841_344_746_068_543), (-2.0, 0.022_750_131_948_179)] {
            assert!((phi(x) - want).abs() < 2e-7, "{x}: {} vs {want}", phi(x));
        }
    }

    /// P(X > h, Y > k) by 4 000 Gauss-Legendre pieces of the conditional form
    /// integral over x > h of density(x) P(Y > k | x), the step at x = k / r included.
    pub(crate) fn reference(h: f64, k: f64, r: f64) -> f64 {
        let root = (1.0 - r * r).sqrt();
        let (lo, hi) = (h.max(-12.0), 12.0);
        let pieces = 4000;
        let width = (hi - lo) / f64::from(pieces);
        let mut total = 0.0;
        for piece in 0..pieces {
            let start = lo + width * f64::from(piece);
            for &(x, w) in LEGENDRE_20.iter().chain(&LEGENDRE_20.map(|(x, w)| (-x, w))) {
                let z = start + 0.5 * width * (x + 1.0);
                let density = (-0.5 * z * z).exp() / TAU.sqrt();
                total += 0.5 * width * w * density * phi((r * z - k) / root);
            }
        }
        total
    }

    #[test]
    fn quadrants_match_a_fine_quadrature_at_every_correlation() {
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        // Each side of the rules' switches, and correlations drawn over (-1, 1).
        let fixed = [
            0.0, -0.9999, 0.9999, -0.926, 0.926, -0.924, 0.924, -0.751, 0.751, -0.749, 0.749,
            -0.301, 0.301, -0.299, 0.299, 0.3,
        ];
        for i in 0..800 {
            let r = match fixed.get(i % 32) {
                Some(&r) => r,
                None => rng.random_range(-0.999_999..0.999_999),
            };
            let (h, k) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let b = Bivariate::new(r);
            let (got, want) = (b.upper(h, k), reference(h, k, r));
            assert!((got - want).abs() < 3e-7, "h {h}, k {k}, r {r}: {got} vs {want}");
            assert_eq!(
                b.lower(-h, -k).to_bits(),
                got.to_bits(),
                "the lower quadrant is the mirrored upper"
            );
        }
    }

    #[test]
    fn quadrants_have_their_closed_forms() {
        // P(X > 0, Y > 0) = 1/4 + asin(r) / (2 pi); independence is a product.
        for r in [-0.99, -0.93, -0.6, -0.2, 0.0, 0.25, 0.5, 0.8, 0.95, 0.999] {
            let want = 0.25 + f64::asin(r) / TAU;
            let got = Bivariate::new(r).upper(0.0, 0.0);
            assert!((got - want).abs() < 2e-7, "r {r}: {got} vs {want}");
        }
        let got = Bivariate::new(0.0).upper(0.7, -1.2);
        let want = phi(-0.7) * phi(1.2);
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
    }
}
