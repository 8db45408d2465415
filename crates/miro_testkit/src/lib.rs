//! What the crates' tests share (a dev-dependency only; nothing here ships in a node).
//!
//! - [`proptest_config`]: the one configuration of every `tests/hostile*.rs` property suite;
//! - [`damage`]: the ways the hostile suites damage a file (bits flipped, junk inserted, a line
//!   written twice or left out) and the checksum they compare a file by, before and after a load.

pub mod damage;

use proptest::test_runner::{Config, RngSeed};

/// A property suite's configuration: `cases` cases from the fixed `seed`, so CI runs the same
/// cases every time; `PROPTEST_RNG_SEED` / `PROPTEST_CASES` override it for a longer hunt. No
/// failure persistence: a found case becomes a named `*_regression` test instead.
pub fn proptest_config(cases: u32, seed: u64) -> Config {
    let mut c = Config { cases, failure_persistence: None, ..Config::default() };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(seed);
    }
    if let Some(n) = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()) {
        c.cases = n;
    }
    c
}
