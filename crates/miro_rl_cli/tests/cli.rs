//! End-to-end tests of the `miro-rl` binary: every command, its JSON, its files and its errors.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn miro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_miro-rl")).args(args).output().expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("stdout is UTF-8")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs a command that must succeed and whose stdout must be exactly one JSON value.
fn json(args: &[&str]) -> Value {
    let o = miro(args);
    assert!(o.status.success(), "{args:?} failed: {}", stderr(&o));
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: stdout is not one JSON object: {e}\n{}", stdout(&o)))
}

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config").join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

#[test]
fn train_energy_json_has_the_papers_threshold() {
    let v = json(&["train-energy", "--json"]);
    assert!(v.is_object());
    for key in [
        "seed",
        "q_play",
        "q_dock",
        "threshold_level",
        "threshold_voltage",
        "clean",
        "episodes",
        "final_epsilon",
        "depletions",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["seed"], 0);
    assert_eq!(v["q_play"].as_array().unwrap().len(), 7);
    assert_eq!(v["q_dock"].as_array().unwrap().len(), 7);
    assert_eq!(v["threshold_level"], 1);
    assert!((v["threshold_voltage"].as_f64().unwrap() - 4.4).abs() < 1e-9, "{}", v["threshold_voltage"]);
    assert_eq!(v["clean"], true);
    assert_eq!(v["paper_inversion"], true);
    assert_eq!(v["episodes"], 200);
    let eps = v["final_epsilon"].as_f64().unwrap();
    assert!((eps - 0.3 * 0.99f64.powi(200)).abs() < 1e-12, "{eps}");
    let depletions = v["depletions"].as_u64().unwrap();
    assert!(depletions <= 200);
    // Dock preferred at level 1, play at 2..6.
    let q = |k: &str, l: usize| v[k][l].as_f64().unwrap();
    assert!(q("q_dock", 1) > q("q_play", 1));
    assert!((2..7).all(|l| q("q_play", l) > q("q_dock", l)));
}

