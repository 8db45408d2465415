//! Grep-level checks of the pure crates' sources: no `rosrust`, and files written (and read) only where
//! ARCHITECTURE.md says.
//!
//! Comment lines (`//`, `///`, `//!`; `#` in a manifest) are passed over, so a doc comment may name
//! rosrust or `std::fs` freely. Test code may use files: the write and read checks look at a crate's
//! library and binary sources (`src/`, `build.rs`) without their inline `#[cfg(test)]` modules and
//! without the files that are test modules of their own (`#[cfg(test)] mod tests;`).

use std::path::{Path, PathBuf};

/// `std::fs` (and `File`) calls that write, create, move or delete files.
pub const WRITES: &[&str] = &[
    "fs::write(",
    "fs::create_dir",
    "fs::rename(",
    "fs::remove_",
    "fs::copy(",
    "fs::hard_link(",
    "fs::soft_link(",
    "fs::set_permissions(",
    "File::create",
    "OpenOptions",
    "unix::fs::symlink",
];

/// `std::fs` (and `File`) calls that read files or folders.
pub const READS: &[&str] = &["fs::read", "File::open(", "fs::read_dir("];

/// A place in a file: `path:line: the line`.
pub type Hit = String;

/// The lines of `text` that are code (not comments), numbered from 1.
fn code_lines<'a>(text: &'a str, comment: &'a str) -> impl Iterator<Item = (usize, &'a str)> + 'a {
    text.lines().enumerate().filter(move |(_, l)| !l.trim_start().starts_with(comment)).map(|(i, l)| (i + 1, l))
}

/// The code lines of `text` that contain one of `needles`, as `label:line: text`.
pub fn find(label: &str, text: &str, comment: &str, needles: &[&str]) -> Vec<Hit> {
    code_lines(text, comment)
        .filter(|(_, l)| needles.iter().any(|n| l.contains(n)))
        .map(|(n, l)| format!("{label}:{n}: {}", l.trim()))
        .collect()
}

/// `text` with its top-level inline `#[cfg(test)]` modules blanked (lines kept, so numbers stay).
pub fn without_test_modules(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::with_capacity(lines.len());
    let mut skip_to: Option<usize> = None;
    for (i, l) in lines.iter().enumerate() {
        if skip_to.is_none() && l.trim_end() == "#[cfg(test)]" {
            let mut j = i + 1;
            while j < lines.len() && lines[j].starts_with("#[") {
                j += 1;
            }
            let head = lines.get(j).map(|h| h.trim_end()).unwrap_or("");
            if head.contains("mod ") && head.ends_with('{') {
                skip_to = (j + 1..lines.len()).find(|&k| lines[k].trim_end() == "}");
            }
        }
        match skip_to {
            Some(end) => {
                out.push("");
                if i >= end {
                    skip_to = None;
                }
            }
            None => out.push(l),
        }
    }
    out.join("\n")
}

/// The files that `file` declares as `#[cfg(test)] mod name;` (test modules in files of their own).
pub fn test_module_files(file: &Path, text: &str) -> Vec<PathBuf> {
    let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let parent = file.parent().unwrap_or(Path::new(""));
    let children = if matches!(stem, "lib" | "main" | "mod") { parent.to_path_buf() } else { parent.join(stem) };
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if l.trim() != "#[cfg(test)]" {
            continue;
        }
        let Some(next) = lines[i + 1..].iter().find(|n| !n.trim_start().starts_with("#[")) else { continue };
        let decl = next.trim().trim_start_matches("pub ").trim_start_matches("pub(crate) ");
        if let Some(name) = decl.strip_prefix("mod ").and_then(|r| r.strip_suffix(';')) {
            out.push(children.join(format!("{name}.rs")));
            out.push(children.join(name).join("mod.rs"));
        }
    }
    out
}

/// A crate's shipped Rust code: `(path, text without inline test modules)` for `src/**.rs` and
/// `build.rs`, less the files that are test modules.
pub fn shipped_sources(crate_dir: &Path) -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    crate::sizes::walk(&crate_dir.join("src"), &mut files);
    files.push(crate_dir.join("build.rs"));
    let texts: Vec<(PathBuf, String)> = files
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .filter_map(|p| std::fs::read_to_string(&p).ok().map(|t| (p, t)))
        .collect();
    let tests: Vec<PathBuf> = texts.iter().flat_map(|(p, t)| test_module_files(p, t)).collect();
    texts.into_iter().filter(|(p, _)| !tests.contains(p)).map(|(p, t)| (p, without_test_modules(&t))).collect()
}

/// `manifest` with everything but its dependency tables blanked (lines kept, so numbers stay):
/// `[dependencies]`, `[dev-dependencies]`, `[build-dependencies]`, `[target.'...'.dependencies]`.
/// A description or a comment may name a crate; a dependency is what counts.
pub fn dependency_tables(manifest: &str) -> String {
    let mut in_deps = false;
    let mut out = Vec::new();
    for l in manifest.lines() {
        let t = l.trim();
        if t.starts_with('[') {
            let header = t.trim_start_matches('[').split(']').next().unwrap_or("");
            in_deps = header.split('.').any(|part| part.ends_with("dependencies"));
            out.push(l);
        } else {
            out.push(if in_deps { l } else { "" });
        }
    }
    out.join("\n")
}

