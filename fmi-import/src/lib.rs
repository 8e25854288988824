//! Importing FMI 2.0 and FMI 3.0 FMUs: unpack, check, parse, load, instantiate and
//! drive them, for Co-Simulation and Model Exchange, through one safe [`Instance`]
//! type for both standards.
//!
//! ```
//! use fmi_import::{Experiment, Fmu, Interface, StepResult};
//!
//! # fn main() -> fmi_import::Result<()> {
//! // A Modelica Reference FMU (FMI 3.0; the FMI 2.0 build works the same).
//! let path = std::path::Path::new("../../shared/reference-fmus/fmi3/BouncingBall.fmu");
//! let fmu = Fmu::open(path)?;
//! let md = fmu.model_description();
//! let (_, h) = md.variable("h").expect("BouncingBall has a height h");
//! let h = h.value_reference;
//!
//! let mut ball = fmu.instantiate("ball", Interface::CoSimulation, false)?;
//! ball.set_up_experiment(Experiment { start: 0.0, stop: Some(1.0), tolerance: None })?;
//! ball.enter_initialization_mode()?;
//! ball.exit_initialization_mode()?;
//! let mut height = [0.0];
//! ball.get_float64(&[h], &mut height)?;
//! assert_eq!(height[0], 1.0);
//! for k in 0..100 {
//!     let t = k as f64 * 0.01;
//!     assert_eq!(ball.do_step(t, 0.01)?, StepResult::Completed);
//! }
//! ball.get_float64(&[h], &mut height)?;
//! assert!(height[0] < 1.0, "the ball has fallen and bounced");
//! ball.terminate()?;
//! # Ok(())
//! # }
//! ```
//!
//! # Steps
//!
//! 1. [`unpack`] extracts the archive into a temporary directory (see [`Limits`]:
//!    unsafe names, links, sizes and member counts are refused, not skipped) and parses
//!    `modelDescription.xml` into a [`ModelDescription`] (either standard's XML).
//!    [`inspect`] does the same checks without extracting: all that `cosim info`
//!    needs.
//! 2. [`UnpackedFmu::load`] checks that the FMU supports Co-Simulation, that
//!    `binaries/<platform>/<modelIdentifier>.<ext>` exists ([`PLATFORM`]), loads it privately (`RTLD_LOCAL`), binds the common and
//!    Co-Simulation functions (failing with the first missing one, as FMPy does) and
//!    checks that the binary reports its standard's version. FMI 3.0 FMUs with Clock
//!    variables are refused: neither event mode nor clocks are used.
//! 3. [`Fmu::instantiate`] creates an [`Instance`] for Co-Simulation or Model Exchange
//!    (whose functions are bound then, so that a binary without them still loads for
//!    Co-Simulation), with the GUID or instantiation token of the XML.
//!
//! [`linearize`](linearize::linearize) linearizes an FMU at an operating point from
//! its directional derivatives; [`info`] describes one.
//!
//! # One instance for both standards
//!
//! [`Instance`] is written once. What FMI 2.0 and 3.0 spell differently (the bound
//! function tables, built from the vocabularies' one lists [`fmi2::fmi2_functions!`]
//! and [`fmi3::fmi3_functions!`]; the call names; status codes; argument
//! conventions) is the private `Standard` trait's, implemented once per standard. All
//! unsafe code is in the private `standard`, `library`, `log` and `instance` modules;
//! everything public is safe.
//!
//! # Why libloading directly, and not the `fmi-rs` crate
//!
//! `fmi-rs` 0.3 builds here and has a complete FMI 2.0 binding, but this crate uses
//! `libloading` (and `quick-xml` and `zip`, which `fmi-rs` itself is built on) directly,
//! for four reasons:
//!
//! - **Unpacking.** `fmi-rs` extracts with `ZipFile::enclosed_name`, which silently
//!   skips unsafe names instead of refusing the archive, does not refuse symbolic links,
//!   and has no size or member-count limits.
//! - **Logging.** Its logger formats the variadic message in a small C shim that
//!   stores the Rust callback in a process-wide `static`: two FMUs (or two importers in
//!   one process) share it. Here each instance has its own boxed log sink, passed as
//!   the callback environment.
//! - **Status handling.** Its methods return the raw `fmi2Status`; here a status
//!   becomes a `Result` in one place, and the instance tracks its state so that `Drop`
//!   terminates and frees correctly, and never calls anything after a Fatal status.
//! - **Weight.** It pulls in a templating engine, a second XML parser, CSV, URL, a C
//!   build (`cc`) and more, for the ~40 lines of symbol binding that are actually
//!   needed.

