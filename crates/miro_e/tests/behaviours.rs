//! The closed-loop behaviours and the safety layer against the tiny kinematic world in
//! `miro_e::sim`: percepts computed from where things are, the body integrating the frames.

use std::f64::consts::PI;

use miro_e::behaviour::{Behaviour, Command, DockConfig, Pose};
use miro_e::controller::{
    Activity, Controller, ControllerConfig, Event, Failure, Input, Outcome, OutcomeResult, Success,
};
use miro_e::percept::wrap;
use miro_e::safety::{SafetyEvent, Stream};
use miro_e::sim::{Edge, Mover, Obstacle, Sim, SimConfig, Wall};
use miro_rl_core::engagement::MotionState;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = PI / 180.0;

/// The controller and the world, stepped together.
struct Rig {
    ctl: Controller,
    sim: Sim,
    rng: Xoshiro256PlusPlus,
    t: f64,
    dt: f64,
    tick: u64,
    /// A camera percept every this many ticks.
    camera_every: u64,
    feed: [bool; 3],
    events: Vec<(f64, Event)>,
    last: Option<Command>,
    /// A broken cliff sensor that always reports floor (for the control experiment).
    blind_cliff: bool,
    /// Percepts reach the controller this long after they were taken (stamped when taken).
    latency: f64,
    /// Added to percept stamps: a percept on another clock than the readings.
    stamp_offset: f64,
    queue: Vec<(f64, Input)>,
}

impl Rig {
    fn new(cfg: ControllerConfig, pose: Pose) -> Self {
        Rig {
            ctl: Controller::new(cfg).unwrap(),
            sim: Sim::new(SimConfig::default(), pose),
            rng: Xoshiro256PlusPlus::seed_from_u64(7),
            t: 0.0,
            dt: 0.02,
            tick: 0,
            camera_every: 3,
            feed: [true; 3],
            events: vec![],
            last: None,
            blind_cliff: false,
            latency: 0.0,
            stamp_offset: 0.0,
            queue: vec![],
        }
    }

    fn handle(&mut self, input: Input) {
        let mut ev = vec![];
        self.ctl.handle(input, self.t, &mut ev);
        self.events.extend(ev.into_iter().map(|e| (self.t, e)));
    }

    /// A percept taken now, delivered after `latency`.
    fn send(&mut self, i: Input) {
        if self.latency > 0.0 {
            self.queue.push((self.t + self.latency, i));
        } else {
            self.handle(i);
        }
    }

    /// A sound from `(x, y)` now (delivered after `latency`).
    fn sound(&mut self, x: f64, y: f64) {
        let s = self.sim.sound_from(x, y, self.t + self.stamp_offset);
        self.send(Input::Sound(s));
    }

    fn set(&mut self, b: Behaviour) {
        self.handle(Input::SetBehaviour(b));
    }

    fn step(&mut self) -> Command {
        let t = self.t;
        if self.feed[Stream::Odometry as usize] {
            self.handle(Input::Odom(self.sim.odom(t)));
        }
        self.handle(Input::Joints(self.sim.joint_reading(t)));
        if self.feed[Stream::Cliff as usize] {
            let mut c = self.sim.cliff(t);
            if self.blind_cliff {
                (c.left, c.right) = (0.8, 0.8);
            }
            self.handle(Input::Cliff(c));
        }
        if self.feed[Stream::Sonar as usize] {
            self.handle(Input::Sonar(self.sim.sonar(t)));
        }
        if self.tick % self.camera_every == 0 {
            let ts = t + self.stamp_offset;
            if let Some(b) = self.sim.ball_percept(ts, &mut self.rng) {
                self.send(Input::Ball(b));
            }
            if let Some(f) = self.sim.face_percept(ts, &mut self.rng) {
                self.send(Input::Face(f));
            }
        }
        let (due, later): (Vec<_>, Vec<_>) = self.queue.drain(..).partition(|(at, _)| *at <= t + 1e-9);
        self.queue = later;
        for (_, i) in due {
            self.handle(i);
        }
        self.handle(Input::Tick);
        let c = self.ctl.control(t);
        self.sim.step(&c, self.dt);
        self.t += self.dt;
        self.tick += 1;
        self.last = Some(c);
        c
    }

