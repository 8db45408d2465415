//! Hostile input, by machine: touch bitmasks and stroke decoding (any 16-bit word, as the
//! `std_msgs/UInt16` touch topics carry, at any timing, time going backwards included), the
//! percepts' and readings' checks with any numbers, and battery voltages. (The controller's own
//! proptest is `controller_props.rs`; the config sections are fuzzed through the file loader in
//! miro_rl_store's `tests/hostile_configs.rs`.)
//!
//! Whatever arrives: no panic; a refused word is an error naming its bits and leaves the decoder
//! exactly as if it had not come; a check passes only values a robot can have.
//!
//! Budget: fixed case counts per test and a fixed seed (see `config()`), no failure files.

use miro_e::limits::{check_voltage, BadVoltage, SANE_VOLTAGE, TOUCH_DEFINED_BITS};
use miro_e::percept::{
    BallPercept, Camera, CliffReading, FacePercept, JointReading, OdomReading, SonarReading, SoundPercept,
};
use miro_e::touch::{gesture, TouchConfig, TouchDecoder, TouchEvent, UndefinedBits};
use miro_rl_core::time::{RosTime, WallTime};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// A fixed seed, so CI runs the same cases every time; `PROPTEST_RNG_SEED` / `PROPTEST_CASES`
/// override it for a longer hunt. No failure persistence: a found case becomes a named test.
fn config(cases: u32) -> Config {
    let mut c = Config { cases, failure_persistence: None, ..Config::default() };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(0x6d69_726f_5f72_6c02);
    }
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()) {
        c.cases = n;
    }
    c
}

/// Touch words: mostly defined pads, sometimes undefined bits, sometimes anything.
fn word() -> impl Strategy<Value = u16> {
    prop_oneof![
        3 => Just(0u16),
        4 => 0u16..=TOUCH_DEFINED_BITS,
        2 => (4u8..14).prop_map(|b| 1u16 << b),
        1 => any::<u16>(),
        1 => (0u16..=TOUCH_DEFINED_BITS, 14u8..16).prop_map(|(w, b)| w | (1 << b)),
    ]
}

/// Mostly 50 Hz steps; sometimes a stall, a jump, or time going backwards.
fn dt() -> impl Strategy<Value = f64> {
    prop_oneof![8 => Just(0.02), 2 => 0.0..0.5f64, 1 => 0.0..30.0f64, 1 => -3.0..0.0f64]
}

#[derive(Debug, Clone, Copy)]
enum Call {
    Head(u16),
    Body(u16),
    Poll,
}

fn call() -> impl Strategy<Value = Call> {
    prop_oneof![2 => word().prop_map(Call::Head), 3 => word().prop_map(Call::Body), 1 => Just(Call::Poll)]
}

fn touch_config() -> impl Strategy<Value = TouchConfig> {
    (0.0..=1.0f64, 0u16..=TOUCH_DEFINED_BITS, 0u16..=TOUCH_DEFINED_BITS, 2u8..=5, 0.1..5.0f64).prop_map(
        |(debounce, head_mask, body_mask, stroke_min_pads, stroke_max_duration)| TouchConfig {
            debounce,
            head_mask,
            body_mask,
            stroke_min_pads,
            stroke_max_duration,
        },
    )
}

type Outcome = Result<Option<TouchEvent>, UndefinedBits>;

fn feed(d: &mut TouchDecoder, c: Call, t: f64) -> Outcome {
    let t = WallTime::from_secs(t);
    match c {
        Call::Head(w) => d.head(w, t),
        Call::Body(w) => d.body(w, t),
        Call::Poll => Ok(d.poll(t)),
    }
}

proptest! {
    #![proptest_config(config(600))]

    #[test]
    fn touch_words_of_any_kind_at_any_time(
        cfg in prop_oneof![Just(TouchConfig::default()), touch_config()],
        seq in prop::collection::vec((dt(), call()), 1..300),
    ) {
        let mut d = TouchDecoder::new(cfg.clone());
        // The twin sees only the words the decoder accepted: a refused word must change nothing.
        let mut twin = TouchDecoder::new(cfg.clone());
        let mut t = 0.0;
        let (mut head_prev, mut body_prev) = (0u16, 0u16);
        let (mut head_edges, mut body_contacts, mut head_pats, mut body_events) = (0, 0, 0, 0);
        for (step, c) in seq {
            t += step;
            let r = feed(&mut d, c, t);
            match (c, r) {
                (Call::Head(w) | Call::Body(w), Err(e)) => {
                    prop_assert_eq!(e, UndefinedBits(w));
                    prop_assert!(w & !TOUCH_DEFINED_BITS != 0, "{:#06x} refused", w);
                    prop_assert!(e.to_string().contains(&format!("{:#06x}", w & !TOUCH_DEFINED_BITS)), "{}", e);
                    continue;
                }
                (_, Err(e)) => prop_assert!(false, "poll failed: {}", e),
                (_, Ok(ev)) => {
                    if let Call::Head(w) | Call::Body(w) = c {
                        prop_assert!(w & !TOUCH_DEFINED_BITS == 0, "{:#06x} accepted", w);
                    }
                    prop_assert_eq!(feed(&mut twin, c, t), Ok(ev), "a refused word changed the decoder");
                    match ev {
                        Some(TouchEvent::HeadPat) => {
                            prop_assert!(matches!(c, Call::Head(_)));
                            head_pats += 1;
                        }
                        Some(_) => {
                            prop_assert!(!matches!(c, Call::Head(_)));
                            body_events += 1;
                        }
                        None => {}
                    }
                }
            }
            match c {
                Call::Head(w) => {
                    let w = w & cfg.head_mask;
                    head_edges += usize::from(head_prev == 0 && w != 0);
                    head_prev = w;
                }
                Call::Body(w) => {
                    let w = w & cfg.body_mask;
                    body_contacts += usize::from(body_prev == 0 && w != 0);
                    body_prev = w;
                }
                Call::Poll => {}
            }
        }
        // One event per contact at most, however the words and times come.
        prop_assert!(head_pats <= head_edges, "{} head pats from {} contacts", head_pats, head_edges);
        prop_assert!(body_events <= body_contacts, "{} body events from {} contacts", body_events, body_contacts);
    }

    #[test]
    fn a_stroke_is_an_end_signal_whatever_garbage_comes_between(
        line in prop_oneof![Just((4u8, 8u8)), Just((9, 13))],
        backwards in any::<bool>(),
        seconds in 0.3..2.0f64,
        garbage in prop::collection::vec((any::<prop::sample::Index>(), 0u16..=TOUCH_DEFINED_BITS, 14u8..16), 0..10),
        t0 in -1e6..1e6f64,
    ) {
        let (lo, hi) = line;
        let (from, to) = if backwards { (hi, lo) } else { (lo, hi) };
        let frames = gesture::stroke(from, to, seconds, 50.0);
        let mut words: Vec<(u16, bool)> = frames.iter().map(|&w| (w, true)).collect();
        for (i, w, b) in garbage {
            let j = i.index(words.len() + 1);
            words.insert(j, (w | (1 << b), false));
        }
        let mut d = TouchDecoder::new(TouchConfig::default());
        let mut events = Vec::new();
        let mut t = t0;
        for (w, defined) in words.into_iter().chain(std::iter::repeat_n((0, true), 25)) {
            let r = d.body(w, WallTime::from_secs(t));
            prop_assert_eq!(r.is_ok(), defined);
            events.extend(r.ok().flatten());
            if defined {
                t += 0.02;
            }
        }
        prop_assert_eq!(events, vec![TouchEvent::EndSignal]);
    }
}

