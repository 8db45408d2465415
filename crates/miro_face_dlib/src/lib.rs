//! dlib's face encoder behind [`miro_vision::face::FaceEncoder`]: the 5-point shape predictor
//! places landmarks in a face box, and the ResNet encoder (`dlib_face_recognition_resnet_model_v1`,
//! 128 values, 99.38 % on LFW as published by dlib) turns the aligned 150x150 chip into an
//! embedding. Same person when the Euclidean distance is under 0.6 (dlib's and the
//! `face_recognition` library's rule).
//!
//! This crate is the thin IO shell: dlib loads its models from files (`scripts/fetch-models.sh`
//! fetches them from the PyPI sdist `face_recognition_models` 0.3.0). It links Debian's
//! `libdlib-dev` and OpenBLAS through the crate `dlib-face-recognition` (never its `embed-*`
//! features, which download).
//!
//! Boxes come from rustface (miro_vision), whose boxes are not the dlib HOG boxes the shape
//! predictor was trained on: [`BoxMapping`] converts them (measured on the test photos, see
//! `examples/box_mapping.rs`).

use std::env;
use std::path::{Path, PathBuf};

use dlib_face_recognition::{
    FaceDetector as HogDetector, FaceDetectorTrait, FaceEncoderNetwork, FaceEncoderTrait, FaceLandmarks, ImageMatrix,
    LandmarkPredictor, LandmarkPredictorTrait, Rectangle,
};
use image::RgbImage;
use miro_vision::face::{Embedding, EncodeError, FaceBox, FaceEncoder, Metric, ModelInfo};

pub const SHAPE_PREDICTOR_FILE: &str = "shape_predictor_5_face_landmarks.dat";
pub const ENCODER_FILE: &str = "dlib_face_recognition_resnet_model_v1.dat";
pub const MODEL_NAME: &str = "dlib_face_recognition_resnet_model_v1";
pub const DIMS: usize = 128;
/// dlib's rule for "same person".
pub const DEFAULT_THRESHOLD: f32 = 0.6;
/// What to run when the models are missing.
pub const FETCH_HINT: &str = "run scripts/fetch-models.sh (it fetches dlib's models from PyPI)";

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    #[error("face models not found: {tried}; {FETCH_HINT}, or pass --models DIR / set MIRO_RL_MODELS")]
    NotFound { tried: String },
    #[error("{path}: missing ({FETCH_HINT})")]
    Missing { path: PathBuf },
    #[error("{path}: dlib cannot load it: {message}")]
    Load { path: PathBuf, message: String },
}

/// How a rustface box becomes the square box dlib's shape predictor expects: centre moved by
/// (`dx`, `dy`) box sizes, side `scale` box widths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxMapping {
    pub dx: f32,
    pub dy: f32,
    pub scale: f32,
}

impl BoxMapping {
    pub const IDENTITY: BoxMapping = BoxMapping { dx: 0.0, dy: 0.0, scale: 1.0 };
    /// Chosen on the four face_recognition test photos (`examples/box_mapping.rs`): dlib's HOG
    /// boxes sit on average (+0.04, +0.09) box sizes off rustface's centre at 0.96 of its width
    /// (per photo -0.04..+0.11, +0.05..+0.15, 0.84..1.06). Over a grid of dy -0.05..0.15 and scale
    /// 0.8..1.2 the same-person distances hardly move (mean 0.363..0.385, HOG boxes themselves
    /// 0.368), except at dy 0.15 / scale 0.8 where landmarks fail; this point had the lowest
    /// largest same-person distance (0.421, mean 0.364) with stable neighbours.
    pub const MEASURED: BoxMapping = BoxMapping { dx: 0.0, dy: 0.05, scale: 1.1 };

