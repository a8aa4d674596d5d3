//! The figures (SVG): the plan on its chain like the paper's Fig. 5, the open-loop landing
//! errors like Fig. 6b, and the replayed trajectories from above and from the side, all with
//! axes in metres.

use std::fmt::Write as _;

use saltus_chta::Plan;
use saltus_montecarlo::OpenLoop;

use crate::mission::Mission;

const WIDTH: f64 = 1000.0;
const MARGIN: f64 = 60.0;

/// Tick spacing of about an eighth of `span`: 1, 2 or 5 times a power of ten.
fn tick(span: f64) -> f64 {
    let raw = (span / 8.0).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&t| t >= raw).unwrap_or(10.0 * p)
}

/// The multiples of `step` in [lo, hi], each computed from its index (never accumulated), with
/// its label in as many decimals as the step needs.
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<(f64, String)> {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            (v, format!("{v:.decimals$}"))
        })
        .collect()
}

/// The smallest and largest of `values`.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(v), a.1.max(v)))
}

/// How a figure scales its axes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Scales {
    /// One metre is as long on both axes (terrain and trajectories).
    Equal,
    /// The data fill the width and the given height.
    Fill,
}

/// A figure with data (x0..x1, y0..y1) inside the margins.
struct Frame {
    x0: f64,
    y0: f64,
    sx: f64,
    sy: f64,
    height: f64,
    out: String,
}

