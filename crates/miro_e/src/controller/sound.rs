//! Respond to sound: turn the body to the last heard sound and report once it faces it.

use miro_rl_core::time::WallTime;

use super::{Controller, Event, OutcomeResult, Success};
use crate::percept::wrap;

impl Controller {
    /// The sound the behaviour responds to, if any.
    pub(super) fn sound_target(&self) -> Option<f64> {
        let (phi, at) = self.sound?;
        (at >= self.run.since - self.cfg.sound.memory).then_some(phi)
    }

    pub(super) fn advance_sound(&mut self, now: WallTime, out: &mut Vec<Event>) {
        let Some(phi) = self.sound_target() else { return };
        let err = wrap(phi - self.theta());
        if err.abs() < self.cfg.sound.facing_tolerance {
            let since = *self.run.settled_since.get_or_insert(now);
            if now - since >= self.cfg.sound.settle && !self.run.succeeded {
                self.run.succeeded = true;
                out.push(self.outcome(OutcomeResult::Success(Success::FacedSound)));
            }
        } else {
            self.run.settled_since = None;
        }
    }
}
