//! Importing FMI 2.0 and FMI 3.0 Co-Simulation FMUs: unpack, parse, load,
//! instantiate.
//!
//! # Why libloading directly, and not the `fmi-rs` crate
//!
//! `fmi-rs` 0.3 builds here and has a complete FMI 2.0 binding, but this master uses
//! `libloading` (and `quick-xml` and `zip`, which `fmi-rs` itself is built on) directly,
//! for four reasons:
//!
//! - **Unpacking.** `fmi-rs` extracts with `ZipFile::enclosed_name`, which silently
//!   skips unsafe names instead of refusing the archive, does not refuse symbolic links,
//!   and has no size or member-count limits. The issue asks for all of those.
//! - **Logging.** Its logger formats the variadic message in a small C shim that
//!   stores the Rust callback in a process-wide `static`: two FMUs (or two masters in
//!   one process) share it. Here each instance has its own boxed log sink, passed as
//!   `componentEnvironment`.
//! - **Status handling.** Its methods return the raw `fmi2Status`; the wrapper here
//!   turns it into a `Result` in one place and tracks the instance state so that `Drop`
//!   terminates and frees correctly, and never calls anything after `fmi2Fatal`.
//! - **Weight.** It pulls in a templating engine, a second XML parser, CSV, URL, a C
//!   build (`cc`) and more, on a 2-core machine, for the ~40 lines of symbol binding
//!   that are actually needed.
//!
//! All unsafe code is in the private `ffi` (FMI 2.0) and `ffi3` (FMI 3.0) modules;
//! everything public is safe.
//!
//! # FMI 3.0
//!
//! The same steps take an FMI 3.0 FMU: the reader sees `fmiVersion="3.0"` and reads
//! the FMI 3.0 elements (`model_description3.rs`), [`UnpackedFmu::load`] takes the
//! binary from `binaries/<platform tuple>/` ([`PLATFORM3`]) and binds the common and
//! Co-Simulation functions of [`fmi3::fmi3_functions!`], and
//! [`Fmu::instantiate_co_simulation`] gives a [`CoSimInstance`], the one type the
//! master drives for either standard. Refused at load, with the reason: an FMU
//! without `<CoSimulation>` (Model Exchange or Scheduled Execution only) and one with
//! Clock variables (this master uses neither event mode nor clocks). FMU states
//! (`--save-state`, `--resume`) go through [`CoSimInstance::serialize_state`];
//! `cosim linearize` through [`Fmu::instantiate_model_exchange3`].
//!
//! # Steps
//!
//! 1. [`unpack`] extracts the archive into a temporary directory (see [`Limits`]) and
//!    parses `modelDescription.xml` into a [`ModelDescription`]. This is all that
//!    `cosim info` needs.
//! 2. [`UnpackedFmu::load`] checks that the FMU supports Co-Simulation, that
//!    `binaries/<platform>/<modelIdentifier>.<ext>` exists, loads it privately
//!    (`RTLD_LOCAL`), binds every FMI 2.0 function and checks `fmi2GetVersion`
//!    (FMI 3.0: see below).
//! 3. [`Fmu::instantiate`] calls `fmi2Instantiate` with the GUID from the XML and
//!    returns an [`Instance`]; [`Fmu::instantiate_model_exchange`] does the same for
//!    Model Exchange (for an FMU that declares both interfaces in one binary).

mod archive;
mod cosim_instance;
pub mod error;
mod ffi;
mod ffi3;
pub mod info;
pub mod linearize;
pub mod model_description;
mod names;
pub mod time;
mod types;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use archive::{Limits, open_input, read_input_text};
pub use cosim_instance::{CoSimInstance, StepResult};
pub use ffi::{EventInfo, Instance, InterfaceType};
pub use ffi3::{Instance3, StepEnd};
pub use model_description::{
    Causality, CoSimulation, DefaultExperiment, Dimension, Initial, LogCategory, ModelDescription,
    ModelExchange, ScalarVariable, Unknown, Value, ValueKind, VarType, Variability,
};
pub use types::push_hex;
pub use types::{hex, parse_hex};