impl Frame {
    /// A frame for the data ranges, at most `max_height` px of data tall.
    fn new(
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
        (max_height, scales): (f64, Scales),
        title: &str,
    ) -> Self {
        let (fit_x, fit_y) = ((WIDTH - 2.0 * MARGIN) / (x1 - x0), max_height / (y1 - y0));
        let (sx, sy) = match scales {
            Scales::Equal => (fit_x.min(fit_y), fit_x.min(fit_y)),
            Scales::Fill => (fit_x, fit_y),
        };
        let height = (y1 - y0) * sy + 2.0 * MARGIN;
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height:.0}" viewBox="0 0 {WIDTH} {height:.0}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(
            out,
            r#"<rect width="100%" height="100%" fill="white"/><title>{}</title>"#,
            escape(title)
        );
        let mut frame = Self { x0, y0, sx, sy, height, out };
        frame.axes((x0, x1), (y0, y1));
        frame
    }

    fn px(&self, x: f64) -> f64 {
        MARGIN + (x - self.x0) * self.sx
    }

    fn py(&self, y: f64) -> f64 {
        self.height - MARGIN - (y - self.y0) * self.sy
    }

    /// Grid lines and tick labels every [`tick`] metres.
    fn axes(&mut self, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) {
        let (tx, ty) = (tick(x1 - x0), tick(y1 - y0));
        let (bottom, right) = (self.height - MARGIN, WIDTH - MARGIN);
        for (x, label) in ticks(x0, x1, tx) {
            let p = self.px(x);
            let _ = writeln!(
                self.out,
                r##"<line x1="{p:.1}" y1="{MARGIN}" x2="{p:.1}" y2="{bottom:.1}" stroke="#e4e4e4"/><text x="{p:.1}" y="{:.1}" text-anchor="middle">{label}</text>"##,
                bottom + 16.0
            );
        }
        for (y, label) in ticks(y0, y1, ty) {
            let p = self.py(y);
            let _ = writeln!(
                self.out,
                r##"<line x1="{MARGIN}" y1="{p:.1}" x2="{right:.1}" y2="{p:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"##,
                MARGIN - 6.0,
                p + 4.0
            );
        }
    }

    fn labels(&mut self, x: &str, y: &str) {
        let (w, h) = (WIDTH / 2.0, self.height / 2.0);
        let _ = writeln!(
            self.out,
            r#"<text x="{w:.1}" y="{:.1}" text-anchor="middle">{x}</text><text x="14" y="{h:.1}" transform="rotate(-90 14 {h:.1})" text-anchor="middle">{y}</text>"#,
            self.height - 12.0
        );
    }

    fn polyline(&mut self, points: &[(f64, f64)], style: &str) {
        self.shape("polyline", points, &format!(r#"fill="none" {style}"#));
    }

    fn line(&mut self, (a, b): ((f64, f64), (f64, f64)), style: &str) {
        let (x1, y1, x2, y2) = (self.px(a.0), self.py(a.1), self.px(b.0), self.py(b.1));
        let _ = writeln!(
            self.out,
            r#"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" {style}/>"#
        );
    }

    fn polygon(&mut self, points: &[(f64, f64)], style: &str) {
        self.shape("polygon", points, style);
    }

    fn shape(&mut self, tag: &str, points: &[(f64, f64)], style: &str) {
        let p: Vec<String> =
            points.iter().map(|&(a, b)| format!("{:.2},{:.2}", self.px(a), self.py(b))).collect();
        let _ = writeln!(self.out, r#"<{tag} points="{}" {style}/>"#, p.join(" "));
    }

    fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}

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

/// The SVG of `plan` on the mission's chain: segments coloured by material where the terrain
/// has them, else by slope; the graph nodes; the hop arcs and their apexes. `None` when there
/// is nothing to draw.
pub fn plan_svg(m: &Mission, plan: &Plan) -> Option<String> {
    let v = m.chain.vertices();
    let g = m.chain.gravity();
    let arcs: Vec<Vec<(f64, f64)>> = plan
        .hops()
        .iter()
        .map(|h| {
            let (s, c) = h.takeoff_angle_rad.sin_cos();
            (0..=48)
                .map(|k| {
                    let t = h.flight_time_s * f64::from(k) / 48.0;
                    let (vx, vz) = (h.takeoff_speed * c, h.takeoff_speed * s);
                    (h.takeoff.x + vx * t, h.takeoff.z + vz * t - 0.5 * g * t * t)
                })
                .collect()
        })
        .collect();
    let (x0, x1) = span(v.iter().map(|p| p.x).chain(arcs.iter().flatten().map(|p| p.0)));
    let (z0, z1) = span(v.iter().map(|p| p.z).chain(arcs.iter().flatten().map(|p| p.1)));
    if !(x1 > x0) {
        return None;
    }
    let z1 = z1.max(z0 + 0.05 * (x1 - x0));
    let title = format!("saltus plan: {} — {} hops", m.scenario.name, plan.hops().len());
    let mut f = Frame::new((x0, x1), (z0, z1), (600.0, Scales::Equal), &title);
    f.labels("u: distance from the start along start → goal (m)", "z (m)");
    let names = m.terrain.material_names();
    for (i, w) in v.windows(2).enumerate() {
        let colour = match m.slice.materials.get(i).copied().flatten() {
            Some(id) if !names.is_empty() => {
                MATERIAL_COLOURS[id as usize % MATERIAL_COLOURS.len()].to_owned()
            }
            _ => slope_colour((w[1].z - w[0].z).atan2(w[1].x - w[0].x).to_degrees()),
        };
        f.line(
            ((w[0].x, w[0].z), (w[1].x, w[1].z)),
            &format!(r#"stroke="{colour}" stroke-width="2.5""#),
        );
    }
    let k = plan.points_per_segment;
    for w in v.windows(2) {
        for j in 0..=k {
            let t = j as f64 / (k + 1) as f64;
            let (x, z) = (w[0].x + t * (w[1].x - w[0].x), w[0].z + t * (w[1].z - w[0].z));
            let r = if j == 0 { 2.0 } else { 1.2 };
            let _ = writeln!(
                f.out,
                r##"<circle cx="{:.2}" cy="{:.2}" r="{r}" fill="#444"/>"##,
                f.px(x),
                f.py(z)
            );
        }
    }
    for (h, arc) in plan.hops().iter().zip(&arcs) {
        f.polyline(arc, r##"stroke="#2ca02c" stroke-width="2""##);
        let (ax, az) = (f.px(h.apex.x), f.py(h.apex.z));
        let _ = writeln!(
            f.out,
            r##"<circle cx="{ax:.2}" cy="{az:.2}" r="3" fill="none" stroke="#2ca02c"/>"##
        );
    }
    if let (Some(s), Some(e)) = (v.first(), v.last()) {
        let (sx, sz, ex, ez) = (f.px(s.x), f.py(s.z), f.px(e.x), f.py(e.z));
        let _ = writeln!(
            f.out,
            r##"<text x="{:.1}" y="{:.1}" fill="#d62728">s</text><text x="{:.1}" y="{:.1}" fill="#d62728">g</text>"##,
            sx + 4.0,
            sz - 6.0,
            ex - 12.0,
            ez - 6.0
        );
    }
    Some(f.finish())
}

/// A box plot of the open-loop landing errors per hop (whiskers min to max, box q1 to q3,
/// median line), like the paper's Fig. 6b.
pub fn boxplot_svg(open: &OpenLoop) -> String {
    let top = open.landings.iter().filter_map(|l| l.error_m.map(|s| s.max)).fold(1e-3, f64::max);
    let n = open.landings.len() as f64;
    let mut f =
        Frame::new((0.0, n + 1.0), (0.0, top), (320.0, Scales::Fill), "open-loop landing errors");
    f.labels("landing", "distance error (m)");
    for (k, l) in open.landings.iter().enumerate() {
        let c = k as f64 + 1.0;
        let Some(s) = l.error_m else { continue };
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

/// The frontier: the best predicted mission success for each hop budget (line and points), and
/// each closed loop's observed success at its median hops with its 95 % interval.
pub fn frontier_svg(
    frontier: &[saltus_chta::risk::FrontierPoint],
    observed: &[(&str, f64, [f64; 2], f64)],
) -> String {
    let hops = frontier.iter().map(|p| p.hops as f64).chain(observed.iter().map(|o| o.3));
    let (lo, hi) = span(hops);
    let (lo, hi) = if lo.is_finite() { (lo - 1.0, hi + 1.0) } else { (0.0, 1.0) };
    let mut f =
        Frame::new((lo, hi), (0.0, 1.0), (320.0, Scales::Fill), "predicted success by hops");
    f.labels("hops (at most, for the prediction)", "mission success");
    let points: Vec<(f64, f64)> =
        frontier.iter().map(|p| (p.hops as f64, p.predicted_success)).collect();
    f.polyline(&points, r##"stroke="#2ca02c" stroke-width="2""##);
    for &(x, y) in &points {
        f.polygon(
            &[
                (x - 0.06, y - 0.012),
                (x + 0.06, y - 0.012),
                (x + 0.06, y + 0.012),
                (x - 0.06, y + 0.012),
            ],
            r##"fill="#2ca02c""##,
        );
    }
    let colours = ["#1f77b4", "#d62728", "#9467bd", "#8c564b"];
    for (k, &(name, rate, [a, b], at)) in observed.iter().enumerate() {
        let colour = colours[k % colours.len()];
        f.line(((at, a), (at, b)), &format!(r#"stroke="{colour}" stroke-width="2""#));
        f.polygon(
            &[(at - 0.1, rate), (at, rate + 0.02), (at + 0.1, rate), (at, rate - 0.02)],
            &format!(r#"fill="{colour}""#),
        );
        let (px, py) = (f.px(at) + 8.0, f.py(rate) + 4.0);
        let _ = writeln!(
            f.out,
            r#"<text x="{px:.1}" y="{py:.1}" fill="{colour}">{} (observed)</text>"#,
            escape(name)
        );
    }
    f.finish()
}

/// Text with the five XML special characters escaped.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Which way a trajectory figure looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From above: world x east, y north.
    Top,
    /// From the side: distance along start -> goal, and z.
    Side,
}

/// The replayed trajectories (the worst of each hop in every run, blue) over the plan (green),
/// from above or from the side.
pub fn trajectories_svg(
    m: &Mission,
    planned: &[saltus_lift::Hop3d],
    open: &OpenLoop,
    view: View,
) -> String {
    let (sn, cs) = m.slice.heading_rad.sin_cos();
    let s = m.slice.start;
    let project = |p: &[f64; 3]| match view {
        View::Top => (p[0], p[1]),
        View::Side => ((p[0] - s[0]) * cs + (p[1] - s[1]) * sn, p[2]),
    };
    let arcs: Vec<Vec<(f64, f64)>> =
        planned.iter().map(|h| h.samples(48).iter().map(project).collect()).collect();
    let traces: Vec<Vec<(f64, f64)>> =
        open.traces.iter().flatten().map(|t| t.iter().map(project).collect()).collect();
    let ground: Vec<(f64, f64)> = match view {
        View::Side => m.chain.vertices().iter().map(|v| (v.x, v.z)).collect(),
        View::Top => Vec::new(),
    };
    let all = || arcs.iter().flatten().chain(traces.iter().flatten()).chain(ground.iter());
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
        Frame::new((x0 - 1.0, x1 + 1.0), (y0 - 1.0, y1 + 1.0), (700.0, Scales::Equal), title);
    f.labels(xlabel, ylabel);
    if !ground.is_empty() {
        f.polyline(&ground, r##"stroke="#555" stroke-width="2""##);
    }
    for t in &traces {
        f.polyline(t, r##"stroke="#1f77b4" stroke-opacity="0.25" stroke-width="1""##);
    }
    for a in &arcs {
        f.polyline(a, r##"stroke="#2ca02c" stroke-width="2.5""##);
    }
    f.finish()
}

#[cfg(test)]
mod tests {
    #[test]
    fn tick_labels_are_computed_not_accumulated() {
        let labels: Vec<String> = super::ticks(0.0, 1.0, 0.2).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let labels: Vec<String> = super::ticks(-3.0, 11.0, 5.0).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0", "5", "10"]);
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            super::escape("a & <b> \"c\" 'd'"),
            "a &amp; &lt;b&gt; &quot;c&quot; &apos;d&apos;"
        );
    }
}
