//! The engagement learner's node core, sans IO: inputs checked as they arrive, taken in stamp
//! order across the node's topics through a [`Reorder`] buffer, and handed to the
//! [`EngagementLearner`] together with its own deadlines (a step timing out, a person counting
//! as gone) as ticks at the deadline, in the same order. The node gives it stamped inputs and
//! ROS time; it gives back [`NodeEvent`]s: the learner's events, each with the learner's time
//! (which never goes back), and lines to log. So what the node decides, and when, is tested
//! without roscore, and a replay with the same stamps gets the same actions whatever order the
//! messages arrived in.

use rand::Rng;

use super::{validate_person_id, EngagementLearner, Event, Input, GUEST};
use crate::reorder::{Next, Reorder};
use crate::time::RosTime;
use crate::vocab::EnergyAction;

/// What the node does with what its core decided.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeEvent {
    /// An event of the learner, at the learner's time `at`.
    Learner { event: Event, at: RosTime },
    /// A line for the log; `warn`: at warning level.
    Log { warn: bool, text: String },
}

/// Tie-break between inputs stamped alike: the energy level first, then persons, then touch.
fn rank(input: &Input) -> u8 {
    match input {
        Input::Pause | Input::Resume => 0,
        Input::PersonSeen(_) | Input::PersonLost(_) => 1,
        _ => 2,
    }
}

/// A `person` message's input: `_guest` (the recogniser's word for a face that matches no one
/// enrolled) or a valid person id, with a confidence in [0, 1]; else why it is refused.
pub fn person_input(id: &str, confidence: f32) -> Result<Input, String> {
    if id != GUEST {
        validate_person_id(id).map_err(|e| format!("person message: {e}"))?;
    }
    if !(confidence.is_finite() && (0.0..=1.0).contains(&confidence)) {
        return Err(format!("person {id}: confidence {confidence} is outside [0, 1]"));
    }
    Ok(Input::PersonSeen(id.to_string()))
}

/// The engagement node's state: see the module docs.
#[derive(Debug)]
pub struct EngagementNode {
    learner: EngagementLearner,
    inbox: Reorder<Input>,
    /// Late inputs (more than the window after their stamp) already warned about.
    late_warned: u64,
}

impl EngagementNode {
    /// A node on `learner`, taking inputs `window` seconds after their stamps.
    pub fn new(learner: EngagementLearner, window: f64) -> Self {
        EngagementNode { learner, inbox: Reorder::new(window), late_warned: 0 }
    }

    pub fn learner(&self) -> &EngagementLearner {
        &self.learner
    }

    pub fn learner_mut(&mut self) -> &mut EngagementLearner {
        &mut self.learner
    }

    /// An input stamped `at`; it is taken once ROS time has passed `at` by the window.
    pub fn push(&mut self, at: RosTime, input: Input) {
        self.inbox.push(at, rank(&input), input);
    }

    /// Takes every input and learner deadline due at ROS time `now`, in stamp order.
    pub fn advance<R: Rng + ?Sized>(&mut self, now: RosTime, rng: &mut R, out: &mut Vec<NodeEvent>) {
        self.take(Some(now - self.inbox.window()), rng, out);
    }

    /// Takes every input still waiting, in stamp order (at shutdown).
    pub fn flush<R: Rng + ?Sized>(&mut self, rng: &mut R, out: &mut Vec<NodeEvent>) {
        self.take(None, rng, out);
    }

    /// The ROS time at which [`Self::advance`] has something to do: the learner's deadline or
    /// the next input's stamp, plus the window.
    pub fn deadline(&self) -> Option<RosTime> {
        self.inbox.next_due(self.learner.deadline())
    }

    fn take<R: Rng + ?Sized>(&mut self, watermark: Option<RosTime>, rng: &mut R, out: &mut Vec<NodeEvent>) {
        loop {
            let deadline = self.learner.deadline();
            let next = match watermark {
                Some(w) => self.inbox.next(w, deadline),
                None => self.inbox.next_flush(deadline),
            };
            match next {
                None => break,
                Some(Next::Tick { at }) => self.handle_at(Input::Tick, at, rng, out),
                Some(Next::Input { at, input, .. }) => self.handle_at(input, at, rng, out),
            }
        }
        if self.inbox.late() > self.late_warned {
            self.late_warned = self.inbox.late();
            let text = format!(
                "{} inputs so far arrived more than ~reorder_window ({} s) after their stamp: taken at once",
                self.late_warned,
                self.inbox.window()
            );
            out.push(NodeEvent::Log { warn: true, text });
        }
    }

