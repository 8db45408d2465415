//! `EnergyNode`: stamp order, staleness, decision stamps, sim time.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;
use crate::energy::{train, EnergyAction, EnergyConfig, OnlineConfig, LEVELS};

const WINDOW: f64 = 0.1;

fn node(now: f64, learn_online: bool) -> EnergyNode {
    let table = train(&EnergyConfig::default(), &mut Xoshiro256PlusPlus::seed_from_u64(0)).table;
    let cfg = OnlineConfig { learn_online, online_epsilon: 0.0, voltage_smoothing: 1.0, voltage_hysteresis: 0.0 };
    let online = OnlineEnergy::new(table, EnergyConfig::default(), cfg, 200);
    let thresholds = Thresholds(vec![(Feed::Battery, Some(5.0)), (Feed::MotionState, None)]);
    EnergyNode::new(online, WINDOW, &thresholds, RosTime::from_secs(now)).expect("valid thresholds")
}

fn t(s: f64) -> RosTime {
    RosTime::from_secs(s)
}

fn decisions(events: &[EnergyEvent]) -> Vec<(EnergyAction, bool, f64)> {
    events
        .iter()
        .filter_map(|e| match e {
            EnergyEvent::Decision { decision, stale, at, .. } => Some((decision.action, *stale, at.secs())),
            _ => None,
        })
        .collect()
}

/// A trial's inputs: the mode and readings falling from full to flat, a second apart.
fn trial() -> Vec<(f64, EnergyInput)> {
    let mut inputs = vec![(100.0, EnergyInput::Mode(Mode::Playing))];
    for (k, v) in [5.3, 5.1, 4.9, 4.7, 4.5, 4.3, 4.1, 4.3, 4.5].iter().enumerate() {
        inputs.push((100.0 + k as f64, EnergyInput::Volts(*v)));
    }
    inputs.push((104.0, EnergyInput::Mode(Mode::Charging))); // stamped like a reading
    inputs
}

fn run(order: &[(f64, EnergyInput)]) -> (Vec<EnergyEvent>, Vec<u64>) {
    let mut n = node(99.0, true);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    for (s, input) in order {
        n.push(t(*s), *input);
    }
    n.advance(t(120.0), &mut rng, &mut out);
    let q = n.online().table();
    let table = (0..2 * LEVELS).flat_map(|s| (0..2).map(move |a| (s, a))).map(|(s, a)| q.get(s, a).to_bits()).collect();
    (out, table)
}

#[test]
fn the_same_stamps_give_the_same_decisions_whatever_the_arrival_order() {
    let inputs = trial();
    let reference = run(&inputs);
    assert!(!decisions(&reference.0).is_empty(), "the trial decides something");
    let mut reversed = inputs.clone();
    reversed.reverse();
    let mut interleaved = inputs.clone();
    interleaved.rotate_left(3);
    for order in [reversed, interleaved] {
        assert_eq!(run(&order), reference);
    }
}

#[test]
fn a_decision_is_stamped_with_its_input_plus_the_window_and_waits_for_it() {
    let mut n = node(10.0, false);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    n.push(t(10.0), EnergyInput::Mode(Mode::Playing));
    n.push(t(10.5), EnergyInput::Volts(5.3));
    let due = |n: &EnergyNode| n.deadline().expect("an input waits").secs();
    assert!((10.0 + WINDOW..10.0 + WINDOW + 0.01).contains(&due(&n)));
    n.advance(t(10.55), &mut rng, &mut out); // the reading is not yet past its window
    assert!(decisions(&out).is_empty(), "{out:?}");
    assert!((10.5 + WINDOW..10.5 + WINDOW + 0.01).contains(&due(&n)));
    n.advance(t(10.7), &mut rng, &mut out);
    assert_eq!(decisions(&out), vec![(EnergyAction::Play, false, 10.5 + WINDOW)]);
    assert!(out.contains(&EnergyEvent::Status));
}

#[test]
fn stale_battery_data_keeps_the_decision_marked_stale_until_readings_come_back() {
    let mut n = node(10.0, false);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    n.push(t(10.0), EnergyInput::Mode(Mode::Playing));
    n.push(t(10.0), EnergyInput::Volts(5.3));
    n.advance(t(11.0), &mut rng, &mut out);
    out.clear();
    // No reading for more than 5 s: stale, said once, the decision re-sent as stale.
    let due = n.deadline().expect("a freshness deadline").secs();
    assert!((15.0 + WINDOW..15.0 + WINDOW + 0.01).contains(&due), "{due}");
    n.advance(t(16.0), &mut rng, &mut out);
    let d = decisions(&out);
    assert_eq!(d.len(), 1, "{out:?}");
    assert_eq!((d[0].0, d[0].1), (EnergyAction::Play, true));
    assert!((d[0].2 - (15.0 + WINDOW)).abs() < 0.01, "{d:?}");
    assert!(out
        .iter()
        .any(|e| matches!(e, EnergyEvent::Log { warn: true, text } if text.contains("battery data stale"))));
    assert!(n.online().is_stale());
    out.clear();
    n.push(t(17.0), EnergyInput::Volts(5.3));
    n.advance(t(18.0), &mut rng, &mut out);
    assert_eq!(decisions(&out), vec![(EnergyAction::Play, false, 17.0 + WINDOW)]);
    assert!(!n.online().is_stale());
}

#[test]
fn under_sim_time_nothing_is_taken_before_the_clock_starts() {
    let mut n = node(0.0, false);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    n.push(t(50.0), EnergyInput::Volts(5.3));
    n.advance(t(0.0), &mut rng, &mut out);
    assert!(out.is_empty(), "{out:?}");
    // The clock starts at 50: staleness counts from there, not from 0.
    n.advance(t(50.0 + 2.0 * WINDOW), &mut rng, &mut out);
    assert_eq!(decisions(&out).len(), 1, "{out:?}");
    assert!(!out.iter().any(|e| matches!(e, EnergyEvent::Log { warn: true, text } if text.contains("battery"))));
}

#[test]
fn flush_takes_what_is_still_waiting() {
    let mut n = node(10.0, false);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut out = vec![];
    n.push(t(10.0), EnergyInput::Volts(5.3));
    n.flush(&mut rng, &mut out);
    assert_eq!(decisions(&out).len(), 1);
    let mut again = vec![];
    n.flush(&mut rng, &mut again);
    assert!(decisions(&again).is_empty(), "taken once: {again:?}");
}

#[test]
fn age_text_reads_well() {
    assert_eq!(age_text(None), "since the start");
    assert_eq!(age_text(Some(2.46)), "for 2.5 s");
}
