//! FMI 2.0: the bound functions and [`Fmi2`], the [`Standard`] of an FMI 2.0 library.
//!
//! **The logger is variadic** in C (`void logger(env, instanceName, status, category,
//! message, ...)`). Stable Rust cannot define a variadic function or read a `va_list`,
//! so the callback here has the five named parameters only and takes `message` as the
//! text: on the C calling conventions of the supported platforms the named arguments
//! arrive in the same registers whether or not the callee is variadic, and extra
//! arguments are simply not read. `%%` in a message is shown as `%`; an FMU that logs
//! `("%s", text)` shows up as the literal `%s`, so FMUs meant for this importer should
//! pass the (escaped) text as the format.

use std::ffi::{c_char, c_void};
use std::path::Path;

// The C types, constants, structs and signatures are the shared FMI 2.0 vocabulary's
// (`fmi2::ffi`); the tables below are built from its one list.
use fmi2::ffi::{
    FMI2_CO_SIMULATION, FMI2_FALSE, FMI2_LAST_SUCCESSFUL_TIME, FMI2_MODEL_EXCHANGE, FMI2_OK,
    FMI2_TERMINATED, FMI2_TRUE, fmi2Boolean, fmi2CallbackFunctions, fmi2EventInfo, fmi2Status,
    variadic_logger,
};

use super::{
    EventInfo, FMI2_NAMES, Handle, In, InstantiateArgs, Instantiated, Names, Out, Seeds,
    StateHandle, StepFlags, Tables, Uniform, UniformMe, string_from, uniform, uniform_me,
    with_table,
};
use crate::log::log;
use crate::{Experiment, Interface, Status, ValueKind};

