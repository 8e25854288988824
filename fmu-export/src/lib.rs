//! The FMI 2.0 and FMI 3.0 export layer: the C ABIs, the state machine, logging and
//! status mapping, written once and shared by every model of the workspace.
//!
//! A model implements [`FmuModel`]: its [`ModelInfo`], its variable table (the single
//! source for value references, get/set dispatch, `modelDescription.xml` and the GUID),
//! and its equations. The model crate then invokes [`export_fmi2!`] once, which defines
//! every `fmi2*` function of the FMI 2.0 common and Co-Simulation interfaces (and the
//! Model Exchange ones) as `extern "C"` symbols that forward to this crate.
//!
//! The layers, from the outside in:
//!
//! - [`ffi2`]: the `unsafe` code (besides the logger's call of the importer's callback).
//!   Every exported function has the same shape: check the component and pointer
//!   arguments, `catch_unwind`, call a safe method of [`Instance`] that returns `Result`,
//!   and map the result to an `fmi2Status` in one place.
//! - [`Instance`]: one heap object per `fmi2Instantiate`, holding the model, the state
//!   machine state, the simulation time and the logger. Every call is checked against the
//!   FMI 2.0 state machine ([`Function::allowed_in`]); an illegal call is logged and
//!   rejected with `fmi2Error` and changes nothing.
//! - The model: plain Rust that never sees a pointer.
//!
//! There are no globals: two instances, or two FMUs in one process, share nothing.
//!
//! ```
//! use fmu_export::{FmuModel, StepError};
//! use model_description::*;
//!
//! /// dx/dt = -k x, integrated exactly.
//! struct Decay { x: f64, k: f64 }
//!
//! static VARIABLES: &[ScalarVariable<Decay>] = &[
//!     ScalarVariable {
//!         name: "k",
//!         description: "decay rate",
//!         causality: Causality::Parameter,
//!         variability: Variability::Fixed,
//!         initial: None,
//!         kind: Kind::Real(RealVar::settable(Some("1/s"), 1.0, |m| m.k, |m, v| m.k = v)),
//!         depends_on: &[],
//!         initial_depends_on: &[],
//!     },
//!     ScalarVariable {
//!         name: "x",
//!         description: "the decaying quantity",
//!         causality: Causality::Output,
//!         variability: Variability::Continuous,
//!         initial: None,
//!         kind: Kind::Real(RealVar::output(None, |m| m.x)),
//!         depends_on: &[],
//!         initial_depends_on: &[],
//!     },
//! ];
//!
//! static INFO: ModelInfo = ModelInfo {
//!     model_name: "Decay",
//!     model_identifier: "Decay",
//!     description: "exponential decay",
//!     author: "",
//!     version: "1.0",
//!     generation_tool: "fmu-export",
//!     co_simulation: Some(CoSimulationCaps {
//!         can_handle_variable_communication_step_size: true,
//!         can_get_and_set_fmu_state: false,
//!         can_serialize_fmu_state: false,
//!         provides_directional_derivative: false,
//!     }),
//!     model_exchange: None,
//!     log_categories: fmu_export::LOG_CATEGORIES,
//!     default_experiment: None,
//!     equations_html: "<p>dx/dt = -k x</p>",
//! };
//!
//! impl FmuModel for Decay {
//!     fn info() -> &'static ModelInfo { &INFO }
//!     fn variables() -> &'static [ScalarVariable<Self>] { VARIABLES }
//!     fn new() -> Self { Decay { x: 1.0, k: 0.0 } }
//!     fn exit_initialization(&mut self) -> Result<(), String> { Ok(()) }
//!     fn do_step(&mut self, _t: f64, h: f64) -> Result<(), StepError> {
//!         self.x *= (-self.k * h).exp();
//!         Ok(())
//!     }
//! }
//!
//! // In the model's cdylib crate: `fmu_export::export_fmi2!(Decay);`
//! ```

mod export2;
mod export3;
pub mod ffi2;
pub mod ffi3;
mod instance;
/// The shared FMI 2.0 vocabulary, for [`export_fmi2!`]'s signature check.
pub use fmi2;
/// The shared FMI 3.0 vocabulary, for [`export_fmi3!`]'s signatures and check.
pub use fmi3;
mod logging;
pub mod snapshot;
mod state;

pub use instance::{EventInfo, FmuKind, Instance, StatusKind};
pub use logging::{Category, FMI3_LOG_CATEGORIES, LOG_CATEGORIES, Logger};
pub use state::{Function, ModelState, Standard};

use model_description::{ModelInfo, ScalarVariable};

/// The outcome of an FMI call that did not fail: `fmi2OK` or `fmi2Warning`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Success {
    Ok,
    Warning,
}

/// A failed FMI call: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    pub status: FailureStatus,
    pub message: String,
}

/// The statuses a failed call can return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureStatus {
    /// `fmi2Discard`: the call could not be carried out, but the instance is intact.
    Discard,
    /// `fmi2Error`: the call was rejected.
    Error,
}

