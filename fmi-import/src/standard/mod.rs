//! What differs between FMI 2.0 and FMI 3.0, behind one trait: [`Standard`].
//!
//! An [`Instance`](crate::Instance) is written once; everything it does that a
//! standard spells differently goes through the `Standard` of its library: the bound
//! function tables (built from the vocabularies' one lists, [`fmi2::fmi2_functions!`](::fmi2::fmi2_functions)
//! and [`fmi3::fmi3_functions!`](::fmi3::fmi3_functions)), the names of the calls, the mapping of status codes,
//! and the raw calls themselves with their argument conventions (FMI 2.0's `fmi2Boolean`
//! integers and its separate status queries after a step, FMI 3.0's element counts and
//! out-flags). The two implementations are [`fmi2::Fmi2`] and [`fmi3::Fmi3`].
//!
//! Every raw method is `unsafe`: the caller passes a live instance handle of this
//! standard's library and buffers of the lengths passed. [`Instance`](crate::Instance)
//! is the only caller.

pub(crate) mod fmi2;
pub(crate) mod fmi3;
mod names;

pub(crate) use names::{FMI2_NAMES, FMI3_NAMES, Names};

use std::ffi::{CStr, c_void};

pub(crate) use crate::log::string_from;
use std::path::Path;
use std::sync::OnceLock;

use crate::{Experiment, Interface, Status, ValueKind};

/// An instance handle of either standard (`fmi2Component`, `fmi3Instance`).
pub(crate) type Handle = *mut c_void;

/// An FMU state handle of either standard (`fmi2FMUstate`, `fmi3FMUState`).
pub(crate) type StateHandle = *mut c_void;

/// The status an unbound function "returns": the instance checks its interface before
/// every interface-specific call, so this is never seen unless that check is wrong.
pub(crate) const NOT_BOUND: i32 = 3;

/// What the step call reported besides its status.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StepFlags {
    /// The FMU asks to end the simulation.
    pub terminate: bool,
    /// How far it got, when it says.
    pub last_successful_time: Option<f64>,
}

/// What `fmi2NewDiscreteStates` (`fmi2EventInfo`) or `fmi3UpdateDiscreteStates`
/// reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    /// `newDiscreteStatesNeeded` / `discreteStatesNeedUpdate`: update again.
    pub new_discrete_states_needed: bool,
    /// `terminateSimulation`.
    pub terminate_simulation: bool,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: bool,
    /// `valuesOfContinuousStatesChanged`.
    pub values_of_continuous_states_changed: bool,
    /// `nextEventTime`, when `nextEventTimeDefined`.
    pub next_event_time: Option<f64>,
}

/// The three strings an instance is created with, as C strings that outlive it.
pub(crate) struct InstantiateArgs<'a> {
    pub name: &'a CStr,
    pub token: &'a CStr,
    pub resources: &'a CStr,
    pub logging_on: bool,
    /// The log sink, passed as the instance environment.
    pub environment: *mut c_void,
}

/// What instantiation gives: the handle (NULL when it failed) and whatever the FMU
/// may keep pointers to for the instance's life (FMI 2.0's callback struct).
pub(crate) struct Instantiated {
    pub handle: Handle,
    pub keep_alive: Option<Box<dyn std::any::Any>>,
}

/// The functions whose C signatures are the same in both standards (a handle, a state
/// handle, doubles and sizes: the FMI 2.0 and 3.0 typedefs are one Rust type), called
/// by the instance directly. [`uniform!`] fills it from either standard's table.
#[derive(Clone, Copy)]
pub(crate) struct Uniform {
    pub free_instance: ::fmi2::ffi::fmi2FreeInstanceTYPE,
    pub exit_initialization_mode: ::fmi2::ffi::fmi2ComponentOnlyTYPE,
    pub terminate: ::fmi2::ffi::fmi2ComponentOnlyTYPE,
    pub reset: ::fmi2::ffi::fmi2ComponentOnlyTYPE,
    pub get_fmu_state: ::fmi2::ffi::fmi2GetFMUstateTYPE,
    pub set_fmu_state: ::fmi2::ffi::fmi2SetFMUstateTYPE,
    pub free_fmu_state: ::fmi2::ffi::fmi2FreeFMUstateTYPE,
    pub serialized_fmu_state_size: ::fmi2::ffi::fmi2SerializedFMUstateSizeTYPE,
}

