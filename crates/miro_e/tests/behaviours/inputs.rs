//! Bad percepts change nothing; every behaviour shows its colour; frames stay in limits.

use super::rig::*;

#[test]
fn bad_percepts_are_refused_and_change_nothing() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.set(Behaviour::TrackBall);
    rig.run(1.0, |_, _| {});
    let before = rig.ctl.activity();
    let mut bad = rig.sim.sound_from(0.0, 1.0, rig.stamp());
    bad.azimuth = f64::NAN;
    rig.handle(Input::Sound(bad));
    rig.handle(Input::Ball(miro_e::percept::BallPercept {
        camera: miro_e::percept::Camera::Left,
        bearing: 0.0,
        elevation: 0.0,
        range_m: Some(f64::INFINITY),
        t: rig.stamp(),
    }));
    let rejected = rig.events.iter().filter(|e| matches!(e.1, Event::Rejected(_))).count();
    assert_eq!(rejected, 2);
    assert_eq!(rig.ctl.activity(), before);
}

#[test]
fn every_behaviour_shows_its_colour_and_frames_stay_in_limits() {
    use miro_e::limits::{JOINT_MAX, JOINT_MIN, MAX_ANGULAR, MAX_LINEAR};
    for b in Behaviour::ALL {
        let mut rig = Rig::new(ControllerConfig::default(), Pose { x: 0.5, y: 0.5, theta: 1.0 });
        rig.sim.ball = Some(Mover::at(1.0, 1.0));
        rig.sim.face = Some(Mover::at(1.5, 0.5));
        rig.set(b);
        rig.run(5.0, |_, c| {
            assert!(c.linear.abs() <= MAX_LINEAR && c.angular.abs() <= MAX_ANGULAR);
            for j in 0..4 {
                assert!(c.joints[j] >= JOINT_MIN[j] && c.joints[j] <= JOINT_MAX[j]);
            }
            assert!(c.cosmetic.iter().all(|x| (0.0..=1.0).contains(x)));
            assert_eq!(Behaviour::from_illum(&c.illum), Some(b));
        });
    }
}