    pub fn apply(&self, b: &FaceBox) -> FaceBox {
        let (cx, cy) = b.centre();
        let side = b.w.max(b.h) * self.scale;
        let cx = cx + self.dx * b.w;
        let cy = cy + self.dy * b.h;
        FaceBox::new(cx - side / 2.0, cy - side / 2.0, side, side)
    }
}

/// dlib's 5-point landmarks + ResNet encoder. `Send`, not `Sync`: one per thread.
pub struct DlibEncoder {
    predictor: LandmarkPredictor,
    network: FaceEncoderNetwork,
    mapping: BoxMapping,
}

fn load_path(dir: &Path, file: &str) -> Result<PathBuf, LoadError> {
    let path = dir.join(file);
    if path.is_file() {
        Ok(path)
    } else {
        Err(LoadError::Missing { path })
    }
}

/// The crop of `image` around `b` (with a margin of `margin` box sides on each side, clipped to
/// the image) as a dlib matrix, and the crop's top-left corner.
fn crop_matrix(image: &RgbImage, b: &FaceBox, margin: f32) -> (ImageMatrix, i64, i64) {
    let (w, h) = image.dimensions();
    let m = b.w.max(b.h) * margin;
    let x0 = (b.x - m).floor().clamp(0.0, w as f32) as u32;
    let y0 = (b.y - m).floor().clamp(0.0, h as f32) as u32;
    let x1 = (b.x + b.w + m).ceil().clamp(0.0, w as f32) as u32;
    let y1 = (b.y + b.h + m).ceil().clamp(0.0, h as f32) as u32;
    let crop = image::imageops::crop_imm(image, x0, y0, x1 - x0, y1 - y0).to_image();
    let (cw, ch) = crop.dimensions();
    // SAFETY: `crop` is a contiguous RGB8 buffer of exactly cw * ch * 3 bytes, alive for the call;
    // ImageMatrix::new copies it into a dlib matrix.
    let matrix = unsafe { ImageMatrix::new(cw as usize, ch as usize, crop.as_raw().as_ptr()) };
    (matrix, x0 as i64, y0 as i64)
}

fn rect_of(b: &FaceBox, ox: i64, oy: i64) -> Rectangle {
    Rectangle {
        left: (b.x.round() as i64 - ox) as _,
        top: (b.y.round() as i64 - oy) as _,
        right: ((b.x + b.w).round() as i64 - 1 - ox) as _,
        bottom: ((b.y + b.h).round() as i64 - 1 - oy) as _,
    }
}

impl DlibEncoder {
    /// Loads both models from `dir` (about 0.6 s).
    pub fn open(dir: &Path) -> Result<Self, LoadError> {
        let sp = load_path(dir, SHAPE_PREDICTOR_FILE)?;
        let enc = load_path(dir, ENCODER_FILE)?;
        let predictor =
            LandmarkPredictor::open(&sp).map_err(|message| LoadError::Load { path: sp.clone(), message })?;
        let network =
            FaceEncoderNetwork::open(&enc).map_err(|message| LoadError::Load { path: enc.clone(), message })?;
        Ok(DlibEncoder { predictor, network, mapping: BoxMapping::MEASURED })
    }

    pub fn with_mapping(mut self, mapping: BoxMapping) -> Self {
        self.mapping = mapping;
        self
    }

    pub fn mapping(&self) -> BoxMapping {
        self.mapping
    }

    fn landmarks_in(
        &self,
        image: &RgbImage,
        face: &FaceBox,
    ) -> Result<(ImageMatrix, FaceLandmarks, i64, i64), EncodeError> {
        let (w, h) = image.dimensions();
        if !face.is_valid_in(w, h) {
            return Err(EncodeError::BoxOutside(*face, w, h));
        }
        let mapped = self.mapping.apply(face);
        let (matrix, ox, oy) = crop_matrix(image, &mapped, 1.0);
        let lm = self.predictor.face_landmarks(&matrix, &rect_of(&mapped, ox, oy));
        if lm.len() != 5 {
            return Err(EncodeError::NoLandmarks);
        }
        Ok((matrix, lm, ox, oy))
    }

