//! The hostile suites' damage to a file's bytes, each at a place a proptest [`Index`] picks, so a
//! shrunk case names the place within whatever length the file has.

use proptest::sample::Index;

/// FNV-1a of `bytes`: what a file is compared by before and after a load that must not touch it.
pub fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// `bytes` with bit `bit` (0-7) of the byte at `at` flipped. `bytes` must not be empty.
pub fn flip_bit(mut bytes: Vec<u8>, at: Index, bit: u8) -> Vec<u8> {
    let j = at.index(bytes.len());
    bytes[j] ^= 1 << bit;
    bytes
}

/// `bytes` with `junk` inserted at `at` (the end included).
pub fn insert(mut bytes: Vec<u8>, at: Index, junk: &[u8]) -> Vec<u8> {
    let j = at.index(bytes.len() + 1);
    bytes.splice(j..j, junk.iter().copied());
    bytes
}

/// `text` with its line at `at` written twice (`twice`) or left out; every line ends in `\n`.
/// `text` must have a line.
pub fn edit_line(text: &str, at: Index, twice: bool) -> Vec<u8> {
    let mut lines: Vec<&str> = text.lines().collect();
    let j = at.index(lines.len());
    if twice {
        lines.insert(j, lines[j]);
    } else {
        lines.remove(j);
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::{Strategy, ValueTree};
    use proptest::test_runner::TestRunner;

    /// The `Index` that picks `want` of `len` places (found by drawing: `Index` has no constructor).
    fn index_of(want: usize, len: usize) -> Index {
        let mut runner = TestRunner::deterministic();
        loop {
            let i = proptest::arbitrary::any::<Index>().new_tree(&mut runner).unwrap().current();
            if i.index(len) == want {
                return i;
            }
        }
    }

    #[test]
    fn fnv_is_fnv_1a() {
        assert_eq!(fnv(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(fnv(b"ab"), fnv(b"ba"));
    }

    #[test]
    fn a_bit_is_flipped_where_the_index_points() {
        assert_eq!(flip_bit(b"abc".to_vec(), index_of(1, 3), 0), b"acc");
        assert_eq!(flip_bit(b"abc".to_vec(), index_of(2, 3), 5), b"abC");
    }

    #[test]
    fn junk_goes_in_anywhere_the_end_included() {
        assert_eq!(insert(b"ab".to_vec(), index_of(0, 3), b"xy"), b"xyab");
        assert_eq!(insert(b"ab".to_vec(), index_of(2, 3), b"!"), b"ab!");
    }

    #[test]
    fn a_line_is_written_twice_or_left_out() {
        let text = "a: 1\nb: 2\nc: 3";
        assert_eq!(edit_line(text, index_of(1, 3), true), b"a: 1\nb: 2\nb: 2\nc: 3\n");
        assert_eq!(edit_line(text, index_of(0, 3), false), b"b: 2\nc: 3\n");
        assert_eq!(edit_line("only\n", index_of(0, 1), false), b"\n");
    }
}
