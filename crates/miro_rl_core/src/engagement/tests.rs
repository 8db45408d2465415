//! The engagement learner's behaviour, input by input.

use super::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::reorder::{Next, Reorder};
use crate::time::RosTime;

fn at(secs: f64) -> RosTime {
    RosTime::from_secs(secs)
}

/// Alice and bob registered; a person stays until `person_timeout` (s) without being seen.
fn learner_timing_out(policy: UnknownPerson, person_timeout: f64) -> EngagementLearner {
    EngagementLearner::new(EngagementConfig {
        persons: vec!["alice".into(), "bob".into()],
        unknown_person: policy,
        person_timeout,
        ..Default::default()
    })
}

/// A learner whose persons stay for the whole of a test (they are never seen again).
fn learner(policy: UnknownPerson) -> EngagementLearner {
    learner_timing_out(policy, 1e4)
}

fn chosen(out: &[Event]) -> Option<EngageAction> {
    out.iter().rev().find_map(|e| match e {
        Event::ActionChosen { action, .. } => Some(*action),
        _ => None,
    })
}

#[test]
fn episode_flow_and_head_pat_update() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    l.handle(Input::PersonSeen("alice".into()), at(0.0), &mut rng, &mut out);
    assert_eq!(out[0], Event::EpisodeStarted { person: "alice".into() });
    let a = chosen(&out).expect("an action is chosen at once");
    out.clear();
    l.handle(Input::HeadPat, at(1.0), &mut rng, &mut out);
    match &out[0] {
        Event::StepEnded { state, action, reward, q, .. } => {
            assert_eq!((*state, *action, *reward), (MotionState::Inactive, a, 10.0));
            assert_eq!(*q, 5.0); // 0 + 0.5 * (10 + 0.9 * 0 - 0)
        }
        e => panic!("{e:?}"),
    }
    // The next action is chosen right after the pat, from the new motion state.
    assert!(matches!(out[1], Event::ActionChosen { state, .. } if state == a.motion()));
    assert_eq!(l.model("alice").unwrap().table.get(0, a as usize), 5.0);
    assert!(l.model("bob").unwrap().table.rows().flatten().all(|v| *v == 0.0));
}

#[test]
fn unrewarded_step_times_out_with_zero() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut out = vec![];
    l.handle(Input::PersonSeen("bob".into()), at(0.0), &mut rng, &mut out);
    let deadline = l.deadline().unwrap();
    assert_eq!(deadline, at(5.5));
    out.clear();
    l.handle(Input::Tick, at(5.5), &mut rng, &mut out);
    assert!(out.is_empty(), "still inside the window: {out:?}");
    l.handle(Input::Tick, at(5.6), &mut rng, &mut out);
    assert!(matches!(out[0], Event::StepEnded { reward, updated: false, .. } if reward == 0.0));
    // A late pat for the finished step is not a reward for it: the new action has just begun,
    // so the pat counts for the new one.
    out.clear();
    l.handle(Input::HeadPat, at(5.7), &mut rng, &mut out);
    assert!(matches!(out[0], Event::StepEnded { reward, updated: true, .. } if reward == 10.0));
}

#[test]
fn body_pat_discounts_temperature_and_end_signal_ends() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut out = vec![];
    l.handle(Input::BodyPat, at(0.0), &mut rng, &mut out);
    assert!(out.is_empty(), "no episode, nothing to discount");
    l.handle(Input::PersonSeen("alice".into()), at(0.0), &mut rng, &mut out);
    l.handle(Input::BodyPat, at(0.5), &mut rng, &mut out);
    assert_eq!(l.model("alice").unwrap().temperature, 90.0);
    out.clear();
    l.handle(Input::EndSignal, at(1.0), &mut rng, &mut out);
    assert_eq!(
        out,
        vec![Event::EpisodeEnded { person: "alice".into(), steps: 0, total_reward: 0.0, reason: EndReason::EndSignal }]
    );
    assert!(l.episode().is_none());
    assert_eq!(l.model("alice").unwrap().episodes, 1);
    // The abandoned action taught nothing.
    assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
}

