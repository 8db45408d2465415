//! The closed-loop behaviours, sans-IO: percepts and sensor readings in, control frames and
//! events out.
//!
//! The caller (the bridge, the mock, a test) feeds [`Input`]s with the time they arrived
//! ([`Controller::handle`], which also runs the behaviours' state machines), asks for a frame on
//! its control tick ([`Controller::control`]), and calls `handle(Input::Tick, ..)` no later than
//! [`Controller::deadline`]. Every frame passes through [`Safety::apply`] last.
//!
//! Two clocks, as two types: `now` is the caller's wall clock ([`WallTime`]: arrival, timeouts,
//! staleness, holds), and a percept's or reading's stamp is robot time
//! ([`miro_rl_core::time::RosTime`]), used only to place percepts against the odometry and joint
//! readings taken at the same moment.
//!
//! Targets are kept in the odometry ("world") frame: a ball, face or sound direction seen
//! while the robot turns stays where it was, and the head and body turn towards it from
//! wherever they are. Without odometry the world frame is the body frame (and the safety layer
//! keeps the wheels still anyway).
//!
//! The motion state published to the learners ([`Activity::motion`]) is what the robot is
//! actually doing: `tracking_ball` only while a ball percept is fresh, `responding_to_sound`
//! while turning to or facing a heard sound, `detecting_face` only while a face is held;
//! searching, scanning, listening, play and the dock are `inactive`.
//!
//! Layout, by concern: this file holds the controller's state and its dispatcher (`handle`,
//! `deadline`, which behaviour's loop runs); [`config`] its configuration; [`events`] what goes in
//! and out; `placement` the percepts' intake and their placement in time against the odometry
//! and joint history; `seek` (track ball, detect face), `sound` and `dock` each behaviour's
//! closed loop; `frame` the frame each behaviour sends, through safety last.

pub mod config;
mod dock;
pub mod events;
mod frame;
mod placement;
mod seek;
mod sound;

use std::collections::VecDeque;

use miro_rl_core::config::{ConfigError, Validate};
use miro_rl_core::engagement::MotionState;
use miro_rl_core::time::{Clocked, WallTime};

use crate::behaviour::{Behaviour, Command, Pose};
use crate::limits::JOINT_DEFAULT;
use crate::percept::{wrap, JointReading, OdomReading};
use crate::safety::Safety;

pub use config::{AvoidConfig, BallConfig, ControllerConfig, FaceConfig, HeadConfig, SoundConfig};
use dock::DockPhase;
pub use events::{Activity, Event, Failure, Input, Outcome, OutcomeResult, Success};
use placement::{remember, HISTORY};

/// One frame for MiRo-E's control topics, inside the limits.
pub type ControlFrame = Command;

const DEG: f64 = std::f64::consts::PI / 180.0;
const YAW: usize = 2;

/// A target in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Point { x: f64, y: f64 },
    Direction(f64),
}

#[derive(Debug, Clone, PartialEq)]
struct Seen {
    target: Target,
    /// Arrival time.
    at: WallTime,
    id: String,
    size: f64,
}

/// The state of the behaviour under way (reset when one starts).
#[derive(Debug, Clone, PartialEq)]
struct Run {
    since: WallTime,
    /// Whether the target (ball or face) is in sight, as last advanced.
    in_sight: bool,
    ever_seen: bool,
    /// When the current scan or search began.
    search_since: WallTime,
    /// The side (+1 left, -1 right) the target was last seen on.
    side: f64,
    settled_since: Option<WallTime>,
    succeeded: bool,
    failed: bool,
    dock: DockPhase,
    retries: u32,
    blocks_on_side: u32,
    avoid_side: f64,
    /// Obstacle and cliff points seen on the way to the dock (odometry frame).
    obstacles: Vec<(f64, f64)>,
}

impl Run {
    fn new(now: WallTime) -> Self {
        Run {
            since: now,
            in_sight: false,
            ever_seen: false,
            search_since: now,
            side: 1.0,
            settled_since: None,
            succeeded: false,
            failed: false,
            dock: DockPhase::Drive,
            retries: 0,
            blocks_on_side: 0,
            avoid_side: 1.0,
            obstacles: Vec::new(),
        }
    }
}

