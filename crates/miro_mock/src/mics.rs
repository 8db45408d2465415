//! The mock's microphones: 40 blocks a second of what MiRo-E's four microphones would hear at
//! the body's pose and head yaw (background noise, the world's sound sources as they sound, and
//! the robot's own motors), on the synth's timeline from the mock's start.

use miro_e::limits::JOINT_DEFAULT;
use miro_hearing::{Motion, MotorNoise, RobotPose, Source, Synth, SynthConfig, BLOCK_LEN, BLOCK_SECONDS};
use miro_rl_core::time::WallTime;

use crate::room::{RoomConfig, SoundKind, SoundSource};

/// Further behind than this, the microphones skip the blocks they missed (as silence no one
/// hears) rather than make them all at once.
pub const MAX_BEHIND: f64 = 0.25;

/// Seconds a source is kept after its sound ends (the echo's tail).
const TAIL: f64 = 0.2;

/// The body as the microphones hear from it, read for each block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MicState {
    /// The body's pose on the odometry frame, and the head's yaw.
    pub pose: RobotPose,
    /// Forward m/s and turn rad/s.
    pub linear: f64,
    pub angular: f64,
    /// The head joints: tilt, lift, yaw, pitch (rad).
    pub joints: [f64; 4],
}

impl Default for MicState {
    fn default() -> Self {
        MicState { pose: RobotPose::default(), linear: 0.0, angular: 0.0, joints: JOINT_DEFAULT }
    }
}

/// The sound a source plays from `start` (seconds on the synth's timeline).
fn sound(s: &SoundSource, start: f64, seed: u64) -> Source {
    let at = [s.x, s.y, s.z];
    match s.kind {
        SoundKind::Noise => Source::noise_burst(at, start, s.duration, s.level, seed),
        SoundKind::Voice => Source::voice(at, start, s.duration, s.level, s.f0),
    }
}

/// The microphones. Their timeline starts at wall time `start` (the node's clock).
pub struct Mics {
    synth: Synth,
    sounds: Vec<SoundSource>,
    seed: u64,
    start: WallTime,
    /// Sounds playing (or still echoing): the time they end, and the source.
    live: Vec<(f64, Source)>,
    /// Sounds started so far (each noise burst gets its own seed).
    made: u64,
    last_joints: Option<[f64; 4]>,
}

impl Mics {
    /// The microphones in `world` (validated), hearing the motors as `motors` says.
    pub fn new(world: &RoomConfig, motors: MotorNoise, seed: u64, start: WallTime) -> Self {
        Mics {
            synth: Synth::new(SynthConfig { noise_rms: world.noise_rms, motors, ..SynthConfig::default() }, seed),
            sounds: world.sounds.clone(),
            seed,
            start,
            live: Vec::new(),
            made: 0,
            last_joints: None,
        }
    }

    /// Start of the next block, seconds on the microphones' timeline.
    pub fn time(&self) -> f64 {
        self.synth.time()
    }

    /// Whether a block is due at wall time `now` (make it with [`Mics::block`] and ask again).
    /// Further than [`MAX_BEHIND`] behind, the missed blocks are skipped first.
    pub fn due(&mut self, now: WallTime) -> bool {
        let due = now - self.start;
        if due - self.synth.time() > MAX_BEHIND {
            while self.synth.time() + BLOCK_SECONDS < due {
                self.synth.block(&[], &RobotPose::default());
            }
        }
        self.synth.time() + BLOCK_SECONDS <= due + 1e-6
    }

    /// The next block (channel-major L, R, C, T) with the body as `state` says.
    pub fn block(&mut self, state: MicState) -> [i16; BLOCK_LEN] {
        let (t0, t1) = (self.synth.time(), self.synth.time() + BLOCK_SECONDS);
        for s in &self.sounds {
            for start in s.starts_between(t0, t1) {
                self.made += 1;
                self.live.push((start + s.duration + TAIL, sound(s, start, self.seed ^ self.made)));
            }
        }
        self.live.retain(|(end, _)| *end > t0);
        // The fastest of lift, yaw and pitch since the last block.
        let q = state.joints;
        let joints =
            self.last_joints.map_or(0.0, |p| (1..4).map(|i| (q[i] - p[i]).abs()).fold(0.0, f64::max) / BLOCK_SECONDS);
        self.last_joints = Some(q);
        self.synth.set_motion(Motion { linear: state.linear, angular: state.angular, joints });
        let sources: Vec<Source> = self.live.iter().map(|(_, s)| s.clone()).collect();
        self.synth.block(&sources, &state.pose)
    }

