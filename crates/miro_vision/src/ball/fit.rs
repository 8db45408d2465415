//! Circle geometry: the least-squares circle through edge points, and a disc's area inside the frame.

/// Least-squares circle through points: an algebraic (Kasa) fit, refined by Gauss-Newton on the geometric
/// distance. Returns (cx, cy, r, rms radial error), or None if degenerate.
pub(super) fn fit_circle(pts: &[[f64; 2]]) -> Option<(f64, f64, f64, f64)> {
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (mx, my) = (mx / n, my / n);
    // Kasa in centred coordinates: minimise sum (u^2 + v^2 + D u + E v + F)^2.
    let (mut suu, mut svv, mut suv, mut su, mut sv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut szu, mut szv, mut sz) = (0.0, 0.0, 0.0);
    for p in pts {
        let (u, v) = (p[0] - mx, p[1] - my);
        let z = u * u + v * v;
        suu += u * u;
        svv += v * v;
        suv += u * v;
        su += u;
        sv += v;
        szu += z * u;
        szv += z * v;
        sz += z;
    }
    let a = [[suu, suv, su], [suv, svv, sv], [su, sv, n]];
    let b = [-szu, -szv, -sz];
    let [d, e, f] = solve3(a, b)?;
    let (mut cx, mut cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy - f;
    if r2.is_nan() || r2 <= 0.0 {
        return None;
    }
    let mut r = r2.sqrt();
    // Gauss-Newton on sum (|p - c| - r)^2.
    for _ in 0..10 {
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        for p in pts {
            let (du, dv) = (p[0] - mx - cx, p[1] - my - cy);
            let dist = du.hypot(dv);
            if dist < 1e-12 {
                continue;
            }
            let res = dist - r;
            let j = [-du / dist, -dv / dist, -1.0];
            for k in 0..3 {
                jtr[k] += j[k] * res;
                for l in 0..3 {
                    jtj[k][l] += j[k] * j[l];
                }
            }
        }
        let Some(step) = solve3(jtj, [-jtr[0], -jtr[1], -jtr[2]]) else { break };
        cx += step[0];
        cy += step[1];
        r += step[2];
        if step.iter().all(|s| s.abs() < 1e-6) {
            break;
        }
    }
    if !(r > 0.0 && r.is_finite()) {
        return None;
    }
    let ss: f64 = pts.iter().map(|p| ((p[0] - mx - cx).hypot(p[1] - my - cy) - r).powi(2)).sum();
    Some((cx + mx, cy + my, r, (ss / n).sqrt()))
}

/// Solves a 3x3 linear system by Cramer's rule; None if (nearly) singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if d.is_nan() || d.abs() <= 1e-12 * scale.powi(3) {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(m) / d;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The area (in pixels) of the disc inside the frame `[-0.5, w - 0.5] x [-0.5, h - 0.5]`, by counting the
/// pixel centres inside it row by row.
pub(super) fn disc_area_in_frame(cx: f64, cy: f64, r: f64, w: usize, h: usize) -> f64 {
    let y0 = (cy - r).ceil().max(0.0) as i64;
    let y1 = (cy + r).floor().min(h as f64 - 1.0) as i64;
    let mut n = 0i64;
    for y in y0..=y1 {
        let dy = y as f64 - cy;
        let half = (r * r - dy * dy).max(0.0).sqrt();
        let x0 = (cx - half).ceil().max(0.0) as i64;
        let x1 = (cx + half).floor().min(w as f64 - 1.0) as i64;
        n += (x1 - x0 + 1).max(0);
    }
    n as f64
}
