//! The FMI 2.0 C ABI: types, constants, structs and the signature of every function,
//! as `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h` declare them.
//!
//! The names are the standard's (hence `non_camel_case_types`). Each function's
//! signature is a function-pointer type named as its C typedef (`fmi2DoStepTYPE`);
//! [`fmi2_functions!`](crate::fmi2_functions) lists every function once, with its
//! symbol and that type.
#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_void};

/// `fmi2Component`: the instance, as the FMU hands it out.
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's pointer, passed back to the logger.
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: a saved FMU state.
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference` (`unsigned int`).
pub type fmi2ValueReference = u32;
/// `fmi2Real` (`double`).
pub type fmi2Real = f64;
/// `fmi2Integer` (`int`).
pub type fmi2Integer = i32;
/// `fmi2Boolean` (`int`): [`FMI2_TRUE`] or [`FMI2_FALSE`].
pub type fmi2Boolean = i32;
/// `fmi2Char`.
pub type fmi2Char = c_char;
/// `fmi2String`: a NUL-terminated string.
pub type fmi2String = *const fmi2Char;
/// `fmi2Byte`.
pub type fmi2Byte = c_char;
/// `fmi2Status`: [`FMI2_OK`] .. [`FMI2_PENDING`].
pub type fmi2Status = i32;
/// `fmi2Type`: [`FMI2_MODEL_EXCHANGE`] or [`FMI2_CO_SIMULATION`].
pub type fmi2Type = i32;
/// `fmi2StatusKind`: [`FMI2_DO_STEP_STATUS`] .. [`FMI2_TERMINATED`].
pub type fmi2StatusKind = i32;

/// `fmi2OK`.
pub const FMI2_OK: fmi2Status = 0;
/// `fmi2Warning`.
pub const FMI2_WARNING: fmi2Status = 1;
/// `fmi2Discard`.
pub const FMI2_DISCARD: fmi2Status = 2;
/// `fmi2Error`.
pub const FMI2_ERROR: fmi2Status = 3;
/// `fmi2Fatal`.
pub const FMI2_FATAL: fmi2Status = 4;
/// `fmi2Pending`.
pub const FMI2_PENDING: fmi2Status = 5;

/// `fmi2True`.
pub const FMI2_TRUE: fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: fmi2Boolean = 0;

/// `fmi2ModelExchange`.
pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
/// `fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: fmi2Type = 1;

/// `fmi2DoStepStatus`.
pub const FMI2_DO_STEP_STATUS: fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub const FMI2_PENDING_STATUS: fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub const FMI2_TERMINATED: fmi2StatusKind = 3;

/// The value `fmi2GetTypesPlatform` returns.
pub const FMI2_TYPES_PLATFORM: &str = "default";
/// The value `fmi2GetVersion` returns.
pub const FMI2_VERSION: &str = "2.0";

/// `fmi2CallbackLogger`: `void logger(env, instanceName, status, category, message,
/// ...)`, a printf-style variadic function.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
/// An `fmi2CallbackLogger` with its five named parameters only: what stable Rust can
/// define (it cannot define a variadic function), made a logger by [`variadic_logger`].
pub type fmi2CallbackLoggerNamed =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);

/// `logger` as the variadic [`fmi2CallbackLogger`] an FMU calls. On the C calling
/// conventions of x86-64 and AArch64 the named arguments of a variadic call arrive
/// where a function with only those parameters reads them, and the variadic ones are
/// simply not read; on other targets this is not defined.
#[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
pub fn variadic_logger(logger: fmi2CallbackLoggerNamed) -> fmi2CallbackLogger {
    // SAFETY: the two types differ only in the variadic tail, which `logger` does not
    // read; on these targets that is a valid callee of the variadic call (see above).
    unsafe { std::mem::transmute::<fmi2CallbackLoggerNamed, fmi2CallbackLogger>(logger) }
}

/// A logger that discards every message, for an importer that must pass one (FMI 2.0
/// requires it) and has nowhere to show them, such as a benchmark.
#[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
pub fn discarding_logger() -> fmi2CallbackLogger {
    unsafe extern "C" fn discard(
        _: fmi2ComponentEnvironment,
        _: fmi2String,
        _: fmi2Status,
        _: fmi2String,
        _: fmi2String,
    ) {
    }
    variadic_logger(discard)
}

