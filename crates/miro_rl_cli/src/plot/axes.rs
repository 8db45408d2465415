//! Axis ranges and ticks: round numbers that cover the data.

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

pub(super) fn clean_zero(v: f64) -> f64 {
    if v.abs() < 1e-12 {
        0.0
    } else {
        v
    }
}

/// The range of the data, padded, widened to round numbers.
pub(super) fn fit_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

pub(super) fn tick_label(v: f64, ticks: &[f64]) -> String {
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
}