    /// The 5 landmarks (full-frame pixels) dlib places in `face` after the box mapping.
    #[allow(clippy::useless_conversion)] // c_long: i64 here, i32 on 32-bit ARM
    pub fn landmarks(&self, image: &RgbImage, face: &FaceBox) -> Result<Vec<(f32, f32)>, EncodeError> {
        let (_, lm, ox, oy) = self.landmarks_in(image, face)?;
        Ok(lm.iter().map(|p| ((i64::from(p.x()) + ox) as f32, (i64::from(p.y()) + oy) as f32)).collect())
    }

    pub fn model_info() -> ModelInfo {
        ModelInfo {
            name: MODEL_NAME.into(),
            dims: DIMS,
            metric: Metric::Euclidean,
            default_threshold: DEFAULT_THRESHOLD,
        }
    }
}

impl FaceEncoder for DlibEncoder {
    fn encode(&mut self, image: &RgbImage, face: &FaceBox) -> Result<Embedding, EncodeError> {
        let (matrix, lm, _, _) = self.landmarks_in(image, face)?;
        let encodings = self.network.get_face_encodings(&matrix, std::slice::from_ref(&lm), 0);
        let Some(e) = encodings.first() else { return Err(EncodeError::NoLandmarks) };
        let values: &[f64] = e.as_ref();
        if values.len() != DIMS {
            return Err(EncodeError::WrongSize { got: values.len(), expected: DIMS });
        }
        let emb = Embedding(values.iter().map(|&v| v as f32).collect());
        if !emb.is_finite() {
            return Err(EncodeError::NotFinite);
        }
        Ok(emb)
    }

    fn model(&self) -> ModelInfo {
        Self::model_info()
    }
}

/// dlib's own HOG face detector (no upsampling: faces of about 80 px and more). Used to measure
/// [`BoxMapping`]; the suite detects with rustface.
pub struct DlibHog {
    inner: HogDetector,
}

impl Default for DlibHog {
    fn default() -> Self {
        DlibHog { inner: HogDetector::new() }
    }
}

impl DlibHog {
    pub fn detect(&self, image: &RgbImage) -> Vec<FaceBox> {
        let (w, h) = image.dimensions();
        // SAFETY: as in `crop_matrix`: a contiguous RGB8 buffer of w * h * 3 bytes.
        let matrix = unsafe { ImageMatrix::new(w as usize, h as usize, image.as_raw().as_ptr()) };
        self.inner
            .face_locations(&matrix)
            .iter()
            .map(|r| {
                FaceBox::new(r.left as f32, r.top as f32, (r.right - r.left + 1) as f32, (r.bottom - r.top + 1) as f32)
            })
            .collect()
    }
}

/// The cache `scripts/fetch-models.sh` fills: `$MIRO_RL_CACHE`, else `$XDG_CACHE_HOME/miro_rl`,
/// else `$HOME/.cache/miro_rl`.
pub fn cache_dir() -> Option<PathBuf> {
    if let Some(d) = env::var_os("MIRO_RL_CACHE").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(d).join("miro_rl"));
    }
    env::var_os("HOME").filter(|d| !d.is_empty()).map(|h| PathBuf::from(h).join(".cache").join("miro_rl"))
}

fn has_models(dir: &Path) -> bool {
    dir.join(SHAPE_PREDICTOR_FILE).is_file() && dir.join(ENCODER_FILE).is_file()
}

