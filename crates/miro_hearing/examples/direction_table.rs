//! The direction error table on synthetic audio: mean absolute azimuth error (degrees) by SNR
//! and true azimuth, for noise bursts, a voice-like tone and (when the file is there) speech.
//!
//! `cargo run -p miro_hearing --example direction_table --release [-- --trials N --kind noise|voice|speech|all
//! --refine upsampled|parabolic --beta B --threshold-db T --min-confidence C --window W --floor K]`

use miro_hearing::eval::{front_back_possible, run, Kind, Tally, Trial};
use miro_hearing::{HearingConfig, Refine};

const NOISE_RMS: f64 = 100.0;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let trials: u64 = get("--trials").and_then(|s| s.parse().ok()).unwrap_or(10);
    let which = get("--kind").unwrap_or_else(|| "all".into());
    let mut cfg = HearingConfig::default();
    if let Some(r) = get("--refine") {
        cfg.refine = if r == "parabolic" { Refine::Parabolic } else { Refine::Upsampled };
    }
    if let Some(v) = get("--beta").and_then(|s| s.parse().ok()) {
        cfg.phat_beta = v;
    }
    if let Some(v) = get("--threshold-db").and_then(|s| s.parse().ok()) {
        cfg.onset_threshold_db = v;
    }
    if let Some(v) = get("--min-confidence").and_then(|s| s.parse().ok()) {
        cfg.min_confidence = v;
    }
    if let Some(v) = get("--window").and_then(|s| s.parse().ok()) {
        cfg.window = v;
    }
    let floor: f64 = get("--floor").and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let mut kinds = Vec::new();
    if which == "all" || which == "noise" {
        kinds.push(("noise burst 150 ms", Kind::Noise));
    }
    if which == "all" || which == "voice" {
        kinds.push(("voice-like tone 180 Hz, 400 ms", Kind::Voice(180.0)));
    }
    if which == "all" || which == "speech" {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/hello_miro_20k.wav");
        match hound::WavReader::open(path) {
            Ok(r) => {
                let x: Vec<f32> = r.into_samples::<i16>().map(|s| s.unwrap_or(0) as f32 / 32768.0).collect();
                kinds.push(("speech (espeak-ng \"hello miro\")", Kind::Samples(x)));
            }
            Err(e) => eprintln!("no speech sample ({path}: {e})"),
        }
    }
    let snrs = [30.0, 20.0, 10.0, 0.0];
    let mut angles: Vec<f64> = (-8..=8).map(|i| i as f64 * 10.0).collect();
    angles.extend([100.0, 120.0, 150.0, 180.0, -150.0, -120.0, -100.0]);
    println!(
        "refine {:?}, window {} samples, band {}-{} Hz, phat_beta {}, onset {} dB, min_confidence {}; {} trials per cell",
        cfg.refine, cfg.window, cfg.band_low_hz, cfg.band_high_hz, cfg.phat_beta, cfg.onset_threshold_db,
        cfg.min_confidence, trials
    );
    if floor > 0.0 {
        println!("floor reflection coefficient {floor} (an image source below the floor)");
    }
    for (name, kind) in &kinds {
        println!("\n## {name}: mean |azimuth error| in degrees (full azimuth, front/back included)");
        print!("{:>8}", "az\\SNR");
        for s in snrs {
            print!("{:>9}", format!("{s} dB"));
        }
        println!();
        let mut by_snr = vec![(Tally::default(), Tally::default(), Tally::default()); snrs.len()];
        for &az in &angles {
            print!("{:>8}", format!("{az}"));
            for (j, &snr) in snrs.iter().enumerate() {
                let mut cell = Tally::default();
                for seed in 0..trials {
                    let mut t = Trial::new(kind.clone(), az, snr, seed * 1000 + j as u64);
                    t.floor_reflection = floor;
                    let o = run(&t, &cfg, NOISE_RMS);
                    cell.add(&t, &o);
                    if az.abs() <= 60.0 {
                        by_snr[j].0.add(&t, &o);
                    }
                    if front_back_possible(t.azimuth, 0.0) {
                        by_snr[j].1.add(&t, &o);
                    }
                    by_snr[j].2.add(&t, &o);
                }
                let miss = if cell.detected < cell.trials {
                    format!("({})", cell.trials - cell.detected)
                } else {
                    String::new()
                };
                print!("{:>9}", format!("{:.1}{miss}", cell.mean_error));
            }
            println!();
        }
        println!("(n) = n trials of the cell heard nothing");
        println!("front/back columns count the angles at least 20 degrees off the ear axis; 'side right' counts");
        println!("every detected sound (unresolved ones are reported in front), 'ok if resolved' only the resolved.");
        println!(
            "{:>8}{:>22}{:>19}{:>12}{:>16}{:>10}{:>10}",
            "SNR", "lateral err |az|<=60", "full err |az|<=60", "side right", "ok if resolved", "resolved", "detected"
        );
        for (j, &snr) in snrs.iter().enumerate() {
            let (a, fb, all) = &by_snr[j];
            println!(
                "{:>8}{:>22.2}{:>19.2}{:>11.1}%{:>15.1}%{:>9.1}%{:>9.1}%  false alarms {}",
                format!("{snr} dB"),
                a.mean_lateral_error,
                a.mean_error,
                100.0 * fb.side_rate(),
                100.0 * fb.front_back_rate(),
                100.0 * fb.resolved as f64 / fb.detected.max(1) as f64,
                100.0 * all.detection_rate(),
                all.false_alarms
            );
        }
    }
}
