//! A small raw FMI 2.0 and FMI 3.0 importer for the integration tests of the packaged
//! FMUs.
//!
//! It does what an importing tool does, and nothing more: open a `.fmu` (a zip archive),
//! extract `modelDescription.xml` and the binary of the platform it runs on
//! (`binaries/linux64/<modelIdentifier>.so`, or `binaries/win64/<modelIdentifier>.dll` in
//! the Windows build of the tests; into `target/fmu-tests/`, shared by the tests, or into a
//! private temporary directory), load the library (`dlopen` with local symbol binding,
//! or `LoadLibrary`), and bind all 44
//! `fmi2*` functions (25 common, 9 Co-Simulation, 10 Model Exchange) as raw C function
//! pointers with the signatures of the FMI 2.0 headers. No code of the FMUs' own crates is
//! used: the tests see the FMUs exactly as FMPy or a Simulink block would.
//!
//! The logger callback is written in Rust and records every message, with its status and
//! category, in a [`LogBook`] reached through `componentEnvironment`. [`Instance`] wraps
//! one `fmi2Component` with its log and frees it on drop; the raw function pointers of
//! [`Fmi2Api`] remain available for the calls an [`Instance`] method cannot express
//! (NULL pointers, wrong lengths).
//!
//! The FMUs are read from `<workspace root>/target/fmu/`, where `cargo xtask fmus` puts
//! them; the Windows build of the tests (cross-compiled and run under Wine by
//! `cargo xtask test`) reads the multi-platform archives of `target/dist/` instead, where
//! `cargo xtask dist` puts them ([`PLATFORM`]). A missing FMU is a test failure that says
//! to run that command, never a skip.
//!
//! [`fmi3`] is the FMI 3.0 counterpart, as far as running a Co-Simulation goes.
//!
//! [`reference`](mod@reference) states the plant's equations and the controller's law independently,
//! for the tests that check values.
#![allow(non_camel_case_types, non_snake_case)]

pub mod fmi3;
pub mod reference;

use libloading::Library;
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use tempfile::TempDir;

// ---------------------------------------------------------------------------------------
// FMI 2.0 C types (fmi2TypesPlatform.h, fmi2FunctionTypes.h)
//
// Declared here again on purpose, from the headers, and not taken from the shared `fmi2`
// vocabulary crate that the exporter and the harness use: a mistake in that crate would
// be made by both sides of an ABI test at once and pass unseen. This importer is the
// independent check.
// ---------------------------------------------------------------------------------------

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;
/// `fmi2Status`, a C enum.
pub type fmi2Status = c_int;
/// `fmi2Type`, a C enum.
pub type fmi2Type = c_int;
/// `fmi2StatusKind`, a C enum.
pub type fmi2StatusKind = c_int;

pub const FMI2_TRUE: fmi2Boolean = 1;
pub const FMI2_FALSE: fmi2Boolean = 0;

pub const FMI2_OK: fmi2Status = 0;
pub const FMI2_WARNING: fmi2Status = 1;
pub const FMI2_DISCARD: fmi2Status = 2;
pub const FMI2_ERROR: fmi2Status = 3;
pub const FMI2_FATAL: fmi2Status = 4;
pub const FMI2_PENDING: fmi2Status = 5;

pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
pub const FMI2_CO_SIMULATION: fmi2Type = 1;

pub const FMI2_DO_STEP_STATUS: fmi2StatusKind = 0;
pub const FMI2_PENDING_STATUS: fmi2StatusKind = 1;
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
pub const FMI2_TERMINATED: fmi2StatusKind = 3;

/// The name of an `fmi2Status` value, for assertion messages.
pub fn status_name(status: fmi2Status) -> String {
    match status {
        FMI2_OK => "fmi2OK".to_string(),
        FMI2_WARNING => "fmi2Warning".to_string(),
        FMI2_DISCARD => "fmi2Discard".to_string(),
        FMI2_ERROR => "fmi2Error".to_string(),
        FMI2_FATAL => "fmi2Fatal".to_string(),
        FMI2_PENDING => "fmi2Pending".to_string(),
        other => format!("invalid fmi2Status {other}"),
    }
}

