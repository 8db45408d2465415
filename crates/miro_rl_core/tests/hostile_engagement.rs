//! Hostile input, by machine, for the engagement level: person ids, and the learner fed any
//! sequence of inputs (NaN and infinite times, time going backwards, unknown and malformed person
//! ids). Whatever arrives: no panic, tables stay finite, and a refused input changes nothing (the
//! learner is exactly as if it had not come).
//!
//! Budget: fixed case counts per test and a fixed seed (`miro_testkit::proptest_config`), no
//! failure files. The other hostile suites: `hostile_energy.rs`, `hostile_tables.rs`,
//! `hostile_engagement.rs`.

use miro_rl_core::engagement::{
    validate_person_id, EngagementConfig, EngagementLearner, Event, Input, PersonIdError, UnknownPerson, GUEST,
};
use miro_rl_core::time::{Clocked, RosTime};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The suites' fixed seed (`miro_testkit::proptest_config`: the same cases every run).
const SEED: u64 = 0x6d69_726f_5f72_6c01;

fn config(cases: u32) -> proptest::test_runner::Config {
    miro_testkit::proptest_config(cases, SEED)
}

/// The id rule, written out independently of `validate_person_id`.
fn id_is_valid(id: &str) -> bool {
    !id.is_empty()
        && id.len() <= 64
        && id.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b))
        && !id.starts_with(['_', '.'])
}

/// Ids of every sort: valid ones, near-valid ones (one bad character, too long, reserved),
/// unicode, control characters, path tricks.
fn any_id() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => "[a-zA-Z0-9][a-zA-Z0-9._-]{0,12}",
        1 => "[a-z]{1,8}[ /\\\\:*?\"<>|\u{0}\u{7f}\u{e9}\u{202e}\n][a-z]{0,4}",
        1 => "[a-z]{60,70}",
        1 => "[_.][a-z]{0,6}",
        1 => Just(GUEST.to_string()),
        1 => prop_oneof![Just(String::new()), Just("..".into()), Just("../x".into()), Just("a/../../b".into())],
        1 => "\\PC{0,10}",
        1 => any::<Vec<char>>().prop_map(|v| v.into_iter().take(20).collect()),
    ]
}

proptest! {
    #![proptest_config(config(2000))]

    #[test]
    fn person_ids_are_accepted_exactly_by_the_rule(id in any_id()) {
        let r = validate_person_id(&id);
        prop_assert_eq!(r.is_ok(), id_is_valid(&id), "{:?} -> {:?}", id, r);
        if let Err(e) = r {
            prop_assert!(!e.to_string().is_empty());
            if let PersonIdError::BadCharacter(c) = e {
                prop_assert!(id.contains(c));
            }
        }
    }
}

/// A time step: mostly forward, sometimes backwards, a long gap, or no time at all.
fn time_step() -> impl Strategy<Value = TimeStep> {
    prop_oneof![
        8 => (0.0..2.0f64).prop_map(TimeStep::Forward),
        1 => (-5.0..0.0f64).prop_map(TimeStep::Forward),
        1 => (0.0..1e4f64).prop_map(TimeStep::Forward),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e300), Just(-1e300)]
            .prop_map(TimeStep::Absurd),
    ]
}

#[derive(Debug, Clone, Copy)]
enum TimeStep {
    /// The clock moves by this much.
    Forward(f64),
    /// This one input comes at this time; the clock does not move.
    Absurd(f64),
}

fn engagement_input() -> impl Strategy<Value = Input> {
    let known = prop_oneof![Just("alice".to_string()), Just("bob".to_string())];
    prop_oneof![
        3 => known.clone().prop_map(Input::PersonSeen),
        2 => any_id().prop_map(Input::PersonSeen),
        1 => known.prop_map(Input::PersonLost),
        1 => any_id().prop_map(Input::PersonLost),
        3 => Just(Input::HeadPat),
        1 => Just(Input::BodyPat),
        1 => Just(Input::EndSignal),
        1 => Just(Input::Pause),
        1 => Just(Input::Resume),
        2 => Just(Input::Tick),
    ]
}

fn engagement_config() -> impl Strategy<Value = EngagementConfig> {
    (
        prop_oneof![Just(UnknownPerson::Guest), Just(UnknownPerson::Ignore), Just(UnknownPerson::Register)],
        any::<bool>(),
        prop_oneof![Just(10.0), Just(1e6), Just(-1e6)],
        prop_oneof![Just(0.9), Just(1.0), Just(0.0)],
    )
        .prop_map(|(unknown_person, learn_unrewarded_steps, head_pat_reward, discount)| EngagementConfig {
            unknown_person,
            learn_unrewarded_steps,
            head_pat_reward,
            discount,
            persons: vec!["alice".into(), "bob".into()],
            ..EngagementConfig::default()
        })
}

