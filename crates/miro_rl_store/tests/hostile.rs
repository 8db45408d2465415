//! Hostile files, by machine: Q-table and gallery files as random bytes, and as valid saved
//! files truncated, bit-flipped, with junk inserted, lines duplicated or deleted, or one field
//! changed (version, kind, labels, shape, values NaN'd); and saves of tables and galleries that
//! are not whole.
//!
//! Whatever the file holds: no panic; a refusal names the path and says the file was left
//! untouched, and it was (hashed before and after); a load is all or nothing (what loads is a
//! whole table of the right kind, labels and shape, finite; a whole gallery, its persons and
//! embeddings bit for bit as saved); a save of something a load would refuse writes nothing.
//! (Config files: `hostile_configs.rs`.)
//!
//! Budget: fixed case counts per test and a fixed seed (`SEED`), no failure files.

use std::fs;
use std::path::Path;

use miro_rl_core::energy::{self, EnergyConfig, LEVELS};
use miro_rl_core::engagement::{self, EngagementConfig, PersonModel};
use miro_rl_core::table_file::{TableFile, TableKind};
use miro_rl_core::QTable;
use miro_rl_store::gallery::{load_gallery, save_gallery, GalleryFileError};
use miro_rl_store::{load_table, read_table_file, save_table, StoreError};
use miro_testkit::damage::{self, fnv};
use miro_vision::face::{Embedding, Metric, ModelInfo};
use miro_vision::gallery::Gallery;
use proptest::prelude::*;

/// This suite's seed for `miro_testkit::proptest_config` (fixed, no failure files; `PROPTEST_RNG_SEED`
/// and `PROPTEST_CASES` override it for a longer hunt).
const SEED: u64 = 0x6d69_726f_5f72_6c05;

fn energy_table() -> TableFile {
    let mut q = QTable::new(2 * LEVELS, 2);
    for s in 0..2 * LEVELS {
        q.set(s, 0, s as f64 * 12.5 - 40.0);
        q.set(s, 1, -(s as f64) * 0.1 + 1e-9);
    }
    energy::table_file(&EnergyConfig::default(), &q, 200, 0.05, 11)
}

fn engagement_table() -> TableFile {
    let cfg = EngagementConfig::default();
    let mut m = PersonModel::new(&cfg);
    m.table.set(2, 1, 7.75);
    m.table.set(0, 2, -3.5e-3);
    m.episodes = 12;
    m.steps = 140;
    m.temperature = 42.0;
    m.table_file("alice", &cfg)
}

fn labels(kind: TableKind) -> (Vec<String>, Vec<String>) {
    match kind {
        TableKind::Energy => (energy::state_labels(), energy::action_labels()),
        TableKind::Engagement => (engagement::state_labels(), engagement::action_labels()),
    }
}

fn gallery() -> Gallery {
    let model = ModelInfo { name: "dlib_resnet_v1".into(), dims: 4, metric: Metric::Euclidean, default_threshold: 0.6 };
    let mut g = Gallery::new(&model);
    g.enroll("alice", vec![Embedding(vec![0.1, -0.25, 0.5, 0.0]), Embedding(vec![0.2, 0.0, 1e-7, -1.0])]).unwrap();
    g.enroll("bob", vec![Embedding(vec![1.0, 2.0, 3.0, 4.0])]).unwrap();
    g
}

#[derive(Debug, Clone)]
enum Damage {
    Random(Vec<u8>),
    Truncate(prop::sample::Index),
    FlipBits(Vec<(prop::sample::Index, u8)>),
    Insert(prop::sample::Index, Vec<u8>),
    DuplicateLine(prop::sample::Index),
    DeleteLine(prop::sample::Index),
    /// One `from` replaced by `to` (a field changed).
    Replace(&'static str, &'static str),
    /// A byte-order mark, or Windows line ends.
    Bom,
    Crlf,
}

fn damage() -> impl Strategy<Value = Damage> {
    let idx = any::<prop::sample::Index>;
    prop_oneof![
        1 => prop::collection::vec(any::<u8>(), 0..400).prop_map(Damage::Random),
        2 => idx().prop_map(Damage::Truncate),
        3 => prop::collection::vec((idx(), 0u8..8), 1..4).prop_map(Damage::FlipBits),
        1 => (idx(), prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(i, b)| Damage::Insert(i, b)),
        1 => idx().prop_map(Damage::DuplicateLine),
        1 => idx().prop_map(Damage::DeleteLine),
        2 => prop::sample::select(vec![
            ("version: 1", "version: 2"),
            ("version: 1", "version: -1"),
            ("version: 1", "version: 99999999999999999999"),
            ("schema: miro_rl/qtable", "schema: miro_rl/gallery"),
            ("schema: miro_rl/gallery", "schema: miro_rl/qtable"),
            ("kind: energy", "kind: engagement"),
            ("kind: engagement", "kind: energy"),
            ("go_to_dock", "go_to_sleep"),
            ("playing/3", "playing/9"),
            ("track_ball", "respond_to_sound"),
            ("- 0.0\n", "- .nan\n"),
            ("- 0.0\n", "- -.inf\n"),
            ("- 0.0\n", "- 1e400\n"),
            ("- 0.0\n", "- 0.0\n  - 0.0\n"),
            ("temperature: 42.0", "temperature: 0.0"),
            ("temperature: 42.0", "temperature: -1.0"),
            ("temperature: 42.0", "temperature: .nan"),
            ("epsilon: 0.05", "epsilon: .inf"),
            ("episodes: 200", "episodes: -3"),
            ("dims: 4", "dims: 3"),
            ("dims: 4", "dims: 0"),
            ("threshold: 0.6", "threshold: .nan"),
            ("threshold: 0.6", "threshold: 0"),
            ("metric: euclidean", "metric: cosine"),
            ("metric: euclidean", "metric: manhattan"),
            ("alice:", "_guest:"),
            ("alice:", "al ice:"),
            ("bob:", "alice:"),
            ("checksum: ", "checksum: 0"),
            ("q:", "Q:"),
            ("persons:", "people:"),
        ])
        .prop_map(|(a, b)| Damage::Replace(a, b)),
        1 => Just(Damage::Bom),
        1 => Just(Damage::Crlf),
    ]
}

