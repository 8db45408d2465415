//! Each node's interface is written once, in `iface::<node>` (its parameter struct's defaults,
//! its topics and services), and this test holds the two other places to it:
//! - `docs/nodes.md`: per node `## <node>`, a `### Parameters` table (`| `~key` | `default` |
//!   meaning |`) and a `### Topics and services` table (`| publishes | `name` | `pkg/Type` |
//!   yes/no | what |`) must list exactly what the code declares, with the same defaults, types
//!   and latching;
//! - `config/*.yaml`: every file a launch file loads into a node parses into that node's
//!   parameter struct, and every value it sets equals the default (so the defaults live in one
//!   place, and a YAML file is a readable copy of them).
//!
//! `MIRO_RL_BLESS=1 cargo test -p miro_rl_nodes --test interface_docs` rewrites the two tables of
//! each node from the code, keeping the meanings already written; a row without a meaning still
//! fails the test until someone writes one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use miro_rl_nodes::common::parse_params;
use miro_rl_nodes::iface::{self, flatten, Dir, NodeDoc};
use serde::de::DeserializeOwned;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Values a config file sets that are not defaults but the deployment's own facts: the
/// participants enrolled for the demo and the tests (`persons`; the code's default is nobody).
const SITE_FACTS: [(&str, &str); 1] = [("engagement.yaml", "engagement/persons")];

/// The nodes, their docs, and the config files their launch files load into `~`.
fn nodes() -> Vec<(NodeDoc, &'static [&'static str])> {
    vec![
        (iface::battery_learner::doc(), &["energy.yaml"]),
        (iface::engagement_learner::doc(), &["engagement.yaml"]),
        (iface::miro_bridge::doc(), &["bridge.yaml", "dock.yaml"]),
        (iface::hearing::doc(), &["hearing.yaml"]),
        (iface::vision::doc(), &["vision.yaml"]),
        (iface::mock_miro::doc(), &["mock.yaml", "dock.yaml"]),
        (iface::mock_cameras::doc(), &["mock_cameras.yaml"]),
    ]
}

fn dir_word(d: Dir) -> &'static str {
    match d {
        Dir::Publishes => "publishes",
        Dir::Subscribes => "subscribes",
        Dir::Serves => "serves",
    }
}

fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(|c| c.trim().to_string()).collect()
}

fn unquote(cell: &str) -> String {
    cell.trim().trim_start_matches('`').trim_end_matches('`').to_string()
}

/// A node's section of nodes.md: the line range of its parameter table's rows and of its
/// topic table's rows (header and rule excluded).
#[derive(Default, Debug)]
struct Section {
    params: Option<(usize, usize)>,
    topics: Option<(usize, usize)>,
}

fn table_after(lines: &[&str], heading: usize, end: usize) -> Option<(usize, usize)> {
    let start = (heading + 1..end).find(|&i| lines[i].trim_start().starts_with('|'))?;
    // header, rule, then rows
    let rows = start + 2;
    let mut stop = rows;
    while stop < end && lines[stop].trim_start().starts_with('|') {
        stop += 1;
    }
    Some((rows, stop))
}

fn sections(lines: &[&str]) -> BTreeMap<String, Section> {
    let heads: Vec<(usize, String)> = lines
        .iter()
        .enumerate()
        .filter_map(|(i, l)| l.strip_prefix("## ").map(|n| (i, n.trim().to_string())))
        .collect();
    let mut out = BTreeMap::new();
    for (k, (start, name)) in heads.iter().enumerate() {
        let end = heads.get(k + 1).map(|h| h.0).unwrap_or(lines.len());
        let mut s = Section::default();
        for i in *start..end {
            match lines[i].trim() {
                "### Parameters" => s.params = table_after(lines, i, end),
                "### Topics and services" => s.topics = table_after(lines, i, end),
                _ => {}
            }
        }
        out.insert(name.clone(), s);
    }
    out
}

