//! The debug picture: a frame with each face's box and name and the ball's circle drawn on it (the
//! vision node's `~debug/compressed`, for rqt_image_view). Boxes are green for an enrolled person,
//! orange for a guest and grey for a face not yet recognised; names use a 3x5 pixel font, scaled.

use image::{Rgb, RgbImage};

use crate::ball::BallSighting;
use crate::pipeline::FaceReport;

const GREEN: Rgb<u8> = Rgb([40, 220, 60]);
const ORANGE: Rgb<u8> = Rgb([255, 150, 0]);
const GREY: Rgb<u8> = Rgb([170, 170, 170]);
const CYAN: Rgb<u8> = Rgb([0, 230, 255]);

/// Draws `faces` and `ball` onto `image`.
pub fn annotate(image: &mut RgbImage, faces: &[FaceReport], ball: Option<&BallSighting>) {
    let scale = (image.width() / 320).max(1);
    for f in faces {
        let colour = match (&f.id, f.recognised) {
            (_, false) => GREY,
            (Some(_), true) => GREEN,
            (None, true) => ORANGE,
        };
        let b = f.bbox;
        rect(image, b.x as i64, b.y as i64, b.w as i64, b.h as i64, scale as i64, colour);
        let label = if f.recognised { f.label() } else { "?" };
        let y = (b.y as i64 - 7 * scale as i64).max(0);
        text(image, b.x as i64, y, label, scale as i64, colour);
    }
    if let Some(s) = ball {
        circle(image, s.centre[0] as f64, s.centre[1] as f64, s.radius as f64, CYAN);
    }
}

fn put(image: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        image.put_pixel(x as u32, y as u32, c);
    }
}

fn rect(image: &mut RgbImage, x: i64, y: i64, w: i64, h: i64, thick: i64, c: Rgb<u8>) {
    for t in 0..thick {
        for i in x..=x + w {
            put(image, i, y + t, c);
            put(image, i, y + h - t, c);
        }
        for j in y..=y + h {
            put(image, x + t, j, c);
            put(image, x + w - t, j, c);
        }
    }
}

fn circle(image: &mut RgbImage, cx: f64, cy: f64, r: f64, c: Rgb<u8>) {
    let steps = (r * 8.0).max(16.0) as usize;
    for k in 0..steps {
        let a = k as f64 * std::f64::consts::TAU / steps as f64;
        put(image, (cx + r * a.cos()).round() as i64, (cy + r * a.sin()).round() as i64, c);
    }
}

/// 3x5 glyphs, one row of three bits per entry, top to bottom.
fn glyph(ch: char) -> [u8; 5] {
    match ch.to_ascii_lowercase() {
        'a' => [2, 5, 7, 5, 5],
        'b' => [6, 5, 6, 5, 6],
        'c' => [3, 4, 4, 4, 3],
        'd' => [6, 5, 5, 5, 6],
        'e' => [7, 4, 6, 4, 7],
        'f' => [7, 4, 6, 4, 4],
        'g' => [3, 4, 5, 5, 3],
        'h' => [5, 5, 7, 5, 5],
        'i' => [7, 2, 2, 2, 7],
        'j' => [1, 1, 1, 5, 2],
        'k' => [5, 5, 6, 5, 5],
        'l' => [4, 4, 4, 4, 7],
        'm' => [5, 7, 7, 5, 5],
        'n' => [6, 5, 5, 5, 5],
        'o' => [2, 5, 5, 5, 2],
        'p' => [6, 5, 6, 4, 4],
        'q' => [2, 5, 5, 6, 3],
        'r' => [6, 5, 6, 5, 5],
        's' => [3, 4, 2, 1, 6],
        't' => [7, 2, 2, 2, 2],
        'u' => [5, 5, 5, 5, 7],
        'v' => [5, 5, 5, 5, 2],
        'w' => [5, 5, 7, 7, 5],
        'x' => [5, 5, 2, 5, 5],
        'y' => [5, 5, 2, 2, 2],
        'z' => [7, 1, 2, 4, 7],
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [6, 1, 2, 4, 7],
        '3' => [6, 1, 2, 1, 6],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 6, 1, 6],
        '6' => [3, 4, 7, 5, 7],
        '7' => [7, 1, 2, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 6],
        '_' => [0, 0, 0, 0, 7],
        '-' => [0, 0, 7, 0, 0],
        '.' => [0, 0, 0, 0, 2],
        '?' => [6, 1, 2, 0, 2],
        _ => [0, 0, 0, 0, 0],
    }
}

fn text(image: &mut RgbImage, x: i64, y: i64, s: &str, scale: i64, c: Rgb<u8>) {
    for (i, ch) in s.chars().enumerate() {
        let g = glyph(ch);
        let ox = x + i as i64 * 4 * scale;
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(image, ox + col * scale + dx, y + row as i64 * scale + dy, c);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face::FaceBox;
    use crate::pipeline::Camera;

    fn face(id: Option<&str>, recognised: bool) -> FaceReport {
        FaceReport {
            camera: Camera::Left,
            bbox: FaceBox::new(20.0, 30.0, 40.0, 40.0),
            score: 5.0,
            track: 1,
            id: id.map(str::to_string),
            recognised,
            confirmed: recognised,
            distance: 0.3,
            confidence: 0.8,
        }
    }

    #[test]
    fn boxes_are_coloured_by_identity_and_named() {
        for (f, colour) in [(face(Some("alice"), true), GREEN), (face(None, true), ORANGE), (face(None, false), GREY)] {
            let mut img = RgbImage::new(160, 90);
            annotate(&mut img, &[f], None);
            assert_eq!(*img.get_pixel(20, 30), colour);
            assert_eq!(*img.get_pixel(60, 70), colour);
            assert_eq!(*img.get_pixel(40, 50), Rgb([0, 0, 0]), "the inside is left alone");
            // The label sits above the box.
            let lit =
                (23..29).flat_map(|y| (20..60).map(move |x| (x, y))).filter(|&(x, y)| *img.get_pixel(x, y) == colour);
            assert!(lit.count() >= 4, "no label drawn");
        }
    }

    #[test]
    fn the_ball_is_circled_and_drawing_off_the_frame_is_harmless() {
        let mut img = RgbImage::new(100, 60);
        let s = BallSighting { centre: [50.0, 30.0], radius: 10.0, score: 1.0, visible: 1.0 };
        let mut edge = face(Some("bob"), true);
        edge.bbox = FaceBox::new(90.0, -5.0, 30.0, 30.0);
        annotate(&mut img, &[edge], Some(&s));
        assert_eq!(*img.get_pixel(60, 30), CYAN);
        assert_eq!(*img.get_pixel(50, 30), Rgb([0, 0, 0]));
    }
}
