//! miro_bridge: the only node that knows MiRo-E's topics. Turns the robot's sensors into the
//! suite's topics (the stamped battery voltage, touch events), carries out the learners'
//! decisions as closed-loop behaviours (`miro_e::arbiter` picks the behaviour,
//! `miro_e::controller` runs it, safety last) on the robot's control topics, and reports what the
//! robot is doing. Params, topics: `miro_rl_nodes::iface::miro_bridge`; message work:
//! `miro_rl_nodes::bridge`. Wall time (the node's monotonic clock) drives the controller, the
//! touch debounce and the action timeout; robot (ROS) time stamps what it publishes.

use miro_e::arbiter::Arbiter;
use miro_e::controller::{Controller, Input};
use miro_e::touch::{TouchDecoder, TouchEvent, UndefinedBits};
use miro_e::vocab::{EnergyAction, EngageAction, Feed, StatusEvent, Vocab};
use miro_rl_core::freshness::Freshness;
use miro_rl_core::time::WallTime;
use miro_rl_nodes::bridge::{self, Outputs, Percepts, Report};
use miro_rl_nodes::common::{self, input_stamp, ros_time, Clock, Refusals, Shared, StartError};
use miro_rl_nodes::iface::{miro_bridge::Params, topics as t};
use miro_rl_nodes::msgs::{miro2_msg, miro_rl_msgs};
use rosrust::ros_info;

struct Bridge {
    clock: Clock,
    touch: TouchDecoder,
    ctl: Controller,
    arbiter: Arbiter,
    report: Report,
    /// The motion state changed since it was last published.
    motion_changed: bool,
    refused: Refusals,
    /// The ages of the decisions acted on and of the percepts (wall clock; ages only).
    fresh: Freshness<Feed, WallTime>,
    out: Outputs,
}

impl Bridge {
    fn on_battery(&mut self, m: &miro2_msg::BatteryState) {
        match bridge::voltage(m, input_stamp(m.header.stamp, "battery reading")) {
            Ok(v) => self.out.voltage.send(v),
            Err(e) => self.refused.refuse(e),
        }
    }

    fn publish_touch(&mut self, r: Result<Option<TouchEvent>, UndefinedBits>) {
        match r {
            Ok(Some(e)) => self.out.touch.send(bridge::touch_event(e, ros_time())),
            Ok(None) => {}
            Err(e) => self.refused.refuse(format_args!("touch reading: {e}")),
        }
    }

    fn on_touch(&mut self, head: bool, bits: u16) {
        let now = self.clock.wall();
        let r = if head { self.touch.head(bits, now) } else { self.touch.body(bits, now) };
        self.publish_touch(r);
    }

    /// Hands the controller one input that arrived now (`Err`: a message it cannot be made of).
    fn feed(&mut self, input: Result<Input, String>) {
        match input {
            Ok(i) => self.feed_at(i, self.clock.wall()),
            Err(e) => self.refused.refuse(e),
        }
    }

    /// Hands the controller one input at `now` and reports what it answered.
    fn feed_at(&mut self, input: Input, now: WallTime) {
        let mut events = Vec::new();
        self.ctl.handle(input, now, &mut events);
        for e in &events {
            bridge::log(e);
            match self.report.note(e) {
                Ok(kind) => {
                    self.motion_changed |= kind == StatusEvent::Activity;
                    self.publish_status(kind, now);
                }
                Err(refused) => self.refused.refuse(refused),
            }
        }
    }

    fn publish_status(&self, event: StatusEvent, now: WallTime) {
        self.out.status.send(bridge::status(&self.ctl, &self.report, &self.fresh, event, now, ros_time()));
    }

    /// A valid message of `feed` arrived now (its age on BehaviourStatus).
    fn seen(&mut self, feed: Feed) {
        self.fresh.seen(feed, self.clock.wall(), &mut Vec::new());
    }

    /// One percept message: its inputs handed over, its feed refreshed when valid.
    fn on_percepts(&mut self, feed: Feed, p: Result<Percepts, String>) {
        match p {
            Ok(p) => {
                if p.fresh {
                    self.seen(feed);
                }
                p.inputs.into_iter().for_each(|i| self.feed(Ok(i)));
            }
            Err(e) => self.refused.refuse(e),
        }
    }

    fn on_decision(&mut self, m: &miro_rl_msgs::EnergyDecision) {
        match EnergyAction::parse_text(&m.action) {
            Ok(a) => {
                self.seen(Feed::EnergyDecision);
                self.arbiter.decision(a);
                self.frame(self.clock.wall(), false);
            }
            Err(e) => self.refused.refuse(format_args!("energy decision: {e}")),
        }
    }

    fn on_action(&mut self, m: &miro_rl_msgs::EngagementAction) {
        match EngageAction::parse_text(&m.action) {
            Ok(a) => {
                self.seen(Feed::EngagementAction);
                let now = self.clock.wall();
                self.arbiter.action(m.seq, a, now);
                self.frame(now, false);
            }
            Err(e) => self.refused.refuse(format_args!("engagement action: {e}")),
        }
    }

