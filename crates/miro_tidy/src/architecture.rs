//! ARCHITECTURE.md against the tree: its code map names every crate in `crates/`, and every crate it
//! gives a section of its own (`### \`crates/<name>\``) exists.

/// The code map: from its `## Code map` heading to the next `## ` heading.
pub fn code_map(doc: &str) -> Option<&str> {
    let start = doc.find("\n## Code map")? + 1;
    let rest = &doc[start + 3..];
    let end = rest.find("\n## ").map(|i| start + 3 + i).unwrap_or(doc.len());
    Some(&doc[start..end])
}

/// The crates in `crates` that the code map does not mention as `crates/<name>`.
pub fn unmentioned<'a>(map: &str, crates: &'a [String]) -> Vec<&'a str> {
    crates
        .iter()
        .filter(|c| {
            let needle = format!("crates/{c}");
            // `crates/miro_e` must not count as a mention because `crates/miro_e_extra` is there.
            !map.match_indices(&needle).any(|(i, _)| {
                map[i + needle.len()..].chars().next().is_none_or(|ch| !(ch.is_alphanumeric() || ch == '_'))
            })
        })
        .map(String::as_str)
        .collect()
}

/// The crates the code map gives a section (`### \`crates/<name>\``) that are not in `crates`.
pub fn stale_sections(map: &str, crates: &[String]) -> Vec<String> {
    map.lines()
        .filter_map(|l| l.strip_prefix("### `crates/"))
        .filter_map(|l| l.split('`').next())
        .map(|n| n.trim_end_matches('/').to_string())
        .filter(|n| !crates.contains(n))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# Architecture\n\n## Bird's-eye view\ncrates/miro_gone\n\n## Code map\n\n\
        ### `crates/miro_rl_core` (the core)\ntext\n### `crates/miro_old` (gone)\n\
        and `crates/miro_e_extra` too\n\n## Architecture invariants\ncrates/miro_late\n";

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_code_map_is_its_section_only() {
        let map = code_map(DOC).unwrap();
        assert!(map.starts_with("## Code map") && map.contains("miro_e_extra"));
        assert!(!map.contains("miro_late") && !map.contains("miro_gone"));
        assert!(code_map("# no map\n## Other\n").is_none());
    }

    #[test]
    fn a_crate_the_map_does_not_name_is_listed_and_a_prefix_is_no_mention() {
        let map = code_map(DOC).unwrap();
        let crates = names(&["miro_rl_core", "miro_e", "miro_e_extra", "miro_late"]);
        assert_eq!(unmentioned(map, &crates), vec!["miro_e", "miro_late"]);
    }

    #[test]
    fn a_section_for_a_crate_that_is_gone_is_listed() {
        let map = code_map(DOC).unwrap();
        assert_eq!(stale_sections(map, &names(&["miro_rl_core"])), vec!["miro_old".to_string()]);
    }
}