fn apply(good: &[u8], d: &Damage) -> Vec<u8> {
    let text = String::from_utf8_lossy(good).into_owned();
    match d {
        Damage::Random(b) => b.clone(),
        Damage::Truncate(i) => good[..i.index(good.len() + 1)].to_vec(),
        Damage::FlipBits(flips) => flips.iter().fold(good.to_vec(), |b, (i, bit)| damage::flip_bit(b, *i, *bit)),
        Damage::Insert(i, junk) => damage::insert(good.to_vec(), *i, junk),
        Damage::DuplicateLine(i) => damage::edit_line(&text, *i, true),
        Damage::DeleteLine(i) => damage::edit_line(&text, *i, false),
        Damage::Replace(from, to) => text.replacen(from, to, 1).into_bytes(),
        Damage::Bom => [&[0xEF, 0xBB, 0xBF][..], good].concat(),
        Damage::Crlf => text.replace('\n', "\r\n").into_bytes(),
    }
}

/// Writes `bytes`, loads, checks the file is untouched, and returns the outcome.
fn load_damaged<T, E>(dir: &Path, bytes: &[u8], load: impl FnOnce(&Path) -> Result<T, E>) -> (Result<T, E>, String) {
    let path = dir.join("damaged.yaml");
    fs::write(&path, bytes).unwrap();
    let before = fnv(bytes);
    let r = load(&path);
    let after = fs::read(&path).unwrap();
    assert_eq!(fnv(&after), before, "the loader changed the file");
    assert_eq!(fs::read_dir(dir).unwrap().count(), 1, "the loader left a file behind");
    (r, path.display().to_string())
}

proptest! {
    #![proptest_config(miro_testkit::proptest_config(800, SEED))]

    #[test]
    fn damaged_table_files_are_refused_untouched_or_load_whole(d in damage(), engagement in any::<bool>()) {
        let good = if engagement { engagement_table() } else { energy_table() };
        let (states, actions) = labels(good.kind);
        let dir = tempfile::tempdir().unwrap();
        let bytes = apply(good.to_yaml().as_bytes(), &d);
        let (r, path) = load_damaged(dir.path(), &bytes, |p| load_table(p, good.kind, &states, &actions));
        match r {
            Ok((file, table)) => {
                prop_assert_eq!(file.kind, good.kind);
                prop_assert_eq!(&file.states, &states);
                prop_assert_eq!(&file.actions, &actions);
                prop_assert_eq!((table.n_states(), table.n_actions()), (states.len(), actions.len()));
                prop_assert!(table.is_finite());
                prop_assert!(file.temperature.is_none_or(|t| t.is_finite() && t > 0.0));
                prop_assert!(file.epsilon.is_none_or(|e| e.is_finite() && e >= 0.0));
            }
            Err(e) => {
                let shown = e.to_string();
                prop_assert!(shown.contains(&path), "{} does not name {}", shown, path);
                prop_assert!(e.is_bad_input(), "{}", shown);
                prop_assert!(matches!(e, StoreError::Table { .. }), "{:?}", e);
                prop_assert!(shown.ends_with("refused (the file was left untouched)"), "{}", shown);
                prop_assert!(std::error::Error::source(&e).is_some());
            }
        }
    }

    #[test]
    fn damaged_gallery_files_are_refused_untouched_or_load_whole(d in damage()) {
        let good = gallery();
        let dir = tempfile::tempdir().unwrap();
        let bytes = apply(good.to_yaml().as_bytes(), &d);
        let (r, path) = load_damaged(dir.path(), &bytes, load_gallery);
        match r {
            Ok(g) => {
                prop_assert_eq!(&g.persons, &good.persons, "{:?} loaded other persons", d);
                prop_assert!(g.validate().is_ok());
            }
            Err(e) => {
                let shown = e.to_string();
                prop_assert!(shown.contains(&path), "{} does not name {}", shown, path);
                prop_assert!(matches!(e, GalleryFileError::Refused { .. }), "{:?}", e);
                prop_assert!(shown.contains("left untouched"), "{}", shown);
            }
        }
    }
}

