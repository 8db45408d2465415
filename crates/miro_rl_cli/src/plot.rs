//! A small hand-made SVG plotter: line charts with markers, a legend, axis labels, a title and
//! labelled vertical markers, laid out alone or as a grid of panels. Enough for the paper's
//! figures and nothing more; PNG output renders this SVG (see [`crate::render`]).

use std::fmt::Write as _;

/// Line colours (a colour-blind-safe palette: Okabe & Ito).
pub const COLORS: [&str; 4] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7"];
const FONT: &str = "DejaVu Sans, Arial, Helvetica, sans-serif";
const AXIS: &str = "#333333";
const GRID: &str = "#e5e5e5";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    None,
    Circle,
    Square,
    Triangle,
    Diamond,
}

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub color: String,
    pub points: Vec<(f64, f64)>,
    pub marker: Marker,
    /// Drawn thicker and on top (the persona's liked action, say).
    pub emphasis: bool,
}

impl Series {
    pub fn new(name: impl Into<String>, color: &str, points: Vec<(f64, f64)>, marker: Marker) -> Self {
        Series { name: name.into(), color: color.to_string(), points, marker, emphasis: false }
    }
}

/// A labelled vertical dashed line at `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct VLine {
    pub x: f64,
    pub label: String,
    pub color: String,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Axis ranges; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Tick positions; `None` picks round numbers.
    pub x_ticks: Option<Vec<f64>>,
    pub y_ticks: Option<Vec<f64>>,
    pub series: Vec<Series>,
    pub vlines: Vec<VLine>,
    /// Draw a legend inside the axes, in the corner with the fewest data points.
    pub legend: bool,
}

/// A chart placed in a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub x: f64,
    pub y: f64,
    pub width: f64,
    pub height: f64,
    pub chart: Chart,
}

/// A legend entry drawn below the panels of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub name: String,
    pub color: String,
    pub marker: Marker,
    pub emphasis: bool,
}

/// A whole picture: a title, panels, and an optional legend along the bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub width: f64,
    pub height: f64,
    pub title: Option<String>,
    pub panels: Vec<Panel>,
    pub legend: Vec<LegendEntry>,
}

impl Figure {
    /// A figure holding one chart.
    pub fn single(chart: Chart, width: f64, height: f64) -> Self {
        Figure {
            width,
            height,
            title: None,
            panels: vec![Panel { x: 0.0, y: 0.0, width, height, chart }],
            legend: Vec::new(),
        }
    }

    /// A `columns`-wide grid of charts under a title, with a shared legend below.
    pub fn grid(
        title: impl Into<String>,
        charts: Vec<Chart>,
        columns: usize,
        panel_size: (f64, f64),
        legend: Vec<LegendEntry>,
    ) -> Self {
        let columns = columns.max(1);
        let rows = charts.len().div_ceil(columns);
        let top = 40.0;
        let bottom = if legend.is_empty() { 10.0 } else { 44.0 };
        let (pw, ph) = panel_size;
        let panels = charts
            .into_iter()
            .enumerate()
            .map(|(i, chart)| Panel {
                x: (i % columns) as f64 * pw,
                y: top + (i / columns) as f64 * ph,
                width: pw,
                height: ph,
                chart,
            })
            .collect();
        Figure {
            width: columns as f64 * pw,
            height: top + rows as f64 * ph + bottom,
            title: Some(title.into()),
            panels,
            legend,
        }
    }

    pub fn to_svg(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{FONT}">"#,
            w = num(self.width),
            h = num(self.height)
        );
        let _ = writeln!(
            s,
            r#"<rect x="0" y="0" width="{}" height="{}" fill="white"/>"#,
            num(self.width),
            num(self.height)
        );
        if let Some(t) = &self.title {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="26" font-size="17" font-weight="bold" text-anchor="middle" fill="{AXIS}">{}</text>"#,
                num(self.width / 2.0),
                esc(t)
            );
        }
        for p in &self.panels {
            draw_chart(&mut s, p);
        }
        if !self.legend.is_empty() {
            draw_bottom_legend(&mut s, &self.legend, self.width, self.height - 22.0);
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Round tick positions covering `[lo, hi]`, about `target` of them.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let step = nice_step((hi - lo) / target.max(1) as f64);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| clean_zero(i as f64 * step)).collect()
}

fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn clean_zero(v: f64) -> f64 {
    if v.abs() < 1e-12 {
        0.0
    } else {
        v
    }
}

/// The range of the data, padded, widened to round numbers.
fn fit_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let pad = if lo.abs() > 1.0 { lo.abs() * 0.1 } else { 1.0 };
        lo -= pad;
        hi += pad;
    }
    let pad = (hi - lo) * 0.05;
    let step = nice_step((hi - lo + 2.0 * pad) / 6.0);
    (((lo - pad) / step).floor() * step, ((hi + pad) / step).ceil() * step)
}

fn tick_label(v: f64, ticks: &[f64]) -> String {
    // The fewest decimals that show every tick exactly.
    let exact = |d: i32| {
        ticks.iter().chain([&v]).all(|t| {
            let scaled = t * 10f64.powi(d);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.abs().max(1.0)
        })
    };
    let decimals = (0..=6).find(|d| exact(*d)).unwrap_or(6) as usize;
    format!("{:.*}", decimals, clean_zero(v))
}

fn draw_chart(s: &mut String, p: &Panel) {
    let c = &p.chart;
    let (ml, mr, mt, mb) = (72.0, 18.0, 34.0, 50.0);
    let (x0, y0) = (p.x + ml, p.y + mt);
    let (w, h) = ((p.width - ml - mr).max(10.0), (p.height - mt - mb).max(10.0));
    let xs = c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).chain(c.vlines.iter().map(|v| v.x));
    let (xlo, xhi) = c.x_range.unwrap_or_else(|| fit_range(xs));
    let (ylo, yhi) = c.y_range.unwrap_or_else(|| fit_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1))));
    let xspan = if xhi > xlo { xhi - xlo } else { 1.0 };
    let yspan = if yhi > ylo { yhi - ylo } else { 1.0 };
    let px = |x: f64| x0 + (x - xlo) / xspan * w;
    let py = |y: f64| y0 + h - (y - ylo) / yspan * h;
    let x_ticks = c.x_ticks.clone().unwrap_or_else(|| nice_ticks(xlo, xhi, 6));
    let y_ticks = c.y_ticks.clone().unwrap_or_else(|| nice_ticks(ylo, yhi, 6));

    let _ = writeln!(s, r#"<g class="chart">"#);
    // Title.
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="14" font-weight="bold" text-anchor="middle" fill="{AXIS}">{}</text>"#,
        num(x0 + w / 2.0),
        num(p.y + 22.0),
        esc(&c.title)
    );
    // Grid and ticks.
    for &t in y_ticks.iter().filter(|t| **t >= ylo - 1e-9 && **t <= yhi + 1e-9) {
        let y = py(t);
        let _ = writeln!(
            s,
            r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{GRID}" stroke-width="1"/>"#,
            num(x0),
            num(x0 + w),
            y = num(y)
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="11" text-anchor="end" fill="{AXIS}">{}</text>"#,
            num(x0 - 6.0),
            num(y + 4.0),
            tick_label(t, &y_ticks)
        );
    }
    for &t in x_ticks.iter().filter(|t| **t >= xlo - 1e-9 && **t <= xhi + 1e-9) {
        let x = px(t);
        let _ = writeln!(
            s,
            r#"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="{GRID}" stroke-width="1"/>"#,
            num(y0),
            num(y0 + h),
            x = num(x)
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="11" text-anchor="middle" fill="{AXIS}">{}</text>"#,
            num(x),
            num(y0 + h + 16.0),
            tick_label(t, &x_ticks)
        );
    }
    // Axes box.
    let _ = writeln!(
        s,
        r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{AXIS}" stroke-width="1"/>"#,
        num(x0),
        num(y0),
        num(w),
        num(h)
    );
    // Axis labels.
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="12" text-anchor="middle" fill="{AXIS}">{}</text>"#,
        num(x0 + w / 2.0),
        num(y0 + h + 36.0),
        esc(&c.x_label)
    );
    let (lx, ly) = (p.x + 16.0, y0 + h / 2.0);
    let _ = writeln!(
        s,
        r#"<text x="{lx}" y="{ly}" font-size="12" text-anchor="middle" fill="{AXIS}" transform="rotate(-90 {lx} {ly})">{}</text>"#,
        esc(&c.y_label),
        lx = num(lx),
        ly = num(ly)
    );
    // Vertical markers.
    for v in &c.vlines {
        let x = px(v.x);
        let _ = writeln!(
            s,
            r#"<line class="vline" x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="{}" stroke-width="1.5" stroke-dasharray="6 4"/>"#,
            num(y0),
            num(y0 + h),
            v.color,
            x = num(x)
        );
        let right_half = x > x0 + w * 0.6;
        let (tx, anchor) = if right_half { (x - 5.0, "end") } else { (x + 5.0, "start") };
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="12" text-anchor="{anchor}" fill="{}">{}</text>"#,
            num(tx),
            num(y0 + h - 10.0),
            v.color,
            esc(&v.label)
        );
    }
    // Series: plain ones first, emphasised ones on top.
    let mut order: Vec<&Series> = c.series.iter().collect();
    order.sort_by_key(|s| s.emphasis);
    for se in order {
        let width = if se.emphasis { 3.5 } else { 1.8 };
        let opacity = if se.emphasis || !c.series.iter().any(|s| s.emphasis) { 1.0 } else { 0.75 };
        let pts: Vec<String> = se
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|&(x, y)| format!("{},{}", num(px(x)), num(py(y))))
            .collect();
        let _ = writeln!(s, r#"<g class="series" data-name="{}" opacity="{}">"#, esc(&se.name), num(opacity));
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{}" stroke-linejoin="round"/>"#,
            pts.join(" "),
            se.color,
            num(width)
        );
        if se.points.len() <= 60 {
            let r = if se.emphasis { 4.5 } else { 3.5 };
            for &(x, y) in se.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
                marker(s, se.marker, px(x), py(y), r, &se.color);
            }
        }
        s.push_str("</g>\n");
    }
    if c.legend && !c.series.is_empty() {
        draw_inner_legend(s, c, (x0, y0, w, h), &px, &py);
    }
    s.push_str("</g>\n");
}

