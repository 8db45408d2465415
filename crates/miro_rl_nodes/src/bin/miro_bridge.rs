//! miro_bridge: the only node that knows MiRo-E's topics. Turns the robot's sensors into the
//! suite's topics (battery voltage, touch events) and carries out the learners' decisions as
//! behaviours on the robot's control topics; reports what the robot is doing.
//!
//! Subscribes `/<robot>/sensors/battery` (miro2_msg/BatteryState), `/<robot>/sensors/touch_head`
//! and `touch_body` (std_msgs/UInt16), `/<robot>/sensors/odom` (nav_msgs/Odometry),
//! `energy/decision`, `engagement/action`.
//! Publishes `battery_voltage` (std_msgs/Float32), `touch` (TouchEvent), `motion_state`
//! (MotionState), and `/<robot>/control/{cmd_vel, kinematic_joints, cosmetic_joints, illum}`.

use std::sync::{Arc, Mutex};

use miro_e::behaviour::{command, Behaviour, Command, DockConfig, Pose};
use miro_e::limits::{check_voltage, JOINT_NAMES};
use miro_e::touch::{TouchConfig, TouchDecoder, TouchEvent};
use miro_rl_core::engagement::{EngageAction, MotionState};
use miro_rl_nodes::common::{self, param, Clock, StartError};
use miro_rl_nodes::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use rosrust::{ros_info, ros_warn, ros_warn_throttle};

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
    rejected: u64,
    voltage_pub: rosrust::Publisher<std_msgs::Float32>,
    touch_pub: rosrust::Publisher<miro_rl_msgs::TouchEvent>,
    motion_pub: rosrust::Publisher<miro_rl_msgs::MotionState>,
    control: Control,
}

/// MiRo-E's control topics.
struct Control {
    cmd_vel: rosrust::Publisher<geometry_msgs::TwistStamped>,
    joints: rosrust::Publisher<sensor_msgs::JointState>,
    cosmetic: rosrust::Publisher<std_msgs::Float32MultiArray>,
    illum: rosrust::Publisher<std_msgs::UInt32MultiArray>,
}

impl Control {
    fn send(&self, c: &Command) {
        let mut twist = geometry_msgs::TwistStamped::default();
        twist.twist.linear.x = c.linear;
        twist.twist.angular.z = c.angular;
        let _ = self.cmd_vel.send(twist);
        let _ = self.joints.send(sensor_msgs::JointState {
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: c.joints.to_vec(),
            ..Default::default()
        });
        let _ = self.cosmetic.send(std_msgs::Float32MultiArray {
            data: c.cosmetic.iter().map(|x| *x as f32).collect(),
            ..Default::default()
        });
        let _ = self.illum.send(std_msgs::UInt32MultiArray { data: c.illum.to_vec(), ..Default::default() });
    }
}

