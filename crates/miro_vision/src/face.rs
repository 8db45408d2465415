//! Faces: detection with rustface (SeetaFace's funnel cascade, its model embedded in the binary),
//! boxes, embeddings, and the [`FaceEncoder`] trait that a real encoder (crate `miro_face_dlib`)
//! or the test double [`DummyEncoder`] implements.
//!
//! Detection runs on a grey copy of the frame scaled down to [`DetectorConfig::detect_width`];
//! the boxes come back in full-frame pixels, where the encoder takes landmarks and the embedding.

use std::collections::VecDeque;

use image::{imageops, GrayImage, RgbImage};
use serde::{Deserialize, Serialize};

use miro_rl_core::config::{check_range, ConfigError, Validate};

/// The SeetaFace frontal detection model, from the crate rustface 0.1.7 (BSD-2-Clause, see
/// `models/README.md`).
static SEETA_MODEL: &[u8] = include_bytes!("../models/seeta_fd_frontal_v1.0.bin");

/// A face box in pixels of the full frame: top-left corner, width and height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaceBox {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

impl FaceBox {
    pub fn new(x: f32, y: f32, w: f32, h: f32) -> Self {
        FaceBox { x, y, w, h }
    }

    pub fn centre(&self) -> (f32, f32) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }

    pub fn area(&self) -> f32 {
        self.w.max(0.0) * self.h.max(0.0)
    }

    /// Intersection over union, 0 for disjoint boxes.
    pub fn iou(&self, other: &FaceBox) -> f32 {
        let x0 = self.x.max(other.x);
        let y0 = self.y.max(other.y);
        let x1 = (self.x + self.w).min(other.x + other.w);
        let y1 = (self.y + self.h).min(other.y + other.h);
        let inter = (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
        let union = self.area() + other.area() - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }

    /// True when the box has a positive finite size and overlaps a `width` x `height` image.
    pub fn is_valid_in(&self, width: u32, height: u32) -> bool {
        let finite = [self.x, self.y, self.w, self.h].iter().all(|v| v.is_finite());
        finite
            && self.w > 0.0
            && self.h > 0.0
            && self.x < width as f32
            && self.y < height as f32
            && self.x + self.w > 0.0
            && self.y + self.h > 0.0
    }

    /// `[x, y, w, h]` rounded to whole pixels, for reports.
    pub fn rounded(&self) -> [i32; 4] {
        [self.x.round() as i32, self.y.round() as i32, self.w.round() as i32, self.h.round() as i32]
    }
}

/// One detected face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    pub bbox: FaceBox,
    /// The detector's own score (rustface: larger is surer; its threshold is `score_threshold`).
    pub score: f64,
}

/// The distance measure of an embedding model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    Euclidean,
}

/// A face embedding: the encoder's output vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Embedding(pub Vec<f32>);

impl Embedding {
    pub fn dims(&self) -> usize {
        self.0.len()
    }

    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }

    /// Distance in `metric`; `f32::INFINITY` for embeddings of different sizes.
    pub fn distance(&self, other: &Embedding, metric: Metric) -> f32 {
        if self.0.len() != other.0.len() {
            return f32::INFINITY;
        }
        match metric {
            Metric::Euclidean => self.0.iter().zip(&other.0).map(|(a, b)| (a - b) * (a - b)).sum::<f32>().sqrt(),
        }
    }
}

/// What an encoder is: the gallery records it, and refuses embeddings of another model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    pub name: String,
    pub dims: usize,
    pub metric: Metric,
    /// The model's own rule for "same person": distance below this.
    pub default_threshold: f32,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("the face box {0:?} is not inside the {1}x{2} image")]
    BoxOutside(FaceBox, u32, u32),
    #[error("the encoder found no usable landmarks in the face box")]
    NoLandmarks,
    #[error("the encoder returned {got} values, expected {expected}")]
    WrongSize { got: usize, expected: usize },
    #[error("the encoder returned a non-finite value")]
    NotFinite,
}

/// Turns a face (its box in a full-resolution RGB frame) into an embedding.
pub trait FaceEncoder {
    fn encode(&mut self, image: &RgbImage, face: &FaceBox) -> Result<Embedding, EncodeError>;
    fn model(&self) -> ModelInfo;
}

/// Finds faces in a full-resolution RGB frame; boxes in full-frame pixels.
pub trait FaceDetect {
    fn detect(&mut self, image: &RgbImage) -> Vec<Detection>;
}