/// The learner's whole state, for "nothing changed" comparisons.
fn snapshot(l: &EngagementLearner) -> String {
    format!("{l:?}")
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn the_engagement_learner_takes_anything(
        cfg in engagement_config(),
        seq in prop::collection::vec((time_step(), engagement_input(), any::<bool>()), 1..120),
        seed in any::<u64>(),
    ) {
        let mut learner = EngagementLearner::new(cfg.clone());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut now = 0.0;
        let mut events = Vec::new();
        for (step, input, frozen_flip) in seq {
            if frozen_flip && matches!(input, Input::Tick) {
                learner.set_frozen(!learner.is_frozen());
            }
            let t = match step {
                TimeStep::Forward(dt) => {
                    now += dt;
                    now
                }
                TimeStep::Absurd(t) => t,
            };
            // A refused input (a non-finite time; an id that is not a person id, unless it is
            // the recogniser's `_guest`) must leave the learner exactly as a Tick at that time
            // would, or (non-finite time) exactly as it was.
            let refused_id = match &input {
                Input::PersonSeen(id) | Input::PersonLost(id) => id != GUEST && validate_person_id(id).is_err(),
                _ => false,
            };
            let before = snapshot(&learner);
            let mut twin = learner.clone();
            let mut twin_rng = rng.clone();
            let mut twin_events = Vec::new();
            let start = events.len();
            learner.handle(input.clone(), RosTime::from_secs(t), &mut rng, &mut events);
            if !t.is_finite() {
                prop_assert_eq!(snapshot(&learner), before, "{:?} at t = {} changed the learner", input, t);
                prop_assert!(events.len() == start, "{:?} at t = {} made events {:?}", input, t, &events[start..]);
            } else if refused_id {
                twin.handle(Input::Tick, RosTime::from_secs(t), &mut twin_rng, &mut twin_events);
                prop_assert_eq!(snapshot(&learner), snapshot(&twin), "{:?} was not refused", input);
                prop_assert_eq!(&events[start..], &twin_events[..]);
            }
            for (id, m) in learner.models() {
                prop_assert!(id == GUEST || validate_person_id(id).is_ok(), "a table for {:?}", id);
                prop_assert!(m.table.is_finite(), "{}'s table is not finite: {:?}", id, m.table);
                prop_assert!(
                    m.temperature.is_finite() && m.temperature >= cfg.min_temperature,
                    "{}'s temperature {}", id, m.temperature
                );
                if cfg.unknown_person == UnknownPerson::Ignore {
                    prop_assert!(cfg.persons.contains(id), "a table for unregistered {:?}", id);
                }
            }
            if cfg.unknown_person != UnknownPerson::Guest {
                prop_assert!(learner.model(GUEST).is_none());
            }
            if let Some(d) = learner.deadline() {
                prop_assert!(d.is_finite(), "deadline {}", d);
            }
            for e in &events[start..] {
                match e {
                    Event::ActionChosen { probabilities, temperature, .. } => {
                        let sum: f64 = probabilities.iter().sum();
                        prop_assert!((sum - 1.0).abs() < 1e-9 && probabilities.iter().all(|p| p.is_finite() && *p >= 0.0));
                        prop_assert!(temperature.is_finite());
                    }
                    Event::StepEnded { q, reward, .. } => prop_assert!(q.is_finite() && reward.is_finite()),
                    Event::EpisodeEnded { total_reward, .. } => prop_assert!(total_reward.is_finite()),
                    _ => {}
                }
            }
        }
    }
}

#[test]
fn a_nan_time_changes_nothing_regression() {
    // Found by the_engagement_learner_takes_anything: an episode started at a NaN time never
    // timed out and its action never ended (the learner stayed wedged until the person left).
    let cfg = EngagementConfig { persons: vec!["alice".into()], ..EngagementConfig::default() };
    let mut l = EngagementLearner::new(cfg);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut ev = Vec::new();
    l.handle(Input::PersonSeen("alice".into()), RosTime::from_secs(f64::NAN), &mut rng, &mut ev);
    assert!(ev.is_empty() && l.episode().is_none(), "{ev:?}");
    l.handle(Input::PersonSeen("alice".into()), RosTime::from_secs(1.0), &mut rng, &mut ev);
    assert!(matches!(ev[0], Event::EpisodeStarted { .. }));
    let before = format!("{l:?}");
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        l.handle(Input::HeadPat, RosTime::from_secs(t), &mut rng, &mut ev);
        l.handle(Input::Tick, RosTime::from_secs(t), &mut rng, &mut ev);
    }
    assert_eq!(format!("{l:?}"), before);
    assert_eq!(l.deadline(), Some(RosTime::from_secs(6.0)));
}
