//! Track ball and detect face: centring, following, searching, losing and finding again.

use super::rig::*;

#[test]
fn the_ball_ends_centred_at_the_set_distance_wherever_it_starts() {
    // Ahead, to the sides, and behind (out of both cameras' view at the start: found by the
    // search turning the body).
    for deg in [0.0, 20.0, -35.0, 70.0, -100.0, 150.0, 180.0] {
        for dist in [0.5, 1.2] {
            let a: f64 = deg * DEG;
            let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
            rig.sim.ball = Some(Mover::at(0.1 + dist * a.cos(), dist * a.sin()));
            rig.set(Behaviour::TrackBall);
            rig.run(25.0, |_, _| {});
            let (b, r) = rig.ball_bearing_range();
            assert!(b.abs() < 3.0 * DEG, "ball at {deg} deg {dist} m: bearing {} deg at the end", b / DEG);
            assert!((r - 0.2).abs() < 0.05, "ball at {deg} deg {dist} m: {r} m at the end");
            assert!((rig.sim.joints[2] - b).abs() < 3.0 * DEG, "head on the ball: yaw {}", rig.sim.joints[2] / DEG);
            assert!(rig
                .outcomes()
                .contains(&(rig.outcomes()[0].0, success(Behaviour::TrackBall, Success::BallReached))));
            assert_eq!(rig.ctl.activity(), Activity::TrackingBall);
            assert_eq!(rig.ctl.motion(), MotionState::TrackingBall);
            let c = rig.last.unwrap();
            assert!(c.linear.abs() < 0.02 && c.angular.abs() < 0.1, "settled: {c:?}");
        }
    }
}

#[test]
fn the_motion_state_is_tracking_ball_only_while_a_ball_is_tracked() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.sim.ball = Some(Mover::at(-1.0, 0.3)); // behind: not seen at first
    rig.set(Behaviour::TrackBall);
    rig.run(0.5, |_, _| {});
    assert_eq!(rig.ctl.motion(), MotionState::Inactive);
    assert_eq!(rig.ctl.activity(), Activity::SearchingBall);
    rig.run(15.0, |_, _| {});
    let acts = rig.activities();
    assert_eq!(acts[0].1, Activity::SearchingBall);
    let first_tracking = acts.iter().find(|a| a.1 == Activity::TrackingBall).expect("found");
    assert_eq!(first_tracking.2, MotionState::TrackingBall);
    // The first tracking report comes from the first ball percept.
    assert!(rig.outcomes().iter().all(|o| o.0 >= first_tracking.0));
}

#[test]
fn a_moving_ball_is_followed() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.sim.ball = Some(Mover::at(0.8, 0.0));
    rig.set(Behaviour::TrackBall);
    rig.run(8.0, |_, _| {});
    // The ball rolls away and to the left at 0.12 m/s for 10 s, then stops.
    rig.sim.ball = Some(Mover { vx: 0.06, vy: 0.1, ..rig.sim.ball.unwrap() });
    let mut worst: f64 = 0.0;
    rig.run(10.0, |r, _| worst = worst.max(r.ball_bearing_range().0.abs()));
    rig.sim.ball.as_mut().unwrap().vx = 0.0;
    rig.sim.ball.as_mut().unwrap().vy = 0.0;
    rig.run(8.0, |_, _| {});
    assert!(worst < 10.0 * DEG, "worst bearing while following {} deg", worst / DEG);
    let (b, r) = rig.ball_bearing_range();
    assert!(b.abs() < 3.0 * DEG && (r - 0.2).abs() < 0.05, "{} deg {r} m", b / DEG);
    let reached = rig.outcomes().iter().filter(|o| o.1 == success(Behaviour::TrackBall, Success::BallReached)).count();
    assert!(reached >= 2, "reached, followed, reached again: {:?}", rig.outcomes());
    assert_eq!(rig.ctl.activity(), Activity::TrackingBall);
}

#[test]
fn a_lost_ball_leads_to_a_search_then_a_reported_loss() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.sim.ball = Some(Mover::at(0.9, 0.3));
    rig.set(Behaviour::TrackBall);
    rig.run(6.0, |_, _| {});
    assert_eq!(rig.ctl.activity(), Activity::TrackingBall);
    rig.sim.ball = None;
    let lost_at = rig.t;
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    let theta0 = rig.sim.pose.theta;
    let mut turned: f64 = 0.0;
    rig.run(12.0, |r, _| {
        ymin = ymin.min(r.sim.joints[2]);
        ymax = ymax.max(r.sim.joints[2]);
        turned = turned.max(wrap(r.sim.pose.theta - theta0).abs());
    });
    assert!(ymax - ymin > 0.8, "the head scans: yaw {ymin}..{ymax}");
    assert!(turned > 1.0, "the body turns in place: {turned} rad");
    let cfg = ControllerConfig::default();
    let outs = rig.outcomes();
    let (t, o) = *outs.last().unwrap();
    assert_eq!(o, failure(Behaviour::TrackBall, Failure::BallLost));
    let expected = lost_at + cfg.ball.lost_after + cfg.ball.report_lost_after;
    assert!((t - expected).abs() < 0.1, "reported at {t}, expected {expected}");
    assert_eq!(rig.ctl.activity(), Activity::SearchingBall);
    assert_eq!(rig.ctl.motion(), MotionState::Inactive);
    // It does not stall: still searching, the body still turning.
    assert!(rig.last.unwrap().angular.abs() > 0.5);
}

