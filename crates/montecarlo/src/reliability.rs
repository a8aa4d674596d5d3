//! The reliability diagram of hops ([`ReliabilityBin`]): hops binned by the model's predicted
//! success, against the share that succeeded.

use serde::Serialize;

use crate::wilson95;

/// The hops a closed loop flew whose predicted success lies in `[success_min, success_max)`
/// (the last bin includes 1): a bin of the reliability diagram.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReliabilityBin {
    /// Lower end of the bin's predicted success.
    pub success_min: f64,
    /// Upper end of the bin's predicted success.
    pub success_max: f64,
    /// Hops flown in it.
    pub hops: u64,
    /// The mean of their predicted success.
    pub predicted_success: f64,
    /// The share of them that succeeded.
    pub observed_success: f64,
    /// Its 95 % Wilson interval.
    pub wilson95: [f64; 2],
}

/// The edges of the reliability diagram's bins of predicted hop success.
pub const RELIABILITY_EDGES: [f64; 10] = [0.0, 0.5, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995, 0.999, 1.0];

impl ReliabilityBin {
    /// The non-empty bins of `hops` (each hop's predicted success and whether it succeeded), in
    /// increasing predicted success.
    #[must_use]
    pub fn of(hops: &[(f64, bool)]) -> Vec<Self> {
        let last = RELIABILITY_EDGES.len() - 2;
        let mut bins = Vec::new();
        for (k, w) in RELIABILITY_EDGES.windows(2).enumerate() {
            let within = |p: f64| w[0] <= p && (p < w[1] || (k == last && p <= w[1]));
            let (n, sum, ok) = hops
                .iter()
                .filter(|(p, _)| within(*p))
                .fold((0u64, 0.0, 0u64), |(n, sum, ok), &(p, good)| {
                    (n + 1, sum + p, ok + u64::from(good))
                });
            if n > 0 {
                bins.push(Self {
                    success_min: w[0],
                    success_max: w[1],
                    hops: n,
                    predicted_success: sum / n as f64,
                    observed_success: ok as f64 / n as f64,
                    wilson95: wilson95(ok, n),
                });
            }
        }
        bins
    }
}