/// `fmi2CallbackLogger`: `void (*)(env, instanceName, status, category, message, ...)`.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocateMemory: Option<fmi2CallbackAllocateMemory>,
    pub freeMemory: Option<fmi2CallbackFreeMemory>,
    pub stepFinished: Option<fmi2StepFinished>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo` (Model Exchange).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

impl fmi2EventInfo {
    /// Every field set to a value no FMU writes (booleans -1, time NaN), so that a
    /// test sees which fields a call filled in.
    pub fn unset() -> fmi2EventInfo {
        fmi2EventInfo {
            newDiscreteStatesNeeded: -1,
            terminateSimulation: -1,
            nominalsOfContinuousStatesChanged: -1,
            valuesOfContinuousStatesChanged: -1,
            nextEventTimeDefined: -1,
            nextEventTime: f64::NAN,
        }
    }
}

// ---------------------------------------------------------------------------------------
// The 44 functions
// ---------------------------------------------------------------------------------------

/// Declares [`Fmi2Api`] with one field per function, its binding code, and the name lists.
macro_rules! fmi2_api {
    ($(
        $group:ident {
            $( $name:ident: fn($($arg:ty),* $(,)?) $(-> $ret:ty)?; )*
        }
    )*) => {
        /// All 44 `fmi2*` functions of one loaded FMU binary, as raw C function pointers.
        ///
        /// The pointers are valid while this value (which owns the library handle) lives;
        /// dropping it `dlclose`s the library. Copying a pointer out and calling it after
        /// the drop is undefined behaviour.
        pub struct Fmi2Api {
            $( $( pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )* )*
            library: Library,
        }

        $(
            pub const $group: &[&str] = &[$( stringify!($name) ),*];
        )*

        impl Fmi2Api {
            /// Binds every function of `library`, failing on the first one missing.
            fn bind(library: Library) -> Result<Fmi2Api, String> {
                $( $(
                    // SAFETY: the symbol is an FMI 2.0 function; its type is the one the
                    // FMI 2.0 headers declare for it.
                    let $name = unsafe {
                        *library
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(stringify!($name))
                            .map_err(|e| format!("the FMU does not export {}: {e}", stringify!($name)))?
                    };
                )* )*
                Ok(Fmi2Api { $( $( $name, )* )* library })
            }
        }
    };
}

fmi2_api! {
    COMMON_FUNCTIONS {
        fmi2GetTypesPlatform: fn() -> *const c_char;
        fmi2GetVersion: fn() -> *const c_char;
        fmi2SetDebugLogging: fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
        fmi2Instantiate: fn(
            fmi2String,
            fmi2Type,
            fmi2String,
            fmi2String,
            *const fmi2CallbackFunctions,
            fmi2Boolean,
            fmi2Boolean,
        ) -> fmi2Component;
        fmi2FreeInstance: fn(fmi2Component);
        fmi2SetupExperiment: fn(
            fmi2Component,
            fmi2Boolean,
            fmi2Real,
            fmi2Real,
            fmi2Boolean,
            fmi2Real,
        ) -> fmi2Status;
        fmi2EnterInitializationMode: fn(fmi2Component) -> fmi2Status;
        fmi2ExitInitializationMode: fn(fmi2Component) -> fmi2Status;
        fmi2Terminate: fn(fmi2Component) -> fmi2Status;
        fmi2Reset: fn(fmi2Component) -> fmi2Status;
        fmi2GetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
        fmi2GetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
        fmi2GetBoolean: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
        fmi2GetString: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
        fmi2SetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
        fmi2SetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
        fmi2SetBoolean: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
        fmi2SetString: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
        fmi2GetFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
        fmi2SetFMUstate: fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
        fmi2FreeFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
        fmi2SerializedFMUstateSize: fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
        fmi2SerializeFMUstate: fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
        fmi2DeSerializeFMUstate: fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
        fmi2GetDirectionalDerivative: fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const fmi2ValueReference,
            usize,
            *const fmi2Real,
            *mut fmi2Real,
        ) -> fmi2Status;
    }
    CO_SIMULATION_FUNCTIONS {
        fmi2SetRealInputDerivatives: fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const fmi2Integer,
            *const fmi2Real,
        ) -> fmi2Status;
        fmi2GetRealOutputDerivatives: fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const fmi2Integer,
            *mut fmi2Real,
        ) -> fmi2Status;
        fmi2DoStep: fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
        fmi2CancelStep: fn(fmi2Component) -> fmi2Status;
        fmi2GetStatus: fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
        fmi2GetRealStatus: fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
        fmi2GetIntegerStatus: fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
        fmi2GetBooleanStatus: fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
        fmi2GetStringStatus: fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;
    }
    MODEL_EXCHANGE_FUNCTIONS {
        fmi2EnterEventMode: fn(fmi2Component) -> fmi2Status;
        fmi2NewDiscreteStates: fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
        fmi2EnterContinuousTimeMode: fn(fmi2Component) -> fmi2Status;
        fmi2CompletedIntegratorStep: fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status;
        fmi2SetTime: fn(fmi2Component, fmi2Real) -> fmi2Status;
        fmi2SetContinuousStates: fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
        fmi2GetDerivatives: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
        fmi2GetEventIndicators: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
        fmi2GetContinuousStates: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
        fmi2GetNominalsOfContinuousStates: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    }
}

/// Every function name, in the order of the three groups.
pub fn all_function_names() -> Vec<&'static str> {
    [
        COMMON_FUNCTIONS,
        CO_SIMULATION_FUNCTIONS,
        MODEL_EXCHANGE_FUNCTIONS,
    ]
    .concat()
}

impl Fmi2Api {
    /// `dlopen`s `path` (local symbol binding, libloading's default on Unix, so two FMUs
    /// exporting the same names do not interfere) and binds all 44 functions.
    pub fn load(path: &Path) -> Result<Fmi2Api, String> {
        // SAFETY: loading runs the library's initializers; an FMU binary has none that
        // need anything from the host.
        let library = unsafe { Library::new(path) }
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        Fmi2Api::bind(library)
    }

    /// Drops the function table and `dlclose`s the library, reporting a failure.
    pub fn unload(self) -> Result<(), String> {
        self.library
            .close()
            .map_err(|e| format!("dlclose failed: {e}"))
    }
}

/// The functions these FMUs export but do not provide, on any instance: each must log
/// why and return `fmi2Error` (input and output derivatives, asynchronous stepping, and
/// the String status, which no status kind has here).
pub const UNSUPPORTED_FUNCTIONS: &[&str] = &[
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2CancelStep",
    "fmi2GetStringStatus",
];

/// The FMU-state functions (`canGetAndSetFMUstate`, `canSerializeFMUstate`).
pub const FMU_STATE_FUNCTIONS: &[&str] = &[
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
];

impl Fmi2Api {
    /// Calls the function `name` on component `c` with plausible arguments: value
    /// reference 0, one-element buffers, `fmi2DoStep(0, 0.02)`, status kind
    /// `fmi2LastSuccessfulTime` or `fmi2Terminated`, and so on. Returns `None` for the four
    /// functions that take no component or return no status (`fmi2GetTypesPlatform`,
    /// `fmi2GetVersion`, `fmi2Instantiate`, `fmi2FreeInstance`) and for unknown names.
    /// An FMU state that `fmi2GetFMUstate` returns is freed again at once.
    ///
    /// # Safety
    /// `c` must be NULL or a live instance of this library. A call on a live instance
    /// may change it (for example `fmi2DoStep` or `fmi2Reset`).
    pub unsafe fn call_by_name(&self, c: fmi2Component, name: &str) -> Option<fmi2Status> {
        let vr: [fmi2ValueReference; 1] = [0];
        let mut real = [0.0_f64; 1];
        let mut integer: [fmi2Integer; 1] = [0];
        let mut boolean: [fmi2Boolean; 1] = [FMI2_FALSE];
        let mut string: [fmi2String; 1] = [c"x".as_ptr()];
        let mut status_value: fmi2Status = FMI2_OK;
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0_usize;
        let mut bytes = [0 as fmi2Byte; 16];
        let mut event_info = fmi2EventInfo::default();
        let order: [fmi2Integer; 1] = [1];
        let category: [fmi2String; 1] = [c"logCalls".as_ptr()];
        let (v, rp, ip, bp, sp) = (
            vr.as_ptr(),
            real.as_mut_ptr(),
            integer.as_mut_ptr(),
            boolean.as_mut_ptr(),
            string.as_mut_ptr(),
        );
        // SAFETY: every pointer argument points to a live local of the right type and
        // length; `c` is as the caller promised.
        let status = unsafe {
            match name {
                "fmi2SetDebugLogging" => {
                    (self.fmi2SetDebugLogging)(c, FMI2_TRUE, 1, category.as_ptr())
                }
                "fmi2SetupExperiment" => {
                    (self.fmi2SetupExperiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0)
                }
                "fmi2EnterInitializationMode" => (self.fmi2EnterInitializationMode)(c),
                "fmi2ExitInitializationMode" => (self.fmi2ExitInitializationMode)(c),
                "fmi2Terminate" => (self.fmi2Terminate)(c),
                "fmi2Reset" => (self.fmi2Reset)(c),
                "fmi2GetReal" => (self.fmi2GetReal)(c, v, 1, rp),
                "fmi2GetInteger" => (self.fmi2GetInteger)(c, v, 1, ip),
                "fmi2GetBoolean" => (self.fmi2GetBoolean)(c, v, 1, bp),
                "fmi2GetString" => (self.fmi2GetString)(c, v, 1, sp),
                "fmi2SetReal" => (self.fmi2SetReal)(c, v, 1, rp),
                "fmi2SetInteger" => (self.fmi2SetInteger)(c, v, 1, ip),
                "fmi2SetBoolean" => (self.fmi2SetBoolean)(c, v, 1, bp),
                "fmi2SetString" => (self.fmi2SetString)(c, v, 1, sp),
                "fmi2GetFMUstate" => (self.fmi2GetFMUstate)(c, &mut state),
                "fmi2SetFMUstate" => (self.fmi2SetFMUstate)(c, state),
                "fmi2FreeFMUstate" => (self.fmi2FreeFMUstate)(c, &mut state),
                "fmi2SerializedFMUstateSize" => {
                    (self.fmi2SerializedFMUstateSize)(c, state, &mut size)
                }
                "fmi2SerializeFMUstate" => {
                    (self.fmi2SerializeFMUstate)(c, state, bytes.as_mut_ptr(), bytes.len())
                }
                "fmi2DeSerializeFMUstate" => {
                    (self.fmi2DeSerializeFMUstate)(c, bytes.as_ptr(), bytes.len(), &mut state)
                }
                "fmi2GetDirectionalDerivative" => {
                    (self.fmi2GetDirectionalDerivative)(c, v, 1, v, 1, rp, rp)
                }
                "fmi2SetRealInputDerivatives" => {
                    (self.fmi2SetRealInputDerivatives)(c, v, 1, order.as_ptr(), rp)
                }
                "fmi2GetRealOutputDerivatives" => {
                    (self.fmi2GetRealOutputDerivatives)(c, v, 1, order.as_ptr(), rp)
                }
                "fmi2DoStep" => (self.fmi2DoStep)(c, 0.0, 0.02, FMI2_TRUE),
                "fmi2CancelStep" => (self.fmi2CancelStep)(c),
                "fmi2GetStatus" => (self.fmi2GetStatus)(c, FMI2_DO_STEP_STATUS, &mut status_value),
                "fmi2GetRealStatus" => (self.fmi2GetRealStatus)(c, FMI2_LAST_SUCCESSFUL_TIME, rp),
                "fmi2GetIntegerStatus" => (self.fmi2GetIntegerStatus)(c, FMI2_DO_STEP_STATUS, ip),
                "fmi2GetBooleanStatus" => (self.fmi2GetBooleanStatus)(c, FMI2_TERMINATED, bp),
                "fmi2GetStringStatus" => (self.fmi2GetStringStatus)(c, FMI2_PENDING_STATUS, sp),
                "fmi2EnterEventMode" => (self.fmi2EnterEventMode)(c),
                "fmi2NewDiscreteStates" => (self.fmi2NewDiscreteStates)(c, &mut event_info),
                "fmi2EnterContinuousTimeMode" => (self.fmi2EnterContinuousTimeMode)(c),
                "fmi2CompletedIntegratorStep" => {
                    (self.fmi2CompletedIntegratorStep)(c, FMI2_TRUE, ip, bp)
                }
                "fmi2SetTime" => (self.fmi2SetTime)(c, 0.0),
                "fmi2SetContinuousStates" => (self.fmi2SetContinuousStates)(c, rp, 1),
                "fmi2GetDerivatives" => (self.fmi2GetDerivatives)(c, rp, 1),
                "fmi2GetEventIndicators" => (self.fmi2GetEventIndicators)(c, rp, 1),
                "fmi2GetContinuousStates" => (self.fmi2GetContinuousStates)(c, rp, 1),
                "fmi2GetNominalsOfContinuousStates" => {
                    (self.fmi2GetNominalsOfContinuousStates)(c, rp, 1)
                }
                _ => return None,
            }
        };
        if !state.is_null() {
            assert_eq!(
                status,
                FMI2_OK,
                "{name} wrote an FMU state although it returned {}",
                status_name(status)
            );
            // SAFETY: `c` is the live instance that returned this state.
            let freed = unsafe { (self.fmi2FreeFMUstate)(c, &mut state) };
            assert_eq!(freed, FMI2_OK, "fmi2FreeFMUstate of the state {name} wrote");
            assert!(state.is_null(), "fmi2FreeFMUstate left the pointer set");
        }
        Some(status)
    }
}

// ---------------------------------------------------------------------------------------
// Locating and unpacking the FMUs
// ---------------------------------------------------------------------------------------

/// The plant FMU's modelIdentifier.
pub const PLANT: &str = "InvertedPendulum";
/// The controller FMU's modelIdentifier.
pub const CONTROLLER: &str = "NonlinearController";

/// The workspace root: the parent of this package's directory.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests package lives inside the workspace")
        .to_path_buf()
}

/// Which archives a build of the tests reads, and which binary it loads from them.
#[derive(Debug, Clone, Copy)]
pub struct Platform {
    /// The FMI 2.0 archives' folder, under `target/`.
    pub fmi2_dir: &'static str,
    /// The FMI 3.0 archives' folder, under `target/`.
    pub fmi3_dir: &'static str,
    /// The platform folder under `binaries/` in an FMI 2.0 archive.
    pub fmi2_binaries: &'static str,
    /// The platform folder under `binaries/` in an FMI 3.0 archive (a platform tuple).
    pub fmi3_binaries: &'static str,
    /// The binary's file extension.
    pub library_extension: &'static str,
    /// The command that writes the archives.
    pub build_command: &'static str,
    /// The folder under `target/` that [`Fmu::unpack`] extracts into.
    pub unpack_dir: &'static str,
}

/// The Linux build of the tests: `cargo xtask fmus`'s archives and their `.so`.
#[cfg(not(windows))]
pub const PLATFORM: Platform = Platform {
    fmi2_dir: "fmu",
    fmi3_dir: "fmu/fmi3",
    fmi2_binaries: "linux64",
    fmi3_binaries: "x86_64-linux",
    library_extension: "so",
    build_command: "cargo xtask fmus",
    unpack_dir: "fmu-tests",
};

/// The Windows build of the tests: `cargo xtask dist`'s archives and their `.dll`.
#[cfg(windows)]
pub const PLATFORM: Platform = Platform {
    fmi2_dir: "dist/fmi2",
    fmi3_dir: "dist/fmi3",
    fmi2_binaries: "win64",
    fmi3_binaries: "x86_64-windows",
    library_extension: "dll",
    build_command: "cargo xtask dist",
    unpack_dir: "fmu-tests-windows",
};

impl Platform {
    /// The archive member of this platform's binary in an FMI 2.0 FMU.
    pub fn fmi2_binary(&self, model_identifier: &str) -> String {
        format!(
            "binaries/{}/{model_identifier}.{}",
            self.fmi2_binaries, self.library_extension
        )
    }

    /// The archive member of this platform's binary in an FMI 3.0 FMU.
    pub fn fmi3_binary(&self, model_identifier: &str) -> String {
        format!(
            "binaries/{}/{model_identifier}.{}",
            self.fmi3_binaries, self.library_extension
        )
    }
}

/// Where this build of the tests reads the FMI 2.0 FMUs: `target/fmu/` (Linux) or
/// `target/dist/fmi2/` (Windows).
pub fn fmu_dir() -> PathBuf {
    target_subdir(PLATFORM.fmi2_dir)
}

/// Where this build of the tests reads the FMI 3.0 FMUs: `target/fmu/fmi3/` (Linux) or
/// `target/dist/fmi3/` (Windows).
pub fn fmi3_fmu_dir() -> PathBuf {
    target_subdir(PLATFORM.fmi3_dir)
}

fn target_subdir(relative: &str) -> PathBuf {
    relative
        .split('/')
        .fold(workspace_root().join("target"), |dir, part| dir.join(part))
}

/// The path of `<model_identifier>.fmu` (FMI 2.0); panics, telling what to run, if it
/// is missing.
pub fn fmu_path(model_identifier: &str) -> PathBuf {
    existing_fmu(fmu_dir().join(format!("{model_identifier}.fmu")))
}

/// The path of the FMI 3.0 `<model_identifier>.fmu`; panics, telling what to run, if it
/// is missing.
pub fn fmi3_fmu_path(model_identifier: &str) -> PathBuf {
    existing_fmu(fmi3_fmu_dir().join(format!("{model_identifier}.fmu")))
}

fn existing_fmu(path: PathBuf) -> PathBuf {
    assert!(
        path.is_file(),
        "{} is missing: run `{}` in the workspace root first to build and package the FMUs",
        path.display(),
        PLATFORM.build_command
    );
    path
}

/// The declared type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

/// One `<ScalarVariable>` of `modelDescription.xml`, as far as the tests need it.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: fmi2ValueReference,
    pub var_type: VarType,
    pub causality: String,
    pub variability: String,
    /// The `start` attribute, as written.
    pub start: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Variable {
    /// An importer may set inputs and parameters.
    pub fn is_settable(&self) -> bool {
        matches!(self.causality.as_str(), "input" | "parameter")
    }

    /// A parameter the importer may set only before `fmi2ExitInitializationMode`.
    pub fn is_fixed_parameter(&self) -> bool {
        self.causality == "parameter" && self.variability == "fixed"
    }

    /// The start value as a number (Real, Integer) or 0/1 (Boolean).
    pub fn start_value(&self) -> Option<f64> {
        let start = self.start.as_deref()?;
        match start {
            "true" => Some(1.0),
            "false" => Some(0.0),
            other => other.parse().ok(),
        }
    }
}

/// One unpacked FMU: its description, and where its binary was extracted.
pub struct Fmu {
    pub model_identifier: String,
    /// The `guid` attribute of `modelDescription.xml`.
    pub guid: String,
    /// The text of `modelDescription.xml`.
    pub model_description: String,
    pub variables: Vec<Variable>,
    /// The extracted binary of this platform (`binaries/linux64/<modelIdentifier>.so`).
    pub library_path: PathBuf,
    /// A `file://` URI of the unpacked `resources` directory, for `fmi2Instantiate`.
    pub resource_location: String,
    dir: PathBuf,
    /// Set for a private copy, which is deleted on drop.
    _temporary: Option<TempDir>,
}

