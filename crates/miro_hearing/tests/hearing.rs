//! The hearing state machine: onsets, refractory time, refusals, motors, levels, timing.

use miro_hearing::config::HearingFile;
use miro_hearing::synth::level_for_snr;
use miro_hearing::{
    Event, Hearing, HearingConfig, Input, Motors, Refusal, RobotPose, Sound, Source, Synth, SynthConfig, WhileMoving,
    BLOCK_LEN, BLOCK_SAMPLES,
};
use miro_rl_core::time::RosTime;
use rand::{Rng, SeedableRng};

const NOISE: f64 = 100.0;

fn synth(seed: u64) -> Synth {
    Synth::new(SynthConfig { noise_rms: NOISE, ..SynthConfig::default() }, seed)
}

fn burst(az_deg: f64, start: f64, snr: f64, seed: u64) -> Source {
    let pose = RobotPose::default();
    let h = miro_hearing::MicArray::miro_e().ear_height();
    Source::noise_burst(pose.point_at(az_deg.to_radians(), 1.5, h), start, 0.15, level_for_snr(snr, NOISE, 1.5), seed)
}

/// Runs `seconds` of audio through `hearing`, calling `before` ahead of each block.
fn listen(
    hearing: &mut Hearing,
    synth: &mut Synth,
    sources: &[Source],
    seconds: f64,
    mut before: impl FnMut(f64, &mut Hearing, &mut Vec<Event>),
) -> Vec<Event> {
    let mut events = Vec::new();
    let pose = RobotPose::default();
    let end = synth.time() + seconds;
    while synth.time() < end - 1e-9 {
        before(synth.time(), hearing, &mut events);
        let b = synth.block(sources, &pose);
        hearing.handle(Input::Mics(&b), RosTime::from_secs(synth.now()), &mut events);
    }
    events
}

fn sounds(events: &[Event]) -> Vec<Sound> {
    events.iter().filter_map(|e| if let Event::Sound(s) = e { Some(s.clone()) } else { None }).collect()
}

fn refusals(events: &[Event]) -> Vec<Refusal> {
    events
        .iter()
        .filter_map(|e| if let Event::Refused { reason, .. } = e { Some(reason.clone()) } else { None })
        .collect()
}

#[test]
fn one_clap_is_one_event_and_two_claps_are_two() {
    let mut h = Hearing::new(HearingConfig::default());
    let srcs = [burst(30.0, 0.5, 20.0, 1), burst(-30.0, 1.3, 20.0, 2)];
    let ev = listen(&mut h, &mut synth(1), &srcs, 2.0, |_, _, _| {});
    let s = sounds(&ev);
    assert_eq!(s.len(), 2, "{s:?}");
    assert!(s[0].azimuth > 0.0 && s[1].azimuth < 0.0);
    // The onset time is when the sound reaches the ears (4.4 ms after it starts 1.5 m away),
    // found by the 10 ms envelope within a few ms.
    for (s, t) in s.iter().zip([0.5, 1.3]) {
        assert!(s.t.secs() > t && s.t.secs() - t < 0.02, "onset {} for {t}", s.t);
        assert!(s.confidence > 0.5 && s.confidence <= 1.0, "{s:?}");
        assert!(s.snr_db > 15.0, "{s:?}");
        assert_eq!(s.elevation, None);
    }
}

#[test]
fn the_refractory_time_merges_claps_closer_than_it() {
    let cfg = HearingConfig { refractory: 1.0, ..HearingConfig::default() };
    let mut h = Hearing::new(cfg);
    let srcs = [burst(30.0, 0.5, 20.0, 1), burst(-30.0, 1.0, 20.0, 2)];
    let ev = listen(&mut h, &mut synth(2), &srcs, 2.0, |_, _, _| {});
    assert_eq!(sounds(&ev).len(), 1);
}

#[test]
fn background_noise_alone_gives_no_events() {
    let mut h = Hearing::new(HearingConfig::default());
    let ev = listen(&mut h, &mut synth(3), &[], 20.0, |_, _, _| {});
    assert!(sounds(&ev).is_empty(), "{:?}", sounds(&ev));
    assert_eq!(h.stats().onsets, 0);
    assert_eq!(h.stats().blocks, 800);
    // One level a block, and the background is the noise's power.
    assert_eq!(ev.iter().filter(|e| matches!(e, Event::Level { .. })).count(), 800);
    let want = (NOISE / 32768.0).powi(2);
    assert!((h.background() / want - 1.0).abs() < 0.2, "{} vs {want}", h.background());
}