fn param_rows(doc: &NodeDoc, meanings: &BTreeMap<String, String>) -> Vec<String> {
    doc.params
        .iter()
        .map(|(k, v)| {
            let key = format!("~{k}");
            let meaning = meanings.get(&key).cloned().unwrap_or_default();
            format!("| `{key}` | `{v}` | {meaning} |")
        })
        .collect()
}

fn topic_rows(doc: &NodeDoc, meanings: &BTreeMap<String, String>) -> Vec<String> {
    doc.topics
        .iter()
        .map(|t| {
            let what = meanings.get(&t.name).cloned().unwrap_or_else(|| t.about.clone());
            let latched = if t.latched { "yes" } else { "no" };
            format!("| {} | `{}` | `{}` | {latched} | {what} |", dir_word(t.dir), t.name, t.ty)
        })
        .collect()
}

/// The meanings written in a table's rows, by their key (first quoted cell).
fn meanings(lines: &[&str], range: Option<(usize, usize)>, key_cell: usize) -> BTreeMap<String, String> {
    let Some((a, b)) = range else { return BTreeMap::new() };
    lines[a..b]
        .iter()
        .map(|l| cells(l))
        .filter(|c| c.len() > key_cell)
        .map(|c| (unquote(&c[key_cell]), c.last().cloned().unwrap_or_default()))
        .collect()
}

#[test]
fn node_reference_matches_the_code() {
    let path = root().join("docs/nodes.md");
    let text = std::fs::read_to_string(&path).expect("docs/nodes.md");
    let lines: Vec<&str> = text.lines().collect();
    let secs = sections(&lines);
    let bless = std::env::var_os("MIRO_RL_BLESS").is_some();
    let mut problems = Vec::new();
    // (start, end, new rows), applied from the bottom up when blessing
    let mut edits: Vec<(usize, usize, Vec<String>)> = Vec::new();
    for (doc, _) in nodes() {
        let Some(sec) = secs.get(doc.node) else {
            problems.push(format!("docs/nodes.md has no `## {}` section", doc.node));
            continue;
        };
        for (what, range, key_cell, rows) in [
            ("Parameters", sec.params, 0, {
                let m = meanings(&lines, sec.params, 0);
                param_rows(&doc, &m)
            }),
            ("Topics and services", sec.topics, 1, {
                let m = meanings(&lines, sec.topics, 1);
                topic_rows(&doc, &m)
            }),
        ] {
            let Some((a, b)) = range else {
                problems.push(format!("{}: no `### {what}` table", doc.node));
                continue;
            };
            let written: Vec<String> = lines[a..b].iter().map(|l| l.trim().to_string()).collect();
            let same_keys = |x: &[String]| -> Vec<Vec<String>> {
                x.iter().map(|l| cells(l)).map(|c| c[..c.len().saturating_sub(1)].to_vec()).collect()
            };
            if same_keys(&written) != same_keys(&rows) {
                let have: Vec<String> = written.iter().map(|l| cells(l)[key_cell].clone()).collect();
                let want: Vec<String> = rows.iter().map(|l| cells(l)[key_cell].clone()).collect();
                let missing: Vec<&String> = want.iter().filter(|w| !have.contains(w)).collect();
                let extra: Vec<&String> = have.iter().filter(|h| !want.contains(h)).collect();
                problems.push(format!(
                    "{}: the {what} table differs from the code (missing {missing:?}, not in the code {extra:?}, \
                     or a default, type, latching or order differs)",
                    doc.node
                ));
                edits.push((a, b, rows.clone()));
            }
            for r in &rows {
                if cells(r).last().is_none_or(|m| m.is_empty()) {
                    problems.push(format!(
                        "{}: {what}: `{}` has no meaning written",
                        doc.node,
                        unquote(&cells(r)[key_cell])
                    ));
                }
            }
        }
    }
    if bless && !edits.is_empty() {
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        edits.sort_by_key(|e| std::cmp::Reverse(e.0));
        for (a, b, rows) in edits {
            out.splice(a..b, rows);
        }
        std::fs::write(&path, out.join("\n") + "\n").expect("write docs/nodes.md");
        eprintln!("blessed docs/nodes.md; run again to check");
    }
    assert!(problems.is_empty(), "docs/nodes.md against iface::<node>::doc():\n  {}", problems.join("\n  "));
}

