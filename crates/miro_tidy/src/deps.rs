//! No ROS in the pure crates: a walk of `cargo metadata`'s resolve graph.
//!
//! A ROS crate is one of [`ROS_SEEDS`] (rosrust and its own message and code-generation crates) or
//! any package that depends on one of them (so a tree without a seed has none). A workspace crate's tree is what `cargo test -p` of it
//! builds: its normal, build and dev dependencies, then theirs, normal and build only (a
//! dependency's dev-dependencies are never built).

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use serde_json::Value;

/// The crates that are ROS by themselves.
pub const ROS_SEEDS: &[&str] = &["rosrust", "rosrust_msg", "rosrust_codegen", "ros_message"];

/// The one workspace crate that talks ROS (ARCHITECTURE.md: "Only `miro_rl_nodes` talks ROS").
pub const ROS_CRATES: &[&str] = &["miro_rl_nodes"];

/// The resolve graph: package names and dependency edges by package id.
#[derive(Debug)]
pub struct Graph {
    names: BTreeMap<String, String>,
    /// (dependency id, whether the edge is a normal or build dependency, whether it is a dev one)
    deps: BTreeMap<String, Vec<(String, bool, bool)>>,
    members: Vec<String>,
}

impl Graph {
    /// The graph of `cargo metadata --format-version 1` output.
    pub fn from_metadata(meta: &Value) -> Result<Graph, String> {
        let mut names = BTreeMap::new();
        for p in meta["packages"].as_array().ok_or("cargo metadata: no `packages`")? {
            let id = p["id"].as_str().ok_or("cargo metadata: a package without `id`")?;
            let name = p["name"].as_str().ok_or("cargo metadata: a package without `name`")?;
            names.insert(id.to_string(), name.to_string());
        }
        let mut deps = BTreeMap::new();
        for n in
            meta["resolve"]["nodes"].as_array().ok_or("cargo metadata: no `resolve.nodes` (was --no-deps given?)")?
        {
            let id = n["id"].as_str().ok_or("cargo metadata: a node without `id`")?.to_string();
            let mut edges = Vec::new();
            for d in n["deps"].as_array().into_iter().flatten() {
                let pkg = d["pkg"].as_str().ok_or("cargo metadata: a dependency without `pkg`")?.to_string();
                let kinds: Vec<Option<&str>> =
                    d["dep_kinds"].as_array().into_iter().flatten().map(|k| k["kind"].as_str()).collect();
                let normal_or_build = kinds.is_empty() || kinds.iter().any(|k| *k != Some("dev"));
                let dev = kinds.contains(&Some("dev"));
                edges.push((pkg, normal_or_build, dev));
            }
            deps.insert(id, edges);
        }
        let members = meta["workspace_members"]
            .as_array()
            .ok_or("cargo metadata: no `workspace_members`")?
            .iter()
            .filter_map(|m| m.as_str().map(str::to_string))
            .collect();
        Ok(Graph { names, deps, members })
    }

    fn name<'a>(&'a self, id: &'a str) -> &'a str {
        self.names.get(id).map(String::as_str).unwrap_or(id)
    }

    /// The names of the workspace's crates.
    pub fn member_names(&self) -> BTreeSet<String> {
        self.members.iter().map(|m| self.name(m).to_string()).collect()
    }

    /// For each workspace crate not in `allowed` whose tree holds a ROS crate: the shortest chain
    /// to one of [`ROS_SEEDS`], as `crate -> dep -> ... -> rosrust` (a crate that depends on a ROS
    /// crate has a seed in its tree, so the seeds are what to look for).
    pub fn ros_in_pure_crates(&self, allowed: &[&str]) -> Vec<String> {
        let ros: BTreeSet<String> =
            self.names.iter().filter(|(_, n)| ROS_SEEDS.contains(&n.as_str())).map(|(id, _)| id.clone()).collect();
        let mut found = Vec::new();
        for root in &self.members {
            if allowed.contains(&self.name(root)) {
                continue;
            }
            if let Some(chain) = self.chain_to(root, &ros) {
                found.push(chain.iter().map(|id| self.name(id)).collect::<Vec<_>>().join(" -> "));
            }
        }
        found
    }

