//! Track ball and detect face: in sight, lost, the search (a head scan, then a body turn
//! towards where the target was last seen), success and failure.

use miro_rl_core::time::WallTime;

use super::{Controller, Event, Failure, OutcomeResult, Success};
use crate::behaviour::Behaviour;

impl Controller {
    /// Track ball and detect face: in sight, lost, search, success and failure.
    pub(super) fn advance_seek(&mut self, now: WallTime, out: &mut Vec<Event>) {
        let ball = self.behaviour == Behaviour::TrackBall;
        let (lost_after, report) = if ball {
            (self.cfg.ball.lost_after, self.cfg.ball.report_lost_after)
        } else {
            (self.cfg.face.lost_after, self.cfg.face.report_lost_after)
        };
        let seen = self.target().cloned();
        let in_sight = seen.as_ref().is_some_and(|s| now - s.at <= lost_after && s.at >= self.run.since - lost_after);
        if in_sight && !self.run.in_sight {
            self.run.in_sight = true;
            self.run.ever_seen = true;
            self.run.failed = false;
        } else if !in_sight && self.run.in_sight {
            self.run.in_sight = false;
            self.run.search_since = now;
            self.run.settled_since = None;
            self.run.succeeded = false;
            self.run.failed = false;
        }
        if let (true, Some(s)) = (in_sight, &seen) {
            let (bearing, range) = self.relative(s.target);
            if bearing.abs() > 1e-3 {
                self.run.side = bearing.signum();
            }
            let settled = if ball {
                let c = &self.cfg.ball;
                let e = range.map(|r| r - c.approach_distance);
                if e.is_some_and(|e| e.abs() > 2.0 * c.reached_tolerance) {
                    self.run.succeeded = false;
                }
                e.is_some_and(|e| e.abs() < c.reached_tolerance) && bearing.abs() < c.centred_tolerance
            } else {
                (bearing - self.head_yaw(now)).abs() < self.cfg.face.centred_tolerance
            };
            if settled {
                let since = *self.run.settled_since.get_or_insert(now);
                let hold = if ball { self.cfg.ball.settle } else { self.cfg.face.hold_time };
                if now - since >= hold && !self.run.succeeded {
                    self.run.succeeded = true;
                    let s = if ball { Success::BallReached } else { Success::FaceHeld };
                    out.push(self.outcome(OutcomeResult::Success(s)));
                }
            } else {
                self.run.settled_since = None;
            }
        } else if !self.run.failed && now - self.run.search_since >= report {
            self.run.failed = true;
            let f = match (ball, self.run.ever_seen) {
                (true, true) => Failure::BallLost,
                (true, false) => Failure::BallNotFound,
                (false, true) => Failure::FaceLost,
                (false, false) => Failure::FaceNotFound,
            };
            out.push(self.outcome(OutcomeResult::Failure(f)));
        }
    }

    /// Head yaw for a scan `t` seconds in, starting at `phase` (radians of the sweep).
    pub(super) fn scan(&self, t: f64, phase: f64) -> f64 {
        let h = &self.cfg.head;
        h.scan_amplitude * (std::f64::consts::TAU * t / h.scan_period + phase).sin()
    }

    /// Search for the ball or the face: (head yaw, body turn).
    pub(super) fn search(&self, now: WallTime) -> (f64, f64) {
        let before_turn = self.cfg.head.scan_before_turn;
        let r = &self.run;
        let t = now - r.search_since;
        let side = r.side;
        // Never seen: a full sweep first; lost: a sweep starting on the side it was last seen.
        let (phase, scan_time) = if r.ever_seen {
            (side * std::f64::consts::FRAC_PI_2, before_turn)
        } else {
            (0.0, self.cfg.head.scan_period)
        };
        if t < scan_time {
            (self.scan(t, phase), 0.0)
        } else {
            (side * 0.5 * self.cfg.head.scan_amplitude + 0.3 * self.scan(t, 0.0), side * self.cfg.head.search_turn)
        }
    }
}
