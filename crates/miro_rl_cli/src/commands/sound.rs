//! `miro-rl sound locate FILE.wav`: the sound events in a 4-channel 20 kHz 16-bit WAV (channels
//! in MiRo's order: left ear, right ear, centre, tail), found by the same hearing core the robot
//! runs (`miro_hearing`). `miro-rl sound synth`: make such a file from a simulated source.
//!
//! With `--json`, `locate` prints one JSON object per line per detected event (JSON Lines):
//! `{"t": seconds, "azimuth_deg": a, "level": l, "confidence": c, "front_back_resolved": b}`,
//! with azimuth 0 straight ahead and positive to the robot's left (REP 103). No event, no line.

use std::fmt::Write as _;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use miro_rl_core::time::RosTime;

use clap::Subcommand;
use miro_hearing::synth::level_for_snr;
use miro_hearing::{
    Event, Hearing, HearingConfig, HearingFile, Input, MicArray, RobotPose, Source, Synth, SynthConfig, BLOCK_LEN,
    BLOCK_SAMPLES,
};
use serde::Serialize;

use super::Io;
use crate::error::{CliError, Result};

/// `miro-rl sound ...` as clap sees it.
#[derive(Debug, Subcommand)]
pub enum RawSound {
    /// Find sound events and their direction in a 4-channel 20 kHz 16-bit WAV (L, R, C, T).
    Locate(RawLocate),
    /// Write a 4-channel 20 kHz WAV of one sound from a simulated source at a given azimuth.
    Synth(RawSynth),
}

#[derive(Debug, clap::Args)]
pub struct RawLocate {
    /// The WAV file to read.
    #[arg(value_name = "FILE.wav")]
    pub file: PathBuf,
    /// Hearing config file (top-level key `hearing:`); default: the built-in defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print one JSON object per event, one per line, instead of the readable table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct RawSynth {
    /// Direction of the source, degrees: 0 straight ahead, positive to the robot's left.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub azimuth: f64,
    /// Where to write the WAV.
    #[arg(long, value_name = "F.wav")]
    pub out: PathBuf,
    /// Signal over background noise at the microphones, dB.
    #[arg(long, value_name = "DB", default_value_t = 20.0, allow_hyphen_values = true)]
    pub snr: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The sound: a 150 ms noise burst (`noise`) or a 400 ms voice-like tone (`voice`).
    #[arg(long, default_value = "noise", value_parser = ["noise", "voice"])]
    pub kind: String,
    /// When the sound starts, seconds; the file lasts until 0.6 s after it ends.
    #[arg(long, value_name = "S", default_value_t = 0.5)]
    pub at: f64,
    /// Print one JSON object instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

/// A checked `sound` command.
#[derive(Debug, Clone, PartialEq)]
pub enum SoundArgs {
    Locate { file: PathBuf, config: Option<PathBuf>, json: bool },
    Synth { azimuth_deg: f64, out: PathBuf, snr_db: f64, seed: u64, voice: bool, at: f64, json: bool },
}

// The numbers are checked finite in `from_raw`, so equality is an equivalence.
impl Eq for SoundArgs {}

impl SoundArgs {
    pub fn from_raw(raw: RawSound) -> Result<Self> {
        Ok(match raw {
            RawSound::Locate(r) => SoundArgs::Locate { file: r.file, config: r.config, json: r.json },
            RawSound::Synth(r) => {
                if !r.azimuth.is_finite() || r.azimuth.abs() > 360.0 {
                    return Err(CliError::usage(format!("--azimuth {}: must be within -360..360 degrees", r.azimuth)));
                }
                if !r.snr.is_finite() || !(-30.0..=60.0).contains(&r.snr) {
                    return Err(CliError::usage(format!("--snr {}: must be within -30..60 dB", r.snr)));
                }
                if !r.at.is_finite() || !(0.1..=60.0).contains(&r.at) {
                    return Err(CliError::usage(format!("--at {}: must be within 0.1..60 seconds", r.at)));
                }
                SoundArgs::Synth {
                    azimuth_deg: r.azimuth,
                    out: r.out,
                    snr_db: r.snr,
                    seed: r.seed,
                    voice: r.kind == "voice",
                    at: r.at,
                    json: r.json,
                }
            }
        })
    }
}

pub fn run(args: &SoundArgs, io: &mut Io<'_>) -> Result<()> {
    match args {
        SoundArgs::Locate { file, config, json } => locate(file, config.as_deref(), *json, io),
        SoundArgs::Synth { azimuth_deg, out, snr_db, seed, voice, at, json } => {
            synth(*azimuth_deg, out, *snr_db, *seed, *voice, *at, *json, io)
        }
    }
}

/// One line of `locate --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocatedEvent {
    pub t: f64,
    pub azimuth_deg: f64,
    pub level: f64,
    pub confidence: f64,
    pub front_back_resolved: bool,
}