/// Equal as the node would read them: numbers by value (an `f32` default against its YAML
/// text, `5` against `5.0`), lists item by item.
fn same(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    match (a, b) {
        (serde_json::Value::Array(x), serde_json::Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
        }
        _ => match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => x == y || (x as f32) == (y as f32),
            _ => a == b,
        },
    }
}

fn check_config<P: DeserializeOwned + miro_rl_core::config::Validate + Default>(
    node: &str,
    files: &[&str],
    defaults: &[(String, String)],
    problems: &mut Vec<String>,
) {
    let defaults: BTreeMap<&str, serde_json::Value> =
        defaults.iter().map(|(k, v)| (k.as_str(), serde_json::from_str(v).expect("a default as JSON"))).collect();
    let mut merged = serde_yaml::Mapping::new();
    for f in files {
        let path = root().join("config").join(f);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let value: serde_yaml::Value = serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("config/{f}: {e}"));
        let mut leaves = Vec::new();
        flatten("", &value, &mut leaves);
        for (k, v) in leaves {
            let v: serde_json::Value = serde_json::from_str(&v).expect("a leaf as JSON");
            match defaults.get(k.as_str()) {
                _ if SITE_FACTS.contains(&(*f, k.as_str())) => {}
                None => problems.push(format!("config/{f}: `{k}` is not a param of {node}")),
                Some(d) if !same(d, &v) => problems
                    .push(format!("config/{f}: `{k}` is {v}, but {node}'s default is {d} (write defaults once)")),
                Some(_) => {}
            }
        }
        if let serde_yaml::Value::Mapping(m) = value {
            merged.extend(m);
        }
    }
    if let Err(e) = parse_params::<P>(Some(serde_yaml::Value::Mapping(merged)), &format!("/miro/{node}"), None) {
        problems.push(format!("{node}: config/{files:?} refused: {e}"));
    }
}

#[test]
fn config_files_hold_the_defaults() {
    let mut problems = Vec::new();
    for (doc, files) in nodes() {
        match doc.node {
            "battery_learner" => {
                check_config::<iface::battery_learner::Params>(doc.node, files, &doc.params, &mut problems)
            }
            "engagement_learner" => {
                check_config::<iface::engagement_learner::Params>(doc.node, files, &doc.params, &mut problems)
            }
            "miro_bridge" => check_config::<iface::miro_bridge::Params>(doc.node, files, &doc.params, &mut problems),
            "hearing" => check_config::<iface::hearing::Params>(doc.node, files, &doc.params, &mut problems),
            "vision" => check_config::<iface::vision::Params>(doc.node, files, &doc.params, &mut problems),
            "mock_miro" => check_config::<iface::mock_miro::Params>(doc.node, files, &doc.params, &mut problems),
            "mock_cameras" => check_config::<iface::mock_cameras::Params>(doc.node, files, &doc.params, &mut problems),
            other => panic!("no Params for {other}"),
        }
    }
    assert!(problems.is_empty(), "config/*.yaml against the nodes' defaults:\n  {}", problems.join("\n  "));
}

/// The test is not vacuous: a changed default or an extra key is caught.
#[test]
fn a_config_value_off_its_default_is_caught() {
    let doc = iface::battery_learner::doc();
    let key = "energy/learning/discount"; // set in config/energy.yaml
    let mut problems = Vec::new();
    let mut bad = doc.params.clone();
    for (k, v) in bad.iter_mut() {
        if k.as_str() == key {
            *v = "12345.0".into();
        }
    }
    check_config::<iface::battery_learner::Params>("battery_learner", &["energy.yaml"], &bad, &mut problems);
    assert!(!problems.is_empty(), "a default of 12345 for `{key}` went unnoticed");
}