    /// The shortest chain from `root` to a package of `targets` (the root's dev edges included).
    fn chain_to(&self, root: &str, targets: &BTreeSet<String>) -> Option<Vec<String>> {
        let mut parent: BTreeMap<String, String> = BTreeMap::new();
        let mut queue = VecDeque::from([root.to_string()]);
        while let Some(id) = queue.pop_front() {
            for (d, normal_or_build, dev) in self.deps.get(&id).into_iter().flatten() {
                let followed = *normal_or_build || (*dev && id == root);
                if !followed || d == root || parent.contains_key(d) {
                    continue;
                }
                parent.insert(d.clone(), id.clone());
                if targets.contains(d) {
                    let mut chain = vec![d.clone()];
                    while let Some(p) = parent.get(chain.last().unwrap()) {
                        chain.push(p.clone());
                    }
                    chain.reverse();
                    return Some(chain);
                }
                queue.push_back(d.clone());
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A package's name and its dependencies as `(name, kind)` (kind `None`: normal).
    type Pkg<'a> = (&'a str, &'a [(&'a str, Option<&'a str>)]);

    /// Metadata for packages `(name, [(dep, kind)])`, all named `<name>-id`; members listed apart.
    fn meta(pkgs: &[Pkg<'_>], members: &[&str]) -> Value {
        json!({
            "packages": pkgs.iter().map(|(n, _)| json!({"id": format!("{n}-id"), "name": n})).collect::<Vec<_>>(),
            "workspace_members": members.iter().map(|m| format!("{m}-id")).collect::<Vec<_>>(),
            "resolve": {"nodes": pkgs.iter().map(|(n, deps)| json!({
                "id": format!("{n}-id"),
                "deps": deps.iter().map(|(d, k)| json!({"name": d, "pkg": format!("{d}-id"),
                    "dep_kinds": [{"kind": k, "target": null}]})).collect::<Vec<_>>(),
            })).collect::<Vec<_>>()},
        })
    }

    #[test]
    fn a_pure_crate_reaching_rosrust_through_a_dependency_is_named_with_the_chain() {
        let m = meta(
            &[
                ("core", &[("serde", None)]),
                ("cli", &[("core", None), ("helper", None)]),
                ("helper", &[("rosrust", None)]),
                ("rosrust", &[("serde", None)]),
                ("serde", &[]),
                ("nodes", &[("rosrust", None), ("core", None)]),
            ],
            &["core", "cli", "nodes"],
        );
        let g = Graph::from_metadata(&m).unwrap();
        assert_eq!(g.ros_in_pure_crates(&["nodes"]), vec!["cli -> helper -> rosrust".to_string()]);
        assert_eq!(
            g.ros_in_pure_crates(&[]),
            vec!["cli -> helper -> rosrust".to_string(), "nodes -> rosrust".to_string()]
        );
    }

    #[test]
    fn dev_dependencies_count_for_the_crate_itself_only() {
        let m = meta(
            &[
                ("store", &[("kit", Some("dev"))]),
                ("kit", &[("rosrust_msg", None)]),
                ("rosrust_msg", &[]),
                ("vision", &[("lib", None)]),
                ("lib", &[("ros_message", Some("dev"))]),
                ("ros_message", &[]),
                ("cli", &[("build_helper", Some("build"))]),
                ("build_helper", &[("rosrust_codegen", None)]),
                ("rosrust_codegen", &[]),
            ],
            &["store", "vision", "cli"],
        );
        let g = Graph::from_metadata(&m).unwrap();
        assert_eq!(
            g.ros_in_pure_crates(&[]),
            vec!["store -> kit -> rosrust_msg".to_string(), "cli -> build_helper -> rosrust_codegen".to_string()],
            "a dependency's dev-dependency (lib -> ros_message) is never built",
        );
    }

    #[test]
    fn metadata_without_a_resolve_graph_is_an_error_not_a_pass() {
        let m = json!({"packages": [], "workspace_members": [], "resolve": null});
        assert!(Graph::from_metadata(&m).unwrap_err().contains("resolve"));
    }
}
