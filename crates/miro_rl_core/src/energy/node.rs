//! The battery learner's core, sans IO: the node's two inputs (battery readings and the energy
//! mode), taken in stamp order through a [`Reorder`] buffer, their freshness, and the
//! [`OnlineEnergy`] learner, as one object. The node hands it stamped inputs and ROS time; it
//! gives back [`EnergyEvent`]s: decisions to publish (each stamped with the time it was
//! decided: the input's stamp, or the deadline, plus the reorder window, so that it reaches the
//! engagement learner within that learner's own window), lines to log, and when the status
//! changed. So what the node decides, and when, is tested without roscore, and a replay that
//! hands it the same stamps gets the same decisions whatever order the messages arrived in.

use rand::Rng;

use super::online::{Decision, Rule};
use super::{Mode, OnlineEnergy, Step};
use crate::config::ConfigError;
use crate::freshness::{Change, Freshness, Thresholds};
use crate::reorder::{Next, Reorder};
use crate::time::RosTime;
use crate::vocab::Feed;

/// One input of the battery learner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyInput {
    /// A checked battery voltage (V).
    Volts(f64),
    /// The robot's energy mode, from `motion_state`.
    Mode(Mode),
}

impl EnergyInput {
    /// Tie-break between inputs stamped alike: the motion state first.
    fn rank(&self) -> u8 {
        match self {
            EnergyInput::Mode(_) => 0,
            EnergyInput::Volts(_) => 1,
        }
    }

    fn feed(&self) -> Feed {
        match self {
            EnergyInput::Volts(_) => Feed::Battery,
            EnergyInput::Mode(_) => Feed::MotionState,
        }
    }
}

/// What the node does with what the core decided.
#[derive(Debug, Clone, PartialEq)]
pub enum EnergyEvent {
    /// Publish this decision, stamped `at`; `stale`: the battery data is stale (the decision is
    /// the one kept in force).
    Decision { decision: Decision, reason: String, stale: bool, at: RosTime },
    /// A line for the log; `warn`: at warning level.
    Log { warn: bool, text: String },
    /// The status changed: publish it.
    Status,
}

/// "for 2.5 s", or "since the start" when nothing has come yet.
pub fn age_text(age: Option<f64>) -> String {
    age.map_or("since the start".to_string(), |a| format!("for {a:.1} s"))
}

/// The battery learner's state: see the module docs.
#[derive(Debug)]
pub struct EnergyNode {
    online: OnlineEnergy,
    inbox: Reorder<EnergyInput>,
    fresh: Freshness<Feed>,
    /// Whether ROS time has started (under sim time it is 0 until the first `/clock`).
    started: bool,
    /// The reason of the decision in force, as last published.
    reason: String,
}

impl EnergyNode {
    /// A node on `online`, taking inputs `window` seconds after their stamps, with staleness
    /// `thresholds`, at ROS time `now` (0: sim time has not started).
    pub fn new(
        online: OnlineEnergy,
        window: f64,
        thresholds: &Thresholds<Feed>,
        now: RosTime,
    ) -> Result<Self, ConfigError> {
        Ok(EnergyNode {
            online,
            inbox: Reorder::new(window),
            fresh: Freshness::new(now, thresholds)?,
            started: now.secs() > 0.0,
            reason: String::new(),
        })
    }

    pub fn online(&self) -> &OnlineEnergy {
        &self.online
    }

    pub fn online_mut(&mut self) -> &mut OnlineEnergy {
        &mut self.online
    }

    pub fn fresh(&self) -> &Freshness<Feed> {
        &self.fresh
    }

    /// An input stamped `at`; it is taken once ROS time has passed `at` by the window.
    pub fn push(&mut self, at: RosTime, input: EnergyInput) {
        self.inbox.push(at, input.rank(), input);
    }

    /// Takes everything due at ROS time `now`, in stamp order (the first time `now` is past 0,
    /// the freshness clock starts: under sim time it stood still until then).
    pub fn advance<R: Rng + ?Sized>(&mut self, now: RosTime, rng: &mut R, out: &mut Vec<EnergyEvent>) {
        if !self.started && now.secs() > 0.0 {
            self.started = true;
            self.fresh.restart(now);
        }
        if self.started {
            self.take(Some(now - self.inbox.window()), rng, out);
        }
    }

    /// Takes every input still waiting, in stamp order (at shutdown).
    pub fn flush<R: Rng + ?Sized>(&mut self, rng: &mut R, out: &mut Vec<EnergyEvent>) {
        self.take(None, rng, out);
    }

