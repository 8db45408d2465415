//! `miro-rl sound synth` then `miro-rl sound locate`: the direction comes back; bad WAVs are
//! refused clearly.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn miro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_miro-rl")).args(args).output().expect("the binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

/// The JSON Lines `locate --json` prints.
fn locate(file: &Path) -> Vec<Value> {
    let o = miro(&["sound", "locate", s(file), "--json"]);
    assert!(o.status.success(), "locate failed: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not one JSON object per line: {e}: {l}")))
        .collect()
}

#[test]
fn a_synthesised_sound_is_located_at_its_azimuth() {
    let dir = tempfile::tempdir().unwrap();
    for (az, kind) in [(35.0, "noise"), (-60.0, "voice"), (140.0, "noise")] {
        let wav = dir.path().join(format!("s{az}.wav"));
        let az_text = format!("{az}");
        let o = miro(&["sound", "synth", "--azimuth", &az_text, "--out", s(&wav), "--snr", "15", "--kind", kind]);
        assert!(o.status.success(), "synth failed: {}", String::from_utf8_lossy(&o.stderr));
        let events = locate(&wav);
        assert_eq!(events.len(), 1, "{events:?}");
        let e = &events[0];
        for key in ["t", "azimuth_deg", "level", "confidence"] {
            assert!(e[key].is_number(), "{key} missing in {e}");
        }
        let got = e["azimuth_deg"].as_f64().unwrap();
        assert!((got - az).abs() < 3.0, "{kind} at {az}: located at {got}");
        let t = e["t"].as_f64().unwrap();
        assert!((0.5..0.53).contains(&t), "onset {t}");
        assert!(e["confidence"].as_f64().unwrap() > 0.3);
    }
}

#[test]
fn the_readable_report_lists_the_events() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("a.wav");
    assert!(miro(&["sound", "synth", "--azimuth", "-20", "--out", s(&wav)]).status.success());
    let o = miro(&["sound", "locate", s(&wav)]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("1 sound event(s)") && text.contains("-20."), "{text}");
}

#[test]
fn wavs_that_are_not_miros_microphones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, channels: u16, rate: u32, bits: u16| {
        let p = dir.path().join(name);
        let spec = hound::WavSpec {
            channels,
            sample_rate: rate,
            bits_per_sample: bits,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(&p, spec).unwrap();
        for i in 0..(channels as i32 * 2000) {
            if bits == 16 {
                w.write_sample((i % 100) as i16).unwrap();
            } else {
                w.write_sample(i % 100).unwrap();
            }
        }
        w.finalize().unwrap();
        p
    };
    for (p, want) in [
        (write("mono.wav", 1, 20_000, 16), "1 channel"),
        (write("rate.wav", 4, 16_000, 16), "16000 Hz"),
        (write("bits.wav", 4, 20_000, 24), "24-bit"),
    ] {
        let o = miro(&["sound", "locate", s(&p), "--json"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "{want}: {err}");
        assert!(o.stdout.is_empty());
    }
    let missing = dir.path().join("none.wav");
    let o = miro(&["sound", "locate", s(&missing)]);
    assert_eq!(o.status.code(), Some(2));
    let not_wav = dir.path().join("x.wav");
    std::fs::write(&not_wav, b"hello").unwrap();
    let o = miro(&["sound", "locate", s(&not_wav)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a WAV"));
}

#[test]
fn synth_refuses_nonsense_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("a.wav");
    for args in [["--azimuth", "nan"], ["--azimuth", "1000"], ["--snr", "200"]] {
        let mut line = vec!["sound", "synth", "--out", s(&wav)];
        if args[0] != "--azimuth" {
            line.extend(["--azimuth", "10"]);
        }
        line.extend(args);
        let o = miro(&line);
        assert_eq!(o.status.code(), Some(2), "{line:?}");
    }
    assert!(!wav.exists());
}

#[test]
fn a_hearing_config_file_is_used_and_a_bad_one_refused() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("a.wav");
    assert!(miro(&["sound", "synth", "--azimuth", "10", "--out", s(&wav)]).status.success());
    // A threshold no clap at 20 dB reaches: no event.
    let deaf = dir.path().join("deaf.yaml");
    std::fs::write(&deaf, "hearing:\n  onset_threshold_db: 39\n").unwrap();
    let o = miro(&["sound", "locate", s(&wav), "--config", s(&deaf), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "hearing:\n  window: 3\n").unwrap();
    let o = miro(&["sound", "locate", s(&wav), "--config", s(&bad)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("hearing.window"), "{}", String::from_utf8_lossy(&o.stderr));
}
