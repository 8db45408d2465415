//! The hearing's parameters (`hearing:` in a config file), with their checks.

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use serde::{Deserialize, Serialize};

use crate::geometry::{BLOCK_SAMPLES, SAMPLE_RATE, SPEED_OF_SOUND};

/// How the lag between two microphones is refined below one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Refine {
    /// A parabola through the best integer lag and its two neighbours (MiRo's demo).
    Parabolic,
    /// The band-limited cross-correlation evaluated on a grid of `1/upsample` samples round the
    /// peak (what a zero-padded IFFT `upsample` times longer gives), then a parabola on that grid.
    Upsampled,
}

/// What to do with a sound heard while the robot's own motors run (or just after).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WhileMoving {
    /// No sound event (MiRo's demo ignores audio while its motors are loud).
    Ignore,
    /// Report it, with `during_motion: true`.
    Flag,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HearingConfig {
    /// m/s.
    pub speed_of_sound: f64,
    /// Time constant of the fast power envelope of the two ears, seconds.
    pub fast_time_constant: f64,
    /// Time constant of the background power level, seconds (ten times slower while a sound is
    /// above the threshold, so a sound does not raise its own background much).
    pub background_time_constant: f64,
    /// An onset is the fast envelope rising this many dB above the background.
    pub onset_threshold_db: f64,
    /// ...and above this RMS level (fraction of full scale), so a near-silent room does not
    /// trigger on the faintest click.
    pub min_level: f64,
    /// After an onset, no new onset for this long, seconds (one clap is one event).
    pub refractory: f64,
    /// Samples per channel in the analysis window (spans several blocks).
    pub window: usize,
    /// The window starts this many samples before the detected onset.
    pub pre_onset: usize,
    /// Frequency band used by the cross-correlation, Hz.
    pub band_low_hz: f64,
    pub band_high_hz: f64,
    /// Weighting exponent of the cross-spectrum: 1 is GCC-PHAT, 0 plain cross-correlation.
    pub phat_beta: f64,
    pub refine: Refine,
    /// Grid steps per sample for `refine: upsampled`.
    pub upsample: u32,
    /// The elevation assumed for a source (rad); 0 is the ears' height. The ear lag measures the
    /// cone angle, so a raised source would otherwise read as nearer straight ahead.
    pub source_elevation: f64,
    /// Front/back is resolved only when the front and back candidates predict lags at the tail
    /// microphone that differ by at least this many samples...
    pub front_back_min_separation: f64,
    /// ...and the mean normalised cross-correlation at the two predictions differs by at least this.
    pub front_back_margin: f64,
    /// Events with a lower confidence (0..1) are not reported.
    pub min_confidence: f64,
    pub while_moving: WhileMoving,
    /// Audio this long after the motors stop still counts as during motion, seconds. (An onset
    /// whose analysis window closes after the motors were reported running counts as well: their
    /// start is reported late.)
    pub motor_holdoff: f64,
    /// A block where more than this fraction of a channel's samples sit at full scale is refused.
    pub max_saturated_fraction: f64,
}

impl Default for HearingConfig {
    fn default() -> Self {
        HearingConfig {
            speed_of_sound: SPEED_OF_SOUND,
            fast_time_constant: 0.01,
            background_time_constant: 0.5,
            onset_threshold_db: 2.5,
            min_level: 0.0005,
            refractory: 0.5,
            window: 2048,
            pre_onset: 200,
            band_low_hz: 200.0,
            band_high_hz: 7000.0,
            phat_beta: 0.5,
            refine: Refine::Upsampled,
            upsample: 16,
            source_elevation: 0.0,
            front_back_min_separation: 2.0,
            front_back_margin: 0.03,
            min_confidence: 0.05,
            while_moving: WhileMoving::Ignore,
            motor_holdoff: 0.3,
            max_saturated_fraction: 0.1,
        }
    }
}

impl HearingConfig {
    /// Samples the ring buffer must hold: the window and its lead-in, plus the block in hand.
    pub fn ring_samples(&self) -> usize {
        (self.window + self.pre_onset).div_ceil(BLOCK_SAMPLES) * BLOCK_SAMPLES + 2 * BLOCK_SAMPLES
    }
}

impl Validate for HearingConfig {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check_range(prefix, "speed_of_sound", self.speed_of_sound, 250.0, 400.0, false)?;
        check_range(prefix, "fast_time_constant", self.fast_time_constant, 0.0001, 0.1, false)?;
        check_range(prefix, "background_time_constant", self.background_time_constant, 0.05, 60.0, false)?;
        if self.background_time_constant <= self.fast_time_constant {
            return Err(ConfigError::new(
                join(prefix, "background_time_constant"),
                "must be longer than fast_time_constant",
            ));
        }
        check_range(prefix, "onset_threshold_db", self.onset_threshold_db, 0.0, 40.0, true)?;
        check_range(prefix, "min_level", self.min_level, 0.0, 1.0, false)?;
        check_range(prefix, "refractory", self.refractory, 0.0, 60.0, false)?;
        check_range(prefix, "window", self.window as f64, 256.0, 8192.0, false)?;
        check_range(prefix, "pre_onset", self.pre_onset as f64, 0.0, 2000.0, false)?;
        check_range(prefix, "band_low_hz", self.band_low_hz, 0.0, SAMPLE_RATE / 2.0, false)?;
        check_range(prefix, "band_high_hz", self.band_high_hz, 0.0, SAMPLE_RATE / 2.0, false)?;
        if self.band_high_hz - self.band_low_hz < 200.0 {
            return Err(ConfigError::new(join(prefix, "band_high_hz"), "must be at least 200 Hz above band_low_hz"));
        }
        check_range(prefix, "phat_beta", self.phat_beta, 0.0, 1.0, false)?;
        check_range(prefix, "upsample", self.upsample as f64, 1.0, 256.0, false)?;
        check_range(prefix, "source_elevation", self.source_elevation, -1.2, 1.2, false)?;
        check_range(prefix, "front_back_min_separation", self.front_back_min_separation, 0.0, 20.0, false)?;
        check_range(prefix, "front_back_margin", self.front_back_margin, 0.0, 1.0, false)?;
        check_range(prefix, "min_confidence", self.min_confidence, 0.0, 1.0, false)?;
        check_range(prefix, "motor_holdoff", self.motor_holdoff, 0.0, 10.0, false)?;
        check_range(prefix, "max_saturated_fraction", self.max_saturated_fraction, 0.0, 1.0, false)?;
        Ok(())
    }
}

/// A config file whose top-level key is `hearing:`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HearingFile {
    pub hearing: HearingConfig,
}

impl Validate for HearingFile {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        self.hearing.validate(&join(prefix, "hearing"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_key() {
        HearingConfig::default().validate("hearing").unwrap();
        let cfg = HearingConfig { band_high_hz: 20_000.0, ..HearingConfig::default() };
        assert_eq!(cfg.validate("hearing").unwrap_err().key, "hearing.band_high_hz");
        let cfg = HearingConfig { speed_of_sound: f64::NAN, ..HearingConfig::default() };
        assert_eq!(cfg.validate("hearing").unwrap_err().key, "hearing.speed_of_sound");
        let cfg = HearingConfig { window: 10, ..HearingConfig::default() };
        assert!(cfg.validate("").is_err());
    }

    #[test]
    fn the_ring_holds_the_window() {
        let cfg = HearingConfig::default();
        assert!(cfg.ring_samples() >= cfg.window + cfg.pre_onset + BLOCK_SAMPLES);
        assert_eq!(cfg.ring_samples() % BLOCK_SAMPLES, 0);
    }
}
