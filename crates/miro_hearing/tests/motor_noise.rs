//! The robot's own motor noise (the synth's `MotorNoise`) against the hearing as the hearing node
//! runs it: config/hearing.yaml's `hearing:` section, and the node's rule for "the motors run"
//! (config/hearing.yaml `motors:`: wheels over 0.01 m/s or 0.05 rad/s, a head joint over 0.1 rad/s),
//! told to the hearing a little late, as odometry arrives after the audio it goes with.
//! Motor noise alone is never a sound; a clap during quiet motion (below those thresholds) is.

use miro_hearing::config::HearingFile;
use miro_hearing::synth::level_for_snr;
use miro_hearing::{
    Event, Hearing, Input, Motion, MotorThresholds, Motors, RobotPose, Sound, Source, Synth, SynthConfig, BLOCK_SECONDS,
};
use miro_rl_core::time::RosTime;

/// The mock's background noise (config/mock.yaml world.noise_rms).
const NOISE: f64 = 60.0;

/// config/hearing.yaml's `hearing:` section (the file also holds the node's own keys).
fn node_config() -> HearingFile {
    let text = include_str!("../../../config/hearing.yaml");
    let mut section = String::from("hearing:\n");
    let mut inside = false;
    for line in text.lines() {
        if line.starts_with("hearing:") {
            inside = true;
        } else if inside && line.starts_with("  ") {
            section.push_str(line);
            section.push('\n');
        } else if inside && !line.trim().is_empty() {
            inside = false;
        }
    }
    miro_rl_core::config::from_yaml(&section, "config/hearing.yaml").expect("config/hearing.yaml's hearing section")
}

/// The hearing node's rule (its `~motors` thresholds, config/hearing.yaml `motors:`, the defaults).
fn motors_of(m: &Motion) -> Motors {
    let th = MotorThresholds::default();
    Motors { wheels_moving: th.wheels_moving(m.linear, m.angular), joints_moving: th.joints_moving(m.joints) }
}

struct Run {
    sounds: Vec<Sound>,
    /// Highest motor noise level reached, counts RMS.
    peak_motor: f64,
}

/// `seconds` of audio with the robot moving as `motion(t)` says; the hearing is told the motors'
/// state `lag` s late (None: never told), and the head yaw every block.
fn run(
    seconds: f64,
    motion: impl Fn(f64) -> Motion,
    lag: Option<f64>,
    sources: &[Source],
    yaw: impl Fn(f64) -> f64,
    seed: u64,
) -> Run {
    let cfg = node_config().hearing;
    let mut hearing = Hearing::new(cfg);
    let mut synth = Synth::new(SynthConfig { noise_rms: NOISE, ..SynthConfig::default() }, seed);
    let mut events = Vec::new();
    let mut told = Motors::default();
    let mut peak_motor: f64 = 0.0;
    while synth.time() < seconds {
        let t = synth.time();
        synth.set_motion(motion(t));
        if let Some(lag) = lag {
            let m = motors_of(&motion((t - lag).max(0.0)));
            if m != told {
                told = m;
                hearing.handle(Input::Motors(m), RosTime::from_secs(t), &mut events);
            }
        }
        let pose = RobotPose { head_yaw: yaw(t), ..RobotPose::default() };
        hearing.handle(Input::HeadYaw(pose.head_yaw), RosTime::from_secs(t), &mut events);
        let block = synth.block(sources, &pose);
        peak_motor = peak_motor.max(synth.motor_level());
        hearing.handle(Input::Mics(&block), RosTime::from_secs(synth.now()), &mut events);
    }
    let sounds = events.iter().filter_map(|e| if let Event::Sound(s) = e { Some(s.clone()) } else { None }).collect();
    Run { sounds, peak_motor }
}

/// A robot that plays: drives off, turns, stops, scans its head, starts again harder.
fn busy(t: f64) -> Motion {
    let phase = t % 4.0;
    let k = 1.0 + (t / 4.0).floor() * 0.5; // each round faster
    match phase {
        p if p < 1.0 => Motion { linear: 0.1 * k, ..Motion::default() },
        p if p < 1.6 => Motion { angular: 0.8 * k, ..Motion::default() },
        p if p < 2.2 => Motion::default(),
        p if p < 3.4 => Motion { joints: 0.6 * k * (3.0 * p).cos().abs().max(0.2), ..Motion::default() },
        _ => Motion::default(),
    }
}

#[test]
fn motor_noise_alone_is_never_a_sound() {
    // The premise: this much motor noise, with nobody telling the hearing that the motors run,
    // is heard as sounds (so the motors input is what keeps them out).
    let untold = run(16.0, busy, None, &[], |_| 0.0, 1);
    assert!(untold.peak_motor > 10.0 * NOISE, "motor noise peaked at {:.0} counts", untold.peak_motor);
    assert!(untold.sounds.len() >= 3, "unflagged motor noise made only {} sounds", untold.sounds.len());
    // Told (up to 40 ms late: odometry at 50 Hz after the audio): nothing.
    for (lag, seed) in [(0.0, 2), (0.02, 3), (0.04, 4)] {
        let told = run(16.0, busy, Some(lag), &[], |_| 0.0, seed);
        assert!(told.sounds.is_empty(), "lag {lag} s: motor noise heard as {:?}", told.sounds);
    }
}

#[test]
fn a_clap_during_quiet_motion_is_heard() {
    // The head turns slowly (0.08 rad/s, under the 0.1 rad/s threshold: the motors count as quiet)
    // and the body creeps (5 mm/s); a clap 1.5 m away, 40 degrees left, 20 dB over the background.
    let quiet = |_t: f64| Motion { linear: 0.005, angular: 0.0, joints: 0.08 };
    let yaw = |t: f64| 0.08 * t;
    let h = miro_hearing::MicArray::miro_e().ear_height();
    let at = RobotPose::default().point_at(40f64.to_radians(), 1.5, h);
    let clap_at = 3.0 + 7.0 * BLOCK_SECONDS;
    let clap = Source::noise_burst(at, clap_at, 0.15, level_for_snr(20.0, NOISE, 1.5), 9);
    let alone = run(5.0, quiet, Some(0.02), &[], yaw, 5);
    assert!(alone.sounds.is_empty(), "quiet motion alone heard as {:?}", alone.sounds);
    assert!(alone.peak_motor > 0.0, "no motor noise at all");
    let with_clap = run(5.0, quiet, Some(0.02), std::slice::from_ref(&clap), yaw, 5);
    assert_eq!(with_clap.sounds.len(), 1, "{:?}", with_clap.sounds);
    let s = &with_clap.sounds[0];
    assert!((s.t.secs() - clap_at).abs() < 0.05, "onset at {} for a clap at {clap_at}", s.t);
    assert!((s.azimuth.to_degrees() - 40.0).abs() < 10.0, "azimuth {} deg", s.azimuth.to_degrees());
    assert!(!s.during_motion);
}

#[test]
fn a_clap_while_the_motors_are_loud_is_ignored() {
    // As MiRo's demo does: with `while_moving: ignore` a clap while the wheels drive is dropped.
    let driving = |_t: f64| Motion { linear: 0.2, ..Motion::default() };
    let h = miro_hearing::MicArray::miro_e().ear_height();
    let at = RobotPose::default().point_at(0.5, 1.5, h);
    let clap = Source::noise_burst(at, 3.0, 0.15, level_for_snr(20.0, NOISE, 1.5), 9);
    let r = run(5.0, driving, Some(0.02), std::slice::from_ref(&clap), |_| 0.0, 6);
    assert!(r.sounds.is_empty(), "{:?}", r.sounds);
}