/// Copies one archive member to `target`, refusing anything but a regular file.
fn extract_member<R: Read + std::io::Seek>(
    archive: &mut zip::ZipArchive<R>,
    name: &str,
    target: &Path,
) -> Result<(), String> {
    let mut member = archive
        .by_name(name)
        .map_err(|e| format!("the archive has no {name}: {e}"))?;
    if !member.is_file() {
        return Err(format!("{name} in the archive is not a regular file"));
    }
    if let Some(parent) = target.parent() {
        std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
    }
    let mut out = std::fs::File::create(target)
        .map_err(|e| format!("cannot create {}: {e}", target.display()))?;
    std::io::copy(&mut member, &mut out).map_err(|e| format!("cannot extract {name}: {e}"))?;
    Ok(())
}

/// The marker of a completely extracted shared copy.
const COMPLETE: &str = ".complete";

/// Extracts `modelDescription.xml` and this platform's binary
/// (`binaries/linux64/<modelIdentifier>.so`) of the `.fmu` at `path` into `dir`, and creates an empty `resources` directory. Only these two
/// members are written, to paths chosen here, so no member name can escape `dir`.
fn extract_into(path: &Path, dir: &Path) -> Result<(), String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| e.to_string())?;
    let xml_path = dir.join("modelDescription.xml");
    extract_member(&mut archive, "modelDescription.xml", &xml_path)?;
    let xml = std::fs::read_to_string(&xml_path).map_err(|e| e.to_string())?;
    let identifier = model_identifier(&xml)?;
    extract_member(
        &mut archive,
        &PLATFORM.fmi2_binary(&identifier),
        &library_path(dir, &identifier),
    )?;
    std::fs::create_dir_all(dir.join("resources")).map_err(|e| e.to_string())
}

