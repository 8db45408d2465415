//! The tidy test's checkers (a crate of tests only: nothing here ships in a node or the CLI).
//!
//! `tests/tidy.rs` runs them over the repository, as part of plain `cargo test --workspace`:
//! - [`sizes`]: no source file over [`sizes::LIMIT`] lines before its `#[cfg(test)]` module;
//! - [`deps`]: no ROS crate in the dependency tree of any crate but `miro_rl_nodes`;
//! - [`source`]: the pure crates never name `rosrust`, and only `miro_rl_store` writes files (reads: it
//!   and `miro_face_dlib`'s model files);
//! - [`binaries`]: the release binaries stay within their size budgets;
//! - [`architecture`]: ARCHITECTURE.md's code map names every crate in `crates/`.
//!
//! Each checker is a plain function of the repository's text (or of `cargo metadata`'s JSON), tested
//! here on made-up inputs, so each is seen to fail where it must.

pub mod architecture;
pub mod binaries;
pub mod deps;
pub mod sizes;
pub mod source;

use std::path::{Path, PathBuf};

/// The repository's root (this crate is `crates/miro_tidy`).
pub fn repo_root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().and_then(Path::parent).expect("crates/miro_tidy sits two folders below the root").to_path_buf()
}

/// The crate folders in `crates/` (their names: folder name = crate name).
pub fn crate_names(root: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root.join("crates"))
        .expect("crates/ is readable")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("Cargo.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A path relative to the root, with `/`, for messages.
pub fn rel(root: &Path, p: &Path) -> String {
    p.strip_prefix(root).unwrap_or(p).to_string_lossy().replace('\\', "/")
}
