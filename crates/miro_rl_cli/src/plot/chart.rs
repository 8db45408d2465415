//! One set of axes: title, grid and ticks, the axes box and labels, vertical markers, the series.

use std::fmt::Write as _;

use super::axes::{fit_range, nice_ticks, tick_label};
use super::text::{esc, num};
use super::{legend, Panel, Series, AXIS, GRID};

/// Draws the panel's chart into `s`.
pub(super) fn draw(s: &mut String, p: &Panel) {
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
                legend::marker(s, se.marker, px(x), py(y), r, &se.color);
            }
        }
        s.push_str("</g>\n");
    }
    if c.legend && !c.series.is_empty() {
        legend::draw_inner(s, c, (x0, y0, w, h), &px, &py);
    }
    s.push_str("</g>\n");
}
