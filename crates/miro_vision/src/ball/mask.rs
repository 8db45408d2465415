//! From pixels to blobs: the HSV threshold (hand-written: imageproc has no HSV), then imageproc's
//! morphology (a 3x3 open, then a 3x3 close), hole filling and 8-connected component labelling, and each
//! blob's sub-pixel edge points.

use image::{GrayImage, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{close_mut, open_mut};
use imageproc::region_labelling::{connected_components, Connectivity};

/// A mask pixel of the ball's colour.
const ON: u8 = 255;

/// One connected blob of the mask.
#[derive(Debug, Clone)]
pub(super) struct Blob {
    pub(super) area: u32,
    /// Midpoints between a blob pixel and a 4-neighbour background pixel inside the frame.
    pub(super) edge: Vec<[f64; 2]>,
}

/// OpenCV-scale HSV of an RGB pixel: H 0..180, S and V 0..=255.
pub fn rgb_to_hsv(r: u8, g: u8, b: u8) -> [u8; 3] {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let diff = max - min;
    let s = if max == 0 { 0 } else { (255 * diff + max / 2) / max };
    if diff == 0 {
        return [0, s as u8, max as u8];
    }
    // Hue in degrees * 2 (so H8 = hue2 / 4 rounded): 0..720.
    let hue2 = if max == r {
        120 * (g - b) / diff
    } else if max == g {
        240 + 120 * (b - r) / diff
    } else {
        480 + 120 * (r - g) / diff
    };
    let hue2 = if hue2 < 0 { hue2 + 720 } else { hue2 };
    let h = ((hue2 + 2) / 4) % 180;
    [h as u8, s as u8, max as u8]
}

/// Whether an HSV colour is within `lo..=hi` (a hue range with `lo[0] > hi[0]` wraps through 0).
pub(super) fn hsv_in_range([h, s, v]: [u8; 3], lo: [u8; 3], hi: [u8; 3]) -> bool {
    let h_ok = if lo[0] > hi[0] { h >= lo[0] || h <= hi[0] } else { h >= lo[0] && h <= hi[0] };
    h_ok && s >= lo[1] && s <= hi[1] && v >= lo[2] && v <= hi[2]
}

/// The mask of the ball's colour: [`ON`] where a pixel's HSV is within `lo..=hi`, else 0.
pub(super) fn threshold(img: &RgbImage, lo: [u8; 3], hi: [u8; 3]) -> GrayImage {
    let data = img
        .as_raw()
        .chunks_exact(3)
        .map(|p| {
            let v = p[0].max(p[1]).max(p[2]);
            // V first: most of a frame is too dark or too bright, and V needs no division.
            let on = v >= lo[2] && v <= hi[2] && hsv_in_range(rgb_to_hsv(p[0], p[1], p[2]), lo, hi);
            if on {
                ON
            } else {
                0
            }
        })
        .collect();
    GrayImage::from_raw(img.width(), img.height(), data).expect("one mask byte per pixel")
}

/// Cleans the mask in place: a 3x3 open removes speckle and thin lines, a 3x3 close bridges one-pixel cracks
/// (pixels outside the frame count as neither, so a ball cut by the frame's edge keeps its edge pixels), and
/// holes (the highlight) are filled.
pub(super) fn clean(mask: &mut GrayImage) {
    open_mut(mask, Norm::LInf, 1);
    close_mut(mask, Norm::LInf, 1);
    fill_holes(mask);
}

/// Sets every background pixel not 4-connected to the frame's border (a hole in a blob) to foreground: the
/// background's 4-connected components, those that touch the border kept.
fn fill_holes(mask: &mut GrayImage) {
    let (w, h) = mask.dimensions();
    if w == 0 || h == 0 {
        return;
    }
    let labels = connected_components(mask, Connectivity::Four, Luma([ON]));
    let n = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut outside = vec![false; n + 1];
    let mut mark = |x: u32, y: u32| outside[labels.get_pixel(x, y)[0] as usize] = true;
    for x in 0..w {
        mark(x, 0);
        mark(x, h - 1);
    }
    for y in 0..h {
        mark(0, y);
        mark(w - 1, y);
    }
    outside[0] = true; // label 0: the foreground itself
    for (m, l) in mask.iter_mut().zip(labels.iter()) {
        if !outside[*l as usize] {
            *m = ON;
        }
    }
}

/// The mask's 8-connected components with at least `min_area` pixels, each with its edge points (the frame's
/// border is not an edge of the ball, so a clipped ball is fitted on its visible rim only).
pub(super) fn blobs(mask: &GrayImage, min_area: u32) -> Vec<Blob> {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let labels = connected_components(mask, Connectivity::Eight, Luma([0u8]));
    let labels = labels.as_raw();
    let n = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut areas = vec![0u32; n + 1];
    for &l in labels {
        areas[l as usize] += 1;
    }
    // Keep the big enough ones; collect their edge points.
    let mut index = vec![u32::MAX; n + 1];
    let mut blobs = Vec::new();
    for (id, &area) in areas.iter().enumerate().skip(1) {
        if area >= min_area {
            index[id] = blobs.len() as u32;
            blobs.push(Blob { area, edge: Vec::new() });
        }
    }
    if blobs.is_empty() {
        return blobs;
    }
    let m = mask.as_raw();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let id = labels[i] as usize;
            if id == 0 || index[id] == u32::MAX {
                continue;
            }
            let edge = &mut blobs[index[id] as usize].edge;
            let (fx, fy) = (x as f64, y as f64);
            if x > 0 && m[i - 1] == 0 {
                edge.push([fx - 0.5, fy]);
            }
            if x + 1 < w && m[i + 1] == 0 {
                edge.push([fx + 0.5, fy]);
            }
            if y > 0 && m[i - w] == 0 {
                edge.push([fx, fy - 0.5]);
            }
            if y + 1 < h && m[i + w] == 0 {
                edge.push([fx, fy + 0.5]);
            }
        }
    }
    blobs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(rows: &[&str]) -> GrayImage {
        let (w, h) = (rows[0].len() as u32, rows.len() as u32);
        GrayImage::from_fn(w, h, |x, y| Luma([if rows[y as usize].as_bytes()[x as usize] == b'#' { ON } else { 0 }]))
    }

    fn rows(m: &GrayImage) -> Vec<String> {
        (0..m.height())
            .map(|y| (0..m.width()).map(|x| if m.get_pixel(x, y)[0] == ON { '#' } else { '.' }).collect())
            .collect()
    }

    #[test]
    fn holes_are_filled_but_not_bays_open_to_the_border() {
        let mut m = mask(&["......", ".####.", ".#..#.", ".####.", "##..##", "#....#"]);
        fill_holes(&mut m);
        assert_eq!(rows(&m), ["......", ".####.", ".####.", ".####.", "##..##", "#....#"]);
    }

    #[test]
    fn open_and_close_drop_speckle_and_keep_blobs_at_the_border() {
        let mut m = mask(&["###.....", "###...#.", "###.....", "........", ".....###", ".....###"]);
        clean(&mut m);
        assert_eq!(rows(&m), ["###.....", "###.....", "###.....", "........", ".....###", ".....###"]);
    }

    #[test]
    fn blobs_are_eight_connected_with_edges_inside_the_frame() {
        let m = mask(&["##....", "##....", "..#...", "......", "....##"]);
        let b = blobs(&m, 2);
        assert_eq!(b.iter().map(|b| b.area).collect::<Vec<_>>(), vec![5, 2]);
        // The 2x2 corner block has edges on its right and bottom only (none on the frame's border).
        assert!(b[0].edge.iter().all(|p| p[0] >= 0.0 && p[1] >= 0.0));
        assert!(blobs(&m, 6).is_empty());
    }
}