/// rustface's settings. Defaults suit MiRo-E's 640x360 frames: detection at 320 px wide finds
/// faces of about 40 px and more in the full frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorConfig {
    /// Frames wider than this are scaled down to this width (aspect kept) for detection.
    pub detect_width: u32,
    /// Smallest face, in pixels of the scaled-down image (rustface's minimum is 20).
    pub min_face_size: u32,
    /// rustface's score threshold (its docs suggest 0.95, 2.8 or 4.5).
    pub score_threshold: f64,
    /// Factor between the pyramid's scales, in (0.1, 0.99).
    pub pyramid_scale_factor: f32,
    /// Sliding-window step, pixels.
    pub window_step: u32,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            detect_width: 320,
            min_face_size: 20,
            score_threshold: 2.0,
            pyramid_scale_factor: 0.8,
            window_step: 4,
        }
    }
}

impl Validate for DetectorConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "detect_width", self.detect_width as f64, 40.0, 4096.0, false)?;
        check_range(p, "min_face_size", self.min_face_size as f64, 20.0, 4096.0, false)?;
        check_range(p, "score_threshold", self.score_threshold, 0.0, 100.0, true)?;
        check_range(p, "pyramid_scale_factor", self.pyramid_scale_factor as f64, 0.1, 0.99, true)?;
        check_range(p, "window_step", self.window_step as f64, 1.0, 64.0, false)?;
        Ok(())
    }
}

/// rustface's detector with the embedded model. Not `Send` (rustface's boxed detector is not):
/// create it on the thread that uses it.
pub struct FaceDetector {
    inner: Box<dyn rustface::Detector>,
    cfg: DetectorConfig,
}

impl FaceDetector {
    /// `cfg` must have passed [`Validate`] (rustface panics on out-of-range settings).
    pub fn new(cfg: DetectorConfig) -> Self {
        let model = rustface::read_model(SEETA_MODEL).expect("the embedded rustface model parses");
        let mut inner = rustface::create_detector_with_model(model);
        inner.set_min_face_size(cfg.min_face_size.max(20));
        inner.set_score_thresh(cfg.score_threshold);
        inner.set_pyramid_scale_factor(cfg.pyramid_scale_factor);
        inner.set_slide_window_step(cfg.window_step.max(1), cfg.window_step.max(1));
        FaceDetector { inner, cfg }
    }

    pub fn config(&self) -> &DetectorConfig {
        &self.cfg
    }

    /// Detects on a grey image already at detection scale; boxes are scaled by `scale` (full-frame
    /// pixels per detection pixel).
    pub fn detect_grey(&mut self, grey: &GrayImage, scale: f32) -> Vec<Detection> {
        let (w, h) = grey.dimensions();
        if w < 20 || h < 20 {
            return Vec::new();
        }
        let data = rustface::ImageData::new(grey.as_raw(), w, h);
        let mut out: Vec<Detection> = self
            .inner
            .detect(&data)
            .into_iter()
            .map(|f| {
                let b = f.bbox();
                Detection {
                    bbox: FaceBox::new(
                        b.x() as f32 * scale,
                        b.y() as f32 * scale,
                        b.width() as f32 * scale,
                        b.height() as f32 * scale,
                    ),
                    score: f.score(),
                }
            })
            .collect();
        out.sort_by(|a, b| b.score.total_cmp(&a.score));
        out
    }
}

/// The grey copy of `image` at detection scale, and the scale back to full-frame pixels.
pub fn detection_image(image: &RgbImage, detect_width: u32) -> (GrayImage, f32) {
    let grey = imageops::grayscale(image);
    let (w, h) = grey.dimensions();
    if w <= detect_width || w == 0 {
        return (grey, 1.0);
    }
    let scale = w as f32 / detect_width as f32;
    let dh = ((h as f32 / scale).round() as u32).max(1);
    (imageops::resize(&grey, detect_width, dh, imageops::FilterType::Triangle), scale)
}

impl FaceDetector {
    /// Detects on a copy of `image` scaled down to `detect_width` (instead of the configured width).
    pub fn detect_at(&mut self, image: &RgbImage, detect_width: u32) -> Vec<Detection> {
        let (grey, scale) = detection_image(image, detect_width.max(1));
        let (w, h) = image.dimensions();
        self.detect_grey(&grey, scale).into_iter().filter(|d| d.bbox.is_valid_in(w, h)).collect()
    }

