//! How errors are reported. Every error type in the workspace says only its own level in its
//! `Display` and hands its cause out through `source()` (thiserror's `#[source]`); whoever
//! reports an error to a person prints the whole chain with [`Chain`].

use std::error::Error;
use std::fmt;

/// An error and its causes as one line: `top: cause: cause of the cause`.
pub struct Chain<'a>(pub &'a (dyn Error + 'static));

impl fmt::Display for Chain<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)?;
        let mut cause = self.0.source();
        while let Some(e) = cause {
            write!(f, ": {e}")?;
            cause = e.source();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("cannot load {0}")]
    struct Outer(&'static str, #[source] crate::ConfigError);

    #[test]
    fn prints_every_cause() {
        let e = Outer("a.yaml", crate::ConfigError::new("x", "is 3"));
        assert_eq!(Chain(&e).to_string(), "cannot load a.yaml: key `x`: is 3");
        assert_eq!(Chain(&crate::ConfigError::new("", "bad")).to_string(), "bad");
    }
}
