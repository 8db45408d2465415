//! The face gallery file: loaded only after every check passes (schema, version, embedding size,
//! finite values, person ids), never written on load; saved atomically like the tables.

use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use miro_vision::gallery::{Gallery, GalleryError};

use crate::{write_atomic, StoreError};

#[derive(Debug)]
pub enum GalleryFileError {
    /// The file cannot be read (missing, permissions, ...).
    Read { path: PathBuf, source: io::Error },
    /// The file is not a valid gallery (or the gallery to save is invalid): nothing was changed.
    Refused { path: PathBuf, source: GalleryError },
    /// The atomic save failed: the old file (if any) is still there.
    Save(StoreError),
}

impl fmt::Display for GalleryFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GalleryFileError::Read { path, source } => write!(f, "cannot read gallery {}: {source}", path.display()),
            GalleryFileError::Refused { path, source } => {
                write!(f, "gallery {}: refused: {source} (the file was left untouched)", path.display())
            }
            GalleryFileError::Save(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for GalleryFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            GalleryFileError::Read { source, .. } => Some(source),
            GalleryFileError::Refused { source, .. } => Some(source),
            GalleryFileError::Save(e) => Some(e),
        }
    }
}

impl GalleryFileError {
    pub fn is_not_found(&self) -> bool {
        matches!(self, GalleryFileError::Read { source, .. } if source.kind() == io::ErrorKind::NotFound)
    }
}

/// Reads and validates a gallery file. Never writes to it.
pub fn load_gallery(path: &Path) -> Result<Gallery, GalleryFileError> {
    let bytes = fs::read(path).map_err(|source| GalleryFileError::Read { path: path.to_path_buf(), source })?;
    let refused = |source| GalleryFileError::Refused { path: path.to_path_buf(), source };
    let text = std::str::from_utf8(&bytes).map_err(|_| refused(GalleryError::Parse("not UTF-8 text".into())))?;
    Gallery::from_yaml(text).map_err(refused)
}

/// Like [`load_gallery`], but a missing file is `Ok(None)`.
pub fn load_gallery_if_present(path: &Path) -> Result<Option<Gallery>, GalleryFileError> {
    match load_gallery(path) {
        Err(e) if e.is_not_found() => Ok(None),
        other => other.map(Some),
    }
}

/// Validates the gallery, then saves it atomically (temporary file, fsync, rename).
pub fn save_gallery(path: &Path, gallery: &Gallery) -> Result<(), GalleryFileError> {
    gallery.validate().map_err(|source| GalleryFileError::Refused { path: path.to_path_buf(), source })?;
    write_atomic(path, gallery.to_yaml().as_bytes()).map_err(GalleryFileError::Save)
}

#[cfg(test)]
mod tests {
    use super::*;
    use miro_vision::face::{Embedding, Metric, ModelInfo};

    fn gallery() -> Gallery {
        let model = ModelInfo { name: "m".into(), dims: 3, metric: Metric::Euclidean, default_threshold: 0.6 };
        let mut g = Gallery::new(&model);
        g.enroll("alice", vec![Embedding(vec![0.1, -0.25, 0.5]), Embedding(vec![0.2, 0.0, 1e-7])]).unwrap();
        g.enroll("bob", vec![Embedding(vec![1.0, 2.0, 3.0])]).unwrap();
        g
    }

    #[test]
    fn round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/gallery.yaml");
        save_gallery(&path, &gallery()).unwrap();
        assert_eq!(load_gallery(&path).unwrap(), gallery());
        assert_eq!(load_gallery_if_present(&path).unwrap(), Some(gallery()));
        assert_eq!(load_gallery_if_present(&dir.path().join("none.yaml")).unwrap(), None);
        assert!(load_gallery(&dir.path().join("none.yaml")).unwrap_err().is_not_found());
    }

    #[test]
    fn bad_files_are_refused_and_left_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let good = gallery().to_yaml();
        let cases: Vec<(&str, Vec<u8>)> = vec![
            ("corrupt", b"\x00\xff\xfe garbage \x01".to_vec()),
            ("not yaml", b"persons: [[[".to_vec()),
            ("truncated", good.as_bytes()[..good.len() * 2 / 3].to_vec()),
            ("empty", Vec::new()),
            ("wrong dims", good.replace("dims: 3", "dims: 4").into_bytes()),
            ("nan", good.replace("0.5", ".nan").into_bytes()),
            ("infinite", good.replace("0.5", "-.inf").into_bytes()),
            ("schema", good.replace("miro_rl/gallery", "miro_rl/table").into_bytes()),
            ("version", good.replace("version: 1", "version: 7").into_bytes()),
            ("bad id", good.replace("bob:", "_guest:").into_bytes()),
        ];
        for (name, bytes) in cases {
            let path = dir.path().join(format!("{name}.yaml"));
            fs::write(&path, &bytes).unwrap();
            let err = load_gallery(&path).expect_err(name);
            assert!(matches!(err, GalleryFileError::Refused { .. }), "{name}: {err}");
            assert!(err.to_string().contains("left untouched"), "{name}: {err}");
            assert_eq!(fs::read(&path).unwrap(), bytes, "{name}: the file changed");
        }
    }

    #[test]
    fn an_invalid_gallery_is_not_saved_over_a_good_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gallery.yaml");
        save_gallery(&path, &gallery()).unwrap();
        let before = fs::read(&path).unwrap();
        let mut bad = gallery();
        bad.persons.get_mut("bob").unwrap()[0].0[1] = f32::NAN;
        assert!(matches!(save_gallery(&path, &bad), Err(GalleryFileError::Refused { .. })));
        assert_eq!(fs::read(&path).unwrap(), before);
    }
}
