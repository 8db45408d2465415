//! `miro-rl ball detect` end to end, on frames rendered with the mock's renderer and written to a temp dir.

use std::path::Path;
use std::process::{Command, Output};

use miro_vision::frame::encode_jpeg;
use miro_vision::synth::{render, BallPlacement, Scene};
use serde_json::Value;

fn miro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_miro-rl")).args(args).output().expect("the binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

#[test]
fn detect_prints_one_json_object_per_image() {
    let dir = tempfile::tempdir().unwrap();
    let with = dir.path().join("ball.jpg");
    let png = dir.path().join("ball.png");
    let without = dir.path().join("empty.jpg");
    let frame = render(&Scene { balls: vec![BallPlacement::blue([420.0, 150.0], 25.0)], ..Scene::new(640, 360) });
    std::fs::write(&with, encode_jpeg(&frame, 80).unwrap()).unwrap();
    frame.save(&png).unwrap();
    std::fs::write(&without, encode_jpeg(&render(&Scene::new(640, 360)), 80).unwrap()).unwrap();

    let o = miro(&["ball", "detect", "--json", s(&with), s(&without), s(&png)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: Vec<Value> =
        String::from_utf8(o.stdout).unwrap().lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
    assert_eq!(rows.len(), 3);
    for row in [&rows[0], &rows[2]] {
        assert_eq!(row["seen"], true, "{row}");
        let c = row["centre"].as_array().unwrap();
        let (x, y) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
        assert!((x - 420.0).abs() < 2.0 && (y - 150.0).abs() < 2.0, "{row}");
        assert!((row["radius"].as_f64().unwrap() - 25.0).abs() < 2.5, "{row}");
        // Right of the centre and above it: bearing negative (REP 103: left positive), elevation positive.
        assert!(row["bearing"].as_f64().unwrap() < 0.0 && row["elevation"].as_f64().unwrap() > 0.0, "{row}");
        assert!(row["range"].as_f64().unwrap() > 0.05, "{row}");
    }
    assert_eq!(rows[0]["image"], s(&with));
    assert_eq!(rows[1]["image"], s(&without));
    assert_eq!(rows[1]["seen"], false);
    assert!(rows[1]["centre"].is_null() && rows[1]["radius"].is_null());

    // Readable output names each image.
    let o = miro(&["ball", "detect", s(&with), s(&without)]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("ball at (420") && text.contains("empty.jpg  no ball"), "{text}");

    // A config for a red ball does not see the blue one.
    let red = dir.path().join("red.yaml");
    std::fs::write(&red, "ball:\n  hsv_min: [170, 100, 80]\n  hsv_max: [10, 255, 255]\n").unwrap();
    let o = miro(&["ball", "detect", "--json", "--config", s(&red), s(&with)]);
    assert!(o.status.success());
    let row: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(row["seen"], false, "{row}");
}

#[test]
fn bad_images_and_configs_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let frame = encode_jpeg(&render(&Scene::new(320, 176)), 80).unwrap();
    let cut = dir.path().join("cut.jpg");
    std::fs::write(&cut, &frame[..frame.len() / 2]).unwrap();
    let text = dir.path().join("notes.jpg");
    std::fs::write(&text, "not an image").unwrap();
    for (path, what) in [(&cut, "truncated"), (&text, "")] {
        let o = miro(&["ball", "detect", "--json", s(path)]);
        assert_eq!(o.status.code(), Some(2), "{path:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(s(path)) && err.contains(what), "{err}");
    }
    let missing = dir.path().join("missing.jpg");
    let o = miro(&["ball", "detect", s(&missing)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.jpg"));

    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "ball:\n  min_fill: 3\n").unwrap();
    let good = dir.path().join("ok.jpg");
    std::fs::write(&good, &frame).unwrap();
    let o = miro(&["ball", "detect", "--config", s(&bad), s(&good)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("ball.min_fill"), "{err}");
    // No image: a usage error from clap.
    assert_eq!(miro(&["ball", "detect"]).status.code(), Some(2));
}
