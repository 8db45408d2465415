//! What the mock publishes each tick: a `miro_mock::Frame` as MiRo-E's sensor messages, all
//! stamped with the tick's ROS time, and the mock's own topics (latched ones on change).

use miro_mock::Frame;
use miro_rl_core::time::RosTime;
use miro_rl_nodes::common::{self, NodeError, Topic};
use miro_rl_nodes::iface::topics;
use miro_rl_nodes::msgs::{miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};

/// What the mock publishes, and what it last showed on the latched topics.
pub struct Out {
    battery: Topic<miro2_msg::BatteryState>,
    head: Topic<std_msgs::UInt16>,
    body: Topic<std_msgs::UInt16>,
    odom: Topic<nav_msgs::Odometry>,
    joints: Topic<sensor_msgs::JointState>,
    flags: Topic<std_msgs::UInt32>,
    package: Topic<miro2_msg::sensors_package>,
    cliff: Topic<std_msgs::Float32MultiArray>,
    sonar: Topic<sensor_msgs::Range>,
    person: Topic<miro_rl_msgs::Person>,
    ball: Topic<miro_rl_msgs::Ball>,
    present: Topic<std_msgs::String>,
    world_ball: Topic<std_msgs::Float32MultiArray>,
    summary: Topic<std_msgs::String>,
    shown: Option<(Option<String>, Option<[f32; 2]>)>,
}

impl Out {
    pub fn new(robot: &str) -> Result<Self, NodeError> {
        Ok(Out {
            battery: Topic::declared(&topics::SENSOR_BATTERY, robot, 10)?,
            head: Topic::declared(&topics::SENSOR_TOUCH_HEAD, robot, 10)?,
            body: Topic::declared(&topics::SENSOR_TOUCH_BODY, robot, 10)?,
            odom: Topic::declared(&topics::SENSOR_ODOM, robot, 10)?,
            joints: Topic::declared(&topics::SENSOR_JOINTS, robot, 10)?,
            flags: Topic::declared(&topics::SENSOR_FLAGS, robot, 10)?,
            package: Topic::declared(&topics::SENSOR_PACKAGE, robot, 10)?,
            cliff: Topic::declared(&topics::SENSOR_CLIFF, robot, 10)?,
            sonar: Topic::declared(&topics::SENSOR_SONAR, robot, 10)?,
            person: Topic::declared(&topics::PERSON, robot, 10)?,
            ball: Topic::declared(&topics::BALL, robot, 10)?,
            present: Topic::declared(&topics::MOCK_PRESENT, robot, 10)?,
            world_ball: Topic::declared(&topics::MOCK_BALL, robot, 10)?,
            summary: Topic::declared(&topics::MOCK_SUMMARY, robot, 10)?,
            shown: None,
        })
    }

    /// One tick's frame, stamped `t`; the person too when `person` (due, and published at all).
    pub fn publish(&mut self, f: Frame, t: RosTime, person: bool, summary: Option<String>) {
        let h = |frame: &str| common::header(t, frame);
        let status = if f.charging {
            miro2_msg::BatteryState::POWER_SUPPLY_STATUS_CHARGING
        } else {
            miro2_msg::BatteryState::POWER_SUPPLY_STATUS_DISCHARGING
        };
        let battery = miro2_msg::BatteryState {
            header: h(""),
            voltage: f.voltage as f32,
            percentage: f.charge as f32,
            power_supply_status: status,
            power_supply_technology: miro2_msg::BatteryState::POWER_SUPPLY_TECHNOLOGY_NIMH,
            present: true,
            ..Default::default()
        };
        let mut odom =
            nav_msgs::Odometry { header: h("odom"), child_frame_id: "base_link".into(), ..Default::default() };
        odom.pose.pose.position.x = f.pose.x;
        odom.pose.pose.position.y = f.pose.y;
        odom.pose.pose.orientation.z = (f.pose.theta / 2.0).sin();
        odom.pose.pose.orientation.w = (f.pose.theta / 2.0).cos();
        odom.twist.twist.linear.x = f.linear;
        odom.twist.twist.angular.z = f.angular;
        let joints = sensor_msgs::JointState {
            header: h("base_link"),
            name: miro_e::limits::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: f.joints.to_vec(),
            ..Default::default()
        };
        let (head, body, flags) = (f.touches.head, f.touches.body, f.flags);
        let package = miro2_msg::sensors_package {
            header: h(""),
            battery: battery.clone(),
            touch_head: std_msgs::UInt16 { data: head },
            touch_body: std_msgs::UInt16 { data: body },
            flags: std_msgs::UInt32 { data: flags },
            odom: odom.clone(),
            kinematic_joints: joints.clone(),
            ..Default::default()
        };
        if !f.paused.battery {
            self.battery.send(battery);
        }
        self.head.send(std_msgs::UInt16 { data: head });
        self.body.send(std_msgs::UInt16 { data: body });
        if !f.paused.odom {
            self.odom.send(odom);
        }
        if !f.paused.cliff {
            let data = vec![f.cliff.left, f.cliff.right];
            self.cliff.send(std_msgs::Float32MultiArray { data, ..Default::default() });
        }
        if !f.paused.sonar {
            self.sonar.send(sensor_msgs::Range {
                header: h("head_sonar"),
                radiation_type: sensor_msgs::Range::ULTRASOUND,
                field_of_view: 0.52,
                min_range: 0.03,
                max_range: 1.0,
                range: f.sonar.range,
            });
        }
        if let Some(p) = f.ball {
            self.ball.send(miro_rl_msgs::Ball {
                header: h("head_caml_optical"),
                camera: p.map_or("left", |p| p.camera.label()).into(),
                seen: p.is_some(),
                bearing: p.map_or(0.0, |p| p.bearing as f32),
                elevation: p.map_or(0.0, |p| p.elevation as f32),
                range: p.and_then(|p| p.range_m).map_or(f32::NAN, |r| r as f32),
                score: if p.is_some() { 1.0 } else { 0.0 },
                ..Default::default()
            });
        }
        self.joints.send(joints);
        self.flags.send(std_msgs::UInt32 { data: flags });
        self.package.send(package);
        let shown = self.shown.take();
        if shown.as_ref().map(|s| &s.1) != Some(&f.world_ball) {
            let data = f.world_ball.map_or(vec![], |b| b.to_vec());
            self.world_ball.send(std_msgs::Float32MultiArray { data, ..Default::default() });
        }
        if shown.as_ref().map(|s| &s.0) != Some(&f.present) {
            self.present.send(std_msgs::String { data: f.present.clone().unwrap_or_default() });
        }
        if let (Some(id), true) = (&f.present, person) {
            self.person.send(miro_rl_msgs::Person { header: h(""), id: id.clone(), confidence: 0.9 });
        }
        if let Some(data) = summary {
            self.summary.send(std_msgs::String { data });
        }
        self.shown = Some((f.present, f.world_ball));
    }
}
