//! The figures of saltus as SVG, from plain data (numbers and names, no saltus types): the plan
//! on its chain like the paper's Fig. 5, the open-loop landing errors like Fig. 6b, the
//! replayed trajectories from above and from the side, the predicted-success frontier, and the
//! summary of a batch. Axes are in the data's units (metres, hops, shares) with ticks computed
//! from their index; every text (titles, names, labels) is XML-escaped.
//!
//! ```
//! use saltus_figures::{BoxStats, landing_errors};
//!
//! let hop = BoxStats { min: 0.1, q1: 0.2, median: 0.3, q3: 0.5, max: 0.9 };
//! let svg = landing_errors(&[Some(hop), None]);
//! assert!(svg.starts_with("<svg") && svg.contains("distance error (m)"));
//! ```

mod svg;

use svg::{Anchor, Doc, Plot, Scales, span};

/// One hop of a plan in the vertical plane of the chain: u along start -> goal and z up, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanHop {
    /// Take-off point (u, z), m.
    pub takeoff_m: (f64, f64),
    /// Take-off angle above the +u direction, rad.
    pub takeoff_angle_rad: f64,
    /// Take-off speed, m/s.
    pub takeoff_speed_m_s: f64,
    /// Flight time, s.
    pub flight_time_s: f64,
    /// Apex (u, z), m.
    pub apex_m: (f64, f64),
}

/// What the plan figure draws.
#[derive(Clone, Copy, Debug)]
pub struct PlanFigure<'a> {
    /// The scenario's name, in the title.
    pub name: &'a str,
    /// The chain's vertices (u, z), m, in order from s to g.
    pub chain_m: &'a [(f64, f64)],
    /// A material id per segment; segments without one (or all, when this is empty) are
    /// coloured by their slope.
    pub materials: &'a [Option<u32>],
    /// Graph nodes per segment besides its first vertex, drawn as dots.
    pub points_per_segment: usize,
    /// Gravity, m/s^2, to draw the arcs.
    pub gravity_m_s2: f64,
    /// The hops, in order.
    pub hops: &'a [PlanHop],
}

/// Samples of each arc drawn.
const ARC_SAMPLES: u32 = 48;

/// A colour for slope `alpha_deg`: blue downhill, grey flat, red uphill.
fn slope_colour(alpha_deg: f64) -> String {
    let f = (alpha_deg / 45.0).clamp(-1.0, 1.0);
    let (r, g, b) = if f >= 0.0 {
        (128.0 + 127.0 * f, 128.0 * (1.0 - f), 128.0 * (1.0 - f))
    } else {
        (128.0 * (1.0 + f), 128.0 * (1.0 + f), 128.0 - 127.0 * f)
    };
    format!("rgb({},{},{})", r as u8, g as u8, b as u8)
}

const MATERIAL_COLOURS: [&str; 6] =
    ["#8c564b", "#e377c2", "#bcbd22", "#17becf", "#9467bd", "#ff7f0e"];

