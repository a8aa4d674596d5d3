//! The plan figure (SVG): the chain coloured by slope or material, the graph nodes and the hop
//! arcs with their apexes, axes in metres, like the paper's Fig. 5.

use std::fmt::Write as _;

use saltus_chta::Plan;

use crate::mission::Mission;

const WIDTH: f64 = 1000.0;
const MARGIN: f64 = 60.0;

/// Tick spacing of about a tenth of `span`: 1, 2 or 5 times a power of ten.
fn tick(span: f64) -> f64 {
    let raw = (span / 8.0).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&t| t >= raw).unwrap_or(10.0 * p)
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

/// The SVG of `plan` on the mission's chain; `None` when there is nothing to draw.
pub fn plan_svg(m: &Mission, plan: &Plan) -> Option<String> {
    let v = m.chain.vertices();
    let g = m.chain.gravity();
    let mut arcs: Vec<Vec<(f64, f64)>> = Vec::new();
    for h in plan.hops() {
        let (s, c) = h.takeoff_angle_rad.sin_cos();
        arcs.push(
            (0..=48)
                .map(|k| {
                    let t = h.flight_time_s * f64::from(k) / 48.0;
                    (
                        h.takeoff.x + h.takeoff_speed * c * t,
                        h.takeoff.z + h.takeoff_speed * s * t - 0.5 * g * t * t,
                    )
                })
                .collect(),
        );
    }
    let xs = v.iter().map(|p| p.x).chain(arcs.iter().flatten().map(|p| p.0));
    let zs = v.iter().map(|p| p.z).chain(arcs.iter().flatten().map(|p| p.1));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| (a.0.min(x), a.1.max(x)));
    let (z0, z1) = zs.fold((f64::INFINITY, f64::NEG_INFINITY), |a, z| (a.0.min(z), a.1.max(z)));
    if !(x1 > x0) {
        return None;
    }
    let scale = (WIDTH - 2.0 * MARGIN) / (x1 - x0);
    let z_span = (z1 - z0).max((x1 - x0) * 0.05);
    let height = z_span * scale + 2.0 * MARGIN;
    let px = |x: f64| MARGIN + (x - x0) * scale;
    let pz = |z: f64| height - MARGIN - (z - z0) * scale;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height:.0}" viewBox="0 0 {WIDTH} {height:.0}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        out,
        "<title>saltus plan: {} — {} hops</title>",
        m.scenario.name,
        plan.hops().len()
    );
    // Axes with ticks in metres.
    let (tx, tz) = (tick(x1 - x0), tick(z_span));
    let _ = writeln!(out, r##"<g stroke="#ccc" stroke-width="0.5">"##);
    let mut x = (x0 / tx).ceil() * tx;
    while x <= x1 {
        let _ = writeln!(
            out,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}"/><text x="{:.1}" y="{:.1}" text-anchor="middle" stroke="none" fill="black">{x}</text>"#,
            px(x),
            MARGIN,
            px(x),
            height - MARGIN,
            px(x),
            height - MARGIN + 16.0
        );
        x += tx;
    }
    let mut z = (z0 / tz).ceil() * tz;
    while z <= z0 + z_span {
        let _ = writeln!(
            out,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}"/><text x="{:.1}" y="{:.1}" text-anchor="end" stroke="none" fill="black">{z}</text>"#,
            MARGIN,
            pz(z),
            WIDTH - MARGIN,
            pz(z),
            MARGIN - 6.0,
            pz(z) + 4.0
        );
        z += tz;
    }
    let _ = writeln!(out, "</g>");
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">u: distance from the start along start → goal (m)</text>"#,
        WIDTH / 2.0,
        height - 12.0
    );
    let _ = writeln!(
        out,
        r#"<text x="14" y="{:.1}" transform="rotate(-90 14 {:.1})" text-anchor="middle">z (m)</text>"#,
        height / 2.0,
        height / 2.0
    );
    // The chain, coloured by material where the terrain has them, else by slope.
    let names = m.terrain.material_names();
    for (i, w) in v.windows(2).enumerate() {
        let colour = match m.slice.materials.get(i).copied().flatten() {
            Some(id) if !names.is_empty() => {
                MATERIAL_COLOURS[id as usize % MATERIAL_COLOURS.len()].to_owned()
            }
            _ => slope_colour((w[1].z - w[0].z).atan2(w[1].x - w[0].x).to_degrees()),
        };
        let _ = writeln!(
            out,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{colour}" stroke-width="2.5"/>"#,
            px(w[0].x),
            pz(w[0].z),
            px(w[1].x),
            pz(w[1].z)
        );
    }
    // Graph nodes: vertices and the k points inside every segment.
    let k = plan.points_per_segment;
    let _ = writeln!(out, r##"<g fill="#444">"##);
    for w in v.windows(2) {
        for j in 0..=k {
            let f = j as f64 / (k + 1) as f64;
            let (x, z) = (w[0].x + f * (w[1].x - w[0].x), w[0].z + f * (w[1].z - w[0].z));
            let _ = writeln!(
                out,
                r#"<circle cx="{:.2}" cy="{:.2}" r="{}"/>"#,
                px(x),
                pz(z),
                if j == 0 { 2.0 } else { 1.2 }
            );
        }
    }
    let _ = writeln!(out, "</g>");
    // Hop arcs and apexes.
    for (h, arc) in plan.hops().iter().zip(&arcs) {
        let points: Vec<String> =
            arc.iter().map(|&(x, z)| format!("{:.2},{:.2}", px(x), pz(z))).collect();
        let _ = writeln!(
            out,
            r##"<polyline points="{}" fill="none" stroke="#2ca02c" stroke-width="2"/>"##,
            points.join(" ")
        );
        let _ = writeln!(
            out,
            r##"<circle cx="{:.2}" cy="{:.2}" r="3" fill="none" stroke="#2ca02c"/>"##,
            px(h.apex.x),
            pz(h.apex.z)
        );
    }
    if let (Some(s), Some(e)) = (v.first(), v.last()) {
        let _ = writeln!(
            out,
            r##"<text x="{:.1}" y="{:.1}" fill="#d62728">s</text><text x="{:.1}" y="{:.1}" fill="#d62728">g</text>"##,
            px(s.x) - 4.0,
            pz(s.z) + 16.0,
            px(e.x) - 4.0,
            pz(e.z) + 16.0
        );
    }
    let _ = writeln!(out, "</svg>");
    Some(out)
}

