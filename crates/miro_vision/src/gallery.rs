//! The gallery: enrolled people's face embeddings, and matching against them.
//!
//! A face is a person's when its distance to the nearest of that person's embeddings is under
//! the gallery's threshold; a face that matches no one is a guest (`id: None`, reported as
//! `_guest`), never the nearest enrolled person. The file form (YAML) is checked on load:
//! schema, version, model, embedding size, finite values and valid person ids.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use miro_rl_core::engagement::{validate_person_id, GUEST};

use crate::face::{Embedding, Metric, ModelInfo};

pub const SCHEMA: &str = "miro_rl/gallery";
pub const VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GalleryError {
    #[error("not a gallery file: {0}")]
    Parse(String),
    #[error("schema is {0:?}, expected {SCHEMA:?}")]
    Schema(String),
    #[error("version {0} is not supported (this build reads version {VERSION})")]
    Version(u32),
    #[error("the gallery is for model {found:?} ({found_dims} values), but the encoder is {expected:?} ({expected_dims} values)")]
    Model { found: String, found_dims: usize, expected: String, expected_dims: usize },
    #[error("the threshold {0} is not a positive finite number")]
    Threshold(f32),
    #[error("embedding dims {0} is not a usable size")]
    Dims(usize),
    #[error("person id {id:?}: {problem}")]
    PersonId { id: String, problem: String },
    #[error("person {id:?} has no embeddings")]
    NoEmbeddings { id: String },
    #[error("person {id:?}, embedding {index}: {got} values, expected {expected}")]
    WrongSize { id: String, index: usize, got: usize, expected: usize },
    #[error("person {id:?}, embedding {index}: a value is not finite")]
    NotFinite { id: String, index: usize },
    #[error("checksum {found:?} does not match the content ({computed}): the file is damaged or cut short")]
    Checksum { found: String, computed: String },
}

/// Enrolled people and the model their embeddings come from.
#[derive(Debug, Clone, PartialEq)]
pub struct Gallery {
    pub schema: String,
    pub version: u32,
    /// The encoder's model name ([`ModelInfo::name`]).
    pub model: String,
    pub metric: Metric,
    pub dims: usize,
    /// Same person when the distance is under this.
    pub threshold: f32,
    /// Person id -> that person's embeddings (one or more).
    pub persons: BTreeMap<String, Vec<Embedding>>,
}

/// The file form: the gallery plus a checksum of its persons and embeddings, so that a file cut
/// short (which can still be valid YAML) is refused instead of silently losing people.
#[derive(Serialize)]
struct FileOut<'a> {
    schema: &'a str,
    version: u32,
    model: &'a str,
    metric: Metric,
    dims: usize,
    threshold: f32,
    checksum: String,
    persons: &'a BTreeMap<String, Vec<Embedding>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileIn {
    schema: String,
    version: u32,
    model: String,
    metric: Metric,
    dims: usize,
    threshold: f32,
    checksum: String,
    persons: BTreeMap<String, Vec<Embedding>>,
}

/// FNV-1a (64 bit) over the ids and the embeddings' bits, as 16 hex digits.
fn checksum(persons: &BTreeMap<String, Vec<Embedding>>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for (id, embs) in persons {
        eat(id.as_bytes());
        eat(&[0]);
        for e in embs {
            for v in &e.0 {
                eat(&v.to_bits().to_le_bytes());
            }
            eat(&[0xff]);
        }
    }
    format!("{h:016x}")
}

/// The verdict on one face.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Match {
    /// The enrolled person, or `None` for a guest.
    pub id: Option<String>,
    /// Distance to the nearest enrolled embedding (infinite for an empty gallery).
    pub distance: f32,
    pub threshold: f32,
}

impl Match {
    /// The id as the learner names it: the person's id or `_guest`.
    pub fn label(&self) -> &str {
        self.id.as_deref().unwrap_or(GUEST)
    }

    /// Confidence in this verdict, in [0, 1]: 0.5 at the threshold, 1 at distance 0 for a person,
    /// 1 at twice the threshold or more for a guest.
    pub fn confidence(&self) -> f32 {
        let r = (self.distance / (2.0 * self.threshold)).clamp(0.0, 1.0);
        if self.id.is_some() {
            1.0 - r
        } else if self.distance.is_finite() {
            r
        } else {
            1.0
        }
    }
}

impl Gallery {
    /// An empty gallery for `model`, with the model's default threshold.
    pub fn new(model: &ModelInfo) -> Self {
        Gallery {
            schema: SCHEMA.into(),
            version: VERSION,
            model: model.name.clone(),
            metric: model.metric,
            dims: model.dims,
            threshold: model.default_threshold,
            persons: BTreeMap::new(),
        }
    }

