//! File sizes: no source file over [`LIMIT`] lines before its `#[cfg(test)]` module.
//!
//! What counts: every `.rs` file below `crates/` (not in hidden folders, `target` or another cargo
//! target folder, links not followed) and every `.py` and `.sh` file in `scripts/` and `tests/`
//! (those folders themselves, where the repository keeps its scripts). A Rust file counts all its
//! lines (blank and comment lines too) except those of its inline `#[cfg(test)] mod ... { ... }`
//! modules; a test module in a file of its own (`#[cfg(test)] mod tests;`) is a file that counts whole,
//! as do integration tests, examples and benches. Python and shell files count whole.

use std::path::{Path, PathBuf};

/// The most lines a source file may have before its unit tests.
pub const LIMIT: usize = 450;

/// The lines of a Rust file outside its top-level inline `#[cfg(test)]` modules (as rustfmt lays them
/// out: the attribute at the start of a line, then maybe more attributes, then `mod name {`, closed by
/// a `}` at the start of a line).
pub fn rust_lines(text: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let mut counted = 0;
    let mut i = 0;
    while i < lines.len() {
        if let Some(end) = inline_test_module(&lines, i) {
            i = end + 1;
        } else {
            counted += 1;
            i += 1;
        }
    }
    counted
}

/// Where the inline test module that starts at line `i` ends (its closing line), if one starts there.
fn inline_test_module(lines: &[&str], i: usize) -> Option<usize> {
    if lines[i].trim_end() != "#[cfg(test)]" {
        return None;
    }
    let mut j = i + 1;
    while j < lines.len() && lines[j].starts_with("#[") {
        j += 1;
    }
    let head = lines.get(j)?.trim_end();
    let is_mod = head.starts_with("mod ") || head.starts_with("pub mod ") || head.starts_with("pub(crate) mod ");
    if is_mod && head.ends_with("{}") {
        return Some(j);
    }
    if !is_mod || !head.ends_with('{') {
        return None;
    }
    (j + 1..lines.len()).find(|&k| lines[k].trim_end() == "}")
}

/// The lines of a source file that count against [`LIMIT`], or `None` if the file is not source.
pub fn counted_lines(path: &Path, text: &str) -> Option<usize> {
    match path.extension()?.to_str()? {
        "rs" => Some(rust_lines(text)),
        "py" | "sh" => Some(text.lines().count()),
        _ => None,
    }
}

/// Every file below `root` that the size rule applies to, sorted: `crates/**/*.rs`, `scripts/*.py`,
/// `scripts/*.sh`, `tests/*.py`, `tests/*.sh`.
pub fn source_files(root: &Path) -> Vec<PathBuf> {
    let ext = |p: &Path| p.extension().and_then(|e| e.to_str()).map(str::to_owned);
    let mut out = Vec::new();
    walk(&root.join("crates"), &mut out);
    out.retain(|p| ext(p).as_deref() == Some("rs"));
    for dir in ["scripts", "tests"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else { continue };
        out.extend(
            entries
                .filter_map(|e| e.ok())
                .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
                .map(|e| e.path())
                .filter(|p| matches!(ext(p).as_deref(), Some("py" | "sh"))),
        );
    }
    out.sort();
    out
}

/// Files below `dir` (regular files only; hidden folders, `target` and cargo target folders skipped).
pub fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    if dir.join("CACHEDIR.TAG").exists() {
        return; // a cargo target folder under another name (CARGO_TARGET_DIR inside the tree)
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.filter_map(|e| e.ok()) {
        let name = e.file_name();
        let name = name.to_string_lossy();
        let Ok(kind) = e.file_type() else { continue };
        if kind.is_dir() {
            if !name.starts_with('.') && name != "target" {
                walk(&e.path(), out);
            }
        } else if kind.is_file() {
            out.push(e.path());
        }
    }
}

