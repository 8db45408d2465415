//! The tidy test: ARCHITECTURE.md's machine-checkable rules, over the repository.
//! Part of plain `cargo test --workspace` (and so of `scripts/test.sh` and CI).
//!
//! There is no allowlist: a file over the limit is split by concern, a crate that needs ROS is wiring
//! for `miro_rl_nodes`, a budget passed for a good reason is raised in `src/binaries.rs` with the new
//! measurement.

use std::process::Command;

use miro_tidy::{architecture, binaries, crate_names, deps, rel, repo_root, sizes, source};

/// The crates that must stay ROS-free (ARCHITECTURE.md); any other crate but `miro_rl_nodes` is
/// checked too. Named here so that a rename cannot make the check pass by finding nothing.
const PURE: &[&str] = &[
    "miro_rl_core",
    "miro_e",
    "miro_vision",
    "miro_hearing",
    "miro_rl_store",
    "miro_rl_cli",
    "miro_face_dlib",
    "miro_testkit",
    "miro_tidy",
];

/// The crates that may write files (ARCHITECTURE.md: only `miro_rl_store` writes the suite's files).
const WRITERS: &[&str] = &["miro_rl_store"];

/// The crates that may read files: the store, and `miro_face_dlib` (dlib takes its model files by
/// path). The CLI's WAV read goes through `hound`, not `std::fs`, so it needs no exception here.
const READERS: &[&str] = &["miro_rl_store", "miro_face_dlib"];

/// This crate reads the whole tree and names what it looks for: it is left out of the source greps
/// (not of the dependency check).
const CHECKER: &str = "miro_tidy";

fn pure_crates() -> Vec<String> {
    let root = repo_root();
    let all = crate_names(&root);
    for p in PURE {
        assert!(all.iter().any(|c| c == p), "crates/{p} is not there: update PURE in {}", file!());
    }
    all.into_iter().filter(|c| !deps::ROS_CRATES.contains(&c.as_str())).collect()
}

#[test]
fn no_source_file_is_over_450_lines_before_its_tests() {
    let root = repo_root();
    let files = sizes::source_files(&root);
    assert!(files.len() > 100, "only {} source files found below {}: is the root right?", files.len(), root.display());
    let over = sizes::offenders(&root, sizes::LIMIT);
    let list: Vec<String> = over.iter().map(|(p, n)| format!("  {}: {n} lines", rel(&root, p))).collect();
    assert!(
        over.is_empty(),
        "{} source files have more than {} lines before their #[cfg(test)] module (ARCHITECTURE.md: split \
         them by concern; a test module of its own file counts whole):\n{}",
        over.len(),
        sizes::LIMIT,
        list.join("\n")
    );
}

#[test]
fn no_crate_but_the_nodes_has_a_ros_crate_in_its_dependency_tree() {
    let root = repo_root();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| env!("CARGO").to_string());
    // The tree as this machine builds it (what the nodes run on): packages for other platforms need
    // not be fetched.
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let host = Command::new(&rustc).arg("-vV").output().ok().and_then(|o| {
        String::from_utf8_lossy(&o.stdout).lines().find_map(|l| l.strip_prefix("host: ").map(str::to_string))
    });
    let mut cmd = Command::new(&cargo);
    cmd.args(["metadata", "--format-version", "1", "--locked", "--manifest-path"]).arg(root.join("Cargo.toml"));
    if let Some(host) = &host {
        cmd.args(["--filter-platform", host]);
    }
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cargo} metadata: {e}"));
    assert!(out.status.success(), "cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON");
    let graph = deps::Graph::from_metadata(&meta).unwrap();
    let members = graph.member_names();
    for c in pure_crates() {
        assert!(members.contains(&c), "crates/{c} is not a workspace member: the check would not see it");
    }
    let all = graph.ros_in_pure_crates(&[]);
    for c in deps::ROS_CRATES {
        // The walk must find what is there: the nodes crate does reach rosrust.
        assert!(
            all.iter().any(|chain| chain.starts_with(&format!("{c} -> "))),
            "no ROS crate found in {c}'s tree: {all:?}"
        );
    }
    let found = graph.ros_in_pure_crates(deps::ROS_CRATES);
    assert!(
        found.is_empty(),
        "only {:?} may depend on ROS crates (ARCHITECTURE.md); these reach one:\n  {}",
        deps::ROS_CRATES,
        found.join("\n  ")
    );
}

