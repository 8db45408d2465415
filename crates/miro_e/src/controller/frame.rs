//! The frame each behaviour sends (wheels, head, cosmetic joints, LEDs), through safety last.

use miro_rl_core::time::WallTime;

use super::{ControlFrame, Controller, DockPhase, DEG, YAW};
use crate::behaviour::{Behaviour, Command};
use crate::limits::{illum_word, COSMETIC_DEFAULT, JOINT_DEFAULT};
use crate::percept::wrap;

impl Controller {
    pub(super) fn turn(&self, err: f64) -> f64 {
        let h = &self.cfg.head;
        if err.abs() < h.turn_deadband {
            0.0
        } else {
            (h.turn_gain * err).clamp(-h.max_turn, h.max_turn)
        }
    }

    /// The frame to send now: the behaviour's command, then safety.
    pub fn control(&mut self, now: WallTime) -> ControlFrame {
        let mut joints = JOINT_DEFAULT;
        let mut cosmetic = COSMETIC_DEFAULT;
        let (mut v, mut w) = (0.0, 0.0);
        let mut brightness = 200u8;
        let t = now - self.run.since;
        match self.behaviour {
            Behaviour::Idle => brightness = 0,
            Behaviour::Play => {
                v = 0.12;
                w = 0.6;
                cosmetic[1] = 0.5 + 0.4 * (4.0 * t).sin();
            }
            Behaviour::TrackBall => {
                let c = &self.cfg.ball;
                joints[1] = c.lift;
                joints[3] = c.pitch;
                match self.ball.as_ref().filter(|_| self.run.in_sight) {
                    Some(s) => {
                        let (bearing, range) = self.relative(s.target);
                        joints[YAW] = bearing;
                        w = self.turn(bearing);
                        if let Some(r) = range {
                            let e = r - c.approach_distance;
                            if e.abs() > c.distance_deadband {
                                v = (c.speed_gain * e).clamp(-c.max_speed, c.max_speed);
                            }
                            if v > 0.0 {
                                v = if bearing.abs() > c.approach_cone { 0.0 } else { v * bearing.cos() };
                            }
                        }
                    }
                    None => (joints[YAW], w) = self.search(now),
                }
            }
            Behaviour::RespondToSound => {
                cosmetic[4] = self.cfg.sound.ears;
                cosmetic[5] = self.cfg.sound.ears;
                if let Some(phi) = self.sound_target() {
                    let err = wrap(phi - self.theta());
                    joints[YAW] = err;
                    w = self.turn(err);
                }
            }
            Behaviour::DetectFace => {
                let c = &self.cfg.face;
                joints[1] = c.lift;
                joints[3] = c.pitch;
                if (t.rem_euclid(c.blink_period)) < c.blink_time {
                    cosmetic[2] = 1.0;
                    cosmetic[3] = 1.0;
                }
                match self.face.as_ref().filter(|_| self.run.in_sight) {
                    Some(s) => {
                        let (bearing, _) = self.relative(s.target);
                        joints[YAW] = bearing;
                        let excess = bearing.signum() * (bearing.abs() - c.body_threshold).max(0.0);
                        w = self.turn(excess);
                    }
                    None => (joints[YAW], w) = self.search(now),
                }
            }
            Behaviour::GoToDock => {
                brightness = if (2.0 * t).sin() > 0.0 { 255 } else { 80 };
                let a = &self.cfg.avoid;
                match self.run.dock {
                    DockPhase::Drive => {
                        let err = self.dock_heading_error();
                        w = 2.0 * err;
                        let d = &self.cfg.dock;
                        let far = self.pose().is_some_and(|p| d.distance(&p) > d.radius);
                        v = if err.abs() < 0.5 && far { d.speed } else { 0.0 };
                    }
                    DockPhase::Back { .. } => v = -a.back_speed,
                    DockPhase::Turn { target, .. } => {
                        w = (2.0 * wrap(target - self.theta())).clamp(-self.cfg.head.max_turn, self.cfg.head.max_turn)
                    }
                    DockPhase::Skirt { .. } => v = a.skirt_speed,
                }
            }
            Behaviour::Docked => {
                cosmetic[0] = 0.6;
                cosmetic[2] = 0.6;
                cosmetic[3] = 0.6;
                joints[1] = 55.0 * DEG;
                brightness = 60;
            }
        }
        let raw = Command {
            linear: v,
            angular: w,
            joints,
            cosmetic,
            illum: [illum_word(brightness, self.behaviour.colour()); 6],
        };
        let frame = self.safety.apply(raw, now);
        self.commanded = frame.joints;
        frame
    }
}