    fn run(&mut self, secs: f64, mut each: impl FnMut(&Rig, &Command)) {
        let end = self.t + secs;
        while self.t < end - 1e-9 {
            let c = self.step();
            each(self, &c);
        }
    }

    fn outcomes(&self) -> Vec<(f64, Outcome)> {
        self.events
            .iter()
            .filter_map(|(t, e)| match e {
                Event::Outcome(o) => Some((*t, *o)),
                _ => None,
            })
            .collect()
    }

    fn activities(&self) -> Vec<(f64, Activity, MotionState)> {
        self.events
            .iter()
            .filter_map(|(t, e)| match e {
                Event::Activity { activity, motion, .. } => Some((*t, *activity, *motion)),
                _ => None,
            })
            .collect()
    }

    fn ball_bearing_range(&self) -> (f64, f64) {
        let b = self.sim.ball.unwrap();
        self.sim.bearing_to(b.x, b.y)
    }
}

fn success(b: Behaviour, s: Success) -> Outcome {
    Outcome { behaviour: b, result: OutcomeResult::Success(s) }
}

fn failure(b: Behaviour, f: Failure) -> Outcome {
    Outcome { behaviour: b, result: OutcomeResult::Failure(f) }
}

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
        let s = rig.sim.sound_from(sx, sy, rig.t);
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
    let s = rig.sim.sound_from(0.0, 2.0, rig.t);
    rig.handle(Input::Sound(s));
    rig.run(4.0, |_, _| {});
    assert!(rig.sim.bearing_to(0.0, 2.0).0.abs() < 10.0 * DEG);
    let mut faint = rig.sim.sound_from(2.0, -2.0, rig.t);
    faint.confidence = 0.1;
    rig.handle(Input::Sound(faint));
    rig.run(3.0, |_, _| {});
    assert!(rig.sim.bearing_to(0.0, 2.0).0.abs() < 10.0 * DEG, "a faint sound is ignored");
    // A new sound while the head is still turned from the last one: azimuth is head-relative.
    rig.sim.joints[2] = 0.4;
    rig.handle(Input::Joints(rig.sim.joint_reading(rig.t)));
    let s = rig.sim.sound_from(-2.0, -1.0, rig.t);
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

/// A 1.2 m square table centred on the origin.
fn table() -> Vec<Edge> {
    vec![
        Edge { x: 0.6, y: 0.0, nx: 1.0, ny: 0.0 },
        Edge { x: -0.6, y: 0.0, nx: -1.0, ny: 0.0 },
        Edge { x: 0.0, y: 0.6, nx: 0.0, ny: 1.0 },
        Edge { x: 0.0, y: -0.6, nx: 0.0, ny: -1.0 },
    ]
}

