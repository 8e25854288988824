//! The crate's one error type.
//!
//! Every variant renders as a single line that names the offending item (a file, a
//! zip member, an FMU instance, a variable, an FMI call), so that a command line can
//! print `error: {err}` and exit.

use std::path::PathBuf;

use crate::Status;

/// Everything that can go wrong while importing an FMI 2.0 or FMI 3.0 FMU: reading its
/// archive and `modelDescription.xml`, loading its binary, and calling it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read, created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// An input path names something that is not a regular file (a FIFO, a device, a
    /// directory): refused before it is read, so that nothing blocks on it.
    #[error("{}: is {kind}, not {expected}", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
        /// What it is, e.g. "a FIFO (named pipe)".
        kind: &'static str,
        /// What was expected, e.g. "an .fmu file".
        expected: &'static str,
    },

    /// The `.fmu` file is not a readable zip archive.
    #[error("{}: not a zip archive ({source})", fmu.display())]
    NotZip {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// What the zip reader said.
        #[source]
        source: zip::result::ZipError,
    },

    /// A zip member could not be extracted.
    #[error("{}: cannot extract `{member}` ({source})", fmu.display())]
    Extract {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The member name.
        member: String,
        /// What the zip reader said.
        #[source]
        source: zip::result::ZipError,
    },

    /// A zip member would be written outside the unpack directory, or is a link.
    #[error("{}: refusing member `{member}`: {reason}", fmu.display())]
    UnsafeMember {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The member name as stored in the archive.
        member: String,
        /// Why it is refused.
        reason: &'static str,
    },

    /// The archive, one member, or their sum exceeds a safety limit.
    #[error("{}: {what} exceeds the limit of {limit}", fmu.display())]
    TooLarge {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// What is too large, e.g. "member `binaries/linux64/x.so` (3 GiB)".
        what: String,
        /// The limit, with its unit.
        limit: String,
    },

    /// The archive has no `modelDescription.xml` at its root.
    #[error("{}: no modelDescription.xml at the root of the archive", fmu.display())]
    MissingModelDescription {
        /// The `.fmu` file.
        fmu: PathBuf,
    },

    /// `modelDescription.xml` is not well-formed or not a valid FMI 2.0 or 3.0
    /// description.
    #[error("{}: modelDescription.xml: {message}", fmu.display())]
    ModelDescription {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// What is wrong, with a line number where known.
        message: String,
    },

    /// The FMU is valid but not something this master can run.
    #[error("{}: {reason}", fmu.display())]
    Unsupported {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// Why not.
        reason: String,
    },

    /// The archive lacks the shared library for this platform.
    #[error("{}: missing platform binary `{member}`{available}", fmu.display())]
    MissingBinary {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The expected member, e.g. `binaries/linux64/Model.so`.
        member: String,
        /// Which platforms the archive does have, as a parenthesized note.
        available: String,
    },

    /// The shared library could not be loaded.
    #[error("{}: cannot load `{member}`: {}", fmu.display(), with_causes(source))]
    LoadLibrary {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The member that was loaded.
        member: String,
        /// What the dynamic loader said.
        #[source]
        source: libloading::Error,
    },

    /// The shared library does not export one of the FMI 2.0 (or FMI 3.0 common and
    /// Co-Simulation) functions.
    #[error("{}: `{member}` does not export `{symbol}`", fmu.display())]
    MissingSymbol {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// The library member.
        member: String,
        /// The missing function.
        symbol: &'static str,
    },

    /// `fmi2Instantiate` or `fmi3InstantiateCoSimulation` returned NULL (a GUID or
    /// token mismatch, for instance).
    #[error("{instance}: {call} failed ({message})")]
    Instantiate {
        /// The function, `fmi2Instantiate` or `fmi3Instantiate...`.
        call: &'static str,
        /// The instance name.
        instance: String,
        /// The FMU's last log message, or a hint.
        message: String,
    },

    /// An FMI call returned `fmi2Discard`, `fmi2Error`, `fmi2Fatal` or `fmi2Pending`.
    #[error("{instance}: {call} returned {}{}: {message}", status.named_for(call), at_time(*time_ns))]
    Fmi {
        /// The instance name.
        instance: String,
        /// The FMI function, e.g. `fmi2DoStep`.
        call: &'static str,
        /// The returned status.
        status: Status,
        /// The communication point at which it happened, if during the run.
        time_ns: Option<i64>,
        /// The FMU's own log message for the failure, or a hint.
        message: String,
    },

    /// The discrete states still needed an update after `updates` updates in a row
    /// (an event iteration that does not settle).
    #[error(
        "{instance}: the event iteration did not settle after {updates} {call} calls{}",
        at_time(*time_ns)
    )]
    EventIteration {
        /// The instance name.
        instance: String,
        /// `fmi2NewDiscreteStates` or `fmi3UpdateDiscreteStates`.
        call: &'static str,
        /// How many updates were made.
        updates: usize,
        /// The time of the event, if during the run.
        time_ns: Option<i64>,
    },

    /// `cosim linearize` cannot linearize the FMU (as asked).
    #[error("{}: linearize: {message}", fmu.display())]
    Linearize {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// Why not.
        message: String,
    },

    /// An argument could not be used (`cosim linearize --at`, say).
    #[error("{option} `{value}`: {message}")]
    Argument {
        /// The option, e.g. `--at`.
        option: &'static str,
        /// The value given.
        value: String,
        /// What is wrong with it.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// An error and its causes, `outer: inner: ...`: libloading's "dlopen failed" carries
/// `dlerror()`'s text as its cause.
pub fn with_causes(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let more = c.to_string();
        if !text.contains(&more) {
            text.push_str(": ");
            text.push_str(&more);
        }
        cause = c.source();
    }
    text
}

/// Renders `" at t = 1.24 s"` for a communication point, or nothing.
fn at_time(time_ns: Option<i64>) -> String {
    match time_ns {
        Some(ns) => format!(" at t = {} s", crate::time::format_seconds(ns)),
        None => String::new(),
    }
}

impl Error {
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
            Error::Fmi {
                instance,
                call,
                status,
                time_ns: None,
                message,
            } => Error::Fmi {
                instance,
                call,
                status,
                time_ns: Some(time_ns),
                message,
            },
            Error::EventIteration {
                instance,
                call,
                updates,
                time_ns: None,
            } => Error::EventIteration {
                instance,
                call,
                updates,
                time_ns: Some(time_ns),
            },
            other => other,
        }
    }
}