unsafe extern "C" {
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

fmi2::fmi2_functions!(super::function_tables);

/// The [`Standard`](super::Standard) of an FMI 2.0 library: its bound functions.
pub(crate) struct Fmi2(pub(crate) Tables<Common, CoSimulation, ModelExchange>);

fn boolean(b: bool) -> fmi2Boolean {
    if b { FMI2_TRUE } else { FMI2_FALSE }
}

/// The logger handed to every instance. `env` is the instance's [`LogSink`].
pub(super) unsafe extern "C" fn logger(
    env: *mut c_void,
    _instance_name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the `componentEnvironment` passed to fmi2Instantiate, a
    // `LogSink` that outlives the component (or NULL); the strings are NUL-terminated
    // or NULL per the FMI standard.
    unsafe { log(env, Status::from_raw(status), category, message, true) }
}

impl super::Standard for Fmi2 {
    fn names(&self) -> &'static Names {
        &FMI2_NAMES
    }

    fn uniform(&self) -> Uniform {
        uniform!(self.0.common)
    }

    fn uniform_me(&self) -> Option<UniformMe> {
        let me = self.0.model_exchange()?;
        Some(uniform_me!(me,
            enter_event_mode: me.enter_event_mode,
            get_derivatives: me.get_derivatives))
    }

    fn status(&self, raw: i32) -> Status {
        Status::from_raw(raw)
    }

    fn check_binary(&self, member: &str) -> Result<(), String> {
        // SAFETY: callable at any time; each returns a static string or NULL.
        let version = unsafe { string_from((self.0.common.get_version)()) };
        if version != "2.0" {
            return Err(format!(
                "`{member}` reports fmi2GetVersion() = \"{version}\", not \"2.0\""
            ));
        }
        // SAFETY: as above.
        let platform = unsafe { string_from((self.0.common.get_types_platform)()) };
        if platform != "default" {
            return Err(format!(
                "`{member}` reports fmi2GetTypesPlatform() = \"{platform}\", not \"default\""
            ));
        }
        Ok(())
    }

    fn resource_location(&self, resources: &Path) -> String {
        file_uri(resources)
    }

    fn bind(&self, library: &libloading::Library, to: Interface) -> Result<(), &'static str> {
        self.0.bind(library, to)
    }

    unsafe fn instantiate(&self, interface: Interface, args: &InstantiateArgs) -> Instantiated {
        let callbacks = Box::new(fmi2CallbackFunctions {
            // The FMU calls it as variadic (see the module documentation).
            logger: Some(variadic_logger(logger)),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: args.environment,
        });
        let kind = match interface {
            Interface::ModelExchange => FMI2_MODEL_EXCHANGE,
            Interface::CoSimulation => FMI2_CO_SIMULATION,
        };
        // SAFETY: valid NUL-terminated strings and the boxed callback struct, which
        // the instance keeps alive.
        let handle = unsafe {
            (self.0.common.instantiate)(
                args.name.as_ptr(),
                kind,
                args.token.as_ptr(),
                args.resources.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                boolean(args.logging_on),
            )
        };
        Instantiated {
            handle,
            keep_alive: Some(callbacks),
        }
    }

    unsafe fn set_debug_logging(&self, c: Handle, on: bool) -> i32 {
        unsafe { (self.0.common.set_debug_logging)(c, boolean(on), 0, std::ptr::null()) }
    }

    unsafe fn setup_experiment(&self, c: Handle, e: &Experiment) -> Option<i32> {
        let (tolerance, stop) = (e.tolerance.unwrap_or(0.0), e.stop.unwrap_or(0.0));
        let defined = (boolean(e.tolerance.is_some()), boolean(e.stop.is_some()));
        let f = self.0.common.setup_experiment;
        Some(unsafe { f(c, defined.0, tolerance, e.start, defined.1, stop) })
    }

    unsafe fn enter_initialization_mode(&self, c: Handle, _: &Experiment) -> i32 {
        unsafe { (self.0.common.enter_initialization_mode)(c) }
    }

    #[inline]
    unsafe fn get_float64(&self, c: Handle, vrs: &[u32], out: &mut [f64]) -> i32 {
        assert_eq!(
            vrs.len(),
            out.len(),
            "FMI 2.0 gets one value per value reference"
        );
        unsafe { (self.0.common.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    #[inline]
    unsafe fn set_float64(&self, c: Handle, vrs: &[u32], values: &[f64]) -> i32 {
        assert_eq!(
            vrs.len(),
            values.len(),
            "FMI 2.0 sets one value per value reference"
        );
        unsafe { (self.0.common.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    unsafe fn get_values(&self, c: Handle, kind: ValueKind, b: Out) -> Option<i32> {
        assert_eq!(
            b.vrs.len(),
            b.n,
            "FMI 2.0 gets one value per value reference"
        );
        let (f, vrs, n, out) = (&self.0.common, b.vrs.as_ptr(), b.n, b.values);
        Some(unsafe {
            match kind {
                ValueKind::Float64 => (f.get_real)(c, vrs, n, out.cast()),
                ValueKind::Int32 => (f.get_integer)(c, vrs, n, out.cast()),
                ValueKind::String => (f.get_string)(c, vrs, n, out.cast()),
                ValueKind::Boolean => {
                    let out = std::slice::from_raw_parts_mut(out.cast::<bool>(), n);
                    let mut ints = Ints::zeroed(n);
                    let raw = (f.get_boolean)(c, vrs, n, ints.as_mut_ptr());
                    for (o, &i) in out.iter_mut().zip(ints.as_slice()) {
                        *o = i != FMI2_FALSE;
                    }
                    raw
                }
                _ => return None,
            }
        })
    }

    unsafe fn set_values(&self, c: Handle, kind: ValueKind, b: In) -> Option<i32> {
        assert_eq!(
            b.vrs.len(),
            b.n,
            "FMI 2.0 sets one value per value reference"
        );
        let (f, vrs, n, values) = (&self.0.common, b.vrs.as_ptr(), b.n, b.values);
        Some(unsafe {
            match kind {
                ValueKind::Float64 => (f.set_real)(c, vrs, n, values.cast()),
                ValueKind::Int32 => (f.set_integer)(c, vrs, n, values.cast()),
                ValueKind::String => (f.set_string)(c, vrs, n, values.cast()),
                ValueKind::Boolean => {
                    let values = std::slice::from_raw_parts(values.cast::<bool>(), n);
                    let ints = Ints::from_booleans(values);
                    (f.set_boolean)(c, vrs, n, ints.as_slice().as_ptr())
                }
                _ => return None,
            }
        })
    }

    #[inline]
    unsafe fn do_step(&self, c: Handle, time: f64, step: f64, _: &mut StepFlags) -> i32 {
        with_table!(self.0.co_simulation(), |f| unsafe {
            (f.do_step)(c, time, step, FMI2_TRUE)
        })
    }

    unsafe fn after_discard(&self, c: Handle, flags: &mut StepFlags) {
        let Some(f) = self.0.co_simulation() else {
            return;
        };
        let mut terminated = FMI2_FALSE;
        // SAFETY: a live component and a valid out-pointer.
        let raw = unsafe { (f.get_boolean_status)(c, FMI2_TERMINATED, &mut terminated) };
        flags.terminate = raw == FMI2_OK && terminated != FMI2_FALSE;
        let mut time = 0.0;
        // SAFETY: as above.
        let raw = unsafe { (f.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut time) };
        flags.last_successful_time = (raw == FMI2_OK).then_some(time);
    }

    unsafe fn serialize_fmu_state(&self, c: Handle, state: StateHandle, bytes: &mut [u8]) -> i32 {
        let (data, size) = (bytes.as_mut_ptr().cast(), bytes.len());
        unsafe { (self.0.common.serialize_fmu_state)(c, state, data, size) }
    }

    unsafe fn deserialize_fmu_state(&self, c: Handle, bytes: &[u8], out: &mut StateHandle) -> i32 {
        let (data, size) = (bytes.as_ptr().cast(), bytes.len());
        unsafe { (self.0.common.deserialize_fmu_state)(c, data, size, out) }
    }

    unsafe fn get_directional_derivative(&self, c: Handle, s: &Seeds, out: &mut [f64]) -> i32 {
        let (unknowns, knowns) = (s.unknowns, s.knowns);
        let f = self.0.common.get_directional_derivative;
        let (z, nz, v, nv) = (
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
        );
        unsafe { f(c, z, nz, v, nv, s.seed.as_ptr(), out.as_mut_ptr()) }
    }

    unsafe fn update_discrete_states(&self, c: Handle, info: &mut EventInfo) -> i32 {
        let mut raw_info = fmi2EventInfo::default();
        let raw = with_table!(self.0.model_exchange(), |f| unsafe {
            (f.new_discrete_states)(c, &mut raw_info)
        });
        let set = |b: fmi2Boolean| b != FMI2_FALSE;
        *info = EventInfo {
            new_discrete_states_needed: set(raw_info.new_discrete_states_needed),
            terminate_simulation: set(raw_info.terminate_simulation),
            nominals_of_continuous_states_changed: set(
                raw_info.nominals_of_continuous_states_changed
            ),
            values_of_continuous_states_changed: set(raw_info.values_of_continuous_states_changed),
            next_event_time: set(raw_info.next_event_time_defined)
                .then_some(raw_info.next_event_time),
        };
        raw
    }

    unsafe fn completed_integrator_step(&self, c: Handle, out: &mut (bool, bool)) -> i32 {
        let (mut event, mut terminate) = (FMI2_FALSE, FMI2_FALSE);
        let raw = with_table!(self.0.model_exchange(), |f| unsafe {
            (f.completed_integrator_step)(c, FMI2_TRUE, &mut event, &mut terminate)
        });
        *out = (event != FMI2_FALSE, terminate != FMI2_FALSE);
        raw
    }
}

/// `fmi2Boolean`s for a call: on the stack for up to 64 values, else on the heap.
// The large variant is the point: it lives on the stack for the length of one call.
#[allow(clippy::large_enum_variant)]
enum Ints {
    Stack([fmi2Boolean; 64], usize),
    Heap(Vec<fmi2Boolean>),
}

impl Ints {
    fn zeroed(n: usize) -> Ints {
        if n <= 64 {
            Ints::Stack([FMI2_FALSE; 64], n)
        } else {
            Ints::Heap(vec![FMI2_FALSE; n])
        }
    }

    fn from_booleans(values: &[bool]) -> Ints {
        let mut ints = Ints::zeroed(values.len());
        for (i, &b) in ints.as_mut_slice().iter_mut().zip(values) {
            *i = boolean(b);
        }
        ints
    }

    fn as_slice(&self) -> &[fmi2Boolean] {
        match self {
            Ints::Stack(array, n) => &array[..*n],
            Ints::Heap(v) => v,
        }
    }

    fn as_mut_slice(&mut self) -> &mut [fmi2Boolean] {
        match self {
            Ints::Stack(array, n) => &mut array[..*n],
            Ints::Heap(v) => v,
        }
    }

    fn as_mut_ptr(&mut self) -> *mut fmi2Boolean {
        self.as_mut_slice().as_mut_ptr()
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
}
