//! Gallery files: a valid gallery with one thing changed, cut short, bit-flipped, or garbage.

use miro_rl_core::engagement::GUEST;
use miro_testkit::proptest_config;
use miro_vision::face::{DummyEncoder, Embedding, FaceEncoder};
use miro_vision::gallery::Gallery;
use proptest::prelude::*;
use serde_yaml::Value;

use super::SEED;

fn gallery() -> Gallery {
    let mut g = Gallery::new(&DummyEncoder::default().model());
    g.enroll("alice", vec![Embedding(vec![0.9, 0.1, 0.1]), Embedding(vec![0.85, 0.12, 0.1])]).unwrap();
    g.enroll("bob", vec![Embedding(vec![0.1, 0.9, 0.1])]).unwrap();
    g.enroll("carol-2.b_x", vec![Embedding(vec![0.1, 0.1, 1e-7])]).unwrap();
    g
}

/// Every node below the root, with its path (keys as strings, sequence indices as numbers).
fn nodes(v: &Value, path: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    let children: Vec<(Value, &Value)> = match v {
        Value::Mapping(m) => m.iter().map(|(k, c)| (k.clone(), c)).collect(),
        Value::Sequence(s) => s.iter().enumerate().map(|(i, c)| (Value::from(i), c)).collect(),
        _ => return,
    };
    for (k, c) in children {
        path.push(k);
        out.push(path.clone());
        nodes(c, path, out);
        path.pop();
    }
}

fn at<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match k {
        Value::Number(n) => v.get_mut(n.as_u64().unwrap() as usize).unwrap(),
        k => v.get_mut(k).unwrap(),
    })
}

#[derive(Debug, Clone)]
enum Damage {
    Replace(prop::sample::Index, Value),
    Remove(prop::sample::Index),
    /// A person's key renamed (to any string).
    RenamePerson(prop::sample::Index, String),
    Truncate(prop::sample::Index),
    FlipBit(prop::sample::Index, u8),
    DuplicateLine(prop::sample::Index),
    DeleteLine(prop::sample::Index),
}

fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::from(f64::NAN)),
        Just(Value::from(f64::INFINITY)),
        Just(Value::from(1e39)),
        Just(Value::from(-1.0)),
        Just(Value::from(0)),
        Just(Value::from(u64::MAX)),
        Just(Value::Null),
        Just(Value::from("miro_rl/gallery")),
        "\\PC{0,6}".prop_map(Value::from),
        Just(Value::Sequence(vec![])),
        Just(Value::Sequence(vec![Value::from(0.5); 4])),
        Just(Value::Mapping(Default::default())),
    ]
}

fn damage() -> impl Strategy<Value = Damage> {
    let idx = any::<prop::sample::Index>;
    prop_oneof![
        4 => (idx(), value()).prop_map(|(i, v)| Damage::Replace(i, v)),
        2 => idx().prop_map(Damage::Remove),
        2 => (idx(), prop_oneof!["[a-z]{1,5}", "\\PC{0,8}", Just(GUEST.to_string()), Just(String::new())]).prop_map(|(i, s)| Damage::RenamePerson(i, s)),
        1 => idx().prop_map(Damage::Truncate),
        2 => (idx(), 0u8..8).prop_map(|(i, b)| Damage::FlipBit(i, b)),
        1 => idx().prop_map(Damage::DuplicateLine),
        1 => idx().prop_map(Damage::DeleteLine),
    ]
}

/// The damaged file's bytes.
fn damaged(g: &Gallery, d: &Damage) -> Vec<u8> {
    let text = g.to_yaml();
    let mut doc: Value = serde_yaml::from_str(&text).unwrap();
    let mut all = Vec::new();
    nodes(&doc, &mut Vec::new(), &mut all);
    let lines: Vec<&str> = text.lines().collect();
    match d {
        Damage::Replace(i, v) => {
            let path: &Vec<Value> = i.get(&all);
            *at(&mut doc, path) = v.clone();
            serde_yaml::to_string(&doc).unwrap().into_bytes()
        }
        Damage::Remove(i) => {
            let path: &Vec<Value> = i.get(&all);
            let (last, parent) = path.split_last().unwrap();
            match at(&mut doc, parent) {
                Value::Mapping(m) => {
                    m.remove(last);
                }
                Value::Sequence(s) => {
                    s.remove(last.as_u64().unwrap() as usize);
                }
                _ => unreachable!(),
            }
            serde_yaml::to_string(&doc).unwrap().into_bytes()
        }
        Damage::RenamePerson(i, name) => {
            let persons = doc.get_mut("persons").unwrap().as_mapping_mut().unwrap();
            let keys: Vec<Value> = persons.keys().cloned().collect();
            let k = i.get(&keys).clone();
            let v = persons.remove(&k).unwrap();
            persons.insert(Value::from(name.as_str()), v);
            serde_yaml::to_string(&doc).unwrap().into_bytes()
        }
        Damage::Truncate(i) => text.as_bytes()[..i.index(text.len() + 1)].to_vec(),
        Damage::FlipBit(i, b) => {
            let mut bytes = text.into_bytes();
            let j = i.index(bytes.len());
            bytes[j] ^= 1 << b;
            bytes
        }
        Damage::DuplicateLine(i) | Damage::DeleteLine(i) => {
            let mut ls: Vec<&str> = lines.clone();
            let j = i.index(ls.len());
            if matches!(d, Damage::DuplicateLine(_)) {
                ls.insert(j, lines[j]);
            } else {
                ls.remove(j);
            }
            (ls.join("\n") + "\n").into_bytes()
        }
    }
}

proptest! {
    #![proptest_config(proptest_config(1500, SEED))]

    #[test]
    fn a_damaged_gallery_loads_whole_or_not_at_all(d in damage()) {
        let good = gallery();
        let bytes = damaged(&good, &d);
        let Ok(text) = std::str::from_utf8(&bytes) else { return Ok(()) };
        match Gallery::from_yaml(text) {
            Ok(g) => {
                // Whatever changed, no person and no embedding did (the checksum), and what
                // loaded is valid and saves to itself.
                prop_assert_eq!(&g.persons, &good.persons, "{:?} gave other persons:\n{}", d, text);
                prop_assert!(g.validate().is_ok());
                let again = Gallery::from_yaml(&g.to_yaml());
                prop_assert_eq!(again.as_ref(), Ok(&g));
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn garbage_is_never_a_gallery(text in "\\PC{0,400}") {
        prop_assert!(Gallery::from_yaml(&text).is_err());
    }
}
