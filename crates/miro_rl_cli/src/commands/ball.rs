//! `miro-rl ball detect IMAGE... [--config FILE] [--json]`: find the ball in photos or saved camera frames with
//! the detector the vision node runs (`miro_vision::ball`).
//!
//! Prints one line per image; with `--json`, one JSON object per line:
//! `{"image", "seen", "centre": [x, y] or null, "radius" or null, "score", "bearing", "elevation", "range"}`,
//! pixels in the image's own frame (pixel centres at integers). Bearing (positive left) and elevation (positive
//! up) are in radians and the range in metres, from MiRo-E's camera model at the image's size and the configured
//! ball diameter: meaningful for MiRo-E camera frames only. The config file has the top-level key `ball:`
//! (see `miro_vision::ball::BallConfig`); default: MiRo's demo's blue.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Subcommand;
use image::RgbImage;
use miro_vision::ball::{BallConfig, BallDetector, BallFile, BallPercept};
use miro_vision::camera::CameraModel;
use serde::Serialize;

use super::face::read_photo;
use super::{config_source, Io};
use crate::error::{CliError, Result};

/// `miro-rl ball ...` as clap sees it.
#[derive(Debug, Subcommand)]
pub enum RawBall {
    /// Find the ball (the largest round blob of its colour) in images.
    Detect(RawDetect),
}

#[derive(Debug, clap::Args)]
pub struct RawDetect {
    /// Ball config file (top-level key `ball:`); default: the built-in blue ball.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Images (JPEG or PNG).
    #[arg(value_name = "IMAGE", required = true)]
    pub images: Vec<PathBuf>,
    /// One JSON object per image, one per line.
    #[arg(long)]
    pub json: bool,
}

/// A checked `ball` command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BallArgs {
    Detect { config: Option<PathBuf>, images: Vec<PathBuf>, json: bool },
}

impl BallArgs {
    pub fn from_raw(raw: RawBall) -> Result<BallArgs> {
        Ok(match raw {
            RawBall::Detect(r) => BallArgs::Detect { config: r.config, images: r.images, json: r.json },
        })
    }
}

/// One image in `detect`'s output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BallRow {
    pub image: String,
    pub seen: bool,
    pub centre: Option<[f32; 2]>,
    pub radius: Option<f32>,
    pub score: Option<f32>,
    pub bearing: Option<f64>,
    pub elevation: Option<f64>,
    pub range: Option<f64>,
}

/// Loads a ball config file (top-level key `ball:`), or the built-in defaults.
pub fn load_config(path: Option<&Path>) -> Result<BallConfig> {
    match path {
        Some(p) => Ok(miro_rl_store::load_config::<BallFile>(p)?.ball),
        None => Ok(BallConfig::default()),
    }
}

/// Detects the ball in one image.
pub fn detect_one(detector: &mut BallDetector, image: &Path, img: &RgbImage) -> BallRow {
    let sighting = detector.detect(img);
    let camera = CameraModel::miro_e(img.width(), img.height());
    let percept = sighting.and_then(|s| BallPercept::new(s, &camera, detector.config().diameter_m));
    BallRow {
        image: image.display().to_string(),
        seen: sighting.is_some(),
        centre: sighting.map(|s| s.centre),
        radius: sighting.map(|s| s.radius),
        score: sighting.map(|s| s.score),
        bearing: percept.map(|p| p.bearing),
        elevation: percept.map(|p| p.elevation),
        range: percept.map(|p| p.range),
    }
}

pub fn run(args: &BallArgs, io: &mut Io<'_>) -> Result<()> {
    let BallArgs::Detect { config, images, json } = args;
    let cfg = load_config(config.as_deref())?;
    let mut detector = BallDetector::new(cfg);
    if !json {
        io.print(&format!("Ball detection (config: {})\n", config_source(config.as_deref())))?;
    }
    for image in images {
        let img = read_photo(image)?;
        let row = detect_one(&mut detector, image, &img);
        if *json {
            let line = serde_json::to_string(&row).map_err(|e| CliError::failure(format!("cannot write JSON: {e}")))?;
            io.print(&format!("{line}\n"))?;
        } else {
            io.print(&text_line(&row))?;
        }
    }
    Ok(())
}

fn text_line(row: &BallRow) -> String {
    let mut s = format!("{}  ", row.image);
    match (row.centre, row.radius) {
        (Some([x, y]), Some(r)) => {
            let _ = write!(s, "ball at ({x:.1}, {y:.1}) radius {r:.1} px");
            if let (Some(b), Some(e), Some(d)) = (row.bearing, row.elevation, row.range) {
                let _ = write!(
                    s,
                    "  bearing {:.1} deg elevation {:.1} deg range {:.2} m (MiRo-E camera)",
                    b.to_degrees(),
                    e.to_degrees(),
                    d
                );
            }
        }
        _ => s.push_str("no ball"),
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use miro_vision::synth::{render, BallPlacement, Scene};

    #[test]
    fn row_for_a_rendered_ball_and_for_none() {
        let mut det = BallDetector::new(BallConfig::default());
        let img = render(&Scene { balls: vec![BallPlacement::blue([200.0, 100.0], 20.0)], ..Scene::new(640, 360) });
        let row = detect_one(&mut det, Path::new("a.png"), &img);
        assert!(row.seen);
        let [x, y] = row.centre.unwrap();
        assert!((x - 200.0).abs() < 1.0 && (y - 100.0).abs() < 1.0, "{row:?}");
        assert!(row.bearing.unwrap() > 0.0 && row.elevation.unwrap() > 0.0 && row.range.unwrap() > 0.1);
        assert!(text_line(&row).contains("ball at (200"), "{}", text_line(&row));
        let empty = detect_one(&mut det, Path::new("b.png"), &render(&Scene::new(640, 360)));
        assert!(!empty.seen && empty.centre.is_none() && empty.range.is_none());
        assert_eq!(text_line(&empty), "b.png  no ball\n");
        let v = serde_json::to_value(&empty).unwrap();
        assert_eq!(v["seen"], false);
        assert!(v["centre"].is_null());
    }
}
