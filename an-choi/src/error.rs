//! The study's error type: the master's errors, and the few of its own.

use std::path::PathBuf;

/// Everything that can go wrong in the study: anything the master reports, and the
/// study's own failures. Each renders as one line.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Loading, checking or running through the master failed.
    #[error(transparent)]
    Master(#[from] harness::Error),

    /// A sweep file (`cosim sweep --out`, `cosim merge`) cannot be used.
    #[error("{}: {message}", path.display())]
    Sweep {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },

    /// A control design (`cosim design`) failed.
    #[error("{design}: {message}")]
    Design {
        /// Which design, e.g. "LQR on the unrounded model".
        design: String,
        /// Why it failed.
        message: String,
    },

    /// A benchmark's sanity check failed (`cosim bench`).
    #[error("benchmark: {message}")]
    Benchmark {
        /// What did not hold.
        message: String,
    },
}

impl From<fmi_import::Error> for Error {
    /// An importer's error, as the master reports it.
    fn from(e: fmi_import::Error) -> Self {
        Error::Master(e.into())
    }
}

/// The study's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