/// [`Uniform`] for Model Exchange.
#[derive(Clone, Copy)]
pub(crate) struct UniformMe {
    pub enter_event_mode: ::fmi2::ffi::fmi2ComponentOnlyTYPE,
    pub enter_continuous_time_mode: ::fmi2::ffi::fmi2ComponentOnlyTYPE,
    pub set_time: ::fmi2::ffi::fmi2SetTimeTYPE,
    pub set_continuous_states: ::fmi2::ffi::fmi2SetContinuousStatesTYPE,
    pub get_continuous_states: ::fmi2::ffi::fmi2GetRealVectorTYPE,
    pub get_derivatives: ::fmi2::ffi::fmi2GetRealVectorTYPE,
    pub get_nominals_of_continuous_states: ::fmi2::ffi::fmi2GetRealVectorTYPE,
    pub get_event_indicators: ::fmi2::ffi::fmi2GetRealVectorTYPE,
}

/// A [`Uniform`] from a table with fields of its names.
macro_rules! uniform {
    ($table:expr) => {
        $crate::standard::Uniform {
            free_instance: $table.free_instance,
            exit_initialization_mode: $table.exit_initialization_mode,
            terminate: $table.terminate,
            reset: $table.reset,
            get_fmu_state: $table.get_fmu_state,
            set_fmu_state: $table.set_fmu_state,
            free_fmu_state: $table.free_fmu_state,
            serialized_fmu_state_size: $table.serialized_fmu_state_size,
        }
    };
}
pub(crate) use uniform;

/// A [`UniformMe`] from the Model Exchange table `$me`, with the two functions the
/// standards name or place differently.
macro_rules! uniform_me {
    ($me:expr, enter_event_mode: $enter:expr, get_derivatives: $derivatives:expr) => {
        $crate::standard::UniformMe {
            enter_event_mode: $enter,
            enter_continuous_time_mode: $me.enter_continuous_time_mode,
            set_time: $me.set_time,
            set_continuous_states: $me.set_continuous_states,
            get_continuous_states: $me.get_continuous_states,
            get_derivatives: $derivatives,
            get_nominals_of_continuous_states: $me.get_nominals_of_continuous_states,
            get_event_indicators: $me.get_event_indicators,
        }
    };
}
pub(crate) use uniform_me;

/// Value references and a buffer of `n` values of a C type for them.
#[derive(Clone, Copy)]
pub(crate) struct Buffer<'a, P> {
    pub vrs: &'a [u32],
    pub values: P,
    pub n: usize,
}

/// A buffer to get values into.
pub(crate) type Out<'a> = Buffer<'a, *mut c_void>;

/// A buffer of values to set.
pub(crate) type In<'a> = Buffer<'a, *const c_void>;

/// The seeds of a directional derivative: the partial derivatives of the `unknowns`
/// with respect to the `knowns` times `seed`.
pub(crate) struct Seeds<'a> {
    pub unknowns: &'a [u32],
    pub knowns: &'a [u32],
    pub seed: &'a [f64],
}

/// One standard's functions and conventions; see the [module documentation](self).
/// The `unsafe` methods take a live instance handle of this library.
pub(crate) trait Standard: Send + Sync {
    /// The call names, for messages.
    fn names(&self) -> &'static Names;

    /// The functions both standards declare alike.
    fn uniform(&self) -> Uniform;

    /// Those of Model Exchange, once bound.
    fn uniform_me(&self) -> Option<UniformMe>;

    /// The status of a returned code (an unknown code is an error).
    fn status(&self, raw: i32) -> Status;

    /// Whether a binary that exports this standard's functions says it is one
    /// (`fmi2GetVersion`, `fmi2GetTypesPlatform`; `fmi3GetVersion`); the reason if
    /// not.
    fn check_binary(&self, member: &str) -> Result<(), String>;

    /// How the unpacked `resources` directory is passed to the FMU.
    fn resource_location(&self, resources: &Path) -> String;

    /// Binds the functions of `interface`, failing with the first missing symbol.
    fn bind(&self, library: &libloading::Library, to: Interface) -> Result<(), &'static str>;

    /// Instantiates for `interface`; the strings are valid and `environment` outlives
    /// the instance.
    unsafe fn instantiate(&self, interface: Interface, args: &InstantiateArgs) -> Instantiated;

    /// Debug logging on or off, all categories.
    unsafe fn set_debug_logging(&self, c: Handle, on: bool) -> i32;

    /// `fmi2SetupExperiment`; `None` when the standard has no such call (FMI 3.0 takes
    /// the times when entering initialization mode).
    unsafe fn setup_experiment(&self, c: Handle, e: &Experiment) -> Option<i32>;

    /// Enters initialization mode (FMI 3.0 with the experiment).
    unsafe fn enter_initialization_mode(&self, c: Handle, e: &Experiment) -> i32;

    /// Gets Float64 (FMI 2.0: Real) values, one per value reference for FMI 2.0: the
    /// path of every exchange, kept apart from [`get_values`](Self::get_values) so that
    /// it needs no dispatch on the kind.
    unsafe fn get_float64(&self, c: Handle, vrs: &[u32], out: &mut [f64]) -> i32;

    /// Sets Float64 values, as [`get_float64`](Self::get_float64).
    unsafe fn set_float64(&self, c: Handle, vrs: &[u32], values: &[f64]) -> i32;

