//! A table survives `kill -9` in the middle of saving: a child process saves in a tight loop and
//! is SIGKILLed at varied moments; every time, the table on disk loads and is one of the saves.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use miro_rl_core::energy;
use miro_rl_core::table_file::{TableFile, TableKind};
use miro_rl_core::QTable;
use miro_rl_store::{load_table, save_table};

const ENV: &str = "MIRO_RL_KILL9_TARGET";

fn file(generation: u64) -> TableFile {
    let mut q = QTable::new(14, 2);
    for s in 0..14 {
        q.set(s, 0, generation as f64);
        q.set(s, 1, -(generation as f64));
    }
    let mut f = TableFile::new(TableKind::Energy, energy::state_labels(), energy::action_labels(), vec![], &q);
    f.episodes = generation;
    f
}

/// Not a test of its own: the child process the real test kills.
#[test]
#[ignore]
fn child_saves_forever() {
    let Ok(target) = std::env::var(ENV) else {
        return;
    };
    for generation in 1.. {
        save_table(Path::new(&target), &file(generation)).unwrap();
    }
}

#[test]
fn a_table_survives_kill_9_mid_save() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("energy.yaml");
    save_table(&target, &file(0)).unwrap();
    let mut last_seen = 0;
    for round in 0..20u64 {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args(["--ignored", "--exact", "child_saves_forever", "--test-threads=1"])
            .env(ENV, &target)
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(30 + 7 * round));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let (f, q) = load_table(&target, TableKind::Energy, &energy::state_labels(), &energy::action_labels())
            .unwrap_or_else(|e| panic!("round {round}: {e}"));
        // Whole: every row belongs to the same generation.
        let g = f.episodes as f64;
        assert!(q.rows().all(|r| r == [g, -g]), "round {round}: a mixed table");
        last_seen = f.episodes;
    }
    assert!(last_seen > 0, "the child never saved");
    // A kill mid-save may leave the temporary file; never more than one, and the next save
    // takes it over.
    let others = |dir: &Path| {
        std::fs::read_dir(dir).unwrap().filter(|e| e.as_ref().unwrap().file_name() != "energy.yaml").count()
    };
    assert!(others(dir.path()) <= 1, "temporary files pile up");
    save_table(&target, &file(last_seen + 1)).unwrap();
    assert_eq!(others(dir.path()), 0, "a temporary file outlived a good save");
    println!("20 kills, table always whole; last generation seen {last_seen}");
}
