//! mock_miro: stands in for a MiRo-E (and the people around it) with the robot's own topic
//! names, types and rates: 50 Hz sensors, a battery that drains while it moves and recovers at
//! the dock, touch bitmasks from scripted users (persona files) who pat the head when they like
//! what the robot does, and recognised persons who arrive and leave. It validates control input
//! as the MiRo simulator does. `~battery/time_scale` runs the battery faster than real time.
//!
//! The world round it (`~world`, `miro_e::room::RoomConfig`: table edges, walls, obstacles, a
//! ball, sound sources) gives the cliff sensors, the sonar and the microphones their readings,
//! with `miro_e::sim`'s geometry and `miro_hearing::synth`'s sound; the body falls (and stops,
//! `fell=true` in the summary) if its centre goes over an edge.
//!
//! Publishes `/<robot>/sensors/{battery, touch_head, touch_body, odom, kinematic_joints, flags,
//! package, cliff, sonar}` at `~rate`, `/<robot>/sensors/mics` (40 blocks of 4 x 500 samples a
//! second, unless `~mics` is false), `person` (miro_rl_msgs/Person, while someone is there),
//! `ball` (miro_rl_msgs/Ball at `~ball_rate`, as the vision node would, when `~publish_ball`)
//! and `mock/summary` (std_msgs/String, latched, `key=value` pairs). Subscribes
//! `/<robot>/control/{cmd_vel, kinematic_joints, cosmetic_joints, illum}`, `motion_state` (what
//! the users watch), and for tests `mock/teleport` (geometry_msgs/Pose2D: puts the body there,
//! stopped, and starts the closest-approach figures afresh), `mock/set_ball`
//! (std_msgs/Float32MultiArray `[x, y]`, or `[]` to take the ball away) and `mock/pause`
//! (std_msgs/String: the sensor streams to hold back, comma-separated `cliff`, `sonar`, `odom`,
//! `battery` (sensors/battery; the sensors_package still carries it); empty resumes all). It
//! publishes `mock/ball` (std_msgs/Float32MultiArray `[x, y]`, `[]` for none, latched, on every
//! change) for mock_cameras, which draws the ball there.
//!
//! The microphones also hear the robot's own motors (`~motor_noise`, `miro_hearing::MotorNoise`):
//! a noise from inside the body whose level follows the body's speeds and the head joints' speed.

use std::path::Path;
use std::time::Instant;

use miro_e::behaviour::{Behaviour, DockConfig, Pose};
use miro_e::limits::{clamp_joints, COSMETIC_LEN, ILLUM_LEN, JOINT_DEFAULT};
use miro_e::room::{Room, RoomConfig, SoundKind, SoundSource};
use miro_e::sim::Mover;
use miro_e::world::{BatteryModel, Body, Touches, UserSchedule, Users};
use miro_hearing::{Motion, MotorNoise, RobotPose, Source, Synth, SynthConfig, BLOCK_SECONDS};
use miro_rl_core::persona::Persona;
use miro_rl_nodes::common::{self, param, Clock, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rosrust::{ros_info, ros_warn};

const FLAG_SIMULATOR: u32 = 1 << 15;
const FLAG_LOW_BATTERY: u32 = 1 << 21;
const LOW_BATTERY_VOLTAGE: f64 = 4.6;

struct Mock {
    clock: Clock,
    body: Body,
    users: Users,
    rng: Xoshiro256PlusPlus,
    joints: [f64; 4],
    room: Room,
    paused: Paused,
    refused: Refusals,
}

/// Sensor streams held back (`mock/pause`), to see what the bridge does without them.
#[derive(Debug, Default, Clone, Copy)]
struct Paused {
    cliff: bool,
    sonar: bool,
    odom: bool,
    battery: bool,
}

impl Paused {
    fn parse(s: &str) -> Result<Self, String> {
        let mut p = Paused::default();
        for w in s.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            match w {
                "cliff" => p.cliff = true,
                "sonar" => p.sonar = true,
                "odom" => p.odom = true,
                "battery" => p.battery = true,
                _ => return Err(format!("mock/pause: unknown stream {w:?} (cliff, sonar, odom, battery)")),
            }
        }
        Ok(p)
    }
}

