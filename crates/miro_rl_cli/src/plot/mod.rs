//! A small hand-made SVG plotter: line charts with markers, a legend, axis labels, a title and
//! labelled vertical markers, laid out alone or as a grid of panels. Enough for the paper's
//! figures and nothing more; PNG output renders this SVG (see [`crate::render`]).
//!
//! `axes` picks ranges and ticks, `chart` draws one set of axes with its lines, `legend` the
//! legends and markers, `text` writes numbers and text into SVG.

mod axes;
mod chart;
mod legend;
mod text;

use std::fmt::Write as _;

pub use axes::nice_ticks;
pub use text::esc;
use text::num;

/// Line colours (a colour-blind-safe palette: Okabe & Ito).
pub const COLORS: [&str; 4] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7"];
const FONT: &str = "DejaVu Sans, Arial, Helvetica, sans-serif";
/// The colour of axes, ticks and labels.
const AXIS: &str = "#333333";
/// The colour of the grid lines.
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
            chart::draw(&mut s, p);
        }
        if !self.legend.is_empty() {
            legend::draw_bottom(&mut s, &self.legend, self.width, self.height - 22.0);
        }
        s.push_str("</svg>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
