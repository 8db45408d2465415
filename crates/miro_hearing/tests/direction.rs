//! The acceptance figures for direction, on synthetic audio with known delays (fixed seeds):
//! mean |azimuth error| < 5 degrees within 60 degrees of straight ahead at 20 dB SNR, < 15 at
//! 0 dB; front/back right in >= 90 % where the geometry allows; also on espeak-ng speech.
//! The full table by SNR and angle: `cargo run -p miro_hearing --example direction_table --release`.

use miro_hearing::eval::{front_back_possible, run, Kind, Tally, Trial};
use miro_hearing::HearingConfig;

const NOISE_RMS: f64 = 100.0;
const SEEDS: [u64; 2] = [11, 12];

fn speech() -> Vec<f32> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/hello_miro_20k.wav");
    let r = hound::WavReader::open(path).expect("the speech sample is committed");
    let spec = r.spec();
    assert_eq!((spec.channels, spec.sample_rate, spec.bits_per_sample), (1, 20_000, 16));
    r.into_samples::<i16>().map(|s| s.unwrap() as f32 / 32768.0).collect()
}

fn tally(kind: &Kind, angles: &[f64], snr: f64) -> Tally {
    let cfg = HearingConfig::default();
    let mut t = Tally::default();
    for &az in angles {
        for &seed in &SEEDS {
            let trial = Trial::new(kind.clone(), az, snr, seed * 100 + az.abs() as u64);
            let o = run(&trial, &cfg, NOISE_RMS);
            t.add(&trial, &o);
        }
    }
    t
}

fn front_angles() -> Vec<f64> {
    (-6..=6).map(|i| i as f64 * 10.0).collect()
}

fn check_accuracy(kind: Kind, name: &str) {
    for (snr, limit) in [(20.0, 5.0), (0.0, 15.0)] {
        let t = tally(&kind, &front_angles(), snr);
        println!(
            "{name} at {snr} dB: mean |error| {:.2} deg (lateral {:.2}), {} of {} heard, {} false alarms",
            t.mean_error, t.mean_lateral_error, t.detected, t.trials, t.false_alarms
        );
        assert!(t.mean_error < limit, "{name} at {snr} dB: mean error {:.2} deg >= {limit}", t.mean_error);
        assert!(t.detection_rate() >= 0.8, "{name} at {snr} dB: only {} of {} heard", t.detected, t.trials);
        assert_eq!(t.false_alarms, 0, "{name} at {snr} dB");
    }
}

#[test]
fn noise_bursts_within_60_degrees() {
    check_accuracy(Kind::Noise, "noise burst");
}

#[test]
fn voice_like_tone_within_60_degrees() {
    check_accuracy(Kind::Voice(180.0), "voice-like tone");
}

#[test]
fn espeak_speech_within_60_degrees() {
    check_accuracy(Kind::Samples(speech()), "espeak-ng speech");
}

#[test]
fn front_and_back_are_told_apart_where_the_geometry_allows() {
    let angles: Vec<f64> = [-60.0, -30.0, 0.0, 30.0, 60.0, 120.0, 150.0, 180.0, -150.0, -120.0]
        .into_iter()
        .filter(|a: &f64| front_back_possible(a.to_radians(), 0.0))
        .collect();
    assert_eq!(angles.len(), 10);
    for (kind, name) in [(Kind::Noise, "noise"), (Kind::Voice(180.0), "voice")] {
        for snr in [20.0, 0.0] {
            let t = tally(&kind, &angles, snr);
            println!(
                "{name} at {snr} dB: side right {}/{} detected, {} resolved, {} right of the resolved",
                t.side_right, t.detected, t.resolved, t.front_back_right
            );
            assert!(t.side_rate() >= 0.9, "{name} at {snr} dB: front/back right in {:.0} %", 100.0 * t.side_rate());
            // Behind means behind: the full-azimuth error is small too at 20 dB.
            if snr == 20.0 {
                assert!(t.mean_error < 5.0, "{name}: full error {:.2}", t.mean_error);
            }
        }
    }
}