#[test]
fn train_energy_readable_report() {
    let o = miro(&["train-energy"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in ["Q(play)", "Q(dock)", "between levels 2 and 1", "go to dock below 4.40 V", "GO TO DOCK"] {
        assert!(text.contains(part), "{part} missing from\n{text}");
    }
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
}

#[test]
fn same_seed_same_table_file_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let [a, b, c] = ["a.yaml", "b.yaml", "c.yaml"].map(|n| dir.path().join(n));
    for (p, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
        let o = miro(&["train-energy", "--seed", seed, "--out", s(p)]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (a, b, c) = (fs::read(&a).unwrap(), fs::read(&b).unwrap(), fs::read(&c).unwrap());
    assert_eq!(a, b, "the same seed wrote different files");
    assert_ne!(a, c, "different seeds wrote the same file");
    let text = String::from_utf8(a).unwrap();
    assert!(text.contains("kind: energy") && text.contains("seed: 7") && text.contains("episodes: 200"), "{text}");
    // The JSON report is just as reproducible.
    assert_eq!(
        miro(&["train-energy", "--json", "--seed", "3"]).stdout,
        miro(&["train-energy", "--json", "--seed", "3"]).stdout
    );
}

#[test]
fn plots_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("q.svg");
    let png = dir.path().join("q.png");
    let v = json(&["train-energy", "--json", "--plot", s(&svg)]);
    assert_eq!(v["plot"], s(&svg));
    let text = fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") || text.starts_with("<?xml"), "{}", &text[..60]);
    assert!(text.trim_end().ends_with("</svg>"));
    for part in ["Q(play)", "Q(go to dock)", "stroke-dasharray", "go to dock below 4.40 V", "<polyline"] {
        assert!(text.contains(part), "{part} missing from the SVG");
    }
    assert_eq!(text.matches(r#"class="series""#).count(), 2);

    let o = miro(&["train-energy", "--plot", s(&png)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    assert!(bytes.len() > 1000);

    let pdf = dir.path().join("q.pdf");
    let o = miro(&["train-energy", "--plot", s(&pdf)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).starts_with("miro-rl: ") && stderr(&o).contains("q.pdf"), "{}", stderr(&o));
    assert!(!pdf.exists());
    assert!(o.stdout.is_empty());
}

#[test]
fn sweep_energy_200_seeds() {
    let v = json(&["sweep-energy", "--seeds", "200", "--json"]);
    assert_eq!(v["seeds"], 200);
    let counts = v["threshold_counts"].as_object().unwrap();
    let total: u64 = counts.values().map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(total, 200, "{counts:?}");
    for key in counts.keys() {
        assert!(key == "none" || key.parse::<u8>().is_ok_and(|l| l <= 6), "{key}");
    }
    let frac = v["paper_inversion_fraction"].as_f64().unwrap();
    assert!(frac >= 0.95, "{frac}");
    assert!(v["elapsed_s"].as_f64().unwrap() > 0.0);
    assert!(v["trainings_per_second"].as_f64().unwrap() > 0.0);
    let median = v["threshold_voltage_median"].as_f64().unwrap();
    assert!((median - 4.4).abs() < 1e-9, "{median}");
}

#[test]
fn sweep_does_not_depend_on_the_thread_count_and_draws_no_bar_when_piped() {
    let one = json(&["sweep-energy", "--seeds", "30", "--first-seed", "100", "--threads", "1", "--json"]);
    let o = miro(&["sweep-energy", "--seeds", "30", "--first-seed", "100", "--threads", "3", "--json"]);
    assert!(o.stderr.is_empty(), "a progress bar on a pipe: {}", stderr(&o));
    let three: Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["threshold_counts", "paper_inversion_count", "clean_fraction", "q_updates", "mean_depletions"] {
        assert_eq!(one[key], three[key], "{key}");
    }
    let o = miro(&["sweep-energy", "--seeds", "4"]);
    let text = stdout(&o);
    assert!(text.contains("level 1") && text.contains("trainings/s"), "{text}");
}

fn simulate(persona: &str, extra: &[&str]) -> Value {
    let p = config(persona);
    let mut args = vec!["simulate-engagement", "--persona", s(&p), "--json"];
    args.extend_from_slice(extra);
    json(&args)
}

#[test]
fn the_personas_are_learned_apart() {
    let alice = simulate("persona_alice.yaml", &[]);
    let bob = simulate("persona_bob.yaml", &[]);
    assert_eq!(alice["persona"], "alice");
    assert_eq!(bob["persona"], "bob");
    assert_eq!(alice["episodes"].as_array().unwrap().len(), 20);
    assert_ne!(alice["final"]["greedy"], bob["final"]["greedy"]);
    for v in [&alice, &bob] {
        let liked = v["liked"]["inactive"].as_str().unwrap();
        let p = v["final"]["probabilities"]["inactive"][liked].as_f64().unwrap();
        assert!(p > 0.6, "{}: P({liked} | inactive) = {p}", v["persona"]);
        assert_eq!(v["final"]["greedy"]["inactive"], liked);
        // The per-episode records carry the core's fields.
        let e = &v["episodes"][0];
        for key in ["episode", "steps", "rewarded", "temperature", "probabilities", "q", "visits"] {
            assert!(e.get(key).is_some(), "{key} missing from {e}");
        }
    }
    // With the shipped engagement config too.
    let cfg = config("engagement.yaml");
    let v = simulate("persona_alice.yaml", &["--config", s(&cfg), "--episodes", "5", "--seed", "3"]);
    assert_eq!(v["episodes"].as_array().unwrap().len(), 5);
    assert_eq!(v["seed"], 3);
}

#[test]
fn simulation_is_reproducible_and_plots() {
    let p = config("persona_bob.yaml");
    let a = miro(&["simulate-engagement", "--persona", s(&p), "--seed", "5"]);
    let b = miro(&["simulate-engagement", "--persona", s(&p), "--seed", "5"]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout);
    let text = stdout(&a);
    assert!(text.contains("Final model") && text.contains("detect_face"), "{text}");

    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("p.svg");
    let png = dir.path().join("p.png");
    let table = dir.path().join("bob.yaml");
    let o = miro(&["simulate-engagement", "--persona", s(&p), "--plot", s(&svg), "--out", s(&table)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for state in ["inactive", "tracking_ball", "responding_to_sound", "detecting_face"] {
        assert!(text.contains(state), "{state} panel missing");
    }
    assert_eq!(text.matches(r#"class="chart""#).count(), 4);
    let o = miro(&["simulate-engagement", "--persona", s(&p), "--plot", s(&png)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(fs::read(&png).unwrap().starts_with(b"\x89PNG\r\n\x1a\n"));

    // The saved engagement table inspects with its probabilities.
    let o = miro(&["inspect", s(&table)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in ["kind         engagement", "person       bob", "Softmax probabilities", "respond_to_sound"] {
        assert!(text.contains(part), "{part} missing from\n{text}");
    }
}

#[test]
fn inspect_prints_an_energy_table() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("energy.yaml");
    assert!(miro(&["train-energy", "--out", s(&t)]).status.success());
    let before = fs::read(&t).unwrap();
    let o = miro(&["inspect", s(&t)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in [
        "kind         energy",
        "playing/1",
        "charging/6",
        "play",
        "go_to_dock",
        "learning_rate",
        "epsilon",
        "Threshold: level 1",
    ] {
        assert!(text.contains(part), "{part} missing from\n{text}");
    }
    let v = json(&["inspect", "--json", s(&t)]);
    assert_eq!(v["kind"], "energy");
    assert_eq!(v["states"].as_array().unwrap().len(), 14);
    assert_eq!(v["greedy"][1], "go_to_dock");
    assert_eq!(v["threshold_level"], 1);
    assert_eq!(fs::read(&t).unwrap(), before, "inspect changed the file");
}

#[test]
fn inspect_refuses_broken_files_and_leaves_them_alone() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.yaml");
    assert!(miro(&["train-energy", "--out", s(&good)]).status.success());
    let text = fs::read(&good).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("truncated.yaml", text[..text.len() / 2].to_vec()),
        ("garbage.yaml", b"\xff\xfe\x00garbage\x01[[".to_vec()),
        ("yaml.yaml", b"just: [some, yaml]\n".to_vec()),
        ("empty.yaml", Vec::new()),
    ];
    for (name, bytes) in cases {
        let p = dir.path().join(name);
        fs::write(&p, &bytes).unwrap();
        let o = miro(&["inspect", s(&p)]);
        assert!(!o.status.success(), "{name} was accepted");
        assert_eq!(o.status.code(), Some(2), "{name}");
        let err = stderr(&o);
        assert!(err.starts_with("miro-rl: ") && err.contains(name), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(o.stdout.is_empty());
        assert_eq!(fs::read(&p).unwrap(), bytes, "{name} was modified");
    }
    let o = miro(&["inspect", s(&dir.path().join("missing.yaml"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.yaml"));
}

#[test]
fn bad_configs_name_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let persona = config("persona_alice.yaml");
    let cases: &[(&str, &str, &str, &str)] = &[
        ("lr.yaml", "energy", "energy:\n  learning:\n    learning_rate: -0.1\n", "energy.learning.learning_rate"),
        ("temp.yaml", "engagement", "engagement:\n  initial_temperature: 0\n", "engagement.initial_temperature"),
        ("discount.yaml", "energy", "energy:\n  learning:\n    discount: 1.5\n", "energy.learning.discount"),
        (
            "voltages.yaml",
            "energy",
            "energy:\n  voltage_map:\n    level_min_voltage: [4.2, 4.4, 4.3, 4.8, 5.0, 5.2]\n",
            "energy.voltage_map.level_min_voltage",
        ),
        ("unknown.yaml", "energy", "energy:\n  learning:\n    learnin_rate: 0.1\n", "learnin_rate"),
        ("unknown_top.yaml", "energy", "energy: {}\nextra: 1\n", "extra"),
        ("type.yaml", "energy", "energy:\n  learning:\n    episodes: many\n", "energy.learning.episodes"),
        ("type2.yaml", "engagement", "engagement:\n  discount: [0.9]\n", "engagement.discount"),
        ("persona.yaml", "persona", "name: carol\nlikes: {}\n", "likes"),
    ];
    for (name, kind, text, key) in cases {
        let p = dir.path().join(name);
        fs::write(&p, text).unwrap();
        let o = match *kind {
            "energy" => miro(&["train-energy", "--config", s(&p)]),
            "engagement" => miro(&["simulate-engagement", "--persona", s(&persona), "--config", s(&p)]),
            _ => miro(&["simulate-engagement", "--persona", s(&p)]),
        };
        let err = stderr(&o);
        assert!(!o.status.success(), "{name} was accepted");
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.starts_with("miro-rl: "), "{name}: {err}");
        assert!(err.contains(name) && err.contains(key), "{name}: {err} names no file or no key {key}");
        assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
        assert!(o.stdout.is_empty(), "{name}: printed {}", stdout(&o));
    }
    // The sweep loads configs the same way.
    let p = dir.path().join("lr.yaml");
    let o = miro(&["sweep-energy", "--seeds", "2", "--config", s(&p)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("energy.learning.learning_rate"));
    // The shipped config is good.
    let v = json(&["train-energy", "--json", "--config", s(&config("energy.yaml"))]);
    assert_eq!(v["threshold_level"], 1);
}

#[test]
fn usage_errors() {
    for args in [&["sweep-energy"][..], &["sweep-energy", "--seeds", "0"], &["frobnicate"], &["inspect"]] {
        let o = miro(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    let o = miro(&["--help"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("train-energy"));
    let o = miro(&["sweep-energy", "--seeds", "2", "--first-seed", &u64::MAX.to_string()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).starts_with("miro-rl: "));
}
