//! Voltage smoothing with hysteresis.

use super::VoltageMap;

/// Follows a noisy voltage: a low-pass filter, then the level with hysteresis, so the level
/// (and the decision) does not flicker at a boundary.
#[derive(Debug, Clone)]
pub struct LevelTracker {
    /// Weight of a new reading in the filter, (0, 1].
    pub smoothing: f64,
    /// Volts the filtered voltage must pass a boundary by before the level changes.
    pub hysteresis: f64,
    filtered: Option<f64>,
    level: Option<u8>,
}

impl LevelTracker {
    pub fn new(smoothing: f64, hysteresis: f64) -> Self {
        LevelTracker { smoothing, hysteresis, filtered: None, level: None }
    }

    pub fn voltage(&self) -> Option<f64> {
        self.filtered
    }

    pub fn level(&self) -> Option<u8> {
        self.level
    }

    /// Feeds a (sane, finite) reading; returns the level, and whether it changed.
    pub fn update(&mut self, voltage: f64, map: &VoltageMap) -> (u8, bool) {
        let f = match self.filtered {
            Some(f) => f + self.smoothing * (voltage - f),
            None => voltage,
        };
        self.filtered = Some(f);
        let raw = map.level(f);
        let new = match self.level {
            None => raw,
            Some(cur) if raw > cur => {
                // Rising: the filtered voltage must clear the boundary above `cur` by the margin.
                if map.level(f - self.hysteresis) > cur {
                    map.level(f - self.hysteresis)
                } else {
                    cur
                }
            }
            Some(cur) if raw < cur => {
                if map.level(f + self.hysteresis) < cur {
                    map.level(f + self.hysteresis)
                } else {
                    cur
                }
            }
            Some(cur) => cur,
        };
        let changed = self.level != Some(new);
        self.level = Some(new);
        (new, changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_tracker_has_hysteresis() {
        let m = VoltageMap::default();
        let mut t = LevelTracker::new(1.0, 0.02);
        assert_eq!(t.update(4.45, &m), (2, true));
        assert_eq!(t.update(4.39, &m), (2, false)); // within the margin of the 4.4 V boundary
        assert_eq!(t.update(4.41, &m), (2, false));
        assert_eq!(t.update(4.37, &m), (1, true));
        assert_eq!(t.update(4.41, &m), (1, false));
        assert_eq!(t.update(4.43, &m), (2, true));
    }

    #[test]
    fn smoothing_filters_a_spike() {
        let m = VoltageMap::default();
        let mut t = LevelTracker::new(0.2, 0.0);
        assert_eq!(t.update(5.5, &m), (6, true));
        // One reading at 4.5 V moves the filtered voltage a fifth of the way: still level 6.
        assert_eq!(t.update(4.5, &m), (6, false));
        assert!((t.voltage().unwrap() - 5.3).abs() < 1e-12);
    }
}