/// `fmi2CallbackAllocateMemory`: `calloc`'s signature.
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`: `free`'s signature.
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`: the asynchronous `fmi2DoStep`'s notification.
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`. The standard makes every pointer but `stepFinished`
/// mandatory; `Option` lets an FMU check what an importer really passed.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// `logger`.
    pub logger: Option<fmi2CallbackLogger>,
    /// `allocateMemory`.
    pub allocate_memory: Option<fmi2CallbackAllocateMemory>,
    /// `freeMemory`.
    pub free_memory: Option<fmi2CallbackFreeMemory>,
    /// `stepFinished` (may be NULL).
    pub step_finished: Option<fmi2StepFinished>,
    /// `componentEnvironment`, passed back as the logger's first argument.
    pub component_environment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo` (Model Exchange).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub new_discrete_states_needed: fmi2Boolean,
    /// `terminateSimulation`.
    pub terminate_simulation: fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub values_of_continuous_states_changed: fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub next_event_time_defined: fmi2Boolean,
    /// `nextEventTime`.
    pub next_event_time: fmi2Real,
}

// The signatures, one per function of fmi2FunctionTypes.h, in its order.

/// `fmi2GetTypesPlatform`.
pub type fmi2GetTypesPlatformTYPE = unsafe extern "C" fn() -> *const c_char;
/// `fmi2GetVersion`.
pub type fmi2GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
/// `fmi2SetDebugLogging`.
pub type fmi2SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
/// `fmi2Instantiate`.
pub type fmi2InstantiateTYPE = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
/// `fmi2FreeInstance`.
pub type fmi2FreeInstanceTYPE = unsafe extern "C" fn(fmi2Component);
/// `fmi2SetupExperiment`.
pub type fmi2SetupExperimentTYPE = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    fmi2Real,
    fmi2Real,
    fmi2Boolean,
    fmi2Real,
) -> fmi2Status;
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`,
/// `fmi2Reset`, `fmi2EnterEventMode`, `fmi2EnterContinuousTimeMode`,
/// `fmi2CancelStep`: a call with the instance only.
pub type fmi2ComponentOnlyTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
/// `fmi2EnterInitializationMode`.
pub type fmi2EnterInitializationModeTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2ExitInitializationMode`.
pub type fmi2ExitInitializationModeTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2Terminate`.
pub type fmi2TerminateTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2Reset`.
pub type fmi2ResetTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2GetReal`.
pub type fmi2GetRealTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Real,
) -> fmi2Status;
/// `fmi2GetInteger`.
pub type fmi2GetIntegerTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Integer,
) -> fmi2Status;
/// `fmi2GetBoolean`.
pub type fmi2GetBooleanTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Boolean,
) -> fmi2Status;
/// `fmi2GetString`.
pub type fmi2GetStringTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2String,
) -> fmi2Status;
/// `fmi2SetReal`.
pub type fmi2SetRealTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
) -> fmi2Status;
/// `fmi2SetInteger`.
pub type fmi2SetIntegerTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
) -> fmi2Status;
/// `fmi2SetBoolean`.
pub type fmi2SetBooleanTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Boolean,
) -> fmi2Status;
/// `fmi2SetString`.
pub type fmi2SetStringTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2String,
) -> fmi2Status;
/// `fmi2GetFMUstate`.
pub type fmi2GetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
/// `fmi2SetFMUstate`.
pub type fmi2SetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
/// `fmi2FreeFMUstate`.
pub type fmi2FreeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
/// `fmi2SerializedFMUstateSize`.
pub type fmi2SerializedFMUstateSizeTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
/// `fmi2SerializeFMUstate`.
pub type fmi2SerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
/// `fmi2DeSerializeFMUstate`.
pub type fmi2DeSerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
/// `fmi2GetDirectionalDerivative`.
pub type fmi2GetDirectionalDerivativeTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
    *mut fmi2Real,
) -> fmi2Status;
/// `fmi2EnterEventMode`.
pub type fmi2EnterEventModeTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2NewDiscreteStates`.
pub type fmi2NewDiscreteStatesTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
/// `fmi2EnterContinuousTimeMode`.
pub type fmi2EnterContinuousTimeModeTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2CompletedIntegratorStep`.
pub type fmi2CompletedIntegratorStepTYPE = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    *mut fmi2Boolean,
    *mut fmi2Boolean,
) -> fmi2Status;
/// `fmi2SetTime`.
pub type fmi2SetTimeTYPE = unsafe extern "C" fn(fmi2Component, fmi2Real) -> fmi2Status;
/// `fmi2SetContinuousStates`.
pub type fmi2SetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
/// `fmi2GetDerivatives`, `fmi2GetEventIndicators`, `fmi2GetContinuousStates`,
/// `fmi2GetNominalsOfContinuousStates`: a vector of Reals out.
pub type fmi2GetRealVectorTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
/// `fmi2GetDerivatives`.
pub type fmi2GetDerivativesTYPE = fmi2GetRealVectorTYPE;
/// `fmi2GetEventIndicators`.
pub type fmi2GetEventIndicatorsTYPE = fmi2GetRealVectorTYPE;
/// `fmi2GetContinuousStates`.
pub type fmi2GetContinuousStatesTYPE = fmi2GetRealVectorTYPE;
/// `fmi2GetNominalsOfContinuousStates`.
pub type fmi2GetNominalsOfContinuousStatesTYPE = fmi2GetRealVectorTYPE;
/// `fmi2SetRealInputDerivatives`.
pub type fmi2SetRealInputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
/// `fmi2GetRealOutputDerivatives`.
pub type fmi2GetRealOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *mut fmi2Real,
) -> fmi2Status;
/// `fmi2DoStep`.
pub type fmi2DoStepTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
/// `fmi2CancelStep`.
pub type fmi2CancelStepTYPE = fmi2ComponentOnlyTYPE;
/// `fmi2GetStatus`.
pub type fmi2GetStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
/// `fmi2GetRealStatus`.
pub type fmi2GetRealStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
/// `fmi2GetIntegerStatus`.
pub type fmi2GetIntegerStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
/// `fmi2GetBooleanStatus`.
pub type fmi2GetBooleanStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
/// `fmi2GetStringStatus`.
pub type fmi2GetStringStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;

/// Every FMI 2.0 function, once: passes the list to the macro `$callback` as three
/// groups, `common` (25 functions), `co_simulation` (9) and `model_exchange` (10),
/// each a comma-separated list of `field: fmi2Symbol => fmi2SymbolTYPE` (a snake-case
/// name for a table field, the exported symbol, its signature in [`ffi`](crate::ffi)).
///
/// ```
/// macro_rules! count {
///     (common: [$($c:ident: $cs:ident => $ct:ident),*],
///      co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
///      model_exchange: [$($m:ident: $ms:ident => $mt:ident),*]) => {
///         [$(stringify!($cs)),*].len() + [$(stringify!($ss)),*].len() + [$(stringify!($ms)),*].len()
///     };
/// }
/// assert_eq!(fmi2::fmi2_functions!(count), 44);
/// ```
#[macro_export]
macro_rules! fmi2_functions {
    ($($callback:tt)+) => {
        $($callback)+! {
            common: [
                get_types_platform: fmi2GetTypesPlatform => fmi2GetTypesPlatformTYPE,
                get_version: fmi2GetVersion => fmi2GetVersionTYPE,
                set_debug_logging: fmi2SetDebugLogging => fmi2SetDebugLoggingTYPE,
                instantiate: fmi2Instantiate => fmi2InstantiateTYPE,
                free_instance: fmi2FreeInstance => fmi2FreeInstanceTYPE,
                setup_experiment: fmi2SetupExperiment => fmi2SetupExperimentTYPE,
                enter_initialization_mode: fmi2EnterInitializationMode => fmi2EnterInitializationModeTYPE,
                exit_initialization_mode: fmi2ExitInitializationMode => fmi2ExitInitializationModeTYPE,
                terminate: fmi2Terminate => fmi2TerminateTYPE,
                reset: fmi2Reset => fmi2ResetTYPE,
                get_real: fmi2GetReal => fmi2GetRealTYPE,
                get_integer: fmi2GetInteger => fmi2GetIntegerTYPE,
                get_boolean: fmi2GetBoolean => fmi2GetBooleanTYPE,
                get_string: fmi2GetString => fmi2GetStringTYPE,
                set_real: fmi2SetReal => fmi2SetRealTYPE,
                set_integer: fmi2SetInteger => fmi2SetIntegerTYPE,
                set_boolean: fmi2SetBoolean => fmi2SetBooleanTYPE,
                set_string: fmi2SetString => fmi2SetStringTYPE,
                get_fmu_state: fmi2GetFMUstate => fmi2GetFMUstateTYPE,
                set_fmu_state: fmi2SetFMUstate => fmi2SetFMUstateTYPE,
                free_fmu_state: fmi2FreeFMUstate => fmi2FreeFMUstateTYPE,
                serialized_fmu_state_size: fmi2SerializedFMUstateSize => fmi2SerializedFMUstateSizeTYPE,
                serialize_fmu_state: fmi2SerializeFMUstate => fmi2SerializeFMUstateTYPE,
                deserialize_fmu_state: fmi2DeSerializeFMUstate => fmi2DeSerializeFMUstateTYPE,
                get_directional_derivative: fmi2GetDirectionalDerivative => fmi2GetDirectionalDerivativeTYPE
            ],
            co_simulation: [
                set_real_input_derivatives: fmi2SetRealInputDerivatives => fmi2SetRealInputDerivativesTYPE,
                get_real_output_derivatives: fmi2GetRealOutputDerivatives => fmi2GetRealOutputDerivativesTYPE,
                do_step: fmi2DoStep => fmi2DoStepTYPE,
                cancel_step: fmi2CancelStep => fmi2CancelStepTYPE,
                get_status: fmi2GetStatus => fmi2GetStatusTYPE,
                get_real_status: fmi2GetRealStatus => fmi2GetRealStatusTYPE,
                get_integer_status: fmi2GetIntegerStatus => fmi2GetIntegerStatusTYPE,
                get_boolean_status: fmi2GetBooleanStatus => fmi2GetBooleanStatusTYPE,
                get_string_status: fmi2GetStringStatus => fmi2GetStringStatusTYPE
            ],
            model_exchange: [
                enter_event_mode: fmi2EnterEventMode => fmi2EnterEventModeTYPE,
                new_discrete_states: fmi2NewDiscreteStates => fmi2NewDiscreteStatesTYPE,
                enter_continuous_time_mode: fmi2EnterContinuousTimeMode => fmi2EnterContinuousTimeModeTYPE,
                completed_integrator_step: fmi2CompletedIntegratorStep => fmi2CompletedIntegratorStepTYPE,
                set_time: fmi2SetTime => fmi2SetTimeTYPE,
                set_continuous_states: fmi2SetContinuousStates => fmi2SetContinuousStatesTYPE,
                get_derivatives: fmi2GetDerivatives => fmi2GetDerivativesTYPE,
                get_event_indicators: fmi2GetEventIndicators => fmi2GetEventIndicatorsTYPE,
                get_continuous_states: fmi2GetContinuousStates => fmi2GetContinuousStatesTYPE,
                get_nominals_of_continuous_states: fmi2GetNominalsOfContinuousStates => fmi2GetNominalsOfContinuousStatesTYPE
            ]
        }
    };
}

