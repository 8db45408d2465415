//! What the mock takes from outside, checked before it acts: MiRo-E's control arrays (a wrong
//! length is refused, as the MiRo simulator refuses it) and the test hooks (`mock/teleport`,
//! `mock/set_ball`, `mock/pause`).

use thiserror::Error;

/// An input the mock refuses (the node warns, throttled; `rejected_controls` in the summary
/// counts them).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Refusal {
    #[error("{topic}: {len} values, expected {expected}, ignoring input data")]
    WrongLength { topic: &'static str, len: usize, expected: usize },
    #[error("mock/teleport to ({x}, {y}, {theta})")]
    Teleport { x: f64, y: f64, theta: f64 },
    #[error("mock/set_ball {0:?} (expected [] or [x, y])")]
    SetBall(Vec<f32>),
    #[error("mock/pause: unknown stream {0:?} (cliff, sonar, odom, battery)")]
    Pause(String),
}

/// `Ok(())` when a control array has the length MiRo-E expects.
pub fn check_len(topic: &'static str, len: usize, expected: usize) -> Result<(), Refusal> {
    if len == expected {
        Ok(())
    } else {
        Err(Refusal::WrongLength { topic, len, expected })
    }
}

/// Sensor streams held back (`mock/pause`), to see what the bridge does without them.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Paused {
    pub cliff: bool,
    pub sonar: bool,
    pub odom: bool,
    /// `sensors/battery` (the sensors_package still carries the battery).
    pub battery: bool,
}

impl Paused {
    /// A comma-separated list of `cliff`, `sonar`, `odom`, `battery`; empty: none held back.
    pub fn parse(s: &str) -> Result<Self, Refusal> {
        let mut p = Paused::default();
        for w in s.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            match w {
                "cliff" => p.cliff = true,
                "sonar" => p.sonar = true,
                "odom" => p.odom = true,
                "battery" => p.battery = true,
                _ => return Err(Refusal::Pause(w.to_string())),
            }
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pause_lists_parse_and_unknown_streams_are_named() {
        assert_eq!(Paused::parse(""), Ok(Paused::default()));
        assert_eq!(Paused::parse(" , "), Ok(Paused::default()));
        let p = Paused::parse("cliff, odom").unwrap();
        assert!(p.cliff && p.odom && !p.sonar && !p.battery);
        let p = Paused::parse("battery,sonar,cliff,odom").unwrap();
        assert!(p.cliff && p.odom && p.sonar && p.battery);
        let e = Paused::parse("cliff,camera").unwrap_err();
        assert_eq!(e, Refusal::Pause("camera".into()));
        assert_eq!(e.to_string(), "mock/pause: unknown stream \"camera\" (cliff, sonar, odom, battery)");
    }

    #[test]
    fn control_arrays_of_the_wrong_length_are_refused() {
        assert_eq!(check_len("illum", 6, 6), Ok(()));
        let e = check_len("kinematic_joints: position vector", 3, 4).unwrap_err();
        assert_eq!(e.to_string(), "kinematic_joints: position vector: 3 values, expected 4, ignoring input data");
    }
}
