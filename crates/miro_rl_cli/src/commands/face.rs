//! `miro-rl face enroll|identify|forget`: manage a face gallery from photos, with the same
//! detector (rustface), decoder and encoder (dlib's ResNet) the vision node runs.
//!
//! - `enroll --gallery FILE --id NAME IMAGE...` adds NAME from the one face in each image; an
//!   image with no face or several faces is refused, naming the file, and nothing is saved. A face
//!   that already matches someone else in the gallery is refused too. The gallery is created if
//!   missing and saved atomically; a corrupt gallery is refused and left untouched.
//! - `identify --gallery FILE IMAGE... [--json]` prints one line per face found; with `--json`, one
//!   JSON object per line: `{"image", "box": [x, y, w, h], "id": name or "_guest", "distance",
//!   "threshold"}` (Euclidean distance to the nearest enrolled face; `null` for an empty gallery).
//! - `forget --gallery FILE --id NAME` deletes a person.
//!
//! Models: `--models DIR`, else `$MIRO_RL_MODELS`, else the install prefix's
//! `share/miro_rl/models`, else scripts/fetch-models.sh's cache.

use std::path::{Path, PathBuf};

use clap::Subcommand;
use image::RgbImage;
use miro_face_dlib::{find_models_dir, DlibEncoder};
use miro_rl_core::engagement::validate_person_id;
use miro_rl_store::gallery::{load_gallery, load_gallery_if_present, save_gallery, GalleryFileError};
use miro_rl_store::photo::load_photo;
use miro_vision::face::{Detection, DetectorConfig, Embedding, FaceDetector, FaceEncoder};
use miro_vision::gallery::Gallery;
use serde::Serialize;

use super::Io;
use crate::error::{CliError, Result};

/// `miro-rl face ...` as clap sees it.
#[derive(Debug, Subcommand)]
pub enum RawFace {
    /// Add a person to a gallery from photos that each show exactly that person's face.
    Enroll(RawEnroll),
    /// Name the faces in photos (enrolled people by id, anyone else as _guest).
    Identify(RawIdentify),
    /// Delete a person from a gallery.
    Forget(RawForget),
}

