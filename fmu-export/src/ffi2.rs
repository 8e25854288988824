//! The C ABI: FMI 2.0 types and the generic bodies of the exported functions.
//!
//! This module holds the `unsafe` code of the FMI 2.0 calls; the only other FMI 2.0
//! `unsafe` block is the logger's call of the importer's callback ([`LogSink`], in the
//! logging module). Every entry point has the same shape:
//! check the component and the pointer arguments, run the call inside `catch_unwind`,
//! call a safe [`Instance`] method, and turn its `Result` into an `fmi2Status` in
//! `finish`. A panic never crosses the C boundary: it is logged, the instance is put
//! in the `Error` state, and the call returns `fmi2Error`.
#![allow(non_camel_case_types)]

use crate::instance::{FmuKind, Instance, StatusKind};
use crate::logging::{Category, LogCallback, Logger};
use crate::state::Function;
use crate::{Failure, FailureStatus, FmuModel, Success};
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

// The C types, constants and structs are the shared FMI 2.0 vocabulary's.
pub use fmi2::ffi::*;

// Defined beside the logger that owns it; named here, where the C callbacks are.
pub use crate::logging::LogSink;

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

#[inline]
fn status_of(result: crate::Result) -> fmi2Status {
    match result {
        Ok(Success::Ok) => FMI2_OK,
        Ok(Success::Warning) => FMI2_WARNING,
        Err(Failure {
            status: FailureStatus::Discard,
            ..
        }) => FMI2_DISCARD,
        Err(Failure {
            status: FailureStatus::Error,
            ..
        }) => FMI2_ERROR,
    }
}

/// The text of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// Maps a call's result to its status, logging the failure.
#[inline]
fn finish<M: FmuModel>(instance: &Instance<M>, result: crate::Result) -> fmi2Status {
    if let Err(failure) = &result {
        log_failure(instance, failure);
    }
    status_of(result)
}

#[cold]
#[inline(never)]
fn log_failure<M: FmuModel>(instance: &Instance<M>, failure: &Failure) {
    instance.log_failure(failure);
}

/// Runs `body` on the instance behind `c` after the state-machine check, catching panics.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same `M` and not
/// yet freed.
pub(crate) unsafe fn call<M: FmuModel>(
    c: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> crate::Result,
) -> fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    let instance = c as *mut Instance<M>;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the contract above, `c` is a live instance of M, and the
        // importer does not call into one instance from two threads at once.
        let instance = unsafe { &mut *instance };
        let result = instance.check_state(function).and_then(|()| body(instance));
        finish(instance, result)
    }));
    outcome.unwrap_or_else(|payload| {
        // SAFETY: as above; the panicking borrow has ended.
        panicked(unsafe { &mut *instance }, function, payload.as_ref())
    })
}

/// After a panic inside a call: poisons the instance and logs what happened.
#[cold]
#[inline(never)]
fn panicked<M: FmuModel>(
    instance: &mut Instance<M>,
    function: Function,
    payload: &(dyn std::any::Any + Send),
) -> fmi2Status {
    instance.poison();
    let message = format!(
        "{}: internal error (a Rust panic, now caught): {}; the instance is unusable until {}",
        instance.name_of(function),
        panic_message(payload),
        instance.name_of(Function::Reset)
    );
    // Logging itself must not unwind either.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        instance.logger().log(Category::Error, &message)
    }));
    FMI2_ERROR
}