pub use error::{Error, Result};
pub use names::did_you_mean;

/// The FMI platform directory and library extension of this build.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("linux64", "so");
/// The FMI platform directory and library extension of this build.
#[cfg(all(target_os = "macos", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("darwin64", "dylib");
/// The FMI platform directory and library extension of this build.
#[cfg(all(target_os = "windows", target_pointer_width = "64"))]
pub const PLATFORM: (&str, &str) = ("win64", "dll");
/// The FMI platform directory and library extension of this build.
#[cfg(not(any(
    all(target_os = "linux", target_pointer_width = "64"),
    all(target_os = "macos", target_pointer_width = "64"),
    all(target_os = "windows", target_pointer_width = "64")
)))]
pub const PLATFORM: (&str, &str) = ("linux32", "so");

/// The FMI 3.0 platform tuple directory and library extension of this build.
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
pub const PLATFORM3: (&str, &str) = ("x86_64-linux", "so");
/// The FMI 3.0 platform tuple directory and library extension of this build.
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
pub const PLATFORM3: (&str, &str) = ("aarch64-linux", "so");
/// The FMI 3.0 platform tuple directory and library extension of this build.
#[cfg(all(target_os = "macos", target_arch = "x86_64"))]
pub const PLATFORM3: (&str, &str) = ("x86_64-darwin", "dylib");
/// The FMI 3.0 platform tuple directory and library extension of this build.
#[cfg(all(target_os = "macos", target_arch = "aarch64"))]
pub const PLATFORM3: (&str, &str) = ("aarch64-darwin", "dylib");
/// The FMI 3.0 platform tuple directory and library extension of this build.
#[cfg(all(target_os = "windows", target_arch = "x86_64"))]
pub const PLATFORM3: (&str, &str) = ("x86_64-windows", "dll");
/// The FMI 3.0 platform tuple directory and library extension of this build.
#[cfg(not(any(
    all(target_os = "linux", target_arch = "x86_64"),
    all(target_os = "linux", target_arch = "aarch64"),
    all(target_os = "macos", target_arch = "x86_64"),
    all(target_os = "macos", target_arch = "aarch64"),
    all(target_os = "windows", target_arch = "x86_64")
)))]
pub const PLATFORM3: (&str, &str) = ("x86-linux", "so");

/// An `fmi2Status` (or the `fmi3Status` of the same value: see
/// [`named_for`](Status::named_for)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning`: logged; the run continues.
    Warning,
    /// `fmi2Discard`: the step could not be completed.
    Discard,
    /// `fmi2Error`: the instance is unusable.
    Error,
    /// `fmi2Fatal`: every instance of the FMU is unusable.
    Fatal,
    /// `fmi2Pending`: an asynchronous step is running (never requested here).
    Pending,
}

impl Status {
    /// Maps the C value; an unknown value is treated as `fmi2Error`.
    pub fn from_raw(raw: i32) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => Status::Error,
        }
    }

    /// The C value.
    pub fn raw(self) -> i32 {
        match self {
            Status::Ok => 0,
            Status::Warning => 1,
            Status::Discard => 2,
            Status::Error => 3,
            Status::Fatal => 4,
            Status::Pending => 5,
        }
    }
}

impl Status {
    /// The status as the standard of `call` spells it: `fmi3Error` for an `fmi3*`
    /// call, `fmi2Error` otherwise.
    pub fn named_for(self, call: &str) -> String {
        let name = self.to_string();
        if call.starts_with("fmi3") {
            name.replacen("fmi2", "fmi3", 1)
        } else {
            name
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        })
    }
}

/// One message from an FMU's logger callback (or a note from this crate about a
/// call that returned `fmi2Warning` without logging, with category `cosim`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// The status the FMU attached to the message.
    pub status: Status,
    /// The log category.
    pub category: String,
    /// The text.
    pub message: String,
}

