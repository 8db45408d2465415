//! `OnlineEnergy` while its battery data is stale: the decision in force stays, nothing is learned.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;
use crate::qtable::QTable;

fn learner() -> OnlineEnergy {
    let online =
        OnlineConfig { learn_online: true, online_epsilon: 0.0, voltage_smoothing: 1.0, voltage_hysteresis: 0.0 };
    OnlineEnergy::new(QTable::new(2 * LEVELS, 2), EnergyConfig::default(), online, 0)
}

#[test]
fn stale_battery_data_keeps_the_decision_and_learns_nothing() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut o = learner();
    o.reading(4.5, &mut rng).unwrap();
    assert!(o.set_stale(true, &mut rng).is_none());
    assert!(o.is_stale() && o.set_stale(true, &mut rng).is_none());
    let before = o.decision().copied();
    // A mode change while stale is recorded, not acted on.
    assert!(o.set_mode(Mode::Charging, &mut rng).is_none());
    assert_eq!(o.decision().copied(), before);
    assert_eq!(o.status().mode, Mode::Charging);
    // Coming back re-decides for the new mode, learning nothing from the step across the gap.
    let s = o.set_stale(false, &mut rng).expect("the mode changed while stale");
    assert_eq!((s.decision.mode, s.decision.level), (Mode::Charging, 2));
    assert_eq!(o.updates(), 0);
    assert!(!o.is_stale());
    // Learning goes on from the fresh data (the stay at the dock below charge_until is a rule's,
    // not learned; the play step after it is).
    o.reading(5.3, &mut rng).unwrap();
    assert_eq!(o.updates(), 0);
    o.set_mode(Mode::Playing, &mut rng).unwrap();
    o.reading(4.5, &mut rng).unwrap();
    assert_eq!(o.updates(), 1);
}

#[test]
fn the_step_under_way_is_forgotten_across_a_gap() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut o = learner();
    o.reading(4.5, &mut rng).unwrap();
    o.set_stale(true, &mut rng);
    assert!(o.set_stale(false, &mut rng).is_none(), "same mode: the next reading decides");
    o.reading(4.3, &mut rng).unwrap();
    assert_eq!(o.updates(), 0, "no update from playing/2 across the gap");
    assert_eq!(o.table().get(state_index(Mode::Playing, 2), 0), 0.0);
    o.reading(4.5, &mut rng).unwrap();
    assert_eq!(o.updates(), 1);
}

#[test]
fn stale_before_any_reading_decides_nothing() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut o = learner();
    o.set_stale(true, &mut rng);
    o.set_mode(Mode::Charging, &mut rng);
    assert!(o.set_stale(false, &mut rng).is_none());
    assert!(o.decision().is_none());
}
