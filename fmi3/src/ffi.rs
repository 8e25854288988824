//! The FMI 3.0 C ABI: types, constants and the signature of every function, as
//! `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h` declare them.
//!
//! The names are the standard's (hence `non_camel_case_types`). Each function's
//! signature is a function-pointer type named as its C typedef (`fmi3DoStepTYPE`);
//! [`fmi3_functions!`](crate::fmi3_functions) lists every function once, with its
//! symbol and that type.
#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_void};

/// `fmi3Instance`: the instance, as the FMU hands it out.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer, passed back to its callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: a saved FMU state.
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference` (`uint32_t`).
pub type fmi3ValueReference = u32;
/// `fmi3Float32` (`float`).
pub type fmi3Float32 = f32;
/// `fmi3Float64` (`double`).
pub type fmi3Float64 = f64;
/// `fmi3Int8`.
pub type fmi3Int8 = i8;
/// `fmi3UInt8`.
pub type fmi3UInt8 = u8;
/// `fmi3Int16`.
pub type fmi3Int16 = i16;
/// `fmi3UInt16`.
pub type fmi3UInt16 = u16;
/// `fmi3Int32`.
pub type fmi3Int32 = i32;
/// `fmi3UInt32`.
pub type fmi3UInt32 = u32;
/// `fmi3Int64`.
pub type fmi3Int64 = i64;
/// `fmi3UInt64`.
pub type fmi3UInt64 = u64;
/// `fmi3Boolean` (C `bool`, which Rust's `bool` matches in size and ABI).
pub type fmi3Boolean = bool;
/// `fmi3Char`.
pub type fmi3Char = c_char;
/// `fmi3String`: a NUL-terminated UTF-8 string.
pub type fmi3String = *const fmi3Char;
/// `fmi3Byte`.
pub type fmi3Byte = u8;
/// `fmi3Binary`: bytes whose length is passed separately.
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock` (C `bool`).
pub type fmi3Clock = bool;
/// `fmi3Status`: [`FMI3_OK`] .. [`FMI3_FATAL`].
pub type fmi3Status = i32;
/// `fmi3DependencyKind`: [`FMI3_INDEPENDENT`] .. [`FMI3_DEPENDENT`].
pub type fmi3DependencyKind = i32;
/// `fmi3IntervalQualifier`.
pub type fmi3IntervalQualifier = i32;

/// `fmi3OK`.
pub const FMI3_OK: fmi3Status = 0;
/// `fmi3Warning`.
pub const FMI3_WARNING: fmi3Status = 1;
/// `fmi3Discard`.
pub const FMI3_DISCARD: fmi3Status = 2;
/// `fmi3Error`.
pub const FMI3_ERROR: fmi3Status = 3;
/// `fmi3Fatal`.
pub const FMI3_FATAL: fmi3Status = 4;

/// `fmi3Independent`.
pub const FMI3_INDEPENDENT: fmi3DependencyKind = 0;
/// `fmi3Constant`.
pub const FMI3_CONSTANT: fmi3DependencyKind = 1;
/// `fmi3Fixed`.
pub const FMI3_FIXED: fmi3DependencyKind = 2;
/// `fmi3Tunable`.
pub const FMI3_TUNABLE: fmi3DependencyKind = 3;
/// `fmi3Discrete`.
pub const FMI3_DISCRETE: fmi3DependencyKind = 4;
/// `fmi3Dependent`.
pub const FMI3_DEPENDENT: fmi3DependencyKind = 5;

/// `fmi3IntervalNotYetKnown`.
pub const FMI3_INTERVAL_NOT_YET_KNOWN: fmi3IntervalQualifier = 0;
/// `fmi3IntervalUnchanged`.
pub const FMI3_INTERVAL_UNCHANGED: fmi3IntervalQualifier = 1;
/// `fmi3IntervalChanged`.
pub const FMI3_INTERVAL_CHANGED: fmi3IntervalQualifier = 2;

/// The value `fmi3GetVersion` returns.
pub const FMI3_VERSION: &str = "3.0";

