//! The crate's one error type.
//!
//! Every error that comes from a file names the file and, where the format has lines, the
//! line (1-based). Nothing in the library panics on bad input: parsers return [`Error`].

use std::path::{Path, PathBuf};

/// Errors of the bodyfit library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An operating-system I/O error while reading or writing `path`.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Malformed content in `path`; `line` is 1-based where the format has lines (0: none).
    #[error("{}{}: {msg}", path.display(), fmt_line(*line))]
    Parse {
        path: PathBuf,
        line: usize,
        msg: String,
    },
    /// A value that is well-formed but not acceptable (wrong sizes, non-finite numbers, ...).
    #[error("{0}")]
    Invalid(String),
}

fn fmt_line(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(", line {line}")
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A parse error in `path` at `line` (1-based; 0 when the format has no lines).
    pub fn parse(path: &Path, line: usize, msg: impl Into<String>) -> Error {
        Error::Parse {
            path: path.to_path_buf(),
            line,
            msg: msg.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Error {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An invalid-value error.
    pub fn invalid(msg: impl Into<String>) -> Error {
        Error::Invalid(msg.into())
    }
}