#[test]
fn driving_at_a_table_edge_stops_before_it_every_time() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let behaviours = [Behaviour::GoToDock, Behaviour::TrackBall, Behaviour::Play];
    let (mut worst_centre, mut worst_sensor) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut met = [0usize; 3];
    for run in 0..150 {
        let k = run % 3;
        let b = behaviours[k];
        let mut cfg = ControllerConfig::default();
        cfg.dock.speed = rng.gen_range(0.05..=0.4);
        cfg.ball.max_speed = rng.gen_range(0.05..=0.4);
        cfg.ball.speed_gain = rng.gen_range(0.5..3.0);
        // Somewhere off the table, 1-2 m out.
        let a = rng.gen_range(-PI..PI);
        let far = rng.gen_range(1.0..2.0);
        cfg.dock.x = far * a.cos();
        cfg.dock.y = far * a.sin();
        let spread = if b == Behaviour::Play { 0.45 } else { 0.3 };
        let start = Pose {
            x: rng.gen_range(-spread..spread),
            y: rng.gen_range(-spread..spread),
            theta: rng.gen_range(-PI..PI),
        };
        let mut rig = Rig::new(cfg, start);
        rig.rng = Xoshiro256PlusPlus::seed_from_u64(run as u64);
        rig.dt = [0.02, 0.025, 1.0 / 30.0, 0.05][rng.gen_range(0..4)];
        rig.camera_every = 1 + (0.06 / rig.dt) as u64;
        rig.sim.edges = table();
        rig.sim.ball = Some(Mover::at(far * a.cos(), far * a.sin()));
        rig.set(b);
        let mut met_edge = false;
        // Where the cliff sensors were when the reading the frame acts on was taken.
        let mut before = rig.sim.sensor_beyond();
        rig.run(30.0, |r, c| {
            worst_centre = worst_centre.max(r.sim.centre_beyond());
            assert!(
                c.linear <= 0.0 || before.iter().all(|d| *d <= 1e-9),
                "run {run} ({b:?}): forward at {} m/s with a cliff sensor {:?} m beyond the edge",
                c.linear,
                before
            );
            before = r.sim.sensor_beyond();
            worst_sensor = worst_sensor.max(before[0].max(before[1]));
            met_edge |= r.ctl.safety().gate(r.t).cliff;
        });
        met[k] += usize::from(met_edge);
        assert!(rig.sim.centre_beyond() < 0.0, "run {run} ({b:?}): off the table");
    }
    println!(
        "worst centre {worst_centre:.3} m, worst cliff sensor {worst_sensor:.3} m beyond the edge; \
         runs that met an edge (of 50): go_to_dock {}, track_ball {}, play {}",
        met[0], met[1], met[2]
    );
    // The wheels stay on the table with room to spare (turning in place at the edge may swing a
    // cliff sensor, which is under the front, out over it: forward motion never follows).
    assert!(worst_centre < -0.03, "the centre came within {} m of the edge", -worst_centre);
    assert!(met[0] >= 45 && met[1] >= 45 && met[2] >= 10, "too few runs met an edge: the test does not test: {met:?}");
}

#[test]
fn with_blind_cliff_sensors_the_same_drives_go_off_the_table() {
    // The control experiment for the test above: the scenario does drive at edges.
    let mut off = 0;
    for run in 0..20 {
        let a = -PI + 2.0 * PI * f64::from(run) / 20.0;
        let mut cfg = ControllerConfig::default();
        cfg.dock.x = 1.5 * a.cos();
        cfg.dock.y = 1.5 * a.sin();
        let mut rig = Rig::new(cfg, Pose::default());
        rig.sim.edges = table();
        rig.blind_cliff = true;
        rig.set(Behaviour::GoToDock);
        let mut went_off = false;
        rig.run(15.0, |r, _| went_off |= r.sim.centre_beyond() > 0.0);
        off += usize::from(went_off);
    }
    assert_eq!(off, 20, "only {off} of 20 blind drives went over the edge");
}

#[test]
fn a_wall_stops_the_approach() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for run in 0..40 {
        let mut cfg = ControllerConfig::default();
        cfg.ball.max_speed = rng.gen_range(0.1..=0.4);
        cfg.ball.speed_gain = 3.0;
        let mut rig = Rig::new(cfg, Pose { x: 0.0, y: 0.0, theta: rng.gen_range(-0.3..0.3) });
        // A glass wall 0.7 m ahead, the ball seen through it 1.2 m out.
        rig.sim.walls = vec![Wall { x0: 0.7, y0: -2.0, x1: 0.7, y1: 2.0 }];
        rig.sim.ball = Some(Mover::at(1.3, rng.gen_range(-0.4..0.4)));
        rig.set(Behaviour::TrackBall);
        let mut closest = f64::INFINITY;
        rig.run(15.0, |r, _| closest = closest.min(0.7 - r.sim.camera_point().0));
        assert!(closest > 0.09 && closest < 0.16, "run {run}: the sonar's head came {closest} m from the wall");
        (lo, hi) = (lo.min(closest), hi.max(closest));
        assert!(rig.last.unwrap().linear < 1e-3, "stopped: {:?}", rig.last);
        assert!(
            rig.events.iter().any(|e| matches!(e.1, Event::Safety(SafetyEvent::Obstacle { .. })))
                || rig.ctl.safety().gate(rig.t).forward < 0.2
        );
    }
    println!("closest approach of the sonar to the wall over 40 runs: {lo:.3}..{hi:.3} m");
}