/// `fmi3LogMessageCallback`: `void logMessage(env, status, category, message)`. Unlike
/// FMI 2.0's logger it is not variadic, and an importer may pass NULL.
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
/// `fmi3ClockUpdateCallback` (Scheduled Execution).
pub type fmi3ClockUpdateCallback = unsafe extern "C" fn(fmi3InstanceEnvironment);
/// `fmi3IntermediateUpdateCallback` (Co-Simulation).
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    fmi3Float64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
);
/// `fmi3LockPreemptionCallback` (Scheduled Execution).
pub type fmi3LockPreemptionCallback = unsafe extern "C" fn();
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution).
pub type fmi3UnlockPreemptionCallback = unsafe extern "C" fn();

// The signatures, in the order of fmi3FunctionTypes.h.

/// A function of the instance alone: `fmi3Status f(fmi3Instance)`.
pub type fmi3InstanceOnlyTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;

/// `fmi3GetVersion`.
pub type fmi3GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
/// `fmi3SetDebugLogging`.
pub type fmi3SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
/// `fmi3InstantiateModelExchange`.
pub type fmi3InstantiateModelExchangeTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    Option<fmi3LogMessageCallback>,
) -> fmi3Instance;
/// `fmi3InstantiateCoSimulation`.
pub type fmi3InstantiateCoSimulationTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const fmi3ValueReference,
    usize,
    fmi3InstanceEnvironment,
    Option<fmi3LogMessageCallback>,
    Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance;