fn draw_inner_legend(
    s: &mut String,
    c: &Chart,
    (x0, y0, w, h): (f64, f64, f64, f64),
    px: &dyn Fn(f64) -> f64,
    py: &dyn Fn(f64) -> f64,
) {
    let line_h = 18.0;
    let longest = c.series.iter().map(|s| s.name.chars().count()).max().unwrap_or(0) as f64;
    let lw = 44.0 + longest * 7.0;
    let lh = 10.0 + line_h * c.series.len() as f64;
    let pad = 8.0;
    let corners = [
        (x0 + w - lw - pad, y0 + pad),
        (x0 + pad, y0 + pad),
        (x0 + w - lw - pad, y0 + h - lh - pad),
        (x0 + pad, y0 + h - lh - pad),
    ];
    let inside = |&(cx, cy): &(f64, f64)| {
        c.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|&&(x, y)| {
                let (x, y) = (px(x), py(y));
                x >= cx - 6.0 && x <= cx + lw + 6.0 && y >= cy - 6.0 && y <= cy + lh + 6.0
            })
            .count()
    };
    let (lx, ly) = corners.iter().copied().min_by_key(|c| inside(c)).unwrap_or(corners[0]);
    let _ = writeln!(
        s,
        r##"<g class="legend"><rect x="{}" y="{}" width="{}" height="{}" fill="white" fill-opacity="0.9" stroke="#999999" stroke-width="0.8" rx="3"/>"##,
        num(lx),
        num(ly),
        num(lw),
        num(lh)
    );
    for (i, se) in c.series.iter().enumerate() {
        let y = ly + 5.0 + line_h * (i as f64 + 0.5);
        legend_entry(s, lx + 8.0, y, &se.name, &se.color, se.marker, se.emphasis);
    }
    s.push_str("</g>\n");
}

fn draw_bottom_legend(s: &mut String, entries: &[LegendEntry], width: f64, y: f64) {
    let widths: Vec<f64> = entries.iter().map(|e| 46.0 + e.name.chars().count() as f64 * 7.0).collect();
    let total: f64 = widths.iter().sum::<f64>() + 16.0 * (entries.len().saturating_sub(1)) as f64;
    let mut x = ((width - total) / 2.0).max(8.0);
    s.push_str("<g class=\"legend\">\n");
    for (e, w) in entries.iter().zip(&widths) {
        legend_entry(s, x, y, &e.name, &e.color, e.marker, e.emphasis);
        x += w + 16.0;
    }
    s.push_str("</g>\n");
}