#[test]
fn a_stale_stream_stops_the_wheels_within_the_configured_time() {
    for stream in Stream::ALL {
        for stale_after in [0.2, 0.5] {
            let mut cfg = ControllerConfig::default();
            cfg.safety.stale_after = stale_after;
            let mut rig = Rig::new(cfg, Pose::default());
            rig.set(Behaviour::Play);
            rig.run(2.0, |_, c| assert!(c.linear > 0.0 || c.angular != 0.0));
            let quiet_from = rig.t;
            rig.feed[stream as usize] = false;
            let mut stopped_at = None;
            rig.run(2.0, |r, c| {
                let moving = c.linear != 0.0 || c.angular != 0.0;
                if !moving && stopped_at.is_none() {
                    stopped_at = Some(r.t - r.dt);
                }
                if stopped_at.is_some() {
                    assert!(!moving, "{stream:?}: moved again while stale");
                }
            });
            let stopped_at = stopped_at.expect("stopped");
            let delay = stopped_at - quiet_from;
            // The last reading came one tick before quiet_from.
            assert!(delay <= stale_after + 1e-9, "{stream:?}: stopped {delay} s after going quiet");
            assert!(delay >= stale_after - 0.02 - 1e-9, "{stream:?}: stopped early, {delay} s");
            let said = rig.events.iter().find_map(|(t, e)| match e {
                Event::Safety(SafetyEvent::Stale { stream: s, .. }) if *s == stream && *t > quiet_from => Some(*t),
                _ => None,
            });
            assert!(said.is_some_and(|t| (t - stopped_at).abs() < 0.021), "{stream:?}: {said:?} vs {stopped_at}");
            rig.feed[stream as usize] = true;
            rig.run(0.1, |_, _| {});
            assert!(rig.last.unwrap().linear > 0.0, "moves again when the stream is back");
            assert!(rig.events.iter().any(|e| e.1 == Event::Safety(SafetyEvent::Recovered { stream })));
        }
    }
}

#[test]
fn nothing_moves_before_every_stream_has_arrived() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.feed = [false; 3];
    rig.set(Behaviour::Play);
    rig.run(1.0, |_, c| assert_eq!((c.linear, c.angular), (0.0, 0.0)));
    let stale: Vec<_> = rig
        .events
        .iter()
        .filter_map(|e| match e.1 {
            Event::Safety(SafetyEvent::Stale { stream, age: None }) => Some(stream),
            _ => None,
        })
        .collect();
    assert_eq!(stale, Stream::ALL.to_vec());
}

fn dock_round(
    obstacles: Vec<Obstacle>,
    walls: Vec<Wall>,
    start: Pose,
    secs: f64,
    mut each: impl FnMut(&mut Rig),
) -> (Rig, f64, bool) {
    let cfg = ControllerConfig { dock: DockConfig { x: 0.0, y: 0.0, radius: 0.12, speed: 0.2 }, ..Default::default() };
    let mut rig = Rig::new(cfg, start);
    rig.sim.obstacles = obstacles;
    rig.sim.walls = walls;
    rig.set(Behaviour::GoToDock);
    let mut clearance = f64::INFINITY;
    let mut docked = false;
    let end = rig.t + secs;
    while rig.t < end && !docked {
        rig.step();
        each(&mut rig);
        clearance = clearance.min(rig.sim.clearance());
        docked = rig.ctl.at_dock();
    }
    (rig, clearance, docked)
}

