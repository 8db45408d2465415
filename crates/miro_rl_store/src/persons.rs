//! Who owns which engagement table: one file per person (`engagement_<id>.yaml`) in the data
//! folder, loaded into an [`EngagementLearner`] and saved from it. A file is loaded only as the
//! table of the person its name says, and only when the file says so too; a name that is no
//! person id is skipped (and reported), never loaded under another name.

use std::path::Path;

use miro_rl_core::engagement::{self, validate_person_id, EngagementLearner, PersonModel, GUEST};
use miro_rl_core::table_file::TableKind;

use crate::{load_table, person_table_name, person_tables, save_table, StoreError};

/// What [`load_person_tables`] did.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Loaded {
    /// The persons whose tables were loaded, in name order.
    pub persons: Vec<String>,
    /// File names skipped: not a person id (`engagement_a b.yaml`, `engagement_.x.yaml`).
    pub skipped: Vec<String>,
}

/// Every person's table in `dir` into `learner` (replacing the fresh table it may hold). A table
/// that does not load, or that belongs to someone else, is an error, and the file is left as
/// it is; nothing is loaded after it.
pub fn load_person_tables(learner: &mut EngagementLearner, dir: &Path) -> Result<Loaded, StoreError> {
    let mut loaded = Loaded::default();
    let (states, actions) = (engagement::state_labels(), engagement::action_labels());
    for id in person_tables(dir)? {
        if id != GUEST && validate_person_id(&id).is_err() {
            loaded.skipped.push(person_table_name(&id));
            continue;
        }
        let path = dir.join(person_table_name(&id));
        let (file, table) = load_table(&path, TableKind::Engagement, &states, &actions)?;
        if file.person.as_deref() != Some(id.as_str()) {
            return Err(StoreError::Owner { path, owner: file.person, person: id });
        }
        let model = PersonModel::from_table_file(&file, table, learner.config());
        if learner.insert_model(&id, model).is_ok() {
            loaded.persons.push(id);
        } else {
            loaded.skipped.push(person_table_name(&id));
        }
    }
    Ok(loaded)
}

/// Saves every table `learner` holds into `dir`, each under its person's name (atomically);
/// the number saved.
pub fn save_person_tables(learner: &EngagementLearner, dir: &Path) -> Result<usize, StoreError> {
    let cfg = learner.config();
    let mut n = 0;
    for (id, m) in learner.models() {
        save_table(&dir.join(person_table_name(id)), &m.table_file(id, cfg))?;
        n += 1;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use miro_rl_core::engagement::{EngagementConfig, UnknownPerson};

    fn learner() -> EngagementLearner {
        EngagementLearner::new(EngagementConfig {
            persons: vec!["alice".into(), "bob".into()],
            unknown_person: UnknownPerson::Guest,
            ..EngagementConfig::default()
        })
    }

    #[test]
    fn saved_tables_load_back_each_as_its_persons() {
        let dir = tempfile::tempdir().unwrap();
        let mut l = learner();
        let mut m = PersonModel::new(l.config());
        m.table.set(1, 2, 3.5);
        m.episodes = 4;
        l.insert_model("alice", m).unwrap();
        assert_eq!(save_person_tables(&l, dir.path()).unwrap(), 3, "alice, bob and the guest");
        let mut back = learner();
        let loaded = load_person_tables(&mut back, dir.path()).unwrap();
        assert_eq!(loaded.persons, [GUEST, "alice", "bob"]);
        assert!(loaded.skipped.is_empty());
        let a = back.model("alice").unwrap();
        assert_eq!((a.table.get(1, 2), a.episodes), (3.5, 4));
        assert!(back.model("bob").unwrap().table.rows().flatten().all(|v| *v == 0.0));
    }

    #[test]
    fn a_table_that_belongs_to_someone_else_is_refused_and_left_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let l = learner();
        save_person_tables(&l, dir.path()).unwrap();
        // bob's table copied to carol's name.
        let carol = dir.path().join(person_table_name("carol"));
        std::fs::copy(dir.path().join(person_table_name("bob")), &carol).unwrap();
        let before = std::fs::read(&carol).unwrap();
        let e = load_person_tables(&mut learner(), dir.path()).unwrap_err();
        assert!(
            matches!(&e, StoreError::Owner { owner: Some(o), person, .. } if o == "bob" && person == "carol"),
            "{e:?}"
        );
        assert!(e.to_string().contains("belongs to Some(\"bob\"), not \"carol\""), "{e}");
        assert!(e.is_bad_input());
        assert_eq!(std::fs::read(&carol).unwrap(), before);
    }

    #[test]
    fn a_file_name_that_is_no_person_id_is_skipped() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("engagement_.hidden.yaml"), "junk").unwrap();
        std::fs::write(dir.path().join("engagement_a b.yaml"), "junk").unwrap();
        let mut l = learner();
        let loaded = load_person_tables(&mut l, dir.path()).unwrap();
        assert!(loaded.persons.is_empty());
        assert_eq!(loaded.skipped, ["engagement_.hidden.yaml", "engagement_a b.yaml"]);
        assert_eq!(l.models().count(), 3, "the fresh tables stay");
    }

    #[test]
    fn a_damaged_table_stops_the_load_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(person_table_name("alice"));
        std::fs::write(&path, "kind: engagement\nq: [[1, 2]]\n").unwrap();
        let e = load_person_tables(&mut learner(), dir.path()).unwrap_err();
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        assert!(l_untouched(&path));
    }

    fn l_untouched(path: &Path) -> bool {
        std::fs::read_to_string(path).unwrap() == "kind: engagement\nq: [[1, 2]]\n"
    }
}
