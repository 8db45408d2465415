//! The one error type of the command line, with the exit code it maps to.

use std::process::ExitCode;

use miro_rl_core::error::Chain;
use miro_rl_store::StoreError;

/// What went wrong, by the exit code a caller should see.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad arguments, a bad config file or a refused table file: exit code 2.
    Usage,
    /// Anything else (a failed write, a failed render): exit code 1.
    Failure,
    /// Stdout was closed early (`miro-rl ... | head`): not worth a message, exit code 0.
    BrokenPipe,
}

/// An error to report as `miro-rl: <message>` on stderr. The CLI is where errors end: a library
/// error arrives with its causes (see [`From<StoreError>`](#impl-From<StoreError>-for-CliError))
/// and is kept as the one line the user reads, all causes included.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct CliError {
    pub kind: ErrorKind,
    pub message: String,
}

impl CliError {
    pub fn usage(message: impl Into<String>) -> Self {
        CliError { kind: ErrorKind::Usage, message: message.into() }
    }

    pub fn failure(message: impl Into<String>) -> Self {
        CliError { kind: ErrorKind::Failure, message: message.into() }
    }

    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(match self.kind {
            ErrorKind::Usage => 2,
            ErrorKind::Failure => 1,
            ErrorKind::BrokenPipe => 0,
        })
    }

    /// A failed write to stdout or stderr.
    pub fn output(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CliError { kind: ErrorKind::BrokenPipe, message: String::new() }
        } else {
            CliError::failure(format!("cannot write the output: {e}"))
        }
    }
}

impl From<StoreError> for CliError {
    /// A file the user named that is missing, unreadable or unusable (a bad config or table) is
    /// the user's to fix, like a bad argument: exit code 2. A failed save is a failure: 1.
    fn from(e: StoreError) -> Self {
        let kind = if e.is_bad_input() { ErrorKind::Usage } else { ErrorKind::Failure };
        CliError { kind, message: Chain(&e).to_string() }
    }
}

pub type Result<T> = std::result::Result<T, CliError>;

#[cfg(test)]
mod tests {
    use super::*;
    use miro_rl_store::Op;
    use std::path::PathBuf;

    #[test]
    fn store_errors_pick_the_exit_code_by_kind_and_keep_their_cause() {
        let io =
            |op| StoreError::Io { path: PathBuf::from("t.yaml"), op, source: std::io::Error::other("disk on fire") };
        let read = CliError::from(io(Op::Read));
        assert_eq!((read.kind, read.message.as_str()), (ErrorKind::Usage, "cannot read t.yaml: disk on fire"));
        let save = CliError::from(io(Op::Save));
        assert_eq!((save.kind, save.message.as_str()), (ErrorKind::Failure, "cannot save t.yaml: disk on fire"));
        let table = StoreError::Table {
            path: PathBuf::from("q.yaml"),
            source: miro_rl_core::table_file::TableError::Version { found: 9 },
        };
        let e = CliError::from(table);
        assert_eq!(e.kind, ErrorKind::Usage);
        assert!(e.message.starts_with("q.yaml: refused") && e.message.contains("schema version 9"), "{e}");
        assert_eq!(CliError::output(std::io::ErrorKind::BrokenPipe.into()).kind, ErrorKind::BrokenPipe);
    }
}
