//! Camera frames: `sensor_msgs/CompressedImage` format checks, JPEG decode (full or reduced scale) with
//! size limits checked from the header before any pixel buffer is allocated, and JPEG encode (for the mock).
//!
//! MiRo-E streams JPEG at 320x176, 640x360 or 1280x720 (`control/command` `frame=180w|360w|720w`).
//! Anything that is not a well-formed JPEG within [`FrameLimits`] is refused with a [`FrameError`]; no input
//! makes these functions panic (a proptest feeds random bytes, truncations and bit flips).

use image::RgbImage;
use thiserror::Error;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;
use zune_jpeg::JpegDecoder;

/// Largest frames accepted. The defaults allow MiRo-E's largest mode (1280x720) with margin (up to 1920x1080,
/// 4 MiB of JPEG) and refuse anything absurd before allocating for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameLimits {
    pub max_width: u32,
    pub max_height: u32,
    /// Largest compressed size in bytes.
    pub max_bytes: usize,
}

impl Default for FrameLimits {
    fn default() -> Self {
        FrameLimits { max_width: 1920, max_height: 1080, max_bytes: 4 << 20 }
    }
}

/// Why a frame was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FrameError {
    #[error("empty frame (no bytes)")]
    Empty,
    #[error("wrong format: {0}")]
    WrongFormat(String),
    #[error("corrupt JPEG: {0}")]
    Corrupt(String),
    #[error("truncated JPEG (no end-of-image marker)")]
    Truncated,
    #[error("frame of {width}x{height} exceeds the limit of {max_width}x{max_height}")]
    TooLarge { width: u32, height: u32, max_width: u32, max_height: u32 },
    #[error("frame of {bytes} bytes exceeds the limit of {max} bytes")]
    TooManyBytes { bytes: usize, max: usize },
    #[error("cannot encode a {width}x{height} image as JPEG: {reason}")]
    Encode { width: u32, height: u32, reason: String },
}

/// Checks a `sensor_msgs/CompressedImage.format` string. Accepts plain JPEG (`"jpeg"`, `"jpg"`, any case)
/// and image_transport's `"<encoding>; jpeg compressed <encoding>"` (for example `"rgb8; jpeg compressed
/// bgr8"`, `"bgr8; jpeg compressed bgr8"`, `"mono8; jpeg compressed "`): all of these carry a standard JPEG
/// stream. PNG (`"png"`, `"bgr8; png compressed bgr8"`), compressedDepth and anything else are refused.
pub fn check_format(format: &str) -> Result<(), FrameError> {
    let f = format.trim().to_ascii_lowercase();
    if f == "jpeg" || f == "jpg" {
        return Ok(());
    }
    if let Some((_, rest)) = f.split_once(';') {
        let rest = rest.trim_start();
        if rest.starts_with("jpeg compressed") || rest.starts_with("jpg compressed") {
            return Ok(());
        }
    }
    let what = if f.is_empty() { "(empty format string)".to_string() } else { format!("`{}`", format.trim()) };
    Err(FrameError::WrongFormat(format!("{what} is not JPEG (only JPEG frames are decoded)")))
}

/// Decodes a JPEG frame to RGB at full size (greyscale JPEGs are expanded to RGB).
pub fn decode_jpeg(bytes: &[u8], limits: &FrameLimits) -> Result<RgbImage, FrameError> {
    let (width, height, mut decoder) = open(bytes, limits)?;
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    decoder.decode_into(&mut buf).map_err(|e| FrameError::Corrupt(format!("{e:?}")))?;
    RgbImage::from_raw(width, height, buf).ok_or_else(|| FrameError::Corrupt("decoded size mismatch".into()))
}

/// Peeks at a JPEG's header: its (width, height), after the same checks as [`decode_jpeg`]
/// (bytes, markers, limits), without decoding any pixels.
pub fn jpeg_dimensions(bytes: &[u8], limits: &FrameLimits) -> Result<(u32, u32), FrameError> {
    open(bytes, limits).map(|(w, h, _)| (w, h))
}

