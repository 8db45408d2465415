//! Whatever arrives, in whatever order, with whatever numbers: the controller never panics and
//! every frame it returns is inside MiRo-E's limits.

use miro_e::behaviour::Behaviour;
use miro_e::controller::{Activity, Controller, ControllerConfig, Event, Input};
use miro_e::limits::{JOINT_MAX, JOINT_MIN, MAX_ANGULAR, MAX_LINEAR};
use miro_e::percept::{
    BallPercept, Camera, CliffReading, FacePercept, JointReading, OdomReading, SonarReading, SoundPercept,
};
use miro_rl_core::time::{RosTime, WallTime};
use proptest::prelude::*;

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -4.0..4.0f64,
        1 => prop::num::f64::ANY,
        1 => Just(0.0),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e300)],
    ]
}

fn camera() -> impl Strategy<Value = Camera> {
    prop_oneof![Just(Camera::Left), Just(Camera::Right)]
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        (0..Behaviour::ALL.len()).prop_map(|i| Input::SetBehaviour(Behaviour::ALL[i])),
        (camera(), num(), num(), prop::option::of(num()), num()).prop_map(
            |(camera, bearing, elevation, range_m, t)| Input::Ball(BallPercept {
                camera,
                bearing,
                elevation,
                range_m,
                t: RosTime::from_secs(t)
            })
        ),
        (camera(), num(), num(), num(), "[a-z]{0,3}", num()).prop_map(|(camera, bearing, elevation, size, id, t)| {
            Input::Face(FacePercept { camera, bearing, elevation, size, id, t: RosTime::from_secs(t) })
        }),
        (num(), num(), num()).prop_map(|(azimuth, confidence, t)| Input::Sound(SoundPercept {
            azimuth,
            confidence,
            t: RosTime::from_secs(t)
        })),
        (num(), num(), num(), num()).prop_map(|(x, y, theta, t)| Input::Odom(OdomReading {
            x,
            y,
            theta,
            t: RosTime::from_secs(t)
        })),
        (num(), num(), num(), num()).prop_map(|(lift, yaw, pitch, t)| Input::Joints(JointReading {
            lift,
            yaw,
            pitch,
            t: RosTime::from_secs(t)
        })),
        (num(), num(), num()).prop_map(|(l, r, t)| Input::Cliff(CliffReading {
            left: l as f32,
            right: r as f32,
            t: RosTime::from_secs(t)
        })),
        (num(), num())
            .prop_map(|(range, t)| Input::Sonar(SonarReading { range: range as f32, t: RosTime::from_secs(t) })),
        any::<bool>().prop_map(Input::Master),
        Just(Input::Tick),
    ]
}

/// Mostly forward time steps; now and then a jump back, a long gap or a NaN-free odd value.
fn step() -> impl Strategy<Value = f64> {
    prop_oneof![8 => 0.0..0.1f64, 1 => -1.0..0.0f64, 1 => 0.0..30.0f64]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn every_frame_is_within_limits_and_nothing_panics(seq in prop::collection::vec((step(), input(), any::<bool>()), 1..200)) {
        let mut ctl = Controller::new(ControllerConfig::default()).unwrap();
        let mut now = WallTime::from_secs(0.0);
        let mut events = Vec::<Event>::new();
        for (dt, inp, frame) in seq {
            now += dt;
            ctl.handle(inp, now, &mut events);
            if let Some(d) = ctl.deadline() {
                prop_assert!(!d.secs().is_nan());
            }
            if frame {
                let c = ctl.control(now);
                prop_assert!(c.linear.abs() <= MAX_LINEAR && c.angular.abs() <= MAX_ANGULAR, "{c:?}");
                for j in 0..4 {
                    prop_assert!(c.joints[j] >= JOINT_MIN[j] && c.joints[j] <= JOINT_MAX[j], "{c:?}");
                }
                prop_assert!(c.cosmetic.iter().all(|x| (0.0..=1.0).contains(x)), "{c:?}");
                prop_assert!(c.linear.is_finite() && c.angular.is_finite());
                prop_assert_eq!(Behaviour::from_illum(&c.illum), Some(ctl.behaviour()));
            }
        }
        for e in &events {
            if let Event::Activity { activity, motion, .. } = e {
                prop_assert_eq!(activity.motion(), *motion);
            }
        }
    }
}