/// The files over `limit`, with their counts, largest first.
pub fn offenders(root: &Path, limit: usize) -> Vec<(PathBuf, usize)> {
    let mut over: Vec<(PathBuf, usize)> = source_files(root)
        .into_iter()
        .filter_map(|p| {
            let text = std::fs::read_to_string(&p).ok()?;
            let n = counted_lines(&p, &text)?;
            (n > limit).then_some((p, n))
        })
        .collect();
    over.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    over
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(n: usize, what: &str) -> String {
        (0..n).map(|i| format!("{what} {i}\n")).collect()
    }

    #[test]
    fn an_inline_test_module_does_not_count() {
        let text = format!("{}#[cfg(test)]\nmod tests {{\n{}}}\n", lines(10, "// code"), lines(500, "    // test"));
        assert_eq!(rust_lines(&text), 10);
    }

    #[test]
    fn attributes_after_cfg_test_and_pub_mod_are_still_the_test_module() {
        let text = format!(
            "fn a() {{}}\n#[cfg(test)]\n#[allow(clippy::all)]\npub(crate) mod t {{\n{}}}\n",
            lines(20, "    x")
        );
        assert_eq!(rust_lines(&text), 1);
    }

    #[test]
    fn code_after_the_test_module_counts() {
        let text =
            format!("fn a() {{}}\n#[cfg(test)]\nmod tests {{\n{}}}\nfn b() {{}}\nfn c() {{}}\n", lines(5, "    x"));
        assert_eq!(rust_lines(&text), 3);
    }

    #[test]
    fn a_test_module_in_its_own_file_or_a_cfg_test_item_is_not_an_inline_module() {
        let text = "fn a() {}\n#[cfg(test)]\nmod tests;\nfn b() {}\n#[cfg(test)]\nfn helper() {}\n";
        assert_eq!(rust_lines(text), 6);
        // An attribute indented inside an impl is not the file's test module either.
        let text = "impl A {\n    #[cfg(test)]\n    mod x {\n    }\n}\n";
        assert_eq!(rust_lines(text), 5);
    }

    #[test]
    fn python_and_shell_count_whole_and_other_files_not_at_all() {
        let text = lines(7, "#[cfg(test)]");
        assert_eq!(counted_lines(Path::new("a.py"), &text), Some(7));
        assert_eq!(counted_lines(Path::new("scripts/a.sh"), &text), Some(7));
        assert_eq!(counted_lines(Path::new("a.md"), &text), None);
        assert_eq!(counted_lines(Path::new("Makefile"), &text), None);
    }

    #[test]
    fn offenders_are_named_with_their_counts_and_target_folders_are_skipped() {
        let dir = std::env::temp_dir().join(format!("miro_tidy_sizes_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let dirs =
            ["crates/a/src", "crates/a/target/debug", "crates/built/x", "crates/.hidden", "scripts/sub", "tests"];
        for d in dirs.iter().chain(&["target/debug", "docker", ".git"]) {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        std::fs::write(dir.join("crates/built/CACHEDIR.TAG"), "").unwrap();
        let big = [("crates/a/src/big.rs", 12), ("scripts/big.sh", 11), ("tests/big_check.py", 13)];
        for (f, n) in big {
            std::fs::write(dir.join(f), lines(n, "x")).unwrap();
        }
        std::fs::write(dir.join("crates/a/src/small.rs"), lines(10, "x")).unwrap();
        // Not counted: other kinds of file, files in a target folder, hidden or below scripts/ and
        // tests/ themselves, and files outside crates/, scripts/ and tests/.
        for f in [
            "crates/a/src/big.py",
            "crates/a/target/debug/gen.rs",
            "crates/built/x/gen.rs",
            "crates/.hidden/x.rs",
            "scripts/sub/deep.sh",
            "scripts/big.txt",
            "tests/big.test",
            "target/debug/gen.rs",
            "docker/entry.sh",
            ".git/hook.sh",
            "top.rs",
        ] {
            std::fs::write(dir.join(f), lines(99, "x")).unwrap();
        }
        let found = offenders(&dir, 10);
        let _ = std::fs::remove_dir_all(&dir);
        let found: Vec<(String, usize)> = found.iter().map(|(p, n)| (crate::rel(&dir, p), *n)).collect();
        let want: Vec<(String, usize)> =
            [("tests/big_check.py", 13), ("crates/a/src/big.rs", 12), ("scripts/big.sh", 11)]
                .iter()
                .map(|(f, n)| (f.to_string(), *n))
                .collect();
        assert_eq!(found, want);
    }
}