/// `fmi3InstantiateScheduledExecution`.
pub type fmi3InstantiateScheduledExecutionTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    Option<fmi3LogMessageCallback>,
    Option<fmi3ClockUpdateCallback>,
    Option<fmi3LockPreemptionCallback>,
    Option<fmi3UnlockPreemptionCallback>,
) -> fmi3Instance;
/// `fmi3FreeInstance`.
pub type fmi3FreeInstanceTYPE = unsafe extern "C" fn(fmi3Instance);
/// `fmi3EnterInitializationMode`.
pub type fmi3EnterInitializationModeTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Boolean,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    fmi3Float64,
) -> fmi3Status;
/// `fmi3ExitInitializationMode`.
pub type fmi3ExitInitializationModeTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3EnterEventMode`.
pub type fmi3EnterEventModeTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3Terminate`.
pub type fmi3TerminateTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3Reset`.
pub type fmi3ResetTYPE = fmi3InstanceOnlyTYPE;

/// The getter and setter of one type: `fmi3GetT(instance, vrs, nvr, values, nValues)`
/// and `fmi3SetT(...)` with `const` values.
macro_rules! accessors {
    ($($get:ident, $set:ident: $t:ty;)*) => {
        $(
            #[doc = concat!("`", stringify!($get), "`, without the `TYPE` suffix.")]
            pub type $get = unsafe extern "C" fn(
                fmi3Instance,
                *const fmi3ValueReference,
                usize,
                *mut $t,
                usize,
            ) -> fmi3Status;
            #[doc = concat!("`", stringify!($set), "`, without the `TYPE` suffix.")]
            pub type $set = unsafe extern "C" fn(
                fmi3Instance,
                *const fmi3ValueReference,
                usize,
                *const $t,
                usize,
            ) -> fmi3Status;
        )*
    };
}

accessors! {
    fmi3GetFloat32TYPE, fmi3SetFloat32TYPE: fmi3Float32;
    fmi3GetFloat64TYPE, fmi3SetFloat64TYPE: fmi3Float64;
    fmi3GetInt8TYPE, fmi3SetInt8TYPE: fmi3Int8;
    fmi3GetUInt8TYPE, fmi3SetUInt8TYPE: fmi3UInt8;
    fmi3GetInt16TYPE, fmi3SetInt16TYPE: fmi3Int16;
    fmi3GetUInt16TYPE, fmi3SetUInt16TYPE: fmi3UInt16;
    fmi3GetInt32TYPE, fmi3SetInt32TYPE: fmi3Int32;
    fmi3GetUInt32TYPE, fmi3SetUInt32TYPE: fmi3UInt32;
    fmi3GetInt64TYPE, fmi3SetInt64TYPE: fmi3Int64;
    fmi3GetUInt64TYPE, fmi3SetUInt64TYPE: fmi3UInt64;
    fmi3GetBooleanTYPE, fmi3SetBooleanTYPE: fmi3Boolean;
    fmi3GetStringTYPE, fmi3SetStringTYPE: fmi3String;
}

/// `fmi3GetBinary`: values and their sizes.
pub type fmi3GetBinaryTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut usize,
    *mut fmi3Binary,
    usize,
) -> fmi3Status;
/// `fmi3GetClock`.
pub type fmi3GetClockTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3Clock,
) -> fmi3Status;
/// `fmi3SetBinary`.
pub type fmi3SetBinaryTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const usize,
    *const fmi3Binary,
    usize,
) -> fmi3Status;
/// `fmi3SetClock`.
pub type fmi3SetClockTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Clock,
) -> fmi3Status;
/// `fmi3GetNumberOfVariableDependencies`.
pub type fmi3GetNumberOfVariableDependenciesTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
/// `fmi3GetVariableDependencies`.
pub type fmi3GetVariableDependenciesTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3ValueReference,
    *mut usize,
    *mut fmi3ValueReference,
    *mut usize,
    *mut fmi3DependencyKind,
    usize,
) -> fmi3Status;
/// `fmi3GetFMUState`.
pub type fmi3GetFMUStateTYPE = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
/// `fmi3SetFMUState`.
pub type fmi3SetFMUStateTYPE = unsafe extern "C" fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
/// `fmi3FreeFMUState`.
pub type fmi3FreeFMUStateTYPE = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
/// `fmi3SerializedFMUStateSize`.
pub type fmi3SerializedFMUStateSizeTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
/// `fmi3SerializeFMUState`.
pub type fmi3SerializeFMUStateTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
/// `fmi3DeserializeFMUState`.
pub type fmi3DeserializeFMUStateTYPE =
    unsafe extern "C" fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
/// `fmi3GetDirectionalDerivative` and `fmi3GetAdjointDerivative`: unknowns, knowns,
/// seed, sensitivity.
pub type fmi3PartialDerivativeTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
    usize,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;
/// `fmi3GetDirectionalDerivative`.
pub type fmi3GetDirectionalDerivativeTYPE = fmi3PartialDerivativeTYPE;
/// `fmi3GetAdjointDerivative`.
pub type fmi3GetAdjointDerivativeTYPE = fmi3PartialDerivativeTYPE;
/// `fmi3EnterConfigurationMode`.
pub type fmi3EnterConfigurationModeTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3ExitConfigurationMode`.
pub type fmi3ExitConfigurationModeTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3GetIntervalDecimal`.
pub type fmi3GetIntervalDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3Float64,
    *mut fmi3IntervalQualifier,
) -> fmi3Status;
/// `fmi3GetIntervalFraction`.
pub type fmi3GetIntervalFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3UInt64,
    *mut fmi3UInt64,
    *mut fmi3IntervalQualifier,
) -> fmi3Status;
/// `fmi3GetShiftDecimal`.
pub type fmi3GetShiftDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3Float64,
) -> fmi3Status;
/// `fmi3GetShiftFraction`.
pub type fmi3GetShiftFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3UInt64,
    *mut fmi3UInt64,
) -> fmi3Status;
/// `fmi3SetIntervalDecimal`.
pub type fmi3SetIntervalDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
) -> fmi3Status;
/// `fmi3SetIntervalFraction`.
pub type fmi3SetIntervalFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3UInt64,
    *const fmi3UInt64,
) -> fmi3Status;
/// `fmi3SetShiftDecimal`.
pub type fmi3SetShiftDecimalTYPE = fmi3SetIntervalDecimalTYPE;
/// `fmi3SetShiftFraction`.
pub type fmi3SetShiftFractionTYPE = fmi3SetIntervalFractionTYPE;
/// `fmi3EvaluateDiscreteStates`.
pub type fmi3EvaluateDiscreteStatesTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3UpdateDiscreteStates`.
pub type fmi3UpdateDiscreteStatesTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
/// `fmi3EnterContinuousTimeMode`.
pub type fmi3EnterContinuousTimeModeTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3CompletedIntegratorStep`.
pub type fmi3CompletedIntegratorStepTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
) -> fmi3Status;
/// `fmi3SetTime`.
pub type fmi3SetTimeTYPE = unsafe extern "C" fn(fmi3Instance, fmi3Float64) -> fmi3Status;
/// `fmi3SetContinuousStates`.
pub type fmi3SetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
/// A function that fills an array of `fmi3Float64`: `f(instance, values, n)`.
pub type fmi3Float64ArrayTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
/// `fmi3GetContinuousStateDerivatives`.
pub type fmi3GetContinuousStateDerivativesTYPE = fmi3Float64ArrayTYPE;
/// `fmi3GetEventIndicators`.
pub type fmi3GetEventIndicatorsTYPE = fmi3Float64ArrayTYPE;
/// `fmi3GetContinuousStates`.
pub type fmi3GetContinuousStatesTYPE = fmi3Float64ArrayTYPE;
/// `fmi3GetNominalsOfContinuousStates`.
pub type fmi3GetNominalsOfContinuousStatesTYPE = fmi3Float64ArrayTYPE;
/// `fmi3GetNumberOfEventIndicators`.
pub type fmi3GetNumberOfEventIndicatorsTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut usize) -> fmi3Status;
/// `fmi3GetNumberOfContinuousStates`.
pub type fmi3GetNumberOfContinuousStatesTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut usize) -> fmi3Status;
/// `fmi3EnterStepMode`.
pub type fmi3EnterStepModeTYPE = fmi3InstanceOnlyTYPE;
/// `fmi3GetOutputDerivatives`.
pub type fmi3GetOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Int32,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;
/// `fmi3DoStep`.
pub type fmi3DoStepTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
/// `fmi3ActivateModelPartition`.
pub type fmi3ActivateModelPartitionTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3ValueReference, fmi3Float64) -> fmi3Status;

/// Every FMI 3.0 function, once: passes the list to the macro `$callback` as four
/// groups, `common` (61 functions, the ones every interface has, the three
/// `fmi3Instantiate*` included), `model_exchange` (10), `co_simulation` (3) and
/// `scheduled_execution` (1), each a comma-separated list of
/// `field: fmi3Symbol => fmi3SymbolTYPE` (a snake-case name for a table field, the
/// exported symbol, its signature in [`ffi`](crate::ffi)).
///
/// ```
/// macro_rules! count {
///     (common: [$($c:ident: $cs:ident => $ct:ident),*],
///      model_exchange: [$($m:ident: $ms:ident => $mt:ident),*],
///      co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
///      scheduled_execution: [$($e:ident: $es:ident => $et:ident),*]) => {
///         [$(stringify!($cs),)* $(stringify!($ms),)* $(stringify!($ss),)* $(stringify!($es),)*].len()
///     };
/// }
/// assert_eq!(fmi3::fmi3_functions!(count), 75);
/// ```
#[macro_export]
macro_rules! fmi3_functions {
    ($($callback:tt)+) => {
        $($callback)+! {
            common: [
                get_version: fmi3GetVersion => fmi3GetVersionTYPE,
                set_debug_logging: fmi3SetDebugLogging => fmi3SetDebugLoggingTYPE,
                instantiate_model_exchange: fmi3InstantiateModelExchange => fmi3InstantiateModelExchangeTYPE,
                instantiate_co_simulation: fmi3InstantiateCoSimulation => fmi3InstantiateCoSimulationTYPE,
                instantiate_scheduled_execution: fmi3InstantiateScheduledExecution => fmi3InstantiateScheduledExecutionTYPE,
                free_instance: fmi3FreeInstance => fmi3FreeInstanceTYPE,
                enter_initialization_mode: fmi3EnterInitializationMode => fmi3EnterInitializationModeTYPE,
                exit_initialization_mode: fmi3ExitInitializationMode => fmi3ExitInitializationModeTYPE,
                enter_event_mode: fmi3EnterEventMode => fmi3EnterEventModeTYPE,
                terminate: fmi3Terminate => fmi3TerminateTYPE,
                reset: fmi3Reset => fmi3ResetTYPE,
                get_float32: fmi3GetFloat32 => fmi3GetFloat32TYPE,
                get_float64: fmi3GetFloat64 => fmi3GetFloat64TYPE,
                get_int8: fmi3GetInt8 => fmi3GetInt8TYPE,
                get_uint8: fmi3GetUInt8 => fmi3GetUInt8TYPE,
                get_int16: fmi3GetInt16 => fmi3GetInt16TYPE,
                get_uint16: fmi3GetUInt16 => fmi3GetUInt16TYPE,
                get_int32: fmi3GetInt32 => fmi3GetInt32TYPE,
                get_uint32: fmi3GetUInt32 => fmi3GetUInt32TYPE,
                get_int64: fmi3GetInt64 => fmi3GetInt64TYPE,
                get_uint64: fmi3GetUInt64 => fmi3GetUInt64TYPE,
                get_boolean: fmi3GetBoolean => fmi3GetBooleanTYPE,
                get_string: fmi3GetString => fmi3GetStringTYPE,
                get_binary: fmi3GetBinary => fmi3GetBinaryTYPE,
                get_clock: fmi3GetClock => fmi3GetClockTYPE,
                set_float32: fmi3SetFloat32 => fmi3SetFloat32TYPE,
                set_float64: fmi3SetFloat64 => fmi3SetFloat64TYPE,
                set_int8: fmi3SetInt8 => fmi3SetInt8TYPE,
                set_uint8: fmi3SetUInt8 => fmi3SetUInt8TYPE,
                set_int16: fmi3SetInt16 => fmi3SetInt16TYPE,
                set_uint16: fmi3SetUInt16 => fmi3SetUInt16TYPE,
                set_int32: fmi3SetInt32 => fmi3SetInt32TYPE,
                set_uint32: fmi3SetUInt32 => fmi3SetUInt32TYPE,
                set_int64: fmi3SetInt64 => fmi3SetInt64TYPE,
                set_uint64: fmi3SetUInt64 => fmi3SetUInt64TYPE,
                set_boolean: fmi3SetBoolean => fmi3SetBooleanTYPE,
                set_string: fmi3SetString => fmi3SetStringTYPE,
                set_binary: fmi3SetBinary => fmi3SetBinaryTYPE,
                set_clock: fmi3SetClock => fmi3SetClockTYPE,
                get_number_of_variable_dependencies: fmi3GetNumberOfVariableDependencies => fmi3GetNumberOfVariableDependenciesTYPE,
                get_variable_dependencies: fmi3GetVariableDependencies => fmi3GetVariableDependenciesTYPE,
                get_fmu_state: fmi3GetFMUState => fmi3GetFMUStateTYPE,
                set_fmu_state: fmi3SetFMUState => fmi3SetFMUStateTYPE,
                free_fmu_state: fmi3FreeFMUState => fmi3FreeFMUStateTYPE,
                serialized_fmu_state_size: fmi3SerializedFMUStateSize => fmi3SerializedFMUStateSizeTYPE,
                serialize_fmu_state: fmi3SerializeFMUState => fmi3SerializeFMUStateTYPE,
                deserialize_fmu_state: fmi3DeserializeFMUState => fmi3DeserializeFMUStateTYPE,
                get_directional_derivative: fmi3GetDirectionalDerivative => fmi3GetDirectionalDerivativeTYPE,
                get_adjoint_derivative: fmi3GetAdjointDerivative => fmi3GetAdjointDerivativeTYPE,
                enter_configuration_mode: fmi3EnterConfigurationMode => fmi3EnterConfigurationModeTYPE,
                exit_configuration_mode: fmi3ExitConfigurationMode => fmi3ExitConfigurationModeTYPE,
                get_interval_decimal: fmi3GetIntervalDecimal => fmi3GetIntervalDecimalTYPE,
                get_interval_fraction: fmi3GetIntervalFraction => fmi3GetIntervalFractionTYPE,
                get_shift_decimal: fmi3GetShiftDecimal => fmi3GetShiftDecimalTYPE,
                get_shift_fraction: fmi3GetShiftFraction => fmi3GetShiftFractionTYPE,
                set_interval_decimal: fmi3SetIntervalDecimal => fmi3SetIntervalDecimalTYPE,
                set_interval_fraction: fmi3SetIntervalFraction => fmi3SetIntervalFractionTYPE,
                set_shift_decimal: fmi3SetShiftDecimal => fmi3SetShiftDecimalTYPE,
                set_shift_fraction: fmi3SetShiftFraction => fmi3SetShiftFractionTYPE,
                evaluate_discrete_states: fmi3EvaluateDiscreteStates => fmi3EvaluateDiscreteStatesTYPE,
                update_discrete_states: fmi3UpdateDiscreteStates => fmi3UpdateDiscreteStatesTYPE
            ],
            model_exchange: [
                enter_continuous_time_mode: fmi3EnterContinuousTimeMode => fmi3EnterContinuousTimeModeTYPE,
                completed_integrator_step: fmi3CompletedIntegratorStep => fmi3CompletedIntegratorStepTYPE,
                set_time: fmi3SetTime => fmi3SetTimeTYPE,
                set_continuous_states: fmi3SetContinuousStates => fmi3SetContinuousStatesTYPE,
                get_continuous_state_derivatives: fmi3GetContinuousStateDerivatives => fmi3GetContinuousStateDerivativesTYPE,
                get_event_indicators: fmi3GetEventIndicators => fmi3GetEventIndicatorsTYPE,
                get_continuous_states: fmi3GetContinuousStates => fmi3GetContinuousStatesTYPE,
                get_nominals_of_continuous_states: fmi3GetNominalsOfContinuousStates => fmi3GetNominalsOfContinuousStatesTYPE,
                get_number_of_event_indicators: fmi3GetNumberOfEventIndicators => fmi3GetNumberOfEventIndicatorsTYPE,
                get_number_of_continuous_states: fmi3GetNumberOfContinuousStates => fmi3GetNumberOfContinuousStatesTYPE
            ],
            co_simulation: [
                enter_step_mode: fmi3EnterStepMode => fmi3EnterStepModeTYPE,
                get_output_derivatives: fmi3GetOutputDerivatives => fmi3GetOutputDerivativesTYPE,
                do_step: fmi3DoStep => fmi3DoStepTYPE
            ],
            scheduled_execution: [
                activate_model_partition: fmi3ActivateModelPartition => fmi3ActivateModelPartitionTYPE
            ]
        }
    };
}