#[test]
fn unknown_faces_never_touch_known_tables() {
    for policy in [UnknownPerson::Guest, UnknownPerson::Ignore, UnknownPerson::Register] {
        for (face, learned_into) in [("carol", "carol"), (GUEST, GUEST)] {
            let mut l = learner(policy);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
            let mut out = vec![];
            l.handle(Input::PersonSeen(face.into()), at(0.0), &mut rng, &mut out);
            for t in 1..50 {
                l.handle(Input::HeadPat, at(t as f64), &mut rng, &mut out);
                l.handle(Input::BodyPat, at(t as f64), &mut rng, &mut out);
            }
            for id in ["alice", "bob"] {
                let m = l.model(id).unwrap();
                assert!(m.table.rows().flatten().all(|v| *v == 0.0), "{policy:?}");
                assert_eq!(m.temperature, 100.0);
            }
            let learned_into = match policy {
                UnknownPerson::Ignore => None,
                UnknownPerson::Register if face == GUEST => Some("stranger-1"),
                _ => Some(learned_into),
            };
            assert_eq!(l.episode().map(|e| e.person.as_str()), learned_into, "{policy:?} {face}");
            if let Some(id) = learned_into {
                assert!(l.model(id).unwrap().table.rows().flatten().any(|v| *v > 0.0));
            }
        }
    }
}

/// Issue 14: under `guest`, an enrolled person missing from `persons` (no table yet) learned
/// into the shared `_guest` table.
#[test]
fn a_named_person_without_a_table_gets_their_own_never_the_guests() {
    let mut l = learner(UnknownPerson::Guest);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(10);
    let mut out = vec![];
    l.handle(Input::PersonSeen("carol".into()), at(0.0), &mut rng, &mut out);
    assert_eq!(out[0], Event::EpisodeStarted { person: "carol".into() });
    l.handle(Input::HeadPat, at(1.0), &mut rng, &mut out);
    assert!(l.model("carol").is_some_and(|m| m.table.rows().flatten().any(|v| *v > 0.0)));
    assert!(l.model(GUEST).unwrap().table.rows().flatten().all(|v| *v == 0.0), "carol learned into _guest");
    assert!(l.models().any(|(id, _)| id == "carol"), "carol's table is kept (and saved) as hers");
}

/// Issue 14: under `register`, a stranger (`_guest` from the recogniser) was never registered,
/// because `register("_guest")` is refused. Each stranger's episode gets a fresh table.
#[test]
fn under_register_each_stranger_gets_a_table_of_their_own() {
    let mut l = learner_timing_out(UnknownPerson::Register, 1.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut out = vec![];
    l.handle(Input::PersonSeen(GUEST.into()), at(0.0), &mut rng, &mut out);
    assert_eq!(out[0], Event::EpisodeStarted { person: "stranger-1".into() });
    l.handle(Input::HeadPat, at(0.5), &mut rng, &mut out);
    assert!(l.model("stranger-1").unwrap().table.rows().flatten().any(|v| *v > 0.0));
    // Gone, and a stranger comes again: the recogniser cannot tell them apart, so a new table.
    out.clear();
    l.handle(Input::PersonSeen(GUEST.into()), at(5.0), &mut rng, &mut out);
    assert!(out.contains(&Event::EpisodeStarted { person: "stranger-2".into() }), "{out:?}");
    assert!(l.model(GUEST).is_none(), "no guest table under register");
    for id in ["alice", "bob"] {
        assert!(l.model(id).unwrap().table.rows().flatten().all(|v| *v == 0.0));
    }
}

#[test]
fn a_face_the_recogniser_matched_to_no_one_engages_as_the_guest() {
    for (policy, engaged) in [
        (UnknownPerson::Guest, Some(GUEST)),
        (UnknownPerson::Ignore, None),
        (UnknownPerson::Register, Some("stranger-1")),
    ] {
        let mut l = learner(policy);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
        let mut out = vec![];
        l.handle(Input::PersonSeen(GUEST.into()), at(0.0), &mut rng, &mut out);
        assert_eq!(l.episode().map(|e| e.person.as_str()), engaged, "{policy:?}");
        assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    }
}

#[test]
fn bad_ids_are_refused() {
    let mut l = learner(UnknownPerson::Register);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut out = vec![];
    for id in ["", "../etc", "a b", "_other", ".hidden", &"x".repeat(65)] {
        l.handle(Input::PersonSeen(id.to_string()), at(0.0), &mut rng, &mut out);
        assert!(out.is_empty() && l.episode().is_none(), "{id:?}");
    }
    assert_eq!(validate_person_id("../etc"), Err(PersonIdError::BadCharacter('/')));
}

#[test]
fn pause_stops_actions_and_learning() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    let mut out = vec![];
    l.handle(Input::PersonSeen("alice".into()), at(0.0), &mut rng, &mut out);
    out.clear();
    l.handle(Input::Pause, at(0.1), &mut rng, &mut out);
    for t in 1..20 {
        for i in [Input::HeadPat, Input::BodyPat, Input::Tick] {
            l.handle(i, at(t as f64), &mut rng, &mut out);
        }
    }
    assert!(out.is_empty(), "{out:?}");
    assert_eq!(l.model("alice").unwrap().temperature, 100.0);
    l.handle(Input::Resume, at(30.0), &mut rng, &mut out);
    assert!(chosen(&out).is_some());
}

