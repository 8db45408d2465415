//! Hostile input, by machine: gallery files (a valid gallery with one thing changed, cut short,
//! bit-flipped, or garbage), person ids and the `~enroll` / `~forget` requests (any id, any
//! duration, at any moment of an enrollment), photos of any bytes, images of any size through
//! the ball detector and the box reduction, and `CompressedImage.format` strings. (The JPEG frame
//! decoder's own proptest is in `src/frame.rs`.)
//!
//! Whatever arrives: no panic; a gallery either loads whole (the persons and embeddings it was
//! saved with, bit for bit) or is refused with a reason; a refused request changes nothing; only
//! a valid id is ever enrolled; the gallery changes only with a `GalleryChanged` event.
//!
//! Budget: fixed case counts per test and a fixed seed ([`SEED`], through
//! `miro_testkit::proptest_config`), no failure files.
//!
//! Files: `gallery.rs` (gallery files), `requests.rs` (ids, enroll and forget requests, frames in
//! between), `images.rs` (photos, format strings, images through the ball detector).

mod gallery;
mod images;
mod requests;

/// The suites' fixed seed (the same cases on every run; `PROPTEST_RNG_SEED` overrides it).
pub const SEED: u64 = 0x6d69_726f_5f72_6c04;