/// The closed-loop controller: one behaviour at a time, safety applied last.
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: ControllerConfig,
    safety: Safety,
    behaviour: Behaviour,
    run: Run,
    pose: Option<OdomReading>,
    joints: Option<(JointReading, WallTime)>,
    /// Recent odometry and joint readings by their own stamps, to place a percept where the
    /// robot and its head were when the image or sound was taken.
    odom_history: VecDeque<OdomReading>,
    joint_history: VecDeque<JointReading>,
    commanded: [f64; 4],
    ball: Option<Seen>,
    face: Option<Seen>,
    /// The last sound's direction in the world frame, when it arrived, and whether it is newer
    /// than the behaviour's start (or within `memory` before it).
    sound: Option<(f64, WallTime)>,
    activity: Activity,
    reported: Option<(Behaviour, Activity)>,
}

impl Controller {
    /// A controller standing idle. The config is validated (key prefix `controller`).
    pub fn new(cfg: ControllerConfig) -> Result<Self, ConfigError> {
        cfg.validate("controller")?;
        Ok(Controller {
            safety: Safety::new(cfg.safety.clone()),
            cfg,
            behaviour: Behaviour::Idle,
            run: Run::new(WallTime::from_secs(0.0)),
            pose: None,
            joints: None,
            odom_history: VecDeque::with_capacity(HISTORY),
            joint_history: VecDeque::with_capacity(HISTORY),
            commanded: JOINT_DEFAULT,
            ball: None,
            face: None,
            sound: None,
            activity: Activity::Idle,
            reported: None,
        })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    pub fn activity(&self) -> Activity {
        self.activity
    }

    pub fn motion(&self) -> MotionState {
        self.activity.motion()
    }

    pub fn safety(&self) -> &Safety {
        &self.safety
    }

    /// The odometry pose, if any arrived.
    pub fn pose(&self) -> Option<Pose> {
        self.pose.map(|o| Pose { x: o.x, y: o.y, theta: o.theta })
    }

    /// True at the dock (on odometry).
    pub fn at_dock(&self) -> bool {
        self.pose().is_some_and(|p| self.cfg.dock.distance(&p) <= self.cfg.dock.radius)
    }

    /// Handles one input that arrived at `now`, then advances the behaviour.
    pub fn handle(&mut self, input: Input, now: WallTime, out: &mut Vec<Event>) {
        let r = match input {
            Input::SetBehaviour(b) => {
                self.behaviour = b;
                self.run = Run::new(now);
                self.reported = None;
                Ok(())
            }
            Input::Ball(p) => p.check().map(|_| self.see_ball(&p, now)),
            Input::Face(p) => p.check().map(|_| self.see_face(&p, now)),
            Input::Sound(p) => p.check().map(|_| self.hear(&p, now)),
            Input::Odom(o) => o.check().map(|_| {
                self.pose = Some(o);
                remember(&mut self.odom_history, o, o.t, |r| r.t);
                self.safety.odometry(now);
            }),
            Input::Joints(j) => j.check().map(|_| {
                self.joints = Some((j, now));
                remember(&mut self.joint_history, j, j.t, |r| r.t);
            }),
            Input::Cliff(c) => self.safety.cliff(c, now),
            Input::Sonar(s) => self.safety.sonar(s, now),
            Input::Master(answered) => {
                self.safety.master(answered, now);
                Ok(())
            }
            Input::Tick => Ok(()),
        };
        if let Err(e) = r {
            out.push(Event::Rejected(e));
        }
        self.advance(now, out);
    }

    /// The latest time by which `handle(Input::Tick, ..)` should be called.
    pub fn deadline(&self) -> Option<WallTime> {
        let mut d: Vec<WallTime> = self.safety.deadline().into_iter().collect();
        let r = &self.run;
        let (lost_after, report) = match self.behaviour {
            Behaviour::TrackBall => (self.cfg.ball.lost_after, self.cfg.ball.report_lost_after),
            Behaviour::DetectFace => (self.cfg.face.lost_after, self.cfg.face.report_lost_after),
            _ => (0.0, 0.0),
        };
        if let Some(s) = self.target() {
            if r.in_sight {
                d.push(s.at + lost_after);
            }
        }
        if matches!(self.behaviour, Behaviour::TrackBall | Behaviour::DetectFace) && !r.in_sight && !r.failed {
            d.push(r.search_since + report);
        }
        if let (Some(s), false) = (r.settled_since, r.succeeded) {
            let hold = match self.behaviour {
                Behaviour::TrackBall => self.cfg.ball.settle,
                Behaviour::RespondToSound => self.cfg.sound.settle,
                Behaviour::DetectFace => self.cfg.face.hold_time,
                _ => 0.0,
            };
            d.push(s + hold);
        }
        match r.dock {
            DockPhase::Drive => {}
            DockPhase::Back { until } | DockPhase::Turn { until, .. } | DockPhase::Skirt { until, .. } => d.push(until),
        }
        d.into_iter().reduce(WallTime::earliest)
    }

    fn theta(&self) -> f64 {
        self.pose.map_or(0.0, |p| p.theta)
    }

    fn xy(&self) -> (f64, f64) {
        self.pose.map_or((0.0, 0.0), |p| (p.x, p.y))
    }

    /// Where the cameras are, in the world frame.
    fn camera_point(&self) -> (f64, f64) {
        let (x, y) = self.xy();
        let th = self.theta();
        (x + self.cfg.head.camera_offset * th.cos(), y + self.cfg.head.camera_offset * th.sin())
    }

    /// The head's yaw now: sensed when fresh, else the last command.
    fn head_yaw(&self, now: WallTime) -> f64 {
        match self.joints {
            Some((j, at)) if now - at <= self.cfg.head.joints_fresh => j.yaw,
            _ => self.commanded[YAW],
        }
    }

    /// The ball or face the behaviour follows.
    fn target(&self) -> Option<&Seen> {
        match self.behaviour {
            Behaviour::TrackBall => self.ball.as_ref(),
            Behaviour::DetectFace => self.face.as_ref(),
            _ => None,
        }
    }

    /// Bearing (body frame) and range (from the cameras) of a target now.
    fn relative(&self, t: Target) -> (f64, Option<f64>) {
        match t {
            Target::Point { x, y } => {
                let (cx, cy) = self.camera_point();
                (wrap((y - cy).atan2(x - cx) - self.theta()), Some((x - cx).hypot(y - cy)))
            }
            Target::Direction(phi) => (wrap(phi - self.theta()), None),
        }
    }

    fn advance(&mut self, now: WallTime, out: &mut Vec<Event>) {
        let mut se = Vec::new();
        self.safety.update(now, &mut se);
        out.extend(se.into_iter().map(Event::Safety));
        match self.behaviour {
            Behaviour::TrackBall | Behaviour::DetectFace => self.advance_seek(now, out),
            Behaviour::RespondToSound => self.advance_sound(now, out),
            Behaviour::GoToDock => self.advance_dock(now, out),
            _ => {}
        }
        self.activity = self.current_activity();
        if self.reported != Some((self.behaviour, self.activity)) {
            self.reported = Some((self.behaviour, self.activity));
            out.push(Event::Activity {
                behaviour: self.behaviour,
                activity: self.activity,
                motion: self.activity.motion(),
            });
        }
    }

    fn current_activity(&self) -> Activity {
        match self.behaviour {
            Behaviour::Idle => Activity::Idle,
            Behaviour::Play => Activity::Playing,
            Behaviour::TrackBall if self.run.in_sight => Activity::TrackingBall,
            Behaviour::TrackBall => Activity::SearchingBall,
            Behaviour::DetectFace if self.run.in_sight => Activity::HoldingFace,
            Behaviour::DetectFace => Activity::ScanningForFace,
            Behaviour::RespondToSound => match self.sound_target() {
                None => Activity::Listening,
                Some(_) if self.run.succeeded => Activity::FacingSound,
                Some(_) => Activity::OrientingToSound,
            },
            Behaviour::GoToDock if self.run.dock == DockPhase::Drive => Activity::GoingToDock,
            Behaviour::GoToDock => Activity::AvoidingObstacle,
            Behaviour::Docked => Activity::Docked,
        }
    }

    fn outcome(&self, result: OutcomeResult) -> Event {
        Event::Outcome(Outcome { behaviour: self.behaviour, result })
    }
}
