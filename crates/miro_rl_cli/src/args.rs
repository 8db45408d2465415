//! Argument parsing and validation, kept apart from doing anything (as ripgrep does): clap
//! parses the command line into [`RawCli`], and [`Args::from_raw`] checks it and turns it into
//! the [`Args`] the commands run from. Nothing here reads a file.

use std::ffi::OsString;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::error::{CliError, Result};

/// The command line as clap sees it.
#[derive(Debug, Parser)]
#[command(
    name = "miro-rl",
    version,
    about = "Q-learning for the MiRo-E robot: the energy and engagement levels in simulation",
    long_about = None,
    propagate_version = true
)]
pub struct RawCli {
    #[command(subcommand)]
    pub command: RawCommand,
}

#[derive(Debug, Subcommand)]
pub enum RawCommand {
    /// Train the energy level in its simulated environment and report the learned threshold.
    /// The figure: Q(play) and Q(go to dock) against the battery level (the paper's Fig. 3).
    TrainEnergy(RawTrainEnergy),
    /// Train many seeds in parallel and report the distribution of the learned threshold.
    SweepEnergy(RawSweepEnergy),
    /// Run the engagement level against a synthetic user (a persona file).
    /// The figure: each action's probability across episodes, per motion state (the paper's Fig. 4).
    SimulateEngagement(RawSimulateEngagement),
    /// Print a table file readably (the file is only read).
    Inspect(RawInspect),
    /// Sound: locate sound events in a 4-channel microphone WAV, or synthesise one.
    #[command(subcommand)]
    Sound(crate::commands::sound::RawSound),
    /// Faces: enroll people from photos into a gallery, identify the faces in photos.
    #[command(subcommand)]
    Face(crate::commands::face::RawFace),
    /// Ball: find the ball (MiRo's blue toy by default) in images.
    #[command(subcommand)]
    Ball(crate::commands::ball::RawBall),
}

/// What a training command takes and leaves besides its inputs (train-energy, simulate-engagement).
#[derive(Debug, clap::Args)]
pub struct RawRun {
    /// Seed of the random number generator (Xoshiro256++).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Save the learned table to this file (YAML).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the command's figure (see above); .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct RawTrainEnergy {
    /// Energy config file (top-level key `energy:`); default: the built-in paper defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub run: RawRun,
}

#[derive(Debug, clap::Args)]
pub struct RawSweepEnergy {
    /// Number of seeds to train.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub seeds: u64,
    /// Energy config file (top-level key `energy:`); default: the built-in paper defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The first seed; seeds S..S+N are trained.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub first_seed: u64,
    /// Worker threads; default: all cores.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Print one JSON object on stdout instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct RawSimulateEngagement {
    /// Persona file (a synthetic user).
    #[arg(long, value_name = "FILE")]
    pub persona: PathBuf,
    /// Engagement config file (top-level key `engagement:`); default: the built-in defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Number of episodes.
    #[arg(long, value_name = "N", default_value_t = 20,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub episodes: u32,
    #[command(flatten)]
    pub run: RawRun,
}

#[derive(Debug, clap::Args)]
pub struct RawInspect {
    /// The table file to read.
    #[arg(value_name = "TABLE")]
    pub table: PathBuf,
    /// Print one JSON object on stdout instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

/// How a plot file is written, chosen by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotFormat {
    Svg,
    Png,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotTarget {
    pub path: PathBuf,
    pub format: PlotFormat,
}

impl PlotTarget {
    /// `.svg` or `.png` (any case); anything else is a usage error.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let format = match ext.as_deref() {
            Some("svg") => PlotFormat::Svg,
            Some("png") => PlotFormat::Png,
            _ => {
                return Err(CliError::usage(format!(
                    "--plot {}: the file name must end in .svg or .png",
                    path.display()
                )))
            }
        };
        Ok(PlotTarget { path: path.to_path_buf(), format })
    }
}

/// A training command's seed and outputs, checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Run {
    pub seed: u64,
    /// Where to save the learned table.
    pub out: Option<PathBuf>,
    pub plot: Option<PlotTarget>,
    pub json: bool,
}

