//! What the two learner nodes publish and log, built from their cores' state: the status
//! messages, the energy decision and the engagement action, and the log lines of the engagement
//! learner's events and of the inputs' freshness. The node binaries only send them.

use miro_rl_core::energy::{Decision, OnlineEnergy};
use miro_rl_core::engagement::{self, EngagementLearner, Event, MotionState};
use miro_rl_core::freshness::{Change, Freshness};
use miro_rl_core::time::RosTime;
use miro_rl_core::vocab::Feed;

use crate::common;
use crate::msgs::miro_rl_msgs;

pub use miro_rl_core::energy::node::age_text;

/// The energy level's status at `now`; `rejected`: readings refused so far.
pub fn energy_status(
    o: &OnlineEnergy,
    rejected: u64,
    fresh: &Freshness<Feed>,
    now: RosTime,
) -> miro_rl_msgs::EnergyStatus {
    let s = o.status();
    miro_rl_msgs::EnergyStatus {
        header: common::header(now, ""),
        mode: s.mode.label().into(),
        level: s.level.unwrap_or(0),
        voltage: s.voltage.unwrap_or(f64::NAN) as f32,
        action: s.action.map(|a| a.label().to_string()).unwrap_or_default(),
        q_play: s.q_play.to_vec(),
        q_dock: s.q_dock.to_vec(),
        threshold_level: s.threshold.map_or(-1, |t| t.level as i8),
        threshold_voltage: s.threshold.and_then(|t| t.voltage).map_or(f32::NAN, |v| v as f32),
        epsilon: s.epsilon,
        episodes: s.episodes,
        online_updates: s.updates,
        learning_online: s.learning,
        frozen: s.frozen,
        rejected_readings: rejected,
        battery_age: fresh.age_or_inf(Feed::Battery, now) as f32,
        motion_state_age: fresh.age_or_inf(Feed::MotionState, now) as f32,
        stale: fresh.stale_labels(),
    }
}

/// An energy decision stamped `t`, with its reason; `battery_age` at the time it is sent.
pub fn energy_decision(
    d: &Decision,
    reason: String,
    stale: bool,
    battery_age: f64,
    t: RosTime,
) -> miro_rl_msgs::EnergyDecision {
    miro_rl_msgs::EnergyDecision {
        header: common::header(t, ""),
        action: d.action.label().into(),
        mode: d.mode.label().into(),
        level: d.level,
        voltage: d.voltage as f32,
        q_play: d.q_play,
        q_dock: d.q_dock,
        reason,
        stale,
        battery_age: battery_age as f32,
    }
}

/// The engagement level's status at `now`; `rejected`: inputs refused so far.
pub fn engagement_status(
    l: &EngagementLearner,
    rejected: u64,
    fresh: &Freshness<Feed>,
    now: RosTime,
) -> miro_rl_msgs::EngagementStatus {
    let episode = l.episode();
    let model = l.last_person().and_then(|p| l.model(p));
    let mut q = vec![];
    let mut probabilities = vec![];
    if let Some(m) = model {
        for s in MotionState::ALL {
            q.extend_from_slice(m.table.row(s as usize));
            probabilities.extend_from_slice(&m.probabilities(s));
        }
    }
    miro_rl_msgs::EngagementStatus {
        header: common::header(now, ""),
        person: episode.map(|e| e.person.clone()).unwrap_or_default(),
        state: episode.map_or(MotionState::Inactive, |e| e.state).label().into(),
        action: episode.and_then(|e| e.current_action()).map(|a| a.label().to_string()).unwrap_or_default(),
        paused: l.is_paused(),
        frozen: l.is_frozen(),
        episode_steps: episode.map_or(0, |e| e.steps),
        temperature: model.map_or(f64::NAN, |m| m.temperature),
        states: engagement::state_labels(),
        actions: engagement::action_labels(),
        q,
        probabilities,
        persons: l.models().map(|(id, _)| id.clone()).collect(),
        rejected_inputs: rejected,
        person_age: fresh.age_or_inf(Feed::Person, now) as f32,
        energy_decision_age: fresh.age_or_inf(Feed::EnergyDecision, now) as f32,
        motion_state_age: fresh.age_or_inf(Feed::MotionState, now) as f32,
        stale: fresh.stale_labels(),
    }
}

/// The action message of an [`Event::ActionChosen`] (number `seq`, stamped `t`); `None` for
/// the other events, which are logged ([`log_event`]).
pub fn engagement_action(e: &Event, seq: u64, t: RosTime) -> Option<miro_rl_msgs::EngagementAction> {
    let Event::ActionChosen { person, state, action, probabilities, temperature } = e else { return None };
    Some(miro_rl_msgs::EngagementAction {
        header: common::header(t, ""),
        seq,
        person: person.clone(),
        state: state.label().into(),
        action: action.label().into(),
        probabilities: probabilities.to_vec(),
        temperature: *temperature,
    })
}

/// Logs an engagement event (an action chosen is published, not logged).
pub fn log_event(e: &Event) {
    match e {
        Event::ActionChosen { .. } | Event::StepEnded { updated: false, .. } => {}
        Event::EpisodeStarted { person } => {
            rosrust::ros_info!("episode started with {person}");
        }
        Event::EpisodeEnded { person, steps, total_reward, reason } => {
            rosrust::ros_info!("episode with {person} ended ({reason:?}) after {steps} steps, reward {total_reward}");
        }
        Event::StepEnded { person, state, action, reward, q, .. } => {
            rosrust::ros_info!("{person}: Q({state}, {action}) = {q:.2} after reward {reward}");
        }
        Event::TemperatureDiscounted { person, temperature } => {
            rosrust::ros_info!("{person}: temperature now {temperature:.3}");
        }
    }
}

/// Logs the engagement learner's input changes: no person in view is no fault (info), another
/// input gone stale is (a warning).
pub fn log_engagement_change(c: &Change<Feed>) {
    match *c {
        Change::WentStale { input: Feed::Person, age } => {
            rosrust::ros_info!("no person seen {}", age_text(age));
        }
        Change::WentStale { input, age } => {
            rosrust::ros_warn!("no valid {} {}: stale", input.label(), age_text(age));
        }
        Change::Recovered { input, gap } => {
            rosrust::ros_info!("{} back after {gap:.1} s", input.label());
        }
    }
}