/// An extracted FMU with its parsed model description; no code loaded yet.
#[derive(Debug)]
pub struct UnpackedFmu {
    path: PathBuf,
    directory: tempfile::TempDir,
    model_description: ModelDescription,
    warnings: Vec<String>,
}

/// How an FMU is opened: the safety limits of its archive, and the name its temporary
/// directory starts with (followed by the process id and a random part, so that a
/// program can recognize, and remove, what a killed run of its own left behind).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OpenOptions {
    /// The archive's limits.
    pub limits: Limits,
    /// The prefix of the temporary directory the archive is extracted into.
    pub unpack_prefix: &'static str,
}

impl Default for OpenOptions {
    /// The default [`Limits`], directories `fmi-import-<pid>-*`.
    fn default() -> Self {
        OpenOptions {
            limits: Limits::default(),
            unpack_prefix: "fmi-import-",
        }
    }
}

/// Extracts `path` into a fresh temporary directory (see [`OpenOptions`]) and parses
/// its `modelDescription.xml`.
pub fn unpack(path: &Path, options: &OpenOptions) -> Result<UnpackedFmu> {
    let directory = tempfile::Builder::new()
        .prefix(&format!("{}{}-", options.unpack_prefix, std::process::id()))
        .tempdir()
        .map_err(|e| Error::io(std::env::temp_dir(), e))?;
    let (_, warnings) = archive::extract(path, directory.path(), &options.limits)?;
    let xml_path = directory.path().join("modelDescription.xml");
    if !xml_path.is_file() {
        return Err(Error::MissingModelDescription {
            fmu: path.to_owned(),
        });
    }
    let bytes = std::fs::read(&xml_path).map_err(|e| Error::io(&xml_path, e))?;
    let model_description = parse_model_description(path, bytes)?;
    Ok(UnpackedFmu {
        path: path.to_owned(),
        directory,
        model_description,
        warnings,
    })
}

/// Parses the bytes of an FMU's `modelDescription.xml` (UTF-8, a byte-order mark
/// allowed).
fn parse_model_description(path: &Path, bytes: Vec<u8>) -> Result<ModelDescription> {
    let xml = String::from_utf8(bytes).map_err(|e| Error::ModelDescription {
        fmu: path.to_owned(),
        message: format!("not UTF-8 (byte {})", e.utf8_error().valid_up_to()),
    })?;
    let xml = xml.strip_prefix('\u{feff}').unwrap_or(&xml);
    ModelDescription::parse(path, xml)
}

/// An FMU's parsed model description and the platforms it has binaries for, read
/// straight from the archive: nothing is extracted, but the archive is checked exactly
/// as [`unpack`] checks it (its warnings are [`inspect_warnings`]'s). What `cosim info`
/// needs.
pub fn inspect(path: &Path, limits: &Limits) -> Result<(ModelDescription, Vec<String>)> {
    inspect_warnings(path, limits).map(|(md, platforms, _)| (md, platforms))
}

/// [`inspect`], with what the archive check accepted but is worth saying.
pub fn inspect_warnings(
    path: &Path,
    limits: &Limits,
) -> Result<(ModelDescription, Vec<String>, Vec<String>)> {
    let mut checked = archive::open_checked(path, limits)?;
    let bytes = archive::read_member(path, &mut checked, "modelDescription.xml", limits)?
        .ok_or_else(|| Error::MissingModelDescription {
            fmu: path.to_owned(),
        })?;
    let warnings = std::mem::take(&mut checked.warnings);
    Ok((
        parse_model_description(path, bytes)?,
        checked.platforms(),
        warnings,
    ))
}

impl UnpackedFmu {
    /// The `.fmu` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What unpacking accepted but is worth saying: a member stored twice with the
    /// same bytes, say.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The parsed model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// The temporary directory the archive was extracted into.
    pub fn directory(&self) -> &Path {
        self.directory.path()
    }

