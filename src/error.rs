//! Error types of the library.
//!
//! Every variant names where the problem is (file, field, value) and what is
//! wrong, so a user can fix the input without reading the code. Errors are
//! reserved for bad input: once a solve starts, its outcome is a status.

use std::path::PathBuf;

/// An error while loading a robot description or a case file.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    ///
    /// Cause: the path does not exist or is not readable. Fix: check the path;
    /// `urdf` paths in a case file are relative to the case file's folder.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file that could not be read.
        file: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// The URDF is not well-formed XML, or describes a tree ffp cannot use
    /// (no single root, a loop, an unsupported joint type, a leg without three
    /// revolute joints, a non-finite number).
    #[error("{file}: {detail}")]
    Urdf {
        /// The URDF file (or `<string>` for a URDF given as text).
        file: PathBuf,
        /// What is wrong, naming the link or joint.
        detail: String,
    },

    /// A case file field has a bad value.
    #[error("{file}: field `{field}`{}: {problem}", value_part(.value))]
    Case {
        /// The case file.
        file: PathBuf,
        /// The field's path, e.g. `input.mu.RF`.
        field: String,
        /// The offending value as written (may be empty when the field is missing).
        value: String,
        /// What is wrong with it.
        problem: String,
    },
}

fn value_part(value: &str) -> String {
    if value.is_empty() {
        String::new()
    } else {
        format!(" = {value}")
    }
}

impl Error {
    /// Shorthand for a [`Error::Case`].
    pub(crate) fn case(
        file: impl Into<PathBuf>,
        field: impl Into<String>,
        value: impl Into<String>,
        problem: impl Into<String>,
    ) -> Self {
        Error::Case {
            file: file.into(),
            field: field.into(),
            value: value.into(),
            problem: problem.into(),
        }
    }

    /// Shorthand for an [`Error::Urdf`].
    pub(crate) fn urdf(file: impl Into<PathBuf>, detail: impl Into<String>) -> Self {
        Error::Urdf {
            file: file.into(),
            detail: detail.into(),
        }
    }
}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;
