//! Every node's interface, declared once: the topics of the suite (name, type, latched) in
//! [`topics`], and per node (`iface::<node>`) its parameter struct and the topics and services
//! it publishes, subscribes and serves. The nodes advertise and subscribe through these
//! declarations ([`crate::common::Topic::declared`], [`crate::common::subscribe`]), and the docs'
//! node reference (`docs/nodes.md`) is checked against them by `tests/interface_docs.rs`.

use std::marker::PhantomData;

use serde::Serialize;

pub mod battery_learner;
pub mod engagement_learner;
pub mod hearing;
pub mod miro_bridge;
pub mod mock_cameras;
pub mod mock_miro;
pub mod topics;
pub mod vision;

/// Where a topic's name lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Relative to the node's namespace (the robot's, `/<robot>/`, in the launch files): the
    /// suite's own topics, remappable.
    Relative,
    /// MiRo-E's own topics, always `/<robot>/<name>` (only the bridge and the mocks use them,
    /// and the vision and hearing nodes read the cameras and microphones by relative name).
    Robot,
    /// The node's private namespace (`~name`).
    Private,
}

/// A topic (or service) of the suite: its name, message type `T`, whether it is latched, and
/// one line on what it carries.
pub struct Spec<T> {
    pub name: &'static str,
    pub scope: Scope,
    pub latched: bool,
    pub about: &'static str,
    ty: PhantomData<fn() -> T>,
}

impl<T> Clone for Spec<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Spec<T> {}

impl<T> Spec<T> {
    /// A topic relative to the node's namespace.
    pub const fn relative(name: &'static str, about: &'static str) -> Self {
        Spec { name, scope: Scope::Relative, latched: false, about, ty: PhantomData }
    }
    /// One of MiRo-E's own topics, under `/<robot>/`.
    pub const fn robot(name: &'static str, about: &'static str) -> Self {
        Spec { name, scope: Scope::Robot, latched: false, about, ty: PhantomData }
    }
    /// A private topic or service, `~name`.
    pub const fn private(name: &'static str, about: &'static str) -> Self {
        Spec { name, scope: Scope::Private, latched: false, about, ty: PhantomData }
    }
    /// The same topic, latched.
    pub const fn latched(self) -> Self {
        Spec { latched: true, ..self }
    }

    /// The name to advertise or subscribe: `/<robot>/name`, `name` or `~name`.
    pub fn resolve(&self, robot: &str) -> String {
        match self.scope {
            Scope::Relative => self.name.to_string(),
            Scope::Robot => format!("/{robot}/{}", self.name),
            Scope::Private => format!("~{}", self.name),
        }
    }

    /// How the docs write the name: `/<robot>/name`, `name` or `~name`.
    pub fn doc_name(&self) -> String {
        self.resolve("<robot>")
    }
}

/// What a node does with a topic or service.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dir {
    Publishes,
    Subscribes,
    Serves,
}

/// One row of a node's interface in the docs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicDoc {
    pub dir: Dir,
    pub name: String,
    pub ty: String,
    pub latched: bool,
    pub about: String,
}

impl TopicDoc {
    /// The row for a topic `spec` of message type `T`.
    pub fn topic<T: rosrust::Message>(dir: Dir, spec: &Spec<T>) -> Self {
        TopicDoc {
            dir,
            name: spec.doc_name(),
            ty: T::msg_type(),
            latched: spec.latched,
            about: spec.about.to_string(),
        }
    }
}

/// A node's interface, as the docs show it: its name, its params with their defaults (flattened
/// key paths, `energy/learning/discount`, and the default as YAML), and its topics and services.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeDoc {
    pub node: &'static str,
    pub params: Vec<(String, String)>,
    pub topics: Vec<TopicDoc>,
}

impl NodeDoc {
    /// The doc of node `node` whose parameter struct is `P` (its defaults flattened).
    pub fn new<P: Serialize + Default>(node: &'static str, topics: Vec<TopicDoc>) -> Self {
        let value = serde_yaml::to_value(P::default()).expect("a parameter struct serialises");
        let mut params = Vec::new();
        flatten("", &value, &mut params);
        NodeDoc { node, params, topics }
    }
}

/// `value`'s leaves as `(key/path, yaml)`; a list is one leaf.
pub fn flatten(prefix: &str, value: &serde_yaml::Value, out: &mut Vec<(String, String)>) {
    match value {
        serde_yaml::Value::Mapping(m) if !m.is_empty() => {
            for (k, v) in m {
                let k = k.as_str().map(str::to_string).unwrap_or_else(|| format!("{k:?}"));
                let key = if prefix.is_empty() { k } else { format!("{prefix}/{k}") };
                flatten(&key, v, out);
            }
        }
        leaf => {
            let text = serde_json::to_string(leaf).unwrap_or_else(|_| format!("{leaf:?}"));
            out.push((prefix.to_string(), text));
        }
    }
}