impl Run {
    fn from_raw(r: RawRun) -> Result<Run> {
        let plot = r.plot.as_deref().map(PlotTarget::from_path).transpose()?;
        Ok(Run { seed: r.seed, out: r.out, plot, json: r.json })
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrainEnergy {
    pub config: Option<PathBuf>,
    pub run: Run,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepEnergy {
    pub config: Option<PathBuf>,
    pub first_seed: u64,
    pub seeds: u64,
    pub threads: NonZeroUsize,
    pub json: bool,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SimulateEngagement {
    pub persona: PathBuf,
    pub config: Option<PathBuf>,
    pub episodes: u32,
    pub run: Run,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Inspect {
    pub table: PathBuf,
    pub json: bool,
}

/// A checked command, ready to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Args {
    TrainEnergy(TrainEnergy),
    SweepEnergy(SweepEnergy),
    SimulateEngagement(SimulateEngagement),
    Inspect(Inspect),
    Sound(crate::commands::sound::SoundArgs),
    Face(crate::commands::face::FaceArgs),
    Ball(crate::commands::ball::BallArgs),
}

/// The number of worker threads to use when none is asked for: every core.
pub fn default_threads() -> NonZeroUsize {
    std::thread::available_parallelism().unwrap_or(NonZeroUsize::MIN)
}

impl Args {
    /// Parses a command line (program name first). A clap error (which includes `--help` and
    /// `--version`) is returned as is, for the caller to print.
    pub fn parse<I, T>(args: I) -> std::result::Result<Result<Args>, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<OsString> + Clone,
    {
        RawCli::try_parse_from(args).map(|raw| Args::from_raw(raw.command))
    }

    /// Checks what clap cannot: plot file extensions, seed ranges.
    pub fn from_raw(raw: RawCommand) -> Result<Args> {
        Ok(match raw {
            RawCommand::TrainEnergy(r) => {
                Args::TrainEnergy(TrainEnergy { config: r.config, run: Run::from_raw(r.run)? })
            }
            RawCommand::SweepEnergy(r) => {
                if r.first_seed.checked_add(r.seeds - 1).is_none() {
                    return Err(CliError::usage(format!(
                        "--first-seed {} --seeds {}: the seeds run past {}",
                        r.first_seed,
                        r.seeds,
                        u64::MAX
                    )));
                }
                let threads = match r.threads {
                    Some(n) => NonZeroUsize::new(n as usize).unwrap_or(NonZeroUsize::MIN),
                    None => default_threads(),
                };
                Args::SweepEnergy(SweepEnergy {
                    config: r.config,
                    first_seed: r.first_seed,
                    seeds: r.seeds,
                    threads,
                    json: r.json,
                })
            }
            RawCommand::SimulateEngagement(r) => Args::SimulateEngagement(SimulateEngagement {
                persona: r.persona,
                config: r.config,
                episodes: r.episodes,
                run: Run::from_raw(r.run)?,
            }),
            RawCommand::Inspect(r) => Args::Inspect(Inspect { table: r.table, json: r.json }),
            RawCommand::Sound(r) => Args::Sound(crate::commands::sound::SoundArgs::from_raw(r)?),
            RawCommand::Face(r) => Args::Face(crate::commands::face::FaceArgs::from_raw(r)?),
            RawCommand::Ball(r) => Args::Ball(crate::commands::ball::BallArgs::from_raw(r)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(line: &str) -> Result<Args> {
        Args::parse(std::iter::once("miro-rl").chain(line.split_whitespace())).expect("clap accepts it")
    }

    #[test]
    fn defaults() {
        assert_eq!(
            parse("train-energy").unwrap(),
            Args::TrainEnergy(TrainEnergy { config: None, run: Run { seed: 0, out: None, plot: None, json: false } })
        );
        match parse("simulate-engagement --persona p.yaml").unwrap() {
            Args::SimulateEngagement(s) => assert_eq!((s.episodes, s.run.seed), (20, 0)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn plot_extension_picks_the_format() {
        match parse("train-energy --plot Q.PNG").unwrap() {
            Args::TrainEnergy(t) => assert_eq!(t.run.plot.unwrap().format, PlotFormat::Png),
            other => panic!("{other:?}"),
        }
        let e = parse("train-energy --plot q.pdf").unwrap_err();
        assert!(e.message.contains("q.pdf") && e.message.contains(".svg or .png"), "{e}");
        assert!(parse("train-energy --plot q").is_err());
    }

    #[test]
    fn clap_refuses_nonsense() {
        for line in [
            "sweep-energy",
            "sweep-energy --seeds 0",
            "train-energy --seed -1",
            "simulate-engagement",
            "inspect",
            "train-energy --bogus",
        ] {
            let args = std::iter::once("miro-rl").chain(line.split_whitespace());
            assert!(Args::parse(args).is_err(), "{line}");
        }
    }

    #[test]
    fn seed_ranges_may_not_overflow() {
        let line = format!("sweep-energy --seeds 2 --first-seed {}", u64::MAX);
        assert!(parse(&line).is_err());
        let line = format!("sweep-energy --seeds 1 --first-seed {}", u64::MAX);
        assert!(parse(&line).is_ok());
    }
}
