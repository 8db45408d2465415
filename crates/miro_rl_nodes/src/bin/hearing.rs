//! hearing: MiRo-E's ears as a node. A thin shell over `miro_hearing::Hearing`: every
//! `sensors/mics` block goes in, sound events and levels come out.
//!
//! Subscribes `sensors/mics` (std_msgs/Int16MultiArray, 4 x 500 samples at 20 kHz,
//! channel-major L, R, C, T), `sensors/kinematic_joints` (the head's yaw, and whether the head
//! moves) and `sensors/odom` (whether the wheels move: motor noise). The names are relative:
//! the node runs in the robot's namespace, so they are MiRo-E's `/<robot>/sensors/...`; remap
//! them as usual.
//! Publishes `sound` (miro_rl_msgs/Sound, one per detected onset, stamped with the onset's ROS
//! time) and `audio_level` (miro_rl_msgs/AudioLevel, at `~level_rate`).
//!
//! Params: `~hearing` (miro_hearing::HearingConfig, every key optional, but `while_moving` and
//! `refine`, which rosrust cannot read inside a section; config/hearing.yaml), `~while_moving`
//! (`ignore`, the default, or `flag`),
//! `~level_rate` (Hz, default 10), `~max_jitter` (s, default 0.1: how far a block's arrival may
//! stray from 25 ms after the previous one before the stream counts as broken),
//! `~motors/wheel_speed` (m/s, default 0.01), `~motors/turn_speed` (rad/s, default 0.05),
//! `~motors/joint_speed` (rad/s, default 0.1): above these the robot's own motors count as
//! running (while they do, sound events are ignored or flagged, per `hearing.while_moving`).
//! A bad block (wrong length, saturated, a dead channel) is refused with a throttled warning
//! and counted in `audio_level.refused`.

use miro_hearing::{Event, Hearing, HearingConfig, Input, Motors, BLOCK_SECONDS};
use miro_rl_nodes::common::{self, param, Refusals, Shared, StartError, Topic};
use miro_rl_nodes::msgs::{miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs};
use rosrust::ros_info;

/// The blocks' timeline: MiRo-E's mics messages carry no stamp, and their arrival jitters by
/// milliseconds. A block that arrives within `max_jitter` of 25 ms after the previous one is
/// taken as the next 25 ms of audio (so the hearing sees a continuous stream); one that does
/// not (a gap, a restart) re-synchronises the timeline to its arrival, and the hearing sees the
/// break.
#[derive(Debug, Clone)]
struct BlockClock {
    max_jitter: f64,
    last: Option<f64>,
}

impl BlockClock {
    fn new(max_jitter: f64) -> Self {
        BlockClock { max_jitter, last: None }
    }

    /// The end time of a block that arrived at `arrival`.
    fn place(&mut self, arrival: f64) -> f64 {
        let t = match self.last {
            Some(last) => {
                let next = last + BLOCK_SECONDS;
                if (arrival - next).abs() <= self.max_jitter || arrival <= last {
                    next
                } else {
                    arrival
                }
            }
            None => arrival,
        };
        self.last = Some(t);
        t
    }
}

/// When the robot's own motors count as running.
#[derive(Debug, Clone, Copy)]
struct MotorThresholds {
    wheel_speed: f64,
    turn_speed: f64,
    joint_speed: f64,
}

struct Ears {
    hearing: Hearing,
    clock: BlockClock,
    thresholds: MotorThresholds,
    motors: Motors,
    /// The last sensed joints and their arrival time, for the head's speed.
    joints: Option<([f64; 3], f64)>,
    refused: Refusals,
    events: Vec<Event>,
    level_sum: [f64; 4],
    level_blocks: u32,
    level_every: u32,
    sound_pub: Topic<miro_rl_msgs::Sound>,
    level_pub: Topic<miro_rl_msgs::AudioLevel>,
}

fn stamp(t: f64) -> rosrust::Time {
    rosrust::Time::from_nanos((t * 1e9) as i64)
}