#[test]
fn pure_crates_never_name_rosrust() {
    let root = repo_root();
    let hits: Vec<String> = pure_crates()
        .iter()
        .filter(|c| *c != CHECKER)
        .flat_map(|c| source::rosrust_mentions(&root, &root.join("crates").join(c)))
        .collect();
    assert!(hits.is_empty(), "rosrust named outside miro_rl_nodes (comments are fine):\n  {}", hits.join("\n  "));
}

/// Where the pure crates but `allowed` (and this checker) call one of `calls` in shipped code.
fn file_calls_outside(allowed: &[&str], calls: &[&str]) -> Vec<String> {
    let root = repo_root();
    pure_crates()
        .iter()
        .filter(|c| !allowed.contains(&c.as_str()) && *c != CHECKER)
        .flat_map(|c| source::file_calls(&root, &root.join("crates").join(c), calls))
        .collect()
}

#[test]
fn only_the_store_writes_files() {
    let hits = file_calls_outside(WRITERS, source::WRITES);
    assert!(
        hits.is_empty(),
        "files written outside {WRITERS:?} (ARCHITECTURE.md: every write goes through miro_rl_store, atomic):\n  {}",
        hits.join("\n  ")
    );
}

#[test]
fn only_the_store_and_dlib_read_files() {
    let hits = file_calls_outside(READERS, source::READS);
    assert!(
        hits.is_empty(),
        "files read outside {READERS:?} (ARCHITECTURE.md: configs, tables, galleries and photos are read \
         through miro_rl_store, with errors naming the file):\n  {}",
        hits.join("\n  ")
    );
}

#[test]
fn release_binaries_stay_within_their_budgets() {
    let root = repo_root();
    let required = std::env::var("MIRO_RL_REQUIRE_BINARIES").is_ok_and(|v| v == "1");
    let targets = binaries::target_dirs(&root);
    let places: Vec<String> = targets.iter().map(|t| t.join("release").display().to_string()).collect();
    let Some(release) = binaries::find_release_dir(&targets, binaries::BUDGETS) else {
        assert!(
            !required,
            "MIRO_RL_REQUIRE_BINARIES=1 but no release binary in {}: run `bash scripts/build.sh` first",
            places.join(", ")
        );
        eprintln!(
            "tidy: binary sizes SKIPPED, no release build in {} (run `bash scripts/build.sh`; \
             MIRO_RL_REQUIRE_BINARIES=1 makes this a failure)",
            places.join(", ")
        );
        return;
    };
    let sizes = binaries::measure(&release, binaries::BUDGETS);
    eprintln!("tidy: binary sizes in {}:\n  {}", release.display(), sizes.measured.join("\n  "));
    if !sizes.missing.is_empty() {
        assert!(!required, "MIRO_RL_REQUIRE_BINARIES=1 but {} lacks {:?}", release.display(), sizes.missing);
        eprintln!("tidy: not built, not checked: {:?}", sizes.missing);
    }
    assert!(
        sizes.over.is_empty(),
        "release binaries over their budget (crates/miro_tidy/src/binaries.rs says how to raise one):\n  {}",
        sizes.over.join("\n  ")
    );
}

#[test]
fn the_architecture_code_map_names_every_crate() {
    let root = repo_root();
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md is there");
    let map = architecture::code_map(&doc).expect("ARCHITECTURE.md has a `## Code map` section");
    let crates = crate_names(&root);
    let missing = architecture::unmentioned(map, &crates);
    assert!(missing.is_empty(), "ARCHITECTURE.md's code map does not mention crates/{}", missing.join(", crates/"));
    let stale = architecture::stale_sections(map, &crates);
    assert!(stale.is_empty(), "ARCHITECTURE.md's code map has sections for crates not in crates/: {stale:?}");
}
