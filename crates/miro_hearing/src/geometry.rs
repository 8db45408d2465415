//! MiRo-E's microphone array: the stream format and where the four microphones are.
//!
//! Frame: the robot's body frame as REP 103 has it: x forward, y to the robot's LEFT, z up,
//! origin on the floor midway between the wheels. Azimuth 0 is straight ahead, positive to the
//! left (counter-clockwise seen from above).

use serde::{Deserialize, Serialize};

/// Microphone sample rate, Hz (MDK `MIC_SAMPLE_RATE`).
pub const SAMPLE_RATE: f64 = 20_000.0;
/// Samples per channel in one `sensors/mics` message.
pub const BLOCK_SAMPLES: usize = 500;
/// Channels in one message: left ear, right ear, centre (in the head), tail.
pub const CHANNELS: usize = 4;
/// Length of one `sensors/mics` message: channel-major `[L(500), R(500), C(500), T(500)]`.
pub const BLOCK_LEN: usize = CHANNELS * BLOCK_SAMPLES;
/// Duration of one block, seconds (25 ms: 40 blocks a second).
pub const BLOCK_SECONDS: f64 = BLOCK_SAMPLES as f64 / SAMPLE_RATE;
/// Channel indices in a block.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;
pub const CENTRE: usize = 2;
pub const TAIL: usize = 3;
/// Speed of sound in air at about 20 degrees C, m/s.
pub const SPEED_OF_SOUND: f64 = 343.0;
/// Distance between the ear microphones, metres (the reference's 0.104 m; the MDK's ear
/// location is y = +-0.0519 m in the head frame).
pub const EAR_SPACING: f64 = 0.104;

pub type Vec3 = [f64; 3];

/// Where the four microphones are.
///
/// The head microphones (left, right, centre) turn with the head's yaw joint about a vertical
/// axis through [`MicArray::yaw_axis`]; the tail microphone is fixed to the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MicArray {
    /// A point on the head's yaw axis, body frame (m).
    pub yaw_axis: Vec3,
    /// Left ear, right ear and centre microphone relative to `yaw_axis` at head yaw 0 (m).
    pub head: [Vec3; 3],
    /// The tail microphone, body frame (m).
    pub tail: Vec3,
}

/// The neck's lift angle assumed when placing the head (rad). ASSUMPTION: the MDK's lift
/// calibration angle is about 34 degrees and the neck leans forward by it; the head's exact
/// place matters little (the ears' lag depends only on their spacing).
const NOMINAL_LIFT: f64 = 34.0 * std::f64::consts::PI / 180.0;
/// ASSUMPTION (no public source gives it): the centre microphone sits inside the head on its
/// midline, 5 cm above the yaw/pitch joint, that is a little in front of and below the ears.
const CENTRE_IN_HEAD: Vec3 = [0.0, 0.0, 0.05];

impl MicArray {
    /// MiRo-E as the MDK's dimensions give it (ear in HEAD at x -0.0474, y +-0.0519,
    /// z 0.0827; tail microphone in BODY at x -0.16, 0.085 m above the floor; lift joint in BODY
    /// at x 0.0022, z 0.0807 above the floor; yaw joint 0.1201 m up the neck), with the
    /// assumptions [`NOMINAL_LIFT`] and [`CENTRE_IN_HEAD`] for what no source gives.
    pub fn miro_e() -> Self {
        let half = EAR_SPACING / 2.0;
        let yaw_axis = [0.0022 + 0.1201 * NOMINAL_LIFT.sin(), 0.0, 0.0807 + 0.1201 * NOMINAL_LIFT.cos()];
        MicArray {
            yaw_axis,
            head: [[-0.0474, half, 0.0827], [-0.0474, -half, 0.0827], CENTRE_IN_HEAD],
            tail: [-0.16, 0.0, 0.085],
        }
    }

    /// The four microphones' positions in the body frame, in channel order L, R, C, T.
    pub fn positions(&self, head_yaw: f64) -> [Vec3; 4] {
        let (s, c) = head_yaw.sin_cos();
        let turn = |p: Vec3| -> Vec3 {
            [self.yaw_axis[0] + c * p[0] - s * p[1], self.yaw_axis[1] + s * p[0] + c * p[1], self.yaw_axis[2] + p[2]]
        };
        [turn(self.head[0]), turn(self.head[1]), turn(self.head[2]), self.tail]
    }

    /// Distance between the ears (m).
    pub fn ear_spacing(&self) -> f64 {
        dist(self.head[0], self.head[1])
    }

    /// Height of the ears above the floor (m), at which a source has elevation 0.
    pub fn ear_height(&self) -> f64 {
        self.yaw_axis[2] + 0.5 * (self.head[0][2] + self.head[1][2])
    }
}

pub fn dist(a: Vec3, b: Vec3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Unit vector towards azimuth `azimuth` and elevation `elevation` (rad), body frame.
pub fn direction(azimuth: f64, elevation: f64) -> Vec3 {
    let (se, ce) = elevation.sin_cos();
    let (sa, ca) = azimuth.sin_cos();
    [ce * ca, ce * sa, se]
}

/// The far-field time difference of arrival `t_a - t_b` (seconds) for a plane wave from
/// direction `u`: positive when the sound reaches `b` first.
pub fn far_field_tdoa(a: Vec3, b: Vec3, u: Vec3, speed_of_sound: f64) -> f64 {
    ((b[0] - a[0]) * u[0] + (b[1] - a[1]) * u[1] + (b[2] - a[2]) * u[2]) / speed_of_sound
}

/// An angle wrapped into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut x = a.rem_euclid(TAU);
    if x > PI {
        x -= TAU;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ears_are_the_reference_distance_apart_and_left_is_plus_y() {
        let m = MicArray::miro_e();
        assert!((m.ear_spacing() - 0.104).abs() < 1e-12);
        let p = m.positions(0.0);
        assert!(p[LEFT][1] > 0.0 && p[RIGHT][1] < 0.0);
        assert!(p[TAIL][0] < p[CENTRE][0] - 0.15, "tail well behind the head");
        // Turning the head left by 90 degrees puts the left ear behind the yaw axis.
        let q = m.positions(std::f64::consts::FRAC_PI_2);
        assert!(q[LEFT][0] < m.yaw_axis[0] - 0.04 && q[RIGHT][0] > m.yaw_axis[0] + 0.04);
        assert_eq!(q[TAIL], p[TAIL]);
    }

    #[test]
    fn a_source_on_the_left_reaches_the_left_ear_first() {
        let m = MicArray::miro_e();
        let p = m.positions(0.0);
        let tau = far_field_tdoa(p[LEFT], p[RIGHT], direction(0.5, 0.0), SPEED_OF_SOUND);
        assert!(tau < 0.0, "t_L - t_R = {tau}");
        let max = EAR_SPACING / SPEED_OF_SOUND * SAMPLE_RATE;
        assert!((max - 6.064).abs() < 0.01, "{max}");
    }

    #[test]
    fn wrap() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