fn header(t: f64, frame: &str) -> std_msgs::Header {
    std_msgs::Header { stamp: stamp(t), frame_id: frame.into(), ..Default::default() }
}

impl Ears {
    fn set_motors(&mut self, m: Motors, now: f64) {
        if m != self.motors {
            self.motors = m;
            self.hearing.handle(Input::Motors(m), now, &mut self.events);
            self.flush(now);
        }
    }

    fn on_odom(&mut self, o: &nav_msgs::Odometry, now: f64) {
        let (v, w) = (o.twist.twist.linear.x, o.twist.twist.angular.z);
        if !(v.is_finite() && w.is_finite()) {
            self.refused.refuse(format_args!("odometry with a velocity of {v} m/s, {w} rad/s"));
            return;
        }
        let wheels = v.abs() > self.thresholds.wheel_speed || w.abs() > self.thresholds.turn_speed;
        self.set_motors(Motors { wheels_moving: wheels, ..self.motors }, now);
    }

    fn on_joints(&mut self, j: &sensor_msgs::JointState, now: f64) {
        if j.position.len() != 4 || j.position.iter().any(|p| !p.is_finite()) {
            self.refused.refuse(format_args!("kinematic_joints with positions {:?}", j.position));
            return;
        }
        let p = [j.position[1], j.position[2], j.position[3]];
        let moving = match self.joints {
            Some((q, t)) if now > t => {
                let speed = p.iter().zip(q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / (now - t);
                speed > self.thresholds.joint_speed
            }
            _ => self.motors.joints_moving,
        };
        self.joints = Some((p, now));
        self.hearing.handle(Input::HeadYaw(p[1]), now, &mut self.events);
        self.set_motors(Motors { joints_moving: moving, ..self.motors }, now);
        self.flush(now);
    }

    fn on_mics(&mut self, data: &[i16], arrival: f64) {
        let now = self.clock.place(arrival);
        self.hearing.handle(Input::Mics(data), now, &mut self.events);
        self.flush(now);
    }

    /// Publishes what the hearing said.
    fn flush(&mut self, now: f64) {
        for e in std::mem::take(&mut self.events) {
            match e {
                Event::Sound(s) => {
                    self.sound_pub.send(miro_rl_msgs::Sound {
                        header: header(s.t, "head"),
                        azimuth: s.azimuth_head as f32,
                        azimuth_body: s.azimuth as f32,
                        elevation: s.elevation.map_or(f32::NAN, |e| e as f32),
                        level: s.level as f32,
                        snr_db: s.snr_db as f32,
                        confidence: s.confidence as f32,
                        front_back_resolved: s.front_back_resolved,
                        during_motion: s.during_motion,
                    });
                }
                Event::Level { mean_abs, .. } => {
                    for (sum, v) in self.level_sum.iter_mut().zip(mean_abs) {
                        *sum += v;
                    }
                    self.level_blocks += 1;
                    if self.level_blocks >= self.level_every {
                        self.publish_level(now);
                    }
                }
                Event::Refused { reason, .. } => self.refused.refuse(format_args!("mics input: {reason}")),
            }
        }
    }

    fn publish_level(&mut self, now: f64) {
        let n = f64::from(self.level_blocks.max(1));
        let stats = self.hearing.stats();
        self.level_pub.send(miro_rl_msgs::AudioLevel {
            header: header(now, "head"),
            mean_abs: self.level_sum.map(|s| (s / n) as f32),
            background: self.hearing.background().sqrt() as f32,
            motors: self.motors.any(),
            blocks: stats.blocks,
            refused: stats.refused,
            sounds: stats.sounds,
        });
        self.level_sum = [0.0; 4];
        self.level_blocks = 0;
    }
}

fn positive(name: &str, v: f64) -> Result<f64, common::NodeError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(common::NodeError::BadParam {
            name: common::resolved(name),
            problem: format!("{v} is not a positive number"),
        })
    }
}