impl Failure {
    /// An `fmi2Error` with a message.
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: FailureStatus::Error,
            message: message.into(),
        }
    }

    /// An `fmi2Discard` with a message.
    pub fn discard(message: impl Into<String>) -> Self {
        Failure {
            status: FailureStatus::Discard,
            message: message.into(),
        }
    }
}

/// The result of a safe FMI method.
pub type Result<T = Success> = std::result::Result<T, Failure>;

/// Why a model's step failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepError {
    /// The step cannot be completed (for example the state became non-finite). The model
    /// must have kept its state from before the step; the instance then reports
    /// `fmi2Discard`, `fmi2Terminated = true` and `fmi2LastSuccessfulTime` = the step's start.
    Discard(String),
    /// The request was invalid (for example a step size the model cannot take). Nothing
    /// changed; the instance reports `fmi2Error` and stays where it was.
    Error(String),
}

/// A model that can be exported as an FMI 2.0 FMU.
///
/// The export layer owns the state machine, time keeping, logging and the checking of
/// every argument; the model only provides its description and equations.
pub trait FmuModel: Sized + 'static {
    /// Everything about the model that is not a variable.
    fn info() -> &'static ModelInfo;

    /// The variable table. A variable's value reference is its index here.
    fn variables() -> &'static [ScalarVariable<Self>];

    /// A model with placeholder values. The export layer then applies every start value
    /// of the table through the setters, so the table alone defines the defaults.
    fn new() -> Self;

    /// Called by `fmi2ExitInitializationMode` once all parameters and inputs are set:
    /// check them (naming the first bad one) and derive whatever the steps need.
    fn exit_initialization(&mut self) -> std::result::Result<(), String>;

    /// Advances the model from `t` to `t + h` \[s\]. Called only with a finite `h > 0` and
    /// with `t` equal to the end of the previous step.
    fn do_step(&mut self, t: f64, h: f64) -> std::result::Result<(), StepError>;

    /// The part of the model's state that its variable table does not hold (an
    /// integrator state, stored samples), for `fmi2GetFMUstate` and serialization.
    /// Settable variables are saved by value and restored through their setters first.
    fn internal_state(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Restores what [`internal_state`](Self::internal_state) returned, after the
    /// settable variables have been restored.
    fn restore_internal_state(&mut self, words: &[f64]) -> std::result::Result<(), String> {
        if words.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "expected no internal state, got {} words",
                words.len()
            ))
        }
    }

    /// The partial derivative of the variable with value reference `unknown` (an output
    /// or a state derivative) with respect to `known` (an input or a state), at the
    /// current point, for `fmi2GetDirectionalDerivative`. `None`: not provided.
    fn partial_derivative(&self, unknown: u32, known: u32) -> Option<f64> {
        let _ = (unknown, known);
        None
    }

    /// Model Exchange: the number of continuous states (0 for Co-Simulation-only models).
    fn state_count() -> usize {
        0
    }

    /// Model Exchange: writes the continuous states, `state_count()` of them.
    fn continuous_states(&self, x: &mut [f64]) {
        let _ = x;
    }

    /// Model Exchange: replaces the continuous states (all finite, `state_count()` of them).
    fn set_continuous_states(&mut self, x: &[f64]) {
        let _ = x;
    }

    /// Model Exchange: writes the time derivatives of the continuous states.
    fn state_derivatives(&self, dx: &mut [f64]) {
        let _ = dx;
    }

    /// Model Exchange: writes the nominal values of the continuous states.
    fn state_nominals(&self, x: &mut [f64]) {
        x.fill(1.0);
    }
}

/// The GUID of a model, computed from its table: the value compiled into the binary and
/// written into `modelDescription.xml`.
///
/// Hashing the table takes longer than the rest of `fmi2Instantiate`, and an importer
/// that instantiates once per run (a parameter sweep) pays it every time, so each
/// model's GUID is computed once per process and kept.
pub fn model_guid<M: FmuModel>() -> &'static str {
    use std::any::TypeId;
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static GUIDS: OnceLock<Mutex<HashMap<TypeId, &'static str>>> = OnceLock::new();
    let guids = GUIDS.get_or_init(Default::default);
    // A panic while the lock is held cannot leave the map half-written: entries are
    // inserted whole.
    let mut guids = guids.lock().unwrap_or_else(|e| e.into_inner());
    guids.entry(TypeId::of::<M>()).or_insert_with(|| {
        // One string per model type, alive as long as the library is loaded.
        Box::leak(model_description::guid(M::info(), M::variables()).into_boxed_str())
    })
}

/// `modelDescription.xml` of a model.
pub fn model_description_xml_fmi2<M: FmuModel>()
-> std::result::Result<String, model_description::XmlError> {
    model_description::model_description_xml_fmi2(M::info(), M::variables())
}

/// `modelDescription.xml` of a model's FMI 3.0 build: the same table, FMI 3.0's
/// spelling (see [`model_description::model_description_xml_fmi3`]).
pub fn model_description_xml_fmi3<M: FmuModel>()
-> std::result::Result<String, model_description::XmlError> {
    model_description::model_description_xml_fmi3(M::info(), M::variables(), FMI3_LOG_CATEGORIES)
}