    /// Parses and validates the file form (including its checksum).
    pub fn from_yaml(text: &str) -> Result<Self, GalleryError> {
        let f: FileIn = serde_yaml::from_str(text).map_err(|e| GalleryError::Parse(e.to_string()))?;
        let g = Gallery {
            schema: f.schema,
            version: f.version,
            model: f.model,
            metric: f.metric,
            dims: f.dims,
            threshold: f.threshold,
            persons: f.persons,
        };
        g.validate()?;
        let sum = checksum(&g.persons);
        if f.checksum != sum {
            return Err(GalleryError::Checksum { found: f.checksum, computed: sum });
        }
        Ok(g)
    }

    pub fn to_yaml(&self) -> String {
        let f = FileOut {
            schema: &self.schema,
            version: self.version,
            model: &self.model,
            metric: self.metric,
            dims: self.dims,
            threshold: self.threshold,
            checksum: checksum(&self.persons),
            persons: &self.persons,
        };
        serde_yaml::to_string(&f).expect("a gallery always serialises")
    }

    /// Checks schema, version, threshold, dims, person ids and every embedding.
    pub fn validate(&self) -> Result<(), GalleryError> {
        if self.schema != SCHEMA {
            return Err(GalleryError::Schema(self.schema.clone()));
        }
        if self.version != VERSION {
            return Err(GalleryError::Version(self.version));
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(GalleryError::Threshold(self.threshold));
        }
        if self.dims == 0 || self.dims > 65536 {
            return Err(GalleryError::Dims(self.dims));
        }
        for (id, embs) in &self.persons {
            validate_person_id(id).map_err(|e| GalleryError::PersonId { id: id.clone(), problem: e.to_string() })?;
            if embs.is_empty() {
                return Err(GalleryError::NoEmbeddings { id: id.clone() });
            }
            for (index, e) in embs.iter().enumerate() {
                self.check_embedding(id, index, e)?;
            }
        }
        Ok(())
    }

    fn check_embedding(&self, id: &str, index: usize, e: &Embedding) -> Result<(), GalleryError> {
        if e.dims() != self.dims {
            return Err(GalleryError::WrongSize { id: id.into(), index, got: e.dims(), expected: self.dims });
        }
        if !e.is_finite() {
            return Err(GalleryError::NotFinite { id: id.into(), index });
        }
        Ok(())
    }

    /// The gallery must come from the same model as the encoder that feeds it.
    pub fn check_model(&self, model: &ModelInfo) -> Result<(), GalleryError> {
        if self.model != model.name || self.dims != model.dims || self.metric != model.metric {
            return Err(GalleryError::Model {
                found: self.model.clone(),
                found_dims: self.dims,
                expected: model.name.clone(),
                expected_dims: model.dims,
            });
        }
        Ok(())
    }

    /// Adds embeddings to `id` (creating the person). Nothing changes if any is refused.
    pub fn enroll(&mut self, id: &str, embeddings: Vec<Embedding>) -> Result<usize, GalleryError> {
        validate_person_id(id).map_err(|e| GalleryError::PersonId { id: id.into(), problem: e.to_string() })?;
        if embeddings.is_empty() {
            return Err(GalleryError::NoEmbeddings { id: id.into() });
        }
        let have = self.persons.get(id).map_or(0, Vec::len);
        for (i, e) in embeddings.iter().enumerate() {
            self.check_embedding(id, have + i, e)?;
        }
        let entry = self.persons.entry(id.to_string()).or_default();
        entry.extend(embeddings);
        Ok(entry.len())
    }

    /// Deletes a person; true if they were enrolled.
    pub fn forget(&mut self, id: &str) -> bool {
        self.persons.remove(id).is_some()
    }

    pub fn contains(&self, id: &str) -> bool {
        self.persons.contains_key(id)
    }

    /// The nearest enrolled person and the distance (None for an empty gallery).
    pub fn nearest(&self, e: &Embedding) -> Option<(&str, f32)> {
        let mut best: Option<(&str, f32)> = None;
        for (id, embs) in &self.persons {
            for g in embs {
                let d = e.distance(g, self.metric);
                if best.is_none_or(|(_, b)| d < b) {
                    best = Some((id.as_str(), d));
                }
            }
        }
        best
    }

