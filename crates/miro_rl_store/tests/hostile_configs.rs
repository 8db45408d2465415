//! Hostile config files, by machine: every config section of every crate, as a valid document
//! with one thing changed (a value NaN'd, made infinite, huge, negative, of the wrong type,
//! a key removed or added, a line duplicated or deleted, the text cut short, a bit flipped,
//! junk inserted), loaded the way the suite loads it (`load_config`, from a file).
//!
//! Whatever the file holds: no panic; a refusal is a `StoreError::Config` that names the file
//! and the key (the key of the value that was changed, where the error can know it); a number
//! that is not finite is never accepted; the file is left byte for byte.
//!
//! Budget: `CASES` cases per section, a fixed seed (`SEED`), no failure files: a case
//! that fails is reproduced by the seed and kept as a named test below.

use std::fmt::Debug;
use std::path::Path;

use miro_rl_core::config::{from_yaml, Validate};
use miro_rl_store::{load_config, StoreError};
use miro_testkit::damage::{self, fnv};
use proptest::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_yaml::{Mapping, Value};

/// Cases per config section (16 sections).
const CASES: u32 = 192;

/// This suite's seed for `miro_testkit::proptest_config` (fixed, no failure files; `PROPTEST_RNG_SEED`
/// and `PROPTEST_CASES` override it for a longer hunt).
const SEED: u64 = 0x6d69_726f_5f72_6c08;

#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Idx(usize),
}