/// Every place a crate's files (its Rust files: sources, tests, examples, benches; its manifest's
/// dependency tables) name rosrust.
pub fn rosrust_mentions(root: &Path, crate_dir: &Path) -> Vec<Hit> {
    let mut files = Vec::new();
    crate::sizes::walk(crate_dir, &mut files);
    files.sort();
    let mut hits = Vec::new();
    for p in files {
        let comment = match p.extension().and_then(|e| e.to_str()) {
            Some("rs") => "//",
            Some("toml") => "#",
            _ => continue,
        };
        if let Ok(text) = std::fs::read_to_string(&p) {
            let text = if comment == "#" { dependency_tables(&text) } else { text };
            hits.extend(find(&crate::rel(root, &p), &text, comment, &["rosrust"]));
        }
    }
    hits
}

/// Every place a crate's shipped code calls one of `calls`.
pub fn file_calls(root: &Path, crate_dir: &Path, calls: &[&str]) -> Vec<Hit> {
    let mut sources = shipped_sources(crate_dir);
    sources.sort();
    sources.iter().flat_map(|(p, t)| find(&crate::rel(root, p), t, "//", calls)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_are_passed_over_and_code_is_found_with_its_line() {
        let text = "//! rosrust's rate sleeps on ROS time\n/// rosrust\nuse rosrust::Publisher;\n";
        assert_eq!(find("a.rs", text, "//", &["rosrust"]), vec!["a.rs:3: use rosrust::Publisher;".to_string()]);
        let manifest =
            "[package]\ndescription = \"no rosrust\"\n# no rosrust here\n[dependencies]\nrosrust = \"0.9\"\n\
            [features]\nros = [\"rosrust\"]\n[target.'cfg(unix)'.dev-dependencies]\nrosrust_msg = \"0.1\"\n";
        assert_eq!(
            find("Cargo.toml", &dependency_tables(manifest), "#", &["rosrust"]),
            vec!["Cargo.toml:5: rosrust = \"0.9\"".to_string(), "Cargo.toml:9: rosrust_msg = \"0.1\"".to_string()]
        );
    }

    #[test]
    fn writes_in_test_modules_do_not_count_and_those_outside_do() {
        let text = "fn save() { std::fs::write(p, b).unwrap(); }\n#[cfg(test)]\nmod tests {\n    fn t() { std::fs::write(p, b); }\n}\nfn after() { let f = File::create(p); }\n";
        let code = without_test_modules(text);
        let hits = find("a.rs", &code, "//", WRITES);
        assert_eq!(
            hits,
            vec![
                "a.rs:1: fn save() { std::fs::write(p, b).unwrap(); }",
                "a.rs:6: fn after() { let f = File::create(p); }"
            ]
        );
        assert!(find("a.rs", "let t = fs::read_to_string(p)?;\n", "//", WRITES).is_empty());
        assert_eq!(find("a.rs", "let t = fs::read_to_string(p)?;\n", "//", READS).len(), 1);
    }

    #[test]
    fn test_module_files_are_found_next_to_their_parent() {
        let text = "mod config;\n#[cfg(test)]\nmod tests;\n#[cfg(test)]\n#[allow(dead_code)]\npub mod stale_tests;\n";
        let got = test_module_files(Path::new("src/energy/mod.rs"), text);
        assert_eq!(got[0], Path::new("src/energy/tests.rs"));
        assert_eq!(got[2], Path::new("src/energy/stale_tests.rs"));
        assert_eq!(test_module_files(Path::new("src/engagement.rs"), text)[0], Path::new("src/engagement/tests.rs"));
        assert!(test_module_files(Path::new("src/lib.rs"), "#[cfg(test)]\nfn helper() {}\n").is_empty());
    }

    #[test]
    fn a_crates_shipped_sources_leave_its_test_files_out() {
        let dir = std::env::temp_dir().join(format!("miro_tidy_source_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("src/bin")).unwrap();
        std::fs::create_dir_all(dir.join("tests")).unwrap();
        std::fs::write(dir.join("src/lib.rs"), "mod store;\n#[cfg(test)]\nmod tests;\n").unwrap();
        std::fs::write(dir.join("src/tests.rs"), "fn t() { std::fs::write(p, b); }\n").unwrap();
        std::fs::write(dir.join("src/store.rs"), "// fs::write(\nfn s() { std::fs::rename(a, b); }\n").unwrap();
        std::fs::write(dir.join("src/bin/tool.rs"), "fn main() { std::fs::remove_file(p); }\n").unwrap();
        std::fs::write(dir.join("tests/it.rs"), "fn t() { std::fs::write(p, b); }\n").unwrap();
        let hits = file_calls(&dir, &dir, WRITES);
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(
            hits,
            vec![
                "src/bin/tool.rs:1: fn main() { std::fs::remove_file(p); }",
                "src/store.rs:2: fn s() { std::fs::rename(a, b); }"
            ]
        );
    }
}
