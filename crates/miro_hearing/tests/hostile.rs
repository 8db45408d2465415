//! Hostile input, by machine: microphone blocks of any length and content at any timing (late,
//! early, repeated, backwards, not a number), head yaws of any value, motor flags, mixed into a
//! real recording of claps as near-valid damage (a block cut short or too long, one channel
//! dead or saturated, a block's time going backwards) and as pure garbage.
//!
//! Whatever arrives: no panic; every refusal is an event with its reason, counted; a refused
//! block is not heard (no level, the background unchanged) and breaks the stream, so no sound
//! is reported whose onset came before a refused block; every sound has finite fields within
//! their ranges.
//!
//! Budget: fixed case counts per test and a fixed seed (see `config()`), no failure files.

use std::sync::OnceLock;

use miro_hearing::synth::level_for_snr;
use miro_hearing::{
    Event, Hearing, HearingConfig, Input, Motors, RobotPose, Source, Synth, SynthConfig, BLOCK_LEN, BLOCK_SAMPLES,
    BLOCK_SECONDS,
};
use miro_rl_core::time::{Clocked, RosTime};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// A fixed seed, so CI runs the same cases every time; `PROPTEST_RNG_SEED` / `PROPTEST_CASES`
/// override it for a longer hunt. No failure persistence: a found case becomes a named test.
fn config(cases: u32) -> Config {
    let mut c = Config { cases, failure_persistence: None, ..Config::default() };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(0x6d69_726f_5f72_6c03);
    }
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()) {
        c.cases = n;
    }
    c
}

/// 1.6 s of MiRo-E's microphones (noise plus three claps from different sides): (time, block).
fn recording() -> &'static [(f64, [i16; BLOCK_LEN])] {
    static REC: OnceLock<Vec<(f64, [i16; BLOCK_LEN])>> = OnceLock::new();
    REC.get_or_init(|| {
        let noise = 100.0;
        let mut synth = Synth::new(SynthConfig { noise_rms: noise, ..SynthConfig::default() }, 5);
        let pose = RobotPose::default();
        let h = miro_hearing::MicArray::miro_e().ear_height();
        let clap = |az: f64, start: f64, seed: u64| {
            Source::noise_burst(
                pose.point_at(az.to_radians(), 1.5, h),
                start,
                0.15,
                level_for_snr(20.0, noise, 1.5),
                seed,
            )
        };
        let sources = [clap(30.0, 0.3, 1), clap(-60.0, 0.85, 2), clap(120.0, 1.4, 3)];
        let mut out = Vec::new();
        while synth.time() < 1.6 - 1e-9 {
            let b = synth.block(&sources, &pose);
            out.push((synth.now(), b));
        }
        out
    })
}

/// Damage to one block of the recording, or something extra before it.
#[derive(Debug, Clone)]
enum Hostile {
    /// The block cut to, or padded to, this length.
    Length(usize),
    /// One channel stuck at a value while the others vary (a dead microphone).
    Dead(usize, i16),
    /// One channel at full scale (clipping).
    Saturated(usize, bool),
    /// The block arrives this much earlier than the previous one (time going backwards).
    Backwards(f64),
    /// The block's time is not a number.
    NotFinite(f64),
    /// An extra block of random samples of random length, at the block's time plus this.
    Garbage(Vec<i16>, f64),
    /// The same block again at the same time (a duplicate message).
    Repeat,
    Yaw(f64),
    Motors(bool, bool),
    /// The clock jumps: every later block comes this much later (a lost message, a stall).
    Jump(f64),
}

fn hostile() -> impl Strategy<Value = Hostile> {
    let ch = 0usize..4;
    prop_oneof![
        2 => prop_oneof![0usize..BLOCK_LEN, Just(BLOCK_LEN - 1), Just(BLOCK_LEN + 1), BLOCK_LEN..3 * BLOCK_LEN].prop_map(Hostile::Length),
        2 => (ch.clone(), any::<i16>()).prop_map(|(c, v)| Hostile::Dead(c, v)),
        2 => (ch, any::<bool>()).prop_map(|(c, hi)| Hostile::Saturated(c, hi)),
        2 => (0.0..0.2f64).prop_map(Hostile::Backwards),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)].prop_map(Hostile::NotFinite),
        2 => (prop::collection::vec(any::<i16>(), 0..2 * BLOCK_LEN), -0.05..0.05f64).prop_map(|(b, dt)| Hostile::Garbage(b, dt)),
        1 => Just(Hostile::Repeat),
        1 => prop_oneof![-4.0..4.0f64, Just(f64::NAN), Just(f64::INFINITY), Just(1e300)].prop_map(Hostile::Yaw),
        1 => (any::<bool>(), any::<bool>()).prop_map(|(w, j)| Hostile::Motors(w, j)),
        1 => prop_oneof![0.0..0.02f64, 0.02..1.0f64].prop_map(Hostile::Jump),
    ]
}