/// Borrows `n` elements at `ptr` as a slice; NULL is allowed only when `n == 0`.
///
/// # Safety
/// If non-NULL, `ptr` must point to `n` valid elements.
#[inline(always)]
pub(crate) unsafe fn in_slice<'a, T>(
    ptr: *const T,
    n: usize,
    function: &str,
    what: &str,
) -> crate::Result<&'a [T]> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(null_array(function, what, n))
    } else {
        // SAFETY: non-NULL and, per the FMI contract, n elements long.
        Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

#[cold]
#[inline(never)]
fn null_array(function: &str, what: &str, n: usize) -> Failure {
    Failure::error(format!("{function}: {what} is NULL but its length is {n}"))
}

/// Like [`in_slice`], for an output array.
///
/// # Safety
/// If non-NULL, `ptr` must point to `n` writable elements.
#[inline(always)]
pub(crate) unsafe fn out_slice<'a, T>(
    ptr: *mut T,
    n: usize,
    function: &str,
    what: &str,
) -> crate::Result<&'a mut [T]> {
    if n == 0 {
        Ok(&mut [])
    } else if ptr.is_null() {
        Err(null_array(function, what, n))
    } else {
        // SAFETY: non-NULL and, per the FMI contract, n writable elements.
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// Reads a C string argument.
///
/// # Safety
/// If non-NULL, `s` must be a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(s: fmi2String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-NULL and NUL-terminated per the FMI contract.
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

/// Keeps this library loaded for the rest of the process, from the first instantiation
/// on: Windows' counterpart of the `-z nodelete` the ELF builds are linked with (see the
/// FMU crates' `build.rs`). Importers free the library after the last instance; without
/// this, every load and unload of a DLL leaks the thread-local slots the Rust runtime
/// allocated in it, until a later load aborts with "out of TLS indexes", and a
/// thread-local destructor may still run on unmapped code. Pinned, a later
/// `FreeLibrary` leaves it in place and a later `LoadLibrary` finds it. Called by both
/// standards' instantiate functions; a no-op elsewhere, where the linker did it.
pub(crate) fn keep_loaded() -> Result<(), String> {
    #[cfg(windows)]
    {
        use std::sync::atomic::{AtomicBool, Ordering};
        // One Win32 function and two constants (`libloaderapi.h`), declared here rather
        // than taken from `windows-sys`, which would be a dependency of every FMU for
        // this alone.
        const GET_MODULE_HANDLE_EX_FLAG_PIN: u32 = 0x1;
        const GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS: u32 = 0x4;
        #[link(name = "kernel32")]
        unsafe extern "system" {
            fn GetModuleHandleExW(
                flags: u32,
                module_name: *const u16,
                module: *mut *mut std::ffi::c_void,
            ) -> i32;
        }
        static PINNED: AtomicBool = AtomicBool::new(false);
        if PINNED.load(Ordering::Acquire) {
            return Ok(());
        }
        let mut module = std::ptr::null_mut();
        // SAFETY: with FLAG_FROM_ADDRESS the name is an address inside the module to pin:
        // this function's own code. `module` is a writable handle variable.
        let pinned = unsafe {
            GetModuleHandleExW(
                GET_MODULE_HANDLE_EX_FLAG_PIN | GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS,
                keep_loaded as *const u16,
                &mut module,
            )
        };
        if pinned == 0 {
            return Err(format!(
                "cannot pin the library in memory (GetModuleHandleExW: {}); unloading it may crash the importer",
                std::io::Error::last_os_error()
            ));
        }
        PINNED.store(true, Ordering::Release);
    }
    Ok(())
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the FMI contract, `functions` is NULL or valid for the call.
        let functions = unsafe { functions.as_ref() }.copied();
        // Without callbacks, or without a logger, the importer has broken the
        // contract and no error could ever be reported: refuse, as the FMI 2.0
        // Reference FMUs do (`if (!functions || !functions->logger) return NULL`).
        let Some(functions) = functions.filter(|f| f.logger.is_some()) else {
            return std::ptr::null_mut();
        };
        let functions = Some(functions);
        // SAFETY: as above, for the strings.
        let name = unsafe { c_str(instance_name) };
        let sink_name = CString::new(name.unwrap_or("")).unwrap_or_default();
        let sink = functions.and_then(|f| {
            f.logger.map(|callback| LogSink {
                callback: LogCallback::Fmi2(callback),
                environment: f.component_environment,
                instance_name: sink_name,
            })
        });
        let logger = Logger::new(sink, logging_on != FMI2_FALSE);
        if let Err(message) = keep_loaded() {
            logger.log(Category::Warning, &format!("fmi2Instantiate: {message}"));
        }
        let refuse = |message: String| {
            logger.log(Category::Error, &format!("fmi2Instantiate: {message}"));
            std::ptr::null_mut()
        };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse("instanceName must be a non-empty UTF-8 string".to_string());
        };
        let info = M::info();
        let kind = match fmu_type {
            0 if info.model_exchange.is_some() => FmuKind::ModelExchange,
            1 if info.co_simulation.is_some() => FmuKind::CoSimulation,
            0 | 1 => {
                return refuse(format!(
                    "{} does not support {}",
                    info.model_identifier,
                    if fmu_type == 0 {
                        "Model Exchange"
                    } else {
                        "Co-Simulation"
                    }
                ));
            }
            other => return refuse(format!("unknown fmuType {other}")),
        };
        let expected = crate::model_guid::<M>();
        // SAFETY: NULL or NUL-terminated per the FMI contract.
        match unsafe { c_str(guid) } {
            Some(g) if g == expected => {}
            Some(g) => {
                return refuse(format!(
                    "GUID mismatch: this binary is {expected}, the importer asked for {g}; the modelDescription.xml does not belong to this binary"
                ));
            }
            None => return refuse("fmuGUID is NULL".to_string()),
        }
        let instance = Instance::<M>::new(name, kind, logger);
        instance.logger().log_call(|| {
            format!("fmi2Instantiate(instanceName=\"{name}\", fmuType={fmu_type}, loggingOn={logging_on})")
        });
        Box::into_raw(Box::new(instance)) as fmi2Component
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`; it is invalid afterwards.
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once.
        let instance = unsafe { Box::from_raw(c as *mut Instance<M>) };
        instance
            .logger()
            .log_call(|| format!("{}()", instance.name_of(Function::FreeInstance)));
        drop(instance);
    });
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let function = Function::SetDebugLogging;
    unsafe {
        call::<M>(c, function, |instance| {
            let pointers = in_slice(categories, n_categories, function.name(), "categories")?;
            let mut names = Vec::with_capacity(pointers.len());
            for &p in pointers {
                match c_str(p) {
                    Some(name) => names.push(name),
                    None => {
                        return Err(Failure::error(
                            "fmi2SetDebugLogging: a category is NULL or not UTF-8",
                        ));
                    }
                }
            }
            instance.set_debug_logging(logging_on != FMI2_FALSE, &names)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: fmi2Boolean,
    stop_time: f64,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetupExperiment, |instance| {
            instance.logger().log_call(|| {
                format!(
                    "fmi2SetupExperiment(startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time})"
                )
            });
            let stop = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
            instance.setup_experiment(start_time, stop)
        })
    }
}

macro_rules! simple_calls {
    ($($fn_name:ident => $function:ident, $method:ident;)*) => {
        $(
            #[doc = concat!("`fmi2", stringify!($function), "`.")]
            ///
            /// # Safety
            /// `c` must be NULL or a live instance of `M`.
            pub unsafe fn $fn_name<M: FmuModel>(c: fmi2Component) -> fmi2Status {
                unsafe {
                    call::<M>(c, Function::$function, |instance| {
                        instance.logger().log_call(|| format!("{}()", instance.name_of(Function::$function)));
                        instance.$method()
                    })
                }
            }
        )*
    };
}

simple_calls! {
    enter_initialization_mode => EnterInitializationMode, enter_initialization_mode;
    exit_initialization_mode => ExitInitializationMode, exit_initialization_mode;
    terminate => Terminate, terminate;
    reset => Reset, reset;
}

/// A function this FMU does not provide: logs why and returns `fmi2Error` (after the
/// state-machine check, so an illegal call is reported as such).
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn unsupported<M: FmuModel>(c: fmi2Component, function: Function) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |_| {
            Err(Failure::error(format!(
                "{} is not supported by this FMU{}",
                function.name(),
                unsupported_reason(function)
            )))
        })
    }
}

fn unsupported_reason(function: Function) -> &'static str {
    use Function::*;
    match function {
        CancelStep => " (fmi2DoStep always completes synchronously)",
        SetRealInputDerivatives | GetRealOutputDerivatives => {
            " (canInterpolateInputs is false and maxOutputDerivativeOrder is 0)"
        }
        GetFmuState
        | SetFmuState
        | FreeFmuState
        | SerializedFmuStateSize
        | SerializeFmuState
        | DeSerializeFmuState => " (canGetAndSetFMUstate is false)",
        GetDirectionalDerivative => " (providesDirectionalDerivative is false)",
        _ => " (the modelDescription.xml declares no Model Exchange interface)",
    }
}

/// `fmi2CancelStep`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { unsupported::<M>(c, Function::CancelStep) }
}

/// `fmi2GetReal`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut f64,
) -> fmi2Status {
    let function = Function::GetReal;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            let values = out_slice(value, nvr, function.name(), "value")?;
            instance.get_real(vrs, values)
        })
    }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let function = Function::GetInteger;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            let values = out_slice(value, nvr, function.name(), "value")?;
            instance.get_integer(vrs, values)
        })
    }
}

/// `fmi2GetBoolean`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let function = Function::GetBoolean;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            let values = out_slice(value, nvr, function.name(), "value")?;
            let mut flags = vec![false; nvr];
            let result = instance.get_boolean(vrs, &mut flags)?;
            for (out, flag) in values.iter_mut().zip(flags) {
                *out = if flag { FMI2_TRUE } else { FMI2_FALSE };
            }
            Ok(result)
        })
    }
}

/// `fmi2GetString`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let function = Function::GetString;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            out_slice(value, nvr, function.name(), "value")?;
            instance.no_strings(vrs, function)
        })
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const f64,
) -> fmi2Status {
    let function = Function::SetReal;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            let values = in_slice(value, nvr, function.name(), "value")?;
            instance
                .logger()
                .log_call(|| format!("fmi2SetReal(vr={vrs:?}, value={values:?})"));
            instance.set_real(vrs, values)
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let function = Function::SetInteger;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            let values = in_slice(value, nvr, function.name(), "value")?;
            instance
                .logger()
                .log_call(|| format!("fmi2SetInteger(vr={vrs:?}, value={values:?})"));
            instance.set_integer(vrs, values)
        })
    }
}

/// `fmi2SetBoolean`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let function = Function::SetBoolean;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            let values = in_slice(value, nvr, function.name(), "value")?;
            instance
                .logger()
                .log_call(|| format!("fmi2SetBoolean(vr={vrs:?}, value={values:?})"));
            let flags: Vec<bool> = values.iter().map(|&v| v != FMI2_FALSE).collect();
            instance.set_boolean(vrs, &flags)
        })
    }
}

/// `fmi2SetString`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let function = Function::SetString;
    unsafe {
        call::<M>(c, function, |instance| {
            let vrs = in_slice(vr, nvr, function.name(), "vr")?;
            in_slice(value, nvr, function.name(), "value")?;
            instance.no_strings(vrs, function)
        })
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::DoStep, |instance| {
            instance.logger().log_call(|| {
                format!(
                    "fmi2DoStep(currentCommunicationPoint={current_communication_point}, communicationStepSize={communication_step_size})"
                )
            });
            instance.do_step(current_communication_point, communication_step_size)
        })
    }
}

fn status_kind(function: Function, raw: fmi2StatusKind) -> crate::Result<StatusKind> {
    StatusKind::from_raw(raw)
        .ok_or_else(|| Failure::error(format!("{}: unknown fmi2StatusKind {raw}", function.name())))
}

/// Writes `value` through an output pointer that must not be NULL.
///
/// # Safety
/// If non-NULL, `ptr` must be writable.
pub(crate) unsafe fn write_out<T>(ptr: *mut T, value: T, function: &str) -> crate::Result {
    if ptr.is_null() {
        return Err(Failure::error(format!("{function}: value is NULL")));
    }
    // SAFETY: non-NULL and writable per the FMI contract.
    unsafe { ptr.write(value) };
    Ok(Success::Ok)
}

/// `fmi2GetStatus`, `fmi2GetIntegerStatus` and `fmi2GetStringStatus`, which have
/// no answer for any kind here (`fmi2DoStep` never returns `fmi2Pending`): the
/// arguments are checked, then the query is refused with a message naming the kind.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
unsafe fn unavailable_status<M: FmuModel, T>(
    c: fmi2Component,
    function: Function,
    kind: fmi2StatusKind,
    value: *mut T,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |instance| {
            instance.require_co_simulation(function)?;
            let kind = status_kind(function, kind)?;
            if value.is_null() {
                return Err(Failure::error(format!(
                    "{}: value is NULL",
                    function.name()
                )));
            }
            instance.no_status(function, kind)
        })
    }
}

/// `fmi2GetStatus`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe { unavailable_status::<M, _>(c, Function::GetStatus, kind, value) }
}

/// `fmi2GetRealStatus`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_real_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut f64,
) -> fmi2Status {
    let function = Function::GetRealStatus;
    unsafe {
        call::<M>(c, function, |instance| {
            instance.require_co_simulation(function)?;
            let kind = status_kind(function, kind)?;
            let v = instance.real_status(kind)?;
            write_out(value, v, function.name())
        })
    }
}

/// `fmi2GetIntegerStatus`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { unavailable_status::<M, _>(c, Function::GetIntegerStatus, kind, value) }
}

/// `fmi2GetBooleanStatus`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let function = Function::GetBooleanStatus;
    unsafe {
        call::<M>(c, function, |instance| {
            instance.require_co_simulation(function)?;
            let kind = status_kind(function, kind)?;
            let v = instance.boolean_status(kind)?;
            write_out(
                value,
                if v { FMI2_TRUE } else { FMI2_FALSE },
                function.name(),
            )
        })
    }
}

/// `fmi2GetStringStatus`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_string_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe { unavailable_status::<M, _>(c, Function::GetStringStatus, kind, value) }
}

/// What an `fmi2FMUstate` points to: a tagged box of serialized state bytes.
pub(crate) struct StateHandle {
    magic: u64,
    bytes: Vec<u8>,
}

const STATE_HANDLE_MAGIC: u64 = u64::from_le_bytes(*b"FMI2STAT");

/// Borrows the handle behind an `fmi2FMUstate`, checking its tag.
///
/// # Safety
/// `state` must be NULL or a pointer this library returned from `fmi2GetFMUstate` or
/// `fmi2DeSerializeFMUstate` and has not freed.
pub(crate) unsafe fn state_handle<'a>(
    state: fmi2FMUstate,
    function: &str,
) -> crate::Result<&'a mut StateHandle> {
    // SAFETY: per the contract above.
    match unsafe { (state as *mut StateHandle).as_mut() } {
        None => Err(Failure::error(format!("{function}: FMUstate is NULL"))),
        Some(handle) if handle.magic == STATE_HANDLE_MAGIC => Ok(handle),
        Some(_) => Err(Failure::error(format!(
            "{function}: FMUstate was not created by this FMU (or was already freed)"
        ))),
    }
}

pub(crate) fn new_state_handle(bytes: Vec<u8>) -> fmi2FMUstate {
    Box::into_raw(Box::new(StateHandle {
        magic: STATE_HANDLE_MAGIC,
        bytes,
    })) as fmi2FMUstate
}

/// `fmi2GetFMUstate`: a new state, or the given one overwritten.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let function = Function::GetFmuState;
    unsafe {
        call::<M>(c, function, |instance| {
            if state.is_null() {
                return Err(Failure::error(format!(
                    "{}: FMUstate is NULL",
                    instance.name_of(function)
                )));
            }
            let bytes = instance.save_state();
            if (*state).is_null() {
                *state = new_state_handle(bytes);
            } else {
                state_handle(*state, instance.name_of(function))?.bytes = bytes;
            }
            Ok(Success::Ok)
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let function = Function::SetFmuState;
    unsafe {
        call::<M>(c, function, |instance| {
            let handle = state_handle(state, instance.name_of(function))?;
            instance.restore_state(&handle.bytes, function)
        })
    }
}

/// `fmi2FreeFMUstate`: frees the state and sets `*state` to NULL.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let function = Function::FreeFmuState;
    unsafe {
        call::<M>(c, function, |instance| {
            if state.is_null() || (*state).is_null() {
                return Ok(Success::Ok);
            }
            let handle = state_handle(*state, instance.name_of(function))?;
            handle.magic = 0;
            drop(Box::from_raw(handle as *mut StateHandle));
            *state = std::ptr::null_mut();
            Ok(Success::Ok)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let function = Function::SerializedFmuStateSize;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = instance.name_of(function);
            let len = state_handle(state, name)?.bytes.len();
            write_out(size, len, name)
        })
    }
}

/// `fmi2SerializeFMUstate`: `size` must be what `fmi2SerializedFMUstateSize` said.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let function = Function::SerializeFmuState;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = instance.name_of(function);
            let handle = state_handle(state, name)?;
            if size != handle.bytes.len() {
                return Err(Failure::error(format!(
                    "{name}: size is {size}, but the state needs exactly {} bytes ({})",
                    handle.bytes.len(),
                    instance.name_of(Function::SerializedFmuStateSize)
                )));
            }
            let out = out_slice(bytes as *mut u8, size, name, "serializedState")?;
            out.copy_from_slice(&handle.bytes);
            Ok(Success::Ok)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: checks the bytes (format, version, GUID, checksum) and
/// returns a new state.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let function = Function::DeSerializeFmuState;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = instance.name_of(function);
            if state.is_null() {
                return Err(Failure::error(format!("{name}: FMUstate is NULL")));
            }
            let data = in_slice(bytes as *const u8, size, name, "serializedState")?;
            crate::snapshot::Snapshot::from_bytes(
                data,
                crate::model_guid::<M>(),
                instance.standard(),
            )
            .map_err(|e| Failure::error(format!("{name}: {e}")))?;
            if (*state).is_null() {
                *state = new_state_handle(data.to_vec());
            } else {
                // Reuse a state the importer passes back in, as fmi2GetFMUstate does.
                state_handle(*state, name)?.bytes = data.to_vec();
            }
            Ok(Success::Ok)
        })
    }
}

/// `fmi2GetDirectionalDerivative`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi2Component,
    unknowns: *const fmi2ValueReference,
    n_unknowns: usize,
    knowns: *const fmi2ValueReference,
    n_knowns: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> fmi2Status {
    let function = Function::GetDirectionalDerivative;
    unsafe {
        call::<M>(c, function, |instance| {
            let unknowns = in_slice(unknowns, n_unknowns, function.name(), "vUnknown_ref")?;
            let knowns = in_slice(knowns, n_knowns, function.name(), "vKnown_ref")?;
            let dv_known = in_slice(dv_known, n_knowns, function.name(), "dvKnown")?;
            let dv_unknown = out_slice(dv_unknown, n_unknowns, function.name(), "dvUnknown")?;
            instance.directional_derivative(unknowns, knowns, dv_known, dv_unknown)
        })
    }
}

/// `fmi2SetTime`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn set_time<M: FmuModel>(c: fmi2Component, time: f64) -> fmi2Status {
    unsafe { call::<M>(c, Function::SetTime, |instance| instance.set_time(time)) }
}

/// `fmi2SetContinuousStates`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn set_continuous_states<M: FmuModel>(
    c: fmi2Component,
    x: *const f64,
    nx: usize,
) -> fmi2Status {
    let function = Function::SetContinuousStates;
    unsafe {
        call::<M>(c, function, |instance| {
            let x = in_slice(x, nx, instance.name_of(function), "x")?;
            instance.set_continuous_states(x)
        })
    }
}

/// `fmi2GetContinuousStates`, `fmi2GetDerivatives`, `fmi2GetNominalsOfContinuousStates`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_state_vector<M: FmuModel>(
    c: fmi2Component,
    function: Function,
    values: *mut f64,
    n: usize,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |instance| {
            let out = out_slice(values, n, instance.name_of(function), "the value array")?;
            instance.state_vector(function, out)
        })
    }
}

/// `fmi2GetEventIndicators`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn get_event_indicators<M: FmuModel>(
    c: fmi2Component,
    _values: *mut f64,
    n: usize,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetEventIndicators, |instance| {
            instance.event_indicators(n)
        })
    }
}

/// `fmi2EnterEventMode`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn enter_event_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::EnterEventMode, |instance| {
            instance.enter_event_mode()
        })
    }
}

/// `fmi2EnterContinuousTimeMode`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn enter_continuous_time_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::EnterContinuousTimeMode, |instance| {
            instance.enter_continuous_time_mode()
        })
    }
}

/// `fmi2NewDiscreteStates`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn new_discrete_states<M: FmuModel>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let function = Function::NewDiscreteStates;
    unsafe {
        call::<M>(c, function, |instance| {
            if event_info.is_null() {
                return Err(Failure::error(
                    "fmi2NewDiscreteStates: fmi2eventInfo is NULL",
                ));
            }
            let info = instance.new_discrete_states()?;
            let flag = |b: bool| if b { FMI2_TRUE } else { FMI2_FALSE };
            event_info.write(fmi2EventInfo {
                new_discrete_states_needed: flag(info.new_discrete_states_needed),
                terminate_simulation: flag(info.terminate_simulation),
                nominals_of_continuous_states_changed: FMI2_FALSE,
                values_of_continuous_states_changed: FMI2_FALSE,
                next_event_time_defined: FMI2_FALSE,
                next_event_time: 0.0,
            });
            Ok(Success::Ok)
        })
    }
}

/// `fmi2CompletedIntegratorStep`.
///
/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let function = Function::CompletedIntegratorStep;
    unsafe {
        call::<M>(c, function, |instance| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return Err(Failure::error(
                    "fmi2CompletedIntegratorStep: enterEventMode and terminateSimulation must not be NULL",
                ));
            }
            let (event, terminate) = instance.completed_integrator_step()?;
            enter_event_mode.write(if event { FMI2_TRUE } else { FMI2_FALSE });
            terminate_simulation.write(if terminate { FMI2_TRUE } else { FMI2_FALSE });
            Ok(Success::Ok)
        })
    }
}