#[test]
fn a_lost_ball_is_found_again_on_the_side_it_went() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.sim.ball = Some(Mover::at(0.9, 0.0));
    rig.set(Behaviour::TrackBall);
    rig.run(6.0, |_, _| {});
    // Kicked off to the left, out of sight behind the robot's left shoulder.
    rig.sim.ball = Some(Mover::at(-0.3, 0.7));
    rig.run(12.0, |_, _| {});
    let (b, r) = rig.ball_bearing_range();
    assert!(b.abs() < 3.0 * DEG && (r - 0.2).abs() < 0.05, "{} deg {r} m", b / DEG);
    assert!(!rig.outcomes().iter().any(|o| matches!(o.1.result, OutcomeResult::Failure(_))), "{:?}", rig.outcomes());
}

#[test]
fn a_face_stays_centred_while_the_person_walks_sideways() {
    for vy in [0.3, -0.5] {
        let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
        rig.sim.face = Some(Mover::at(1.5, 0.6));
        rig.set(Behaviour::DetectFace);
        rig.run(4.0, |_, _| {});
        assert_eq!(rig.ctl.activity(), Activity::HoldingFace);
        assert!(rig.outcomes().contains(&(rig.outcomes()[0].0, success(Behaviour::DetectFace, Success::FaceHeld))));
        let c = rig.last.unwrap();
        assert!(c.joints[1] < 20.0 * DEG && c.joints[3] < 0.0, "head up at face height: {:?}", c.joints);
        rig.sim.face.as_mut().unwrap().vy = vy;
        let theta0 = rig.sim.pose.theta;
        let (mut worst, mut blinks, mut was_closed): (f64, u32, bool) = (0.0, 0, false);
        rig.run(8.0, |r, c| {
            let f = r.sim.face.unwrap();
            let off = wrap(r.sim.bearing_to(f.x, f.y).0 - r.sim.joints[2]);
            worst = worst.max(off.abs());
            let closed = c.cosmetic[2] > 0.9;
            blinks += u32::from(closed && !was_closed);
            was_closed = closed;
        });
        assert!(worst < 4.0 * DEG, "walking at {vy} m/s: the face was {} deg off the head's axis", worst / DEG);
        assert!(wrap(rig.sim.pose.theta - theta0).abs() > 0.5, "the body turned when the head's yaw ran out");
        assert!((1..=3).contains(&blinks), "{blinks} blinks in 8 s");
        assert_eq!(rig.ctl.motion(), MotionState::DetectingFace);
    }
}

#[test]
fn a_lost_face_leads_to_a_scan_then_a_reported_loss_and_is_found_again() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.set(Behaviour::DetectFace);
    rig.run(3.0, |_, _| {});
    assert_eq!(rig.ctl.activity(), Activity::ScanningForFace);
    assert_eq!(rig.ctl.motion(), MotionState::Inactive);
    rig.sim.face = Some(Mover::at(1.0, -0.5));
    rig.run(5.0, |_, _| {});
    assert_eq!(rig.ctl.activity(), Activity::HoldingFace);
    rig.sim.face = None;
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    rig.run(7.0, |r, _| {
        ymin = ymin.min(r.sim.joints[2]);
        ymax = ymax.max(r.sim.joints[2]);
    });
    assert!(ymax - ymin > 0.8, "scans: {ymin}..{ymax}");
    assert_eq!(rig.outcomes().last().unwrap().1, failure(Behaviour::DetectFace, Failure::FaceLost));
    assert_eq!(rig.ctl.activity(), Activity::ScanningForFace);
    let p = rig.sim.pose;
    rig.sim.face = Some(Mover::at(p.x + 1.2 * (p.theta + 0.3).cos(), p.y + 1.2 * (p.theta + 0.3).sin()));
    rig.run(6.0, |_, _| {});
    assert_eq!(rig.ctl.activity(), Activity::HoldingFace);
}

#[test]
fn never_seeing_a_ball_or_face_is_reported_after_searching() {
    for (b, f) in [(Behaviour::TrackBall, Failure::BallNotFound), (Behaviour::DetectFace, Failure::FaceNotFound)] {
        let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
        rig.set(b);
        rig.run(10.0, |_, _| {});
        assert_eq!(rig.outcomes().iter().map(|o| o.1).collect::<Vec<_>>(), vec![failure(b, f)]);
        assert!(rig.sim.pose.theta.abs() > 0.5, "{b:?} turned to look round");
    }
}