/// `modelDescription.xml` of a model in `standard`.
pub fn model_description_xml_for<M: FmuModel>(
    standard: Standard,
) -> std::result::Result<String, model_description::XmlError> {
    match standard {
        Standard::Fmi2 => model_description_xml_fmi2::<M>(),
        Standard::Fmi3 => model_description_xml_fmi3::<M>(),
    }
}

/// `documentation/index.html` of a model.
pub fn documentation_html<M: FmuModel>() -> String {
    model_description::documentation_html(M::info(), M::variables())
}

/// Writes the non-binary files of an FMI 2.0 FMU into `dir`: `modelDescription.xml`
/// and `documentation/index.html`.
pub fn write_fmu_files<M: FmuModel>(dir: &std::path::Path) -> std::io::Result<()> {
    write_fmu_files_for::<M>(Standard::Fmi2, dir)
}

/// Writes the non-binary files of the model's FMU in `standard` into `dir`. The
/// documentation is the same for both standards: it describes the table.
pub fn write_fmu_files_for<M: FmuModel>(
    standard: Standard,
    dir: &std::path::Path,
) -> std::io::Result<()> {
    let xml = model_description_xml_for::<M>(standard).map_err(std::io::Error::other)?;
    std::fs::create_dir_all(dir.join("documentation"))?;
    std::fs::write(dir.join("modelDescription.xml"), xml)?;
    std::fs::write(
        dir.join("documentation").join("index.html"),
        documentation_html::<M>(),
    )
}

/// Compares the committed copy of a model's `modelDescription.xml` in `standard` with
/// the one its table generates now, and checks that the generated one carries the
/// GUID (FMI 3.0: instantiation token) the binary accepts and the model identifier.
/// With the environment variable `UPDATE_MODEL_DESCRIPTION` set, it rewrites the
/// committed copy instead.
pub fn check_committed_model_description_for<M: FmuModel>(
    standard: Standard,
    committed: &std::path::Path,
) -> std::result::Result<(), String> {
    let generated = model_description_xml_for::<M>(standard).map_err(|e| e.to_string())?;
    // What the binary checks at instantiation must be what the XML says.
    let token = match standard {
        Standard::Fmi2 => "guid",
        Standard::Fmi3 => "instantiationToken",
    };
    for expected in [
        format!("{token}=\"{}\"", model_guid::<M>()),
        format!(
            "<CoSimulation modelIdentifier=\"{}\"",
            M::info().model_identifier
        ),
    ] {
        if !generated.contains(&expected) {
            return Err(format!("the generated XML lacks {expected}"));
        }
    }
    if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some() {
        return std::fs::write(committed, &generated)
            .map_err(|e| format!("cannot write {}: {e}", committed.display()));
    }
    let on_disk = std::fs::read_to_string(committed)
        .map_err(|e| format!("cannot read {}: {e}", committed.display()))?;
    if on_disk == generated {
        return Ok(());
    }
    let line = on_disk
        .lines()
        .zip(generated.lines())
        .position(|(a, b)| a != b)
        .unwrap_or_else(|| on_disk.lines().count().min(generated.lines().count()))
        + 1;
    Err(format!(
        "{} is stale: it differs from the variable table from line {line} on; regenerate it with `UPDATE_MODEL_DESCRIPTION=1 cargo test` and commit the result",
        committed.display()
    ))
}

/// Defines the test `committed_model_description_is_current` for a model crate: its
/// committed `modelDescription.xml` (beside its `Cargo.toml`) is what the table of
/// `$model` generates in `$standard`, with the binary's GUID
/// ([`check_committed_model_description_for`]).
#[macro_export]
macro_rules! committed_model_description_test {
    ($model:ty, $standard:expr) => {
        #[test]
        fn committed_model_description_is_current() {
            let committed = concat!(env!("CARGO_MANIFEST_DIR"), "/modelDescription.xml");
            $crate::check_committed_model_description_for::<$model>(
                $standard,
                ::std::path::Path::new(committed),
            )
            .unwrap_or_else(|e| panic!("{e}"));
        }
    };
}

/// The `main` of a model's file-writer binary: `PROGRAM [--fmi3] DIR` writes the FMI
/// 2.0 files ([`write_fmu_files`]), or with `--fmi3` the FMI 3.0 ones, into `DIR`, the
/// FMU packager's staging directory.
pub fn write_fmu_files_main<M: FmuModel>() -> std::process::ExitCode {
    let mut args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    let standard = if args.first().is_some_and(|a| a == "--fmi3") {
        args.remove(0);
        Standard::Fmi3
    } else {
        Standard::Fmi2
    };
    let [dir] = args.as_slice() else {
        eprintln!("usage: {} [--fmi3] DIR", M::info().model_identifier);
        return std::process::ExitCode::from(2);
    };
    match write_fmu_files_for::<M>(standard, std::path::Path::new(dir)) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "error: cannot write the {} FMU files: {e}",
                M::info().model_identifier
            );
            std::process::ExitCode::FAILURE
        }
    }
}