impl Bridge {
    fn publish_touch(&mut self, r: Result<Option<TouchEvent>, miro_e::touch::UndefinedBits>) {
        match r {
            Ok(Some(e)) => {
                let kind = match e {
                    TouchEvent::HeadPat => "head_pat",
                    TouchEvent::BodyPat => "body_pat",
                    TouchEvent::EndSignal => "end_signal",
                };
                let _ = self.touch_pub.send(miro_rl_msgs::TouchEvent { kind: kind.into(), ..Default::default() });
            }
            Ok(None) => {}
            Err(e) => {
                self.rejected += 1;
                ros_warn_throttle!(5.0, "ignoring touch reading: {e} ({} refused so far)", self.rejected);
            }
        }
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
            let _ = self.motion_pub.send(self.motion_state());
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

fn main() {
    common::run("miro_bridge", || {
        let robot = common::robot_name()?;
        let touch_cfg: TouchConfig = param("~touch", TouchConfig::default())?;
        touch_cfg.validate().map_err(StartError)?;
        let dock: DockConfig = param("~dock", DockConfig::default())?;
        let control_rate: f64 = param("~control_rate", 50.0)?;
        let motion_rate: f64 = param("~motion_rate", 10.0)?;
        let action_timeout: f64 = param("~action_timeout", 8.0)?;
        let base = format!("/{robot}");
        let bridge = Arc::new(Mutex::new(Bridge {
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
            rejected: 0,
            voltage_pub: rosrust::publish("battery_voltage", 10)?,
            touch_pub: rosrust::publish("touch", 50)?,
            motion_pub: rosrust::publish("motion_state", 10)?,
            control: Control {
                cmd_vel: rosrust::publish(&format!("{base}/control/cmd_vel"), 5)?,
                joints: rosrust::publish(&format!("{base}/control/kinematic_joints"), 5)?,
                cosmetic: rosrust::publish(&format!("{base}/control/cosmetic_joints"), 5)?,
                illum: rosrust::publish(&format!("{base}/control/illum"), 5)?,
            },
        }));

        let b = bridge.clone();
        let _battery =
            rosrust::subscribe(&format!("{base}/sensors/battery"), 10, move |m: miro2_msg::BatteryState| {
                let mut b = b.lock().unwrap();
                match check_voltage(f64::from(m.voltage)) {
                    Ok(v) => {
                        let _ = b.voltage_pub.send(std_msgs::Float32 { data: v as f32 });
                    }
                    Err(e) => {
                        b.rejected += 1;
                        ros_warn_throttle!(5.0, "not relaying battery reading: {e} ({} refused so far)", b.rejected);
                    }
                }
            })?;
        let b = bridge.clone();
        let _head = rosrust::subscribe(&format!("{base}/sensors/touch_head"), 50, move |m: std_msgs::UInt16| {
            let mut b = b.lock().unwrap();
            let now = b.clock.now();
            let r = b.touch.head(m.data, now);
            b.publish_touch(r);
        })?;
        let b = bridge.clone();
        let _body = rosrust::subscribe(&format!("{base}/sensors/touch_body"), 50, move |m: std_msgs::UInt16| {
            let mut b = b.lock().unwrap();
            let now = b.clock.now();
            let r = b.touch.body(m.data, now);
            b.publish_touch(r);
        })?;
        let b = bridge.clone();
        let _odom = rosrust::subscribe(&format!("{base}/sensors/odom"), 5, move |m: nav_msgs::Odometry| {
            let p = &m.pose.pose;
            let pose = Pose { x: p.position.x, y: p.position.y, theta: yaw(&p.orientation) };
            if pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite() {
                b.lock().unwrap().pose = Some(pose);
            }
        })?;
        let b = bridge.clone();
        let _decision = rosrust::subscribe("energy/decision", 10, move |m: miro_rl_msgs::EnergyDecision| {
            let mut b = b.lock().unwrap();
            match m.action.as_str() {
                "go_to_dock" | "play" => {
                    b.go_to_dock = m.action == "go_to_dock";
                    let now = b.clock.now();
                    b.frame(now, false);
                }
                other => {
                    ros_warn!("ignoring energy decision {other:?}");
                }
            }
        })?;
        let b = bridge.clone();
        let _action = rosrust::subscribe("engagement/action", 10, move |m: miro_rl_msgs::EngagementAction| {
            let a = match m.action.as_str() {
                "track_ball" => EngageAction::TrackBall,
                "respond_to_sound" => EngageAction::RespondToSound,
                "detect_face" => EngageAction::DetectFace,
                other => {
                    ros_warn_throttle!(5.0, "ignoring engagement action {other:?}");
                    return;
                }
            };
            let mut b = b.lock().unwrap();
            let now = b.clock.now();
            b.action = Some((m.seq, a, now));
            b.frame(now, false);
        })?;
        ros_info!("bridging /{robot}: control at {control_rate} Hz");

        let rate = rosrust::rate(control_rate.clamp(1.0, 100.0));
        let motion_every = (control_rate / motion_rate.clamp(0.1, control_rate)).round().max(1.0) as u64;
        let mut tick = 0u64;
        while rosrust::is_ok() {
            rate.sleep();
            tick += 1;
            let mut b = bridge.lock().unwrap();
            let now = b.clock.now();
            let ended = b.touch.poll(now);
            b.publish_touch(Ok(ended));
            b.frame(now, tick % motion_every == 0);
        }
        // Leave the robot standing still.
        let _ = bridge.lock().unwrap().control.cmd_vel.send(geometry_msgs::TwistStamped::default());
        Ok(())
    });
}