#[test]
fn the_head_yaw_turns_the_ears_and_the_azimuth_stays_in_the_body_frame() {
    let cfg = HearingConfig::default();
    for (yaw, az) in [(30.0f64, 50.0), (-40.0, -70.0), (45.0, 160.0)] {
        let mut trial = Trial::new(Kind::Noise, az, 20.0, 5);
        trial.head_yaw = yaw.to_radians();
        let o = run(&trial, &cfg, NOISE_RMS);
        let s = o.sound.as_ref().expect("heard");
        assert!(o.error_deg(&trial).unwrap() < 3.0, "yaw {yaw} az {az}: heard {:.1}", s.azimuth.to_degrees());
        assert!((s.azimuth_head.to_degrees() - (az - yaw)).abs() < 3.0, "{:?}", s);
    }
}

#[test]
fn the_sign_convention_is_rep_103_positive_left() {
    let cfg = HearingConfig::default();
    let left = run(&Trial::new(Kind::Noise, 40.0, 20.0, 1), &cfg, NOISE_RMS).sound.unwrap();
    let right = run(&Trial::new(Kind::Noise, -40.0, 20.0, 1), &cfg, NOISE_RMS).sound.unwrap();
    assert!(left.azimuth > 0.5 && left.lag_samples < -2.0, "{left:?}");
    assert!(right.azimuth < -0.5 && right.lag_samples > 2.0, "{right:?}");
    let ahead = run(&Trial::new(Kind::Noise, 0.0, 20.0, 1), &cfg, NOISE_RMS).sound.unwrap();
    assert!(ahead.azimuth.abs() < 2f64.to_radians() && ahead.front_back_resolved, "{ahead:?}");
}

#[test]
fn the_upsampled_refinement_finds_the_ear_lag_closer_than_the_parabola() {
    // The true lag t_L - t_R from the synth's geometry (a point source 1.5 m away at ear height).
    use miro_hearing::geometry::{dist, LEFT, RIGHT};
    use miro_hearing::{MicArray, RobotPose, SAMPLE_RATE};
    let mics = MicArray::miro_e();
    let p = mics.positions(0.0);
    let up = HearingConfig::default();
    let par = HearingConfig { refine: miro_hearing::Refine::Parabolic, ..HearingConfig::default() };
    let (mut e_up, mut e_par, mut n) = (0.0, 0.0, 0.0);
    for az in [-55.0, -35.0, -15.0, 5.0, 25.0, 45.0] {
        for seed in [3, 4] {
            let t = Trial::new(Kind::Noise, az, 30.0, seed);
            let src = RobotPose::default().point_at(t.azimuth, t.distance, mics.ear_height());
            let truth = (dist(src, p[LEFT]) - dist(src, p[RIGHT])) / 343.0 * SAMPLE_RATE;
            e_up += (run(&t, &up, NOISE_RMS).sound.unwrap().lag_samples - truth).abs();
            e_par += (run(&t, &par, NOISE_RMS).sound.unwrap().lag_samples - truth).abs();
            n += 1.0;
        }
    }
    println!("mean |lag error| at 30 dB: upsampled {:.3} samples, parabolic {:.3} samples", e_up / n, e_par / n);
    assert!(e_up / n < 0.05, "upsampled {}", e_up / n);
    assert!(e_up < e_par, "upsampled {e_up} parabolic {e_par}");
}

#[test]
fn a_reflecting_floor_does_not_spoil_the_direction() {
    let cfg = HearingConfig::default();
    for kind in [Kind::Noise, Kind::Samples(speech())] {
        let mut t = Tally::default();
        for az in [-60.0, -30.0, 0.0, 30.0, 60.0, 150.0, -120.0] {
            let mut trial = Trial::new(kind.clone(), az, 20.0, 21);
            trial.floor_reflection = 0.7;
            let o = run(&trial, &cfg, NOISE_RMS);
            t.add(&trial, &o);
        }
        assert_eq!(t.detected, t.trials);
        assert!(t.mean_error < 5.0 && t.side_rate() >= 0.9, "{t:?}");
    }
}
