//! mock_miro: stands in for a MiRo-E (and the people round it) with the robot's own topic
//! names, types and rates. Wiring only: the body, battery, scripted users, world and
//! microphones are `miro_mock`'s (sans-IO); this node feeds it the controls, ticks it at
//! `~rate` on the wall clock and publishes each tick's `miro_mock::Frame`.
//!
//! Publishes `/<robot>/sensors/{battery, touch_head, touch_body, odom, kinematic_joints, flags,
//! package, cliff, sonar, mics}`, `person` (while someone is there, unless `~publish_person` is
//! false), `ball` (when `~publish_ball`), `mock/present`, `mock/ball` and `mock/summary`
//! (latched). Subscribes `/<robot>/control/{cmd_vel, kinematic_joints, cosmetic_joints, illum}`,
//! `motion_state` (what the users watch) and the test hooks `mock/teleport`, `mock/set_ball`,
//! `mock/pause`. The mock does not publish `battery_voltage` (the bridge does, from
//! `sensors/battery`). Topics and params: `miro_rl_nodes::iface::mock_miro` (config/mock.yaml,
//! config/dock.yaml).

use std::path::Path;

use miro_mock::{Due, MicState, Mics, Mock, Refusal, Ticks};
use miro_rl_core::persona::Persona;
use miro_rl_nodes::common::{self, Clock, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::iface::{mock_miro::Params, topics};
use miro_rl_nodes::msgs::std_msgs;
use rosrust::{ros_info, ros_warn};

mod out;

use out::Out;

struct Node {
    mock: Mock,
    clock: Clock,
    warn: Refusals,
}

impl Node {
    fn check<T>(&mut self, r: Result<T, Refusal>) -> Option<T> {
        r.map_err(|e| self.warn.refuse(e)).ok()
    }
}

/// The microphones' thread: the blocks as they fall due on its own wall clock.
fn mics_loop(node: Shared<Node>, mut mics: Mics, clock: Clock, topic: Topic<std_msgs::Int16MultiArray>) {
    let dim = |label: &str, size, stride| std_msgs::MultiArrayDimension { label: label.into(), size, stride };
    let layout =
        std_msgs::MultiArrayLayout { dim: vec![dim("channels", 4, 2000), dim("samples", 500, 500)], data_offset: 0 };
    let mut rate = common::WallRate::new(1.0 / miro_hearing::BLOCK_SECONDS);
    while rosrust::is_ok() {
        rate.sleep();
        while mics.due(clock.wall()) {
            let state: MicState = node.lock().mock.mic_state();
            let data = mics.block(state).to_vec();
            topic.send(std_msgs::Int16MultiArray { layout: layout.clone(), data });
        }
    }
}

fn start() -> Result<(), StartError> {
    let p: Params = common::node_params()?;
    let robot = common::robot_name()?;
    let personas = p
        .personas
        .iter()
        .map(|f| miro_rl_store::load_config::<Persona>(Path::new(f)))
        .collect::<Result<Vec<_>, _>>()?;
    ros_info!(
        "mock MiRo-E /{robot}: sensors at {} Hz, battery x{} real time, users: {}",
        p.rate,
        p.battery.time_scale,
        personas.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    let mock = Mock::new(p.battery.clone(), p.dock, p.start_pose, personas, p.users.clone(), &p.world, p.seed);
    let node = Shared::new(Node { mock, clock: Clock::start(), warn: Refusals::default() });
    let mut out = Out::new(&robot)?;
    if p.mics {
        let topic = Topic::declared(&topics::SENSOR_MICS, &robot, 40)?;
        let clock = Clock::start();
        let mics = Mics::new(&p.world, p.motor_noise, p.seed, clock.wall());
        let n = node.clone();
        std::thread::spawn(move || mics_loop(n, mics, clock, topic));
    }
    let n = node.clone();
    let _teleport = common::subscribe(&topics::MOCK_TELEPORT, &robot, 5, move |q| {
        let mut n = n.lock();
        let now = n.clock.wall();
        let r = n.mock.teleport(q.x, q.y, q.theta, now);
        n.check(r);
    })?;
    let n = node.clone();
    let _set_ball = common::subscribe(&topics::MOCK_SET_BALL, &robot, 5, move |b| {
        let mut n = n.lock();
        let r = n.mock.set_ball(&b.data);
        n.check(r);
    })?;
    let n = node.clone();
    let _pause = common::subscribe(&topics::MOCK_PAUSE, &robot, 5, move |s| {
        let mut n = n.lock();
        let r = n.mock.pause(&s.data);
        if let Some(p) = n.check(r) {
            ros_info!("mock: holding back {p:?}");
        }
    })?;
    let n = node.clone();
    let _cmd = common::subscribe(&topics::CONTROL_CMD_VEL, &robot, 5, move |t| {
        let mut n = n.lock();
        let now = n.clock.wall();
        n.mock.cmd_vel(t.twist.linear.x, t.twist.angular.z, now);
    })?;
    let n = node.clone();
    let _joints = common::subscribe(&topics::CONTROL_JOINTS, &robot, 5, move |j| {
        let mut n = n.lock();
        let r = n.mock.control_joints(&j.position);
        n.check(r);
    })?;
    let n = node.clone();
    let _cosmetic = common::subscribe(&topics::CONTROL_COSMETIC, &robot, 5, move |v| {
        let mut n = n.lock();
        let r = n.mock.cosmetic(v.data.len());
        n.check(r);
    })?;
    let n = node.clone();
    let _illum = common::subscribe(&topics::CONTROL_ILLUM, &robot, 5, move |v| {
        let mut n = n.lock();
        let r = n.mock.illum(v.data.len());
        n.check(r);
    })?;
    let n = node.clone();
    let _motion = common::subscribe(&topics::MOTION_STATE, &robot, 10, move |s| {
        let mut n = n.lock();
        let now = n.clock.wall();
        n.mock.motion_state(&s.behaviour, s.action_seq, now);
    })?;

    let mut rate = common::WallRate::new(p.rate);
    let mut ticks = Ticks::new(p.rate, p.person_rate, p.ball_rate);
    while rosrust::is_ok() {
        rate.sleep();
        let due: Due = ticks.tick();
        let t = common::ros_time();
        let (frame, summary) = {
            let mut n = node.lock();
            let now = n.clock.wall();
            let frame = n.mock.step(now, t, 1.0 / p.rate, p.publish_ball && due.ball);
            (frame, due.summary.then(|| n.mock.summary()))
        };
        if frame.fell {
            ros_warn!("mock: the robot went over the edge at ({:.2}, {:.2}) and fell", frame.pose.x, frame.pose.y);
        }
        out.publish(frame, t, p.publish_person && due.person, summary);
    }
    ros_info!("mock summary: {}", node.lock().mock.summary());
    Ok(())
}

fn main() {
    common::run("mock_miro", start);
}