#[test]
fn frozen_exploits_and_learns_nothing() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut m = PersonModel::new(l.config());
    m.table.set(MotionState::Inactive as usize, EngageAction::DetectFace as usize, 1.0);
    l.insert_model("alice", m.clone()).unwrap();
    l.set_frozen(true);
    let mut out = vec![];
    l.handle(Input::PersonSeen("alice".into()), at(0.0), &mut rng, &mut out);
    assert_eq!(chosen(&out), Some(EngageAction::DetectFace));
    for t in 1..20 {
        l.handle(Input::HeadPat, at(t as f64), &mut rng, &mut out);
        l.handle(Input::BodyPat, at(t as f64), &mut rng, &mut out);
    }
    assert_eq!(l.model("alice").unwrap().temperature, 100.0);
    assert_eq!(l.model("alice").unwrap().table, m.table);
}

#[test]
fn an_unseen_person_times_out_and_the_deadline_says_when() {
    let mut l = learner_timing_out(UnknownPerson::Ignore, 1.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let mut out = vec![];
    assert_eq!(l.deadline(), None, "nothing pending without an episode");
    l.handle(Input::PersonSeen("alice".into()), at(0.0), &mut rng, &mut out);
    // The step would time out at 5.5 s; alice counts as gone 1 s after she was last seen.
    assert_eq!((l.step_deadline(), l.deadline()), (Some(at(5.5)), Some(at(1.0))));
    l.handle(Input::PersonSeen("alice".into()), at(0.8), &mut rng, &mut out);
    l.handle(Input::PersonSeen("bob".into()), at(0.9), &mut rng, &mut out);
    assert_eq!(l.deadline(), Some(at(1.8)), "only the episode's person keeps it alive");
    out.clear();
    l.handle(Input::Tick, at(1.8), &mut rng, &mut out);
    assert!(out.is_empty() && l.episode().is_some(), "not gone at the deadline itself: {out:?}");
    l.handle(Input::Tick, at(1.81), &mut rng, &mut out);
    assert!(matches!(&out[..], [Event::EpisodeEnded { reason: EndReason::PersonLost, steps: 0, .. }]), "{out:?}");
    assert_eq!((l.episode().map(|e| e.person.clone()), l.last_person()), (None, Some("alice")));
    // The action under way taught nothing, and the person's model counts the episode.
    assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    assert_eq!(l.model("alice").unwrap().episodes, 1);
    // A person seen again after the timeout starts a new episode at once, with that input.
    out.clear();
    l.handle(Input::PersonSeen("bob".into()), at(9.0), &mut rng, &mut out);
    assert_eq!(out[0], Event::EpisodeStarted { person: "bob".into() });
    assert_eq!(l.last_person(), Some("bob"));
}

#[test]
fn a_late_input_first_ends_the_timed_out_episode() {
    let mut l = learner_timing_out(UnknownPerson::Ignore, 1.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut out = vec![];
    l.handle(Input::PersonSeen("alice".into()), at(0.0), &mut rng, &mut out);
    out.clear();
    // A head pat at 3 s is inside the reward window, but alice left at 1 s: no reward.
    l.handle(Input::HeadPat, at(3.0), &mut rng, &mut out);
    assert!(matches!(&out[..], [Event::EpisodeEnded { reason: EndReason::PersonLost, .. }]), "{out:?}");
    assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
}

#[test]
fn labels_are_the_serde_forms() {
    for s in MotionState::ALL {
        assert_eq!(serde_yaml::to_string(&s).unwrap().trim(), s.label());
        assert_eq!(s.label().parse::<MotionState>(), Ok(s));
    }
    for a in EngageAction::ALL {
        assert_eq!(serde_yaml::to_string(&a).unwrap().trim(), a.label());
        assert_eq!(a.to_string().parse::<EngageAction>(), Ok(a));
    }
    assert_eq!(state_labels(), ["inactive", "tracking_ball", "responding_to_sound", "detecting_face"]);
    assert_eq!(action_labels(), ["track_ball", "respond_to_sound", "detect_face"]);
    assert!("TrackBall".parse::<EngageAction>().is_err());
}

/// The node's path from an energy decision to the learner: the parse, then `Input::from`.
fn energy_input(action: &str) -> Result<Input, crate::vocab::UnknownWord> {
    use crate::vocab::Vocab;
    crate::vocab::EnergyAction::parse_text(action).map(Input::from)
}

#[test]
fn a_garbage_energy_decision_neither_pauses_nor_resumes() {
    assert_eq!(energy_input("play"), Ok(Input::Resume));
    assert_eq!(energy_input("go_to_dock"), Ok(Input::Pause));
    let mut l = learner(UnknownPerson::Guest);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    l.handle(energy_input("go_to_dock").unwrap(), at(0.0), &mut rng, &mut out);
    assert!(l.is_paused());
    for garbage in ["", "resume", "PLAY", "Play", "play ", " go_to_dock", "play\0", "sleep", "playing", "_guest"] {
        let e = energy_input(garbage).unwrap_err();
        assert!(e.to_string().contains("expected one of play, go_to_dock"), "{e}");
    }
    // Nothing reached the learner: still paused, a person seen is not engaged.
    l.handle(Input::PersonSeen("alice".into()), at(1.0), &mut rng, &mut out);
    assert!(l.is_paused() && chosen(&out).is_none(), "{out:?}");
    l.handle(energy_input("play").unwrap(), at(2.0), &mut rng, &mut out);
    assert!(!l.is_paused());
}

/// The node's loop (engagement_learner.rs): inputs through the reorder buffer, in stamp order,
/// with the learner's deadlines as ticks, up to `watermark`.
fn drive(
    l: &mut EngagementLearner,
    inbox: &mut Reorder<Input>,
    watermark: f64,
    rng: &mut Xoshiro256PlusPlus,
    out: &mut Vec<Event>,
) {
    while let Some(n) = inbox.next(at(watermark), l.deadline()) {
        match n {
            Next::Tick { at } => l.handle(Input::Tick, at, rng, out),
            Next::Input { at, input, .. } => l.handle(input, at, rng, out),
        }
    }
}

/// Issue 14: a head pat that arrived late (after the step it fell in had timed out and the next
/// action had begun) was credited to the next action. It is credited to the step whose window
/// its stamp falls in.
#[test]
fn a_late_head_pat_is_credited_to_the_action_whose_window_it_fell_in() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    let mut out = vec![];
    let mut inbox = Reorder::new(0.1);
    inbox.push(at(0.0), 1, Input::PersonSeen("alice".into()));
    drive(&mut l, &mut inbox, 5.7, &mut rng, &mut out);
    let first = out
        .iter()
        .find_map(|e| match e {
            Event::ActionChosen { action, .. } => Some(*action),
            _ => None,
        })
        .expect("a first action");
    // The first step timed out unrewarded at 5.5 s; the second action began just after.
    assert!(out.iter().any(|e| matches!(e, Event::StepEnded { reward, .. } if *reward == 0.0)), "{out:?}");
    let second = l.episode().and_then(|e| e.current_action()).expect("a second action");
    out.clear();
    // A pat at 5.4 s (inside the first step's window) that comes in only now.
    inbox.push(at(5.4), 2, Input::HeadPat);
    assert_eq!(inbox.late(), 1);
    drive(&mut l, &mut inbox, 5.8, &mut rng, &mut out);
    assert!(
        matches!(&out[..], [Event::StepEnded { state: MotionState::Inactive, action, reward, updated: true, .. }]
            if *action == first && *reward == 10.0),
        "the late pat was not credited to the first action: {out:?}"
    );
    assert_eq!(l.episode().and_then(|e| e.current_action()), Some(second), "the action under way goes on");
    let q = l.model("alice").unwrap().table.get(MotionState::Inactive as usize, first as usize);
    assert_eq!(q, 0.5 * 10.0, "Q(inactive, first) as if the pat had come in time");
    assert_eq!(l.episode().unwrap().total_reward, 10.0);
    // Credited once only: the same pat again rewards nothing.
    out.clear();
    inbox.push(at(5.45), 2, Input::HeadPat);
    drive(&mut l, &mut inbox, 5.9, &mut rng, &mut out);
    assert!(out.is_empty(), "{out:?}");
    // A pat for the second action itself still rewards it.
    inbox.push(at(6.0), 2, Input::HeadPat);
    drive(&mut l, &mut inbox, 6.2, &mut rng, &mut out);
    assert!(matches!(out[0], Event::StepEnded { action, reward, .. } if action == second && reward == 10.0), "{out:?}");
}