/// Tracks what was fed, to check what came out.
struct Feed {
    hearing: Hearing,
    events: Vec<Event>,
    /// Per call: (accepted block's time span, if one was accepted), and refusals of blocks.
    accepted: Vec<(f64, f64, usize)>,
    /// Call indices of refused blocks.
    refused_blocks: Vec<usize>,
    calls: usize,
    refusals: u64,
}

impl Feed {
    fn call(&mut self, input: Input<'_>, now: f64) -> Result<(), TestCaseError> {
        let start = self.events.len();
        let bg = self.hearing.background();
        let blocks = self.hearing.stats().blocks;
        let is_block = matches!(input, Input::Mics(_));
        self.hearing.handle(input, RosTime::from_secs(now), &mut self.events);
        let new = &self.events[start..];
        let refused = new.iter().filter(|e| matches!(e, Event::Refused { .. })).count();
        let levels = new.iter().filter(|e| matches!(e, Event::Level { .. })).count();
        self.refusals += refused as u64;
        prop_assert!(refused <= 1 && levels <= 1 && !(refused == 1 && levels == 1), "{:?}", new);
        if is_block && refused == 1 {
            // Not heard: no level, nothing learned about the background, not counted as a block.
            prop_assert_eq!(self.hearing.background().to_bits(), bg.to_bits());
            prop_assert_eq!(self.hearing.stats().blocks, blocks);
            self.refused_blocks.push(self.calls);
        }
        if levels == 1 {
            prop_assert!(is_block);
            prop_assert_eq!(self.hearing.stats().blocks, blocks + 1);
            self.accepted.push((now - BLOCK_SECONDS, now, self.calls));
        }
        for e in new {
            match e {
                Event::Level { mean_abs, t } => {
                    prop_assert!(t.is_finite() && mean_abs.iter().all(|m| (0.0..=1.0).contains(m)), "{:?}", e);
                }
                Event::Refused { reason, .. } => prop_assert!(!reason.to_string().is_empty()),
                Event::Sound(s) => {
                    prop_assert!(
                        s.t.is_finite() && s.level.is_finite() && s.snr_db.is_finite() && s.lag_samples.is_finite(),
                        "{:?}",
                        s
                    );
                    prop_assert!((0.0..=1.0).contains(&s.confidence), "{:?}", s);
                    let pi = std::f64::consts::PI + 1e-9;
                    prop_assert!(s.azimuth.abs() <= pi && s.azimuth_head.abs() <= pi, "{:?}", s);
                    prop_assert!(s.elevation.is_none());
                    // The onset's block, and no refused block between it and now.
                    let onset =
                        self.accepted.iter().rev().find(|(t0, t1, _)| (*t0 - 1e-9..*t1 + 1e-9).contains(&s.t.secs()));
                    let Some(&(_, _, from)) = onset else {
                        return Err(TestCaseError::fail(format!("a sound at {} in no block heard: {s:?}", s.t)));
                    };
                    let broken = self.refused_blocks.iter().find(|&&k| k > from);
                    prop_assert!(
                        broken.is_none(),
                        "a sound whose onset (call {}) came before a refused block (call {:?}): {:?}",
                        from,
                        broken,
                        s
                    );
                }
            }
        }
        self.calls += 1;
        Ok(())
    }
}