/// Decodes a JPEG frame at a reduced scale: the largest of 1, 1/2, 1/4 or 1/8 whose width is at most
/// `max_width` (or 1/8 if none is). Returns the image, `ceil(W/s)` x `ceil(H/s)`, and the scale factor `s`
/// (1, 2, 4 or 8) such that a full-frame pixel coordinate is `(x_reduced + 0.5) * s - 0.5` (pixel centres; see
/// [`to_full_frame`]).
///
/// The reduction happens in the DCT domain (jpeg-decoder's scaled IDCT), which the `vision` bench measured
/// faster than a full zune-jpeg decode followed by a box average (640x360 to 320x180: 1.01 vs 1.33 ms; 1280x720
/// to 320x180: 2.96 vs 4.19 ms, best of 200 and 60 runs). The header, size limits and end marker are checked first,
/// as for [`decode_jpeg`].
pub fn decode_jpeg_scaled(bytes: &[u8], limits: &FrameLimits, max_width: u32) -> Result<(RgbImage, u32), FrameError> {
    let (width, height, _) = open(bytes, limits)?;
    let scale = scale_for(width, max_width);
    if scale == 1 {
        return decode_jpeg(bytes, limits).map(|img| (img, 1));
    }
    let corrupt = |e: jpeg_decoder::Error| FrameError::Corrupt(e.to_string());
    let (want_w, want_h) = (width.div_ceil(scale), height.div_ceil(scale));
    let mut decoder = jpeg_decoder::Decoder::new(bytes);
    let (ow, oh) = decoder.scale(want_w as u16, want_h as u16).map_err(corrupt)?;
    if (ow as u32, oh as u32) != (want_w, want_h) {
        return Err(FrameError::Corrupt(format!("scaled decode gave {ow}x{oh}, expected {want_w}x{want_h}")));
    }
    let pixels = decoder.decode().map_err(corrupt)?;
    let n = want_w as usize * want_h as usize;
    let rgb = match pixels.len().checked_div(n) {
        Some(3) if pixels.len() == 3 * n => pixels,
        Some(1) if pixels.len() == n => pixels.iter().flat_map(|&l| [l, l, l]).collect(),
        // CMYK (rare in cameras) or anything else: decode in full with zune-jpeg and box-average.
        _ => return decode_jpeg(bytes, limits).map(|full| (box_downscale(&full, scale), scale)),
    };
    RgbImage::from_raw(want_w, want_h, rgb).map(|img| (img, scale)).ok_or(FrameError::Corrupt("size mismatch".into()))
}

/// The reduction factor (1, 2, 4 or 8) [`decode_jpeg_scaled`] uses for a frame `width` wide.
pub fn scale_for(width: u32, max_width: u32) -> u32 {
    [1, 2, 4, 8].into_iter().find(|s| width / s <= max_width).unwrap_or(8)
}

/// Maps a pixel coordinate (x or y) in an image reduced by `scale` to the full frame (pixel centres).
pub fn to_full_frame(coord: f32, scale: u32) -> f32 {
    (coord + 0.5) * scale as f32 - 0.5
}

/// Averages `scale` x `scale` boxes (the ball detector's reduction of wide frames, and `synth::prepare_photo`).
/// Partial boxes at the right and bottom edges are dropped; an image smaller than one box yields a 1x1 image of
/// what there is; an empty image (no rows or no columns) yields an empty image.
pub fn box_downscale(img: &RgbImage, scale: u32) -> RgbImage {
    let scale = scale.max(1);
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 {
        return RgbImage::new(0, 0);
    }
    let (ow, oh) = ((w / scale).max(1), (h / scale).max(1));
    let (bw, bh) = (scale.min(w), scale.min(h));
    let src = img.as_raw();
    let stride = w as usize * 3;
    let mut out = vec![0u8; ow as usize * oh as usize * 3];
    let mut acc = vec![0u32; ow as usize * 3];
    let n = bw * bh;
    for oy in 0..oh as usize {
        acc.iter_mut().for_each(|a| *a = 0);
        for dy in 0..bh as usize {
            let row = &src[(oy * bh as usize + dy) * stride..][..stride];
            for ox in 0..ow as usize {
                let px = &row[ox * bw as usize * 3..][..bw as usize * 3];
                let a = &mut acc[ox * 3..ox * 3 + 3];
                for p in px.chunks_exact(3) {
                    a[0] += p[0] as u32;
                    a[1] += p[1] as u32;
                    a[2] += p[2] as u32;
                }
            }
        }
        let orow = &mut out[oy * ow as usize * 3..][..ow as usize * 3];
        for (o, a) in orow.iter_mut().zip(&acc) {
            *o = ((a + n / 2) / n) as u8;
        }
    }
    RgbImage::from_raw(ow, oh, out).expect("buffer sized from the dimensions")
}