/// A box plot of the open-loop landing errors per hop (whiskers min to max, box q1 to q3,
/// median line), like the paper's Fig. 6b.
pub fn boxplot_svg(open: &saltus_montecarlo::OpenLoop) -> String {
    let stats: Vec<_> = open.landings.iter().map(|l| (l.hop, l.error_m)).collect();
    let top = stats.iter().filter_map(|(_, s)| s.map(|s| s.max)).fold(0.0, f64::max).max(1e-3);
    let (w, h) = (160.0 + 90.0 * stats.len() as f64, 420.0);
    let y = |v: f64| h - MARGIN - v / top * (h - 2.0 * MARGIN);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        out,
        r#"<rect width="100%" height="100%" fill="white"/><title>open-loop landing errors</title>"#
    );
    let t = tick(top);
    let mut v = 0.0;
    while v <= top + 1e-12 {
        let _ = writeln!(
            out,
            r##"<line x1="{MARGIN}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{v}</text>"##,
            y(v),
            w - 20.0,
            y(v),
            MARGIN - 6.0,
            y(v) + 4.0
        );
        v += t;
    }
    let _ = writeln!(
        out,
        r#"<text x="14" y="{:.1}" transform="rotate(-90 14 {:.1})" text-anchor="middle">distance error (m)</text>"#,
        h / 2.0,
        h / 2.0
    );
    for (k, (hop, s)) in stats.iter().enumerate() {
        let cx = MARGIN + 60.0 + 90.0 * k as f64;
        let _ = writeln!(
            out,
            r#"<text x="{cx:.1}" y="{:.1}" text-anchor="middle">landing {hop}</text>"#,
            h - MARGIN + 18.0
        );
        let Some(s) = s else { continue };
        let _ = writeln!(
            out,
            r##"<line x1="{cx:.1}" y1="{:.1}" x2="{cx:.1}" y2="{:.1}" stroke="#333"/>"##,
            y(s.min),
            y(s.max)
        );
        let _ = writeln!(
            out,
            r##"<rect x="{:.1}" y="{:.1}" width="40" height="{:.1}" fill="#9ecae1" stroke="#333"/>"##,
            cx - 20.0,
            y(s.q3),
            (y(s.q1) - y(s.q3)).max(0.5)
        );
        let _ = writeln!(
            out,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#d62728" stroke-width="2"/>"##,
            cx - 20.0,
            y(s.median),
            cx + 20.0,
            y(s.median)
        );
    }
    let _ = writeln!(out, "</svg>");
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
/// from above or from the side, axes in metres with equal scales.
pub fn trajectories_svg(
    m: &Mission,
    planned: &[saltus_lift::Hop3d],
    open: &saltus_montecarlo::OpenLoop,
    view: View,
) -> String {
    let (sn, cs) = m.slice.heading_rad.sin_cos();
    let s = m.slice.start;
    let project = |p: &[f64; 3]| match view {
        View::Top => (p[0], p[1]),
        View::Side => ((p[0] - s[0]) * cs + (p[1] - s[1]) * sn, p[2]),
    };
    let planned_arcs: Vec<Vec<(f64, f64)>> =
        planned.iter().map(|h| h.samples(48).iter().map(project).collect()).collect();
    let traces: Vec<Vec<(f64, f64)>> =
        open.traces.iter().flatten().map(|t| t.iter().map(project).collect()).collect();
    let ground: Vec<(f64, f64)> = match view {
        View::Side => m.chain.vertices().iter().map(|v| (v.x, v.z)).collect(),
        View::Top => Vec::new(),
    };
    let all = || planned_arcs.iter().flatten().chain(traces.iter().flatten()).chain(ground.iter());
    let (x0, x1) =
        all().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (y0, y1) =
        all().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.1), a.1.max(p.1)));
    let (x0, x1, y0, y1) = (x0 - 1.0, x1 + 1.0, y0 - 1.0, y1 + 1.0);
    let scale = ((WIDTH - 2.0 * MARGIN) / (x1 - x0)).min(700.0 / (y1 - y0));
    let height = (y1 - y0) * scale + 2.0 * MARGIN;
    let px = |x: f64| MARGIN + (x - x0) * scale;
    let py = |y: f64| height - MARGIN - (y - y0) * scale;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height:.0}" viewBox="0 0 {WIDTH} {height:.0}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let (xlabel, ylabel) = match view {
        View::Top => ("x east (m)", "y north (m)"),
        View::Side => ("distance from the start along start → goal (m)", "z (m)"),
    };
    let (tx, ty) = (tick(x1 - x0), tick(y1 - y0));
    let mut x = (x0 / tx).ceil() * tx;
    while x <= x1 {
        let _ = writeln!(
            out,
            r##"<line x1="{:.1}" y1="{MARGIN}" x2="{:.1}" y2="{:.1}" stroke="#eee"/><text x="{:.1}" y="{:.1}" text-anchor="middle">{x}</text>"##,
            px(x),
            px(x),
            height - MARGIN,
            px(x),
            height - MARGIN + 16.0
        );
        x += tx;
    }
    let mut y = (y0 / ty).ceil() * ty;
    while y <= y1 {
        let _ = writeln!(
            out,
            r##"<line x1="{MARGIN}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#eee"/><text x="{:.1}" y="{:.1}" text-anchor="end">{y}</text>"##,
            py(y),
            WIDTH - MARGIN,
            py(y),
            MARGIN - 6.0,
            py(y) + 4.0
        );
        y += ty;
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{xlabel}</text><text x="14" y="{:.1}" transform="rotate(-90 14 {:.1})" text-anchor="middle">{ylabel}</text>"#,
        WIDTH / 2.0,
        height - 12.0,
        height / 2.0,
        height / 2.0
    );
    let line = |out: &mut String, pts: &[(f64, f64)], style: &str| {
        let p: Vec<String> =
            pts.iter().map(|&(a, b)| format!("{:.2},{:.2}", px(a), py(b))).collect();
        let _ = writeln!(out, r#"<polyline points="{}" fill="none" {style}/>"#, p.join(" "));
    };
    if !ground.is_empty() {
        line(&mut out, &ground, r##"stroke="#555" stroke-width="2""##);
    }
    for t in &traces {
        line(&mut out, t, r##"stroke="#1f77b4" stroke-opacity="0.25" stroke-width="1""##);
    }
    for a in &planned_arcs {
        line(&mut out, a, r##"stroke="#2ca02c" stroke-width="2.5""##);
    }
    let _ = writeln!(out, "</svg>");
    out
}