/// Where dlib's models are (`enroll`, `identify`).
#[derive(Debug, clap::Args)]
pub struct RawModels {
    /// Folder with dlib's models (default: $MIRO_RL_MODELS, the install prefix, the fetch cache).
    #[arg(long, value_name = "DIR")]
    pub models: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct RawEnroll {
    /// The gallery file (YAML); created if missing.
    #[arg(long, value_name = "FILE")]
    pub gallery: PathBuf,
    /// The person's id (letters, digits, - _ .; not starting with _ or .).
    #[arg(long, value_name = "NAME")]
    pub id: String,
    #[command(flatten)]
    pub models: RawModels,
    /// Distance under which two faces are the same person, for a new gallery (dlib: 0.6).
    #[arg(long, value_name = "D")]
    pub threshold: Option<f32>,
    /// Photos (JPEG or PNG), each with exactly one face.
    #[arg(value_name = "IMAGE", required = true)]
    pub images: Vec<PathBuf>,
    /// Print one JSON object instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct RawIdentify {
    /// The gallery file (YAML).
    #[arg(long, value_name = "FILE")]
    pub gallery: PathBuf,
    #[command(flatten)]
    pub models: RawModels,
    /// Photos (JPEG or PNG).
    #[arg(value_name = "IMAGE", required = true)]
    pub images: Vec<PathBuf>,
    /// One JSON object per face, one per line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct RawForget {
    /// The gallery file (YAML).
    #[arg(long, value_name = "FILE")]
    pub gallery: PathBuf,
    #[arg(long, value_name = "NAME")]
    pub id: String,
    #[arg(long)]
    pub json: bool,
}

/// A checked `face` command.
#[derive(Debug, Clone, PartialEq)]
pub enum FaceArgs {
    Enroll {
        gallery: PathBuf,
        id: String,
        models: Option<PathBuf>,
        threshold: Option<f32>,
        images: Vec<PathBuf>,
        json: bool,
    },
    Identify {
        gallery: PathBuf,
        models: Option<PathBuf>,
        images: Vec<PathBuf>,
        json: bool,
    },
    Forget {
        gallery: PathBuf,
        id: String,
        json: bool,
    },
}

// The threshold is checked finite in `from_raw`, so equality is an equivalence.
impl Eq for FaceArgs {}

impl FaceArgs {
    pub fn from_raw(raw: RawFace) -> Result<FaceArgs> {
        let check_id = |id: &str| validate_person_id(id).map_err(|e| CliError::usage(format!("--id {id:?}: {e}")));
        Ok(match raw {
            RawFace::Enroll(r) => {
                check_id(&r.id)?;
                if let Some(t) = r.threshold {
                    if !(t.is_finite() && t > 0.0 && t < 10.0) {
                        return Err(CliError::usage(format!("--threshold {t}: must be in (0, 10)")));
                    }
                }
                FaceArgs::Enroll {
                    gallery: r.gallery,
                    id: r.id,
                    models: r.models.models,
                    threshold: r.threshold,
                    images: r.images,
                    json: r.json,
                }
            }
            RawFace::Identify(r) => {
                FaceArgs::Identify { gallery: r.gallery, models: r.models.models, images: r.images, json: r.json }
            }
            RawFace::Forget(r) => {
                check_id(&r.id)?;
                FaceArgs::Forget { gallery: r.gallery, id: r.id, json: r.json }
            }
        })
    }
}

fn gallery_err(e: GalleryFileError) -> CliError {
    match e {
        GalleryFileError::Save(_) => CliError::failure(e.to_string()),
        _ => CliError::usage(e.to_string()),
    }
}

fn open_encoder(models: Option<&Path>) -> Result<DlibEncoder> {
    let dir = find_models_dir(models).map_err(|e| CliError::usage(e.to_string()))?;
    DlibEncoder::open(&dir).map_err(|e| CliError::usage(e.to_string()))
}

/// Reads and decodes a photo or saved frame through the store (`miro_rl_store::photo`, the one
/// image reader), its errors naming the file.
pub(super) fn read_photo(path: &Path) -> Result<RgbImage> {
    load_photo(path).map_err(|e| CliError::usage(miro_rl_core::error::Chain(&e).to_string()))
}

#[derive(Debug, Serialize)]
struct EnrolledImage {
    image: String,
    #[serde(rename = "box")]
    bbox: [i32; 4],
}

#[derive(Debug, Serialize)]
struct EnrollReport {
    gallery: String,
    id: String,
    images: Vec<EnrolledImage>,
    /// The person's embeddings in the gallery now.
    embeddings: usize,
    persons: usize,
}

/// One face in `identify`'s output.
#[derive(Debug, Serialize)]
pub struct IdentifiedFace {
    pub image: String,
    #[serde(rename = "box")]
    pub bbox: [i32; 4],
    pub id: String,
    /// Distance to the nearest enrolled face (None: the gallery is empty).
    pub distance: Option<f32>,
    pub threshold: f32,
}

pub fn run(args: &FaceArgs, io: &mut Io<'_>) -> Result<()> {
    match args {
        FaceArgs::Enroll { gallery, id, models, threshold, images, json } => {
            enroll(gallery, id, models.as_deref(), *threshold, images, *json, io)
        }
        FaceArgs::Identify { gallery, models, images, json } => identify(gallery, models.as_deref(), images, *json, io),
        FaceArgs::Forget { gallery, id, json } => forget(gallery, id, *json, io),
    }
}

fn the_one_face(path: &Path, faces: &[Detection]) -> Result<Detection> {
    match faces {
        [one] => Ok(*one),
        [] => Err(CliError::usage(format!("{}: no face found (enrollment needs exactly one)", path.display()))),
        many => Err(CliError::usage(format!(
            "{}: {} faces found (enrollment needs exactly one)",
            path.display(),
            many.len()
        ))),
    }
}

fn enroll(
    path: &Path,
    id: &str,
    models: Option<&Path>,
    threshold: Option<f32>,
    images: &[PathBuf],
    json: bool,
    io: &mut Io<'_>,
) -> Result<()> {
    // The gallery first: a corrupt one is refused before any work (and left untouched).
    let existing = load_gallery_if_present(path).map_err(gallery_err)?;
    let mut encoder = open_encoder(models)?;
    let model = encoder.model();
    let mut gallery = match existing {
        Some(g) => {
            g.check_model(&model).map_err(|e| CliError::usage(format!("{}: {e}", path.display())))?;
            if threshold.is_some_and(|t| t != g.threshold) {
                io.warn(&format!("--threshold ignored: {} already has threshold {}", path.display(), g.threshold));
            }
            g
        }
        None => {
            let mut g = Gallery::new(&model);
            if let Some(t) = threshold {
                g.threshold = t;
            }
            g
        }
    };
    let mut detector = FaceDetector::new(DetectorConfig::default());
    let mut embeddings: Vec<Embedding> = Vec::new();
    let mut report_images = Vec::new();
    for image in images {
        let img = read_photo(image)?;
        let face = the_one_face(image, &detector.detect_photo(&img))?;
        let e = encoder.encode(&img, &face.bbox).map_err(|e| CliError::usage(format!("{}: {e}", image.display())))?;
        if let Some(other) = gallery.identify(&e).id.filter(|o| o != id) {
            return Err(CliError::usage(format!(
                "{}: this face is already enrolled as {other:?} (nothing saved)",
                image.display()
            )));
        }
        embeddings.push(e);
        report_images.push(EnrolledImage { image: image.display().to_string(), bbox: face.bbox.rounded() });
    }
    let total = gallery.enroll(id, embeddings).map_err(|e| CliError::usage(e.to_string()))?;
    save_gallery(path, &gallery).map_err(gallery_err)?;
    let report = EnrollReport {
        gallery: path.display().to_string(),
        id: id.to_string(),
        images: report_images,
        embeddings: total,
        persons: gallery.persons.len(),
    };
    io.report(json, &report, |r| {
        let mut s = format!("enrolled {} from {} image(s) into {}\n", r.id, r.images.len(), r.gallery);
        for i in &r.images {
            s.push_str(&format!("  {}  face {:?}\n", i.image, i.bbox));
        }
        s.push_str(&format!("{} now has {} embedding(s); {} person(s) enrolled\n", r.id, r.embeddings, r.persons));
        s
    })
}

fn identify(path: &Path, models: Option<&Path>, images: &[PathBuf], json: bool, io: &mut Io<'_>) -> Result<()> {
    let gallery = load_gallery(path).map_err(gallery_err)?;
    let mut encoder = open_encoder(models)?;
    gallery.check_model(&encoder.model()).map_err(|e| CliError::usage(format!("{}: {e}", path.display())))?;
    let mut detector = FaceDetector::new(DetectorConfig::default());
    for image in images {
        let img = read_photo(image)?;
        let faces = detector.detect_photo(&img);
        if faces.is_empty() {
            io.warn(&format!("{}: no face found", image.display()));
        }
        for face in faces {
            let (id, distance) = match encoder.encode(&img, &face.bbox) {
                Ok(e) => {
                    let m = gallery.identify(&e);
                    (m.label().to_string(), m.distance)
                }
                Err(err) => {
                    io.warn(&format!("{}: face {:?}: {err}", image.display(), face.bbox.rounded()));
                    continue;
                }
            };
            let row = IdentifiedFace {
                image: image.display().to_string(),
                bbox: face.bbox.rounded(),
                id,
                distance: distance.is_finite().then_some(distance),
                threshold: gallery.threshold,
            };
            if json {
                let line =
                    serde_json::to_string(&row).map_err(|e| CliError::failure(format!("cannot write JSON: {e}")))?;
                io.print(&format!("{line}\n"))?;
            } else {
                let d = row.distance.map_or("-".to_string(), |d| format!("{d:.3}"));
                io.print(&format!(
                    "{}  box {:?}  {}  distance {} (threshold {})\n",
                    row.image, row.bbox, row.id, d, row.threshold
                ))?;
            }
        }
    }
    Ok(())
}

#[derive(Debug, Serialize)]
struct ForgetReport {
    gallery: String,
    id: String,
    existed: bool,
    persons: usize,
}

fn forget(path: &Path, id: &str, json: bool, io: &mut Io<'_>) -> Result<()> {
    let mut gallery = load_gallery(path).map_err(gallery_err)?;
    let existed = gallery.forget(id);
    if existed {
        save_gallery(path, &gallery).map_err(gallery_err)?;
    }
    let report =
        ForgetReport { gallery: path.display().to_string(), id: id.into(), existed, persons: gallery.persons.len() };
    io.report(json, &report, |r| {
        if r.existed {
            format!("forgot {} ({} person(s) left in {})\n", r.id, r.persons, r.gallery)
        } else {
            format!("{} was not in {} (nothing changed)\n", r.id, r.gallery)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn images() -> PathBuf {
        miro_face_dlib::find_test_images_dir().unwrap_or_else(|e| panic!("{e}"))
    }

    fn run_line(line: &[&str]) -> (Result<()>, String, String) {
        let argv = std::iter::once("miro-rl").chain(line.iter().copied());
        let args = crate::args::Args::parse(argv).expect("clap accepts it");
        let mut out = Vec::new();
        let mut err = Vec::new();
        let r = args.and_then(|a| {
            let mut io = Io { out: &mut out, err: &mut err, progress: false };
            crate::execute(&a, &mut io)
        });
        (r, String::from_utf8(out).unwrap(), String::from_utf8(err).unwrap())
    }

    #[test]
    fn enroll_then_identify_real_photos() {
        let dir = tempfile::tempdir().unwrap();
        let g = dir.path().join("gallery.yaml");
        let img = |f: &str| images().join(f).display().to_string();
        let gs = g.display().to_string();
        let (r, out, _) = run_line(&["face", "enroll", "--gallery", &gs, "--id", "obama", &img("obama.jpg")]);
        r.unwrap();
        assert!(out.contains("enrolled obama from 1 image"), "{out}");
        let (r, _, _) = run_line(&["face", "enroll", "--gallery", &gs, "--id", "biden", &img("biden.jpg"), "--json"]);
        r.unwrap();
        // Obama's photo under another name is refused; the gallery is unchanged.
        let before = std::fs::read(&g).unwrap();
        let (r, _, _) = run_line(&["face", "enroll", "--gallery", &gs, "--id", "someone", &img("obama2.jpg")]);
        let e = r.unwrap_err();
        assert!(e.message.contains("already enrolled as \"obama\""), "{}", e.message);
        assert_eq!(std::fs::read(&g).unwrap(), before);

        let (r, out, _) = run_line(&[
            "face",
            "identify",
            "--gallery",
            &gs,
            &img("obama2.jpg"),
            &img("obama3.jpg"),
            &img("biden.jpg"),
            &img("messi5.jpg"),
            "--json",
        ]);
        r.unwrap();
        let rows: Vec<serde_json::Value> = out.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        let ids: Vec<&str> = rows.iter().map(|r| r["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["obama", "obama", "biden", "_guest"], "{out}");
        for r in &rows {
            assert_eq!(r["box"].as_array().unwrap().len(), 4);
            assert_eq!(r["threshold"].as_f64().unwrap(), 0.6);
            assert!(r["distance"].as_f64().unwrap() >= 0.0);
            assert!(r["image"].as_str().unwrap().ends_with(".jpg"));
        }

        let (r, out, _) = run_line(&["face", "forget", "--gallery", &gs, "--id", "biden"]);
        r.unwrap();
        assert!(out.contains("forgot biden"), "{out}");
        let (r, out, _) = run_line(&["face", "identify", "--gallery", &gs, &img("biden.jpg"), "--json"]);
        r.unwrap();
        assert!(out.contains("\"_guest\""), "{out}");
    }

    /// `face enroll --gallery GALLERY --id obama IMAGES...`, which must fail: its error.
    fn enroll_fails(gallery: &Path, images: &[&Path]) -> CliError {
        let gallery = gallery.display().to_string();
        let images: Vec<String> = images.iter().map(|p| p.display().to_string()).collect();
        let mut line = vec!["face", "enroll", "--gallery", &gallery, "--id", "obama"];
        line.extend(images.iter().map(String::as_str));
        run_line(&line).0.unwrap_err()
    }

    #[test]
    fn enroll_refuses_an_image_without_exactly_one_face_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let g = dir.path().join("gallery.yaml");
        let blank = dir.path().join("blank.png");
        image::RgbImage::from_pixel(320, 240, image::Rgb([120, 120, 120])).save(&blank).unwrap();
        let e = enroll_fails(&g, &[&images().join("obama.jpg"), &blank]);
        assert!(e.message.contains("blank.png: no face found"), "{}", e.message);
        assert!(!g.exists(), "nothing may be saved");

        // Two faces side by side.
        let photo = load_photo(&images().join("obama.jpg")).unwrap();
        let mut two = image::RgbImage::new(photo.width() * 2, photo.height());
        image::imageops::overlay(&mut two, &photo, 0, 0);
        image::imageops::overlay(&mut two, &photo, photo.width() as i64, 0);
        let twop = dir.path().join("two.png");
        two.save(&twop).unwrap();
        let e = enroll_fails(&g, &[&twop]);
        assert!(e.message.contains("two.png: 2 faces found"), "{}", e.message);
        assert!(!g.exists());
    }

    #[test]
    fn a_corrupt_gallery_is_refused_and_left_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let g = dir.path().join("gallery.yaml");
        std::fs::write(&g, b"schema: miro_rl/gallery\nversion: 1\npersons: {alice: [[0.1").unwrap();
        let before = std::fs::read(&g).unwrap();
        let obama = images().join("obama.jpg").display().to_string();
        let gs = g.display().to_string();
        let (r, _, _) = run_line(&["face", "enroll", "--gallery", &gs, "--id", "obama", &obama]);
        let e = r.unwrap_err();
        assert_eq!(e.kind, crate::ErrorKind::Usage);
        assert!(e.message.contains("left untouched"), "{}", e.message);
        let (r, _, _) = run_line(&["face", "identify", "--gallery", &gs, &obama]);
        assert!(r.is_err());
        assert_eq!(std::fs::read(&g).unwrap(), before);
        // Bad ids and thresholds are refused before anything runs.
        let (r, _, _) = run_line(&["face", "enroll", "--gallery", &gs, "--id", "_guest", &obama]);
        assert!(r.unwrap_err().message.contains("--id"));
        let (r, _, _) = run_line(&["face", "enroll", "--gallery", &gs, "--id", "x", "--threshold", "NaN", &obama]);
        assert!(r.unwrap_err().message.contains("--threshold"));
    }
}
