//! Legends (inside a chart, or along the bottom of a figure) and the markers of their entries.

use std::fmt::Write as _;

use super::text::{esc, num};
use super::{Chart, LegendEntry, Marker, AXIS};

/// A legend inside the axes `(x0, y0, w, h)`, in the corner that covers the fewest data points.
pub(super) fn draw_inner(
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

/// A legend of `entries` centred on a line at `y`.
pub(super) fn draw_bottom(s: &mut String, entries: &[LegendEntry], width: f64, y: f64) {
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

/// A marker of kind `m` and size `r` centred on `(x, y)`.
pub(super) fn marker(s: &mut String, m: Marker, x: f64, y: f64, r: f64, color: &str) {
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
