//! miro_bridge: the only node that knows MiRo-E's topics. Turns the robot's sensors into the
//! suite's topics (battery voltage, touch events) and carries out the learners' decisions as
//! behaviours on the robot's control topics; reports what the robot is doing.
//!
//! Subscribes `/<robot>/sensors/battery` (miro2_msg/BatteryState), `/<robot>/sensors/touch_head`
//! and `touch_body` (std_msgs/UInt16), `/<robot>/sensors/odom` (nav_msgs/Odometry),
//! `energy/decision`, `engagement/action`.
//! Publishes `battery_voltage` (std_msgs/Float32), `touch` (TouchEvent), `motion_state`
//! (MotionState), and `/<robot>/control/{cmd_vel, kinematic_joints, cosmetic_joints, illum}`.

use miro_e::behaviour::{command, Behaviour, Command, DockConfig, Pose};
use miro_e::limits::{check_voltage, JOINT_NAMES};
use miro_e::touch::{TouchConfig, TouchDecoder, TouchEvent, UndefinedBits};
use miro_rl_core::energy::EnergyAction;
use miro_rl_core::engagement::{EngageAction, MotionState};
use miro_rl_nodes::common::{self, param, Clock, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use rosrust::ros_info;

struct Bridge {
    clock: Clock,
    touch: TouchDecoder,
    dock: DockConfig,
    pose: Option<Pose>,
    go_to_dock: bool,
    action: Option<(u64, EngageAction, f64)>,
    action_timeout: f64,
    motion: MotionState,
    behaviour: Behaviour,
    behaviour_since: f64,
    refused: Refusals,
    voltage_pub: Topic<std_msgs::Float32>,
    touch_pub: Topic<miro_rl_msgs::TouchEvent>,
    motion_pub: Topic<miro_rl_msgs::MotionState>,
    control: Control,
}

/// MiRo-E's control topics.
struct Control {
    cmd_vel: Topic<geometry_msgs::TwistStamped>,
    joints: Topic<sensor_msgs::JointState>,
    cosmetic: Topic<std_msgs::Float32MultiArray>,
    illum: Topic<std_msgs::UInt32MultiArray>,
}

impl Control {
    fn new(robot: &str) -> Result<Self, common::NodeError> {
        let c = |t: &str| format!("/{robot}/control/{t}");
        Ok(Control {
            cmd_vel: Topic::new(&c("cmd_vel"), 5)?,
            joints: Topic::new(&c("kinematic_joints"), 5)?,
            cosmetic: Topic::new(&c("cosmetic_joints"), 5)?,
            illum: Topic::new(&c("illum"), 5)?,
        })
    }

    fn send(&self, c: &Command) {
        let mut twist = geometry_msgs::TwistStamped::default();
        twist.twist.linear.x = c.linear;
        twist.twist.angular.z = c.angular;
        self.cmd_vel.send(twist);
        self.joints.send(sensor_msgs::JointState {
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: c.joints.to_vec(),
            ..Default::default()
        });
        self.cosmetic.send(std_msgs::Float32MultiArray {
            data: c.cosmetic.iter().map(|x| *x as f32).collect(),
            ..Default::default()
        });
        self.illum.send(std_msgs::UInt32MultiArray { data: c.illum.to_vec(), ..Default::default() });
    }
}

impl Bridge {
    fn publish_touch(&mut self, r: Result<Option<TouchEvent>, UndefinedBits>) {
        match r {
            Ok(Some(e)) => {
                self.touch_pub.send(miro_rl_msgs::TouchEvent { kind: e.label().into(), ..Default::default() })
            }
            Ok(None) => {}
            Err(e) => self.refused.refuse(format_args!("touch reading: {e}")),
        }
    }

    fn on_battery(&mut self, volts: f32) {
        match check_voltage(f64::from(volts)) {
            Ok(v) => self.voltage_pub.send(std_msgs::Float32 { data: v as f32 }),
            Err(e) => self.refused.refuse(format_args!("battery reading (not relayed): {e}")),
        }
    }

    fn on_touch(&mut self, head: bool, bits: u16) {
        let now = self.clock.now();
        let r = if head { self.touch.head(bits, now) } else { self.touch.body(bits, now) };
        self.publish_touch(r);
    }

    fn on_odom(&mut self, m: &nav_msgs::Odometry) {
        let p = &m.pose.pose;
        let pose = Pose { x: p.position.x, y: p.position.y, theta: yaw(&p.orientation) };
        if pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite() {
            self.pose = Some(pose);
        }
    }

    fn on_decision(&mut self, action: &str) {
        match action.parse::<EnergyAction>() {
            Ok(a) => {
                self.go_to_dock = a == EnergyAction::GoToDock;
                self.frame(self.clock.now(), false);
            }
            Err(_) => self.refused.refuse(format_args!("energy decision {action:?}")),
        }
    }

    fn on_action(&mut self, m: &miro_rl_msgs::EngagementAction) {
        match m.action.parse::<EngageAction>() {
            Ok(a) => {
                let now = self.clock.now();
                self.action = Some((m.seq, a, now));
                self.frame(now, false);
            }
            Err(_) => self.refused.refuse(format_args!("engagement action {:?}", m.action)),
        }
    }

    /// The control tick: ends body contacts whose release has lasted, then one frame.
    fn tick(&mut self, report: bool) {
        let now = self.clock.now();
        let ended = self.touch.poll(now);
        self.publish_touch(Ok(ended));
        self.frame(now, report);
    }

    fn at_dock(&self) -> bool {
        self.pose.is_some_and(|p| self.dock.distance(&p) <= self.dock.radius)
    }

    /// What the robot should be doing now.
    fn choose(&mut self, now: f64) -> Behaviour {
        if self.go_to_dock {
            return if self.at_dock() { Behaviour::Docked } else { Behaviour::GoToDock };
        }
        match self.action {
            Some((_, a, since)) if now - since <= self.action_timeout => match a {
                EngageAction::TrackBall => Behaviour::TrackBall,
                EngageAction::RespondToSound => Behaviour::RespondToSound,
                EngageAction::DetectFace => Behaviour::DetectFace,
            },
            _ => Behaviour::Play,
        }
    }

    /// One control frame: picks the behaviour, (re)starts it when it changed or a new action
    /// came, sends its command, and reports the motion state when it changed or `report` asks.
    /// Runs on the control tick, and at once when a new decision or action arrives, so the
    /// robot starts an action without waiting for the next tick.
    fn frame(&mut self, now: f64, report: bool) {
        let behaviour = self.choose(now);
        // A new action restarts its behaviour even when it is the same one again.
        let new_action = self.action.is_some_and(|(_, _, since)| since > self.behaviour_since);
        let changed = behaviour != self.behaviour || (new_action && is_engagement(behaviour));
        if changed {
            self.behaviour = behaviour;
            self.behaviour_since = now;
            if let Some((_, a, _)) = self.action {
                if is_engagement(behaviour) {
                    self.motion = a.motion();
                }
            }
        }
        self.control.send(&command(behaviour, now - self.behaviour_since, &self.pose.unwrap_or_default(), &self.dock));
        if changed || report {
            self.motion_pub.send(self.motion_state());
        }
    }

    fn motion_state(&self) -> miro_rl_msgs::MotionState {
        miro_rl_msgs::MotionState {
            behaviour: self.behaviour.label().into(),
            energy_mode: if self.behaviour == Behaviour::Docked { "charging" } else { "playing" }.into(),
            engagement_state: self.motion.label().into(),
            action_seq: match self.action {
                Some((seq, _, _)) if is_engagement(self.behaviour) => seq,
                _ => 0,
            },
            at_dock: self.at_dock(),
            ..Default::default()
        }
    }
}

fn is_engagement(b: Behaviour) -> bool {
    matches!(b, Behaviour::TrackBall | Behaviour::RespondToSound | Behaviour::DetectFace)
}

fn yaw(q: &geometry_msgs::Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

fn start() -> Result<(), StartError> {
    let robot = common::robot_name()?;
    let touch_cfg: TouchConfig = common::config_section("~touch", "touch")?;
    let dock: DockConfig = common::config_section("~dock", "dock")?;
    let control_rate: f64 = param("~control_rate", 50.0)?;
    let motion_rate: f64 = param("~motion_rate", 10.0)?;
    let action_timeout: f64 = param("~action_timeout", 8.0)?;
    let bridge = Shared::new(Bridge {
        clock: Clock::start(),
        touch: TouchDecoder::new(touch_cfg),
        dock,
        pose: None,
        go_to_dock: false,
        action: None,
        action_timeout,
        motion: MotionState::Inactive,
        behaviour: Behaviour::Idle,
        behaviour_since: 0.0,
        refused: Refusals::default(),
        voltage_pub: Topic::new("battery_voltage", 10)?,
        touch_pub: Topic::new("touch", 50)?,
        motion_pub: Topic::new("motion_state", 10)?,
        control: Control::new(&robot)?,
    });
    let sensor = |t: &str| format!("/{robot}/sensors/{t}");
    let b = bridge.clone();
    let _battery =
        rosrust::subscribe(&sensor("battery"), 10, move |m: miro2_msg::BatteryState| b.lock().on_battery(m.voltage))?;
    let b = bridge.clone();
    let _head =
        rosrust::subscribe(&sensor("touch_head"), 50, move |m: std_msgs::UInt16| b.lock().on_touch(true, m.data))?;
    let b = bridge.clone();
    let _body =
        rosrust::subscribe(&sensor("touch_body"), 50, move |m: std_msgs::UInt16| b.lock().on_touch(false, m.data))?;
    let b = bridge.clone();
    let _odom = rosrust::subscribe(&sensor("odom"), 5, move |m: nav_msgs::Odometry| b.lock().on_odom(&m))?;
    let b = bridge.clone();
    let _decision = rosrust::subscribe("energy/decision", 10, move |m: miro_rl_msgs::EnergyDecision| {
        b.lock().on_decision(&m.action)
    })?;
    let b = bridge.clone();
    let _action =
        rosrust::subscribe("engagement/action", 10, move |m: miro_rl_msgs::EngagementAction| b.lock().on_action(&m))?;
    ros_info!("bridging /{robot}: control at {control_rate} Hz");

    let rate = rosrust::rate(control_rate.clamp(1.0, 100.0));
    let motion_every = (control_rate / motion_rate.clamp(0.1, control_rate)).round().max(1.0) as u64;
    let mut tick = 0u64;
    while rosrust::is_ok() {
        rate.sleep();
        tick += 1;
        bridge.lock().tick(tick % motion_every == 0);
    }
    // Leave the robot standing still.
    bridge.lock().control.cmd_vel.send(geometry_msgs::TwistStamped::default());
    Ok(())
}

fn main() {
    common::run("miro_bridge", start);
}
