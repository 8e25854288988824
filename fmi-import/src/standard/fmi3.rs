//! FMI 3.0: the bound functions and [`Fmi3`], the [`Standard`] of an FMI 3.0 library.
//!
//! FMI 3.0's `logMessage` callback is not variadic: `message` is the text itself.
//! Co-Simulation instances are created with `eventModeUsed = false`,
//! `earlyReturnAllowed = false` and no intermediate-update callback.

use std::ffi::c_void;
use std::path::Path;

use fmi3::ffi::{fmi3Status, fmi3String};

use super::{
    EventInfo, FMI3_NAMES, Handle, In, InstantiateArgs, Instantiated, Names, Out, Seeds,
    StateHandle, StepFlags, Tables, Uniform, UniformMe, string_from, uniform, uniform_me,
    with_table,
};
use crate::log::log;
use crate::{Experiment, Interface, Status, ValueKind};

fmi3::fmi3_functions!(super::function_tables);

/// The [`Standard`](super::Standard) of an FMI 3.0 library: its bound functions.
pub(crate) struct Fmi3(pub(crate) Tables<Common, CoSimulation, ModelExchange>);

/// The `logMessage` callback of every instance; `env` is the instance's log sink.
pub(super) unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: `env` is the instance environment passed at instantiation, a log sink
    // that outlives the instance (or NULL); the strings are NUL-terminated or NULL.
    unsafe { log(env, Status::from_raw(status), category, message, false) }
}

/// Expands `$call!(getter, setter, C type)` for the kind `$kind` of the values
/// `get_values` and `set_values` take; any other kind returns `None` from the
/// enclosing function.
macro_rules! value_kinds {
    ($kind:expr, $call:ident) => {
        match $kind {
            ValueKind::Float32 => $call!(get_float32, set_float32, f32),
            ValueKind::Float64 => $call!(get_float64, set_float64, f64),
            ValueKind::Int8 => $call!(get_int8, set_int8, i8),
            ValueKind::UInt8 => $call!(get_uint8, set_uint8, u8),
            ValueKind::Int16 => $call!(get_int16, set_int16, i16),
            ValueKind::UInt16 => $call!(get_uint16, set_uint16, u16),
            ValueKind::Int32 => $call!(get_int32, set_int32, i32),
            ValueKind::UInt32 => $call!(get_uint32, set_uint32, u32),
            ValueKind::Int64 => $call!(get_int64, set_int64, i64),
            ValueKind::UInt64 => $call!(get_uint64, set_uint64, u64),
            ValueKind::Boolean => $call!(get_boolean, set_boolean, bool),
            ValueKind::String => $call!(get_string, set_string, fmi3String),
            _ => return None,
        }
    };
}

