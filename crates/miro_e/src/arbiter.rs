//! Which behaviour the robot runs, from the two learners' outputs, sans-IO: the energy level's
//! decision (play or go to dock) and the engagement level's actions in, the behaviour to run
//! and whether the controller must (re)start it out.
//!
//! Rules:
//! - **Energy first**: while the energy decision is `go_to_dock` the robot goes to the dock,
//!   and is `docked` once there (on odometry); the engagement actions wait.
//! - **An action runs for a while**: an engagement action (track ball, respond to sound, detect
//!   face) runs until a new one comes or for `action_timeout` seconds; then the robot plays.
//! - **A new action restarts its behaviour**, even when it is the same behaviour again (a new
//!   episode step); otherwise a behaviour is restarted only when it changes.
//!
//! Times are the caller's wall clock ([`WallTime`]: when each decision or action arrived): an
//! action's timeout guards the robot, not the trial, and must run on while a simulated clock
//! stands still.

use miro_rl_core::config::{check_range, ConfigError, Validate};
use miro_rl_core::time::WallTime;

use crate::behaviour::Behaviour;
use crate::vocab::{EnergyAction, EngageAction};

/// The behaviour that carries out an engagement action.
pub fn behaviour_of(a: EngageAction) -> Behaviour {
    match a {
        EngageAction::TrackBall => Behaviour::TrackBall,
        EngageAction::RespondToSound => Behaviour::RespondToSound,
        EngageAction::DetectFace => Behaviour::DetectFace,
    }
}

/// True for the behaviours that carry out engagement actions.
pub fn is_engagement(b: Behaviour) -> bool {
    matches!(b, Behaviour::TrackBall | Behaviour::RespondToSound | Behaviour::DetectFace)
}

/// The arbiter's one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArbiterConfig {
    /// An engagement action runs at most this long without a new one, seconds. Default 8.
    pub action_timeout: f64,
}

impl Default for ArbiterConfig {
    fn default() -> Self {
        ArbiterConfig { action_timeout: 8.0 }
    }
}

impl Validate for ArbiterConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "action_timeout", self.action_timeout, 0.0, 3600.0, true)
    }
}

/// The engagement action under way: its sequence number, what, and when it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    pub seq: u64,
    pub action: EngageAction,
    pub at: WallTime,
}

/// What one frame runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Choice {
    pub behaviour: Behaviour,
    /// The controller must be told to (re)start `behaviour` before this frame.
    pub restart: bool,
}

/// The arbiter: the latest energy decision and engagement action, and when the running
/// behaviour started.
#[derive(Debug, Clone)]
pub struct Arbiter {
    cfg: ArbiterConfig,
    go_to_dock: bool,
    action: Option<Action>,
    /// When the running behaviour was last (re)started; `None`: never.
    started: Option<WallTime>,
}

impl Arbiter {
    /// An arbiter with no decision (play) and no action yet. The config is validated.
    pub fn new(cfg: ArbiterConfig) -> Result<Self, ConfigError> {
        cfg.validate("")?;
        Ok(Arbiter { cfg, go_to_dock: false, action: None, started: None })
    }

    pub fn config(&self) -> &ArbiterConfig {
        &self.cfg
    }

    /// The energy level decided.
    pub fn decision(&mut self, a: EnergyAction) {
        self.go_to_dock = a == EnergyAction::GoToDock;
    }

    /// The engagement level chose action `seq`, which arrived at `now`.
    pub fn action(&mut self, seq: u64, action: EngageAction, now: WallTime) {
        self.action = Some(Action { seq, action, at: now });
    }

    /// The latest action, whether or not it is still under way.
    pub fn last_action(&self) -> Option<Action> {
        self.action
    }

    /// The action under way at `now`: the latest, unless it has timed out.
    pub fn current_action(&self, now: WallTime) -> Option<Action> {
        self.action.filter(|a| now - a.at <= self.cfg.action_timeout)
    }

    /// What the robot should be doing at `now`, `at_dock` on odometry.
    pub fn choose(&self, now: WallTime, at_dock: bool) -> Behaviour {
        if self.go_to_dock {
            return if at_dock { Behaviour::Docked } else { Behaviour::GoToDock };
        }
        self.current_action(now).map_or(Behaviour::Play, |a| behaviour_of(a.action))
    }

    /// One frame at `now`: the behaviour to run, and whether to (re)start it in the controller,
    /// which runs `running`. A restart counts as the running behaviour's start.
    pub fn frame(&mut self, now: WallTime, running: Behaviour, at_dock: bool) -> Choice {
        let behaviour = self.choose(now, at_dock);
        let new_action = self.action.is_some_and(|a| !matches!(self.started, Some(s) if a.at <= s));
        let restart = behaviour != running || (new_action && is_engagement(behaviour));
        if restart {
            self.started = Some(now);
        }
        Choice { behaviour, restart }
    }

    /// The sequence number of the action `behaviour` carries out (0: none, or not an action's).
    pub fn action_seq(&self, behaviour: Behaviour) -> u64 {
        match self.action {
            Some(a) if is_engagement(behaviour) => a.seq,
            _ => 0,
        }
    }