    /// The ROS time at which [`Self::advance`] has something to do: the next input's stamp
    /// plus the window, or the next freshness deadline.
    pub fn deadline(&self) -> Option<RosTime> {
        self.inbox.next_due(self.fresh.deadline())
    }

    fn take<R: Rng + ?Sized>(&mut self, watermark: Option<RosTime>, rng: &mut R, out: &mut Vec<EnergyEvent>) {
        loop {
            let next = match watermark {
                Some(w) => self.inbox.next(w, self.fresh.deadline()),
                None => self.inbox.next_flush(self.fresh.deadline()),
            };
            let mut changes = vec![];
            match next {
                None => break,
                Some(Next::Tick { at }) => {
                    self.fresh.update(at, &mut changes);
                    self.on_changes(changes, at + self.inbox.window(), rng, out);
                }
                Some(Next::Input { at, input, .. }) => {
                    self.fresh.seen(input.feed(), at, &mut changes);
                    let decided = at + self.inbox.window();
                    self.on_changes(changes, decided, rng, out);
                    let step = match input {
                        EnergyInput::Volts(v) => self.online.reading_at(v, at, rng),
                        EnergyInput::Mode(m) => self.online.set_mode(m, rng),
                    };
                    self.stepped(step, decided, out);
                }
            }
        }
    }

    fn on_changes<R: Rng + ?Sized>(
        &mut self,
        changes: Vec<Change<Feed>>,
        t: RosTime,
        rng: &mut R,
        out: &mut Vec<EnergyEvent>,
    ) {
        for c in changes {
            match c {
                Change::WentStale { input: Feed::Battery, age } => {
                    let kept = self.online.decision().map_or("no decision yet".to_string(), |d| {
                        format!("keeping the last decision ({}), learning nothing", d.action)
                    });
                    let text = format!(
                        "no valid battery reading {}: battery data stale; {kept} until it is back",
                        age_text(age)
                    );
                    out.push(EnergyEvent::Log { warn: true, text });
                    let _ = self.online.set_stale(true, rng);
                    self.resend(t, out);
                }
                Change::Recovered { input: Feed::Battery, gap } => {
                    let text = format!("battery readings back after {gap:.1} s: deciding from fresh data again");
                    out.push(EnergyEvent::Log { warn: false, text });
                    match self.online.set_stale(false, rng) {
                        // The mode changed while stale: decide afresh (sent even when the action stays).
                        Some(step) => {
                            self.reason = step.reason.clone();
                            out.push(EnergyEvent::Decision {
                                decision: step.decision,
                                reason: step.reason,
                                stale: false,
                                at: t,
                            });
                        }
                        None => self.resend(t, out),
                    }
                }
                Change::WentStale { input, age } => {
                    let mode = self.online.status().mode;
                    let text = format!("no valid {} {}: the energy mode stays {mode}", input.label(), age_text(age));
                    out.push(EnergyEvent::Log { warn: true, text });
                }
                Change::Recovered { input, gap } => {
                    out.push(EnergyEvent::Log {
                        warn: false,
                        text: format!("{} back after {gap:.1} s", input.label()),
                    });
                }
            }
        }
    }

    /// The decision in force again (after a change of staleness), if there is one.
    fn resend(&self, t: RosTime, out: &mut Vec<EnergyEvent>) {
        if let Some(d) = self.online.decision().copied() {
            let stale = self.online.is_stale();
            let reason = match self.fresh.age(Feed::Battery, t) {
                _ if !stale => self.reason.clone(),
                Some(a) => format!("battery data stale for {a:.1} s: keeping the last decision; {}", self.reason),
                None => format!("battery data stale: no valid reading yet; {}", self.reason),
            };
            out.push(EnergyEvent::Decision { decision: d, reason, stale, at: t });
        }
    }

    /// A step's decision when it changed, stamped `t`; the status in any case. The safety
    /// rule's decisions (level 0: always go and charge, outside the learning) log as warnings.
    fn stepped(&mut self, step: Option<Step>, t: RosTime, out: &mut Vec<EnergyEvent>) {
        let Some(Step { decision, changed, reason }) = step else { return };
        if changed {
            let warn = decision.rule == Some(Rule::Safety);
            out.push(EnergyEvent::Log { warn, text: format!("decision: {} ({reason})", decision.action) });
            self.reason = reason.clone();
            let stale = self.online.is_stale();
            out.push(EnergyEvent::Decision { decision, reason, stale, at: t });
        }
        out.push(EnergyEvent::Status);
    }
}

#[cfg(test)]
mod tests;
