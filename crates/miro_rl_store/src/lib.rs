//! The file side of miro_rl: every read and write of a config, a table, a gallery or a photo
//! goes through here.
//!
//! - Saves are atomic: write a temporary file in the same folder, fsync it, rename it over the
//!   target, fsync the folder. A crash at any point leaves the old file or the new one.
//! - Loads never modify the file, and refuse (with the path in the error) anything that is not
//!   a table of the expected kind and labels.

pub mod gallery;
pub mod persons;
pub mod photo;

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use miro_rl_core::config::{from_yaml, ConfigError, Validate};
use miro_rl_core::table_file::{TableError, TableFile, TableKind};
use miro_rl_core::QTable;
use serde::de::DeserializeOwned;

/// What the store was doing when the file system said no.
#[derive(Debug, Clone, Copy, PartialEq, Eq, strum::Display)]
pub enum Op {
    #[strum(serialize = "read")]
    Read,
    #[strum(serialize = "save")]
    Save,
    #[strum(serialize = "list")]
    List,
    #[strum(serialize = "create folder")]
    CreateFolder,
}

/// A file that could not be read, written or used. Each names the file; the cause is the source.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("cannot {op} {}", path.display())]
    Io { path: PathBuf, op: Op, source: io::Error },
    #[error("{}", path.display())]
    Config { path: PathBuf, source: ConfigError },
    #[error("{}: refused (the file was left untouched)", path.display())]
    Table { path: PathBuf, source: TableError },
    /// A person's table file that says it is someone else's.
    #[error("{}: refused: the table belongs to {owner:?}, not {person:?} (the file was left untouched)", path.display())]
    Owner { path: PathBuf, owner: Option<String>, person: String },
}

impl StoreError {
    /// The file named is the user's to fix: it is missing or unreadable, or it holds a config or
    /// a table that cannot be used. (A failed save or listing is not.)
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            StoreError::Config { .. }
                | StoreError::Table { .. }
                | StoreError::Owner { .. }
                | StoreError::Io { op: Op::Read, .. }
        )
    }
}

fn io_err(path: &Path, op: Op) -> impl FnOnce(io::Error) -> StoreError + '_ {
    move |source| StoreError::Io { path: path.to_path_buf(), op, source }
}

/// Reads and validates a config file; errors name the file and the key.
pub fn load_config<T: DeserializeOwned + Validate>(path: &Path) -> Result<T, StoreError> {
    let text = fs::read_to_string(path).map_err(io_err(path, Op::Read))?;
    from_yaml(&text, "").map_err(|source| StoreError::Config { path: path.to_path_buf(), source })
}

/// Reads a table file and checks its schema, shape and values (not its kind or labels: any
/// table file passes that is whole). Never writes to it.
pub fn read_table_file(path: &Path) -> Result<TableFile, StoreError> {
    let table_err = |source| StoreError::Table { path: path.to_path_buf(), source };
    let text = fs::read_to_string(path).map_err(|e| match e.kind() {
        io::ErrorKind::InvalidData => table_err(TableError::Parse("not UTF-8 text".into())),
        _ => StoreError::Io { path: path.to_path_buf(), op: Op::Read, source: e },
    })?;
    TableFile::from_yaml(&text).map_err(table_err)
}

/// Reads a table file and checks it against the learner's kind and labels.
pub fn load_table(
    path: &Path,
    kind: TableKind,
    states: &[String],
    actions: &[String],
) -> Result<(TableFile, QTable), StoreError> {
    let file = read_table_file(path)?;
    let table =
        file.table(kind, states, actions).map_err(|source| StoreError::Table { path: path.to_path_buf(), source })?;
    Ok((file, table))
}

/// Like [`load_table`], but a missing file is `Ok(None)`.
pub fn load_table_if_present(
    path: &Path,
    kind: TableKind,
    states: &[String],
    actions: &[String],
) -> Result<Option<(TableFile, QTable)>, StoreError> {
    match load_table(path, kind, states, actions) {
        Err(StoreError::Io { source, .. }) if source.kind() == io::ErrorKind::NotFound => Ok(None),
        other => other.map(Some),
    }
}

