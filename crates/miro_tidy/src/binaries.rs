//! Binary sizes: the release node binaries and `miro-rl` stay within a budget each.
//!
//! The budgets are about 30 % above what each binary measured when they were set (the measurement is
//! written next to each): room for ordinary growth and for the house work under way, but a new heavy
//! dependency, a second copy of a model or debug info left in a release build shows. When a budget
//! is passed for a good reason, measure again (`bash scripts/build.sh`, then `ls -l` of
//! `$CARGO_TARGET_DIR/release`, by default `target/release`) and raise it here with the reason in the
//! commit.

use std::path::{Path, PathBuf};

/// A binary's budget, in bytes.
pub struct Budget {
    pub name: &'static str,
    pub bytes: u64,
}

/// Measured on 2026-12-22 (main at 16c59cc, `scripts/build.sh`'s release build: thin LTO, 4 codegen
/// units, x86_64 Linux, not stripped); each budget is that plus about 30 %, rounded up to 0.1 MB.
pub const BUDGETS: &[Budget] = &[
    Budget { name: "battery_learner", bytes: 8_800_000 },    // 6_751_112
    Budget { name: "engagement_learner", bytes: 8_900_000 }, // 6_837_064
    Budget { name: "miro_bridge", bytes: 8_700_000 },        // 6_667_584
    Budget { name: "mock_miro", bytes: 9_100_000 },          // 6_925_416
    Budget { name: "mock_cameras", bytes: 10_900_000 },      // 8_361_592
    Budget { name: "hearing", bytes: 9_600_000 },            // 7_360_208
    Budget { name: "vision", bytes: 12_000_000 },            // 9_229_416
    Budget { name: "miro-rl", bytes: 11_800_000 },           // 9_009_360
];

/// The cargo target folders the release binaries may be in: `$CARGO_TARGET_DIR`, the target folder
/// this test was built in, and the repository's `target/`, in that order, without repeats.
pub fn target_dirs(root: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("CARGO_TARGET_DIR") {
        let d = PathBuf::from(d);
        dirs.push(if d.is_absolute() { d } else { root.join(d) });
    }
    // <target>/<profile>/deps/<test binary>
    if let Some(t) = std::env::current_exe().ok().and_then(|e| Some(e.parent()?.parent()?.parent()?.to_path_buf())) {
        dirs.push(t);
    }
    dirs.push(root.join("target"));
    let mut seen = Vec::new();
    dirs.retain(|d| {
        let key = d.canonicalize().unwrap_or_else(|_| d.clone());
        let new = !seen.contains(&key);
        seen.push(key);
        new
    });
    dirs
}

/// The first `<target>/release` that holds at least one of the budgeted binaries.
pub fn find_release_dir(targets: &[PathBuf], budgets: &[Budget]) -> Option<PathBuf> {
    targets.iter().map(|t| t.join("release")).find(|r| budgets.iter().any(|b| r.join(b.name).is_file()))
}

/// What a release folder holds against the budgets.
#[derive(Debug, Default, PartialEq)]
pub struct Sizes {
    /// `name: size (budget)` of every binary found, for the log.
    pub measured: Vec<String>,
    /// The binaries over budget, with size and budget.
    pub over: Vec<String>,
    /// The binaries not there.
    pub missing: Vec<&'static str>,
}

/// Measures the binaries in `release` against `budgets`.
pub fn measure(release: &Path, budgets: &[Budget]) -> Sizes {
    let mut s = Sizes::default();
    for b in budgets {
        match std::fs::metadata(release.join(b.name)) {
            Ok(m) if m.is_file() => {
                let pct = 100.0 * m.len() as f64 / b.bytes.max(1) as f64;
                let line = format!("{}: {} bytes, {pct:.0} % of its budget of {} bytes", b.name, m.len(), b.bytes);
                if m.len() > b.bytes {
                    s.over.push(line.clone());
                }
                s.measured.push(line);
            }
            _ => s.missing.push(b.name),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_binary_over_its_budget_is_named_and_a_missing_one_listed() {
        let dir = std::env::temp_dir().join(format!("miro_tidy_bins_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("release")).unwrap();
        std::fs::write(dir.join("release/small"), vec![0u8; 1000]).unwrap();
        std::fs::write(dir.join("release/big"), vec![0u8; 3000]).unwrap();
        let budgets = [
            Budget { name: "small", bytes: 1000 },
            Budget { name: "big", bytes: 2999 },
            Budget { name: "absent", bytes: 10 },
        ];
        let found = find_release_dir(&[dir.join("nothing"), dir.clone()], &budgets);
        let s = measure(&dir.join("release"), &budgets);
        let none = find_release_dir(&[dir.join("nothing")], &budgets);
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(found, Some(dir.join("release")));
        assert_eq!(none, None);
        assert_eq!(s.measured.len(), 2);
        assert_eq!(s.over, vec!["big: 3000 bytes, 100 % of its budget of 2999 bytes".to_string()]);
        assert_eq!(s.missing, vec!["absent"]);
    }

    #[test]
    fn every_budget_is_set_and_names_are_unique() {
        for b in BUDGETS {
            assert!(b.bytes > 1_000_000, "{}: a budget of {} bytes is not a measured one", b.name, b.bytes);
            assert_eq!(BUDGETS.iter().filter(|o| o.name == b.name).count(), 1, "{} twice", b.name);
        }
    }
}