/// The key path as errors spell it: `energy.learning.discount`, `voltage_map.level_min_voltage[2]`.
fn key_of(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Idx(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Every node below the root, with its path.
fn nodes(v: &Value, path: &mut Vec<Seg>, out: &mut Vec<(Vec<Seg>, Value)>) {
    match v {
        Value::Mapping(m) => {
            for (k, child) in m {
                let Some(k) = k.as_str() else { continue };
                path.push(Seg::Key(k.to_string()));
                out.push((path.clone(), child.clone()));
                nodes(child, path, out);
                path.pop();
            }
        }
        Value::Sequence(s) => {
            for (i, child) in s.iter().enumerate() {
                path.push(Seg::Idx(i));
                out.push((path.clone(), child.clone()));
                nodes(child, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Seg]) -> &'a mut Value {
    path.iter().fold(v, |v, seg| match seg {
        Seg::Key(k) => v.get_mut(k.as_str()).expect("path from nodes()"),
        Seg::Idx(i) => v.get_mut(*i).expect("path from nodes()"),
    })
}

/// What replaces a value.
fn replacement() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::from(f64::NAN)),
        Just(Value::from(f64::INFINITY)),
        Just(Value::from(f64::NEG_INFINITY)),
        Just(Value::from(1e308)),
        Just(Value::from(-1e308)),
        Just(Value::from(-1.0)),
        Just(Value::from(0.0)),
        Just(Value::from(0)),
        Just(Value::from(5e-324)),
        Just(Value::from(i64::MAX)),
        Just(Value::from(i64::MIN)),
        Just(Value::from(u64::MAX)),
        Just(Value::Null),
        Just(Value::from(true)),
        Just(Value::from("")),
        "[\\PC\u{0}\u{7}\u{202e}\n\t]{0,8}".prop_map(Value::from),
        Just(Value::Sequence(vec![])),
        Just(Value::Sequence(vec![Value::from(1), Value::from("x"), Value::Null])),
        Just(Value::Mapping(Mapping::new())),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the value at node `.0` (an index into `nodes()`).
    Replace(prop::sample::Index, Value),
    Remove(prop::sample::Index),
    /// An unknown key in the map at node `.0` (or the root when it is no map).
    AddUnknown(prop::sample::Index),
    /// Text-level: cut at, flip a bit, insert junk, duplicate a line, delete a line.
    Truncate(prop::sample::Index),
    FlipBit(prop::sample::Index, u8),
    Insert(prop::sample::Index, Vec<u8>),
    DuplicateLine(prop::sample::Index),
    DeleteLine(prop::sample::Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let idx = any::<prop::sample::Index>;
    prop_oneof![
        6 => (idx(), replacement()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        2 => idx().prop_map(Mutation::Remove),
        1 => idx().prop_map(Mutation::AddUnknown),
        1 => idx().prop_map(Mutation::Truncate),
        1 => (idx(), 0u8..8).prop_map(|(i, b)| Mutation::FlipBit(i, b)),
        1 => (idx(), prop::collection::vec(any::<u8>(), 1..6)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        1 => idx().prop_map(Mutation::DuplicateLine),
        1 => idx().prop_map(Mutation::DeleteLine),
    ]
}

/// What the test expects of a mutated document.
#[derive(Debug)]
enum Expect {
    /// Anything but a panic (text-level damage; a replacement that may be valid).
    Anything,
    /// Refused, and the error names this key (or, for a type error, the key and its section).
    RefusedNaming(String),
    /// Refused, and the message says this.
    RefusedSaying(String),
}

fn is_float(v: &Value) -> bool {
    matches!(v, Value::Number(n) if n.is_f64())
}

fn is_number(v: &Value) -> bool {
    matches!(v, Value::Number(_))
}

/// Applies `m` to the document `base` (the YAML of a valid config), giving the bytes of the file
/// and what the loader must do with them.
fn apply(base: &Value, m: &Mutation) -> (Vec<u8>, Expect) {
    let mut all = Vec::new();
    nodes(base, &mut Vec::new(), &mut all);
    let text = serde_yaml::to_string(base).unwrap();
    let mut doc = base.clone();
    match m {
        Mutation::Replace(i, new) => {
            let (path, old) = i.get(&all);
            *at(&mut doc, path) = new.clone();
            let key = key_of(path);
            let non_finite = matches!(new, Value::Number(n) if n.as_f64().is_some_and(|x| !x.is_finite()));
            let expect = if is_float(old) && non_finite {
                // A config never has a use for NaN or an infinity.
                Expect::RefusedNaming(key)
            } else if is_number(old) && !is_number(new) && !new.is_null() {
                // A number's key given a string, a bool, a list or a map: a type error.
                Expect::RefusedNaming(key)
            } else {
                Expect::Anything
            };
            (serde_yaml::to_string(&doc).unwrap().into_bytes(), expect)
        }
        Mutation::Remove(i) => {
            let (path, _) = i.get(&all);
            let (last, parent) = path.split_last().unwrap();
            let p = at(&mut doc, parent);
            match last {
                Seg::Key(k) => {
                    p.as_mapping_mut().unwrap().remove(k.as_str());
                }
                Seg::Idx(j) => {
                    p.as_sequence_mut().unwrap().remove(*j);
                }
            }
            (serde_yaml::to_string(&doc).unwrap().into_bytes(), Expect::Anything)
        }
        Mutation::AddUnknown(i) => {
            let maps: Vec<&Vec<Seg>> = all.iter().filter(|(_, v)| v.is_mapping()).map(|(p, _)| p).collect();
            let root = Vec::new();
            let path = if maps.is_empty() { &root } else { *i.get(&maps) };
            at(&mut doc, path).as_mapping_mut().unwrap().insert("zz_unknown".into(), Value::from(1));
            (serde_yaml::to_string(&doc).unwrap().into_bytes(), Expect::RefusedSaying("zz_unknown".into()))
        }
        Mutation::Truncate(i) => {
            let b = text.as_bytes();
            (b[..i.index(b.len() + 1)].to_vec(), Expect::Anything)
        }
        Mutation::FlipBit(i, bit) => (damage::flip_bit(text.into_bytes(), *i, *bit), Expect::Anything),
        Mutation::Insert(i, junk) => (damage::insert(text.into_bytes(), *i, junk), Expect::Anything),
        Mutation::DuplicateLine(i) => (damage::edit_line(&text, *i, true), Expect::Anything),
        Mutation::DeleteLine(i) => (damage::edit_line(&text, *i, false), Expect::Anything),
    }
}

/// Loads the mutated document through `load_config` and checks the outcome.
fn check<T>(dir: &Path, base: &T, m: &Mutation) -> Result<(), TestCaseError>
where
    T: DeserializeOwned + Serialize + Validate + Debug,
{
    let base = serde_yaml::to_value(base).unwrap();
    let (bytes, expect) = apply(&base, m);
    let path = dir.join("section.yaml");
    std::fs::write(&path, &bytes).unwrap();
    let before = fnv(&bytes);
    let loaded = load_config::<T>(&path);
    prop_assert_eq!(fnv(&std::fs::read(&path).unwrap()), before, "the loader changed the file");
    let text = String::from_utf8_lossy(&bytes);
    match (loaded, expect) {
        (Ok(v), Expect::Anything) => {
            prop_assert!(v.validate("").is_ok(), "accepted but invalid: {v:?}");
        }
        (Ok(v), e) => prop_assert!(false, "{m:?} accepted, expected {e:?}:\n{text}\n=> {v:?}"),
        (Err(StoreError::Config { path: p, source }), e) => {
            prop_assert_eq!(&p, &path);
            let shown = format!("{}: {source}", p.display());
            prop_assert!(!source.problem.is_empty(), "an empty problem for {m:?}");
            match e {
                Expect::Anything => {}
                // The key itself, or the list it is an element of (a pair checked as one).
                Expect::RefusedNaming(key) => prop_assert!(
                    source.key == key || key.strip_prefix(source.key.as_str()).is_some_and(|r| r.starts_with('[')),
                    "{m:?}: the error names `{}`, not `{key}`: {shown}\n{text}",
                    source.key
                ),
                Expect::RefusedSaying(what) => {
                    prop_assert!(shown.contains(&what), "{m:?}: {shown} does not say {what}\n{text}")
                }
            }
            // The same text in memory gives the same verdict.
            if let Ok(t) = std::str::from_utf8(&bytes) {
                prop_assert_eq!(from_yaml::<T>(t, "").unwrap_err(), source);
            }
        }
        (Err(StoreError::Io { .. }), _) => {
            // Not UTF-8 (a flipped bit, junk): refused as unreadable, with the path.
            prop_assert!(std::str::from_utf8(&bytes).is_err(), "{m:?}: a UTF-8 file refused as unreadable");
        }
        (Err(e), _) => prop_assert!(false, "unexpected error kind {e}"),
    }
    Ok(())
}

macro_rules! hostile {
    ($($name:ident: $ty:ty = $base:expr;)*) => {
        $(
            proptest! {
                #![proptest_config(miro_testkit::proptest_config(CASES, SEED))]
                #[test]
                fn $name(m in mutation()) {
                    let dir = tempfile::tempdir().unwrap();
                    let base: $ty = $base;
                    base.validate("").expect("the base document is valid");
                    check::<$ty>(dir.path(), &base, &m)?;
                }
            }
        )*
    };
}

fn persona() -> miro_rl_core::persona::Persona {
    serde_yaml::from_str(include_str!("../../../config/persona_alice.yaml")).unwrap()
}

fn room() -> miro_mock::room::RoomConfig {
    serde_yaml::from_str(
        "edges: [{x: 0.6, y: 0, nx: 1, ny: 0}]\n\
         walls: [{x0: -1, y0: 1, x1: 1, y1: 1}]\n\
         obstacles: [{x: 0.5, y: -0.5, radius: 0.1}]\n\
         ball: {x: 0.9, y: 0.3, vx: 0.01, vy: 0.0}\n\
         sounds: [{x: 1.0, y: 1.2, z: 0.4, kind: noise, first: 3.0, every: 5.0, duration: 0.2, level: 2500.0}]\n",
    )
    .unwrap()
}

fn engagement() -> miro_rl_core::engagement::EngagementFile {
    let mut f = miro_rl_core::engagement::EngagementFile::default();
    f.engagement.persons = vec!["alice".into(), "bob".into()];
    f
}

hostile! {
    energy_file: miro_rl_core::energy::EnergyFile = Default::default();
    engagement_file: miro_rl_core::engagement::EngagementFile = engagement();
    online_energy: miro_rl_core::energy::OnlineConfig = Default::default();
    persona_file: miro_rl_core::persona::Persona = persona();
    touch: miro_e::touch::TouchConfig = Default::default();
    battery: miro_mock::world::BatteryModel = Default::default();
    users: miro_mock::world::UserSchedule = Default::default();
    dock: miro_e::behaviour::DockConfig = Default::default();
    safety: miro_e::safety::SafetyConfig = Default::default();
    controller: miro_e::controller::ControllerConfig = Default::default();
    mock_world: miro_mock::room::RoomConfig = room();
    hearing_file: miro_hearing::HearingFile = Default::default();
    vision: miro_vision::pipeline::VisionConfig = Default::default();
    vision_ball_file: miro_vision::ball::BallFile = Default::default();
}