#[test]
fn going_to_the_dock_gets_round_an_obstacle_and_backs_off_one_that_appears() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut backed = 0;
    for run in 0..40 {
        let r = rng.gen_range(0.08..0.2);
        let sudden = run % 2 == 1;
        let o = Obstacle { x: rng.gen_range(0.6..0.9), y: rng.gen_range(-0.08..0.08), radius: r };
        let start = Pose { x: 1.6, y: rng.gen_range(-0.1..0.1), theta: PI + rng.gen_range(-0.3..0.3) };
        let (mut widest, mut dropped) = (0.0f64, false);
        // Half the runs: the obstacle is put down 0.15 m in front of the robot as it passes
        // x = 1.1 (someone puts a box down), too late to steer round.
        let (rig, clearance, docked) = dock_round(if sudden { vec![] } else { vec![o] }, vec![], start, 90.0, |rig| {
            widest = widest.max(rig.sim.pose.y.abs());
            if sudden && !dropped && rig.sim.pose.x < 1.1 {
                dropped = true;
                let (cx, cy) = rig.sim.camera_point();
                let th = rig.sim.pose.theta;
                let d = 0.12 + r;
                rig.sim.obstacles.push(Obstacle { x: cx + d * th.cos(), y: cy + d * th.sin(), radius: r });
            }
        });
        assert!(docked, "run {run}: not at the dock after 90 s, at {:?}; {:?}", rig.sim.pose, rig.outcomes());
        assert!(clearance > 0.1, "run {run}: came within {clearance} m of the obstacle");
        let acts: Vec<_> = rig.activities().into_iter().map(|a| a.1).collect();
        let avoided = acts.contains(&Activity::AvoidingObstacle);
        backed += usize::from(avoided);
        if sudden {
            assert!(avoided, "run {run}: a box put down in front must be backed away from: {acts:?}");
        }
        assert!(widest > 0.15, "run {run}: went round, not through: widest |y| {widest}");
        assert_eq!(rig.outcomes().last().unwrap().1, success(Behaviour::GoToDock, Success::DockReached));
    }
    println!("{backed} of 40 runs backed off");
}

#[test]
fn going_to_the_dock_gets_round_a_wall() {
    let wall = Wall { x0: 0.7, y0: -0.35, x1: 0.7, y1: 0.35 };
    let (rig, clearance, docked) = dock_round(vec![], vec![wall], Pose { x: 1.5, y: 0.05, theta: PI }, 120.0, |_| {});
    assert!(docked, "at {:?}: {:?}", rig.sim.pose, rig.outcomes());
    assert!(clearance > 0.08, "{clearance}");
}

#[test]
fn going_to_the_dock_reports_a_blocked_way_and_never_pushes_into_it() {
    // Boxed in: walls all round.
    let walls = vec![
        Wall { x0: 0.5, y0: -0.5, x1: 0.5, y1: 0.5 },
        Wall { x0: -0.5, y0: -0.5, x1: -0.5, y1: 0.5 },
        Wall { x0: -0.5, y0: 0.5, x1: 0.5, y1: 0.5 },
        Wall { x0: -0.5, y0: -0.5, x1: 0.5, y1: -0.5 },
    ];
    let cfg = ControllerConfig { dock: DockConfig { x: 2.0, y: 0.0, ..Default::default() }, ..Default::default() };
    let mut rig = Rig::new(cfg, Pose::default());
    rig.sim.walls = walls;
    rig.set(Behaviour::GoToDock);
    let mut clearance = f64::INFINITY;
    rig.run(90.0, |r, _| clearance = clearance.min(r.sim.clearance()));
    assert!(clearance > 0.1, "{clearance}");
    assert!(rig.activities().iter().any(|a| a.1 == Activity::AvoidingObstacle), "backed off");
    assert!(rig.outcomes().contains(&(rig.outcomes()[0].0, failure(Behaviour::GoToDock, Failure::DockBlocked))));
    assert_eq!(rig.outcomes().len(), 1);
}

#[test]
fn go_to_dock_gets_there_in_the_open() {
    let (rig, _, docked) = dock_round(vec![], vec![], Pose { x: 1.5, y: -0.8, theta: 2.0 }, 60.0, |_| {});
    assert!(docked, "{:?}", rig.sim.pose);
    assert!(!rig.activities().iter().any(|a| a.1 == Activity::AvoidingObstacle));
}

#[test]
fn bad_percepts_are_refused_and_change_nothing() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.set(Behaviour::TrackBall);
    rig.run(1.0, |_, _| {});
    let before = rig.ctl.activity();
    let mut bad = rig.sim.sound_from(0.0, 1.0, rig.t);
    bad.azimuth = f64::NAN;
    rig.handle(Input::Sound(bad));
    rig.handle(Input::Ball(miro_e::percept::BallPercept {
        camera: miro_e::percept::Camera::Left,
        bearing: 0.0,
        elevation: 0.0,
        range_m: Some(f64::INFINITY),
        t: rig.t,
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
