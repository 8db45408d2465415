//! hearing: MiRo-E's ears as a node. Wiring only: every input goes to `miro_hearing::Ears` (the
//! block clock, the motors' state and the hearing, sans-IO) with its arrival in ROS time, and
//! what comes out is published.
//!
//! Subscribes `sensors/mics` (std_msgs/Int16MultiArray, 4 x 500 samples at 20 kHz,
//! channel-major L, R, C, T), `sensors/kinematic_joints` (the head's yaw, and whether the head
//! moves) and `sensors/odom` (whether the wheels move: motor noise). The names are relative:
//! the node runs in the robot's namespace, so they are MiRo-E's `/<robot>/sensors/...`; remap
//! them as usual. Publishes `sound` (miro_rl_msgs/Sound, one per detected onset, stamped with
//! the onset's ROS time) and `audio_level` (miro_rl_msgs/AudioLevel, at `~level_rate`).
//!
//! Params: `miro_rl_nodes::iface::hearing::Params` (config/hearing.yaml holds the defaults):
//! `~level_rate`, `~max_jitter`, `~motors/{wheel_speed, turn_speed, joint_speed}` and
//! `~hearing/...` (`miro_hearing::HearingConfig`, `while_moving: ignore | flag` among them).
//! A bad block (wrong length, saturated, a dead channel) or bad motor feedback is refused with
//! a throttled warning and counted in `audio_level.refused`.

use miro_hearing::{EarInput, Ears, Heard, LevelReport, Sound, WhileMoving};
use miro_rl_nodes::common::{self, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::iface::hearing::Params;
use miro_rl_nodes::iface::topics;
use miro_rl_nodes::msgs::miro_rl_msgs;
use rosrust::ros_info;

/// The frame the sounds' directions and the levels are in.
const FRAME: &str = "head";

struct Node {
    ears: Ears,
    refused: Refusals,
    out: Vec<Heard>,
    sound_pub: Topic<miro_rl_msgs::Sound>,
    level_pub: Topic<miro_rl_msgs::AudioLevel>,
}

impl Node {
    /// One input, arrived now: into the ears, and what they heard out.
    fn handle(&mut self, input: EarInput<'_>) {
        self.ears.handle(input, common::ros_time(), &mut self.out);
        for heard in std::mem::take(&mut self.out) {
            match heard {
                Heard::Sound(s) => self.sound_pub.send(sound_msg(&s)),
                Heard::Level(l) => self.level_pub.send(level_msg(&l)),
                Heard::Refused(r) => self.refused.refuse(r),
            }
        }
    }
}

fn sound_msg(s: &Sound) -> miro_rl_msgs::Sound {
    miro_rl_msgs::Sound {
        header: common::header(s.t, FRAME),
        azimuth: s.azimuth_head as f32,
        azimuth_body: s.azimuth as f32,
        elevation: s.elevation.map_or(f32::NAN, |e| e as f32),
        level: s.level as f32,
        snr_db: s.snr_db as f32,
        confidence: s.confidence as f32,
        front_back_resolved: s.front_back_resolved,
        during_motion: s.during_motion,
    }
}

fn level_msg(l: &LevelReport) -> miro_rl_msgs::AudioLevel {
    miro_rl_msgs::AudioLevel {
        header: common::header(l.t, FRAME),
        mean_abs: l.mean_abs.map(|m| m as f32),
        background: l.background as f32,
        motors: l.motors,
        blocks: l.stats.blocks,
        refused: l.stats.refused,
        sounds: l.stats.sounds,
    }
}

fn start() -> Result<(), StartError> {
    let p: Params = common::node_params()?;
    let ears = Ears::new(p.hearing.clone(), p.motors, p.max_jitter, p.level_rate);
    ros_info!(
        "hearing on {}: onsets {} dB over the background, {} while the motors run, levels at {:.1} Hz",
        rosrust::name(),
        p.hearing.onset_threshold_db,
        if p.hearing.while_moving == WhileMoving::Ignore { "ignored" } else { "flagged" },
        ears.level_hz()
    );
    let node = Shared::new(Node {
        ears,
        refused: Refusals::default(),
        out: Vec::new(),
        sound_pub: Topic::declared(&topics::SOUND, "", 20)?,
        level_pub: Topic::declared(&topics::AUDIO_LEVEL, "", 20)?,
    });
    // The topics are relative (the node runs in the robot's namespace): no robot name needed.
    let n = node.clone();
    let _mics = common::subscribe(&topics::MICS, "", 40, move |m| n.lock().handle(EarInput::Mics(&m.data)))?;
    let n = node.clone();
    let _joints =
        common::subscribe(&topics::JOINTS_RELATIVE, "", 10, move |j| n.lock().handle(EarInput::Joints(&j.position)))?;
    let n = node.clone();
    let _odom = common::subscribe(&topics::ODOM_RELATIVE, "", 10, move |o| {
        let (linear, angular) = (o.twist.twist.linear.x, o.twist.twist.angular.z);
        n.lock().handle(EarInput::Odometry { linear, angular })
    })?;
    rosrust::spin();
    let stats = node.lock().ears.stats();
    ros_info!(
        "hearing: {} blocks, {} refused, {} onsets, {} sounds ({} ignored while moving, {} below min_confidence)",
        stats.blocks,
        stats.refused,
        stats.onsets,
        stats.sounds,
        stats.ignored_moving,
        stats.low_confidence
    );
    Ok(())
}

fn main() {
    common::run("hearing", start);
}