/// Encodes an RGB image as baseline JPEG at `quality` (clamped to 1..=100), as MiRo-E's `jpeg=<q>` does.
pub fn encode_jpeg(img: &RgbImage, quality: u8) -> Result<Vec<u8>, FrameError> {
    let (width, height) = img.dimensions();
    let mut out = Vec::with_capacity((width as usize * height as usize) / 4 + 1024);
    let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100));
    img.write_with_encoder(encoder).map_err(|e| FrameError::Encode { width, height, reason: e.to_string() })?;
    Ok(out)
}

/// Checks the bytes (size, SOI and EOI markers) and reads the header; refuses sizes over the limits.
/// A decoder whose header has been read, with the frame's width and height.
type Opened<'a> = (u32, u32, JpegDecoder<ZCursor<&'a [u8]>>);

fn open<'a>(bytes: &'a [u8], limits: &FrameLimits) -> Result<Opened<'a>, FrameError> {
    if bytes.is_empty() {
        return Err(FrameError::Empty);
    }
    if bytes.len() > limits.max_bytes {
        return Err(FrameError::TooManyBytes { bytes: bytes.len(), max: limits.max_bytes });
    }
    if bytes.starts_with(b"\x89PNG") {
        return Err(FrameError::WrongFormat("the bytes are a PNG image, not JPEG".into()));
    }
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return Err(FrameError::WrongFormat("the bytes are not a JPEG stream (no start-of-image marker)".into()));
    }
    // A frame cut short loses its end-of-image marker (some encoders pad with zeros after it). The entropy-coded
    // data cannot contain FF D9 (0xFF is byte-stuffed there), so this is a reliable truncation test.
    let end = bytes.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    if end < 4 || bytes[end - 2..end] != [0xFF, 0xD9] {
        return Err(FrameError::Truncated);
    }
    let options = DecoderOptions::default()
        .set_strict_mode(false)
        .set_max_width(limits.max_width as usize)
        .set_max_height(limits.max_height as usize)
        .jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    if let Err(e) = decoder.decode_headers() {
        // zune-jpeg refuses over-limit sizes itself; report those as TooLarge with the declared size.
        if let Some((w, h)) = sof_dimensions(bytes) {
            if w > limits.max_width || h > limits.max_height {
                return Err(too_large(w, h, limits));
            }
        }
        return Err(FrameError::Corrupt(format!("{e:?}")));
    }
    let (w, h) = decoder.dimensions().ok_or_else(|| FrameError::Corrupt("no frame header".into()))?;
    let (w, h) = (w as u32, h as u32);
    if w == 0 || h == 0 {
        return Err(FrameError::Corrupt(format!("zero size {w}x{h}")));
    }
    if w > limits.max_width || h > limits.max_height {
        return Err(too_large(w, h, limits));
    }
    Ok((w, h, decoder))
}

fn too_large(width: u32, height: u32, limits: &FrameLimits) -> FrameError {
    FrameError::TooLarge { width, height, max_width: limits.max_width, max_height: limits.max_height }
}