/// Where [`extract_into`] puts the binary.
fn library_path(dir: &Path, identifier: &str) -> PathBuf {
    dir.join("binaries")
        .join(PLATFORM.fmi2_binaries)
        .join(format!("{identifier}.{}", PLATFORM.library_extension))
}

/// A `file://` URI of a local directory.
pub fn file_uri(dir: &Path) -> String {
    let path = dir.display().to_string();
    if cfg!(windows) {
        format!(
            "file:///{}",
            path.replace('\\', "/").trim_start_matches('/')
        )
    } else {
        format!("file://{path}")
    }
}

fn model_identifier(xml: &str) -> Result<String, String> {
    let co_simulation =
        element(xml, "CoSimulation").ok_or("modelDescription.xml declares no <CoSimulation>")?;
    attribute(co_simulation, "modelIdentifier")
        .ok_or_else(|| "<CoSimulation> has no modelIdentifier".to_string())
}

impl Fmu {
    /// `target/fmu/<model_identifier>.fmu`, unpacked once per build of it into
    /// `target/fmu-tests/` and shared by all tests (extracting the 5 MB binary takes about
    /// half a second in a debug build). Panics if the FMU is missing or malformed.
    pub fn unpack(model_identifier: &str) -> Fmu {
        let path = fmu_path(model_identifier);
        warn_if_stale(&path);
        Fmu::unpack_shared(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// A private copy of `target/fmu/<model_identifier>.fmu` in a temporary directory that
    /// is deleted on drop. Its binary is a file of its own, so loading it is a `dlopen`
    /// independent of every other copy.
    pub fn unpack_private(model_identifier: &str) -> Fmu {
        let path = fmu_path(model_identifier);
        warn_if_stale(&path);
        Fmu::unpack_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// Unpacks the `.fmu` at `path` into a temporary directory deleted on drop.
    pub fn unpack_file(path: &Path) -> Result<Fmu, String> {
        let temporary = tempfile::Builder::new()
            .prefix("fmu-tests-")
            .tempdir()
            .map_err(|e| e.to_string())?;
        extract_into(path, temporary.path())?;
        Fmu::read_unpacked(temporary.path().to_path_buf(), Some(temporary))
    }

    /// Unpacks into `target/fmu-tests/<stem>-<size>-<mtime>/` unless that is done already.
    /// Concurrent tests extract into staging directories and the first rename wins.
    fn unpack_shared(path: &Path) -> Result<Fmu, String> {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or("an FMU path without a file name")?;
        let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
        let modified = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_nanos());
        let key = format!("{stem}-{}-{modified}", meta.len());
        let cache = workspace_root().join("target").join(PLATFORM.unpack_dir);
        let dir = cache.join(&key);
        if !dir.join(COMPLETE).is_file() {
            std::fs::create_dir_all(&cache).map_err(|e| e.to_string())?;
            let staging = tempfile::Builder::new()
                .prefix(".unpacking-")
                .tempdir_in(&cache)
                .map_err(|e| e.to_string())?;
            extract_into(path, staging.path())?;
            std::fs::write(staging.path().join(COMPLETE), "").map_err(|e| e.to_string())?;
            let staged = staging.keep();
            if std::fs::rename(&staged, &dir).is_err() {
                // Another test got there first.
                let _ = std::fs::remove_dir_all(&staged);
                if !dir.join(COMPLETE).is_file() {
                    return Err(format!("cannot unpack into {}", dir.display()));
                }
            }
            // Copies of older builds of this FMU are of no further use.
            for entry in std::fs::read_dir(&cache).into_iter().flatten().flatten() {
                let name = entry.file_name();
                let name = name.to_string_lossy();
                if name.starts_with(&format!("{stem}-")) && name != key {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
        }
        Fmu::read_unpacked(dir, None)
    }

    fn read_unpacked(dir: PathBuf, temporary: Option<TempDir>) -> Result<Fmu, String> {
        let model_description =
            std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
        let root = element(&model_description, "fmiModelDescription")
            .ok_or("modelDescription.xml has no <fmiModelDescription>")?;
        let guid = attribute(root, "guid").ok_or("<fmiModelDescription> has no guid")?;
        let identifier = model_identifier(&model_description)?;
        let library_path = library_path(&dir, &identifier);
        let variables = parse_variables(&model_description)?;
        Ok(Fmu {
            model_identifier: identifier,
            guid,
            model_description,
            variables,
            library_path,
            resource_location: file_uri(&dir.join("resources")),
            dir,
            _temporary: temporary,
        })
    }

    /// Loads the FMU's binary. Each call is a separate `dlopen` of the same file.
    pub fn load(&self) -> Fmi2Api {
        Fmi2Api::load(&self.library_path).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The unpacked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> &Variable {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.model_identifier))
    }

    /// The value reference of the variable called `name`.
    pub fn vr(&self, name: &str) -> fmi2ValueReference {
        self.variable(name).value_reference
    }
}

/// Prints a warning (once per FMU and process) when the FMU is older than the sources it
/// is built from: the tests then check an old build.
fn warn_if_stale(fmu: &Path) {
    fn newest(dir: &Path) -> Option<std::time::SystemTime> {
        let mut latest = None;
        for entry in std::fs::read_dir(dir).ok()?.flatten() {
            let path = entry.path();
            let time = if path.is_dir() {
                newest(&path)
            } else {
                entry.metadata().ok().and_then(|m| m.modified().ok())
            };
            latest = latest.max(time);
        }
        latest
    }
    static WARNED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    let mut warned = WARNED.lock().unwrap_or_else(|e| e.into_inner());
    if warned.iter().any(|p| p == fmu) {
        return;
    }
    warned.push(fmu.to_path_buf());
    let Some(built) = std::fs::metadata(fmu).ok().and_then(|m| m.modified().ok()) else {
        return;
    };
    let root = workspace_root();
    let sources = [
        "fmu-export/src",
        "modelDescription/src",
        "pendulum-model/src",
        "plant-fmu/src",
        "controller-fmu/src",
    ];
    if sources
        .iter()
        .filter_map(|s| newest(&root.join(s)))
        .any(|t| t > built)
    {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "warning: {} is older than its sources; run `{}` to rebuild it",
            fmu.display(),
            PLATFORM.build_command
        );
    }
}

// ---------------------------------------------------------------------------------------
// Reading modelDescription.xml
// ---------------------------------------------------------------------------------------

/// The attribute text of the first start tag `<name ...>` (without `<name` and `>`).
pub fn element<'a>(xml: &'a str, name: &str) -> Option<&'a str> {
    elements(xml, name).next()
}