/// The plan on its chain: segments coloured by material or slope, the graph nodes, one
/// polyline per hop arc and a circle at each apex, s and g marked. `None` when the chain and
/// arcs have no extent in u (nothing to draw).
#[must_use]
pub fn plan(figure: &PlanFigure<'_>) -> Option<String> {
    let (v, g) = (figure.chain_m, figure.gravity_m_s2);
    let arcs: Vec<Vec<(f64, f64)>> = figure
        .hops
        .iter()
        .map(|h| {
            let (s, c) = h.takeoff_angle_rad.sin_cos();
            let (vx, vz) = (h.takeoff_speed_m_s * c, h.takeoff_speed_m_s * s);
            (0..=ARC_SAMPLES)
                .map(|k| {
                    let t = h.flight_time_s * f64::from(k) / f64::from(ARC_SAMPLES);
                    (h.takeoff_m.0 + vx * t, h.takeoff_m.1 + vz * t - 0.5 * g * t * t)
                })
                .collect()
        })
        .collect();
    let (x0, x1) = span(v.iter().chain(arcs.iter().flatten()).map(|p| p.0));
    let (z0, z1) = span(v.iter().chain(arcs.iter().flatten()).map(|p| p.1));
    if !(x1 > x0) {
        return None;
    }
    let z1 = z1.max(z0 + 0.05 * (x1 - x0));
    let title = format!("saltus plan: {} — {} hops", figure.name, figure.hops.len());
    let mut f = Plot::new((x0, x1), (z0, z1), (600.0, Scales::Equal), &title);
    f.labels("u: distance from the start along start → goal (m)", "z (m)");
    for (i, w) in v.windows(2).enumerate() {
        let colour = match figure.materials.get(i).copied().flatten() {
            Some(id) => MATERIAL_COLOURS[id as usize % MATERIAL_COLOURS.len()].to_owned(),
            None => slope_colour((w[1].1 - w[0].1).atan2(w[1].0 - w[0].0).to_degrees()),
        };
        f.line((w[0], w[1]), &format!(r#"stroke="{colour}" stroke-width="2.5""#));
    }
    let k = figure.points_per_segment;
    for w in v.windows(2) {
        for j in 0..=k {
            let t = j as f64 / (k + 1) as f64;
            let p = (w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1));
            f.circle(p, if j == 0 { 2.0 } else { 1.2 }, r##"fill="#444""##);
        }
    }
    for (h, arc) in figure.hops.iter().zip(&arcs) {
        f.polyline(arc, r##"stroke="#2ca02c" stroke-width="2""##);
        f.circle(h.apex_m, 3.0, r##"fill="none" stroke="#2ca02c""##);
    }
    if let (Some(&s), Some(&e)) = (v.first(), v.last()) {
        f.text(s, (4.0, -6.0), r##"fill="#d62728""##, "s");
        f.text(e, (-12.0, -6.0), r##"fill="#d62728""##, "g");
    }
    Some(f.finish())
}

/// A box plot's five numbers, in the data's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxStats {
    /// Smallest.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest.
    pub max: f64,
}

/// A box plot of the open-loop landing errors per hop, m (whiskers min to max, box q1 to q3,
/// median line), like the paper's Fig. 6b. A hop without statistics (`None`) keeps its place
/// on the axis, empty.
#[must_use]
pub fn landing_errors(per_hop_m: &[Option<BoxStats>]) -> String {
    let top = per_hop_m.iter().flatten().map(|s| s.max).fold(1e-3, f64::max);
    let n = per_hop_m.len() as f64;
    let mut f =
        Plot::new((0.0, n + 1.0), (0.0, top), (320.0, Scales::Fill), "open-loop landing errors");
    f.labels("landing", "distance error (m)");
    for (k, s) in per_hop_m.iter().enumerate() {
        let c = k as f64 + 1.0;
        let Some(s) = s else { continue };
        f.line(((c, s.min), (c, s.max)), r##"stroke="#333""##);
        f.polygon(
            &[(c - 0.25, s.q1), (c + 0.25, s.q1), (c + 0.25, s.q3), (c - 0.25, s.q3)],
            r##"stroke="#333" fill="#9ecae1""##,
        );
        f.polyline(
            &[(c - 0.25, s.median), (c + 0.25, s.median)],
            r##"stroke="#d62728" stroke-width="2""##,
        );
    }
    f.finish()
}

/// The success a closed loop was observed to reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observed<'a> {
    /// The planner's name, labelled "NAME (observed)".
    pub name: &'a str,
    /// The share of runs that reached g, in [0, 1].
    pub success: f64,
    /// Its 95 % interval, in [0, 1].
    pub interval: [f64; 2],
    /// The median hops of those runs.
    pub median_hops: f64,
}

/// The frontier: the best predicted mission success for each hop budget, `(hops, success)`
/// (line and points), and each closed loop's observed success at its median hops with its 95 %
/// interval.
#[must_use]
pub fn frontier(predicted: &[(u64, f64)], observed: &[Observed<'_>]) -> String {
    let hops = predicted.iter().map(|p| p.0 as f64).chain(observed.iter().map(|o| o.median_hops));
    let (lo, hi) = span(hops);
    let (lo, hi) = if lo.is_finite() { (lo - 1.0, hi + 1.0) } else { (0.0, 1.0) };
    let mut f = Plot::new((lo, hi), (0.0, 1.0), (320.0, Scales::Fill), "predicted success by hops");
    f.labels("hops (at most, for the prediction)", "mission success");
    let points: Vec<(f64, f64)> = predicted.iter().map(|&(h, p)| (h as f64, p)).collect();
    f.polyline(&points, r##"stroke="#2ca02c" stroke-width="2""##);
    for &(x, y) in &points {
        let (dx, dy) = (0.06, 0.012);
        f.polygon(
            &[(x - dx, y - dy), (x + dx, y - dy), (x + dx, y + dy), (x - dx, y + dy)],
            r##"fill="#2ca02c""##,
        );
    }
    let colours = ["#1f77b4", "#d62728", "#9467bd", "#8c564b"];
    for (k, o) in observed.iter().enumerate() {
        let colour = colours[k % colours.len()];
        let ([a, b], at, rate) = (o.interval, o.median_hops, o.success);
        f.line(((at, a), (at, b)), &format!(r#"stroke="{colour}" stroke-width="2""#));
        f.polygon(
            &[(at - 0.1, rate), (at, rate + 0.02), (at + 0.1, rate), (at, rate - 0.02)],
            &format!(r#"fill="{colour}""#),
        );
        let label = format!("{} (observed)", o.name);
        f.text((at, rate), (8.0, 4.0), &format!(r#"fill="{colour}""#), &label);
    }
    f.finish()
}

/// One bin of a reliability diagram: hops whose predicted success lies in it.
#[derive(Clone, Copy, Debug)]
pub struct ReliabilityPoint {
    /// The mean predicted success of its hops, in [0, 1].
    pub predicted_success: f64,
    /// The share of them that succeeded, in [0, 1].
    pub observed_success: f64,
    /// Its 95 % interval, in [0, 1].
    pub interval: [f64; 2],
    /// Hops in it.
    pub hops: u64,
}

/// One closed loop's reliability bins.
#[derive(Clone, Copy, Debug)]
pub struct ReliabilityLoop<'a> {
    /// The planner's name.
    pub name: &'a str,
    /// Its bins.
    pub bins: &'a [ReliabilityPoint],
}

/// The most a reliability diagram zooms in on failure, as a power of ten: failure rates below
/// 10^-4 per hop (none observed, say) are drawn at its edge.
const RELIABILITY_FLOOR_LOG10: f64 = -4.0;

/// A reliability diagram of hops: for each bin of each loop, the predicted failure per hop
/// (1 - success) against the observed, both on log10 scales, with the observed rate's 95 %
/// interval and the bin's hop count; the diagonal is perfect calibration.
#[must_use]
pub fn reliability(loops: &[ReliabilityLoop<'_>]) -> String {
    let log = |p: f64| (1.0 - p).max(10f64.powf(RELIABILITY_FLOOR_LOG10)).log10();
    let (lo, hi) = (RELIABILITY_FLOOR_LOG10, 0.0);
    let mut f = Plot::new((lo, hi), (lo, hi), (320.0, Scales::Fill), "hop reliability");
    f.labels("predicted failure per hop (log10)", "observed failure per hop (log10)");
    f.line(((lo, lo), (hi, hi)), r##"stroke="#999999" stroke-dasharray="4 3""##);
    let colours = ["#1f77b4", "#d62728", "#9467bd", "#8c564b"];
    for (k, l) in loops.iter().enumerate() {
        let colour = colours[k % colours.len()];
        for b in l.bins {
            let x = log(b.predicted_success);
            let [a, c] = [log(b.interval[1]), log(b.interval[0])];
            f.line(((x, a), (x, c)), &format!(r#"stroke="{colour}" stroke-width="1.5""#));
            f.circle((x, log(b.observed_success)), 3.5, &format!(r#"fill="{colour}""#));
            f.text(
                (x, c),
                (4.0, -2.0),
                &format!(r#"fill="{colour}" font-size="9""#),
                &b.hops.to_string(),
            );
        }
        let y = hi - 0.3 * (k as f64 + 1.0);
        f.text((lo + 0.1, y), (0.0, 0.0), &format!(r#"fill="{colour}""#), l.name);
    }
    f.finish()
}

/// Which way a trajectory figure looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From above: world x east, y north.
    Top,
    /// From the side: distance along start -> goal, and z.
    Side,
}

/// What the trajectory figures draw, in the world frame (x east, y north, z up), m.
#[derive(Clone, Copy, Debug)]
pub struct Trajectories<'a> {
    /// The start s, from which the side view measures distance.
    pub start_m: [f64; 3],
    /// The heading of start -> goal, rad, atan2(dy, dx).
    pub heading_rad: f64,
    /// The chain's vertices (u, z), drawn as the ground in the side view.
    pub chain_m: &'a [(f64, f64)],
    /// Samples of each planned hop, green.
    pub planned_m: &'a [Vec<[f64; 3]>],
    /// The flown trajectories, blue and translucent.
    pub flown_m: &'a [&'a [[f64; 3]]],
}

/// The flown trajectories over the plan, from above or from the side.
#[must_use]
pub fn trajectories(t: &Trajectories<'_>, view: View) -> String {
    let (sn, cs) = t.heading_rad.sin_cos();
    let s = t.start_m;
    let project = |p: &[f64; 3]| match view {
        View::Top => (p[0], p[1]),
        View::Side => ((p[0] - s[0]) * cs + (p[1] - s[1]) * sn, p[2]),
    };
    let arcs: Vec<Vec<(f64, f64)>> =
        t.planned_m.iter().map(|h| h.iter().map(project).collect()).collect();
    let flown: Vec<Vec<(f64, f64)>> =
        t.flown_m.iter().map(|f| f.iter().map(project).collect()).collect();
    let ground = match view {
        View::Side => t.chain_m,
        View::Top => &[],
    };
    let all = || arcs.iter().flatten().chain(flown.iter().flatten()).chain(ground.iter());
    let (x0, x1) = span(all().map(|p| p.0));
    let (y0, y1) = span(all().map(|p| p.1));
    let (title, xlabel, ylabel) = match view {
        View::Top => ("replayed trajectories from above", "x east (m)", "y north (m)"),
        View::Side => (
            "replayed trajectories from the side",
            "distance from the start along start → goal (m)",
            "z (m)",
        ),
    };
    let mut f =
        Plot::new((x0 - 1.0, x1 + 1.0), (y0 - 1.0, y1 + 1.0), (700.0, Scales::Equal), title);
    f.labels(xlabel, ylabel);
    if !ground.is_empty() {
        f.polyline(ground, r##"stroke="#555" stroke-width="2""##);
    }
    for p in &flown {
        f.polyline(p, r##"stroke="#1f77b4" stroke-opacity="0.25" stroke-width="1""##);
    }
    for a in &arcs {
        f.polyline(a, r##"stroke="#2ca02c" stroke-width="2.5""##);
    }
    f.finish()
}

/// The missions of a batch whose start and goal lie a band of distances apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DistanceBand {
    /// Where the band starts, m (its label).
    pub from_m: u64,
    /// Feasible missions in the band.
    pub feasible: usize,
    /// Missions in the band, > 0.
    pub missions: usize,
}

/// A batch's summary as bars: the feasible share per distance band (left), and the hop counts
/// of the feasible missions as `(hops, missions)` (right).
#[must_use]
pub fn batch_summary(bands: &[DistanceBand], hop_counts: &[(usize, usize)]) -> String {
    let (w, h, m) = (900.0, 360.0, 50.0);
    let mut doc = Doc::new(w, h, "saltus batch: feasibility by distance, hop counts");
    let mut panel = |x0: f64, title: &str, bars: Vec<(String, f64, String)>| {
        let pw = w / 2.0 - 2.0 * m;
        let bw = pw / bars.len().max(1) as f64;
        doc.text((x0 + pw / 2.0, 24.0), Anchor::Middle, "", title);
        for (i, (label, share, text)) in bars.iter().enumerate() {
            let bh = share * (h - 2.0 * m);
            let x = x0 + i as f64 * bw;
            doc.rect((x + 2.0, h - m - bh), (bw - 4.0, bh), r##"fill="#6baed6""##);
            doc.text((x + bw / 2.0, h - m + 14.0), Anchor::Middle, "", label);
            doc.text((x + bw / 2.0, h - m - bh - 4.0), Anchor::Middle, r#"font-size="10""#, text);
        }
    };
    let rate = bands
        .iter()
        .map(|b| {
            let share = b.feasible as f64 / b.missions.max(1) as f64;
            (b.from_m.to_string(), share, format!("{:.0}%", 100.0 * share))
        })
        .collect();
    panel(m, "feasible share by distance (m)", rate);
    let most = hop_counts.iter().map(|c| c.1).max().unwrap_or(1).max(1) as f64;
    let hist =
        hop_counts.iter().map(|&(k, n)| (k.to_string(), n as f64 / most, n.to_string())).collect();
    panel(w / 2.0 + m, "hop count of feasible missions", hist);
    doc.finish()
}

/// A shaded relief of the ground under a map: `shade` row-major, `cols` x `rows` cells of
/// `cell_m`, row 0 the southern row from `origin_m` (the south-west corner), each in [0, 1]
/// (NaN: no ground).
#[derive(Clone, Copy, Debug)]
pub struct Relief<'a> {
    /// Cells per row.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// The south-west corner (x, y), m.
    pub origin_m: (f64, f64),
    /// A cell's side, m.
    pub cell_m: f64,
    /// Brightness of each cell, in [0, 1].
    pub shade: &'a [f64],
}

/// What the route map draws, from above, in the world frame (x east, y north), m.
#[derive(Clone, Copy, Debug)]
pub struct RouteMap<'a> {
    /// The scenario's name, in the title.
    pub name: &'a str,
    /// The ground.
    pub relief: Relief<'a>,
    /// s and g.
    pub ends_m: [(f64, f64); 2],
    /// Each leg's take-off and landing points in order, from its start to its goal.
    pub legs_m: &'a [Vec<(f64, f64)>],
}

/// Greys of the route map's relief, above black.
const RELIEF_LEVELS: f64 = 16.0;

/// The route over a hillshade of the ground: the straight line s-g dashed, each leg a line
/// through its landings (dots), the waypoints ringed, s and g marked.
#[must_use]
pub fn route_map(map: &RouteMap<'_>) -> String {
    let r = map.relief;
    let (x0, y0) = r.origin_m;
    let (x1, y1) = (x0 + r.cols as f64 * r.cell_m, y0 + r.rows as f64 * r.cell_m);
    let hops: usize = map.legs_m.iter().map(|l| l.len().saturating_sub(1)).sum();
    let title = format!("saltus route: {} — {} legs, {hops} hops", map.name, map.legs_m.len());
    let mut f = Plot::new((x0, x1), (y0, y1), (700.0, Scales::Equal), &title);
    f.labels("x east (m)", "y north (m)");
    // One rectangle per run of cells of a row in the same one of RELIEF_LEVELS greys.
    let level = |v: f64| v.is_finite().then(|| (v.clamp(0.0, 1.0) * RELIEF_LEVELS).round() as u8);
    for row in 0..r.rows {
        let shades = &r.shade[row * r.cols..(row + 1) * r.cols];
        let mut col = 0;
        while col < r.cols {
            let here = level(shades[col]);
            let run = shades[col..].iter().take_while(|&&v| level(v) == here).count();
            if let Some(l) = here {
                let grey = (40.0 + 200.0 * f64::from(l) / RELIEF_LEVELS) as u8;
                let (ax, ay) = (x0 + col as f64 * r.cell_m, y0 + row as f64 * r.cell_m);
                let (bx, by) = (ax + run as f64 * r.cell_m, ay + r.cell_m);
                let cells = [(ax, ay), (bx, ay), (bx, by), (ax, by)];
                let style =
                    format!(r#"fill="rgb({grey},{grey},{grey})" shape-rendering="crispEdges""#);
                f.polygon(&cells, &style);
            }
            col += run;
        }
    }
    let [s, g] = map.ends_m;
    f.line((s, g), r##"stroke="#ff7f0e" stroke-width="1.5" stroke-dasharray="6 4""##);
    for leg in map.legs_m {
        f.polyline(leg, r##"stroke="#2ca02c" stroke-width="2.5""##);
        for &p in leg {
            f.circle(p, 2.5, r##"fill="#2ca02c""##);
        }
    }
    for leg in map.legs_m.iter().skip(1) {
        if let Some(&w) = leg.first() {
            f.circle(w, 6.0, r##"fill="none" stroke="#1f77b4" stroke-width="2""##);
        }
    }
    f.text(s, (6.0, -6.0), r##"fill="#d62728""##, "s");
    f.text(g, (6.0, -6.0), r##"fill="#d62728""##, "g");
    f.finish()
}