    fn handle_at<R: Rng + ?Sized>(&mut self, input: Input, t: RosTime, rng: &mut R, out: &mut Vec<NodeEvent>) {
        if matches!(input, Input::Pause | Input::Resume) && (input == Input::Pause) != self.learner.is_paused() {
            let (says, now) = if input == Input::Pause {
                (EnergyAction::GoToDock, "paused")
            } else {
                (EnergyAction::Play, "resumed")
            };
            out.push(NodeEvent::Log { warn: false, text: format!("energy level says {says}: engagement {now}") });
        }
        let mut events = Vec::new();
        self.learner.handle(input, t, rng, &mut events);
        let at = self.learner.clock().unwrap_or(t);
        out.extend(events.into_iter().map(|event| NodeEvent::Learner { event, at }));
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    use super::*;
    use crate::engagement::EngagementConfig;

    fn node() -> EngagementNode {
        let cfg = EngagementConfig { persons: vec!["alice".into()], ..EngagementConfig::default() };
        EngagementNode::new(EngagementLearner::new(cfg), 0.1)
    }

    fn t(s: f64) -> RosTime {
        RosTime::from_secs(s)
    }

    /// A short trial: alice arrives, pats the head twice, the energy level pauses and resumes.
    fn trial() -> Vec<(f64, Input)> {
        vec![
            (10.0, Input::PersonSeen("alice".into())),
            (11.0, Input::PersonSeen("alice".into())),
            (12.0, Input::HeadPat),
            (12.0, Input::PersonSeen("alice".into())),
            (13.0, Input::Pause),
            (13.0, Input::HeadPat),
            (15.0, Input::Resume),
            (16.0, Input::PersonSeen("alice".into())),
            (17.0, Input::HeadPat),
        ]
    }

    fn run(order: &[(f64, Input)]) -> Vec<NodeEvent> {
        let mut n = node();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut out = vec![];
        for (s, input) in order {
            n.push(t(*s), input.clone());
        }
        n.advance(t(40.0), &mut rng, &mut out);
        out
    }

    #[test]
    fn the_same_stamps_give_the_same_events_whatever_the_arrival_order() {
        let reference = run(&trial());
        assert!(reference.iter().any(|e| matches!(e, NodeEvent::Learner { .. })), "{reference:?}");
        let mut reversed = trial();
        reversed.reverse();
        let mut rotated = trial();
        rotated.rotate_left(4);
        assert_eq!(run(&reversed), reference);
        assert_eq!(run(&rotated), reference);
        assert!(reference
            .iter()
            .any(|e| matches!(e, NodeEvent::Log { text, .. } if text.contains("engagement paused"))));
    }

    #[test]
    fn inputs_wait_for_the_window_and_the_learner_gets_its_ticks() {
        let mut n = node();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut out = vec![];
        n.push(t(10.0), Input::PersonSeen("alice".into()));
        n.advance(t(10.05), &mut rng, &mut out);
        assert!(out.is_empty(), "taken before its window: {out:?}");
        let due = n.deadline().expect("an input waits").secs();
        assert!((10.1..10.11).contains(&due), "{due}");
        n.advance(t(10.2), &mut rng, &mut out);
        assert!(!out.is_empty(), "the person starts an episode");
        // The learner's own deadline (the action ending, the person counting as gone) is next.
        let next = n.deadline().expect("the learner wants a tick").secs();
        assert!(next > 10.2, "{next}");
        out.clear();
        n.advance(t(next + 0.2), &mut rng, &mut out);
        assert!(!out.is_empty(), "the tick at the learner's deadline does something");
    }

    #[test]
    fn a_late_input_is_taken_and_warned_about_once() {
        let mut n = node();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut out = vec![];
        n.push(t(10.0), Input::PersonSeen("alice".into()));
        n.advance(t(20.0), &mut rng, &mut out);
        n.push(t(11.0), Input::HeadPat); // long after its window
        out.clear();
        n.advance(t(20.1), &mut rng, &mut out);
        let warned = |out: &[NodeEvent]| out.iter().filter(|e| matches!(e, NodeEvent::Log { warn: true, .. })).count();
        assert_eq!(warned(&out), 1, "{out:?}");
        out.clear();
        n.advance(t(20.2), &mut rng, &mut out);
        assert_eq!(warned(&out), 0);
    }

    #[test]
    fn person_messages_are_checked() {
        assert_eq!(person_input("alice", 0.9), Ok(Input::PersonSeen("alice".into())));
        assert_eq!(person_input(GUEST, 0.5), Ok(Input::PersonSeen(GUEST.into())));
        assert!(person_input("_nobody", 0.5).is_err());
        assert!(person_input("alice", f32::NAN).unwrap_err().contains("outside [0, 1]"));
        assert!(person_input("alice", 1.5).is_err());
    }
}
