//! MiRo-E's command limits and sensor layouts (see the MDK's constants; values from the
//! reference notes, not copied code).

/// Linear speed limit, m/s (`WHEEL_MAX_SPEED_M_PER_S`).
pub const MAX_LINEAR: f64 = 0.4;
/// Angular speed limit, rad/s: 0.4 m/s over half the 0.164 m wheel track.
pub const MAX_ANGULAR: f64 = 0.4 / 0.082;

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Kinematic joints in `position` order.
pub const JOINT_NAMES: [&str; 4] = ["tilt", "lift", "yaw", "pitch"];
pub const JOINT_MIN: [f64; 4] = [-6.0 * DEG, 8.0 * DEG, -55.0 * DEG, -22.0 * DEG];
pub const JOINT_MAX: [f64; 4] = [-6.0 * DEG, 60.0 * DEG, 55.0 * DEG, 8.0 * DEG];
/// Tilt fixed, lift at its calibration (34 degrees), yaw and pitch centred.
pub const JOINT_DEFAULT: [f64; 4] = [-6.0 * DEG, 34.0 * DEG, 0.0, 0.0];

/// `[droop, wag, eye_l, eye_r, ear_l, ear_r]`, each 0..1.
pub const COSMETIC_LEN: usize = 6;
pub const COSMETIC_DEFAULT: [f64; 6] = [0.0, 0.5, 0.0, 0.0, 0.3333, 0.3333];
/// Six LEDs `[LF, LM, LR, RF, RM, RR]`, each `0xAARRGGBB`.
pub const ILLUM_LEN: usize = 6;

/// Touch topics carry 14 pads in bits 0..13.
pub const TOUCH_DEFINED_BITS: u16 = 0x3FFF;
/// The MDK ignores the central body line (bits 0-3): the robot strokes itself there.
pub const BODY_MASK_DEFAULT: u16 = 0x3FF0;
/// Body stroke lines: bits 4-8 and bits 9-13.
pub const BODY_LINES: [(u8, u8); 2] = [(4, 8), (9, 13)];

/// Battery: a 4-cell NiMH pack, nominal 4.8 V. Readings outside this range are not a battery.
pub const SANE_VOLTAGE: (f64, f64) = (3.0, 7.0);

pub fn clip_velocity(linear: f64, angular: f64) -> (f64, f64) {
    let c = |v: f64, m: f64| if v.is_finite() { v.clamp(-m, m) } else { 0.0 };
    (c(linear, MAX_LINEAR), c(angular, MAX_ANGULAR))
}

pub fn clamp_joints(j: [f64; 4]) -> [f64; 4] {
    let mut out = JOINT_DEFAULT;
    for i in 0..4 {
        if j[i].is_finite() {
            out[i] = j[i].clamp(JOINT_MIN[i], JOINT_MAX[i]);
        }
    }
    out
}

pub fn clamp_cosmetic(c: [f64; 6]) -> [f64; 6] {
    let mut out = COSMETIC_DEFAULT;
    for i in 0..6 {
        if c[i].is_finite() {
            out[i] = c[i].clamp(0.0, 1.0);
        }
    }
    out
}

/// An LED word: brightness scales the colour.
pub fn illum_word(brightness: u8, rgb: u32) -> u32 {
    (u32::from(brightness) << 24) | (rgb & 0x00FF_FFFF)
}

/// Why a battery reading is not learned from.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BadVoltage {
    #[error("battery voltage is not a number")]
    NotFinite,
    #[error("battery voltage {0} V is outside [{lo}, {hi}] V", lo = SANE_VOLTAGE.0, hi = SANE_VOLTAGE.1)]
    OutOfRange(f64),
}

pub fn check_voltage(v: f64) -> Result<f64, BadVoltage> {
    if !v.is_finite() {
        Err(BadVoltage::NotFinite)
    } else if !(SANE_VOLTAGE.0..=SANE_VOLTAGE.1).contains(&v) {
        Err(BadVoltage::OutOfRange(v))
    } else {
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping() {
        assert_eq!(clip_velocity(1.0, -10.0), (0.4, -MAX_ANGULAR));
        assert_eq!(clip_velocity(f64::NAN, 0.1), (0.0, 0.1));
        let j = clamp_joints([0.0, 2.0, -2.0, f64::INFINITY]);
        assert_eq!(j, [JOINT_MIN[0], JOINT_MAX[1], JOINT_MIN[2], 0.0]);
        assert!((MAX_ANGULAR - 4.878).abs() < 1e-3);
        assert_eq!(check_voltage(f64::NAN), Err(BadVoltage::NotFinite));
        assert_eq!(check_voltage(-1.0), Err(BadVoltage::OutOfRange(-1.0)));
        assert_eq!(check_voltage(4.8), Ok(4.8));
    }
}
