//! The FMI 3.0 C ABI: the generic bodies of the exported `fmi3*` functions.
//!
//! Every entry point has the shape of the FMI 2.0 ones in [`crate::ffi2`], whose helpers
//! it shares: check the instance and the pointer arguments, run the call inside
//! `catch_unwind` after the state-machine check ([`crate::ffi2`]'s `call`), call a safe
//! [`Instance`] method, and map its result to an `fmi3Status` (the status values are
//! the same numbers in both standards). The instance is the same [`Instance`] as for
//! FMI 2.0, created for [`Standard::Fmi3`], so both builds of a model run the same
//! checks and the same equations; only the names in messages and a few state rules
//! differ.
//!
//! What FMI 3.0 adds and these models do not have (clocks, structural parameters,
//! Scheduled Execution, intermediate updates, other variable types) is refused: each
//! such function logs why and returns `fmi3Error`. Co-Simulation has no Event Mode
//! (`hasEventMode="false"`), so `eventModeUsed` and `earlyReturnAllowed` are accepted
//! and ignored: the importer only ever sees Step Mode, and a step never returns early.
//!
//! Besides the table's variables, the FMI 3.0 build has the independent variable
//! `time` (FMI 3.0 requires one), with the value reference after the table's last.

use crate::ffi2::{c_str, call, in_slice, keep_loaded, out_slice, write_out};
use crate::instance::{FmuKind, Instance, article};
use crate::logging::{Category, LogCallback, LogSink, Logger};
use crate::state::{Function, Standard};
use crate::{Failure, FmuModel, Success};
use fmi3::ffi::*;
use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The value reference of the independent variable `time`: the one after the table.
pub fn time_value_reference<M: FmuModel>() -> u32 {
    M::variables().len() as u32
}

/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// What `fmi3Instantiate*` has in common: checks the name and token, creates the
/// instance for `kind`. `describe` renders the call for `logCalls`.
///
/// # Safety
/// The strings must be NULL or NUL-terminated; `log_message` and `environment` as the
/// standard defines them.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate<M: FmuModel>(
    function: &str,
    kind: Option<FmuKind>,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    describe: impl FnOnce(&str) -> String,
) -> fmi3Instance {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or NUL-terminated per the FMI contract.
        let name = unsafe { c_str(instance_name) };
        // FMI 3.0 allows a NULL logMessage: then nothing is logged.
        let sink = log_message.map(|callback| LogSink {
            callback: LogCallback::Fmi3(callback),
            environment,
            instance_name: CString::new(name.unwrap_or("")).unwrap_or_default(),
        });
        let logger = Logger::new(sink, logging_on);
        if let Err(message) = keep_loaded() {
            logger.log(Category::Warning, &format!("{function}: {message}"));
        }
        let refuse = |message: String| {
            logger.log(Category::Error, &format!("{function}: {message}"));
            std::ptr::null_mut()
        };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse("instanceName must be a non-empty UTF-8 string".to_string());
        };
        let info = M::info();
        let kind = match kind {
            Some(FmuKind::ModelExchange) if info.model_exchange.is_some() => FmuKind::ModelExchange,
            Some(FmuKind::CoSimulation) if info.co_simulation.is_some() => FmuKind::CoSimulation,
            Some(FmuKind::ModelExchange) => {
                return refuse(format!(
                    "{} does not support Model Exchange",
                    info.model_identifier
                ));
            }
            Some(FmuKind::CoSimulation) => {
                return refuse(format!(
                    "{} does not support Co-Simulation",
                    info.model_identifier
                ));
            }
            None => {
                return refuse(format!(
                    "{} does not support Scheduled Execution (the modelDescription.xml declares no <ScheduledExecution>)",
                    info.model_identifier
                ));
            }
        };
        let expected = crate::model_guid::<M>();
        // SAFETY: NULL or NUL-terminated per the FMI contract.
        match unsafe { c_str(instantiation_token) } {
            Some(token) if token == expected => {}
            Some(token) => {
                return refuse(format!(
                    "instantiationToken mismatch: this binary is {expected}, the importer asked for {token}; the modelDescription.xml does not belong to this binary"
                ));
            }
            None => return refuse("instantiationToken is NULL".to_string()),
        }
        let instance = Instance::<M>::for_standard(Standard::Fmi3, name, kind, logger);
        instance.logger().log_call(|| describe(name));
        Box::into_raw(Box::new(instance)) as fmi3Instance
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn instantiate_model_exchange<M: FmuModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateModelExchange",
            Some(FmuKind::ModelExchange),
            instance_name,
            instantiation_token,
            logging_on,
            environment,
            log_message,
            |name| {
                format!(
                    "fmi3InstantiateModelExchange(instanceName=\"{name}\", loggingOn={logging_on})"
                )
            },
        )
    }
}