    /// The control tick: ends body contacts whose release has lasted, then one frame.
    fn tick(&mut self, report: bool, status: bool) {
        let now = self.clock.wall();
        let ended = self.touch.poll(now);
        self.publish_touch(Ok(ended));
        self.frame(now, report);
        if status {
            self.publish_status(StatusEvent::Status, now);
        }
    }

    /// One control frame: the arbiter picks the behaviour and says whether to (re)start it, the
    /// controller's (safe) frame goes out, and the motion state when it changed or `report`
    /// asks. Runs on the control tick, and at once when a new decision or action arrives.
    fn frame(&mut self, now: WallTime, report: bool) {
        let choice = self.arbiter.frame(now, self.ctl.behaviour(), self.ctl.at_dock());
        if choice.restart {
            self.report.restarted();
            self.feed_at(Input::SetBehaviour(choice.behaviour), now);
        }
        self.feed_at(Input::Tick, now);
        let frame = self.ctl.control(now);
        self.out.control.send(&frame, ros_time());
        if choice.restart || report || self.motion_changed {
            self.motion_changed = false;
            self.out.motion.send(bridge::motion_state(&self.ctl, &self.arbiter, ros_time()));
        }
    }
}

fn start() -> Result<(), StartError> {
    common::moved("~controller/dock", "~dock")?;
    let params: Params = common::node_params()?;
    let robot = common::robot_name()?;
    // Checked already by `Params::validate`; an error here would still name its param.
    let config = |e: miro_rl_core::config::ConfigError| common::NodeError::BadParam {
        name: common::resolved(&format!("~{}", e.key.replace('.', "/"))),
        problem: e.problem,
    };
    let clock = Clock::start();
    let node = Shared::new(Bridge {
        touch: TouchDecoder::new(params.touch.clone()),
        ctl: Controller::new(params.controller_config()).map_err(config)?,
        arbiter: Arbiter::new(params.arbiter_config()).map_err(config)?,
        report: Report::default(),
        motion_changed: false,
        refused: Refusals::default(),
        fresh: Freshness::new(WallTime::from_secs(0.0), &bridge::ages_only())?,
        out: Outputs::new(&robot)?,
        clock,
    });
    // Each callback takes the node's state; the subscribers live as long as `start`.
    macro_rules! on {
        ($spec:expr, $queue:expr, |$b:ident, $m:ident| $body:expr) => {{
            let node = node.clone();
            common::subscribe(&$spec, &robot, $queue, move |$m| {
                let mut $b = node.lock();
                $body
            })?
        }};
    }
    let stamp = |h: &miro_rl_nodes::msgs::std_msgs::Header, what| input_stamp(h.stamp, what);
    let _subscribers = [
        on!(t::SENSOR_BATTERY, 10, |b, m| b.on_battery(&m)),
        on!(t::SENSOR_TOUCH_HEAD, 50, |b, m| b.on_touch(true, m.data)),
        on!(t::SENSOR_TOUCH_BODY, 50, |b, m| b.on_touch(false, m.data)),
        on!(t::SENSOR_ODOM, 5, |b, m| b.feed(Ok(Input::Odom(bridge::odom(&m, stamp(&m.header, "odometry")))))),
        on!(t::SENSOR_JOINTS, 5, |b, m| b.feed(bridge::joints(&m, stamp(&m.header, "joints")).map(Input::Joints))),
        on!(t::SENSOR_CLIFF, 5, |b, m| b.feed(bridge::cliff(&m, ros_time()).map(Input::Cliff))),
        on!(t::SENSOR_SONAR, 5, |b, m| b.feed(Ok(Input::Sonar(bridge::sonar(&m, stamp(&m.header, "sonar")))))),
        on!(t::BALL, 10, |b, m| b.on_percepts(Feed::Ball, bridge::ball_inputs(&m, stamp(&m.header, "ball")))),
        on!(t::FACES, 10, |b, m| b.on_percepts(Feed::Faces, bridge::face_inputs(&m, stamp(&m.header, "faces")))),
        on!(t::SOUND, 10, |b, m| b.on_percepts(Feed::Sound, Ok(bridge::sound_inputs(&m, stamp(&m.header, "sound"))))),
        on!(t::ENERGY_DECISION, 10, |b, m| b.on_decision(&m)),
        on!(t::ENGAGEMENT_ACTION, 10, |b, m| b.on_action(&m)),
    ];
    let b = node.clone();
    bridge::watch_master(params.master_period, move |answered| b.lock().feed(Ok(Input::Master(answered))));
    ros_info!("bridging /{robot}: closed-loop control at {} Hz", params.control_rate);

    let mut rate = common::WallRate::new(params.control_rate);
    let (motion_every, status_every) = (params.every(params.motion_rate), params.every(params.status_rate));
    let mut tick = 0u64;
    while rosrust::is_ok() {
        rate.sleep();
        tick += 1;
        node.lock().tick(tick.is_multiple_of(motion_every), tick.is_multiple_of(status_every));
    }
    // Leave the robot standing still.
    node.lock().out.control.cmd_vel.send(bridge::twist(0.0, 0.0, ros_time()));
    Ok(())
}

fn main() {
    common::run("miro_bridge", start);
}
