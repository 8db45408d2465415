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
use std::sync::{Arc, Mutex};

use miro_e::behaviour::{Behaviour, DockConfig, Pose};
use miro_e::limits::{clamp_joints, COSMETIC_LEN, ILLUM_LEN, JOINT_DEFAULT};
use miro_e::world::{BatteryModel, Body, Touches, UserSchedule, Users};
use miro_rl_core::persona::Persona;
use miro_rl_nodes::common::{self, latched, param, Clock, StartError};
use miro_rl_nodes::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn_throttle};

const FLAG_SIMULATOR: u32 = 1 << 15;
const FLAG_LOW_BATTERY: u32 = 1 << 21;
const LOW_BATTERY_VOLTAGE: f64 = 4.6;

struct Mock {
    clock: Clock,
    body: Body,
    users: Users,
    rng: Xoshiro256PlusPlus,
    joints: [f64; 4],
    rejected: u64,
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
        m.rejected
    );
    for (i, (seen, liked)) in m.users.seen.iter().enumerate() {
        s.push_str(&format!(" user{i}_actions={seen} user{i}_liked={liked}"));
    }
    s
}

fn load_personas(files: &[String]) -> Result<Vec<Persona>, StartError> {
    files
        .iter()
        .map(|f| miro_rl_store::load_config::<Persona>(Path::new(f)).map_err(|e| StartError(e.to_string())))
        .collect()
}

fn main() {
    common::run("mock_miro", || {
        let robot = common::robot_name()?;
        let battery: BatteryModel = param("~battery", BatteryModel::default())?;
        battery.validate().map_err(StartError)?;
        let dock: DockConfig = param("~dock", DockConfig::default())?;
        let start: Pose = param("~start_pose", Pose { x: 0.3, y: 0.0, theta: 0.0 })?;
        let persona_files: Vec<String> = param("~personas", vec![])?;
        let schedule: UserSchedule = param("~users", UserSchedule::default())?;
        let seed: u64 = param::<i64>("~seed", 0)?.max(0) as u64;
        let rate_hz: f64 = param("~rate", 50.0)?;
        let person_rate: f64 = param("~person_rate", 5.0)?;
        let personas = load_personas(&persona_files)?;
        ros_info!(
            "mock MiRo-E /{robot}: sensors at {rate_hz} Hz, battery x{} real time, users: {}",
            battery.time_scale,
            personas.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ")
        );
        let mock = Arc::new(Mutex::new(Mock {
            clock: Clock::start(),
            body: Body::new(battery, dock, start),
            users: Users::new(personas, schedule),
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            joints: JOINT_DEFAULT,
            rejected: 0,
        }));
        let base = format!("/{robot}");
        let s = |t: &str| format!("{base}/sensors/{t}");
        let battery_pub = rosrust::publish::<miro2_msg::BatteryState>(&s("battery"), 10)?;
        let head_pub = rosrust::publish::<std_msgs::UInt16>(&s("touch_head"), 10)?;
        let body_pub = rosrust::publish::<std_msgs::UInt16>(&s("touch_body"), 10)?;
        let odom_pub = rosrust::publish::<nav_msgs::Odometry>(&s("odom"), 10)?;
        let joints_pub = rosrust::publish::<sensor_msgs::JointState>(&s("kinematic_joints"), 10)?;
        let flags_pub = rosrust::publish::<std_msgs::UInt32>(&s("flags"), 10)?;
        let package_pub = rosrust::publish::<miro2_msg::sensors_package>(&s("package"), 10)?;
        let person_pub = rosrust::publish::<miro_rl_msgs::Person>("person", 10)?;
        let summary_pub = latched::<std_msgs::String>("mock/summary")?;

        let c = |t: &str| format!("{base}/control/{t}");
        let m = mock.clone();
        let _cmd = rosrust::subscribe(&c("cmd_vel"), 5, move |t: geometry_msgs::TwistStamped| {
            let mut m = m.lock().unwrap();
            let now = m.clock.now();
            m.body.command(t.twist.linear.x, t.twist.angular.z, now);
        })?;
        let m = mock.clone();
        let _joints = rosrust::subscribe(&c("kinematic_joints"), 5, move |j: sensor_msgs::JointState| {
            let mut m = m.lock().unwrap();
            if j.position.len() != 4 {
                m.rejected += 1;
                ros_warn_throttle!(
                    5.0,
                    "kinematic_joints: position vector wrong size ({} != 4), ignoring input data",
                    j.position.len()
                );
                return;
            }
            m.joints = clamp_joints([j.position[0], j.position[1], j.position[2], j.position[3]]);
        })?;
        let m = mock.clone();
        let _cosmetic = rosrust::subscribe(&c("cosmetic_joints"), 5, move |v: std_msgs::Float32MultiArray| {
            if v.data.len() != COSMETIC_LEN {
                let mut m = m.lock().unwrap();
                m.rejected += 1;
                ros_warn_throttle!(
                    5.0,
                    "cosmetic_joints: {} values, expected {COSMETIC_LEN}, ignoring input data",
                    v.data.len()
                );
            }
        })?;
        let m = mock.clone();
        let _illum = rosrust::subscribe(&c("illum"), 5, move |v: std_msgs::UInt32MultiArray| {
            if v.data.len() != ILLUM_LEN {
                let mut m = m.lock().unwrap();
                m.rejected += 1;
                ros_warn_throttle!(5.0, "illum: {} values, expected {ILLUM_LEN}, ignoring input data", v.data.len());
            }
        })?;
        let m = mock.clone();
        let _motion = rosrust::subscribe("motion_state", 10, move |s: miro_rl_msgs::MotionState| {
            if let Some(b) = Behaviour::from_label(&s.behaviour) {
                let mut m = m.lock().unwrap();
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
            let mut m = mock.lock().unwrap();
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
            let _ = battery_pub.send(battery);
            let _ = head_pub.send(std_msgs::UInt16 { data: touches.head });
            let _ = body_pub.send(std_msgs::UInt16 { data: touches.body });
            let _ = odom_pub.send(odom);
            let _ = joints_pub.send(joints);
            let _ = flags_pub.send(std_msgs::UInt32 { data: flags });
            let _ = package_pub.send(package);
            if let (Some(id), true) = (present, tick % person_every == 0) {
                let _ = person_pub.send(miro_rl_msgs::Person { id, confidence: 0.9, ..Default::default() });
            }
            if let Some(text) = text {
                let _ = summary_pub.send(std_msgs::String { data: text });
            }
        }
        let m = mock.lock().unwrap();
        ros_info!("mock summary: {}", summary(&m));
        Ok(())
    });
}