/// `fmi3InstantiateCoSimulation`. `eventModeUsed` and `earlyReturnAllowed` are
/// accepted and ignored (no Event Mode, no early return), and so are the intermediate
/// variables and their callback.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: FmuModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateCoSimulation",
            Some(FmuKind::CoSimulation),
            instance_name,
            instantiation_token,
            logging_on,
            environment,
            log_message,
            |name| {
                format!(
                    "fmi3InstantiateCoSimulation(instanceName=\"{name}\", loggingOn={logging_on}, eventModeUsed={event_mode_used} (ignored: no Event Mode), earlyReturnAllowed={early_return_allowed} (ignored: steps never return early), nRequiredIntermediateVariables={n_required_intermediate_variables})"
                )
            },
        )
    }
}

/// `fmi3InstantiateScheduledExecution`: not an interface of these models; logs why
/// (when there is a logger) and returns NULL.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: FmuModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _clock_update: Option<fmi3ClockUpdateCallback>,
    _lock_preemption: Option<fmi3LockPreemptionCallback>,
    _unlock_preemption: Option<fmi3UnlockPreemptionCallback>,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateScheduledExecution",
            None,
            instance_name,
            instantiation_token,
            logging_on,
            environment,
            log_message,
            |_| String::new(),
        )
    }
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n_categories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let function = Function::SetDebugLogging;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            let pointers = in_slice(categories, n_categories, name, "categories")?;
            let mut names = Vec::with_capacity(pointers.len());
            for &p in pointers {
                match c_str(p) {
                    Some(category) => names.push(category),
                    None => {
                        return Err(Failure::error(format!(
                            "{name}: a category is NULL or not UTF-8"
                        )));
                    }
                }
            }
            instance.set_debug_logging(logging_on, &names)
        })
    }
}

/// `fmi3EnterInitializationMode`: FMI 2.0's `fmi2SetupExperiment` and
/// `fmi2EnterInitializationMode` in one call.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn enter_initialization_mode<M: FmuModel>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    unsafe {
        call::<M>(c, Function::EnterInitializationMode, |instance| {
            instance.logger().log_call(|| {
                format!(
                    "fmi3EnterInitializationMode(startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time})"
                )
            });
            instance.setup_experiment(start_time, stop_time_defined.then_some(stop_time))?;
            instance.enter_initialization_mode()
        })
    }
}

/// Checks `nValues`: every variable is a scalar, so it must equal the number of value
/// references.
#[inline]
fn check_value_count(function: &str, nvr: usize, n_values: usize) -> crate::Result<()> {
    if nvr == n_values {
        Ok(())
    } else {
        Err(value_count_failure(function, nvr, n_values))
    }
}

#[cold]
#[inline(never)]
fn value_count_failure(function: &str, nvr: usize, n_values: usize) -> Failure {
    Failure::error(format!(
        "{function}: nValues is {n_values}, but the {nvr} value references are scalars and take {nvr} values"
    ))
}

/// Refuses the independent variable `time` where `what` is not possible with it.
fn refuse_time<M: FmuModel>(function: &str, vrs: &[u32], what: &str) -> crate::Result<()> {
    let time = time_value_reference::<M>();
    if vrs.contains(&time) {
        Err(Failure::error(format!(
            "{function}: value reference {time} is the independent variable time, which {what}"
        )))
    } else {
        Ok(())
    }
}