fn summary(m: &Mock) -> String {
    let mut s = format!(
        "battery_hours={:.3} charge={:.4} lowest_charge={:.4} flat_seconds={:.1} at_dock={} x={:.3} y={:.3} theta={:.4} \
         head_yaw={:.4} fell={} falls={} edge_margin={:.4} sensor_margin={:.4} wall_clearance={:.4} rejected_controls={}",
        m.body.battery_time / 3600.0,
        m.body.charge,
        m.body.lowest_charge,
        m.body.flat_time,
        m.body.at_dock(),
        m.body.pose.x,
        m.body.pose.y,
        m.body.pose.theta,
        m.joints[2],
        m.room.fell,
        m.room.falls,
        m.room.edge_margin,
        m.room.sensor_margin,
        m.room.clearance,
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
    cliff: Topic<std_msgs::Float32MultiArray>,
    sonar: Topic<sensor_msgs::Range>,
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
            cliff: Topic::new(&s("cliff"), 10)?,
            sonar: Topic::new(&s("sonar"), 10)?,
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

fn header(frame: &str) -> std_msgs::Header {
    std_msgs::Header { stamp: rosrust::now(), frame_id: frame.into(), ..Default::default() }
}

/// The sound a source plays from `start` (seconds on the synth's clock).
fn sound(s: &SoundSource, start: f64, seed: u64) -> Source {
    let at = [s.x, s.y, s.z];
    match s.kind {
        SoundKind::Noise => Source::noise_burst(at, start, s.duration, s.level, seed),
        SoundKind::Voice => Source::voice(at, start, s.duration, s.level, s.f0),
    }
}

/// The microphones: 40 blocks a second of what MiRo-E's four microphones would hear at the
/// body's pose and head yaw (background noise plus the world's sound sources), on the synth's
/// own clock from the mock's start.
fn mics_loop(
    mock: Shared<Mock>,
    cfg: RoomConfig,
    motors: MotorNoise,
    seed: u64,
    topic: Topic<std_msgs::Int16MultiArray>,
) {
    let mut synth = Synth::new(SynthConfig { noise_rms: cfg.noise_rms, motors, ..SynthConfig::default() }, seed);
    let mut last_joints: Option<[f64; 4]> = None;
    let mut live: Vec<(f64, Source)> = Vec::new();
    let mut made = 0u64;
    let started = Instant::now();
    let mut rate = common::WallRate::new(1.0 / BLOCK_SECONDS);
    let layout = std_msgs::MultiArrayLayout {
        dim: vec![
            std_msgs::MultiArrayDimension { label: "channels".into(), size: 4, stride: 2000 },
            std_msgs::MultiArrayDimension { label: "samples".into(), size: 500, stride: 500 },
        ],
        data_offset: 0,
    };
    while rosrust::is_ok() {
        rate.sleep();
        let due = started.elapsed().as_secs_f64();
        // A late wake-up makes up the blocks it missed (a few at most; further behind, skip).
        if due - synth.time() > 0.25 {
            while synth.time() + BLOCK_SECONDS < due {
                synth.block(&[], &RobotPose::default());
            }
        }
        while synth.time() + BLOCK_SECONDS <= due + 1e-6 {
            let (t0, t1) = (synth.time(), synth.time() + BLOCK_SECONDS);
            for s in &cfg.sounds {
                for start in s.starts_between(t0, t1) {
                    made += 1;
                    live.push((start + s.duration + 0.2, sound(s, start, seed ^ made)));
                }
            }
            live.retain(|(end, _)| *end > t0);
            let (pose, linear, angular, joints) = {
                let m = mock.lock();
                let p = m.body.pose;
                (
                    RobotPose { x: p.x, y: p.y, theta: p.theta, head_yaw: m.joints[2] },
                    m.body.linear,
                    m.body.angular,
                    m.joints,
                )
            };
            // The fastest of lift, yaw and pitch since the last block.
            let joint_speed = last_joints
                .map_or(0.0, |q| (1..4).map(|i| (joints[i] - q[i]).abs()).fold(0.0, f64::max) / BLOCK_SECONDS);
            last_joints = Some(joints);
            synth.set_motion(Motion { linear, angular, joints: joint_speed });
            let sources: Vec<Source> = live.iter().map(|(_, s)| s.clone()).collect();
            let block = synth.block(&sources, &pose);
            topic.send(std_msgs::Int16MultiArray { layout: layout.clone(), data: block.to_vec() });
        }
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
    let world: RoomConfig = common::config_section("~world", "world")?;
    let publish_ball: bool = param("~publish_ball", false)?;
    let ball_rate: f64 = param("~ball_rate", 15.0)?;
    let mics: bool = param("~mics", true)?;
    let motor_noise: MotorNoise = param("~motor_noise", MotorNoise::default())?;
    motor_noise
        .check("motor_noise")
        .map_err(|problem| common::NodeError::BadParam { name: common::resolved("~motor_noise"), problem })?;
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
        room: Room::new(&world, start),
        paused: Paused::default(),
        refused: Refusals::default(),
    });
    let sensors = Sensors::new(&robot)?;
    let person_pub = Topic::<miro_rl_msgs::Person>::new("person", 10)?;
    let present_pub = Topic::<std_msgs::String>::latched("mock/present")?;
    let mut shown: Option<Option<String>> = None;
    let summary_pub = Topic::<std_msgs::String>::latched("mock/summary")?;
    let ball_pub = Topic::<miro_rl_msgs::Ball>::new("ball", 10)?;
    let world_ball_pub = Topic::<std_msgs::Float32MultiArray>::latched("mock/ball")?;
    let mut ball_shown: Option<Option<[f32; 2]>> = None;
    if mics {
        let topic = Topic::<std_msgs::Int16MultiArray>::new(&format!("/{robot}/sensors/mics"), 40)?;
        let (m, w) = (mock.clone(), world.clone());
        std::thread::spawn(move || mics_loop(m, w, motor_noise, seed, topic));
    }
    let m = mock.clone();
    let _teleport = rosrust::subscribe("mock/teleport", 5, move |p: geometry_msgs::Pose2D| {
        let mut m = m.lock();
        if !(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()) {
            m.refused.refuse(format_args!("mock/teleport to ({}, {}, {})", p.x, p.y, p.theta));
            return;
        }
        m.body.pose = Pose { x: p.x, y: p.y, theta: p.theta };
        let now = m.clock.now();
        m.body.command(0.0, 0.0, now);
        m.room.reset_margins();
        let (pose, joints) = (m.body.pose, m.joints);
        m.room.update(pose, joints, 0.0);
    })?;
    let m = mock.clone();
    let _set_ball = rosrust::subscribe("mock/set_ball", 5, move |b: std_msgs::Float32MultiArray| {
        let mut m = m.lock();
        match b.data[..] {
            [] => m.room.set_ball(None),
            [x, y] if x.is_finite() && y.is_finite() => m.room.set_ball(Some(Mover::at(x.into(), y.into()))),
            _ => m.refused.refuse(format_args!("mock/set_ball {:?} (expected [] or [x, y])", b.data)),
        }
    })?;
    let m = mock.clone();
    let _pause = rosrust::subscribe("mock/pause", 5, move |s: std_msgs::String| {
        let mut m = m.lock();
        match Paused::parse(&s.data) {
            Ok(p) => {
                ros_info!("mock: holding back {:?}", p);
                m.paused = p;
            }
            Err(e) => m.refused.refuse(e),
        }
    })?;

    let c = |t: &str| format!("/{robot}/control/{t}");
    let m = mock.clone();
    let _cmd = rosrust::subscribe(&c("cmd_vel"), 5, move |t: geometry_msgs::TwistStamped| {
        let mut m = m.lock();
        let now = m.clock.now();
        if !m.room.is_down() {
            m.body.command(t.twist.linear.x, t.twist.angular.z, now);
        }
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
            m.body.plugged = b == Behaviour::Docked;
            let now = m.clock.now();
            let Mock { users, rng, .. } = &mut *m;
            users.observe(s.action_seq, b, now, rng);
        }
    })?;

    let mut rate = common::WallRate::new(rate_hz.clamp(1.0, 1000.0));
    let dt = 1.0 / rate_hz.clamp(1.0, 1000.0);
    let person_every = (rate_hz / person_rate.clamp(0.1, rate_hz)).round().max(1.0) as u64;
    let ball_every = (rate_hz / ball_rate.clamp(0.1, rate_hz)).round().max(1.0) as u64;
    let mut tick = 0u64;
    while rosrust::is_ok() {
        rate.sleep();
        tick += 1;
        let mut m = mock.lock();
        let now = m.clock.now();
        if m.room.is_down() {
            m.body.linear = 0.0;
            m.body.angular = 0.0;
        }
        m.body.step(now, dt);
        let (pose, head) = (m.body.pose, m.joints);
        if m.room.update(pose, head, dt) {
            ros_warn!("mock: the robot went over the edge at ({:.2}, {:.2}) and fell", pose.x, pose.y);
        }
        let t = rosrust::now().seconds();
        let cliff = m.room.cliff(t);
        let sonar = m.room.sonar(t);
        let paused = m.paused;
        let ball = (publish_ball && tick % ball_every == 0).then(|| {
            let Mock { room, rng, .. } = &mut *m;
            let p = room.ball_percept(t, rng);
            miro_rl_msgs::Ball {
                header: header("head_caml_optical"),
                camera: p.map_or("left", |p| p.camera.label()).into(),
                seen: p.is_some(),
                bearing: p.map_or(0.0, |p| p.bearing as f32),
                elevation: p.map_or(0.0, |p| p.elevation as f32),
                range: p.and_then(|p| p.range_m).map_or(f32::NAN, |r| r as f32),
                score: if p.is_some() { 1.0 } else { 0.0 },
                ..Default::default()
            }
        });
        let Mock { users, rng, body, .. } = &mut *m;
        let touches: Touches = users.tick(now, rng);
        let voltage = body.voltage(rng);
        let charging = body.at_dock() && body.plugged && body.linear == 0.0 && body.angular == 0.0 && body.charge < 1.0;
        let battery = miro2_msg::BatteryState {
            header: header(""),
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
        odom.header = header("odom");
        odom.pose.pose.position.x = body.pose.x;
        odom.pose.pose.position.y = body.pose.y;
        odom.pose.pose.orientation.z = (body.pose.theta / 2.0).sin();
        odom.pose.pose.orientation.w = (body.pose.theta / 2.0).cos();
        odom.twist.twist.linear.x = body.linear;
        odom.twist.twist.angular.z = body.angular;
        let joints = sensor_msgs::JointState {
            header: header("base_link"),
            name: miro_e::limits::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: m.joints.to_vec(),
            ..Default::default()
        };
        let mut flags = FLAG_SIMULATOR;
        if voltage <= LOW_BATTERY_VOLTAGE {
            flags |= FLAG_LOW_BATTERY;
        }
        let package = miro2_msg::sensors_package {
            header: header(""),
            battery: battery.clone(),
            touch_head: std_msgs::UInt16 { data: touches.head },
            touch_body: std_msgs::UInt16 { data: touches.body },
            flags: std_msgs::UInt32 { data: flags },
            odom: odom.clone(),
            kinematic_joints: joints.clone(),
            ..Default::default()
        };
        let present = m.users.present().map(str::to_string);
        let world_ball = m.room.ball().map(|b| [b.x as f32, b.y as f32]);
        let summary_due = tick % (rate_hz as u64).max(1) == 0;
        let text = summary_due.then(|| summary(&m));
        drop(m);
        if !paused.battery {
            sensors.battery.send(battery);
        }
        sensors.head.send(std_msgs::UInt16 { data: touches.head });
        sensors.body.send(std_msgs::UInt16 { data: touches.body });
        if !paused.odom {
            sensors.odom.send(odom);
        }
        if !paused.cliff {
            sensors
                .cliff
                .send(std_msgs::Float32MultiArray { data: vec![cliff.left, cliff.right], ..Default::default() });
        }
        if !paused.sonar {
            sensors.sonar.send(sensor_msgs::Range {
                header: header("head_sonar"),
                radiation_type: sensor_msgs::Range::ULTRASOUND,
                field_of_view: 0.52,
                min_range: 0.03,
                max_range: 1.0,
                range: sonar.range,
            });
        }
        if let Some(b) = ball {
            ball_pub.send(b);
        }
        sensors.joints.send(joints);
        sensors.flags.send(std_msgs::UInt32 { data: flags });
        sensors.package.send(package);
        if ball_shown != Some(world_ball) {
            world_ball_pub.send(std_msgs::Float32MultiArray {
                data: world_ball.map_or(vec![], |b| b.to_vec()),
                ..Default::default()
            });
            ball_shown = Some(world_ball);
        }
        if shown.as_ref() != Some(&present) {
            present_pub.send(std_msgs::String { data: present.clone().unwrap_or_default() });
            shown = Some(present.clone());
        }
        if let (Some(id), true, true) = (present, publish_person, tick % person_every == 0) {
            person_pub.send(miro_rl_msgs::Person { header: header(""), id, confidence: 0.9 });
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
