//! The engagement learner's behaviour, input by input.

use super::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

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
    l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
    assert_eq!(out[0], Event::EpisodeStarted { person: "alice".into() });
    let a = chosen(&out).expect("an action is chosen at once");
    out.clear();
    l.handle(Input::HeadPat, 1.0, &mut rng, &mut out);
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
    l.handle(Input::PersonSeen("bob".into()), 0.0, &mut rng, &mut out);
    let deadline = l.deadline().unwrap();
    assert_eq!(deadline, 5.5);
    out.clear();
    l.handle(Input::Tick, 5.5, &mut rng, &mut out);
    assert!(out.is_empty(), "still inside the window: {out:?}");
    l.handle(Input::Tick, 5.6, &mut rng, &mut out);
    assert!(matches!(out[0], Event::StepEnded { reward, updated: false, .. } if reward == 0.0));
    // A late pat for the finished step is not a reward for it: the new action has just begun,
    // so the pat counts for the new one.
    out.clear();
    l.handle(Input::HeadPat, 5.7, &mut rng, &mut out);
    assert!(matches!(out[0], Event::StepEnded { reward, updated: true, .. } if reward == 10.0));
}

#[test]
fn body_pat_discounts_temperature_and_end_signal_ends() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut out = vec![];
    l.handle(Input::BodyPat, 0.0, &mut rng, &mut out);
    assert!(out.is_empty(), "no episode, nothing to discount");
    l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
    l.handle(Input::BodyPat, 0.5, &mut rng, &mut out);
    assert_eq!(l.model("alice").unwrap().temperature, 90.0);
    out.clear();
    l.handle(Input::EndSignal, 1.0, &mut rng, &mut out);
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
        let mut l = learner(policy);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let mut out = vec![];
        l.handle(Input::PersonSeen("stranger".into()), 0.0, &mut rng, &mut out);
        for t in 1..50 {
            l.handle(Input::HeadPat, t as f64, &mut rng, &mut out);
            l.handle(Input::BodyPat, t as f64, &mut rng, &mut out);
        }
        for id in ["alice", "bob"] {
            let m = l.model(id).unwrap();
            assert!(m.table.rows().flatten().all(|v| *v == 0.0), "{policy:?}");
            assert_eq!(m.temperature, 100.0);
        }
        let learned_into = match policy {
            UnknownPerson::Guest => Some(GUEST),
            UnknownPerson::Ignore => None,
            UnknownPerson::Register => Some("stranger"),
        };
        assert_eq!(l.episode().map(|e| e.person.as_str()), learned_into);
        if let Some(id) = learned_into {
            assert!(l.model(id).unwrap().table.rows().flatten().any(|v| *v > 0.0));
        }
    }
}

#[test]
fn a_face_the_recogniser_matched_to_no_one_engages_as_the_guest() {
    for (policy, engaged) in
        [(UnknownPerson::Guest, true), (UnknownPerson::Ignore, false), (UnknownPerson::Register, false)]
    {
        let mut l = learner(policy);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
        let mut out = vec![];
        l.handle(Input::PersonSeen(GUEST.into()), 0.0, &mut rng, &mut out);
        assert_eq!(l.episode().map(|e| e.person.as_str()), engaged.then_some(GUEST), "{policy:?}");
        assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    }
}

#[test]
fn bad_ids_are_refused() {
    let mut l = learner(UnknownPerson::Register);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut out = vec![];
    for id in ["", "../etc", "a b", "_guest", ".hidden", &"x".repeat(65)] {
        l.handle(Input::PersonSeen(id.to_string()), 0.0, &mut rng, &mut out);
        assert!(out.is_empty() && l.episode().is_none(), "{id:?}");
    }
    assert_eq!(validate_person_id("../etc"), Err(PersonIdError::BadCharacter('/')));
}

#[test]
fn pause_stops_actions_and_learning() {
    let mut l = learner(UnknownPerson::Ignore);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    let mut out = vec![];
    l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
    out.clear();
    l.handle(Input::Pause, 0.1, &mut rng, &mut out);
    for t in 1..20 {
        for i in [Input::HeadPat, Input::BodyPat, Input::Tick] {
            l.handle(i, t as f64, &mut rng, &mut out);
        }
    }
    assert!(out.is_empty(), "{out:?}");
    assert_eq!(l.model("alice").unwrap().temperature, 100.0);
    l.handle(Input::Resume, 30.0, &mut rng, &mut out);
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
    l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
    assert_eq!(chosen(&out), Some(EngageAction::DetectFace));
    for t in 1..20 {
        l.handle(Input::HeadPat, t as f64, &mut rng, &mut out);
        l.handle(Input::BodyPat, t as f64, &mut rng, &mut out);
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
    l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
    // The step would time out at 5.5 s; alice counts as gone 1 s after she was last seen.
    assert_eq!((l.step_deadline(), l.deadline()), (Some(5.5), Some(1.0)));
    l.handle(Input::PersonSeen("alice".into()), 0.8, &mut rng, &mut out);
    l.handle(Input::PersonSeen("bob".into()), 0.9, &mut rng, &mut out);
    assert_eq!(l.deadline(), Some(1.8), "only the episode's person keeps it alive");
    out.clear();
    l.handle(Input::Tick, 1.8, &mut rng, &mut out);
    assert!(out.is_empty() && l.episode().is_some(), "not gone at the deadline itself: {out:?}");
    l.handle(Input::Tick, 1.81, &mut rng, &mut out);
    assert!(matches!(&out[..], [Event::EpisodeEnded { reason: EndReason::PersonLost, steps: 0, .. }]), "{out:?}");
    assert_eq!((l.episode().map(|e| e.person.clone()), l.last_person()), (None, Some("alice")));
    // The action under way taught nothing, and the person's model counts the episode.
    assert!(l.model("alice").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    assert_eq!(l.model("alice").unwrap().episodes, 1);
    // A person seen again after the timeout starts a new episode at once, with that input.
    out.clear();
    l.handle(Input::PersonSeen("bob".into()), 9.0, &mut rng, &mut out);
    assert_eq!(out[0], Event::EpisodeStarted { person: "bob".into() });
    assert_eq!(l.last_person(), Some("bob"));
}

#[test]
fn a_late_input_first_ends_the_timed_out_episode() {
    let mut l = learner_timing_out(UnknownPerson::Ignore, 1.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut out = vec![];
    l.handle(Input::PersonSeen("alice".into()), 0.0, &mut rng, &mut out);
    out.clear();
    // A head pat at 3 s is inside the reward window, but alice left at 1 s: no reward.
    l.handle(Input::HeadPat, 3.0, &mut rng, &mut out);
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
    l.handle(energy_input("go_to_dock").unwrap(), 0.0, &mut rng, &mut out);
    assert!(l.is_paused());
    for garbage in ["", "resume", "PLAY", "Play", "play ", " go_to_dock", "play\0", "sleep", "playing", "_guest"] {
        let e = energy_input(garbage).unwrap_err();
        assert!(e.to_string().contains("expected one of play, go_to_dock"), "{e}");
    }
    // Nothing reached the learner: still paused, a person seen is not engaged.
    l.handle(Input::PersonSeen("alice".into()), 1.0, &mut rng, &mut out);
    assert!(l.is_paused() && chosen(&out).is_none(), "{out:?}");
    l.handle(energy_input("play").unwrap(), 2.0, &mut rng, &mut out);
    assert!(!l.is_paused());
}