impl super::Standard for Fmi3 {
    fn names(&self) -> &'static Names {
        &FMI3_NAMES
    }

    fn status(&self, raw: i32) -> Status {
        // fmi3Status has no Pending: 5 and above are unknown codes.
        match raw {
            0..=4 => Status::from_raw(raw),
            _ => Status::Error,
        }
    }

    fn uniform(&self) -> Uniform {
        uniform!(self.0.common)
    }

    fn check_binary(&self, member: &str) -> Result<(), String> {
        // SAFETY: callable at any time; returns a static string or NULL.
        let version = unsafe { string_from((self.0.common.get_version)()) };
        if version.starts_with("3.") {
            Ok(())
        } else {
            Err(format!(
                "`{member}` reports fmi3GetVersion() = \"{version}\", not \"3.0\""
            ))
        }
    }

    fn uniform_me(&self) -> Option<UniformMe> {
        let me = self.0.model_exchange()?;
        Some(uniform_me!(me,
            enter_event_mode: self.0.common.enter_event_mode,
            get_derivatives: me.get_continuous_state_derivatives))
    }

    fn resource_location(&self, resources: &Path) -> String {
        let mut path = std::path::absolute(resources)
            .unwrap_or_else(|_| resources.to_owned())
            .to_string_lossy()
            .into_owned();
        path.push(std::path::MAIN_SEPARATOR);
        path
    }

    fn bind(&self, library: &libloading::Library, to: Interface) -> Result<(), &'static str> {
        self.0.bind(library, to)
    }

    unsafe fn instantiate(&self, interface: Interface, args: &InstantiateArgs) -> Instantiated {
        let (name, token, path) = (
            args.name.as_ptr(),
            args.token.as_ptr(),
            args.resources.as_ptr(),
        );
        let f = &self.0.common;
        // SAFETY: valid NUL-terminated strings and the sink, which outlive the
        // instance; no required intermediate variables.
        let handle = unsafe {
            match interface {
                Interface::CoSimulation => (f.instantiate_co_simulation)(
                    name,
                    token,
                    path,
                    false,
                    args.logging_on,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    args.environment,
                    Some(log_message),
                    None,
                ),
                Interface::ModelExchange => (f.instantiate_model_exchange)(
                    name,
                    token,
                    path,
                    false,
                    args.logging_on,
                    args.environment,
                    Some(log_message),
                ),
            }
        };
        Instantiated {
            handle,
            keep_alive: None,
        }
    }

    unsafe fn set_debug_logging(&self, c: Handle, on: bool) -> i32 {
        // Zero categories means all.
        unsafe { (self.0.common.set_debug_logging)(c, on, 0, std::ptr::null()) }
    }

    unsafe fn setup_experiment(&self, _: Handle, _: &Experiment) -> Option<i32> {
        None
    }

    unsafe fn enter_initialization_mode(&self, c: Handle, e: &Experiment) -> i32 {
        let (tolerance, stop) = (e.tolerance.unwrap_or(0.0), e.stop.unwrap_or(0.0));
        let defined = (e.tolerance.is_some(), e.stop.is_some());
        let f = self.0.common.enter_initialization_mode;
        unsafe { f(c, defined.0, tolerance, e.start, defined.1, stop) }
    }

    #[inline]
    unsafe fn get_float64(&self, c: Handle, vrs: &[u32], out: &mut [f64]) -> i32 {
        let f = self.0.common.get_float64;
        unsafe { f(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) }
    }

    #[inline]
    unsafe fn set_float64(&self, c: Handle, vrs: &[u32], values: &[f64]) -> i32 {
        let f = self.0.common.set_float64;
        unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    #[inline]
    unsafe fn get_values(&self, c: Handle, kind: ValueKind, b: Out) -> Option<i32> {
        let (f, vrs) = (&self.0.common, b.vrs);
        macro_rules! get {
            ($get:ident, $set:ident, $t:ty) => {
                unsafe { (f.$get)(c, vrs.as_ptr(), vrs.len(), b.values.cast::<$t>(), b.n) }
            };
        }
        Some(value_kinds!(kind, get))
    }

    #[inline]
    unsafe fn set_values(&self, c: Handle, kind: ValueKind, b: In) -> Option<i32> {
        let (f, vrs) = (&self.0.common, b.vrs);
        macro_rules! set {
            ($get:ident, $set:ident, $t:ty) => {
                unsafe { (f.$set)(c, vrs.as_ptr(), vrs.len(), b.values.cast::<$t>(), b.n) }
            };
        }
        Some(value_kinds!(kind, set))
    }

    unsafe fn get_binary(
        &self,
        c: Handle,
        vrs: &[u32],
        sizes: &mut [usize],
        out: &mut [*const u8],
    ) -> Option<i32> {
        let f = self.0.common.get_binary;
        let (v, n) = (vrs.as_ptr(), vrs.len());
        Some(unsafe { f(c, v, n, sizes.as_mut_ptr(), out.as_mut_ptr(), out.len()) })
    }

    unsafe fn set_binary(
        &self,
        c: Handle,
        vrs: &[u32],
        sizes: &[usize],
        values: &[*const u8],
    ) -> Option<i32> {
        let f = self.0.common.set_binary;
        let (v, n) = (vrs.as_ptr(), vrs.len());
        Some(unsafe { f(c, v, n, sizes.as_ptr(), values.as_ptr(), values.len()) })
    }

    #[inline]
    unsafe fn do_step(&self, c: Handle, time: f64, step: f64, flags: &mut StepFlags) -> i32 {
        let mut event_handling_needed = false;
        let mut early_return = false;
        let mut last_successful_time = time + step;
        let raw = with_table!(self.0.co_simulation(), |f| unsafe {
            (f.do_step)(
                c,
                time,
                step,
                true,
                &mut event_handling_needed,
                &mut flags.terminate,
                &mut early_return,
                &mut last_successful_time,
            )
        });
        flags.last_successful_time = Some(last_successful_time);
        raw
    }

    unsafe fn serialize_fmu_state(&self, c: Handle, state: StateHandle, bytes: &mut [u8]) -> i32 {
        let f = self.0.common.serialize_fmu_state;
        unsafe { f(c, state, bytes.as_mut_ptr(), bytes.len()) }
    }

    unsafe fn deserialize_fmu_state(&self, c: Handle, bytes: &[u8], out: &mut StateHandle) -> i32 {
        let f = self.0.common.deserialize_fmu_state;
        unsafe { f(c, bytes.as_ptr(), bytes.len(), out) }
    }

    unsafe fn get_directional_derivative(&self, c: Handle, s: &Seeds, out: &mut [f64]) -> i32 {
        let f = self.0.common.get_directional_derivative;
        let (unknowns, knowns, seed) = (s.unknowns, s.knowns, s.seed);
        unsafe {
            f(
                c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        }
    }

    unsafe fn update_discrete_states(&self, c: Handle, info: &mut EventInfo) -> i32 {
        let mut defined = false;
        let mut next = 0.0;
        let raw = unsafe {
            (self.0.common.update_discrete_states)(
                c,
                &mut info.new_discrete_states_needed,
                &mut info.terminate_simulation,
                &mut info.nominals_of_continuous_states_changed,
                &mut info.values_of_continuous_states_changed,
                &mut defined,
                &mut next,
            )
        };
        info.next_event_time = defined.then_some(next);
        raw
    }

    unsafe fn completed_integrator_step(&self, c: Handle, out: &mut (bool, bool)) -> i32 {
        with_table!(self.0.model_exchange(), |f| unsafe {
            (f.completed_integrator_step)(c, true, &mut out.0, &mut out.1)
        })
    }
}