/// Numbers of every sort.
fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -4.0..4.0f64,
        1 => prop::num::f64::ANY,
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e300), Just(-0.0), Just(f64::MIN_POSITIVE)],
    ]
}

fn camera() -> impl Strategy<Value = Camera> {
    prop_oneof![Just(Camera::Left), Just(Camera::Right)]
}

const PI: f64 = std::f64::consts::PI;

fn within(v: f64, lo: f64, hi: f64) -> bool {
    v.is_finite() && (lo..=hi).contains(&v)
}

proptest! {
    #![proptest_config(config(2000))]

    #[test]
    fn percept_checks_pass_only_values_a_robot_can_have(
        c in camera(), a in num(), b in num(), r in prop::option::of(num()), s in num(), t in num(),
        id in "\\PC{0,8}", x in num(), y in num(),
    ) {
        let ts = RosTime::from_secs(t);
        let ball = BallPercept { camera: c, bearing: a, elevation: b, range_m: r, t: ts };
        prop_assert_eq!(
            ball.check().is_ok(),
            within(a, -PI, PI) && within(b, -PI, PI) && r.is_none_or(|r| within(r, 0.0, 100.0)) && t.is_finite()
        );
        let face = FacePercept { camera: c, bearing: a, elevation: b, size: s, id, t: ts };
        prop_assert_eq!(face.check().is_ok(), within(a, -PI, PI) && within(b, -PI, PI) && within(s, 0.0, 1.0) && t.is_finite());
        let sound = SoundPercept { azimuth: a, confidence: s, t: ts };
        prop_assert_eq!(sound.check().is_ok(), within(a, -PI - 1e-9, PI + 1e-9) && within(s, 0.0, 1.0) && t.is_finite());
        let odom = OdomReading { x, y, theta: a, t: ts };
        prop_assert_eq!(odom.check().is_ok(), within(x, -1e6, 1e6) && within(y, -1e6, 1e6) && a.is_finite() && t.is_finite());
        let joints = JointReading { lift: a, yaw: b, pitch: s, t: ts };
        prop_assert_eq!(joints.check().is_ok(), [a, b, s].iter().all(|v| within(*v, -PI, PI)) && t.is_finite());
        let cliff = CliffReading { left: a as f32, right: b as f32, t: ts };
        prop_assert_eq!(
            cliff.check().is_ok(),
            within(f64::from(a as f32), 0.0, 1.05) && within(f64::from(b as f32), 0.0, 1.05) && t.is_finite()
        );
        let sonar = SonarReading { range: a as f32, t: ts };
        let range = f64::from(a as f32);
        prop_assert_eq!(sonar.check().is_ok(), !range.is_nan() && range >= 0.0 && t.is_finite());
        if sonar.check().is_ok() {
            prop_assert!(sonar.obstacle().is_none_or(|o| o > 0.0 && o <= 1.0));
        }
        for e in [ball.check().err(), sound.check().err(), odom.check().err(), cliff.check().err(), sonar.check().err()]
            .into_iter()
            .flatten()
        {
            prop_assert!(!e.to_string().is_empty());
        }
    }

    #[test]
    fn battery_voltages(v in num(), raw in any::<f32>()) {
        for v in [v, f64::from(raw)] {
            match check_voltage(v) {
                Ok(x) => prop_assert!(x == v && within(v, SANE_VOLTAGE.0, SANE_VOLTAGE.1)),
                Err(BadVoltage::NotFinite) => prop_assert!(!v.is_finite()),
                Err(BadVoltage::OutOfRange(x)) => prop_assert!(x == v && v.is_finite() && !within(v, SANE_VOLTAGE.0, SANE_VOLTAGE.1)),
            }
        }
    }
}