fn legend_entry(s: &mut String, x: f64, y: f64, name: &str, color: &str, m: Marker, emphasis: bool) {
    let width = if emphasis { 3.5 } else { 1.8 };
    let _ = writeln!(
        s,
        r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{color}" stroke-width="{}"/>"#,
        num(x),
        num(x + 28.0),
        num(width),
        y = num(y)
    );
    marker(s, m, x + 14.0, y, 3.5, color);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="12" fill="{AXIS}"{}>{}</text>"#,
        num(x + 36.0),
        num(y + 4.0),
        if emphasis { r#" font-weight="bold""# } else { "" },
        esc(name)
    );
}

fn marker(s: &mut String, m: Marker, x: f64, y: f64, r: f64, color: &str) {
    let _ = match m {
        Marker::None => Ok(()),
        Marker::Circle => writeln!(s, r#"<circle cx="{}" cy="{}" r="{}" fill="{color}"/>"#, num(x), num(y), num(r)),
        Marker::Square => writeln!(
            s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{color}"/>"#,
            num(x - r),
            num(y - r),
            num(2.0 * r),
            num(2.0 * r)
        ),
        Marker::Triangle => writeln!(
            s,
            r#"<polygon points="{},{} {},{} {},{}" fill="{color}"/>"#,
            num(x),
            num(y - 1.2 * r),
            num(x + 1.1 * r),
            num(y + 0.8 * r),
            num(x - 1.1 * r),
            num(y + 0.8 * r)
        ),
        Marker::Diamond => writeln!(
            s,
            r#"<polygon points="{},{} {},{} {},{} {},{}" fill="{color}"/>"#,
            num(x),
            num(y - 1.3 * r),
            num(x + 1.3 * r),
            num(y),
            num(x),
            num(y + 1.3 * r),
            num(x - 1.3 * r),
            num(y)
        ),
    };
}

/// A coordinate with at most two decimals, no trailing zeros.
fn num(v: f64) -> String {
    let s = format!("{:.2}", clean_zero(v));
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Escapes text for SVG content and attributes.
pub fn esc(t: &str) -> String {
    let mut out = String::with_capacity(t.len());
    for ch in t.chars() {
        match ch {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round() {
        assert_eq!(nice_ticks(0.0, 1.0, 4), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(nice_ticks(-120.0, 480.0, 6), vec![-100.0, 0.0, 100.0, 200.0, 300.0, 400.0]);
        assert_eq!(nice_ticks(1.0, 1.0, 6), vec![1.0]);
        let t = nice_ticks(0.0, 1.0, 4);
        assert_eq!(tick_label(0.25, &t), "0.25");
        assert_eq!(tick_label(300.0, &[200.0, 300.0]), "300");
        assert_eq!(tick_label(0.5, &[0.0, 0.5, 1.0]), "0.5");
    }

    #[test]
    fn svg_has_the_parts() {
        let chart = Chart {
            title: "a <title> & more".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::new("one", COLORS[0], vec![(0.0, 1.0), (1.0, 2.0)], Marker::Circle),
                Series::new("two", COLORS[1], vec![(0.0, 2.0), (1.0, 1.0)], Marker::Square),
            ],
            vlines: vec![VLine { x: 0.5, label: "cross".into(), color: "#000".into() }],
            legend: true,
            ..Default::default()
        };
        let svg = Figure::single(chart, 400.0, 300.0).to_svg();
        assert!(svg.starts_with("<svg "));
        assert!(svg.trim_end().ends_with("</svg>"));
        for part in
            ["a &lt;title&gt; &amp; more", ">one<", ">two<", "stroke-dasharray", ">cross<", "<circle", "<rect x"]
        {
            assert!(svg.contains(part), "{part} missing from {svg}");
        }
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn degenerate_data_still_draws() {
        let chart = Chart {
            series: vec![Series::new("flat", COLORS[0], vec![(0.0, 0.0), (0.0, 0.0)], Marker::None)],
            ..Default::default()
        };
        let svg = Figure::single(chart, 300.0, 200.0).to_svg();
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
        let empty = Figure::single(Chart::default(), 300.0, 200.0).to_svg();
        assert!(!empty.contains("NaN"));
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.256), "1.26");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(-2.5), "-2.5");
    }
}