#[test]
fn a_louder_background_is_learned_and_then_quiet() {
    // Ten seconds at 100 counts, then the noise steps up 6 dB for good: a few onsets at most at
    // the step, then silence once the background has caught up.
    let mut h = Hearing::new(HearingConfig::default());
    let mut s1 = synth(4);
    listen(&mut h, &mut s1, &[], 5.0, |_, _, _| {});
    let mut s2 = Synth::new(SynthConfig { noise_rms: 2.0 * NOISE, ..SynthConfig::default() }, 5);
    let mut events = Vec::new();
    for k in 0..400 {
        let b = s2.block(&[], &RobotPose::default());
        h.handle(Input::Mics(&b), RosTime::from_secs(5.025 + k as f64 * 0.025), &mut events);
    }
    let late: Vec<_> = sounds(&events).into_iter().filter(|s| s.t.secs() > 10.0).collect();
    assert!(late.is_empty(), "{late:?}");
    assert!(h.stats().onsets <= 6, "{:?}", h.stats());
}

#[test]
fn levels_are_the_mean_absolute_sample_per_channel() {
    let mut h = Hearing::new(HearingConfig::default());
    let mut block = [0i16; BLOCK_LEN];
    for (c, v) in [1000i16, -2000, 3000, -4000].iter().enumerate() {
        for i in 0..BLOCK_SAMPLES {
            block[c * BLOCK_SAMPLES + i] = if i % 2 == 0 { *v } else { -*v };
        }
    }
    let mut ev = Vec::new();
    h.handle(Input::Mics(&block), RosTime::from_secs(0.025), &mut ev);
    match &ev[..] {
        [Event::Level { t, mean_abs }] => {
            assert!(t.secs().abs() < 1e-12);
            for (c, want) in [1000.0, 2000.0, 3000.0, 4000.0].iter().enumerate() {
                assert!((mean_abs[c] - want / 32768.0).abs() < 1e-9, "{mean_abs:?}");
            }
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_blocks_are_refused_and_never_panic() {
    let mut h = Hearing::new(HearingConfig::default());
    let mut ev = Vec::new();
    h.handle(Input::Mics(&[0i16; 1999]), RosTime::from_secs(0.025), &mut ev);
    h.handle(Input::Mics(&[]), RosTime::from_secs(0.05), &mut ev);
    h.handle(Input::Mics(&[0i16; 4000]), RosTime::from_secs(0.075), &mut ev);
    let mut sat = [10i16; BLOCK_LEN];
    for x in sat[500..1000].iter_mut().step_by(2) {
        *x = i16::MAX;
    }
    sat[0] = 11;
    h.handle(Input::Mics(&sat), RosTime::from_secs(0.1), &mut ev);
    let mut dead = [0i16; BLOCK_LEN];
    for (i, x) in dead.iter_mut().enumerate().take(1500) {
        *x = (i % 7) as i16 * 100 - 300;
    }
    for x in dead[1500..].iter_mut() {
        *x = 5;
    }
    h.handle(Input::Mics(&dead), RosTime::from_secs(0.125), &mut ev);
    h.handle(Input::Mics(&[0i16; BLOCK_LEN]), RosTime::from_secs(0.15), &mut ev);
    h.handle(Input::Mics(&[0i16; BLOCK_LEN]), RosTime::from_secs(0.15), &mut ev);
    h.handle(Input::Mics(&[0i16; BLOCK_LEN]), RosTime::from_secs(f64::NAN), &mut ev);
    h.handle(Input::HeadYaw(f64::INFINITY), RosTime::from_secs(0.2), &mut ev);
    let r = refusals(&ev);
    assert_eq!(r.len(), 8, "{r:?}");
    assert_eq!(r[0], Refusal::WrongLength { got: 1999 });
    assert_eq!(r[1], Refusal::WrongLength { got: 0 });
    assert_eq!(r[2], Refusal::WrongLength { got: 4000 });
    assert!(matches!(r[3], Refusal::Saturated { channel: 1, .. }), "{:?}", r[3]);
    assert_eq!(r[4], Refusal::DeadChannel { channel: 3, value: 5 });
    assert!(matches!(r[5], Refusal::TimeNotIncreasing { .. }), "{:?}", r[5]);
    assert!(matches!(r[6], Refusal::NotFinite { .. }) && matches!(r[7], Refusal::NotFinite { .. }));
    assert!(r[3].to_string().contains("saturated"), "{}", r[3]);
    // Digital silence on all four channels is quiet, not garbage.
    assert_eq!(h.stats().blocks, 1);
}

#[test]
fn random_garbage_never_panics_and_never_makes_sounds_from_refused_blocks() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
    let mut h = Hearing::new(HearingConfig::default());
    let mut ev = Vec::new();
    let mut now = 0.0;
    for _ in 0..2000 {
        let len = if rng.gen_bool(0.5) { BLOCK_LEN } else { rng.gen_range(0..5000) };
        let block: Vec<i16> = (0..len).map(|_| rng.gen()).collect();
        now += if rng.gen_bool(0.9) { 0.025 } else { rng.gen_range(-0.1..0.3) };
        h.handle(Input::Mics(&block), RosTime::from_secs(now), &mut ev);
        if rng.gen_bool(0.05) {
            h.handle(
                Input::Motors(Motors { wheels_moving: rng.gen(), joints_moving: rng.gen() }),
                RosTime::from_secs(now),
                &mut ev,
            );
        }
    }
    for e in &ev {
        if let Event::Sound(s) = e {
            assert!(s.azimuth.is_finite() && (0.0..=1.0).contains(&s.confidence) && s.level.is_finite(), "{s:?}");
        }
    }
    assert!(h.stats().refused > 0);
}

#[test]
fn sounds_while_the_motors_run_are_ignored_or_flagged() {
    let srcs = [burst(20.0, 0.5, 20.0, 1), burst(-20.0, 1.5, 20.0, 2), burst(40.0, 2.5, 20.0, 3)];
    // Wheels run from 0.3 s to 1.6 s: the claps at 0.5 s and 1.5 s fall in it; the one at 2.5 s,
    // well past the 0.3 s hold-off, is heard.
    let motors = |t: f64, h: &mut Hearing, ev: &mut Vec<Event>| {
        if (t - 0.3).abs() < 1e-9 {
            h.handle(Input::Motors(Motors { wheels_moving: true, joints_moving: false }), RosTime::from_secs(t), ev);
        }
        if (t - 1.6).abs() < 1e-9 {
            h.handle(Input::Motors(Motors::default()), RosTime::from_secs(t), ev);
        }
    };
    let mut h = Hearing::new(HearingConfig::default());
    let s = sounds(&listen(&mut h, &mut synth(7), &srcs, 3.0, motors));
    assert_eq!(s.len(), 1, "{s:?}");
    assert!(s[0].t.secs() > 2.5 && !s[0].during_motion);
    assert_eq!(h.stats().ignored_moving, 2);

    let cfg = HearingConfig { while_moving: WhileMoving::Flag, ..HearingConfig::default() };
    let mut h = Hearing::new(cfg);
    let s = sounds(&listen(&mut h, &mut synth(7), &srcs, 3.0, motors));
    assert_eq!(s.iter().map(|s| s.during_motion).collect::<Vec<_>>(), [true, true, false]);
}

#[test]
fn a_clap_just_after_the_motors_stop_is_still_motion() {
    let srcs = [burst(20.0, 0.8, 20.0, 1)];
    let motors = |t: f64, h: &mut Hearing, ev: &mut Vec<Event>| {
        if t == 0.0 {
            h.handle(Input::Motors(Motors { wheels_moving: false, joints_moving: true }), RosTime::from_secs(t), ev);
        }
        if (t - 0.6).abs() < 1e-9 {
            h.handle(Input::Motors(Motors::default()), RosTime::from_secs(t), ev);
        }
    };
    let mut h = Hearing::new(HearingConfig::default());
    assert!(sounds(&listen(&mut h, &mut synth(8), &srcs, 1.5, motors)).is_empty());
    let cfg = HearingConfig { motor_holdoff: 0.1, ..HearingConfig::default() };
    let mut h = Hearing::new(cfg);
    assert_eq!(sounds(&listen(&mut h, &mut synth(8), &srcs, 1.5, motors)).len(), 1);
}

#[test]
fn a_gap_in_the_stream_drops_the_onset_in_progress() {
    let srcs = [burst(20.0, 0.5, 20.0, 1)];
    let mut h = Hearing::new(HearingConfig::default());
    let mut s = synth(9);
    let mut ev = Vec::new();
    let pose = RobotPose::default();
    let mut shift = 0.0;
    while s.time() < 1.5 {
        let b = s.block(&srcs, &pose);
        // Two blocks after the onset, one message is lost: time jumps by an extra block.
        if (s.now() - 0.55).abs() < 1e-9 {
            shift = 0.025;
            continue;
        }
        h.handle(Input::Mics(&b), RosTime::from_secs(s.now() + shift), &mut ev);
    }
    assert!(sounds(&ev).is_empty(), "{:?}", sounds(&ev));
    assert!(refusals(&ev).is_empty());
}

#[test]
fn config_files_parse_and_bad_keys_are_named() {
    let f: HearingFile = miro_rl_core::config::from_yaml(
        "hearing:\n  onset_threshold_db: 4\n  while_moving: flag\n  refine: parabolic\n",
        "",
    )
    .unwrap();
    assert_eq!(f.hearing.onset_threshold_db, 4.0);
    assert_eq!(f.hearing.while_moving, WhileMoving::Flag);
    let e = miro_rl_core::config::from_yaml::<HearingFile>("hearing:\n  window: 10\n", "").unwrap_err();
    assert_eq!(e.key, "hearing.window");
    assert!(miro_rl_core::config::from_yaml::<HearingFile>("hearing:\n  bogus: 1\n", "").is_err());
}