fn start() -> Result<(), StartError> {
    let mut cfg: HearingConfig = common::config_section("~hearing", "hearing")?;
    // rosrust's params cannot carry an enum inside a section: `~while_moving` is read on its own.
    let while_moving: String = param("~while_moving", "ignore".to_string())?;
    cfg.while_moving = match while_moving.as_str() {
        "ignore" => miro_hearing::WhileMoving::Ignore,
        "flag" => miro_hearing::WhileMoving::Flag,
        other => {
            return Err(common::NodeError::BadParam {
                name: common::resolved("~while_moving"),
                problem: format!("{other:?} is neither ignore nor flag"),
            }
            .into())
        }
    };
    let level_rate = positive("~level_rate", param("~level_rate", 10.0)?)?;
    let max_jitter = positive("~max_jitter", param("~max_jitter", 0.1)?)?;
    let thresholds = MotorThresholds {
        wheel_speed: positive("~motors/wheel_speed", param("~motors/wheel_speed", 0.01)?)?,
        turn_speed: positive("~motors/turn_speed", param("~motors/turn_speed", 0.05)?)?,
        joint_speed: positive("~motors/joint_speed", param("~motors/joint_speed", 0.1)?)?,
    };
    let level_every = ((1.0 / BLOCK_SECONDS / level_rate).round() as u32).max(1);
    ros_info!(
        "hearing on {}: onsets {} dB over the background, {} while the motors run, levels at {:.1} Hz",
        rosrust::name(),
        cfg.onset_threshold_db,
        if cfg.while_moving == miro_hearing::WhileMoving::Ignore { "ignored" } else { "flagged" },
        1.0 / BLOCK_SECONDS / f64::from(level_every)
    );
    let ears = Shared::new(Ears {
        hearing: Hearing::new(cfg),
        clock: BlockClock::new(max_jitter),
        thresholds,
        motors: Motors::default(),
        joints: None,
        refused: Refusals::default(),
        events: Vec::new(),
        level_sum: [0.0; 4],
        level_blocks: 0,
        level_every,
        sound_pub: Topic::new("sound", 20)?,
        level_pub: Topic::new("audio_level", 20)?,
    });
    let now = || rosrust::now().seconds();
    let e = ears.clone();
    let _mics = rosrust::subscribe("sensors/mics", 40, move |m: std_msgs::Int16MultiArray| {
        let t = now();
        e.lock().on_mics(&m.data, t)
    })?;
    let e = ears.clone();
    let _joints = rosrust::subscribe("sensors/kinematic_joints", 10, move |m: sensor_msgs::JointState| {
        let t = now();
        e.lock().on_joints(&m, t)
    })?;
    let e = ears.clone();
    let _odom = rosrust::subscribe("sensors/odom", 10, move |m: nav_msgs::Odometry| {
        let t = now();
        e.lock().on_odom(&m, t)
    })?;
    rosrust::spin();
    let stats = ears.lock().hearing.stats();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_that_arrive_with_jitter_make_a_continuous_timeline() {
        let mut c = BlockClock::new(0.1);
        assert_eq!(c.place(10.0), 10.0);
        // Arrivals 25 ms apart +- a few ms: exactly 25 ms apart on the timeline.
        let arrivals = [10.031, 10.047, 10.079, 10.098, 10.130];
        for (k, a) in arrivals.iter().enumerate() {
            let t = c.place(*a);
            assert!((t - (10.0 + 0.025 * (k + 1) as f64)).abs() < 1e-9, "{k}: {t}");
        }
        // Two blocks arriving at once (queued) still follow one another.
        let t1 = c.place(10.2);
        let t2 = c.place(10.2);
        assert!((t2 - t1 - 0.025).abs() < 1e-9);
    }

    #[test]
    fn a_gap_resynchronises_the_timeline() {
        let mut c = BlockClock::new(0.1);
        c.place(1.0);
        c.place(1.025);
        // Half a second of nothing: the next block is placed at its arrival (the hearing sees the gap).
        assert_eq!(c.place(1.6), 1.6);
        assert!((c.place(1.626) - 1.625).abs() < 1e-9);
    }
}
