//! The one SVG writer of the figures: a document whose every text is escaped, and a plot frame
//! on it with data coordinates and axes whose ticks are computed from their index.

use std::fmt::Write as _;

/// Width of every figure, px.
pub(crate) const WIDTH: f64 = 1000.0;
/// Margin around a plot's data, px.
const MARGIN: f64 = 60.0;

/// Tick spacing of about an eighth of `span`: 1, 2 or 5 times a power of ten.
pub(crate) fn tick(span: f64) -> f64 {
    let raw = (span / 8.0).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&t| t >= raw).unwrap_or(10.0 * p)
}

/// The multiples of `step` in [lo, hi], each computed from its index (never accumulated), with
/// its label in as many decimals as the step needs. An end within 1e-9 of a step of a multiple
/// has its tick (1.2 / 0.2 is 5.999999999999999 in f64).
pub(crate) fn ticks(lo: f64, hi: f64, step: f64) -> Vec<(f64, String)> {
    const SLACK: f64 = 1e-9;
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let (first, last) = ((lo / step - SLACK).ceil() as i64, (hi / step + SLACK).floor() as i64);
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            (v, format!("{v:.decimals$}"))
        })
        .collect()
}

/// The smallest and largest of `values` (infinite both ways when there are none).
pub(crate) fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(v), a.1.max(v)))
}

/// Text with the five XML special characters escaped.
pub(crate) fn escape(text: &str) -> String {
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

/// How a text is anchored at its position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Anchor {
    /// The text starts at x.
    Start,
    /// The text is centred on x.
    Middle,
    /// The text ends at x.
    End,
}

/// An SVG document in pixels, y down. Attributes are the writer's own constants (styles);
/// text content goes through [`escape`].
pub(crate) struct Doc {
    out: String,
}

impl Doc {
    /// A white `width` x `height` px document with its `<title>`.
    pub(crate) fn new(width: f64, height: f64, title: &str) -> Self {
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(
            out,
            r#"<rect width="100%" height="100%" fill="white"/><title>{}</title>"#,
            escape(title)
        );
        Self { out }
    }

    /// `text` at (x, y) px; `style` adds attributes (a fill, a font size, a transform).
    pub(crate) fn text(&mut self, (x, y): (f64, f64), anchor: Anchor, style: &str, text: &str) {
        let anchor = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let space = if style.is_empty() { "" } else { " " };
        let _ = writeln!(
            self.out,
            r#"<text x="{x:.1}" y="{y:.1}" text-anchor="{anchor}"{space}{style}>{}</text>"#,
            escape(text)
        );
    }

    /// A line from `a` to `b`, px.
    pub(crate) fn line(&mut self, a: (f64, f64), b: (f64, f64), style: &str) {
        let _ = writeln!(
            self.out,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" {style}/>"#,
            a.0, a.1, b.0, b.1
        );
    }

    /// A rectangle with its top-left corner at (x, y), px.
    pub(crate) fn rect(&mut self, (x, y): (f64, f64), (w, h): (f64, f64), style: &str) {
        let _ = writeln!(
            self.out,
            r#"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" {style}/>"#
        );
    }

    /// A circle of radius `r` px at (x, y) px.
    pub(crate) fn circle(&mut self, (x, y): (f64, f64), r: f64, style: &str) {
        let _ = writeln!(self.out, r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r}" {style}/>"#);
    }

    /// A `polyline` or `polygon` through `points`, px.
    pub(crate) fn shape(
        &mut self,
        tag: &str,
        points: impl Iterator<Item = (f64, f64)>,
        style: &str,
    ) {
        let p: Vec<String> = points.map(|(x, y)| format!("{x:.2},{y:.2}")).collect();
        let _ = writeln!(self.out, r#"<{tag} points="{}" {style}/>"#, p.join(" "));
    }

    /// The finished document.
    pub(crate) fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}

/// How a plot scales its axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Scales {
    /// One unit is as long on both axes (terrain and trajectories).
    Equal,
    /// The data fill the width and the given height.
    Fill,
}

/// A plot: data (x0..x1, y0..y1) inside the margins of a [`Doc`], with grid lines and tick
/// labels.
pub(crate) struct Plot {
    x0: f64,
    y0: f64,
    sx: f64,
    sy: f64,
    height: f64,
    doc: Doc,
}

impl Plot {
    /// A plot of the data ranges, at most `max_height` px of data tall, with its axes.
    pub(crate) fn new(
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
        let mut plot = Self { x0, y0, sx, sy, height, doc: Doc::new(WIDTH, height, title) };
        plot.axes((x0, x1), (y0, y1));
        plot
    }