    /// Gets values of `kind` (a number, Boolean or String: `values` holds `n` of its C
    /// type, `bool`, or `const char *`); `None` when the standard has no such type.
    unsafe fn get_values(&self, c: Handle, kind: ValueKind, b: Buffer<*mut c_void>) -> Option<i32>;

    /// Sets values, as [`get_values`](Self::get_values).
    unsafe fn set_values(
        &self,
        c: Handle,
        kind: ValueKind,
        b: Buffer<*const c_void>,
    ) -> Option<i32>;

    /// Gets Binary values and their sizes (FMI 3.0 only).
    unsafe fn get_binary(
        &self,
        _: Handle,
        _: &[u32],
        _: &mut [usize],
        _: &mut [*const u8],
    ) -> Option<i32> {
        None
    }

    /// Sets Binary values of the given sizes (FMI 3.0 only).
    unsafe fn set_binary(&self, _: Handle, _: &[u32], _: &[usize], _: &[*const u8]) -> Option<i32> {
        None
    }

    /// One Co-Simulation step (`noSetFMUStatePriorToCurrentPoint = true`), with what
    /// the call itself reports besides its status.
    unsafe fn do_step(&self, c: Handle, time: f64, step: f64, flags: &mut StepFlags) -> i32;

    /// After a discarded step, whether the FMU ends the simulation and how far it
    /// got: FMI 2.0 asks (`fmi2GetBooleanStatus(fmi2Terminated)`,
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`); FMI 3.0 has said in the step.
    unsafe fn after_discard(&self, _: Handle, _: &mut StepFlags) {}

    /// Serializes `state` into `bytes` (of its serialized size).
    unsafe fn serialize_fmu_state(&self, c: Handle, state: StateHandle, bytes: &mut [u8]) -> i32;

    /// A new state from serialized `bytes`.
    unsafe fn deserialize_fmu_state(&self, c: Handle, bytes: &[u8], out: &mut StateHandle) -> i32;

    /// `out = J seed` (one value per unknown).
    unsafe fn get_directional_derivative(&self, c: Handle, s: &Seeds, out: &mut [f64]) -> i32;

    /// Updates the discrete states (Event Mode).
    unsafe fn update_discrete_states(&self, c: Handle, info: &mut EventInfo) -> i32;

    /// `(enterEventMode, terminateSimulation)` into `out`.
    unsafe fn completed_integrator_step(&self, c: Handle, out: &mut (bool, bool)) -> i32;
}

/// Runs `f` on a bound table of an interface, or reports [`NOT_BOUND`].
macro_rules! with_table {
    ($table:expr, |$f:ident| $call:expr) => {
        match $table {
            Some($f) => $call,
            None => $crate::standard::NOT_BOUND,
        }
    };
}
pub(crate) use with_table;

/// Declares one table of bound functions, `$name`, with a field per function of the
/// vocabulary's list (`field: symbol => signature type` of the crate `$vocabulary`),
/// and its `bind`, which fails with the first missing symbol. Some functions are never
/// called; they are bound so that an incomplete library is refused before a run
/// starts (FMPy binds the same way).
macro_rules! bound_table {
    ($vocabulary:ident, $name:ident, $what:literal, $($f:ident: $symbol:ident => $t:ident),*) => {
        #[doc = concat!("Every ", stringify!($vocabulary), " ", $what, " function.")]
        #[allow(dead_code)]
        #[derive(Clone, Copy)]
        pub(crate) struct $name {
            $( $f: ::$vocabulary::ffi::$t, )*
        }

        impl $crate::standard::Bind for $name {
            unsafe fn bind(library: &libloading::Library) -> Result<$name, &'static str> {
                Ok($name {
                    $( $f: unsafe { $crate::standard::bind_symbol(library, stringify!($symbol))? }, )*
                })
            }
        }
    };
}
pub(crate) use bound_table;

/// The bound tables of one standard: the common functions (`C`) and, for an FMU that
/// declares it, the Co-Simulation ones (`S`) from load; the Model Exchange ones (`M`)
/// once bound.
pub(crate) struct Tables<C, S, M> {
    pub common: C,
    co_simulation: Option<S>,
    model_exchange: OnceLock<M>,
}

impl<C: Bind, S: Bind, M: Bind> Tables<C, S, M> {
    /// Binds the common functions and, if `co_simulation`, the Co-Simulation ones.
    ///
    /// # Safety
    /// The library's symbols have the standard's signatures, and it stays loaded while
    /// the tables are used.
    pub(crate) unsafe fn load(
        library: &libloading::Library,
        co_simulation: bool,
    ) -> Result<Self, &'static str> {
        // SAFETY: as the caller asserts.
        unsafe {
            Ok(Tables {
                common: C::bind(library)?,
                co_simulation: if co_simulation {
                    Some(S::bind(library)?)
                } else {
                    None
                },
                model_exchange: OnceLock::new(),
            })
        }
    }

    /// Binds the table of `interface` unless it is bound already: Model Exchange now,
    /// Co-Simulation at load, if at all.
    pub(crate) fn bind(
        &self,
        library: &libloading::Library,
        interface: Interface,
    ) -> Result<(), &'static str> {
        match interface {
            Interface::CoSimulation => Ok(()),
            Interface::ModelExchange => {
                if self.model_exchange.get().is_none() {
                    // SAFETY: the library's symbols have their standard's signatures
                    // (the premise of loading it), and it stays loaded while
                    // instances exist.
                    let _ = self.model_exchange.set(unsafe { M::bind(library)? });
                }
                Ok(())
            }
        }
    }
}

impl<C, S, M> Tables<C, S, M> {
    #[inline]
    pub(crate) fn co_simulation(&self) -> Option<&S> {
        self.co_simulation.as_ref()
    }

    #[inline]
    pub(crate) fn model_exchange(&self) -> Option<&M> {
        self.model_exchange.get()
    }
}

/// A table of functions bound from a library by their symbols.
pub(crate) trait Bind: Sized {
    /// Looks every symbol up; the error is the first missing name.
    ///
    /// # Safety
    /// Each exported symbol of that name has the signature of the vocabulary.
    unsafe fn bind(library: &libloading::Library) -> Result<Self, &'static str>;
}

/// Declares the bound tables `Common`, `CoSimulation` and `ModelExchange` of a
/// standard from the vocabulary's one list (FMI 2.0's of three groups, FMI 3.0's of
/// four: Scheduled Execution is not used), so that the fields, the symbol names and
/// their signatures are the vocabulary's and cannot disagree with the exporter's.
macro_rules! function_tables {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*]) => {
        $crate::standard::bound_table!(fmi2, Common, "common", $($c: $cs => $ct),*);
        $crate::standard::bound_table!(fmi2, CoSimulation, "Co-Simulation", $($s: $ss => $st),*);
        $crate::standard::bound_table!(fmi2, ModelExchange, "Model Exchange", $($m: $ms => $mt),*);
    };
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     scheduled_execution: [$($e:ident: $es:ident => $et:ident),*]) => {
        $crate::standard::bound_table!(fmi3, Common, "common", $($c: $cs => $ct),*);
        $crate::standard::bound_table!(fmi3, CoSimulation, "Co-Simulation", $($s: $ss => $st),*);
        $crate::standard::bound_table!(fmi3, ModelExchange, "Model Exchange", $($m: $ms => $mt),*);
    };
}
pub(crate) use function_tables;

/// Looks one function up by its symbol.
///
/// # Safety
/// `T` must be the function-pointer type of the symbol's signature.
pub(crate) unsafe fn bind_symbol<T: Copy>(
    library: &libloading::Library,
    symbol: &'static str,
) -> Result<T, &'static str> {
    // SAFETY: as the caller asserts.
    unsafe { library.get::<T>(symbol.as_bytes()) }
        .map(|f| *f)
        .map_err(|_| symbol)
}

#[cfg(test)]
mod tests {
    use std::ffi::{CString, c_char};

    use super::*;
    use crate::LogMessage;
    use crate::log::LogSink;

    /// What arrives in a sink through `callback(environment, status, message)`.
    fn through(
        callback: impl Fn(*mut c_void, i32, *const c_char),
        status: i32,
        text: &str,
    ) -> Vec<LogMessage> {
        // A NULL environment is ignored.
        callback(std::ptr::null_mut(), status, std::ptr::null());
        let sink = LogSink::default();
        let text = CString::new(text).unwrap();
        callback(
            &sink as *const LogSink as *mut c_void,
            status,
            text.as_ptr(),
        );
        let mut out = Vec::new();
        sink.drain_into(&mut out);
        out
    }

    #[test]
    fn fmi2_messages_are_printf_text_and_fmi3_messages_the_text_itself() {
        let null = std::ptr::null();
        // SAFETY (both): the environment is NULL or a live sink; the strings are
        // valid or NULL.
        let fmi2 = through(
            |env, status, text| unsafe { fmi2::logger(env, null, status, null, text) },
            1,
            "100%% done",
        );
        let fmi3 = through(
            |env, status, text| unsafe { fmi3::log_message(env, status, null, text) },
            2,
            "100%% done",
        );
        assert_eq!((fmi2.len(), fmi3.len()), (1, 1));
        assert_eq!(
            (fmi2[0].status, fmi2[0].message.as_str()),
            (Status::Warning, "100% done")
        );
        assert_eq!(
            (fmi3[0].status, fmi3[0].message.as_str()),
            (Status::Discard, "100%% done")
        );
    }
}