fn run(damage: &[(prop::sample::Index, Hostile)]) -> Result<Feed, TestCaseError> {
    let rec = recording();
    let mut plan: Vec<Vec<&Hostile>> = vec![Vec::new(); rec.len()];
    for (i, h) in damage {
        plan[i.index(rec.len())].push(h);
    }
    let mut f = Feed {
        hearing: Hearing::new(HearingConfig::default()),
        events: Vec::new(),
        accepted: Vec::new(),
        refused_blocks: Vec::new(),
        calls: 0,
        refusals: 0,
    };
    let mut shift = 0.0;
    let mut prev = 0.0;
    for ((now, block), hostile) in rec.iter().zip(&plan) {
        let now = now + shift;
        let mut b: Vec<i16> = block.to_vec();
        let mut t = now;
        for h in hostile {
            match h {
                Hostile::Length(n) => b.resize(*n, 7),
                Hostile::Dead(c, v) => {
                    if b.len() == BLOCK_LEN {
                        b[c * BLOCK_SAMPLES..(c + 1) * BLOCK_SAMPLES].fill(*v);
                    }
                }
                Hostile::Saturated(c, hi) => {
                    if b.len() == BLOCK_LEN {
                        b[c * BLOCK_SAMPLES..(c + 1) * BLOCK_SAMPLES].fill(if *hi { i16::MAX } else { i16::MIN });
                    }
                }
                Hostile::Backwards(dt) => t = prev - dt,
                Hostile::NotFinite(x) => t = *x,
                Hostile::Garbage(g, dt) => f.call(Input::Mics(g), now + dt)?,
                Hostile::Repeat => f.call(Input::Mics(block), now)?,
                Hostile::Yaw(y) => f.call(Input::HeadYaw(*y), now)?,
                Hostile::Motors(w, j) => f.call(Input::Motors(Motors { wheels_moving: *w, joints_moving: *j }), now)?,
                Hostile::Jump(dt) => shift += dt,
            }
        }
        f.call(Input::Mics(&b), t)?;
        prev = t;
    }
    prop_assert_eq!(f.hearing.stats().refused, f.refusals);
    Ok(f)
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn a_recording_with_damage_anywhere(damage in prop::collection::vec((any::<prop::sample::Index>(), hostile()), 0..6)) {
        run(&damage)?;
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn garbage_blocks_at_any_time(
        seq in prop::collection::vec(
            (prop_oneof![8 => Just(BLOCK_LEN), 1 => 0usize..3 * BLOCK_LEN], any::<u64>(), prop_oneof![
                6 => Just(BLOCK_SECONDS), 2 => 0.0..0.1f64, 1 => -0.1..0.0f64, 1 => Just(f64::NAN)
            ]),
            1..40,
        ),
    ) {
        let mut f = Feed {
            hearing: Hearing::new(HearingConfig::default()),
            events: Vec::new(),
            accepted: Vec::new(),
            refused_blocks: Vec::new(),
            calls: 0,
            refusals: 0,
        };
        let mut now = 0.0;
        for (len, seed, dt) in seq {
            // Cheap deterministic samples: quiet, loud, or a constant, from the seed.
            let mut x = seed | 1;
            let scale = [1u64, 64, 65535][(seed % 3) as usize];
            let b: Vec<i16> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    ((x % (2 * scale + 1)) as i64 - scale as i64).clamp(i16::MIN as i64, i16::MAX as i64) as i16
                })
                .collect();
            let t = if dt.is_nan() { dt } else { now + dt };
            if !dt.is_nan() {
                now = t;
            }
            f.call(Input::Mics(&b), t)?;
        }
        prop_assert_eq!(f.hearing.stats().refused, f.refusals);
    }
}

#[test]
fn the_recording_is_heard_when_undamaged() {
    // The premise of the damage test: the clean recording does give sounds.
    let f = run(&[]).unwrap();
    let sounds = f.events.iter().filter(|e| matches!(e, Event::Sound(_))).count();
    assert_eq!(sounds, 3, "{:?}", f.events.iter().filter(|e| matches!(e, Event::Sound(_))).collect::<Vec<_>>());
}

#[test]
fn a_block_out_of_time_drops_the_onset_in_progress_regression() {
    // Found by a_recording_with_damage_anywhere: a block refused for its time (not after the
    // previous block's, or not a number) did not break the stream, so the onset in progress was
    // still analysed, over audio with a block missing from it.
    for bad_time in [Some(-0.01), Some(0.0), None] {
        let rec = recording();
        let mut h = Hearing::new(HearingConfig::default());
        let mut ev = Vec::new();
        let mut prev = 0.0;
        for (now, block) in rec.iter() {
            h.handle(Input::Mics(block), RosTime::from_secs(*now), &mut ev);
            // Just after the first clap's onset (0.3 s), one block comes out of time.
            if (now - 0.325).abs() < 1e-9 {
                let t = bad_time.map_or(f64::NAN, |dt| prev + dt);
                h.handle(Input::Mics(block), RosTime::from_secs(t), &mut ev);
            }
            prev = *now;
        }
        let sounds: Vec<f64> =
            ev.iter().filter_map(|e| if let Event::Sound(s) = e { Some(s.t.secs()) } else { None }).collect();
        assert_eq!(sounds.len(), 2, "{bad_time:?}: {sounds:?}");
        assert!(sounds.iter().all(|t| *t > 0.5), "{bad_time:?}: the first clap was still heard: {sounds:?}");
    }
}