/// `fmi3GetFloat64`: the table's Float64 variables and `time`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn get_float64<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let function = Function::GetReal;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            check_value_count(name, nvr, n_values)?;
            let vrs = in_slice(vr, nvr, name, "valueReferences")?;
            let values = out_slice(values, nvr, name, "values")?;
            // The table's variables first: `time` is not one of them, so a read of it
            // fails there, and only then is it looked for, off the path of every step.
            match instance.get_real(vrs, values) {
                Ok(success) => Ok(success),
                Err(failure) => get_float64_with_time(instance, vrs, values, failure),
            }
        })
    }
}

/// The rest of `fmi3GetFloat64` after the table refused one of `vrs`: the read again
/// with `time` taken from the instance, or `failure` if `time` is not among them.
#[cold]
#[inline(never)]
fn get_float64_with_time<M: FmuModel>(
    instance: &Instance<M>,
    vrs: &[u32],
    values: &mut [f64],
    failure: Failure,
) -> crate::Result {
    let time = time_value_reference::<M>();
    if !vrs.contains(&time) {
        return Err(failure);
    }
    for (out, &vr) in values.iter_mut().zip(vrs) {
        if vr == time {
            *out = instance.time();
        } else {
            instance.get_real(&[vr], std::slice::from_mut(out))?;
        }
    }
    Ok(Success::Ok)
}

/// A getter of scalars of type `T`: checks `nValues` and the pointers, refuses `time`
/// (a Float64, so never of these types), then calls `get`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them for `function`.
#[allow(clippy::too_many_arguments)]
unsafe fn get_scalars<M: FmuModel, T>(
    c: fmi3Instance,
    function: Function,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    not_time: &str,
    get: impl FnOnce(&Instance<M>, &[u32], &mut [T]) -> crate::Result,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            check_value_count(name, nvr, n_values)?;
            let vrs = in_slice(vr, nvr, name, "valueReferences")?;
            let values = out_slice(values, nvr, name, "values")?;
            // `time` is not in the table, so it fails there; only then say what it is.
            get(instance, vrs, values).or_else(|failure| {
                refuse_time::<M>(name, vrs, not_time)?;
                Err(failure)
            })
        })
    }
}

/// A setter of scalars of type `T`: checks `nValues` and the pointers, refuses `time`
/// (`why` says why), then calls `set`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them for `function`.
#[allow(clippy::too_many_arguments)]
unsafe fn set_scalars<M: FmuModel, T>(
    c: fmi3Instance,
    function: Function,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n_values: usize,
    why: &str,
    set: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> crate::Result,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            check_value_count(name, nvr, n_values)?;
            let vrs = in_slice(vr, nvr, name, "valueReferences")?;
            let values = in_slice(values, nvr, name, "values")?;
            // As for the getters: the time check is off the fast path. A failed set
            // has changed nothing.
            set(instance, vrs, values).or_else(|failure| {
                refuse_time::<M>(name, vrs, why)?;
                Err(failure)
            })
        })
    }
}

/// `fmi3GetInt32`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn get_int32<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    let not_time = "is a Float64, not an Int32";
    unsafe {
        get_scalars::<M, _>(
            c,
            Function::GetInteger,
            vr,
            nvr,
            values,
            n_values,
            not_time,
            |i, vrs, out| i.get_integer(vrs, out),
        )
    }
}

/// `fmi3GetBoolean` (`fmi3Boolean` is C `bool`, as Rust's `bool`).
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let not_time = "is a Float64, not a Boolean";
    unsafe {
        get_scalars::<M, _>(
            c,
            Function::GetBoolean,
            vr,
            nvr,
            values,
            n_values,
            not_time,
            |i, vrs, out| i.get_boolean(vrs, out),
        )
    }
}

/// A getter or setter of a type these models have no variable of: the arguments are
/// checked, then the first value reference is refused, naming its real type.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`; `vr` must point to `nvr` elements.
pub unsafe fn no_values<M: FmuModel>(
    c: fmi3Instance,
    function: Function,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            let vrs = in_slice(vr, nvr, name, "valueReferences")?;
            let time = time_value_reference::<M>();
            if let Some(&first) = vrs.first()
                && first == time
            {
                return Err(Failure::error(format!(
                    "{name}: value reference {time} (time) is a Float64, not {} {type_name}",
                    article(type_name)
                )));
            }
            instance.no_values(vrs, function, type_name)
        })
    }
}