/// A change to a table file's content in memory (what a buggy caller could hand `save_table`).
#[derive(Debug, Clone)]
enum Bad {
    Value(prop::sample::Index, prop::sample::Index, f64),
    DropRow,
    DropValue(prop::sample::Index),
    NoStates,
    Temperature(f64),
    Epsilon(f64),
    Version(u32),
    Schema(String),
}

fn bad() -> impl Strategy<Value = Bad> {
    let idx = any::<prop::sample::Index>;
    let odd =
        prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(0.0), Just(-1.0), Just(1e300)];
    prop_oneof![
        3 => (idx(), idx(), odd.clone()).prop_map(|(i, j, v)| Bad::Value(i, j, v)),
        1 => Just(Bad::DropRow),
        1 => idx().prop_map(Bad::DropValue),
        1 => Just(Bad::NoStates),
        1 => odd.clone().prop_map(Bad::Temperature),
        1 => odd.prop_map(Bad::Epsilon),
        1 => prop_oneof![Just(0u32), Just(2), Just(u32::MAX)].prop_map(Bad::Version),
        1 => "\\PC{0,12}".prop_map(Bad::Schema),
    ]
}

proptest! {
    #![proptest_config(miro_testkit::proptest_config(300, SEED))]

    #[test]
    fn a_table_the_loader_would_refuse_is_never_saved(b in bad(), engagement in any::<bool>()) {
        let good = if engagement { engagement_table() } else { energy_table() };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("table.yaml");
        save_table(&path, &good).unwrap();
        let before = fs::read(&path).unwrap();
        let mut f = good.clone();
        match &b {
            Bad::Value(i, j, v) => {
                let row = i.index(f.q.len());
                let col = j.index(f.q[row].len());
                f.q[row][col] = *v;
            }
            Bad::DropRow => {
                f.q.pop();
            }
            Bad::DropValue(i) => {
                let row = i.index(f.q.len());
                f.q[row].pop();
            }
            Bad::NoStates => {
                f.states.clear();
                f.q.clear();
            }
            Bad::Temperature(t) => f.temperature = Some(*t),
            Bad::Epsilon(e) => f.epsilon = Some(*e),
            Bad::Version(v) => f.version = *v,
            Bad::Schema(s) => f.schema = s.clone(),
        }
        let loadable = TableFile::from_yaml(&f.to_yaml()).is_ok();
        match save_table(&path, &f) {
            Ok(()) => {
                prop_assert!(loadable, "{:?} was saved, but the loader refuses it", b);
                prop_assert_eq!(read_table_file(&path).unwrap(), f);
            }
            Err(e) => {
                prop_assert!(!loadable, "{:?} was refused: {}", b, e);
                prop_assert!(e.to_string().contains("table.yaml"), "{}", e);
                prop_assert_eq!(fs::read(&path).unwrap(), before, "a refused save changed the file");
            }
        }
        prop_assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1, "a temporary file was left behind");
    }

    #[test]
    fn a_gallery_that_is_not_whole_is_never_saved(
        id in prop_oneof![Just("carol".to_string()), "\\PC{0,8}", Just("_guest".to_string())],
        values in prop::collection::vec(prop_oneof![4 => -2.0..2.0f32, 1 => Just(f32::NAN), 1 => Just(f32::INFINITY)], 0..6),
        threshold in prop_oneof![4 => Just(0.6f32), 1 => Just(f32::NAN), 1 => Just(0.0), 1 => Just(-1.0)],
    ) {
        let good = gallery();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gallery.yaml");
        save_gallery(&path, &good).unwrap();
        let before = fs::read(&path).unwrap();
        // Bypass `enroll`'s checks: what a caller holding the struct could do.
        let mut g = good.clone();
        g.persons.insert(id.clone(), vec![Embedding(values.clone())]);
        g.threshold = threshold;
        let valid = g.validate().is_ok();
        match save_gallery(&path, &g) {
            Ok(()) => {
                prop_assert!(valid);
                prop_assert_eq!(load_gallery(&path).unwrap(), g);
            }
            Err(e) => {
                prop_assert!(!valid, "{}", e);
                prop_assert!(matches!(e, GalleryFileError::Refused { .. }), "{:?}", e);
                prop_assert_eq!(fs::read(&path).unwrap(), before);
            }
        }
    }
}

#[test]
fn a_table_with_nan_is_not_saved_regression() {
    // Found by a_table_the_loader_would_refuse_is_never_saved: save_table wrote any TableFile,
    // so a table with a NaN (or a wrong shape) replaced a good file that the next start then
    // refused to load.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("energy.yaml");
    save_table(&path, &energy_table()).unwrap();
    let before = fs::read(&path).unwrap();
    let mut f = energy_table();
    f.q[3][1] = f64::NAN;
    let e = save_table(&path, &f).unwrap_err();
    assert!(matches!(e, StoreError::Table { .. }), "{e:?}");
    assert!(e.to_string().contains("energy.yaml"), "{e}");
    assert_eq!(fs::read(&path).unwrap(), before);
}