#[test]
fn deadline_says_when_the_next_change_is_due() {
    let cfg = ControllerConfig::default();
    let mut ctl = Controller::new(cfg.clone()).unwrap();
    let mut ev = vec![];
    let w = WallTime::from_secs;
    let r = RosTime::from_secs;
    ctl.handle(Input::SetBehaviour(Behaviour::TrackBall), w(0.0), &mut ev);
    // No stream has ever arrived: nothing goes stale later; the search reports at its end.
    assert_eq!(ctl.deadline(), Some(w(cfg.ball.report_lost_after)));
    let ball = BallPercept { camera: Camera::Left, bearing: -0.47, elevation: 0.0, range_m: Some(0.6), t: r(1.0) };
    ctl.handle(Input::Ball(ball), w(1.0), &mut ev);
    assert_eq!(ctl.activity(), Activity::TrackingBall);
    assert_eq!(ctl.deadline(), Some(w(1.0 + cfg.ball.lost_after)));
    ctl.handle(Input::Tick, w(1.0 + cfg.ball.lost_after - 1e-6), &mut ev);
    assert_eq!(ctl.activity(), Activity::TrackingBall);
    let lost = 1.0 + cfg.ball.lost_after + 1e-6;
    ctl.handle(Input::Tick, w(lost), &mut ev);
    assert_eq!(ctl.activity(), Activity::SearchingBall);
    assert_eq!(ctl.deadline(), Some(w(lost + cfg.ball.report_lost_after)));
    // A reading makes its stream's stale time the earliest deadline.
    ctl.handle(Input::Sonar(SonarReading { range: 0.5, t: r(2.5) }), w(2.5), &mut ev);
    assert_eq!(ctl.deadline(), Some(w(2.5 + cfg.safety.stale_after)));
}

#[test]
fn config_errors_name_the_key() {
    use miro_rl_core::config::{from_yaml, Validate};
    assert!(ControllerConfig::default().validate("controller").is_ok());
    let e = from_yaml::<ControllerConfig>("ball:\n  approach_distance: -1\n", "controller").unwrap_err();
    assert_eq!(e.key, "controller.ball.approach_distance");
    let e = from_yaml::<ControllerConfig>("safety:\n  sonar_stop: 0.2\n  sonar_slow: 0.1\n", "controller").unwrap_err();
    assert_eq!(e.key, "controller.safety.sonar_slow");
    let e = from_yaml::<ControllerConfig>("avoid:\n  block_range: 0.05\n", "controller").unwrap_err();
    assert_eq!(e.key, "controller.avoid.block_range");
    let e = from_yaml::<ControllerConfig>("face:\n  blinking: 1\n", "controller").unwrap_err();
    assert!(e.to_string().contains("blinking"), "{e}");
    let c = from_yaml::<ControllerConfig>("head:\n  max_turn: 1.0\ndock: {x: 1.0, y: 2.0}\n", "controller").unwrap();
    assert_eq!(c.head.max_turn, 1.0);
    assert_eq!(c.dock.radius, 0.12);
    assert!(Controller::new(ControllerConfig {
        head: miro_e::controller::HeadConfig { scan_period: 0.0, ..Default::default() },
        ..Default::default()
    })
    .is_err());
}

#[test]
fn labels_are_snake_case_and_match_serde() {
    use miro_e::controller::{Failure, Success};
    use strum::IntoEnumIterator;
    for a in Activity::iter() {
        assert_eq!(serde_yaml::to_string(&a).unwrap().trim(), a.label());
    }
    for s in Success::iter() {
        let l: &'static str = s.into();
        assert_eq!(serde_yaml::to_string(&s).unwrap().trim(), l);
    }
    for f in Failure::iter() {
        let l: &'static str = f.into();
        assert_eq!(serde_yaml::to_string(&f).unwrap().trim(), l);
    }
    assert_eq!(Activity::TrackingBall.label(), "tracking_ball");
    assert_eq!(Activity::AvoidingObstacle.label(), "avoiding_obstacle");
}