    /// The person `e` belongs to, or a guest when no one is nearer than the threshold. An
    /// embedding of the wrong size or with non-finite values is a guest at infinite distance.
    pub fn identify(&self, e: &Embedding) -> Match {
        let threshold = self.threshold;
        if e.dims() != self.dims || !e.is_finite() {
            return Match { id: None, distance: f32::INFINITY, threshold };
        }
        match self.nearest(e) {
            Some((id, d)) if d < threshold => Match { id: Some(id.to_string()), distance: d, threshold },
            Some((_, d)) => Match { id: None, distance: d, threshold },
            None => Match { id: None, distance: f32::INFINITY, threshold },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> ModelInfo {
        ModelInfo { name: "m".into(), dims: 2, metric: Metric::Euclidean, default_threshold: 0.5 }
    }

    fn e(a: f32, b: f32) -> Embedding {
        Embedding(vec![a, b])
    }

    #[test]
    fn identifies_within_threshold_else_guest() {
        let mut g = Gallery::new(&model());
        g.enroll("alice", vec![e(0.0, 0.0), e(0.1, 0.0)]).unwrap();
        g.enroll("bob", vec![e(1.0, 0.0)]).unwrap();
        let m = g.identify(&e(0.2, 0.0));
        assert_eq!(m.id.as_deref(), Some("alice"));
        assert!((m.distance - 0.1).abs() < 1e-6);
        assert!(m.confidence() > 0.5);
        // Nearest is bob (0.45 < 0.55 to alice) but within threshold only of bob.
        assert_eq!(g.identify(&e(0.55, 0.0)).id.as_deref(), Some("bob"));
        // Far from everyone: a guest, not the nearest person.
        let m = g.identify(&e(0.0, 3.0));
        assert_eq!(m.id, None);
        assert_eq!(m.label(), "_guest");
        assert!(m.confidence() > 0.5);
        // Wrong size or NaN: a guest.
        assert_eq!(g.identify(&Embedding(vec![0.0])).id, None);
        assert_eq!(g.identify(&e(f32::NAN, 0.0)).id, None);
        // Empty gallery: everyone is a guest.
        assert_eq!(Gallery::new(&model()).identify(&e(0.0, 0.0)).id, None);
    }

    #[test]
    fn enroll_refuses_bad_input_and_changes_nothing() {
        let mut g = Gallery::new(&model());
        g.enroll("alice", vec![e(0.0, 0.0)]).unwrap();
        let before = g.clone();
        assert!(matches!(g.enroll("_guest", vec![e(0.0, 0.0)]), Err(GalleryError::PersonId { .. })));
        assert!(matches!(g.enroll("a b", vec![e(0.0, 0.0)]), Err(GalleryError::PersonId { .. })));
        assert!(matches!(g.enroll("alice", vec![]), Err(GalleryError::NoEmbeddings { .. })));
        assert!(matches!(
            g.enroll("alice", vec![e(1.0, 1.0), Embedding(vec![1.0])]),
            Err(GalleryError::WrongSize { index: 2, .. })
        ));
        assert!(matches!(g.enroll("alice", vec![e(f32::INFINITY, 1.0)]), Err(GalleryError::NotFinite { .. })));
        assert_eq!(g, before);
        assert_eq!(g.enroll("alice", vec![e(0.3, 0.0)]).unwrap(), 2);
        assert!(g.forget("alice"));
        assert!(!g.forget("alice"));
    }

    #[test]
    fn yaml_round_trip_and_validation() {
        let mut g = Gallery::new(&model());
        g.enroll("alice", vec![e(0.125, -0.3)]).unwrap();
        let text = g.to_yaml();
        assert!(text.contains("schema: miro_rl/gallery"), "{text}");
        assert_eq!(Gallery::from_yaml(&text).unwrap(), g);
        assert!(g.check_model(&model()).is_ok());
        let other = ModelInfo { dims: 3, ..model() };
        assert!(matches!(g.check_model(&other), Err(GalleryError::Model { .. })));

        let bad = |from: &str, to: &str| Gallery::from_yaml(&text.replace(from, to)).unwrap_err();
        assert!(matches!(bad("miro_rl/gallery", "other"), GalleryError::Schema(_)));
        assert!(matches!(bad("version: 1", "version: 2"), GalleryError::Version(2)));
        assert!(matches!(bad("dims: 2", "dims: 3"), GalleryError::WrongSize { .. }));
        assert!(matches!(bad("threshold: 0.5", "threshold: -1"), GalleryError::Threshold(_)));
        assert!(matches!(bad("0.125", ".nan"), GalleryError::NotFinite { .. }));
        assert!(matches!(bad("alice:", "_x:"), GalleryError::PersonId { .. }));
        assert!(matches!(bad("schema:", "colour: red\nschema:"), GalleryError::Parse(_)));
        assert!(Gallery::from_yaml(&text[..text.len() / 2]).is_err());
        // Cut after a whole embedding, or with a number cut short: still YAML, refused by the checksum.
        let mut g2 = g.clone();
        g2.enroll("bob", vec![e(0.5, 0.25)]).unwrap();
        let text2 = g2.to_yaml();
        let cut = text2.find("bob:").unwrap();
        assert!(matches!(Gallery::from_yaml(&text2[..cut]), Err(GalleryError::Checksum { .. })));
        assert!(matches!(Gallery::from_yaml(&text2.replace("0.125", "0.12")), Err(GalleryError::Checksum { .. })));
        assert!(matches!(Gallery::from_yaml(""), Err(GalleryError::Parse(_))));
    }
}
