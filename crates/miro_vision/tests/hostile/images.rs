//! Photos of any bytes, `CompressedImage.format` strings, and images of any size through the ball
//! detector and the box reduction. (The JPEG frame decoder's own proptest is in `src/frame.rs`.)

use image::{Rgb, RgbImage};
use miro_testkit::proptest_config;
use miro_vision::ball::{BallConfig, BallDetector};
use miro_vision::face::decode_photo;
use miro_vision::frame::{box_downscale, check_format, encode_jpeg};
use proptest::prelude::*;

use super::SEED;

proptest! {
    #![proptest_config(proptest_config(400, SEED))]

    #[test]
    fn photos_of_any_bytes(
        bytes in prop::collection::vec(any::<u8>(), 0..600),
        flips in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 0..6),
        cut in any::<prop::sample::Index>(),
        png in any::<bool>(),
    ) {
        // Garbage, garbage behind a PNG or JPEG signature, and a real small photo damaged.
        let _ = decode_photo(&bytes);
        for magic in [&b"\x89PNG\r\n\x1a\n"[..], &[0xFF, 0xD8][..]] {
            let mut b = magic.to_vec();
            b.extend_from_slice(&bytes);
            prop_assert!(decode_photo(&b).is_err() || !bytes.is_empty());
        }
        let img = RgbImage::from_fn(24, 16, |x, y| Rgb([(x * 10) as u8, (y * 15) as u8, 128]));
        let mut photo = if png {
            let mut b = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut b), image::ImageFormat::Png).unwrap();
            b
        } else {
            encode_jpeg(&img, 90).unwrap()
        };
        for (i, bit) in &flips {
            let j = i.index(photo.len());
            photo[j] ^= 1 << bit;
        }
        if let Ok(p) = decode_photo(&photo) {
            prop_assert!(p.width() <= 8192 && p.height() <= 8192);
        }
        let n = cut.index(photo.len());
        let _ = decode_photo(&photo[..n]);
    }

    #[test]
    fn format_strings(f in prop_oneof!["\\PC{0,30}", "[a-z0-9]{0,5}; ?(jpe?g|png) compressed ?[a-z0-9]{0,5}"]) {
        if check_format(&f).is_ok() {
            let l = f.to_ascii_lowercase();
            prop_assert!(l.contains("jpeg") || l.contains("jpg"), "{:?} accepted", f);
        } else {
            prop_assert!(!check_format(&f).unwrap_err().to_string().is_empty());
        }
    }

    #[test]
    fn images_of_any_size_through_the_ball_detector(
        w in prop_oneof![0u32..8, 0u32..700, Just(641), Just(1280)],
        h in prop_oneof![0u32..8, 0u32..100],
        scale in 0u32..10,
        seed in any::<u32>(),
        blob in prop::option::of((0u32..100, 0u32..100, 1u32..40)),
    ) {
        let mut x = seed | 1;
        let mut img = RgbImage::from_fn(w, h, |_, _| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            Rgb([x as u8, (x >> 8) as u8, (x >> 16) as u8])
        });
        if let Some((cx, cy, r)) = blob {
            for (px, py, p) in img.enumerate_pixels_mut() {
                if (px as i64 - cx as i64).pow(2) + (py as i64 - cy as i64).pow(2) <= (r * r) as i64 {
                    *p = Rgb([20, 60, 220]);
                }
            }
        }
        let small = box_downscale(&img, scale);
        if w > 0 && h > 0 {
            let s = scale.max(1);
            prop_assert_eq!(small.dimensions(), ((w / s).max(1), (h / s).max(1)));
        }
        let mut d = BallDetector::new(BallConfig::default());
        if let Some(s) = d.detect(&img) {
            prop_assert!(s.centre.iter().all(|c| c.is_finite()) && s.radius.is_finite() && s.radius > 0.0, "{:?}", s);
            prop_assert!((0.0..=1.0).contains(&s.score) && (0.0..=1.0).contains(&s.visible), "{:?}", s);
        }
    }
}

#[test]
fn an_empty_image_reduces_without_panicking_regression() {
    // Found by images_of_any_size_through_the_ball_detector: box_downscale divided by zero on an
    // image with no rows or no columns, and the ball detector reduces any frame wider than its
    // max_width that way.
    for (w, h) in [(0, 0), (0, 5), (700, 0), (1280, 0)] {
        let img = RgbImage::new(w, h);
        let _ = box_downscale(&img, 2);
        assert_eq!(BallDetector::new(BallConfig::default()).detect(&img), None);
    }
}