mod archive;
pub mod error;
pub mod info;
mod instance;
mod library;
pub mod linearize;
mod log;
pub mod model_description;
mod names;
mod standard;
pub mod time;
mod types;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use library::{Library, LoadFailure};

pub use archive::{Limits, open_input, read_input_text};
pub use instance::{Experiment, Instance, StepResult};
pub use model_description::{
    Causality, CoSimulation, DefaultExperiment, Dimension, Initial, LogCategory, ModelDescription,
    ModelExchange, Unknown, Value, ValueKind, VarType, Variability, Variable,
};
pub use standard::EventInfo;
pub use types::push_hex;
pub use types::{hex, parse_hex};

pub use error::{Error, Result};
pub use names::did_you_mean;

/// Where an FMU keeps the binary for this build's platform:
/// `binaries/<directory>/<modelIdentifier>.<extension>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform {
    /// The FMI 2.0 platform directory (`linux64`).
    pub fmi2: &'static str,
    /// The FMI 3.0 platform tuple (`x86_64-linux`).
    pub fmi3: &'static str,
    /// The shared-library extension (`so`).
    pub extension: &'static str,
}

impl Platform {
    /// The directory of the binaries of `binaries/` for FMI 3.0 (`fmi3`) or 2.0.
    pub fn directory(&self, fmi3: bool) -> &'static str {
        if fmi3 { self.fmi3 } else { self.fmi2 }
    }
}

/// Defines [`PLATFORM`] for each `(target_os, target_arch)` listed, and as the last
/// line says on any other target.
macro_rules! platforms {
    ($(($os:literal, $arch:literal) => $fmi2:literal, $fmi3:literal, $extension:literal;)*
     else => $other2:literal, $other3:literal, $other_extension:literal;) => {
        $(
            /// This build's platform.
            #[cfg(all(target_os = $os, target_arch = $arch))]
            pub const PLATFORM: Platform = Platform {
                fmi2: $fmi2,
                fmi3: $fmi3,
                extension: $extension,
            };
        )*
        /// This build's platform.
        #[cfg(not(any($(all(target_os = $os, target_arch = $arch)),*)))]
        pub const PLATFORM: Platform = Platform {
            fmi2: $other2,
            fmi3: $other3,
            extension: $other_extension,
        };
    };
}

platforms! {
    ("linux", "x86_64") => "linux64", "x86_64-linux", "so";
    ("linux", "aarch64") => "linux64", "aarch64-linux", "so";
    ("macos", "x86_64") => "darwin64", "x86_64-darwin", "dylib";
    ("macos", "aarch64") => "darwin64", "aarch64-darwin", "dylib";
    ("windows", "x86_64") => "win64", "x86_64-windows", "dll";
    else => "linux32", "x86-linux", "so";
}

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
        // One binary: Co-Simulation's, else Model Exchange's (an FMU with both and
        // two binaries runs as Co-Simulation).
        let identifier = match (&md.co_simulation, &md.model_exchange) {
            (Some(cs), _) => cs.model_identifier.clone(),
            (None, Some(me)) => me.model_identifier.clone(),
            (None, None) => {
                let reason = if md.scheduled_execution.is_some() {
                    "not a Co-Simulation or Model Exchange FMU (it supports Scheduled \
                     Execution only)"
                } else {
                    "not a Co-Simulation or Model Exchange FMU (no <CoSimulation> or \
                     <ModelExchange> element)"
                };
                return Err(Error::Unsupported {
                    fmu,
                    reason: reason.to_string(),
                });
            }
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
        let (platform, extension) = (PLATFORM.directory(fmi3), PLATFORM.extension);
        let member = format!("binaries/{platform}/{identifier}.{extension}");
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
            LoadFailure::Open(source) => Error::LoadLibrary {
                fmu: fmu.clone(),
                member: member.clone(),
                source,
            },
            LoadFailure::MissingSymbol(symbol) => Error::MissingSymbol {
                fmu: fmu.clone(),
                member: member.clone(),
                symbol,
            },
        };
        let co_simulation = md.co_simulation.is_some();
        let library = Library::load(&binary, Arc::clone(&directory), fmi3, co_simulation)
            .map_err(load_error)?;
        library
            .standard()
            .check_binary(&member)
            .map_err(|reason| Error::Unsupported {
                fmu: fmu.clone(),
                reason,
            })?;
        let resources = directory.path().join("resources");
        Ok(Fmu {
            warnings: self.warnings,
            path: self.path,
            resource_uri: library.standard().resource_location(&resources),
            model_identifier: identifier,
            model_description: Arc::new(self.model_description),
            library: Arc::new(library),
        })
    }
}

