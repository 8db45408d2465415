//! Go to dock: drive to the dock on odometry, remember what the sonar and cliff sensors show on
//! the way, and back off, turn and skirt round what blocks the way.

use miro_rl_core::time::WallTime;

use super::{Controller, Event, Failure, OutcomeResult, Run, Success, DEG};
use crate::percept::wrap;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum DockPhase {
    Drive,
    Back { until: WallTime },
    Turn { target: f64, until: WallTime },
    Skirt { x: f64, y: f64, until: WallTime },
}

impl Controller {
    /// The heading error towards the dock, steering past remembered obstacle points on the
    /// avoiding side: a point closer than the dock whose `clearance` circle the straight way
    /// would cross bends the way to that circle's tangent.
    pub(super) fn dock_heading_error(&self) -> f64 {
        let (x, y) = self.xy();
        let d = &self.cfg.dock;
        let direct = (d.y - y).atan2(d.x - x);
        let to_dock = (d.x - x).hypot(d.y - y);
        let side = self.run.avoid_side;
        let mut heading = direct;
        for _ in 0..3 {
            for &(ox, oy) in &self.run.obstacles {
                let dist = (ox - x).hypot(oy - y);
                if dist >= to_dock {
                    continue;
                }
                let half = (self.cfg.avoid.clearance / dist).min(1.0).asin();
                let dir = (oy - y).atan2(ox - x);
                let off = wrap(heading - dir);
                if off.abs() < half {
                    heading = dir + side * half;
                }
            }
        }
        wrap(heading - self.theta())
    }

    /// Remembers what the sonar and the cliff sensors show (at most 64 points, 5 cm apart).
    pub(super) fn map(&mut self, now: WallTime) {
        let gate = self.safety.gate(now);
        let (cx, cy) = self.camera_point();
        let gaze = self.theta() + self.head_yaw(now);
        let mut points = vec![];
        if let Some(r) = gate.obstacle.filter(|r| *r <= self.cfg.avoid.map_range) {
            points.push((cx + r * gaze.cos(), cy + r * gaze.sin()));
        }
        if gate.cliff {
            points.push((cx, cy));
        }
        for p in points {
            let known = self.run.obstacles.iter().any(|o| (o.0 - p.0).hypot(o.1 - p.1) < 0.05);
            if !known {
                if self.run.obstacles.len() >= 64 {
                    self.run.obstacles.remove(0);
                }
                self.run.obstacles.push(p);
            }
        }
    }

    pub(super) fn advance_dock(&mut self, now: WallTime, out: &mut Vec<Event>) {
        if self.at_dock() {
            self.run.dock = DockPhase::Drive;
            self.run.retries = 0;
            if !self.run.succeeded {
                self.run.succeeded = true;
                out.push(self.outcome(OutcomeResult::Success(Success::DockReached)));
            }
            return;
        }
        if self.safety.gate(now).wheels {
            self.map(now);
        }
        let gate = self.safety.gate(now);
        let blocked = gate.wheels && (gate.cliff || gate.obstacle.is_some_and(|r| r <= self.cfg.avoid.block_range));
        let a = self.cfg.avoid.clone();
        let (x, y) = self.xy();
        let theta = self.theta();
        let start_back = |run: &mut Run, out: &mut Vec<Event>, ev: Event| {
            run.retries += 1;
            run.blocks_on_side += 1;
            if run.blocks_on_side > a.switch_side_after {
                run.avoid_side = -run.avoid_side;
                run.blocks_on_side = 1;
            }
            if run.retries == a.max_retries {
                out.push(ev);
            }
            run.dock = DockPhase::Back { until: now + a.back_time };
        };
        let failure = self.outcome(OutcomeResult::Failure(Failure::DockBlocked));
        match self.run.dock {
            DockPhase::Drive => {
                if blocked {
                    start_back(&mut self.run, out, failure);
                }
            }
            DockPhase::Back { until } => {
                if now >= until {
                    let target = wrap(theta + self.run.avoid_side * a.turn_angle);
                    let until = now + 1.0 + 2.0 * a.turn_angle / self.cfg.head.max_turn;
                    self.run.dock = DockPhase::Turn { target, until };
                }
            }
            DockPhase::Turn { target, until } => {
                if wrap(target - theta).abs() < 3.0 * DEG || now >= until {
                    let until = now + 1.0 + 2.0 * a.skirt_distance / a.skirt_speed;
                    self.run.dock = DockPhase::Skirt { x, y, until };
                }
            }
            DockPhase::Skirt { x: x0, y: y0, until } => {
                if blocked {
                    start_back(&mut self.run, out, failure);
                } else if (x - x0).hypot(y - y0) >= a.skirt_distance || now >= until {
                    self.run.dock = DockPhase::Drive;
                }
            }
        }
    }
}