    /// Sounds playing now (or still echoing).
    pub fn live(&self) -> usize {
        self.live.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(secs: f64) -> WallTime {
        WallTime::from_secs(secs)
    }

    fn rms(block: &[i16]) -> f64 {
        (block.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / block.len() as f64).sqrt()
    }

    fn quiet_world() -> RoomConfig {
        RoomConfig { noise_rms: 50.0, sounds: vec![], ..RoomConfig::default() }
    }

    fn clap(first: f64, every: f64) -> SoundSource {
        serde_yaml::from_str(&format!(
            "{{x: 1.0, y: 0.5, z: 0.4, kind: noise, first: {first}, every: {every}, duration: 0.2, level: 5000.0}}"
        ))
        .unwrap()
    }

    #[test]
    fn blocks_come_40_a_second_of_wall_time() {
        let mut m = Mics::new(&quiet_world(), MotorNoise::default(), 1, w(10.0));
        assert!(!m.due(w(10.0)), "nothing before the first 25 ms");
        assert!(!m.due(w(10.024)));
        assert!(m.due(w(10.025)));
        let mut n = 0;
        while m.due(w(10.2)) {
            m.block(MicState::default());
            n += 1;
        }
        assert_eq!(n, 8);
        assert!((m.time() - 0.2).abs() < 1e-9);
    }

    #[test]
    fn far_behind_the_missed_blocks_are_skipped() {
        let mut m = Mics::new(&quiet_world(), MotorNoise::default(), 1, w(0.0));
        // A second late: the blocks before the last 25 ms are skipped, then one is due.
        let mut n = 0;
        while m.due(w(1.0)) {
            m.block(MicState::default());
            n += 1;
        }
        assert!(n <= 2, "{n} blocks made at once");
        assert!((m.time() - 1.0).abs() < 0.03, "{}", m.time());
        // A little behind (under MAX_BEHIND): every block is made.
        let mut n = 0;
        while m.due(w(1.2)) {
            m.block(MicState::default());
            n += 1;
        }
        assert_eq!(n, 8);
    }

    #[test]
    fn the_world_sounds_on_schedule() {
        let world = RoomConfig { noise_rms: 50.0, sounds: vec![clap(0.5, 1.0)], ..RoomConfig::default() };
        let mut m = Mics::new(&world, MotorNoise::default(), 2, w(0.0));
        let mut loud = Vec::new();
        for k in 1..=120 {
            assert!(m.due(w(k as f64 * BLOCK_SECONDS)));
            let b = m.block(MicState::default());
            if rms(&b) > 200.0 {
                loud.push(m.time());
            }
        }
        // Claps at 0.5, 1.5 and 2.5 s, 0.2 s each (and the way to the ears).
        assert!(!loud.is_empty());
        for t in &loud {
            let since = (t - 0.5) % 1.0;
            assert!((0.0..0.3).contains(&since), "loud at {t}: {loud:?}");
        }
        assert!(loud.iter().any(|t| *t > 2.5), "{loud:?}");
        assert!(m.live() <= 1);
    }

    #[test]
    fn the_motors_are_heard_when_the_body_moves() {
        let mut still = Mics::new(&quiet_world(), MotorNoise::default(), 3, w(0.0));
        let mut moving = Mics::new(&quiet_world(), MotorNoise::default(), 3, w(0.0));
        let (mut quiet, mut loud) = (0.0, 0.0);
        for k in 1..=40 {
            let now = w(k as f64 * BLOCK_SECONDS);
            assert!(still.due(now) && moving.due(now));
            quiet = rms(&still.block(MicState::default()));
            let mut joints = JOINT_DEFAULT;
            joints[2] = 0.02 * k as f64; // the head turning at 0.8 rad/s
            loud = rms(&moving.block(MicState { linear: 0.3, joints, ..MicState::default() }));
        }
        assert!(loud > 4.0 * quiet, "moving {loud} against still {quiet}");
    }
}
