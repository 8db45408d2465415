//! Respond to sound, and percepts placed where the robot was when they were taken.

use super::rig::*;

#[test]
fn the_robot_ends_facing_a_sound_from_all_around() {
    for deg in (0..12).map(|i| -180.0 + 30.0 * f64::from(i)).chain([179.0, -179.0, 5.0]) {
        let mut rig = Rig::new(ControllerConfig::default(), Pose { x: 0.3, y: -0.2, theta: 0.4 });
        let a = rig.sim.pose.theta + deg * DEG;
        let (sx, sy) = (rig.sim.pose.x + 1.5 * a.cos(), rig.sim.pose.y + 1.5 * a.sin());
        rig.set(Behaviour::RespondToSound);
        rig.run(0.3, |_, _| {});
        assert_eq!(rig.ctl.activity(), Activity::Listening);
        assert_eq!(rig.last.unwrap().cosmetic[4], 0.8, "ears up");
        let c = rig.last.unwrap();
        assert_eq!((c.linear, c.angular, c.joints[2]), (0.0, 0.0, 0.0), "nothing heard: holds still");
        let s = rig.sim.sound_from(sx, sy, rig.stamp());
        rig.handle(Input::Sound(s));
        assert_eq!(rig.ctl.activity(), Activity::OrientingToSound);
        assert_eq!(rig.ctl.motion(), MotionState::RespondingToSound);
        rig.run(5.0, |_, _| {});
        let (b, _) = rig.sim.bearing_to(sx, sy);
        assert!(b.abs() < 10.0 * DEG, "sound at {deg} deg: facing {} deg off", b / DEG);
        assert_eq!(rig.outcomes().len(), 1, "{:?}", rig.outcomes());
        assert_eq!(rig.outcomes()[0].1, success(Behaviour::RespondToSound, Success::FacedSound));
        assert_eq!(rig.ctl.activity(), Activity::FacingSound);
        assert_eq!(rig.last.unwrap().angular, 0.0, "holds");
    }
}

#[test]
fn a_new_sound_turns_the_robot_again_and_a_faint_one_does_not() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.set(Behaviour::RespondToSound);
    let s = rig.sim.sound_from(0.0, 2.0, rig.stamp());
    rig.handle(Input::Sound(s));
    rig.run(4.0, |_, _| {});
    assert!(rig.sim.bearing_to(0.0, 2.0).0.abs() < 10.0 * DEG);
    let mut faint = rig.sim.sound_from(2.0, -2.0, rig.stamp());
    faint.confidence = 0.1;
    rig.handle(Input::Sound(faint));
    rig.run(3.0, |_, _| {});
    assert!(rig.sim.bearing_to(0.0, 2.0).0.abs() < 10.0 * DEG, "a faint sound is ignored");
    // A new sound while the head is still turned from the last one: azimuth is head-relative.
    rig.sim.joints[2] = 0.4;
    rig.handle(Input::Joints(rig.sim.joint_reading(rig.stamp())));
    let s = rig.sim.sound_from(-2.0, -1.0, rig.stamp());
    rig.handle(Input::Sound(s));
    rig.run(5.0, |_, _| {});
    assert!(rig.sim.bearing_to(-2.0, -1.0).0.abs() < 10.0 * DEG, "{}", rig.sim.bearing_to(-2.0, -1.0).0 / DEG);
    let faced =
        rig.outcomes().iter().filter(|o| o.1 == success(Behaviour::RespondToSound, Success::FacedSound)).count();
    assert_eq!(faced, 2);
}

#[test]
fn late_percepts_are_placed_where_the_robot_was_when_they_were_taken() {
    // The hearing node reports a sound 0.25 s after it happened, while the robot is still
    // turning fast towards an earlier one: its head-relative azimuth is turned into a world
    // direction with the pose and head yaw at the sound's stamp, not the ones at arrival.
    let mut errors = vec![];
    for offset in [0.0, 1000.0] {
        let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
        rig.latency = 0.25;
        rig.stamp_offset = offset;
        // Odometry and joints carry the same stamps as the percepts (one clock) unless offset.
        rig.set(Behaviour::RespondToSound);
        rig.run(0.2, |_, _| {});
        rig.sound(0.0, 2.0);
        rig.run(0.45, |_, _| {});
        assert!(rig.sim.angular > 1.0, "turning fast when the second sound happens");
        rig.sound(2.0, -1.2);
        rig.run(5.0, |_, _| {});
        errors.push(rig.sim.bearing_to(2.0, -1.2).0.abs());
    }
    println!(
        "facing error with stamps matched: {:.1} deg; on another clock: {:.1} deg",
        errors[0] / DEG,
        errors[1] / DEG
    );
    assert!(errors[0] < 5.0 * DEG, "{} deg", errors[0] / DEG);
    assert!(errors[1] > 2.0 * errors[0] + 5.0 * DEG, "the test shows what the compensation does: {errors:?}");
}