/// Where the models are: `explicit` (must hold them), else `$MIRO_RL_MODELS` (must hold them),
/// else the install prefix's `share/miro_rl/models` (`$MIRO_RL_PREFIX`, or the prefix the running
/// binary sits in: `<prefix>/bin/miro-rl`, `<prefix>/lib/miro_rl/<node>`), else the cache's
/// `models`. An explicit or environment folder without the models is an error, not skipped.
pub fn find_models_dir(explicit: Option<&Path>) -> Result<PathBuf, LoadError> {
    if let Some(d) = explicit {
        return if has_models(d) {
            Ok(d.to_path_buf())
        } else {
            Err(LoadError::Missing {
                path: d.join(if d.join(SHAPE_PREDICTOR_FILE).is_file() { ENCODER_FILE } else { SHAPE_PREDICTOR_FILE }),
            })
        };
    }
    if let Some(d) = env::var_os("MIRO_RL_MODELS").filter(|d| !d.is_empty()) {
        return find_models_dir(Some(Path::new(&d)));
    }
    let mut tried = Vec::new();
    if let Some(p) = env::var_os("MIRO_RL_PREFIX").filter(|d| !d.is_empty()) {
        tried.push(PathBuf::from(p).join("share/miro_rl/models"));
    }
    if let Ok(exe) = env::current_exe() {
        for up in [2, 3] {
            if let Some(prefix) = exe.ancestors().nth(up) {
                if prefix.join(".catkin").exists() {
                    tried.push(prefix.join("share/miro_rl/models"));
                }
            }
        }
    }
    if let Some(c) = cache_dir() {
        tried.push(c.join("models"));
    }
    if let Some(d) = tried.iter().find(|d| has_models(d)) {
        return Ok(d.clone());
    }
    let tried = tried.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ");
    Err(LoadError::NotFound { tried: if tried.is_empty() { "no folder to look in".into() } else { tried } })
}

/// Where the face test photos are: `$MIRO_RL_TEST_IMAGES`, else the cache's `test_images`.
/// An error (saying to run scripts/fetch-models.sh) when the folder lacks `obama.jpg`.
pub fn find_test_images_dir() -> Result<PathBuf, String> {
    let (dir, from) = match env::var_os("MIRO_RL_TEST_IMAGES").filter(|d| !d.is_empty()) {
        Some(d) => (PathBuf::from(d), "MIRO_RL_TEST_IMAGES"),
        None => (cache_dir().ok_or("no HOME to find the cache in")?.join("test_images"), "the default cache"),
    };
    if dir.join("obama.jpg").is_file() {
        Ok(dir)
    } else {
        Err(format!("face test photos not found in {} ({from}): {FETCH_HINT}", dir.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapping_keeps_the_centre_and_makes_a_square() {
        let m = BoxMapping { dx: 0.1, dy: -0.05, scale: 1.2 };
        let b = m.apply(&FaceBox::new(100.0, 200.0, 50.0, 40.0));
        assert_eq!(b.w, b.h);
        assert!((b.w - 60.0).abs() < 1e-4);
        let (cx, cy) = b.centre();
        assert!((cx - 130.0).abs() < 1e-4 && (cy - 218.0).abs() < 1e-4, "{cx} {cy}");
    }

    #[test]
    fn missing_models_name_the_file_and_the_fix() {
        let dir = std::env::temp_dir().join("miro_face_dlib_no_models");
        let _ = std::fs::create_dir_all(&dir);
        let e = find_models_dir(Some(&dir)).unwrap_err();
        let text = e.to_string();
        assert!(text.contains(SHAPE_PREDICTOR_FILE) && text.contains("fetch-models.sh"), "{text}");
        assert!(matches!(DlibEncoder::open(&dir), Err(LoadError::Missing { .. })));
    }

    #[test]
    fn a_corrupt_model_file_is_an_error_not_a_crash() {
        let dir = std::env::temp_dir().join(format!("miro_face_dlib_bad_models_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(SHAPE_PREDICTOR_FILE), b"not a model").unwrap();
        std::fs::write(dir.join(ENCODER_FILE), b"not a model").unwrap();
        let r = DlibEncoder::open(&dir);
        let _ = std::fs::remove_dir_all(&dir);
        assert!(matches!(r, Err(LoadError::Load { .. })), "{:?}", r.err());
    }
}
