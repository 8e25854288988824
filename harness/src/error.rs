//! The crate's one error type.
//!
//! Every variant renders as a single line that names the offending item (a file, a
//! scenario item, an FMU instance, a variable, an FMI call), so the `cosim` binary can
//! print `error: {err}` and exit. What importing an FMU can go wrong with is
//! [`fmi_import::Error`], carried as it is.

use std::path::PathBuf;

pub use fmi_import::error::with_causes;

/// Everything that can go wrong while importing FMUs, checking a scenario, running
/// the master or writing its output.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Importing or calling an FMU failed.
    #[error(transparent)]
    Import(#[from] fmi_import::Error),

    /// A file could not be read, created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// An output would overwrite an input of the run, or another output.
    #[error("{output} {}: is the same file as {other}; refusing to overwrite it", path.display())]
    SameFile {
        /// The output's option or role, e.g. `--out`.
        output: String,
        /// The output path as given.
        path: PathBuf,
        /// The other file: its role and path.
        other: String,
    },

    /// An output value is NaN or infinite.
    #[error("{instance}.{variable} is {value}{}", at_time(Some(*time_ns)))]
    NonFinite {
        /// The instance name.
        instance: String,
        /// The variable name.
        variable: String,
        /// The value (NaN or ±inf).
        value: f64,
        /// The communication point.
        time_ns: i64,
    },

    /// A Model Exchange instance cannot be integrated on: its solver failed, a
    /// derivative or event indicator is not a finite number, its events do not settle,
    /// or its next event time is in the past.
    #[error("{instance}: {message}{}", at_time(Some(*time_ns)))]
    ModelExchange {
        /// The instance name.
        instance: String,
        /// When, ns.
        time_ns: i64,
        /// What happened.
        message: String,
    },

    /// A signal file (CSV input) cannot be used: its header, or a row, names the
    /// line and column of what is wrong.
    #[error("{}: {message}", path.display())]
    SignalFile {
        /// The file.
        path: PathBuf,
        /// What is wrong, with line and column.
        message: String,
    },

    /// The scenario file is not valid TOML, or has the wrong shape.
    #[error("{}: {message}", path.display())]
    ScenarioSyntax {
        /// The scenario file (or `<built-in scenario>`).
        path: PathBuf,
        /// What is wrong, with line and column.
        message: String,
    },

    /// The scenario does not fit the FMUs' model descriptions.
    #[error("scenario: {item}: {message}")]
    Scenario {
        /// The offending item, e.g. ``connection `source.x -> sink.u` ``.
        item: String,
        /// What is wrong, with a "did you mean" where one applies.
        message: String,
    },

    /// A command-line value could not be used.
    #[error("{option} `{value}`: {message}")]
    Argument {
        /// The option, e.g. `--set`.
        option: &'static str,
        /// The value given.
        value: String,
        /// What is wrong with it.
        message: String,
    },

    /// The MCAP writer failed.
    #[error("{}: MCAP: {}", path.display(), with_causes(source))]
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// What the writer said.
        #[source]
        source: mcap::McapError,
    },

    /// The simulation was driven after it had ended.
    #[error("the simulation has ended; load it again to run it again")]
    Ended,

    /// A state file (`cosim run --resume`, `--save-state`) cannot be used.
    #[error("{}: {message}", path.display())]
    StateFile {
        /// The state file.
        path: PathBuf,
        /// What is wrong with it, or between it and the scenario or FMUs.
        message: String,
    },

    /// An observer failed for a reason of its own.
    #[error("{observer}: {message}")]
    Observer {
        /// The observer's name.
        observer: String,
        /// What went wrong.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Renders `" at t = 1.24 s"` for a communication point, or nothing.
fn at_time(time_ns: Option<i64>) -> String {
    match time_ns {
        Some(ns) => format!(" at t = {} s", crate::time::format_seconds(ns)),
        None => String::new(),
    }
}

impl Error {
    /// A shorthand for [`Error::Scenario`].
    pub fn scenario(item: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Scenario {
            item: item.into(),
            message: message.into(),
        }
    }

    /// A shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// The error with the time of the communication point it happened at, for an
    /// FMI call's error that has none yet; any other error as it is.
    pub fn at_time(self, time_ns: i64) -> Error {
        match self {
            Error::Import(e) => Error::Import(e.at_time(time_ns)),
            other => other,
        }
    }
}