    /// When the choice changes by itself if nothing arrives: the action under way times out.
    pub fn deadline(&self, now: WallTime) -> Option<WallTime> {
        if self.go_to_dock {
            return None;
        }
        self.current_action(now).map(|a| a.at + self.cfg.action_timeout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(t: f64) -> WallTime {
        WallTime::from_secs(t)
    }

    fn arbiter() -> Arbiter {
        Arbiter::new(ArbiterConfig::default()).unwrap()
    }

    #[test]
    fn with_nothing_decided_the_robot_plays() {
        let mut a = arbiter();
        assert_eq!(a.choose(w(0.0), false), Behaviour::Play);
        assert_eq!(a.frame(w(0.0), Behaviour::Idle, false), Choice { behaviour: Behaviour::Play, restart: true });
        assert_eq!(a.frame(w(0.02), Behaviour::Play, false), Choice { behaviour: Behaviour::Play, restart: false });
        assert_eq!(a.deadline(w(0.02)), None);
        assert_eq!(a.action_seq(Behaviour::Play), 0);
    }

    #[test]
    fn each_action_runs_its_behaviour() {
        for (i, action) in EngageAction::ALL.into_iter().enumerate() {
            let mut a = arbiter();
            a.action(i as u64 + 1, action, w(1.0));
            let b = behaviour_of(action);
            assert!(is_engagement(b));
            assert_eq!(a.frame(w(1.0), Behaviour::Play, false), Choice { behaviour: b, restart: true });
            assert_eq!(a.action_seq(b), i as u64 + 1);
            assert_eq!(a.action_seq(Behaviour::GoToDock), 0, "the dock carries no action");
        }
    }

    #[test]
    fn the_energy_decision_comes_before_any_action() {
        let mut a = arbiter();
        a.action(3, EngageAction::TrackBall, w(1.0));
        a.decision(EnergyAction::GoToDock);
        let c = a.frame(w(1.5), Behaviour::TrackBall, false);
        assert_eq!(c, Choice { behaviour: Behaviour::GoToDock, restart: true });
        assert_eq!(a.deadline(w(1.5)), None, "going to the dock does not time out");
        // At the dock: docked; a new action still waits.
        assert_eq!(a.frame(w(2.0), Behaviour::GoToDock, true), Choice { behaviour: Behaviour::Docked, restart: true });
        a.action(4, EngageAction::DetectFace, w(2.5));
        assert_eq!(a.frame(w(2.5), Behaviour::Docked, true), Choice { behaviour: Behaviour::Docked, restart: false });
        // Play again: the action under way runs.
        a.decision(EnergyAction::Play);
        assert_eq!(a.frame(w(3.0), Behaviour::Docked, true).behaviour, Behaviour::DetectFace);
    }

    #[test]
    fn an_action_times_out_into_play() {
        let mut a = arbiter();
        a.action(1, EngageAction::RespondToSound, w(10.0));
        assert_eq!(a.frame(w(10.0), Behaviour::Play, false).behaviour, Behaviour::RespondToSound);
        assert_eq!(a.deadline(w(10.0)), Some(w(18.0)));
        // Still under way at exactly the timeout, over just after.
        let c = a.frame(w(18.0), Behaviour::RespondToSound, false);
        assert_eq!(c, Choice { behaviour: Behaviour::RespondToSound, restart: false });
        let c = a.frame(w(18.0 + 1e-6), Behaviour::RespondToSound, false);
        assert_eq!(c, Choice { behaviour: Behaviour::Play, restart: true });
        assert_eq!(a.current_action(w(18.1)), None);
        assert_eq!(a.last_action().map(|x| x.seq), Some(1));
        // A shorter timeout.
        let mut a = Arbiter::new(ArbiterConfig { action_timeout: 0.5 }).unwrap();
        a.action(1, EngageAction::TrackBall, w(0.0));
        assert_eq!(a.choose(w(0.4), false), Behaviour::TrackBall);
        assert_eq!(a.choose(w(0.6), false), Behaviour::Play);
    }

    #[test]
    fn a_new_action_restarts_its_behaviour_even_when_it_is_the_same() {
        let mut a = arbiter();
        a.action(1, EngageAction::TrackBall, w(1.0));
        assert!(a.frame(w(1.0), Behaviour::Play, false).restart);
        // Frames go on without restarting it.
        for i in 1..50 {
            let now = w(1.0 + 0.02 * f64::from(i));
            assert_eq!(
                a.frame(now, Behaviour::TrackBall, false),
                Choice { behaviour: Behaviour::TrackBall, restart: false }
            );
        }
        // The same action again, as a new step: restarted, once.
        a.action(2, EngageAction::TrackBall, w(2.5));
        assert!(a.frame(w(2.5), Behaviour::TrackBall, false).restart);
        assert!(!a.frame(w(2.52), Behaviour::TrackBall, false).restart);
        assert_eq!(a.action_seq(Behaviour::TrackBall), 2);
        // A new action that arrives while the dock comes first does not restart the dock.
        a.decision(EnergyAction::GoToDock);
        assert!(a.frame(w(3.0), Behaviour::TrackBall, false).restart);
        a.action(3, EngageAction::TrackBall, w(3.1));
        assert!(!a.frame(w(3.1), Behaviour::GoToDock, false).restart);
    }

    #[test]
    fn the_timeout_is_validated() {
        for bad in [0.0, -1.0, f64::NAN, 1e9] {
            let e = Arbiter::new(ArbiterConfig { action_timeout: bad }).unwrap_err();
            assert_eq!(e.key, "action_timeout", "{bad}");
        }
    }
}