/// `fmi3SetFloat64`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn set_float64<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let why = "an importer does not set";
    unsafe {
        set_scalars::<M, _>(
            c,
            Function::SetReal,
            vr,
            nvr,
            values,
            n_values,
            why,
            |i, vrs, v| i.set_real(vrs, v),
        )
    }
}

/// `fmi3SetInt32`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn set_int32<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    let why = "is a Float64, not an Int32";
    unsafe {
        set_scalars::<M, _>(
            c,
            Function::SetInteger,
            vr,
            nvr,
            values,
            n_values,
            why,
            |i, vrs, v| i.set_integer(vrs, v),
        )
    }
}

/// `fmi3SetBoolean`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let why = "is a Float64, not a Boolean";
    unsafe {
        set_scalars::<M, _>(
            c,
            Function::SetBoolean,
            vr,
            nvr,
            values,
            n_values,
            why,
            |i, vrs, v| i.set_boolean(vrs, v),
        )
    }
}

/// A function these models do not provide: logs why and returns `fmi3Error`. The
/// instance is not touched otherwise.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn unsupported<M: FmuModel>(c: fmi3Instance, function: &str, why: &str) -> fmi3Status {
    if c.is_null() {
        return FMI3_ERROR;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a live instance of M per the contract; only read.
        let instance = unsafe { &*(c as *const Instance<M>) };
        instance.logger().log(
            Category::Error,
            &format!("{function} is not supported by this FMU: {why}"),
        );
    }));
    FMI3_ERROR
}

/// `fmi3GetDirectionalDerivative`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    unsafe {
        partial_derivatives::<M>(
            Function::GetDirectionalDerivative,
            c,
            (unknowns, n_unknowns),
            (knowns, n_knowns),
            (seed, n_seed),
            (sensitivity, n_sensitivity),
        )
    }
}

/// `fmi3GetAdjointDerivative`.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: FmuModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    unsafe {
        partial_derivatives::<M>(
            Function::GetAdjointDerivative,
            c,
            (unknowns, n_unknowns),
            (knowns, n_knowns),
            (seed, n_seed),
            (sensitivity, n_sensitivity),
        )
    }
}

/// The body of both derivative functions: the directional derivative seeds the knowns
/// and senses the unknowns, the adjoint the other way round.
///
/// # Safety
/// Each pointer must be NULL or point to its count of elements.
unsafe fn partial_derivatives<M: FmuModel>(
    function: Function,
    c: fmi3Instance,
    (unknowns, n_unknowns): (*const fmi3ValueReference, usize),
    (knowns, n_knowns): (*const fmi3ValueReference, usize),
    (seed, n_seed): (*const fmi3Float64, usize),
    (sensitivity, n_sensitivity): (*mut fmi3Float64, usize),
) -> fmi3Status {
    let adjoint = function == Function::GetAdjointDerivative;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            let (n_seeded, n_sensed) = if adjoint {
                (n_unknowns, n_knowns)
            } else {
                (n_knowns, n_unknowns)
            };
            check_lengths(name, n_seeded, n_seed, n_sensed, n_sensitivity)?;
            let unknowns = in_slice(unknowns, n_unknowns, name, "unknowns")?;
            let knowns = in_slice(knowns, n_knowns, name, "knowns")?;
            refuse_time::<M>(name, knowns, "is not a known of these derivatives")?;
            refuse_time::<M>(name, unknowns, "is not an unknown of these derivatives")?;
            let seed = in_slice(seed, n_seed, name, "seed")?;
            let sensitivity = out_slice(sensitivity, n_sensitivity, name, "sensitivity")?;
            if adjoint {
                instance.adjoint_derivative(unknowns, knowns, seed, sensitivity)
            } else {
                instance.directional_derivative(unknowns, knowns, seed, sensitivity)
            }
        })
    }
}