/// Saves a table atomically. A table the loader would refuse (a value that is not finite, a
/// wrong shape or version) is refused instead, and the file is left as it was.
pub fn save_table(path: &Path, file: &TableFile) -> Result<(), StoreError> {
    let text = file.to_yaml();
    TableFile::from_yaml(&text).map_err(|source| StoreError::Table { path: path.to_path_buf(), source })?;
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` so that readers (and a crash) see the old content or the new one,
/// never a mix: temporary file in the same folder, fsync, rename, fsync of the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    write_atomic_with(path, bytes, |_| Ok(()))
}

/// The steps of an atomic write, with a hook called after each (used by tests to simulate a
/// crash: a hook error stops the write right there, as a kill would).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Created,
    PartlyWritten,
    Written,
    Synced,
    Renamed,
}

pub fn write_atomic_with(
    path: &Path,
    bytes: &[u8],
    mut hook: impl FnMut(Stage) -> io::Result<()>,
) -> Result<(), StoreError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&dir).map_err(io_err(&dir, Op::CreateFolder))?;
    let name = path.file_name().ok_or_else(|| StoreError::Io {
        path: path.to_path_buf(),
        op: Op::Save,
        source: io::Error::new(io::ErrorKind::InvalidInput, "not a file path"),
    })?;
    // One fixed temporary name per table (its single writer is the node that owns it): a save
    // cut off by a crash leaves at most this one file behind, and the next save overwrites it.
    let tmp = dir.join(format!(".{}.tmp", name.to_string_lossy()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        hook(Stage::Created)?;
        let half = bytes.len() / 2;
        f.write_all(&bytes[..half])?;
        hook(Stage::PartlyWritten)?;
        f.write_all(&bytes[half..])?;
        hook(Stage::Written)?;
        f.sync_all()?;
        hook(Stage::Synced)?;
        fs::rename(&tmp, path)?;
        hook(Stage::Renamed)?;
        // The rename is durable once the folder entry is.
        File::open(&dir)?.sync_all()
    })();
    result.map_err(|source| {
        let _ = fs::remove_file(&tmp);
        StoreError::Io { path: path.to_path_buf(), op: Op::Save, source }
    })
}

/// The file name of a person's engagement table.
pub fn person_table_name(person: &str) -> String {
    format!("engagement_{person}.yaml")
}

/// The person ids that have a table in `dir`, sorted.
pub fn person_tables(dir: &Path) -> Result<Vec<String>, StoreError> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(StoreError::Io { path: dir.to_path_buf(), op: Op::List, source: e }),
    };
    let mut ids: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            Some(name.strip_prefix("engagement_")?.strip_suffix(".yaml")?.to_string())
        })
        .collect();
    ids.sort();
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;
    use miro_rl_core::energy::{self, EnergyFile};
    use miro_rl_core::error::Chain;

    fn energy_file(v: f64) -> TableFile {
        let mut q = QTable::new(14, 2);
        q.set(0, 0, v);
        TableFile::new(TableKind::Energy, energy::state_labels(), energy::action_labels(), vec![], &q)
    }

    fn load(path: &Path) -> Result<(TableFile, QTable), StoreError> {
        load_table(path, TableKind::Energy, &energy::state_labels(), &energy::action_labels())
    }

    #[test]
    fn save_then_load() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/energy.yaml");
        save_table(&p, &energy_file(1.5)).unwrap();
        assert_eq!(load(&p).unwrap().1.get(0, 0), 1.5);
        assert_eq!(fs::read_dir(p.parent().unwrap()).unwrap().count(), 1, "no temporary file left");
    }

    #[test]
    fn an_interrupted_save_leaves_the_old_table_or_the_new_one() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("energy.yaml");
        for crash_at in [Stage::Created, Stage::PartlyWritten, Stage::Written, Stage::Synced, Stage::Renamed] {
            save_table(&p, &energy_file(1.0)).unwrap();
            let old = fs::read(&p).unwrap();
            let new_file = energy_file(2.0);
            let r = write_atomic_with(&p, new_file.to_yaml().as_bytes(), |s| {
                if s == crash_at {
                    Err(io::Error::other("killed"))
                } else {
                    Ok(())
                }
            });
            assert!(r.is_err());
            let now = fs::read(&p).unwrap();
            let v = load(&p).unwrap().1.get(0, 0);
            if crash_at == Stage::Renamed {
                assert_eq!(v, 2.0);
                assert_eq!(now, new_file.to_yaml().as_bytes());
            } else {
                assert_eq!(now, old, "crash at {crash_at:?} changed the table");
            }
        }
    }

    #[test]
    fn corrupt_tables_are_refused_and_left_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("energy.yaml");
        let good = energy_file(3.0).to_yaml();
        let mut cases: Vec<Vec<u8>> = vec![
            good.as_bytes()[..good.len() / 3].to_vec(),
            good.as_bytes()[..good.len() - 5].to_vec(),
            b"\xff\xfe\x00garbage\x01".to_vec(),
            b"just: [some, yaml]\n".to_vec(),
            vec![],
        ];
        cases.push(good.replace("go_to_dock", "sleep").into_bytes());
        cases.push(good.replace("kind: energy", "kind: engagement").into_bytes());
        for bytes in cases {
            fs::write(&p, &bytes).unwrap();
            let e = load(&p).unwrap_err();
            assert!(matches!(e, StoreError::Table { .. }) && e.is_bad_input(), "{e}");
            assert!(e.to_string().ends_with("energy.yaml: refused (the file was left untouched)"), "{e}");
            assert!(std::error::Error::source(&e).is_some(), "{e} lost its cause");
            assert_eq!(fs::read(&p).unwrap(), bytes, "the refused file was modified");
        }
    }

    #[test]
    fn missing_is_none_not_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let r = load_table_if_present(&dir.path().join("x.yaml"), TableKind::Energy, &[], &[]).unwrap();
        assert!(r.is_none());
        let e = read_table_file(&dir.path().join("x.yaml")).unwrap_err();
        assert!(matches!(e, StoreError::Io { op: Op::Read, .. }) && e.is_bad_input(), "{e}");
        assert!(Chain(&e).to_string().starts_with("cannot read "), "{e}");
    }

    #[test]
    fn a_failed_save_is_not_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        fs::write(&blocker, "").unwrap();
        let e = save_table(&blocker.join("energy.yaml"), &energy_file(1.0)).unwrap_err();
        assert!(matches!(e, StoreError::Io { op: Op::CreateFolder, .. }) && !e.is_bad_input(), "{e}");
    }

    #[test]
    fn config_errors_name_file_and_key() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("energy.yaml");
        let cases = [
            ("energy:\n  learning:\n    learning_rate: -0.1\n", "energy.learning.learning_rate"),
            ("energy:\n  learning:\n    discount: 1.5\n", "energy.learning.discount"),
            ("energy:\n  learning:\n    episodes: many\n", "energy.learning.episodes"),
            ("energy:\n  learning:\n    learnin_rate: 0.1\n", "learnin_rate"),
            (
                "energy:\n  voltage_map:\n    level_min_voltage: [4.2, 4.4, 4.3, 4.8, 5.0, 5.2]\n",
                "level_min_voltage[2]",
            ),
        ];
        for (text, key) in cases {
            fs::write(&p, text).unwrap();
            let e = load_config::<EnergyFile>(&p).unwrap_err();
            assert!(e.is_bad_input());
            let e = Chain(&e).to_string();
            assert!(e.contains("energy.yaml: key `energy.") && e.contains(key), "{text:?} gave {e}");
        }
    }

    #[test]
    fn person_tables_are_listed() {
        let dir = tempfile::tempdir().unwrap();
        for n in ["engagement_bob.yaml", "engagement_alice.yaml", "energy.yaml", ".engagement_x.yaml.tmp"] {
            fs::write(dir.path().join(n), "").unwrap();
        }
        assert_eq!(person_tables(dir.path()).unwrap(), vec!["alice", "bob"]);
    }
}