/// The attribute texts of every start tag `<name ...>`, in document order.
pub fn elements<'a>(xml: &'a str, name: &str) -> impl Iterator<Item = &'a str> + use<'a> {
    let open = format!("<{name}");
    let mut rest = xml;
    std::iter::from_fn(move || {
        loop {
            let at = rest.find(&open)?;
            let after = &rest[at + open.len()..];
            // `<Real` must not match `<RealType`.
            if !after.starts_with(|c: char| c.is_whitespace() || c == '/' || c == '>') {
                rest = after;
                continue;
            }
            let end = tag_end(after)?;
            rest = &after[end..];
            return Some(after[..end].trim_end_matches('/'));
        }
    })
}

/// The index of the `>` closing a start tag, skipping quoted attribute values.
fn tag_end(tag: &str) -> Option<usize> {
    let mut quote = None;
    for (i, c) in tag.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return Some(i),
            _ => {}
        }
    }
    None
}

/// The value of attribute `name` in a start tag's attribute text, unescaped.
pub fn attribute(tag: &str, name: &str) -> Option<String> {
    let mut rest = tag;
    loop {
        rest = rest.trim_start();
        let eq = rest.find('=')?;
        let key = rest[..eq].trim();
        let value_part = rest[eq + 1..].trim_start();
        let quote = value_part.chars().next()?;
        if quote != '"' && quote != '\'' {
            return None;
        }
        let close = value_part[1..].find(quote)? + 1;
        let value = &value_part[1..close];
        if key == name {
            return Some(unescape(value));
        }
        rest = &value_part[close + 1..];
    }
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Every `<ScalarVariable>` with its type element.
pub fn parse_variables(xml: &str) -> Result<Vec<Variable>, String> {
    let mut variables = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find("<ScalarVariable") {
        let after = &rest[at + "<ScalarVariable".len()..];
        let end = tag_end(after).ok_or("unterminated <ScalarVariable>")?;
        let tag = &after[..end];
        let body = &after[end + 1..];
        let name = attribute(tag, "name").ok_or("a ScalarVariable has no name")?;
        let vr = attribute(tag, "valueReference")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("{name} has no valid valueReference"))?;
        let (var_type, type_tag) = [
            ("Real", VarType::Real),
            ("Integer", VarType::Integer),
            ("Boolean", VarType::Boolean),
            ("String", VarType::String),
        ]
        .into_iter()
        .filter_map(|(element_name, t)| {
            let pos = body.find(&format!("<{element_name}"))?;
            let tag = element(&body[pos..], element_name)?;
            Some((pos, t, tag))
        })
        .min_by_key(|(pos, _, _)| *pos)
        .map(|(_, t, tag)| (t, tag))
        .ok_or_else(|| format!("{name} has no type element"))?;
        let number = |key: &str| attribute(type_tag, key).and_then(|v| v.parse::<f64>().ok());
        variables.push(Variable {
            causality: attribute(tag, "causality").unwrap_or_else(|| "local".to_string()),
            variability: attribute(tag, "variability").unwrap_or_else(|| "continuous".to_string()),
            start: attribute(type_tag, "start"),
            min: number("min"),
            max: number("max"),
            name,
            value_reference: vr,
            var_type,
        });
        rest = body;
    }
    Ok(variables)
}

// ---------------------------------------------------------------------------------------
// The logger callback
// ---------------------------------------------------------------------------------------

/// One message the FMU passed to the logger callback.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogRecord {
    pub instance_name: String,
    pub status: fmi2Status,
    pub category: String,
    /// The `message` argument as received: a printf format.
    pub format: String,
}

impl LogRecord {
    /// The text printf would print for this format with no further arguments.
    pub fn text(&self) -> Result<String, String> {
        printf_render(&self.format)
    }
}

/// Renders a printf format that takes no arguments: `%%` prints `%`, and any other
/// conversion is an error, because it would read an argument the FMU never passed.
pub fn printf_render(format: &str) -> Result<String, String> {
    let mut text = String::with_capacity(format.len());
    let mut chars = format.char_indices();
    while let Some((i, c)) = chars.next() {
        if c != '%' {
            text.push(c);
            continue;
        }
        match chars.next() {
            Some((_, '%')) => text.push('%'),
            Some((_, d)) => {
                return Err(format!(
                    "conversion \"%{d}\" at byte {i} of {format:?} would read a missing vararg"
                ));
            }
            None => return Err(format!("a lone '%' ends the format {format:?}")),
        }
    }
    Ok(text)
}

/// The messages logged by the instances that were given this book as their environment.
#[derive(Debug, Default)]
pub struct LogBook {
    records: Mutex<Vec<LogRecord>>,
}

