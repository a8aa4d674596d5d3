//! The route map: a route's legs over a hillshade of its terrain, as SVG (drawn by
//! `saltus_figures`).

use crate::Leg;

/// Cells of the route map's relief along its longer side, at most.
const RELIEF_CELLS: usize = 160;

/// The route map: the route's legs through their landings over a hillshade of `terrain`
/// around s, g and every landing (sun from the north-west, 45° up).
#[must_use]
pub fn map_svg(
    name: &str,
    terrain: &saltus_terrain::Terrain,
    ends: [[f64; 3]; 2],
    route: &[Leg],
) -> String {
    let legs: Vec<Vec<(f64, f64)>> = route
        .iter()
        .map(|leg| {
            let hops = saltus_lift::lift(&leg.plan, &leg.slice, leg.chain.gravity());
            let first = hops.first().map(|h| (h.takeoff.x, h.takeoff.y));
            first.into_iter().chain(hops.iter().map(|h| (h.landing.x, h.landing.y))).collect()
        })
        .collect();
    let points = || legs.iter().flatten().copied().chain(ends.iter().map(|p| (p[0], p[1])));
    let span = |f: fn((f64, f64)) -> f64| {
        points().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |r, v| (r.0.min(v), r.1.max(v)))
    };
    let ((x0, x1), (y0, y1)) = (span(|p| p.0), span(|p| p.1));
    let margin = 0.1 * (x1 - x0).max(y1 - y0).max(10.0);
    let (x0, y0) = (x0 - margin, y0 - margin);
    let cell_m = ((x1 + margin - x0).max(y1 + margin - y0) / RELIEF_CELLS as f64).max(1e-3);
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "at most RELIEF_CELLS"
    )]
    let (cols, rows) = (
        (((x1 + margin - x0) / cell_m).ceil() as usize).max(1),
        (((y1 + margin - y0) / cell_m).ceil() as usize).max(1),
    );
    let height = |c: usize, r: usize| {
        let (x, y) = (x0 + (c as f64 + 0.5) * cell_m, y0 + (r as f64 + 0.5) * cell_m);
        terrain.height_at(x, y)
    };
    let heights: Vec<Option<f64>> =
        (0..rows).flat_map(|r| (0..cols).map(move |c| (c, r))).map(|(c, r)| height(c, r)).collect();
    let at = |c: usize, r: usize| heights[r * cols + c];
    let (alt, az) = (45_f64.to_radians(), 315_f64.to_radians());
    let sun = [alt.cos() * az.sin(), alt.cos() * az.cos(), alt.sin()];
    let shade: Vec<f64> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .map(|(c, r)| {
            let (Some(l), Some(rt), Some(d), Some(u)) = (
                at(c.saturating_sub(1), r),
                at((c + 1).min(cols - 1), r),
                at(c, r.saturating_sub(1)),
                at(c, (r + 1).min(rows - 1)),
            ) else {
                return f64::NAN;
            };
            let (run_x, run_y) = (
                cell_m * ((c + 1).min(cols - 1) - c.saturating_sub(1)) as f64,
                cell_m * ((r + 1).min(rows - 1) - r.saturating_sub(1)) as f64,
            );
            let (gx, gy) = ((rt - l) / run_x.max(cell_m), (u - d) / run_y.max(cell_m));
            let n = (gx * gx + gy * gy + 1.0).sqrt();
            ((-gx * sun[0] - gy * sun[1] + sun[2]) / n).max(0.0)
        })
        .collect();
    saltus_figures::route_map(&saltus_figures::RouteMap {
        name,
        relief: saltus_figures::Relief { cols, rows, origin_m: (x0, y0), cell_m, shade: &shade },
        ends_m: ends.map(|p| (p[0], p[1])),
        legs_m: &legs,
    })
}