fn load_config(path: Option<&Path>) -> Result<HearingConfig> {
    match path {
        Some(p) => Ok(miro_rl_store::load_config::<HearingFile>(p)?.hearing),
        None => Ok(HearingConfig::default()),
    }
}

/// Reads the WAV's samples as channel-major blocks of 4 x 500; refuses anything but 4 channels,
/// 20 kHz, 16-bit integer PCM.
pub fn read_blocks(path: &Path) -> Result<(Vec<[i16; BLOCK_LEN]>, usize)> {
    let name = path.display();
    let reader = hound::WavReader::open(path).map_err(|e| match e {
        hound::Error::IoError(io) => CliError::usage(format!("cannot read {name}: {io}")),
        other => CliError::usage(format!("{name}: not a WAV file this can read: {other}")),
    })?;
    let spec = reader.spec();
    if spec.channels != 4 {
        return Err(CliError::usage(format!(
            "{name}: has {} channel(s); MiRo's microphones are 4 (left, right, centre, tail)",
            spec.channels
        )));
    }
    if spec.sample_rate != 20_000 {
        return Err(CliError::usage(format!(
            "{name}: sample rate {} Hz; MiRo's microphones run at 20000 Hz",
            spec.sample_rate
        )));
    }
    if spec.bits_per_sample != 16 || spec.sample_format != hound::SampleFormat::Int {
        return Err(CliError::usage(format!(
            "{name}: {}-bit {:?} samples; this needs 16-bit integer PCM",
            spec.bits_per_sample, spec.sample_format
        )));
    }
    let mut blocks = Vec::new();
    let mut block = [0i16; BLOCK_LEN];
    let mut i = 0usize;
    for s in reader.into_samples::<i16>() {
        let s = s.map_err(|e| CliError::usage(format!("{name}: {e}")))?;
        let (frame, ch) = (i / 4, i % 4);
        block[ch * BLOCK_SAMPLES + frame % BLOCK_SAMPLES] = s;
        i += 1;
        if i == 4 * BLOCK_SAMPLES {
            blocks.push(block);
            i = 0;
        }
    }
    Ok((blocks, i / 4))
}