impl LogBook {
    pub fn new() -> Arc<LogBook> {
        Arc::new(LogBook::default())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<LogRecord>> {
        self.records.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn push(&self, record: LogRecord) {
        self.lock().push(record);
    }

    /// A copy of every record so far.
    pub fn records(&self) -> Vec<LogRecord> {
        self.lock().clone()
    }

    /// The records logged since the last `take`, removing them.
    pub fn take(&self) -> Vec<LogRecord> {
        std::mem::take(&mut *self.lock())
    }

    pub fn len(&self) -> usize {
        self.lock().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The callback table that routes an instance's messages into this book. The book must
    /// outlive every instance created with the table.
    pub fn callbacks(self: &Arc<LogBook>) -> Box<fmi2CallbackFunctions> {
        Box::new(fmi2CallbackFunctions {
            logger: Some(logger_callback()),
            allocateMemory: Some(allocate_memory),
            freeMemory: Some(free_memory),
            stepFinished: None,
            componentEnvironment: Arc::as_ptr(self) as *mut c_void,
        })
    }
}

/// Copies a C string argument, which may be NULL.
///
/// # Safety
/// `s` must be NULL or point to a NUL-terminated string.
unsafe fn c_text(s: *const c_char) -> String {
    if s.is_null() {
        "<NULL>".to_string()
    } else {
        // SAFETY: non-NULL and NUL-terminated per the contract above.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// The body of the logger: the five fixed parameters of `fmi2CallbackLogger`.
///
/// Stable Rust cannot define a C-variadic function, so this is declared with the fixed
/// parameters only and cast to [`fmi2CallbackLogger`] in [`logger_callback`]. On the
/// x86-64 System V and AArch64 calling conventions a variadic call passes the fixed
/// arguments exactly as a non-variadic one (the extra `%al` count on x86-64 is ignored by
/// a non-variadic callee), and so does the Windows x64 convention for these five
/// integer and pointer arguments (four in registers, the fifth on the stack above the
/// shadow space; only floating-point arguments are passed differently there), so this is
/// call-compatible as long as it never reads the variadic part, which it does not: a well-formed FMU message is a format with no
/// conversions (`%%` at most), and [`LogRecord::text`] checks exactly that.
unsafe extern "C" fn record_message(
    environment: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    // A panic must not unwind into the FMU.
    let _ = std::panic::catch_unwind(|| {
        if environment.is_null() {
            return;
        }
        // SAFETY: the environment is the LogBook of `LogBook::callbacks`, alive for as
        // long as the instance; the strings are NULL or NUL-terminated per FMI.
        let book = unsafe { &*(environment as *const LogBook) };
        let record = unsafe {
            LogRecord {
                instance_name: c_text(instance_name),
                status,
                category: c_text(category),
                format: c_text(message),
            }
        };
        book.push(record);
    });
}

#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
compile_error!(
    "record_message is cast to a variadic function type; check the calling convention of this target first"
);

/// The Rust logger as the variadic `fmi2CallbackLogger` the standard asks for.
pub fn logger_callback() -> fmi2CallbackLogger {
    type Fixed = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
    );
    // SAFETY: see `record_message`: on the supported targets a variadic call of a
    // function that ignores the variadic arguments is a valid call of it.
    unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(record_message as Fixed) }
}

unsafe extern "C" {
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// `allocateMemory`: `calloc`, as the standard describes it.
unsafe extern "C" fn allocate_memory(count: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc accepts any sizes and returns NULL on failure.
    unsafe { calloc(count, size) }
}

/// `freeMemory`: `free`.
unsafe extern "C" fn free_memory(pointer: *mut c_void) {
    // SAFETY: the FMU frees only what allocate_memory returned, or NULL.
    unsafe { free(pointer) }
}

// ---------------------------------------------------------------------------------------
// One instance
// ---------------------------------------------------------------------------------------

/// One instance (Co-Simulation unless made with [`Instance::model_exchange`]) with its own
/// log. Freed with `fmi2FreeInstance` on drop.
pub struct Instance<'a> {
    pub api: &'a Fmi2Api,
    pub c: fmi2Component,
    pub log: Arc<LogBook>,
    pub name: String,
    /// Kept alive for the instance's whole life, in case the FMU keeps the pointer.
    _callbacks: Box<fmi2CallbackFunctions>,
}

// SAFETY: an FMI instance may be used from any thread as long as calls are not
// concurrent; `Instance` methods take `&self`/`&mut self` of a value owned by one thread,
// and `LogBook` is `Sync`.
unsafe impl Send for Instance<'_> {}

impl<'a> Instance<'a> {
    /// Instantiates a Co-Simulation instance with `loggingOn = false`; panics on NULL.
    pub fn new(api: &'a Fmi2Api, fmu: &Fmu, name: &str) -> Instance<'a> {
        Instance::with_logging(api, fmu, name, false)
    }

    /// Instantiates a Co-Simulation instance; panics on NULL, showing the log.
    pub fn with_logging(api: &'a Fmi2Api, fmu: &Fmu, name: &str, logging_on: bool) -> Instance<'a> {
        Instance::of_type(api, fmu, name, FMI2_CO_SIMULATION, logging_on)
    }

    /// Instantiates a Model Exchange instance with `loggingOn = false`; panics on NULL.
    pub fn model_exchange(api: &'a Fmi2Api, fmu: &Fmu, name: &str) -> Instance<'a> {
        Instance::of_type(api, fmu, name, FMI2_MODEL_EXCHANGE, false)
    }

    /// Instantiates an instance of `fmu_type`; panics on NULL, showing the log.
    pub fn of_type(
        api: &'a Fmi2Api,
        fmu: &Fmu,
        name: &str,
        fmu_type: fmi2Type,
        logging_on: bool,
    ) -> Instance<'a> {
        let log = LogBook::new();
        let callbacks = log.callbacks();
        let c_name = CString::new(name).expect("instance name without NUL");
        let guid = CString::new(fmu.guid.as_str()).expect("GUID without NUL");
        let resources = CString::new(fmu.resource_location.as_str()).expect("path without NUL");
        // SAFETY: all strings are NUL-terminated; `callbacks` and the LogBook it points to
        // outlive the instance (both are owned by it).
        let c = unsafe {
            (api.fmi2Instantiate)(
                c_name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        assert!(
            !c.is_null(),
            "fmi2Instantiate({name:?}) of {} returned NULL; log: {:?}",
            fmu.model_identifier,
            log.records()
        );
        Instance {
            api,
            c,
            log,
            name: name.to_string(),
            _callbacks: callbacks,
        }
    }

    /// Frees the instance now, returning its log.
    pub fn free(mut self) -> Arc<LogBook> {
        self.free_now();
        self.log.clone()
    }

    fn free_now(&mut self) {
        if !self.c.is_null() {
            // SAFETY: `c` is a live instance of this library, freed once.
            unsafe { (self.api.fmi2FreeInstance)(self.c) };
            self.c = std::ptr::null_mut();
        }
    }

    pub fn setup_experiment(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: plain values.
        unsafe {
            (self.api.fmi2SetupExperiment)(
                self.c,
                FMI2_FALSE,
                0.0,
                start,
                if stop.is_some() {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization_mode(&self) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2EnterInitializationMode)(self.c) }
    }

    pub fn exit_initialization_mode(&self) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2ExitInitializationMode)(self.c) }
    }

    /// setupExperiment(start, no stop time), enter and exit initialization, asserting OK.
    pub fn initialize(&self, start: f64) {
        assert_eq!(
            self.setup_experiment(start, None),
            FMI2_OK,
            "{:?}",
            self.log.records()
        );
        assert_eq!(
            self.enter_initialization_mode(),
            FMI2_OK,
            "{:?}",
            self.log.records()
        );
        assert_eq!(
            self.exit_initialization_mode(),
            FMI2_OK,
            "{:?}",
            self.log.records()
        );
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2Terminate)(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2Reset)(self.c) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2DoStep)(self.c, t, h, FMI2_TRUE) }
    }

    pub fn get_real(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays are vrs.len() long.
        let status =
            unsafe { (self.api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (status, values)
    }

    /// One Real, asserting OK.
    pub fn real(&self, vr: fmi2ValueReference) -> f64 {
        let (status, values) = self.get_real(&[vr]);
        assert_eq!(
            status,
            FMI2_OK,
            "fmi2GetReal([{vr}]) of {}: {:?}",
            self.name,
            self.log.records()
        );
        values[0]
    }

    pub fn set_real(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays are vrs.len() long.
        unsafe { (self.api.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_integer(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<fmi2Integer>) {
        let mut values = vec![i32::MIN; vrs.len()];
        // SAFETY: both arrays are vrs.len() long.
        let status = unsafe {
            (self.api.fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        (status, values)
    }

    pub fn set_integer(&self, vrs: &[fmi2ValueReference], values: &[fmi2Integer]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays are vrs.len() long.
        unsafe { (self.api.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_boolean(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<fmi2Boolean>) {
        let mut values = vec![-1; vrs.len()];
        // SAFETY: both arrays are vrs.len() long.
        let status = unsafe {
            (self.api.fmi2GetBoolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        (status, values)
    }

    pub fn set_boolean(&self, vrs: &[fmi2ValueReference], values: &[fmi2Boolean]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays are vrs.len() long.
        unsafe { (self.api.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2SetDebugLogging` with the given category names.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).expect("category without NUL"))
            .collect();
        let pointers: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `pointers` holds categories.len() valid strings.
        unsafe {
            (self.api.fmi2SetDebugLogging)(
                self.c,
                if on { FMI2_TRUE } else { FMI2_FALSE },
                pointers.len(),
                pointers.as_ptr(),
            )
        }
    }

    pub fn real_status(&self, kind: fmi2StatusKind) -> (fmi2Status, f64) {
        let mut value = f64::NAN;
        // SAFETY: `value` is writable.
        let status = unsafe { (self.api.fmi2GetRealStatus)(self.c, kind, &mut value) };
        (status, value)
    }

    pub fn boolean_status(&self, kind: fmi2StatusKind) -> (fmi2Status, fmi2Boolean) {
        let mut value = -1;
        // SAFETY: `value` is writable.
        let status = unsafe { (self.api.fmi2GetBooleanStatus)(self.c, kind, &mut value) };
        (status, value)
    }

    // --- FMU state ---
    //
    // The functions that take an `fmi2FMUstate` are unsafe: the FMU reads the memory the
    // pointer points to. They may be given NULL, a state this FMU returned and has not
    // freed, or, to test the FMU's checks, another pointer to at least 8 readable bytes.

    /// `fmi2GetFMUstate` into `state` (NULL: a new state; else overwritten).
    ///
    /// # Safety
    /// `*state` must be NULL or a pointer as described above.
    pub unsafe fn get_fmu_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: per the contract; `state` is a writable pointer variable.
        unsafe { (self.api.fmi2GetFMUstate)(self.c, state) }
    }

    /// `fmi2SetFMUstate`.
    ///
    /// # Safety
    /// `state` must be NULL or a pointer as described above.
    pub unsafe fn set_fmu_state(&self, state: fmi2FMUstate) -> fmi2Status {
        // SAFETY: per the contract.
        unsafe { (self.api.fmi2SetFMUstate)(self.c, state) }
    }

    /// `fmi2FreeFMUstate`.
    ///
    /// # Safety
    /// `*state` must be NULL or a pointer as described above.
    pub unsafe fn free_fmu_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: per the contract; `state` is writable.
        unsafe { (self.api.fmi2FreeFMUstate)(self.c, state) }
    }

    /// `fmi2SerializedFMUstateSize`.
    ///
    /// # Safety
    /// `state` must be NULL or a pointer as described above.
    pub unsafe fn serialized_size(&self, state: fmi2FMUstate) -> (fmi2Status, usize) {
        let mut size = usize::MAX;
        // SAFETY: per the contract; `size` is writable.
        let status = unsafe { (self.api.fmi2SerializedFMUstateSize)(self.c, state, &mut size) };
        (status, size)
    }

    /// `fmi2SerializeFMUstate` into a buffer of `size` bytes.
    ///
    /// # Safety
    /// `state` must be NULL or a pointer as described above.
    pub unsafe fn serialize_with_size(
        &self,
        state: fmi2FMUstate,
        size: usize,
    ) -> (fmi2Status, Vec<u8>) {
        let mut bytes = vec![0_u8; size];
        // SAFETY: per the contract; `bytes` is `size` bytes long.
        let status = unsafe {
            (self.api.fmi2SerializeFMUstate)(self.c, state, bytes.as_mut_ptr().cast(), size)
        };
        (status, bytes)
    }

    /// The serialized bytes of `state`, asserting that both calls return OK.
    ///
    /// # Safety
    /// `state` must be a state this FMU returned and has not freed.
    pub unsafe fn serialize(&self, state: fmi2FMUstate) -> Vec<u8> {
        // SAFETY: per the contract.
        let (status, size) = unsafe { self.serialized_size(state) };
        assert_eq!(
            status,
            FMI2_OK,
            "fmi2SerializedFMUstateSize: {:?}",
            self.log.records()
        );
        // SAFETY: as above.
        let (status, bytes) = unsafe { self.serialize_with_size(state, size) };
        assert_eq!(
            status,
            FMI2_OK,
            "fmi2SerializeFMUstate: {:?}",
            self.log.records()
        );
        bytes
    }

    /// A new state of the instance, asserting OK.
    pub fn save_state(&self) -> fmi2FMUstate {
        let mut state = std::ptr::null_mut();
        // SAFETY: a NULL state asks for a new one.
        let status = unsafe { self.get_fmu_state(&mut state) };
        assert_eq!(status, FMI2_OK, "fmi2GetFMUstate: {:?}", self.log.records());
        assert!(!state.is_null(), "fmi2GetFMUstate returned OK and NULL");
        state
    }

    /// `fmi2DeSerializeFMUstate` of `bytes` into a new state (NULL unless OK).
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` is `bytes.len()` long; `state` is writable.
        let status = unsafe {
            (self.api.fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state,
            )
        };
        (status, state)
    }

    // --- Directional derivatives ---

    /// `fmi2GetDirectionalDerivative`: the unknowns' changes for the knowns' `dv`.
    pub fn directional_derivative(
        &self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
    ) -> (fmi2Status, Vec<f64>) {
        assert_eq!(knowns.len(), dv_known.len());
        let mut dv_unknown = vec![f64::NAN; unknowns.len()];
        // SAFETY: every array is as long as the count passed with it.
        let status = unsafe {
            (self.api.fmi2GetDirectionalDerivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        (status, dv_unknown)
    }

    // --- Model Exchange ---

    pub fn set_time(&self, time: f64) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2SetTime)(self.c, time) }
    }

    pub fn set_continuous_states(&self, x: &[f64]) -> fmi2Status {
        // SAFETY: `x` is `x.len()` long.
        unsafe { (self.api.fmi2SetContinuousStates)(self.c, x.as_ptr(), x.len()) }
    }

    fn state_vector(
        &self,
        function: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
        n: usize,
    ) -> (fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; n];
        // SAFETY: `values` is `n` long.
        let status = unsafe { function(self.c, values.as_mut_ptr(), n) };
        (status, values)
    }

    /// `fmi2GetDerivatives` of `n` elements.
    pub fn get_derivatives(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.state_vector(self.api.fmi2GetDerivatives, n)
    }

    /// `fmi2GetContinuousStates` of `n` elements.
    pub fn get_continuous_states(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.state_vector(self.api.fmi2GetContinuousStates, n)
    }

    /// `fmi2GetNominalsOfContinuousStates` of `n` elements.
    pub fn get_nominals(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.state_vector(self.api.fmi2GetNominalsOfContinuousStates, n)
    }

    /// `fmi2GetEventIndicators` of `n` elements.
    pub fn get_event_indicators(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.state_vector(self.api.fmi2GetEventIndicators, n)
    }

    pub fn enter_event_mode(&self) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2EnterEventMode)(self.c) }
    }

    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        // SAFETY: plain values.
        unsafe { (self.api.fmi2EnterContinuousTimeMode)(self.c) }
    }

    pub fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = fmi2EventInfo::unset();
        // SAFETY: `info` is writable.
        let status = unsafe { (self.api.fmi2NewDiscreteStates)(self.c, &mut info) };
        (status, info)
    }

    /// `fmi2CompletedIntegratorStep`: (status, enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&self) -> (fmi2Status, fmi2Boolean, fmi2Boolean) {
        let (mut event, mut terminate) = (-1, -1);
        // SAFETY: both flags are writable.
        let status = unsafe {
            (self.api.fmi2CompletedIntegratorStep)(self.c, FMI2_TRUE, &mut event, &mut terminate)
        };
        (status, event, terminate)
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        self.free_now();
    }
}

// ---------------------------------------------------------------------------------------
// Assertions shared by the tests
// ---------------------------------------------------------------------------------------

/// Asserts that a call returned `fmi2Error` and logged, through the callback, an error
/// message that mentions every one of `needles`. Returns the message text.
#[track_caller]
pub fn assert_rejected(
    instance: &Instance,
    call: &str,
    status: fmi2Status,
    needles: &[&str],
) -> String {
    let records = instance.log.take();
    assert_eq!(
        status,
        FMI2_ERROR,
        "{}: {call} returned {}, expected fmi2Error; log {records:?}",
        instance.name,
        status_name(status)
    );
    let errors: Vec<&LogRecord> = records.iter().filter(|r| r.status == FMI2_ERROR).collect();
    assert!(
        !errors.is_empty(),
        "{}: {call} returned fmi2Error without logging why; log {records:?}",
        instance.name
    );
    let mut text = String::new();
    for record in errors {
        assert_eq!(record.category, "logStatusError", "{record:?}");
        assert_eq!(record.instance_name, instance.name, "{record:?}");
        text.push_str(&record.text().unwrap_or_else(|e| panic!("{call}: {e}")));
        text.push('\n');
    }
    for needle in needles {
        assert!(
            text.contains(needle),
            "{}: the message of {call} does not mention {needle:?}: {text}",
            instance.name
        );
    }
    text
}

/// Asserts that a call returned `fmi2OK` and logged no warning or error.
#[track_caller]
pub fn assert_ok(instance: &Instance, call: &str, status: fmi2Status) {
    let records = instance.log.take();
    assert_eq!(
        status,
        FMI2_OK,
        "{}: {call} returned {}; log {records:?}",
        instance.name,
        status_name(status)
    );
    assert!(
        records.iter().all(|r| r.status == FMI2_OK),
        "{}: {call} returned fmi2OK but logged {records:?}",
        instance.name
    );
}

/// Every Real, Integer and Boolean value of an instance, by value reference.
pub fn snapshot(fmu: &Fmu, instance: &Instance) -> (Vec<f64>, Vec<fmi2Integer>, Vec<fmi2Boolean>) {
    let of = |t: VarType| -> Vec<fmi2ValueReference> {
        fmu.variables
            .iter()
            .filter(|v| v.var_type == t)
            .map(|v| v.value_reference)
            .collect()
    };
    let (s1, reals) = instance.get_real(&of(VarType::Real));
    let (s2, integers) = instance.get_integer(&of(VarType::Integer));
    let (s3, booleans) = instance.get_boolean(&of(VarType::Boolean));
    assert_eq!(
        (s1, s2, s3),
        (FMI2_OK, FMI2_OK, FMI2_OK),
        "{}: reading every variable failed: {:?}",
        instance.name,
        instance.log.records()
    );
    for (value, var) in reals
        .iter()
        .zip(fmu.variables.iter().filter(|v| v.var_type == VarType::Real))
    {
        assert!(
            value.is_finite(),
            "{} = {value} returned with fmi2OK",
            var.name
        );
    }
    (reals, integers, booleans)
}

/// `snapshot` with the Reals as bit patterns, so that equality is exact.
pub fn exact_snapshot(
    fmu: &Fmu,
    instance: &Instance,
) -> (Vec<u64>, Vec<fmi2Integer>, Vec<fmi2Boolean>) {
    let (reals, integers, booleans) = snapshot(fmu, instance);
    (
        reals.iter().map(|r| r.to_bits()).collect(),
        integers,
        booleans,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forty_four_functions_in_three_groups() {
        assert_eq!(COMMON_FUNCTIONS.len(), 25);
        assert_eq!(CO_SIMULATION_FUNCTIONS.len(), 9);
        assert_eq!(MODEL_EXCHANGE_FUNCTIONS.len(), 10);
        let mut names = all_function_names();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 44);
    }

    #[test]
    #[should_panic(expected = "run `cargo xtask")]
    fn a_missing_fmu_fails_with_the_command_to_run() {
        fmu_path("NoSuchModel");
    }

    #[test]
    fn printf_rendering() {
        assert_eq!(printf_render("100%% sure").as_deref(), Ok("100% sure"));
        assert!(printf_render("%s").is_err());
        assert!(printf_render("50%").is_err());
    }

    #[test]
    fn xml_attributes_and_variables() {
        let xml = r#"<fmiModelDescription guid="{x}" a='b &amp; c'>
            <ScalarVariable name="u" valueReference="0" causality="input" description="a &gt; b">
              <Real start="0.5" min="-1"/>
            </ScalarVariable>
            <ScalarVariable name="flag" valueReference="1" causality="parameter" variability="fixed">
              <Boolean start="true"/>
            </ScalarVariable>
        </fmiModelDescription>"#;
        let root = element(xml, "fmiModelDescription").unwrap();
        assert_eq!(attribute(root, "guid").as_deref(), Some("{x}"));
        assert_eq!(attribute(root, "a").as_deref(), Some("b & c"));
        let vars = parse_variables(xml).unwrap();
        assert_eq!(vars.len(), 2);
        assert_eq!(vars[0].var_type, VarType::Real);
        assert_eq!(vars[0].min, Some(-1.0));
        assert_eq!(vars[0].start_value(), Some(0.5));
        assert_eq!(vars[0].variability, "continuous");
        assert_eq!(vars[1].var_type, VarType::Boolean);
        assert!(vars[1].is_fixed_parameter());
        assert_eq!(vars[1].start_value(), Some(1.0));
    }
}