/// A loaded FMI 2.0 or FMI 3.0 FMU, ready to instantiate.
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
    /// The `modelIdentifier` of the binary loaded.
    model_identifier: String,
    model_description: Arc<ModelDescription>,
    library: Arc<Library>,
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
        self.model_description.is_fmi3()
    }

    /// Instantiates for `interface`: `fmi2Instantiate` with the GUID from
    /// `modelDescription.xml`, or `fmi3InstantiateCoSimulation` (no event mode, no
    /// early return, no intermediate update) or `fmi3InstantiateModelExchange` with the
    /// instantiation token. A NULL result (a GUID mismatch, for instance) is
    /// [`Error::Instantiate`] with the FMU's own message. `logging_on` enables the
    /// FMU's debug logging.
    ///
    /// Model Exchange needs `<ModelExchange>` with the `modelIdentifier` of the binary
    /// loaded (one binary for both interfaces); its functions are bound now.
    pub fn instantiate(
        &self,
        name: &str,
        interface: Interface,
        logging_on: bool,
    ) -> Result<Instance> {
        let md = &self.model_description;
        if interface == Interface::CoSimulation && md.co_simulation.is_none() {
            return Err(Error::Unsupported {
                fmu: self.path.clone(),
                reason: "the FMU does not declare Co-Simulation (no <CoSimulation> element)".into(),
            });
        }
        if interface == Interface::ModelExchange {
            let unsupported = |reason: String| Error::Unsupported {
                fmu: self.path.clone(),
                reason,
            };
            let Some(me) = &md.model_exchange else {
                return Err(unsupported(
                    "the FMU does not declare Model Exchange (no <ModelExchange> element)".into(),
                ));
            };
            if me.model_identifier != self.model_identifier {
                return Err(unsupported(format!(
                    "its Model Exchange binary `{}` differs from the Co-Simulation one; only \
                     FMUs with one binary for both are supported",
                    me.model_identifier
                )));
            }
        }
        Instance::instantiate(
            Arc::clone(&self.library),
            interface,
            [name, &md.guid, &self.resource_uri],
            logging_on,
        )
    }
}

/// The interface an instance is created for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Model Exchange: the importer integrates the FMU's equations.
    ModelExchange,
    /// Co-Simulation: the FMU steps itself.
    CoSimulation,
}

impl Interface {
    /// `"ModelExchange"` or `"CoSimulation"`, as the XML elements are named.
    pub fn as_str(self) -> &'static str {
        match self {
            Interface::ModelExchange => "ModelExchange",
            Interface::CoSimulation => "CoSimulation",
        }
    }

    /// `"Model Exchange"` or `"Co-Simulation"`, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_codes_round_trip() {
        for raw in 0..6 {
            assert_eq!(Status::from_raw(raw).raw(), raw);
        }
        assert_eq!(Status::from_raw(42), Status::Error);
        assert_eq!(Status::Discard.to_string(), "fmi2Discard");
    }
}
