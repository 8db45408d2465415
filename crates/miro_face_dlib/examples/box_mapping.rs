//! Measures how rustface boxes relate to dlib's HOG boxes on the test photos, and which
//! [`BoxMapping`] gives the lowest same-person distances. Needs scripts/fetch-models.sh.
//!
//!   cargo run --release -p miro_face_dlib --example box_mapping

use miro_face_dlib::{find_models_dir, find_test_images_dir, BoxMapping, DlibEncoder, DlibHog};
use miro_vision::face::{decode_photo, DetectorConfig, Embedding, FaceDetector, FaceEncoder, Metric};

const PHOTOS: [(&str, &str); 4] =
    [("obama.jpg", "obama"), ("obama2.jpg", "obama"), ("obama3.jpg", "obama"), ("biden.jpg", "biden")];

fn main() {
    let images = find_test_images_dir().unwrap_or_else(|e| panic!("{e}"));
    let models = find_models_dir(None).unwrap_or_else(|e| panic!("{e}"));
    let mut enc = DlibEncoder::open(&models).unwrap();
    let hog = DlibHog::default();
    let mut det = FaceDetector::new(DetectorConfig::default());
    let mut rows = Vec::new();
    for (file, person) in PHOTOS {
        let img = decode_photo(&std::fs::read(images.join(file)).unwrap()).unwrap();
        let rf = det.detect_photo(&img);
        let hb = hog.detect(&img);
        println!(
            "{file}: {}x{}, rustface {:?}, hog {:?}",
            img.width(),
            img.height(),
            rf.iter().map(|d| d.bbox.rounded()).collect::<Vec<_>>(),
            hb.iter().map(|b| b.rounded()).collect::<Vec<_>>()
        );
        let (Some(r), Some(h)) = (rf.first(), hb.first()) else { continue };
        let r = r.bbox;
        let (rcx, rcy) = r.centre();
        let (hcx, hcy) = h.centre();
        let fit = ((hcx - rcx) / r.w, (hcy - rcy) / r.h, h.w / r.w);
        println!("  hog vs rustface: dx {:+.3} dy {:+.3} scale {:.3}", fit.0, fit.1, fit.2);
        rows.push((file, person, img, r, *h, fit));
    }
    let n = rows.len() as f32;
    let mean = BoxMapping {
        dx: rows.iter().map(|r| r.5 .0).sum::<f32>() / n,
        dy: rows.iter().map(|r| r.5 .1).sum::<f32>() / n,
        scale: rows.iter().map(|r| r.5 .2).sum::<f32>() / n,
    };
    println!("mean fit: {mean:?}");

    let score = |embs: &[Embedding]| {
        let mut same: Vec<f32> = Vec::new();
        let mut other: Vec<f32> = Vec::new();
        for i in 0..rows.len() {
            for j in i + 1..rows.len() {
                let d = embs[i].distance(&embs[j], Metric::Euclidean);
                if rows[i].1 == rows[j].1 {
                    same.push(d)
                } else {
                    other.push(d)
                }
            }
        }
        let max_same = same.iter().cloned().fold(0.0, f32::max);
        let mean_same = same.iter().sum::<f32>() / same.len() as f32;
        let min_other = other.iter().cloned().fold(f32::INFINITY, f32::min);
        (max_same, mean_same, min_other)
    };

    // Reference: dlib's own HOG boxes.
    let ref_embs: Vec<Embedding> = rows
        .iter()
        .map(|r| {
            let mut e = DlibEncoder::open(&models).unwrap().with_mapping(BoxMapping::IDENTITY);
            e.encode(&r.2, &r.4).unwrap()
        })
        .collect();
    let (a, b, c) = score(&ref_embs);
    println!("HOG boxes (reference): same max {a:.3} mean {b:.3}, other min {c:.3}");

    let mut best = (f32::INFINITY, BoxMapping::IDENTITY);
    let mut candidates = vec![BoxMapping::IDENTITY, mean];
    for dy in [-0.05f32, 0.0, 0.05, 0.1, 0.15] {
        for scale in [0.8f32, 0.9, 1.0, 1.1, 1.2] {
            candidates.push(BoxMapping { dx: 0.0, dy, scale });
        }
    }
    for m in candidates {
        enc = enc.with_mapping(m);
        let embs: Vec<Embedding> = rows.iter().map(|r| enc.encode(&r.2, &r.3).unwrap()).collect();
        let (a, b, c) = score(&embs);
        let vs_ref: f32 = embs.iter().zip(&ref_embs).map(|(x, y)| x.distance(y, Metric::Euclidean)).fold(0.0, f32::max);
        println!("mapping dx {:+.3} dy {:+.3} scale {:.3}: same max {a:.3} mean {b:.3}, other min {c:.3}, max shift from HOG-box encoding {vs_ref:.3}", m.dx, m.dy, m.scale);
        if b < best.0 {
            best = (b, m);
        }
    }
    println!("lowest mean same-person distance: {:?}", best.1);
}
