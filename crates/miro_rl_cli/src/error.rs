//! The one error type of the command line, with the exit code it maps to.

use std::fmt;
use std::process::ExitCode;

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

/// An error to report as `miro-rl: <message>` on stderr.
#[derive(Debug, Clone, PartialEq, Eq)]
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

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}

impl From<StoreError> for CliError {
    fn from(e: StoreError) -> Self {
        let message = e.to_string();
        match e {
            // A config or table that cannot be used is the user's to fix, like a bad argument;
            // so is a file that is not there to read.
            StoreError::Config { .. } | StoreError::Table { .. } => CliError::usage(message),
            StoreError::Io { op: "read", .. } => CliError::usage(message),
            StoreError::Io { .. } => CliError::failure(message),
        }
    }
}

pub type Result<T> = std::result::Result<T, CliError>;