fn locate(path: &Path, config: Option<&Path>, json: bool, io: &mut Io<'_>) -> Result<()> {
    let cfg = load_config(config)?;
    let (blocks, leftover) = read_blocks(path)?;
    if leftover > 0 {
        io.warn(&format!("the last {leftover} samples (less than one 500-sample block) were not heard"));
    }
    // Digital silence after the file lets a sound at its very end complete its analysis window.
    let tail = cfg.ring_samples().div_ceil(BLOCK_SAMPLES);
    let silence = [0i16; BLOCK_LEN];
    let mut hearing = Hearing::new(cfg);
    let mut events = Vec::new();
    let mut found = Vec::new();
    for (k, b) in blocks.iter().chain(std::iter::repeat_n(&silence, tail)).enumerate() {
        events.clear();
        hearing.handle(Input::Mics(b), RosTime::from_secs((k + 1) as f64 * miro_hearing::BLOCK_SECONDS), &mut events);
        for e in &events {
            match e {
                Event::Sound(s) => found.push(LocatedEvent {
                    t: s.t.secs(),
                    azimuth_deg: s.azimuth.to_degrees(),
                    level: s.level,
                    confidence: s.confidence,
                    front_back_resolved: s.front_back_resolved,
                }),
                Event::Refused { t, reason } => io.warn(&format!("block at {:.3} s refused: {reason}", t.secs())),
                Event::Level { .. } => {}
            }
        }
    }
    if json {
        let mut text = String::new();
        for e in &found {
            let line = serde_json::to_string(e).map_err(|e| CliError::failure(format!("cannot write JSON: {e}")))?;
            text.push_str(&line);
            text.push('\n');
        }
        io.print(&text)
    } else {
        let mut text = format!(
            "{}: {:.2} s of audio, {} sound event(s)\n",
            path.display(),
            (blocks.len() * BLOCK_SAMPLES) as f64 / miro_hearing::SAMPLE_RATE,
            found.len()
        );
        if !found.is_empty() {
            let _ =
                writeln!(text, "{:>9} {:>12} {:>9} {:>11}  front/back", "t (s)", "azimuth (°)", "level", "confidence");
        }
        for e in &found {
            let fb = if e.front_back_resolved { "resolved" } else { "assumed front" };
            let _ =
                writeln!(text, "{:>9.3} {:>12.1} {:>9.4} {:>11.2}  {fb}", e.t, e.azimuth_deg, e.level, e.confidence);
        }
        io.print(&text)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
struct SynthReport {
    out: PathBuf,
    azimuth_deg: f64,
    snr_db: f64,
    seed: u64,
    kind: &'static str,
    onset: f64,
    seconds: f64,
}

#[allow(clippy::too_many_arguments)]
fn synth(
    azimuth_deg: f64,
    out: &Path,
    snr_db: f64,
    seed: u64,
    voice: bool,
    at: f64,
    json: bool,
    io: &mut Io<'_>,
) -> Result<()> {
    let cfg = SynthConfig::default();
    let pose = RobotPose::default();
    let position = pose.point_at(azimuth_deg.to_radians(), 1.5, MicArray::miro_e().ear_height());
    let level = level_for_snr(snr_db, cfg.noise_rms, 1.5);
    let source = if voice {
        Source::voice(position, at, 0.4, level, 180.0)
    } else {
        Source::noise_burst(position, at, 0.15, level, seed ^ 0x5eed)
    };
    let seconds = at + source.duration() + 0.6;
    let mut s = Synth::new(cfg, seed);
    let spec = hound::WavSpec {
        channels: 4,
        sample_rate: 20_000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut bytes = Vec::new();
    {
        let fail = |e: hound::Error| CliError::failure(format!("cannot encode the WAV: {e}"));
        let mut w = hound::WavWriter::new(Cursor::new(&mut bytes), spec).map_err(fail)?;
        let sources = [source];
        while s.time() < seconds {
            let b = s.block(&sources, &pose);
            for i in 0..BLOCK_SAMPLES {
                for c in 0..4 {
                    w.write_sample(b[c * BLOCK_SAMPLES + i]).map_err(fail)?;
                }
            }
        }
        w.finalize().map_err(fail)?;
    }
    miro_rl_store::write_atomic(out, &bytes)?;
    let report = SynthReport {
        out: out.to_path_buf(),
        azimuth_deg,
        snr_db,
        seed,
        kind: if voice { "voice" } else { "noise" },
        onset: at,
        seconds: s.time(),
    };
    io.report(json, &report, |r| {
        format!(
            "wrote {}: {:.2} s, 4 channels at 20 kHz: a {} from {} degrees at {} dB SNR starting at {} s (seed {})\n",
            r.out.display(),
            r.seconds,
            if r.kind == "voice" { "voice-like tone" } else { "noise burst" },
            r.azimuth_deg,
            r.snr_db,
            r.onset,
            r.seed
        )
    })
}