/// The seed has one value per `seeded` variable, the sensitivity one per `sensed`
/// variable (all scalars).
fn check_lengths(
    function: &str,
    n_seeded: usize,
    n_seed: usize,
    n_sensed: usize,
    n_sensitivity: usize,
) -> crate::Result<()> {
    if n_seed != n_seeded {
        return Err(Failure::error(format!(
            "{function}: nSeed is {n_seed}, but the seed belongs to {n_seeded} scalar variables"
        )));
    }
    if n_sensitivity != n_sensed {
        return Err(Failure::error(format!(
            "{function}: nSensitivity is {n_sensitivity}, but the sensitivity belongs to {n_sensed} scalar variables"
        )));
    }
    Ok(())
}

/// `fmi3UpdateDiscreteStates`: no discrete states, no time events, nothing changes.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn update_discrete_states<M: FmuModel>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    let function = Function::NewDiscreteStates;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            let info = instance.new_discrete_states()?;
            for (flag, value) in [
                (discrete_states_need_update, info.new_discrete_states_needed),
                (terminate_simulation, info.terminate_simulation),
                (nominals_changed, false),
                (values_changed, false),
                (next_event_time_defined, false),
            ] {
                write_out(flag, value, name)?;
            }
            write_out(next_event_time, 0.0, name)
        })
    }
}

/// `fmi3CompletedIntegratorStep`: never asks for an event or to terminate.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi3Instance,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    let function = Function::CompletedIntegratorStep;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            let (event, terminate) = instance.completed_integrator_step()?;
            write_out(enter_event_mode, event, name)?;
            write_out(terminate_simulation, terminate, name)
        })
    }
}

/// `fmi3GetNumberOfContinuousStates` and `fmi3GetNumberOfEventIndicators` (Model
/// Exchange).
///
/// # Safety
/// `c` must be NULL or a live instance of `M`; `n` must be NULL or writable.
pub unsafe fn get_count<M: FmuModel>(
    c: fmi3Instance,
    function: Function,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |instance| {
            instance.require_model_exchange(function)?;
            let count = match function {
                Function::GetNumberOfContinuousStates => M::state_count(),
                _ => 0,
            };
            write_out(n, count, function.name_in(Standard::Fmi3))
        })
    }
}

/// `fmi3EnterStepMode`: these FMUs have no Event Mode in Co-Simulation, so
/// `fmi3ExitInitializationMode` already enters Step Mode and this call is never legal.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn enter_step_mode<M: FmuModel>(c: fmi3Instance) -> fmi3Status {
    let function = Function::EnterStepMode;
    unsafe {
        call::<M>(c, function, |instance| {
            instance.require_co_simulation(function)?;
            Err(Failure::error(format!(
                "{}: this FMU has no Event Mode in Co-Simulation (hasEventMode=\"false\")",
                function.name_in(Standard::Fmi3)
            )))
        })
    }
}

/// `fmi3DoStep`. A step the model cannot complete is `fmi3Discard` with
/// `terminateSimulation = true` and `lastSuccessfulTime` at the step's start, the twin
/// of FMI 2.0's `fmi2Discard` with `fmi2Terminated`. `eventHandlingNeeded` and
/// `earlyReturn` are always false.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: FmuModel>(
    c: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let function = Function::DoStep;
    unsafe {
        call::<M>(c, function, |instance| {
            let name = function.name_in(Standard::Fmi3);
            if event_handling_needed.is_null()
                | terminate_simulation.is_null()
                | early_return.is_null()
                | last_successful_time.is_null()
            {
                return Err(null_step_outputs(name));
            }
            instance.logger().log_call(|| {
                format!(
                    "{name}(currentCommunicationPoint={current_communication_point}, communicationStepSize={communication_step_size})"
                )
            });
            let result = instance.do_step(current_communication_point, communication_step_size);
            event_handling_needed.write(false);
            early_return.write(false);
            terminate_simulation.write(instance.terminated_by_model());
            last_successful_time.write(instance.last_successful_time());
            result
        })
    }
}

#[cold]
#[inline(never)]
fn null_step_outputs(function: &str) -> Failure {
    Failure::error(format!(
        "{function}: eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not be NULL"
    ))
}

/// `fmi3EvaluateDiscreteStates`: these models have no discrete states, so there is
/// nothing to evaluate; `fmi3OK`.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`.
pub unsafe fn evaluate_discrete_states(c: fmi3Instance) -> fmi3Status {
    if c.is_null() { FMI3_ERROR } else { FMI3_OK }
}
