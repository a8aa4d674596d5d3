//! The batch's summary figure (drawn by `saltus_figures`).

use crate::tally::Tally;

/// The summary of `t` as SVG: bars of the feasibility rate per distance band (left), and the
/// hop-count histogram (right).
#[must_use]
pub fn summary_svg(t: &Tally) -> String {
    let bands: Vec<saltus_figures::DistanceBand> = t
        .bands()
        .map(|(from_m, feasible, missions)| saltus_figures::DistanceBand {
            from_m,
            feasible,
            missions,
        })
        .collect();
    let hops: Vec<(usize, usize)> = t.hops().collect();
    saltus_figures::batch_summary(&bands, &hops)
}