    /// The platforms the archive has binaries for (`binaries/*`).
    pub fn platforms(&self) -> Vec<String> {
        let mut platforms: Vec<String> = std::fs::read_dir(self.directory().join("binaries"))
            .map(|entries| {
                entries
                    .filter_map(|e| e.ok())
                    .filter(|e| e.path().is_dir())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        platforms.sort();
        platforms
    }

    /// Checks Co-Simulation support and the platform binary, loads it privately and
    /// binds all FMI 2.0 (or FMI 3.0 common and Co-Simulation) functions.
    pub fn load(self) -> Result<Fmu> {
        let fmu = self.path.clone();
        let md = &self.model_description;
        let Some(cs) = &md.co_simulation else {
            let mut others = Vec::new();
            if md.model_exchange.is_some() {
                others.push("Model Exchange");
            }
            if md.scheduled_execution.is_some() {
                others.push("Scheduled Execution");
            }
            let reason = if others.is_empty() {
                "not a Co-Simulation FMU (no <CoSimulation> element)".to_string()
            } else {
                format!(
                    "not a Co-Simulation FMU (it supports {} only)",
                    others.join(" and ")
                )
            };
            return Err(Error::Unsupported { fmu, reason });
        };
        let fmi3 = md.is_fmi3();
        if fmi3 {
            let clocks: Vec<&str> = md
                .variables
                .iter()
                .filter(|v| v.var_type.kind() == ValueKind::Clock)
                .map(|v| v.name.as_str())
                .collect();
            if !clocks.is_empty() {
                return Err(Error::Unsupported {
                    fmu,
                    reason: format!(
                        "it has Clock variables ({}); this master runs FMI 3.0 \
                         Co-Simulation without clocks or event mode",
                        clocks
                            .iter()
                            .map(|c| format!("`{c}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
        }
        let (platform, extension) = if fmi3 { PLATFORM3 } else { PLATFORM };
        let member = format!("binaries/{platform}/{}.{extension}", cs.model_identifier);
        let binary = self.directory.path().join(&member);
        if !binary.is_file() {
            let others = self.platforms();
            let available = if others.is_empty() {
                " (the archive has no binaries)".to_string()
            } else {
                format!(" (the archive has binaries for {})", others.join(", "))
            };
            return Err(Error::MissingBinary {
                fmu,
                member,
                available,
            });
        }
        let directory = Arc::new(self.directory);
        let load_error = |failure| match failure {
            ffi::LoadFailure::Open(source) => Error::LoadLibrary {
                fmu: fmu.clone(),
                member: member.clone(),
                source,
            },
            ffi::LoadFailure::MissingSymbol(symbol) => Error::MissingSymbol {
                fmu: fmu.clone(),
                member: member.clone(),
                symbol,
            },
        };
        let resources = directory.path().join("resources");
        if fmi3 {
            let library =
                ffi3::Library3::load(&binary, Arc::clone(&directory)).map_err(load_error)?;
            let version = library.version();
            if !version.starts_with("3.") {
                return Err(Error::Unsupported {
                    fmu,
                    reason: format!(
                        "`{member}` reports fmi3GetVersion() = \"{version}\", not \"3.0\""
                    ),
                });
            }
            let mut resource_path = std::path::absolute(&resources)
                .unwrap_or(resources)
                .to_string_lossy()
                .into_owned();
            resource_path.push(std::path::MAIN_SEPARATOR);
            return Ok(Fmu {
                warnings: self.warnings,
                path: self.path,
                resource_uri: resource_path,
                model_description: Arc::new(self.model_description),
                library: Loaded::Fmi3(Arc::new(library)),
            });
        }
        let library = ffi::Library::load(&binary, Arc::clone(&directory)).map_err(load_error)?;
        let version = library.version();
        if version != "2.0" {
            return Err(Error::Unsupported {
                fmu,
                reason: format!("`{member}` reports fmi2GetVersion() = \"{version}\", not \"2.0\""),
            });
        }
        let platform = library.types_platform();
        if platform != "default" {
            return Err(Error::Unsupported {
                fmu,
                reason: format!(
                    "`{member}` reports fmi2GetTypesPlatform() = \"{platform}\", not \"default\""
                ),
            });
        }
        Ok(Fmu {
            warnings: self.warnings,
            path: self.path,
            resource_uri: file_uri(&resources),
            model_description: Arc::new(self.model_description),
            library: Loaded::Fmi2(Arc::new(library)),
        })
    }
}

/// The loaded binary, of either standard.
enum Loaded {
    Fmi2(Arc<ffi::Library>),
    Fmi3(Arc<ffi3::Library3>),
}

/// A loaded FMI 2.0 or FMI 3.0 Co-Simulation FMU, ready to instantiate.
///
/// Every `Fmu` is its own copy: opening the same file twice unpacks and loads it
/// twice, so even an FMU with global state cannot couple two instances.
pub struct Fmu {
    path: PathBuf,
    /// What loading accepted but is worth saying (an archive member stored twice).
    warnings: Vec<String>,
    /// FMI 2.0: the `file:` URI of `resources`; FMI 3.0: its native path, ending in
    /// a separator.
    resource_uri: String,
    model_description: Arc<ModelDescription>,
    library: Loaded,
}

impl fmt::Debug for Fmu {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("model_name", &self.model_description.model_name)
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// [`unpack`] with the default [`Limits`], then [`UnpackedFmu::load`].
    pub fn open(path: &Path) -> Result<Fmu> {
        Fmu::open_with(path, &OpenOptions::default())
    }

    /// [`unpack`] with `options`, then [`UnpackedFmu::load`].
    pub fn open_with(path: &Path, options: &OpenOptions) -> Result<Fmu> {
        unpack(path, options)?.load()
    }

    /// The `.fmu` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What loading accepted but is worth saying: an archive member stored twice
    /// with the same bytes, say.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The parsed model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// A shared handle to the model description.
    pub fn model_description_arc(&self) -> Arc<ModelDescription> {
        Arc::clone(&self.model_description)
    }

    /// The `file:` URI (FMI 2.0) or native path (FMI 3.0) of the unpacked
    /// `resources` directory, as passed to the FMU.
    pub fn resource_uri(&self) -> &str {
        &self.resource_uri
    }

    /// Whether it is an FMI 3.0 FMU.
    pub fn is_fmi3(&self) -> bool {
        matches!(self.library, Loaded::Fmi3(_))
    }

    fn fmi2_library(&self, what: &str) -> Result<&Arc<ffi::Library>> {
        match &self.library {
            Loaded::Fmi2(library) => Ok(library),
            Loaded::Fmi3(_) => Err(Error::Unsupported {
                fmu: self.path.clone(),
                reason: format!("it is an FMI 3.0 FMU, and {what} supports FMI 2.0 only"),
            }),
        }
    }

    /// `fmi2Instantiate` for Co-Simulation, with the GUID from `modelDescription.xml`.
    /// A NULL result (a GUID mismatch, for instance) is [`Error::Instantiate`] with the
    /// FMU's own message. `logging_on` enables the FMU's debug logging. FMI 2.0 only
    /// ([`instantiate_co_simulation`](Self::instantiate_co_simulation) takes both).
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<Instance> {
        Instance::instantiate(
            Arc::clone(self.fmi2_library("this FMI 2.0 instance")?),
            name,
            &self.model_description.guid,
            &self.resource_uri,
            logging_on,
        )
    }

    /// A Co-Simulation instance of either standard: `fmi2Instantiate`, or
    /// `fmi3InstantiateCoSimulation` with the instantiation token (no event mode, no
    /// early return, no intermediate update).
    pub fn instantiate_co_simulation(&self, name: &str, logging_on: bool) -> Result<CoSimInstance> {
        let md = &self.model_description;
        Ok(match &self.library {
            Loaded::Fmi2(library) => CoSimInstance::Fmi2(Instance::instantiate(
                Arc::clone(library),
                name,
                &md.guid,
                &self.resource_uri,
                logging_on,
            )?),
            Loaded::Fmi3(library) => CoSimInstance::Fmi3(ffi3::Instance3::instantiate(
                Arc::clone(library),
                name,
                &md.guid,
                &self.resource_uri,
                logging_on,
            )?),
        })
    }

    /// `fmi3InstantiateModelExchange` of an FMI 3.0 FMU, as a [`CoSimInstance`]
    /// (whose [`as_fmi3`](CoSimInstance::as_fmi3) reaches the Model Exchange calls).
    /// The FMU must declare `<ModelExchange>` with the same `modelIdentifier` as
    /// `<CoSimulation>` (the binary loaded).
    pub fn instantiate_model_exchange3(&self, name: &str) -> Result<CoSimInstance> {
        let md = &self.model_description;
        let unsupported = |reason: String| Error::Unsupported {
            fmu: self.path.clone(),
            reason,
        };
        let Loaded::Fmi3(library) = &self.library else {
            return Err(unsupported("it is not an FMI 3.0 FMU".into()));
        };
        let Some(me) = &md.model_exchange else {
            return Err(unsupported(
                "the FMU does not declare Model Exchange (no <ModelExchange> element)".into(),
            ));
        };
        if md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str())
            != Some(me.model_identifier.as_str())
        {
            return Err(unsupported(format!(
                "its Model Exchange binary `{}` differs from the Co-Simulation one; only FMUs \
                 with one binary for both are supported",
                me.model_identifier
            )));
        }
        Ok(CoSimInstance::Fmi3(
            ffi3::Instance3::instantiate_model_exchange(
                Arc::clone(library),
                name,
                &md.guid,
                &self.resource_uri,
            )?,
        ))
    }

    /// `fmi2Instantiate` for Model Exchange. The FMU must declare `<ModelExchange>`
    /// with the same `modelIdentifier` as `<CoSimulation>` (one binary for both, which
    /// is the binary loaded); the Model Exchange functions are bound now.
    pub fn instantiate_model_exchange(&self, name: &str, logging_on: bool) -> Result<Instance> {
        let md = &self.model_description;
        let unsupported = |reason: String| Error::Unsupported {
            fmu: self.path.clone(),
            reason,
        };
        let Some(me) = &md.model_exchange else {
            return Err(unsupported(
                "the FMU does not declare Model Exchange (no <ModelExchange> element)".into(),
            ));
        };
        let cs_identifier = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str());
        if cs_identifier != Some(me.model_identifier.as_str()) {
            return Err(unsupported(format!(
                "its Model Exchange binary `{}` differs from the Co-Simulation one; only FMUs \
                 with one binary for both are supported",
                me.model_identifier
            )));
        }
        Instance::instantiate_as(
            Arc::clone(self.fmi2_library("Model Exchange")?),
            InterfaceType::ModelExchange,
            name,
            &md.guid,
            &self.resource_uri,
            logging_on,
        )
    }
}

/// A `file:///` URI for an absolute path, percent-encoding everything but unreserved
/// characters and `/`.
fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let text = absolute.to_string_lossy().replace('\\', "/");
    let mut uri = String::from("file://");
    if !text.starts_with('/') {
        uri.push('/');
    }
    for byte in text.bytes() {
        if byte.is_ascii_alphanumeric() || b"-._~/".contains(&byte) || byte == b':' {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_are_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/srv/a b/résources")),
            "file:///srv/a%20b/r%C3%A9sources"
        );
    }

    #[test]
    fn status_codes_round_trip() {
        for raw in 0..6 {
            assert_eq!(Status::from_raw(raw).raw(), raw);
        }
        assert_eq!(Status::from_raw(42), Status::Error);
        assert_eq!(Status::Discard.to_string(), "fmi2Discard");
    }
}