/// Checks, at compile time, that every function of
/// [`fmi2_functions!`](crate::fmi2_functions) is defined where this is invoked, with
/// exactly its FMI 2.0 signature: `fmi2::fmi2_functions!(fmi2::assert_exports)` after
/// the exports. A missing function or a wrong parameter type is a compile error.
#[macro_export]
macro_rules! assert_exports {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*]) => {
        $( const _: $crate::ffi::$ct = $cs; )*
        $( const _: $crate::ffi::$st = $ss; )*
        $( const _: $crate::ffi::$mt = $ms; )*
    };
}

/// The symbols of every function, NUL-free, in the order of
/// [`fmi2_functions!`](crate::fmi2_functions): common, Co-Simulation, Model Exchange.
#[macro_export]
macro_rules! fmi2_symbols {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*]) => {
        (
            &[$(stringify!($cs)),*],
            &[$(stringify!($ss)),*],
            &[$(stringify!($ms)),*],
        )
    };
}

/// The exported symbols by group: (common, Co-Simulation, Model Exchange).
pub const SYMBOLS: (&[&str], &[&str], &[&str]) = crate::fmi2_functions!(crate::fmi2_symbols);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_has_every_function_of_the_standard_once() {
        let (common, co_simulation, model_exchange) = SYMBOLS;
        assert_eq!(
            (common.len(), co_simulation.len(), model_exchange.len()),
            (25, 9, 10)
        );
        let mut all: Vec<&str> = [common, co_simulation, model_exchange].concat();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), 44);
        // Every symbol of the standard's header is in the list, and nothing else.
        let header = include_str!("../../../shared/reference-fmus/include/fmi2FunctionTypes.h");
        let mut declared: Vec<&str> = header
            .split("typedef")
            .skip(1)
            .filter_map(|t| {
                let name = t.split('(').next()?.split_whitespace().last()?;
                name.strip_suffix("TYPE").map(|n| n.trim_start_matches('*'))
            })
            .filter(|n| n.starts_with("fmi2") && !n.starts_with("fmi2Callback"))
            .collect();
        declared.sort_unstable();
        declared.dedup();
        assert_eq!(all, declared);
    }
}
