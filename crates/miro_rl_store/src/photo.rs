//! Photos (JPEG or PNG) read from files: the face photos researchers enroll people from, the ones
//! the mock robot shows its cameras, and the saved frames `miro-rl ball detect` looks at. The one
//! image reader of the suite (the vision crate reads no files: it takes bytes or images); decoded
//! as camera frames are (`miro_vision::face::decode_photo`).

use std::path::{Path, PathBuf};

use image::RgbImage;
use miro_vision::face::{decode_photo, PhotoError};

#[derive(Debug, thiserror::Error)]
pub enum PhotoFileError {
    #[error("cannot read photo {}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("photo {}", path.display())]
    Decode { path: PathBuf, source: PhotoError },
}

/// Reads and decodes one photo.
pub fn load_photo(path: &Path) -> Result<RgbImage, PhotoFileError> {
    let bytes = std::fs::read(path).map_err(|source| PhotoFileError::Read { path: path.to_path_buf(), source })?;
    decode_photo(&bytes).map_err(|source| PhotoFileError::Decode { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_or_garbage_photo_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("none.jpg");
        let e = load_photo(&missing).unwrap_err();
        assert!(matches!(e, PhotoFileError::Read { .. }) && e.to_string().contains("none.jpg"), "{e}");
        let garbage = dir.path().join("garbage.jpg");
        std::fs::write(&garbage, b"\xFF\xD8 not really a jpeg").unwrap();
        let e = load_photo(&garbage).unwrap_err();
        assert!(matches!(e, PhotoFileError::Decode { .. }) && e.to_string().contains("garbage.jpg"), "{e}");
    }

    #[test]
    fn a_written_jpeg_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let img = RgbImage::from_fn(64, 48, |x, y| image::Rgb([(x * 4) as u8, (y * 5) as u8, 90]));
        let path = dir.path().join("p.jpg");
        std::fs::write(&path, miro_vision::frame::encode_jpeg(&img, 90).unwrap()).unwrap();
        let back = load_photo(&path).unwrap();
        assert_eq!(back.dimensions(), (64, 48));
    }
}