    /// Detects in a still photo (any size or orientation): at [`PHOTO_DETECT_SIDE`] px on the
    /// longer side.
    pub fn detect_photo(&mut self, image: &RgbImage) -> Vec<Detection> {
        let (w, h) = image.dimensions();
        let width = if w.max(h) > PHOTO_DETECT_SIDE {
            (w as u64 * PHOTO_DETECT_SIDE as u64 / w.max(h) as u64) as u32
        } else {
            w
        };
        self.detect_at(image, width)
    }
}

/// The longer side, in pixels, at which [`FaceDetector::detect_photo`] looks for faces.
pub const PHOTO_DETECT_SIDE: u32 = 640;

impl FaceDetect for FaceDetector {
    fn detect(&mut self, image: &RgbImage) -> Vec<Detection> {
        let width = self.cfg.detect_width;
        self.detect_at(image, width)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhotoError {
    #[error("not a JPEG or PNG file")]
    UnknownFormat,
    #[error(transparent)]
    Jpeg(#[from] crate::frame::FrameError),
    #[error("PNG: {0}")]
    Png(String),
}

/// Decodes a photo (JPEG or PNG, up to 8192x8192) for enrollment or identification. JPEG goes
/// through [`crate::frame::decode_jpeg`], the decoder camera frames use: landmarks and embeddings
/// shift with the decoder, so photos and frames must be decoded alike.
pub fn decode_photo(bytes: &[u8]) -> Result<RgbImage, PhotoError> {
    if bytes.starts_with(&[0xFF, 0xD8]) {
        let limits = crate::frame::FrameLimits { max_width: 8192, max_height: 8192, max_bytes: 64 << 20 };
        Ok(crate::frame::decode_jpeg(bytes, &limits)?)
    } else if bytes.starts_with(b"\x89PNG") {
        let (w, h) = image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png)
            .into_dimensions()
            .map_err(|e| PhotoError::Png(e.to_string()))?;
        if w > 8192 || h > 8192 {
            return Err(PhotoError::Png(format!("{w}x{h} is larger than 8192x8192")));
        }
        image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
            .map(|i| i.to_rgb8())
            .map_err(|e| PhotoError::Png(e.to_string()))
    } else {
        Err(PhotoError::UnknownFormat)
    }
}

/// Test double for [`FaceDetect`]: returns scripted detections, one list per call (then none).
#[derive(Debug, Default, Clone)]
pub struct ScriptedDetector {
    pub script: VecDeque<Vec<Detection>>,
    /// Returned for every call once the script is used up.
    pub fallback: Vec<Detection>,
    pub calls: usize,
}

impl ScriptedDetector {
    /// Always returns `boxes` (score 10).
    pub fn always(boxes: &[FaceBox]) -> Self {
        ScriptedDetector {
            fallback: boxes.iter().map(|&bbox| Detection { bbox, score: 10.0 }).collect(),
            ..Default::default()
        }
    }

    pub fn set(&mut self, boxes: &[FaceBox]) {
        self.script.clear();
        self.fallback = boxes.iter().map(|&bbox| Detection { bbox, score: 10.0 }).collect();
    }
}

impl FaceDetect for ScriptedDetector {
    fn detect(&mut self, _image: &RgbImage) -> Vec<Detection> {
        self.calls += 1;
        self.script.pop_front().unwrap_or_else(|| self.fallback.clone())
    }
}

/// Test double for [`FaceEncoder`]: the embedding is the mean colour of the box (3 values in
/// [0, 1]), so tests paint each "person" a colour. Counts its calls.
#[derive(Debug, Default, Clone)]
pub struct DummyEncoder {
    pub calls: usize,
}

impl DummyEncoder {
    pub const MODEL: &'static str = "dummy_mean_colour";
}

impl FaceEncoder for DummyEncoder {
    fn encode(&mut self, image: &RgbImage, face: &FaceBox) -> Result<Embedding, EncodeError> {
        self.calls += 1;
        let (w, h) = image.dimensions();
        if !face.is_valid_in(w, h) {
            return Err(EncodeError::BoxOutside(*face, w, h));
        }
        let x0 = face.x.max(0.0) as u32;
        let y0 = face.y.max(0.0) as u32;
        let x1 = ((face.x + face.w).ceil() as u32).min(w);
        let y1 = ((face.y + face.h).ceil() as u32).min(h);
        let mut sum = [0f64; 3];
        let mut n = 0f64;
        for y in y0..y1 {
            for x in x0..x1 {
                let p = image.get_pixel(x, y).0;
                for c in 0..3 {
                    sum[c] += p[c] as f64;
                }
                n += 1.0;
            }
        }
        if n == 0.0 {
            return Err(EncodeError::NoLandmarks);
        }
        Ok(Embedding(sum.iter().map(|s| (s / n / 255.0) as f32).collect()))
    }

    fn model(&self) -> ModelInfo {
        ModelInfo { name: Self::MODEL.into(), dims: 3, metric: Metric::Euclidean, default_threshold: 0.1 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_boxes() {
        let a = FaceBox::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(a.iou(&a), 1.0);
        assert_eq!(a.iou(&FaceBox::new(20.0, 0.0, 10.0, 10.0)), 0.0);
        let half = a.iou(&FaceBox::new(5.0, 0.0, 10.0, 10.0));
        assert!((half - 50.0 / 150.0).abs() < 1e-6, "{half}");
    }

    #[test]
    fn euclidean_distance() {
        let a = Embedding(vec![0.0, 0.0]);
        let b = Embedding(vec![3.0, 4.0]);
        assert_eq!(a.distance(&b, Metric::Euclidean), 5.0);
        assert_eq!(a.distance(&Embedding(vec![1.0]), Metric::Euclidean), f32::INFINITY);
    }

    #[test]
    fn detector_config_validates() {
        assert!(DetectorConfig::default().validate("faces").is_ok());
        let bad = DetectorConfig { min_face_size: 10, ..Default::default() };
        assert_eq!(bad.validate("faces").unwrap_err().key, "faces.min_face_size");
        let bad = DetectorConfig { pyramid_scale_factor: f32::NAN, ..Default::default() };
        assert!(bad.validate("").is_err());
    }

    #[test]
    fn no_face_in_a_flat_or_tiny_frame() {
        let mut d = FaceDetector::new(DetectorConfig::default());
        assert!(d.detect(&RgbImage::from_pixel(640, 360, image::Rgb([128, 128, 128]))).is_empty());
        assert!(d.detect(&RgbImage::new(8, 8)).is_empty());
        assert!(d.detect(&RgbImage::new(0, 0)).is_empty());
    }

    #[test]
    fn detection_image_scales_down_only() {
        let (g, s) = detection_image(&RgbImage::new(640, 360), 320);
        assert_eq!((g.width(), g.height(), s), (320, 180, 2.0));
        let (g, s) = detection_image(&RgbImage::new(200, 100), 320);
        assert_eq!((g.width(), g.height(), s), (200, 100, 1.0));
    }

    #[test]
    fn photos_decode_or_are_refused() {
        let img = RgbImage::from_pixel(40, 30, image::Rgb([200, 10, 10]));
        let mut png = Vec::new();
        image::DynamicImage::ImageRgb8(img.clone())
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        assert_eq!(decode_photo(&png).unwrap(), img);
        let jpeg = crate::frame::encode_jpeg(&img, 90).unwrap();
        assert_eq!(decode_photo(&jpeg).unwrap().dimensions(), (40, 30));
        assert!(matches!(decode_photo(b"GIF89a"), Err(PhotoError::UnknownFormat)));
        assert!(decode_photo(&jpeg[..jpeg.len() / 2]).is_err());
        assert!(decode_photo(&png[..png.len() / 2]).is_err());
    }

    #[test]
    fn dummy_encoder_is_the_mean_colour() {
        let mut img = RgbImage::from_pixel(100, 100, image::Rgb([0, 0, 0]));
        for y in 10..30 {
            for x in 10..30 {
                img.put_pixel(x, y, image::Rgb([255, 0, 51]));
            }
        }
        let mut e = DummyEncoder::default();
        let emb = e.encode(&img, &FaceBox::new(10.0, 10.0, 20.0, 20.0)).unwrap();
        assert_eq!(emb.0, vec![1.0, 0.0, 0.2]);
        assert!(e.encode(&img, &FaceBox::new(200.0, 10.0, 20.0, 20.0)).is_err());
        assert_eq!(e.calls, 2);
    }
}