    /// The pixel of data point (x, y).
    pub(crate) fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (MARGIN + (x - self.x0) * self.sx, self.height - MARGIN - (y - self.y0) * self.sy)
    }

    /// Grid lines and tick labels every [`tick`] units.
    fn axes(&mut self, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) {
        let (tx, ty) = (tick(x1 - x0), tick(y1 - y0));
        let (bottom, right) = (self.height - MARGIN, WIDTH - MARGIN);
        let grid = r##"stroke="#e4e4e4""##;
        for (x, label) in ticks(x0, x1, tx) {
            let p = self.px((x, y0)).0;
            self.doc.line((p, MARGIN), (p, bottom), grid);
            self.doc.text((p, bottom + 16.0), Anchor::Middle, "", &label);
        }
        for (y, label) in ticks(y0, y1, ty) {
            let p = self.px((x0, y)).1;
            self.doc.line((MARGIN, p), (right, p), grid);
            self.doc.text((MARGIN - 6.0, p + 4.0), Anchor::End, "", &label);
        }
    }

    /// The axis labels: `x` under the plot, `y` along its left side.
    pub(crate) fn labels(&mut self, x: &str, y: &str) {
        let (w, h) = (WIDTH / 2.0, self.height / 2.0);
        self.doc.text((w, self.height - 12.0), Anchor::Middle, "", x);
        let turn = format!(r#"transform="rotate(-90 14 {h:.1})""#);
        self.doc.text((14.0, h), Anchor::Middle, &turn, y);
    }

    /// `text` at data point `at`, moved by `offset` px.
    pub(crate) fn text(&mut self, at: (f64, f64), offset: (f64, f64), style: &str, text: &str) {
        let p = self.px(at);
        self.doc.text((p.0 + offset.0, p.1 + offset.1), Anchor::Start, style, text);
    }

    /// A line between two data points.
    pub(crate) fn line(&mut self, (a, b): ((f64, f64), (f64, f64)), style: &str) {
        let (a, b) = (self.px(a), self.px(b));
        self.doc.line(a, b, style);
    }

    /// A circle of radius `r` px at a data point.
    pub(crate) fn circle(&mut self, at: (f64, f64), r: f64, style: &str) {
        let p = self.px(at);
        self.doc.circle(p, r, style);
    }

    /// An open polyline through data points.
    pub(crate) fn polyline(&mut self, points: &[(f64, f64)], style: &str) {
        let style = format!(r#"fill="none" {style}"#);
        let px: Vec<(f64, f64)> = points.iter().map(|&p| self.px(p)).collect();
        self.doc.shape("polyline", px.into_iter(), &style);
    }

    /// A closed polygon through data points.
    pub(crate) fn polygon(&mut self, points: &[(f64, f64)], style: &str) {
        let px: Vec<(f64, f64)> = points.iter().map(|&p| self.px(p)).collect();
        self.doc.shape("polygon", px.into_iter(), style);
    }

    /// The finished document.
    pub(crate) fn finish(self) -> String {
        self.doc.finish()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::float_cmp, reason = "tick spacings are exact multiples")]

    use super::*;

    #[test]
    fn tick_labels_are_computed_not_accumulated() {
        let labels: Vec<String> = ticks(0.0, 1.0, 0.2).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let labels: Vec<String> = ticks(-3.0, 11.0, 5.0).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0", "5", "10"]);
        // 0.1 added 30 times is 3.0000000000000013; the 31st tick is 30 * 0.1 = 3.0.
        let labels: Vec<String> = ticks(0.0, 3.0, 0.1).into_iter().map(|t| t.1).collect();
        assert_eq!((labels.len(), labels[30].as_str()), (31, "3.0"));
        let labels: Vec<String> = ticks(0.0, 1.2, 0.2).into_iter().map(|t| t.1).collect();
        assert_eq!(labels.last().map(String::as_str), Some("1.2"), "{labels:?}");
    }

    #[test]
    fn tick_spacing_is_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(tick(8.0), 1.0);
        assert_eq!(tick(10.0), 2.0);
        assert_eq!(tick(30.0), 5.0);
        assert_eq!(tick(70.0), 10.0);
        assert!((tick(1.2) - 0.2).abs() < 1e-12, "{}", tick(1.2));
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("a & <b> \"c\" 'd'"), "a &amp; &lt;b&gt; &quot;c&quot; &apos;d&apos;");
        let mut doc = Doc::new(10.0, 10.0, "t & u");
        doc.text((1.0, 2.0), Anchor::Start, "", "<x>");
        let svg = doc.finish();
        assert!(svg.contains("<title>t &amp; u</title>") && svg.contains(">&lt;x&gt;</text>"));
    }
}
