//! Placing percepts in time: recent odometry and joint readings by their own stamps, so a
//! percept that arrives late is turned into a world direction with the pose and head yaw of
//! when it was taken, not of when it arrived.

use std::collections::VecDeque;

use miro_rl_core::time::{RosTime, WallTime};

use super::{Controller, Seen, Target};
use crate::behaviour::Behaviour;
use crate::percept::{body_bearing, wrap, BallPercept, Camera, FacePercept, SoundPercept};

/// Readings kept for placing percepts in time (about a second at 50 Hz).
pub(super) const HISTORY: usize = 64;

/// Appends a reading in stamp order; a stamp going backwards (a clock reset) starts afresh.
pub(super) fn remember<T>(h: &mut VecDeque<T>, r: T, t: RosTime, stamp: impl Fn(&T) -> RosTime) {
    match h.back().map(&stamp) {
        Some(last) if t == last => {
            h.pop_back();
        }
        Some(last) if t < last => h.clear(),
        _ => {}
    }
    if h.len() == HISTORY {
        h.pop_front();
    }
    h.push_back(r);
}

/// The two readings either side of stamp `t` and how far between them `t` is (0..1). A stamp
/// within 50 ms after the newest reading uses the newest; outside the history: `None`.
fn bracket<T>(h: &VecDeque<T>, t: RosTime, stamp: impl Fn(&T) -> RosTime) -> Option<(&T, &T, f64)> {
    let last = h.back()?;
    if t >= stamp(last) {
        return (t - stamp(last) <= 0.05).then_some((last, last, 0.0));
    }
    let i = h.iter().rposition(|r| stamp(r) <= t)?;
    let (a, b) = (&h[i], &h[i + 1]);
    let span = stamp(b) - stamp(a);
    let f = if span > 0.0 { ((t - stamp(a)) / span).clamp(0.0, 1.0) } else { 0.0 };
    Some((a, b, f))
}

impl Controller {
    /// The odometry pose when the stamp `t` was taken, interpolated between readings; the
    /// latest pose when `t` is not covered by the recent readings (another clock, or too old).
    pub(super) fn pose_at(&self, t: RosTime) -> (f64, f64, f64) {
        let latest = (self.xy().0, self.xy().1, self.theta());
        match bracket(&self.odom_history, t, |r| r.t) {
            Some((a, b, f)) => (a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f, a.theta + wrap(b.theta - a.theta) * f),
            None => latest,
        }
    }

    /// The head's yaw when the stamp `t` was taken (as [`Self::pose_at`]; the yaw now otherwise).
    pub(super) fn yaw_at(&self, t: RosTime, now: WallTime) -> f64 {
        let fresh = self.joints.is_some_and(|(_, at)| now - at <= self.cfg.head.joints_fresh);
        match bracket(&self.joint_history, t, |r| r.t) {
            Some((a, b, f)) if fresh => a.yaw + (b.yaw - a.yaw) * f,
            _ => self.head_yaw(now),
        }
    }

    /// The world direction of a bearing seen at stamp `t`, and where the cameras were then.
    pub(super) fn sighting(&self, camera: Camera, bearing: f64, t: RosTime, now: WallTime) -> (f64, (f64, f64)) {
        let (x, y, theta) = self.pose_at(t);
        let off = self.cfg.head.camera_offset;
        let phi = theta + body_bearing(camera, bearing, self.yaw_at(t, now));
        (phi, (x + off * theta.cos(), y + off * theta.sin()))
    }

    pub(super) fn see_ball(&mut self, p: &BallPercept, now: WallTime) {
        let (phi, (cx, cy)) = self.sighting(p.camera, p.bearing, p.t, now);
        let target = match p.range_m {
            Some(r) => Target::Point { x: cx + r * phi.cos(), y: cy + r * phi.sin() },
            None => Target::Direction(wrap(phi)),
        };
        self.ball = Some(Seen { target, at: now, id: String::new(), size: 0.0 });
    }

    pub(super) fn see_face(&mut self, p: &FacePercept, now: WallTime) {
        // Keep following the face we have unless it is gone or this one is bigger.
        if let Some(f) = &self.face {
            let fresh = now - f.at <= self.cfg.face.lost_after;
            if fresh && f.id != p.id && p.size < f.size {
                return;
            }
        }
        let (phi, _) = self.sighting(p.camera, p.bearing, p.t, now);
        self.face = Some(Seen { target: Target::Direction(wrap(phi)), at: now, id: p.id.clone(), size: p.size });
    }

    pub(super) fn hear(&mut self, p: &SoundPercept, now: WallTime) {
        if p.confidence < self.cfg.sound.min_confidence {
            return;
        }
        let (_, _, theta) = self.pose_at(p.t);
        let phi = wrap(theta + p.azimuth + self.yaw_at(p.t, now));
        self.sound = Some((phi, now));
        if self.behaviour == Behaviour::RespondToSound {
            self.run.settled_since = None;
            self.run.succeeded = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(t: f64) -> RosTime {
        RosTime::from_secs(t)
    }

    #[test]
    fn readings_are_found_by_their_stamps() {
        let mut h = VecDeque::new();
        for t in [1.0, 1.02, 1.04] {
            remember(&mut h, (r(t), 10.0 * t), r(t), |x| x.0);
        }
        let (a, b, f) = bracket(&h, r(1.03), |x| x.0).unwrap();
        assert_eq!((a.0, b.0), (r(1.02), r(1.04)));
        assert!((f - 0.5).abs() < 1e-9);
        assert!(bracket(&h, r(0.9), |x| x.0).is_none(), "older than the history");
        assert_eq!(bracket(&h, r(1.08), |x| x.0).map(|x| x.0 .0), Some(r(1.04)), "just after the newest");
        assert!(bracket(&h, r(2.0), |x| x.0).is_none(), "another clock");
        // A repeated stamp replaces; a stamp going back (a clock reset) starts afresh.
        remember(&mut h, (r(1.04), 0.0), r(1.04), |x| x.0);
        assert_eq!((h.len(), h.back().unwrap().1), (3, 0.0));
        remember(&mut h, (r(0.5), 0.0), r(0.5), |x| x.0);
        assert_eq!(h.len(), 1);
        for i in 0..200 {
            let t = r(1.0 + f64::from(i));
            remember(&mut h, (t, 0.0), t, |x| x.0);
        }
        assert_eq!(h.len(), HISTORY);
    }
}