/// The width and height declared in the first start-of-frame segment (SOF0..SOF15 except DHT/JPG/DAC),
/// found by walking the marker segments; `None` if there is none before the scan data.
fn sof_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    let mut i = 2;
    while i + 4 <= bytes.len() {
        if bytes[i] != 0xFF {
            return None;
        }
        let marker = bytes[i + 1];
        if marker == 0xFF {
            i += 1;
            continue;
        }
        let len = u16::from_be_bytes([bytes[i + 2], bytes[i + 3]]) as usize;
        if (0xC0..=0xCF).contains(&marker) && ![0xC4, 0xC8, 0xCC].contains(&marker) {
            let seg = bytes.get(i + 4..i + 9)?;
            let h = u16::from_be_bytes([seg[1], seg[2]]) as u32;
            let w = u16::from_be_bytes([seg[3], seg[4]]) as u32;
            return Some((w, h));
        }
        if marker == 0xDA {
            return None;
        }
        i += 2 + len;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;
    use proptest::prelude::*;

    fn sample(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| Rgb([(x * 255 / w) as u8, (y * 255 / h) as u8, ((x + y) % 256) as u8]))
    }

    fn sample_jpeg() -> Vec<u8> {
        encode_jpeg(&sample(64, 48), 80).unwrap()
    }

    /// Rewrites the SOF0 height/width fields of a baseline JPEG.
    fn with_declared_size(bytes: &[u8], w: u16, h: u16) -> Vec<u8> {
        let mut b = bytes.to_vec();
        let i = b.windows(2).position(|p| p == [0xFF, 0xC0]).expect("baseline SOF0");
        b[i + 5..i + 7].copy_from_slice(&h.to_be_bytes());
        b[i + 7..i + 9].copy_from_slice(&w.to_be_bytes());
        b
    }

    #[test]
    fn formats() {
        for ok in ["jpeg", "JPEG", "jpg", " jpeg ", "rgb8; jpeg compressed bgr8", "bgr8; jpeg compressed bgr8"] {
            assert_eq!(check_format(ok), Ok(()), "{ok}");
        }
        check_format("mono8; jpeg compressed ").unwrap();
        for bad in ["png", "bgr8; png compressed bgr8", "", "16UC1; compressedDepth", "tiff", "jpegxl"] {
            assert!(matches!(check_format(bad), Err(FrameError::WrongFormat(_))), "{bad}");
        }
        assert!(check_format("png").unwrap_err().to_string().contains("`png`"));
    }

    #[test]
    fn round_trip_is_close() {
        let img = sample(64, 48);
        let out = decode_jpeg(&encode_jpeg(&img, 95).unwrap(), &FrameLimits::default()).unwrap();
        assert_eq!(out.dimensions(), (64, 48));
        let err: f64 = img.as_raw().iter().zip(out.as_raw()).map(|(a, b)| (*a as f64 - *b as f64).abs()).sum::<f64>()
            / img.as_raw().len() as f64;
        assert!(err < 4.0, "mean abs error {err}");
    }

    #[test]
    fn greyscale_jpeg_decodes_to_rgb() {
        let grey = image::GrayImage::from_fn(32, 16, |x, _| image::Luma([(x * 8) as u8]));
        let mut bytes = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 90).encode_image(&grey).unwrap();
        let out = decode_jpeg(&bytes, &FrameLimits::default()).unwrap();
        assert_eq!(out.dimensions(), (32, 16));
        let p = out.get_pixel(20, 5);
        assert!(p[0].abs_diff(160) < 8 && p[0] == p[1] && p[1] == p[2], "{p:?}");
    }

    #[test]
    fn refuses_empty_png_garbage_truncated() {
        let lim = FrameLimits::default();
        assert_eq!(decode_jpeg(&[], &lim), Err(FrameError::Empty));
        let mut png = Vec::new();
        sample(8, 8).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        assert!(matches!(decode_jpeg(&png, &lim), Err(FrameError::WrongFormat(m)) if m.contains("PNG")));
        assert!(matches!(decode_jpeg(b"hello world", &lim), Err(FrameError::WrongFormat(_))));
        let jpeg = sample_jpeg();
        for cut in [2, 3, 20, jpeg.len() / 2, jpeg.len() - 1] {
            assert_eq!(decode_jpeg(&jpeg[..cut], &lim), Err(FrameError::Truncated), "cut at {cut}");
        }
        // Zero padding after the end marker is fine.
        let mut padded = jpeg.clone();
        padded.extend_from_slice(&[0; 16]);
        assert_eq!(decode_jpeg(&padded, &lim).unwrap().dimensions(), (64, 48));
        // Only markers and an end marker: corrupt.
        assert!(matches!(decode_jpeg(&[0xFF, 0xD8, 0xFF, 0xD9], &lim), Err(FrameError::Corrupt(_))));
    }

    #[test]
    fn refuses_absurd_declared_size_before_allocating() {
        let lim = FrameLimits::default();
        let huge = with_declared_size(&sample_jpeg(), 65535, 65535);
        assert_eq!(
            decode_jpeg(&huge, &lim),
            Err(FrameError::TooLarge { width: 65535, height: 65535, max_width: 1920, max_height: 1080 })
        );
        assert!(matches!(jpeg_dimensions(&huge, &lim), Err(FrameError::TooLarge { .. })));
        let small = FrameLimits { max_width: 32, max_height: 32, max_bytes: 1 << 20 };
        assert!(matches!(decode_jpeg(&sample_jpeg(), &small), Err(FrameError::TooLarge { width: 64, height: 48, .. })));
        let few = FrameLimits { max_bytes: 100, ..lim };
        assert!(matches!(decode_jpeg(&sample_jpeg(), &few), Err(FrameError::TooManyBytes { max: 100, .. })));
        // 1280x720, MiRo-E's largest frame, is within the defaults.
        let big = encode_jpeg(&RgbImage::new(1280, 720), 50).unwrap();
        assert_eq!(jpeg_dimensions(&big, &lim), Ok((1280, 720)));
    }

    #[test]
    fn scaled_decode() {
        let lim = FrameLimits::default();
        let img = sample(640, 360);
        let bytes = encode_jpeg(&img, 90).unwrap();
        let (half, s) = decode_jpeg_scaled(&bytes, &lim, 320).unwrap();
        assert_eq!((half.dimensions(), s), ((320, 180), 2));
        let (full, s) = decode_jpeg_scaled(&bytes, &lim, 640).unwrap();
        assert_eq!((full.dimensions(), s), ((640, 360), 1));
        let (eighth, s) = decode_jpeg_scaled(&bytes, &lim, 10).unwrap();
        assert_eq!((eighth.dimensions(), s), ((80, 45), 8));
        // The DCT-scaled half frame is close to the 2x2 box average of the full decode.
        let boxed = box_downscale(&full, 2);
        let diff: Vec<i32> =
            half.as_raw().iter().zip(boxed.as_raw()).map(|(a, b)| (*a as i32 - *b as i32).abs()).collect();
        let mean = diff.iter().sum::<i32>() as f64 / diff.len() as f64;
        assert!(mean < 2.0, "mean difference {mean}");
        // A greyscale JPEG at reduced scale is expanded to RGB.
        let grey = image::GrayImage::from_fn(64, 32, |x, _| image::Luma([(x * 4) as u8]));
        let mut gbytes = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut gbytes, 90).encode_image(&grey).unwrap();
        let (g, s) = decode_jpeg_scaled(&gbytes, &lim, 32).unwrap();
        assert_eq!((g.dimensions(), s), ((32, 16), 2));
        let p = g.get_pixel(20, 8);
        assert!(p[0] == p[1] && p[1] == p[2] && p[0].abs_diff(162) < 8, "{p:?}");
        // Limits and truncation are checked before the scaled decode too.
        assert_eq!(decode_jpeg_scaled(&bytes[..bytes.len() - 10], &lim, 320), Err(FrameError::Truncated));
        assert_eq!(scale_for(1280, 320), 4);
        assert_eq!(to_full_frame(0.0, 2), 0.5);
        assert_eq!(to_full_frame(159.5, 2), 319.5);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
            let r = decode_jpeg(&bytes, &FrameLimits::default());
            prop_assert!(r.is_err());
        }

        #[test]
        fn random_bytes_behind_jpeg_markers_never_panic(body in proptest::collection::vec(any::<u8>(), 0..2048)) {
            let mut bytes = vec![0xFF, 0xD8];
            bytes.extend_from_slice(&body);
            bytes.extend_from_slice(&[0xFF, 0xD9]);
            let lim = FrameLimits::default();
            if let Ok(img) = decode_jpeg(&bytes, &lim) {
                prop_assert!(img.width() <= lim.max_width && img.height() <= lim.max_height);
            }
            let _ = decode_jpeg_scaled(&bytes, &lim, 16);
        }

        #[test]
        fn truncations_are_refused(cut in 0usize..10_000) {
            let jpeg = sample_jpeg();
            let cut = cut % jpeg.len();
            prop_assert!(decode_jpeg(&jpeg[..cut], &FrameLimits::default()).is_err());
        }

        #[test]
        fn bit_flips_never_panic(flips in proptest::collection::vec((any::<usize>(), 0u8..8), 1..8)) {
            let mut jpeg = sample_jpeg();
            for (pos, bit) in flips {
                let i = pos % jpeg.len();
                jpeg[i] ^= 1 << bit;
            }
            let lim = FrameLimits::default();
            if let Ok(img) = decode_jpeg(&jpeg, &lim) {
                prop_assert!(img.width() <= lim.max_width && img.height() <= lim.max_height);
            }
            let _ = decode_jpeg_scaled(&jpeg, &lim, 16);
        }
    }
}