/// Checks, at compile time, that every function of
/// [`fmi3_functions!`](crate::fmi3_functions) is defined where this is invoked, with
/// exactly its FMI 3.0 signature: `fmi3::fmi3_functions!(fmi3::assert_exports)` after
/// the exports. A missing function or a wrong parameter type is a compile error.
#[macro_export]
macro_rules! assert_exports {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     scheduled_execution: [$($e:ident: $es:ident => $et:ident),*]) => {
        $( const _: $crate::ffi::$ct = $cs; )*
        $( const _: $crate::ffi::$mt = $ms; )*
        $( const _: $crate::ffi::$st = $ss; )*
        $( const _: $crate::ffi::$et = $es; )*
    };
}

/// The symbols of every function, in the order of
/// [`fmi3_functions!`](crate::fmi3_functions): common, Model Exchange, Co-Simulation,
/// Scheduled Execution.
#[macro_export]
macro_rules! fmi3_symbols {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     scheduled_execution: [$($e:ident: $es:ident => $et:ident),*]) => {
        (
            &[$(stringify!($cs)),*],
            &[$(stringify!($ms)),*],
            &[$(stringify!($ss)),*],
            &[$(stringify!($es)),*],
        )
    };
}

/// The exported symbols by group: (common, Model Exchange, Co-Simulation, Scheduled
/// Execution).
pub const SYMBOLS: (&[&str], &[&str], &[&str], &[&str]) =
    crate::fmi3_functions!(crate::fmi3_symbols);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_has_every_function_of_the_standard_once() {
        let (common, model_exchange, co_simulation, scheduled) = SYMBOLS;
        assert_eq!(
            (
                common.len(),
                model_exchange.len(),
                co_simulation.len(),
                scheduled.len()
            ),
            (61, 10, 3, 1)
        );
        let mut all: Vec<&str> = [common, model_exchange, co_simulation, scheduled].concat();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), 75);
        // Every function typedef of the standard's header is in the list, and nothing
        // else (the callback typedefs end in `Callback`, not `TYPE`).
        let header = include_str!("../../../shared/reference-fmus/include/fmi3FunctionTypes.h");
        let mut declared: Vec<&str> = header
            .split("typedef")
            .skip(1)
            .filter_map(|t| {
                let name = t.split('(').next()?.split_whitespace().last()?;
                name.strip_suffix("TYPE").map(|n| n.trim_start_matches('*'))
            })
            .collect();
        declared.sort_unstable();
        declared.dedup();
        assert_eq!(all, declared);
    }

    #[test]
    fn c_bool_is_one_byte() {
        assert_eq!(std::mem::size_of::<fmi3Boolean>(), 1);
    }
}
