//! The messages' constants and the Rust vocabularies agree, both ways: every word of a
//! vocabulary has a constant `<PREFIX><WORD IN CAPITALS>` with the same text in every message
//! whose field carries it, and every string constant of our messages is a word of the
//! vocabulary its prefix names. The constants are read from the generated types
//! (`Message::msg_definition`, what rosrust compiled in) and spot-checked as associated consts.
//! Plain `cargo test`: no roscore needed.

use std::collections::BTreeMap;

use miro_e::vocab::{
    Activity, Behaviour, EnergyAction, EngageAction, Failure, Feed, Mode, MotionState, SafetyKind, SafetyStale,
    StatusEvent, Success, TouchEvent, Vocab, GUEST,
};
use miro_rl_core::vocab::Camera;
use miro_rl_nodes::msgs::miro_rl_msgs as m;
use rosrust::Message;

/// The string constants of a message's own definition (not of the messages it embeds).
fn constants<T: Message>() -> BTreeMap<String, String> {
    let def = T::msg_definition();
    let own = def.split("\n================").next().unwrap_or_default();
    let mut out = BTreeMap::new();
    for line in own.lines() {
        let Some(rest) = line.trim_start().strip_prefix("string ") else { continue };
        let Some((name, value)) = rest.split_once('=') else { continue };
        let old = out.insert(name.trim().to_string(), value.to_string());
        assert!(old.is_none(), "{}: constant {name} twice", T::msg_type());
    }
    out
}

/// One vocabulary as a message carries it: the words and a parse.
struct Words {
    prefix: &'static str,
    words: Vec<&'static str>,
    parses: fn(&str) -> bool,
}

fn words<T: Vocab>(prefix: &'static str) -> Words {
    Words { prefix, words: T::all().into_iter().map(T::text).collect(), parses: |s| T::parse_text(s).is_ok() }
}

fn guest() -> Words {
    Words { prefix: "", words: vec![GUEST], parses: |s| s == GUEST }
}

/// Learner feeds that can go stale in a status's `stale` list.
fn feeds(prefix: &'static str, which: &[Feed]) -> Words {
    Words { prefix, words: which.iter().map(|f| f.label()).collect(), parses: |s| s.parse::<Feed>().is_ok() }
}

fn name(prefix: &str, word: &str) -> String {
    if word == GUEST {
        "GUEST".to_string()
    } else {
        format!("{prefix}{}", word.to_uppercase())
    }
}

/// Both ways: every word has its constant with the same text; every constant is exactly one
/// group's and parses as that group's vocabulary.
fn check<T: Message>(groups: &[Words]) {
    let ty = T::msg_type();
    let consts = constants::<T>();
    for g in groups {
        for w in &g.words {
            let n = name(g.prefix, w);
            assert_eq!(consts.get(&n).map(String::as_str), Some(*w), "{ty}: constant {n} should be {w:?}");
        }
    }
    for (n, value) in &consts {
        let owners: Vec<&Words> = groups.iter().filter(|g| g.words.iter().any(|w| name(g.prefix, w) == *n)).collect();
        assert_eq!(owners.len(), 1, "{ty}: constant {n}={value:?} belongs to {} vocabularies", owners.len());
        assert!((owners[0].parses)(value), "{ty}: constant {n}={value:?} does not parse");
    }
    assert!(!consts.is_empty() || groups.is_empty(), "{ty}: no constants");
}

#[test]
fn every_vocabulary_matches_its_message_constants_both_ways() {
    check::<m::TouchEvent>(&[words::<TouchEvent>("KIND_")]);
    check::<m::EnergyDecision>(&[words::<EnergyAction>("ACTION_"), words::<Mode>("MODE_")]);
    check::<m::EnergyStatus>(&[
        words::<Mode>("MODE_"),
        words::<EnergyAction>("ACTION_"),
        feeds("STALE_", &[Feed::Battery, Feed::MotionState]),
    ]);
    check::<m::EngagementAction>(&[guest(), words::<MotionState>("STATE_"), words::<EngageAction>("ACTION_")]);
    check::<m::EngagementStatus>(&[
        guest(),
        words::<MotionState>("STATE_"),
        words::<EngageAction>("ACTION_"),
        feeds("STALE_", &[Feed::Person, Feed::MotionState]),
    ]);
    check::<m::MotionState>(&[
        words::<Behaviour>("BEHAVIOUR_"),
        words::<Mode>("ENERGY_MODE_"),
        words::<MotionState>("ENGAGEMENT_STATE_"),
    ]);
    check::<m::BehaviourStatus>(&[
        words::<Behaviour>("BEHAVIOUR_"),
        words::<Activity>("ACTIVITY_"),
        words::<MotionState>("MOTION_STATE_"),
        words::<StatusEvent>("EVENT_"),
        words::<Success>("OUTCOME_"),
        words::<Failure>("OUTCOME_"),
        words::<SafetyKind>("SAFETY_"),
        words::<SafetyStale>("STALE_"),
    ]);
    check::<m::Person>(&[guest()]);
    check::<m::Face>(&[guest()]);
    // Messages that carry no vocabulary have no string constants.
    check::<m::Ball>(&[words::<Camera>("CAMERA_")]);
    check::<m::Faces>(&[words::<Camera>("CAMERA_")]);
    check::<m::Sound>(&[]);
    check::<m::AudioLevel>(&[]);
    check::<m::VisionStatus>(&[]);
}

#[test]
fn the_generated_types_carry_the_constants_as_associated_consts() {
    assert_eq!(m::EnergyDecision::ACTION_GO_TO_DOCK, EnergyAction::GoToDock.label());
    assert_eq!(m::EnergyStatus::STALE_BATTERY, Feed::Battery.label());
    assert_eq!(m::TouchEvent::KIND_HEAD_PAT, TouchEvent::HeadPat.label());
    assert_eq!(m::MotionState::ENERGY_MODE_CHARGING, Mode::Charging.label());
    assert_eq!(m::EngagementAction::ACTION_DETECT_FACE, EngageAction::DetectFace.label());
    assert_eq!(m::EngagementStatus::STALE_PERSON, Feed::Person.label());
    assert_eq!(m::BehaviourStatus::SAFETY_STALE_ODOMETRY, SafetyKind::StaleOdometry.label());
    assert_eq!(m::BehaviourStatus::OUTCOME_DOCK_BLOCKED, <&str>::from(Failure::DockBlocked));
    assert_eq!(m::Person::GUEST, GUEST);
    assert_eq!(m::Face::GUEST, GUEST);
    assert_eq!(m::Faces::CAMERA_RIGHT, Camera::Right.label());
}

#[test]
fn a_wrong_constant_is_caught() {
    // The checker itself: a vocabulary with a word the message lacks fails.
    let missing = std::panic::catch_unwind(|| {
        check::<m::TouchEvent>(&[Words { prefix: "KIND_", words: vec!["head_pat", "tickle"], parses: |_| true }])
    });
    assert!(missing.is_err());
    // And a constant no vocabulary claims fails.
    let stray = std::panic::catch_unwind(|| check::<m::EnergyDecision>(&[words::<EnergyAction>("ACTION_")]));
    assert!(stray.is_err());
}
