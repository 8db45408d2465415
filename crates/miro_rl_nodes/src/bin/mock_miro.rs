//! mock_miro: stands in for a MiRo-E (and the people around it) with the robot's own topic
//! names, types and rates: 50 Hz sensors, a battery that drains while it moves and recovers at
//! the dock, touch bitmasks from scripted users (persona files) who pat the head when they like
//! what the robot does, and recognised persons who arrive and leave. It validates control input
//! as the MiRo simulator does. `~battery/time_scale` runs the battery faster than real time.
//!
//! Publishes `/<robot>/sensors/{battery, touch_head, touch_body, odom, kinematic_joints, flags,
//! package}`, `person` (miro_rl_msgs/Person, while someone is there) and `mock/summary`
//! (std_msgs/String, latched, `key=value` pairs). Subscribes `/<robot>/control/{cmd_vel,
//! kinematic_joints, cosmetic_joints, illum}` and `motion_state` (what the users watch).

use std::path::Path;

use miro_e::behaviour::{Behaviour, DockConfig, Pose};
use miro_e::limits::{clamp_joints, COSMETIC_LEN, ILLUM_LEN, JOINT_DEFAULT};
use miro_e::world::{BatteryModel, Body, Touches, UserSchedule, Users};
use miro_rl_core::persona::Persona;
use miro_rl_nodes::common::{self, param, Clock, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::ros_info;

const FLAG_SIMULATOR: u32 = 1 << 15;
const FLAG_LOW_BATTERY: u32 = 1 << 21;
const LOW_BATTERY_VOLTAGE: f64 = 4.6;

struct Mock {
    clock: Clock,
    body: Body,
    users: Users,
    rng: Xoshiro256PlusPlus,
    joints: [f64; 4],
    refused: Refusals,
}

fn summary(m: &Mock) -> String {
    let mut s = format!(
        "battery_hours={:.3} charge={:.4} lowest_charge={:.4} flat_seconds={:.1} at_dock={} x={:.2} y={:.2} rejected_controls={}",
        m.body.battery_time / 3600.0,
        m.body.charge,
        m.body.lowest_charge,
        m.body.flat_time,
        m.body.at_dock(),
        m.body.pose.x,
        m.body.pose.y,
        m.refused.count()
    );
    for (i, (seen, liked)) in m.users.seen.iter().enumerate() {
        s.push_str(&format!(" user{i}_actions={seen} user{i}_liked={liked}"));
    }
    s
}

fn load_personas(files: &[String]) -> Result<Vec<Persona>, miro_rl_store::StoreError> {
    files.iter().map(|f| miro_rl_store::load_config::<Persona>(Path::new(f))).collect()
}

/// MiRo-E's sensor topics, as the mock publishes them.
struct Sensors {
    battery: Topic<miro2_msg::BatteryState>,
    head: Topic<std_msgs::UInt16>,
    body: Topic<std_msgs::UInt16>,
    odom: Topic<nav_msgs::Odometry>,
    joints: Topic<sensor_msgs::JointState>,
    flags: Topic<std_msgs::UInt32>,
    package: Topic<miro2_msg::sensors_package>,
}

impl Sensors {
    fn new(robot: &str) -> Result<Self, common::NodeError> {
        let s = |t: &str| format!("/{robot}/sensors/{t}");
        Ok(Sensors {
            battery: Topic::new(&s("battery"), 10)?,
            head: Topic::new(&s("touch_head"), 10)?,
            body: Topic::new(&s("touch_body"), 10)?,
            odom: Topic::new(&s("odom"), 10)?,
            joints: Topic::new(&s("kinematic_joints"), 10)?,
            flags: Topic::new(&s("flags"), 10)?,
            package: Topic::new(&s("package"), 10)?,
        })
    }
}

impl Mock {
    /// A control array of the wrong length is refused, as the MiRo simulator refuses it.
    fn check_len(&mut self, topic: &str, len: usize, expected: usize) -> bool {
        if len != expected {
            self.refused.refuse(format_args!("{topic}: {len} values, expected {expected}, ignoring input data"));
        }
        len == expected
    }
}

fn start() -> Result<(), StartError> {
    let robot = common::robot_name()?;
    let battery: BatteryModel = common::config_section("~battery", "battery")?;
    let dock: DockConfig = common::config_section("~dock", "dock")?;
    let start: Pose = param("~start_pose", Pose { x: 0.3, y: 0.0, theta: 0.0 })?;
    let persona_files: Vec<String> = param("~personas", vec![])?;
    let schedule: UserSchedule = common::config_section("~users", "users")?;
    let seed = common::seed()?;
    let rate_hz: f64 = param("~rate", 50.0)?;
    let person_rate: f64 = param("~person_rate", 5.0)?;
    // false when the mock's cameras show the person and the vision node names them (mock.launch vision:=true).
    let publish_person: bool = param("~publish_person", true)?;
    let personas = load_personas(&persona_files)?;
    ros_info!(
        "mock MiRo-E /{robot}: sensors at {rate_hz} Hz, battery x{} real time, users: {}",
        battery.time_scale,
        personas.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    let mock = Shared::new(Mock {
        clock: Clock::start(),
        body: Body::new(battery, dock, start),
        users: Users::new(personas, schedule),
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        joints: JOINT_DEFAULT,
        refused: Refusals::default(),
    });
    let sensors = Sensors::new(&robot)?;
    let person_pub = Topic::<miro_rl_msgs::Person>::new("person", 10)?;
    let present_pub = Topic::<std_msgs::String>::latched("mock/present")?;
    let mut shown: Option<Option<String>> = None;
    let summary_pub = Topic::<std_msgs::String>::latched("mock/summary")?;

    let c = |t: &str| format!("/{robot}/control/{t}");
    let m = mock.clone();
    let _cmd = rosrust::subscribe(&c("cmd_vel"), 5, move |t: geometry_msgs::TwistStamped| {
        let mut m = m.lock();
        let now = m.clock.now();
        m.body.command(t.twist.linear.x, t.twist.angular.z, now);
    })?;
    let m = mock.clone();
    let _joints = rosrust::subscribe(&c("kinematic_joints"), 5, move |j: sensor_msgs::JointState| {
        let mut m = m.lock();
        if m.check_len("kinematic_joints: position vector", j.position.len(), 4) {
            m.joints = clamp_joints([j.position[0], j.position[1], j.position[2], j.position[3]]);
        }
    })?;
    let m = mock.clone();
    let _cosmetic = rosrust::subscribe(&c("cosmetic_joints"), 5, move |v: std_msgs::Float32MultiArray| {
        m.lock().check_len("cosmetic_joints", v.data.len(), COSMETIC_LEN);
    })?;
    let m = mock.clone();
    let _illum = rosrust::subscribe(&c("illum"), 5, move |v: std_msgs::UInt32MultiArray| {
        m.lock().check_len("illum", v.data.len(), ILLUM_LEN);
    })?;
    let m = mock.clone();
    let _motion = rosrust::subscribe("motion_state", 10, move |s: miro_rl_msgs::MotionState| {
        if let Some(b) = Behaviour::from_label(&s.behaviour) {
            let mut m = m.lock();
            let now = m.clock.now();
            let Mock { users, rng, .. } = &mut *m;
            users.observe(s.action_seq, b, now, rng);
        }
    })?;

    let rate = rosrust::rate(rate_hz.clamp(1.0, 1000.0));
    let dt = 1.0 / rate_hz.clamp(1.0, 1000.0);
    let person_every = (rate_hz / person_rate.clamp(0.1, rate_hz)).round().max(1.0) as u64;
    let mut tick = 0u64;
    while rosrust::is_ok() {
        rate.sleep();
        tick += 1;
        let mut m = mock.lock();
        let now = m.clock.now();
        m.body.step(now, dt);
        let Mock { users, rng, body, .. } = &mut *m;
        let touches: Touches = users.tick(now, rng);
        let voltage = body.voltage(rng);
        let charging = body.at_dock() && body.linear == 0.0 && body.angular == 0.0 && body.charge < 1.0;
        let battery = miro2_msg::BatteryState {
            voltage: voltage as f32,
            percentage: body.charge as f32,
            power_supply_status: if charging {
                miro2_msg::BatteryState::POWER_SUPPLY_STATUS_CHARGING
            } else {
                miro2_msg::BatteryState::POWER_SUPPLY_STATUS_DISCHARGING
            },
            power_supply_technology: miro2_msg::BatteryState::POWER_SUPPLY_TECHNOLOGY_NIMH,
            present: true,
            ..Default::default()
        };
        let mut odom = nav_msgs::Odometry { child_frame_id: "base_link".into(), ..Default::default() };
        odom.header.frame_id = "odom".into();
        odom.pose.pose.position.x = body.pose.x;
        odom.pose.pose.position.y = body.pose.y;
        odom.pose.pose.orientation.z = (body.pose.theta / 2.0).sin();
        odom.pose.pose.orientation.w = (body.pose.theta / 2.0).cos();
        odom.twist.twist.linear.x = body.linear;
        odom.twist.twist.angular.z = body.angular;
        let joints = sensor_msgs::JointState {
            name: miro_e::limits::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: m.joints.to_vec(),
            ..Default::default()
        };
        let mut flags = FLAG_SIMULATOR;
        if voltage <= LOW_BATTERY_VOLTAGE {
            flags |= FLAG_LOW_BATTERY;
        }
        let package = miro2_msg::sensors_package {
            battery: battery.clone(),
            touch_head: std_msgs::UInt16 { data: touches.head },
            touch_body: std_msgs::UInt16 { data: touches.body },
            flags: std_msgs::UInt32 { data: flags },
            odom: odom.clone(),
            kinematic_joints: joints.clone(),
            ..Default::default()
        };
        let present = m.users.present().map(str::to_string);
        let summary_due = tick % (rate_hz as u64).max(1) == 0;
        let text = summary_due.then(|| summary(&m));
        drop(m);
        sensors.battery.send(battery);
        sensors.head.send(std_msgs::UInt16 { data: touches.head });
        sensors.body.send(std_msgs::UInt16 { data: touches.body });
        sensors.odom.send(odom);
        sensors.joints.send(joints);
        sensors.flags.send(std_msgs::UInt32 { data: flags });
        sensors.package.send(package);
        if shown.as_ref() != Some(&present) {
            present_pub.send(std_msgs::String { data: present.clone().unwrap_or_default() });
            shown = Some(present.clone());
        }
        if let (Some(id), true, true) = (present, publish_person, tick % person_every == 0) {
            person_pub.send(miro_rl_msgs::Person { id, confidence: 0.9, ..Default::default() });
        }
        if let Some(text) = text {
            summary_pub.send(std_msgs::String { data: text });
        }
    }
    let m = mock.lock();
    ros_info!("mock summary: {}", summary(&m));
    Ok(())
}

fn main() {
    common::run("mock_miro", start);
}
