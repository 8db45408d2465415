//! Property tests: what a hostile or broken master may send, and any order of observations, never
//! panic the supervisor, and its XML-RPC values survive the trip through `dxr`.

use std::collections::BTreeMap;

use miro_rl_core::time::WallTime;
use miro_supervise::xmlrpc::{decode_response, encode_call, Value};
use miro_supervise::{Event, Observation, Params, Registration, Watch};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = Value> {
    let text = "[a-zA-Z0-9 <>&'\"/_.:-]{0,12}";
    let leaf = prop_oneof![
        any::<i32>().prop_map(Value::Int),
        any::<bool>().prop_map(Value::Bool),
        text.prop_map(Value::String),
        (-1e300..1e300f64).prop_map(Value::Double),
        proptest::collection::vec(any::<u8>(), 0..8).prop_map(Value::Base64),
        Just(Value::Nil),
    ];
    leaf.prop_recursive(4, 32, 4, move |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            proptest::collection::btree_map("[a-z_]{1,6}", inner, 0..4).prop_map(Value::Struct),
        ]
    })
}

/// A call's params as the body of a response (they parse alike).
fn as_response(call: &str) -> String {
    let start = call.find("<params>").unwrap();
    let end = call.rfind("</params>").unwrap() + "</params>".len();
    format!("<methodResponse>{}</methodResponse>", &call[start..end])
}

fn observation() -> impl Strategy<Value = Observation> {
    let node = prop_oneof![
        Just(Registration::Absent),
        (0..3u8).prop_map(|i| Registration::Ours(format!("http://w:{i}/"))),
        Just(Registration::Other("http://other:1/".into())),
    ];
    let params = proptest::option::of((0..3i32).prop_map(|r| Params {
        private: Some(Value::Struct([("rate".to_string(), Value::Int(r))].into())),
        globals: BTreeMap::new(),
    }));
    prop_oneof![
        1 => Just(Observation::Unreachable),
        4 => (1..4i32, node, params).prop_map(|(pid, node, params)| Observation::Master { pid, node, params }),
    ]
}

proptest! {
    #![proptest_config(miro_testkit::proptest_config(256, 0x5e9e_0013))]

    #[test]
    fn any_answer_decodes_or_is_an_error(body in ".{0,200}") {
        let _ = decode_response(&body);
    }

    #[test]
    fn any_broken_response_decodes_or_is_an_error(v in value(), cut in 0usize..2000) {
        let body = as_response(&encode_call("m", &[v]).unwrap());
        let cut = body.char_indices().map(|(i, _)| i).nth(cut).unwrap_or(body.len());
        let _ = decode_response(&body[..cut]);
    }

    #[test]
    fn values_survive_the_trip(v in value()) {
        let body = as_response(&encode_call("m", std::slice::from_ref(&v)).unwrap());
        prop_assert_eq!(decode_response(&body).unwrap(), v);
    }

    #[test]
    fn the_watch_takes_any_sequence(steps in proptest::collection::vec((observation(), 0.0..3.0f64, any::<bool>()), 1..60)) {
        let mut w = Watch::new();
        let mut t = 0.0;
        let mut spawns = 0;
        // A restart asked for and not yet carried out (the worker is not spawned again yet).
        let mut restarting = false;
        for (obs, dt, spawn_now) in steps {
            t += dt;
            let mut ev = vec![];
            w.handle(obs, WallTime::from_secs(t), &mut ev);
            let restarts = ev.iter().filter(|e| matches!(e, Event::Restart { .. })).count();
            prop_assert!(restarts <= 1, "{:?}", ev);
            prop_assert!(!(restarting && restarts > 0), "a second restart before the first was done: {:?}", ev);
            spawns += ev.iter().filter(|e| matches!(e, Event::Spawn { .. })).count();
            prop_assert!(spawns <= 1, "spawned twice: {:?}", ev);
            if let Some(at) = w.deadline() {
                prop_assert!(at.secs() - t <= w.max_backoff, "deadline {} at {}", at, t);
            }
            // The supervisor starts the worker at once; a restart here is sometimes carried
            // out a step late (the watch must ignore what it sees meanwhile).
            if ev.iter().any(|e| matches!(e, Event::Spawn { .. })) {
                w.spawned();
            }
            if restarting || restarts > 0 {
                if restarts == 0 || spawn_now {
                    w.spawned();
                    restarting = false;
                } else {
                    restarting = true;
                }
            }
        }
    }
}
