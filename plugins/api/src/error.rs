//! The one error type every plugin returns. Its variant decides the process exit code:
//! bad input → 2, a failed check → 1.

use std::fmt;
use std::path::PathBuf;

/// Where in an input file a bad value was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceLocation {
    /// The file that was read.
    pub file: PathBuf,
    /// 1-based line number, if the problem is on one line.
    pub line: Option<usize>,
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}", self.file.display(), l),
            None => write!(f, "{}", self.file.display()),
        }
    }
}

/// Errors from readers, exporters and checks.
#[derive(Debug, thiserror::Error)]
pub enum PluginError {
    /// Malformed or out-of-range input in a file: names the file, line and value.
    #[error("{location}: {message} (value: {value:?})")]
    BadInputAt {
        location: SourceLocation,
        value: String,
        message: String,
    },
    /// Bad input not tied to one file line (a scene that breaks an invariant, a bad option).
    #[error("{0}")]
    BadInput(String),
    /// A check of an output file failed; the message says which property and by how much.
    #[error("check failed: {0}")]
    CheckFailed(String),
    /// The format is known but its plugin is not built yet.
    #[error("format '{0}' is not available yet in this build")]
    NotAvailable(String),
    /// An operating-system error on a named path. The OS error is part of the message and
    /// deliberately not a `source()`, so an error chain (`{:#}`) does not print it twice.
    #[error("{path}: {error}")]
    Io { path: PathBuf, error: std::io::Error },
    /// An external plugin or tool failed; its exit code is passed on.
    #[error("{message}")]
    External { message: String, exit_code: i32 },
}

impl PluginError {
    /// Bad value at `file:line`.
    pub fn at(
        file: impl Into<PathBuf>,
        line: usize,
        value: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        PluginError::BadInputAt {
            location: SourceLocation {
                file: file.into(),
                line: Some(line),
            },
            value: value.into(),
            message: message.into(),
        }
    }

    /// Bad value in `file` as a whole (no single line).
    pub fn in_file(file: impl Into<PathBuf>, value: impl Into<String>, message: impl Into<String>) -> Self {
        PluginError::BadInputAt {
            location: SourceLocation {
                file: file.into(),
                line: None,
            },
            value: value.into(),
            message: message.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        PluginError::Io {
            path: path.into(),
            error: source,
        }
    }

    /// The process exit code this error should produce: 2 bad input, 1 failed check or
    /// other failure, or the external plugin's own code.
    pub fn exit_code(&self) -> i32 {
        match self {
            PluginError::BadInputAt { .. } | PluginError::BadInput(_) | PluginError::NotAvailable(_) => 2,
            PluginError::CheckFailed(_) => 1,
            PluginError::Io { .. } => 2,
            PluginError::External { exit_code, .. } => *exit_code,
        }
    }
}
