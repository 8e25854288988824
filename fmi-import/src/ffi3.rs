//! The unsafe half of FMI 3.0 importing: the loaded library and [`Instance3`], whose
//! methods are safe. It follows `ffi` (FMI 2.0) point by point: the table of bound
//! functions is built from the vocabulary's one list ([`fmi3::fmi3_functions!`]), the
//! log sink is the same boxed [`LogSink`], every `fmi3Status` becomes a `Result` in
//! one place ([`Instance3::check`]), and the instance frees itself in `Drop`
//! (`fmi3Terminate` if initialized, then `fmi3FreeInstance`; nothing after
//! `fmi3Fatal`, and the library is then never unloaded).
//!
//! FMI 3.0's `logMessage` callback is not variadic: `message` is the text itself.
//! Instances are created for Co-Simulation only, with `eventModeUsed = false`,
//! `earlyReturnAllowed = false` and no intermediate-update callback.

use std::ffi::{CString, c_char, c_void};
use std::mem::ManuallyDrop;
use std::path::Path;
use std::ptr::NonNull;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use fmi3::ffi::{FMI3_OK, fmi3Binary, fmi3Instance, fmi3Status, fmi3String};

use crate::error::Error;
use crate::ffi::{
    LoadFailure, LogSink, State, bind_symbol, open_private, status_failure, string_from,
};
use crate::{LogMessage, Status};

/// Declares the table of the common and Co-Simulation functions from the shared list.
macro_rules! function_table {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     scheduled_execution: [$($e:ident: $es:ident => $et:ident),*]) => {
        /// Every FMI 3.0 common and Co-Simulation function, bound at load (as FMPy
        /// does), so that an incomplete library is refused before a run starts.
        #[allow(dead_code)]
        #[derive(Clone, Copy)]
        struct Functions3 {
            $( $c: fmi3::ffi::$ct, )*
            $( $s: fmi3::ffi::$st, )*
        }

        /// The 10 Model Exchange functions, bound only for an instance created for
        /// Model Exchange, so that a Co-Simulation-only binary still loads.
        #[allow(dead_code)]
        #[derive(Clone, Copy)]
        struct MeFunctions3 {
            $( $m: fmi3::ffi::$mt, )*
        }

        impl MeFunctions3 {
            /// As [`Functions3::bind`].
            ///
            /// # Safety
            /// As [`Functions3::bind`].
            unsafe fn bind(library: &libloading::Library) -> Result<MeFunctions3, &'static str> {
                Ok(MeFunctions3 {
                    $( $m: unsafe { bind_symbol(library, stringify!($ms))? }, )*
                })
            }
        }

        impl Functions3 {
            /// Looks every symbol up; the error is the first missing name.
            ///
            /// # Safety
            /// Each exported symbol of that name has the FMI 3.0 signature of the
            /// vocabulary.
            unsafe fn bind(library: &libloading::Library) -> Result<Functions3, &'static str> {
                Ok(Functions3 {
                    $( $c: unsafe { bind_symbol(library, stringify!($cs))? }, )*
                    $( $s: unsafe { bind_symbol(library, stringify!($ss))? }, )*
                })
            }
        }
    };
}

fmi3::fmi3_functions!(function_table);

/// A loaded FMI 3.0 binary with its function table.
pub(crate) struct Library3 {
    functions: Functions3,
    /// The unpacked FMU; removed after the library is unloaded.
    _directory: Arc<tempfile::TempDir>,
    /// Set after any call returned `fmi3Fatal`.
    fatal: AtomicBool,
    library: ManuallyDrop<libloading::Library>,
}

impl Library3 {
    /// Opens `path` privately and binds the common and Co-Simulation functions.
    pub(crate) fn load(
        path: &Path,
        directory: Arc<tempfile::TempDir>,
    ) -> Result<Library3, LoadFailure> {
        let library = open_private(path).map_err(LoadFailure::Open)?;
        // SAFETY: the symbols are FMI 3.0 functions with the declared signatures,
        // valid while `library` is loaded (it outlives every instance, which holds an
        // `Arc<Library3>`).
        let functions =
            unsafe { Functions3::bind(&library) }.map_err(LoadFailure::MissingSymbol)?;
        Ok(Library3 {
            functions,
            _directory: directory,
            fatal: AtomicBool::new(false),
            library: ManuallyDrop::new(library),
        })
    }

    /// `fmi3GetVersion()`, e.g. `"3.0"`.
    pub(crate) fn version(&self) -> String {
        // SAFETY: callable at any time; returns a static string or NULL.
        unsafe { string_from((self.functions.get_version)()) }
    }

    fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::SeqCst)
    }
}

impl Drop for Library3 {
    fn drop(&mut self) {
        if !self.is_fatal() {
            // SAFETY: dropped once, here; no instance is alive (each holds an Arc).
            unsafe { ManuallyDrop::drop(&mut self.library) };
        }
    }
}

/// The `logMessage` callback of every instance; `env` is the instance's [`LogSink`].
unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // A panic must not unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the instance environment passed to
        // fmi3InstantiateCoSimulation, a `LogSink` that outlives the instance; the
        // strings are NUL-terminated or NULL.
        let sink = unsafe { &*(env as *const LogSink) };
        let (category, message) = unsafe { (string_from(category), string_from(message)) };
        sink.push(LogMessage {
            status: Status::from_raw(status),
            category,
            message,
        });
    }));
}

/// What `fmi3DoStep` reported besides its status.
#[derive(Debug, Clone, PartialEq)]
pub struct StepEnd {
    /// `lastSuccessfulTime`: how far the FMU got.
    pub last_successful_time: f64,
    /// What it logged in the step, or what it returned.
    pub message: String,
}

/// A live FMI 3.0 Co-Simulation instance.
///
/// # Panics
///
/// The get/set methods panic if the value and value-reference counts disagree with
/// `n_values` as the methods document.
pub struct Instance3 {
    library: Arc<Library3>,
    instance: NonNull<c_void>,
    name: String,
    state: State,
    /// Scratch space for string and binary pointers, to avoid allocating per call.
    pointers: Vec<*const c_char>,
    binaries: Vec<fmi3Binary>,
    sizes: Vec<usize>,
    /// The Model Exchange functions, for an instance created for Model Exchange.
    model_exchange: Option<MeFunctions3>,
    sink: Box<LogSink>,
    _c_strings: [CString; 3],
}

impl std::fmt::Debug for Instance3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance3")
            .field("name", &self.name)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

/// Defines `get_<type>` and `set_<type>` for the numeric types and Boolean.
macro_rules! numeric_accessors {
    ($($get:ident, $set:ident, $t:ty, $get_call:literal, $set_call:literal;)*) => {
        $(
            #[doc = concat!("`", $get_call, "` of `vrs` into `out` (all their elements).")]
            #[inline]
            pub fn $get(&mut self, vrs: &[u32], out: &mut [$t]) -> Result<(), Error> {
                if vrs.is_empty() {
                    return Ok(());
                }
                // SAFETY: `vrs` holds `vrs.len()` references and `out` `out.len()`
                // values, the counts passed.
                self.call($get_call, |f, i| unsafe {
                    (f.$get)(i, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
                })
            }

            #[doc = concat!("`", $set_call, "` of `vrs` from `values` (all their elements).")]
            #[inline]
            pub fn $set(&mut self, vrs: &[u32], values: &[$t]) -> Result<(), Error> {
                if vrs.is_empty() {
                    return Ok(());
                }
                // SAFETY: as for the getter.
                self.call($set_call, |f, i| unsafe {
                    (f.$set)(i, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
                })
            }
        )*
    };
}

/// Refuses to instantiate from a library one of whose calls returned `fmi3Fatal`.
fn refuse_after_fatal(library: &Library3, call: &'static str, name: &str) -> Result<(), Error> {
    if library.is_fatal() {
        return Err(Error::Instantiate {
            call,
            instance: name.to_string(),
            message: "an earlier call to this FMU returned fmi3Fatal".into(),
        });
    }
    Ok(())
}

impl Instance3 {
    /// `fmi3InstantiateCoSimulation`. `resource_path` is the native path of the
    /// unpacked `resources` directory, ending in a separator.
    pub(crate) fn instantiate(
        library: Arc<Library3>,
        name: &str,
        token: &str,
        resource_path: &str,
        logging_on: bool,
    ) -> Result<Instance3, Error> {
        let call = "fmi3InstantiateCoSimulation";
        refuse_after_fatal(&library, call, name)?;
        Self::create(
            library,
            [name, token, resource_path],
            call,
            None,
            "it returned NULL without a log message; check that the instantiationToken \
             in modelDescription.xml matches the binary",
            // SAFETY: valid NUL-terminated strings and the sink, which outlive the
            // instance; no required intermediate variables.
            |library, [name, token, path], environment| unsafe {
                (library.functions.instantiate_co_simulation)(
                    name,
                    token,
                    path,
                    false,
                    logging_on,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    environment,
                    Some(log_message),
                    None,
                )
            },
        )
    }

    /// What both interfaces' instantiation does around the C call: the strings, the
    /// log sink, the NULL check (with the FMU's last message, or `no_message`) and the
    /// instance. `instantiate_raw` makes the call with the three strings (`name`,
    /// `token`, `resource_path`) and the sink as the instance environment.
    fn create(
        library: Arc<Library3>,
        [name, token, resource_path]: [&str; 3],
        call: &'static str,
        model_exchange: Option<MeFunctions3>,
        no_message: &str,
        instantiate_raw: impl FnOnce(&Library3, [*const c_char; 3], *mut c_void) -> fmi3Instance,
    ) -> Result<Instance3, Error> {
        let failed = |message: String| Error::Instantiate {
            call,
            instance: name.to_string(),
            message,
        };
        let c_name = CString::new(name).map_err(|_| failed("the name contains NUL".into()))?;
        let c_token = CString::new(token).map_err(|_| failed("the token contains NUL".into()))?;
        let c_path =
            CString::new(resource_path).map_err(|_| failed("the path contains NUL".into()))?;
        let sink = Box::new(LogSink::default());
        let instance = instantiate_raw(
            &library,
            [c_name.as_ptr(), c_token.as_ptr(), c_path.as_ptr()],
            &*sink as *const LogSink as *mut c_void,
        );
        let Some(instance) = NonNull::new(instance) else {
            let message = sink.last_since(0).unwrap_or_else(|| no_message.to_string());
            return Err(failed(message));
        };
        Ok(Instance3 {
            library,
            instance,
            name: name.to_string(),
            state: State::Instantiated,
            pointers: Vec::new(),
            binaries: Vec::new(),
            sizes: Vec::new(),
            model_exchange,
            sink,
            _c_strings: [c_name, c_token, c_path],
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether messages are waiting for [`drain_log`](Self::drain_log).
    #[inline]
    pub fn has_log(&self) -> bool {
        self.sink.has_unread()
    }

    /// Moves the log messages received so far into `out`.
    pub fn drain_log(&self, out: &mut Vec<LogMessage>) {
        self.sink.drain_into(out);
    }

    fn raw(&self) -> fmi3Instance {
        self.instance.as_ptr()
    }

    #[cold]
    #[inline(never)]
    fn refused_after_fatal(&self, call: &'static str) -> Error {
        Error::Fmi {
            instance: self.name.clone(),
            call,
            status: Status::Fatal,
            time_ns: None,
            message: "not called: an earlier call returned fmi3Fatal".to_string(),
        }
    }

    /// The one place where an `fmi3Status` becomes a `Result`: OK is `Ok`, Warning
    /// is `Ok` with a warning in the log, anything else an [`Error::Fmi`] with the
    /// FMU's last message of the call.
    #[inline]
    fn check(&mut self, call: &'static str, raw: fmi3Status, before: u64) -> Result<(), Error> {
        if raw == FMI3_OK {
            Ok(())
        } else {
            self.check_not_ok(call, raw, before)
        }
    }

    #[cold]
    #[inline(never)]
    fn check_not_ok(
        &mut self,
        call: &'static str,
        raw: fmi3Status,
        before: u64,
    ) -> Result<(), Error> {
        // fmi3Status has no Pending: 5 and above are unknown codes.
        let status = match raw {
            0..=4 => Status::from_raw(raw),
            _ => Status::Error,
        };
        status_failure(
            &self.sink,
            &self.library.fatal,
            &mut self.state,
            &self.name,
            call,
            (raw, status),
            before,
        )
    }

    /// Runs one FMI call and checks its status.
    #[inline]
    fn call(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&Functions3, fmi3Instance) -> fmi3Status,
    ) -> Result<(), Error> {
        if self.library.is_fatal() {
            return Err(self.refused_after_fatal(call));
        }
        let before = self.sink.received();
        let raw = f(&self.library.functions, self.raw());
        self.check(call, raw, before)
    }

    /// `fmi3SetDebugLogging(on, all categories)`.
    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), Error> {
        // SAFETY: a live instance; zero categories means all.
        self.call("fmi3SetDebugLogging", |f, i| unsafe {
            (f.set_debug_logging)(i, on, 0, std::ptr::null())
        })
    }

    /// `fmi3EnterInitializationMode` without tolerance, from `start` (to `stop`, if
    /// given).
    pub fn enter_initialization_mode(
        &mut self,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Error> {
        let (defined, stop) = (stop.is_some(), stop.unwrap_or(0.0));
        // SAFETY: a live instance.
        self.call("fmi3EnterInitializationMode", |f, i| unsafe {
            (f.enter_initialization_mode)(i, false, 0.0, start, defined, stop)
        })?;
        self.state = State::Initializing;
        Ok(())
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live instance.
        self.call("fmi3ExitInitializationMode", |f, i| unsafe {
            (f.exit_initialization_mode)(i)
        })?;
        self.state = State::Initialized;
        Ok(())
    }

    /// `fmi3DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`. `Ok(None)` is a
    /// completed step; `Ok(Some(end))` a step after which the FMU asks to end the
    /// simulation (`terminateSimulation`, with OK, Warning or Discard), at
    /// `end.last_successful_time`. Another Discard, Error or Fatal is the error.
    #[inline]
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<Option<StepEnd>, Error> {
        let mut event_handling_needed = false;
        let mut terminate = false;
        let mut early_return = false;
        let mut last_successful_time = time + step;
        let before = self.sink.received();
        let result = self.call("fmi3DoStep", |f, i| unsafe {
            // SAFETY: a live instance and valid out-pointers.
            (f.do_step)(
                i,
                time,
                step,
                true,
                &mut event_handling_needed,
                &mut terminate,
                &mut early_return,
                &mut last_successful_time,
            )
        });
        if result.is_ok() && !terminate {
            // Every step but the last: nothing to look at.
            return Ok(None);
        }
        self.step_outcome(result, before, terminate, last_successful_time)
    }

    /// What a step that did not simply complete means, off the per-step path.
    #[cold]
    #[inline(never)]
    fn step_outcome(
        &self,
        result: Result<(), Error>,
        before: u64,
        terminate: bool,
        last_successful_time: f64,
    ) -> Result<Option<StepEnd>, Error> {
        let ends = || StepEnd {
            last_successful_time,
            message: self
                .sink
                .last_since(before)
                .unwrap_or_else(|| "fmi3DoStep returned terminateSimulation = true".to_string()),
        };
        match result {
            Ok(()) => Ok(Some(ends())),
            Err(Error::Fmi {
                status: Status::Discard,
                ..
            }) if terminate => Ok(Some(ends())),
            Err(Error::Fmi {
                status: Status::Discard,
                instance,
                call,
                time_ns,
                mut message,
            }) => {
                message.push_str(&format!(" (last successful time {last_successful_time} s)"));
                Err(Error::Fmi {
                    instance,
                    call,
                    status: Status::Discard,
                    time_ns,
                    message,
                })
            }
            Err(e) => Err(e),
        }
    }

    /// `fmi3Terminate`, if initialized (nothing after an error or before
    /// initialization).
    pub fn terminate(&mut self) -> Result<(), Error> {
        if self.state != State::Initialized {
            return Ok(());
        }
        // SAFETY: a live instance.
        let result = self.call("fmi3Terminate", |f, i| unsafe { (f.terminate)(i) });
        if result.is_ok() {
            self.state = State::Terminated;
        }
        result
    }

    /// `fmi3Reset`: back to the state right after instantiation.
    pub fn reset(&mut self) -> Result<(), Error> {
        // SAFETY: a live instance.
        self.call("fmi3Reset", |f, i| unsafe { (f.reset)(i) })?;
        self.state = State::Instantiated;
        Ok(())
    }

    numeric_accessors! {
        get_float32, set_float32, f32, "fmi3GetFloat32", "fmi3SetFloat32";
        get_float64, set_float64, f64, "fmi3GetFloat64", "fmi3SetFloat64";
        get_int8, set_int8, i8, "fmi3GetInt8", "fmi3SetInt8";
        get_uint8, set_uint8, u8, "fmi3GetUInt8", "fmi3SetUInt8";
        get_int16, set_int16, i16, "fmi3GetInt16", "fmi3SetInt16";
        get_uint16, set_uint16, u16, "fmi3GetUInt16", "fmi3SetUInt16";
        get_int32, set_int32, i32, "fmi3GetInt32", "fmi3SetInt32";
        get_uint32, set_uint32, u32, "fmi3GetUInt32", "fmi3SetUInt32";
        get_int64, set_int64, i64, "fmi3GetInt64", "fmi3SetInt64";
        get_uint64, set_uint64, u64, "fmi3GetUInt64", "fmi3SetUInt64";
        get_boolean, set_boolean, bool, "fmi3GetBoolean", "fmi3SetBoolean";
    }

    /// `fmi3GetString` into `out` (all elements of `vrs`), copying each string before
    /// the next call can free it.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let mut pointers = std::mem::take(&mut self.pointers);
        pointers.clear();
        pointers.resize(out.len(), std::ptr::null());
        // SAFETY: the buffers hold the counts passed.
        let result = self.call("fmi3GetString", |f, i| unsafe {
            (f.get_string)(i, vrs.as_ptr(), vrs.len(), pointers.as_mut_ptr(), out.len())
        });
        if result.is_ok() {
            for (o, &p) in out.iter_mut().zip(&pointers) {
                o.clear();
                // SAFETY: NUL-terminated strings (or NULL) valid until the next call.
                o.push_str(&unsafe { string_from(p) });
            }
        }
        self.pointers = pointers;
        result
    }

    /// `fmi3SetString` from `values` (all elements of `vrs`).
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let owned = values
            .iter()
            .map(|v| CString::new(v.as_str()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| Error::Fmi {
                instance: self.name.clone(),
                call: "fmi3SetString",
                status: Status::Error,
                time_ns: None,
                message: "not called: the string contains NUL".to_string(),
            })?;
        let pointers: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: the buffers hold the counts passed; the strings outlive the call.
        self.call("fmi3SetString", |f, i| unsafe {
            (f.set_string)(
                i,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_ptr(),
                pointers.len(),
            )
        })
    }

    /// `fmi3GetBinary` into `out` (all elements of `vrs`), copying the bytes.
    pub fn get_binary(&mut self, vrs: &[u32], out: &mut [Vec<u8>]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let (mut sizes, mut values) = (
            std::mem::take(&mut self.sizes),
            std::mem::take(&mut self.binaries),
        );
        sizes.clear();
        sizes.resize(out.len(), 0);
        values.clear();
        values.resize(out.len(), std::ptr::null());
        // SAFETY: the buffers hold the counts passed.
        let result = self.call("fmi3GetBinary", |f, i| unsafe {
            (f.get_binary)(
                i,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_mut_ptr(),
                values.as_mut_ptr(),
                out.len(),
            )
        });
        if result.is_ok() {
            for ((o, &size), &pointer) in out.iter_mut().zip(&sizes).zip(&values) {
                o.clear();
                if !pointer.is_null() && size > 0 {
                    // SAFETY: the FMU returned `size` bytes at `pointer`, valid until
                    // its next call.
                    o.extend_from_slice(unsafe { std::slice::from_raw_parts(pointer, size) });
                }
            }
        }
        self.sizes = sizes;
        self.binaries = values;
        result
    }

    /// `fmi3SetBinary` from `values` (all elements of `vrs`).
    pub fn set_binary(&mut self, vrs: &[u32], values: &[Vec<u8>]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let (mut sizes, mut pointers) = (
            std::mem::take(&mut self.sizes),
            std::mem::take(&mut self.binaries),
        );
        sizes.clear();
        sizes.extend(values.iter().map(Vec::len));
        pointers.clear();
        pointers.extend(values.iter().map(|v| v.as_ptr()));
        // SAFETY: the buffers hold the counts passed; the bytes outlive the call.
        let result = self.call("fmi3SetBinary", |f, i| unsafe {
            (f.set_binary)(
                i,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_ptr(),
                pointers.as_ptr(),
                values.len(),
            )
        });
        self.sizes = sizes;
        self.binaries = pointers;
        result
    }
}

/// FMU states (`cosim run --save-state`, `--resume`).
impl Instance3 {
    /// `fmi3FreeFMUState`, ignoring its status (the state is gone either way).
    fn free_state(&mut self, mut state: fmi3::ffi::fmi3FMUState) {
        if state.is_null() || self.library.is_fatal() {
            return;
        }
        // SAFETY: `state` came from this instance and is freed once, here.
        let _ = self.call("fmi3FreeFMUState", |f, i| unsafe {
            (f.free_fmu_state)(i, &mut state)
        });
    }

    /// The instance's complete state as bytes: `fmi3GetFMUState`,
    /// `fmi3SerializedFMUStateSize`, `fmi3SerializeFMUState`, `fmi3FreeFMUState`.
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, Error> {
        let mut state: fmi3::ffi::fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance and a valid out-pointer (NULL asks for a new state).
        self.call("fmi3GetFMUState", |f, i| unsafe {
            (f.get_fmu_state)(i, &mut state)
        })?;
        let result = (|| {
            let mut size = 0usize;
            // SAFETY: `state` is this instance's; `size` a valid out-pointer.
            self.call("fmi3SerializedFMUStateSize", |f, i| unsafe {
                (f.serialized_fmu_state_size)(i, state, &mut size)
            })?;
            let mut bytes = vec![0u8; size];
            // SAFETY: the buffer holds exactly `size` bytes.
            self.call("fmi3SerializeFMUState", |f, i| unsafe {
                (f.serialize_fmu_state)(i, state, bytes.as_mut_ptr(), size)
            })?;
            Ok(bytes)
        })();
        self.free_state(state);
        result
    }

    /// Restores bytes of [`serialize_state`](Self::serialize_state):
    /// `fmi3DeserializeFMUState`, `fmi3SetFMUState`, `fmi3FreeFMUState`.
    pub fn restore_serialized_state(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let mut state: fmi3::ffi::fmi3FMUState = std::ptr::null_mut();
        // SAFETY: the buffer holds `bytes.len()` bytes; `state` a valid out-pointer.
        self.call("fmi3DeserializeFMUState", |f, i| unsafe {
            (f.deserialize_fmu_state)(i, bytes.as_ptr(), bytes.len(), &mut state)
        })?;
        // SAFETY: `state` was just created by this instance.
        let result = self.call("fmi3SetFMUState", |f, i| unsafe {
            (f.set_fmu_state)(i, state)
        });
        self.free_state(state);
        result
    }
}

/// Model Exchange and directional derivatives (`cosim linearize`).
impl Instance3 {
    /// `fmi3InstantiateModelExchange`; the Model Exchange functions are bound first
    /// (a missing one is [`Error::Instantiate`] naming it).
    pub(crate) fn instantiate_model_exchange(
        library: Arc<Library3>,
        name: &str,
        token: &str,
        resource_path: &str,
    ) -> Result<Instance3, Error> {
        let call = "fmi3InstantiateModelExchange";
        refuse_after_fatal(&library, call, name)?;
        // SAFETY: FMI 3.0 Model Exchange symbols with the declared signatures, valid
        // while `library` (held by the instance) is loaded.
        let functions = unsafe { MeFunctions3::bind(&library.library) }.map_err(|symbol| {
            Error::Instantiate {
                call,
                instance: name.to_string(),
                message: format!(
                    "the FMU declares Model Exchange, but its binary does not export `{symbol}`"
                ),
            }
        })?;
        Self::create(
            library,
            [name, token, resource_path],
            call,
            Some(functions),
            "it returned NULL without a log message",
            // SAFETY: valid strings and the sink, which outlive the instance.
            |library, [name, token, path], environment| unsafe {
                (library.functions.instantiate_model_exchange)(
                    name,
                    token,
                    path,
                    false,
                    false,
                    environment,
                    Some(log_message),
                )
            },
        )
    }

    /// Runs one Model Exchange call; refused if the instance is for Co-Simulation.
    fn call_me(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&MeFunctions3, fmi3Instance) -> fmi3Status,
    ) -> Result<(), Error> {
        if self.library.is_fatal() {
            return Err(self.refused_after_fatal(call));
        }
        let Some(functions) = self.model_exchange else {
            return Err(Error::Fmi {
                instance: self.name.clone(),
                call,
                status: Status::Error,
                time_ns: None,
                message: "not called: the instance was created for Co-Simulation".to_string(),
            });
        };
        let before = self.sink.received();
        let raw = f(&functions, self.raw());
        self.check(call, raw, before)
    }

    /// `fmi3UpdateDiscreteStates`: returns `(discreteStatesNeedUpdate,
    /// terminateSimulation)`.
    pub fn update_discrete_states(&mut self) -> Result<(bool, bool), Error> {
        let (mut again, mut terminate, mut nominals, mut values, mut defined) =
            (false, false, false, false, false);
        let mut next = 0.0;
        // SAFETY: a live instance and valid out-pointers.
        self.call("fmi3UpdateDiscreteStates", |f, i| unsafe {
            (f.update_discrete_states)(
                i,
                &mut again,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        })?;
        Ok((again, terminate))
    }

    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live instance.
        self.call_me("fmi3EnterContinuousTimeMode", |f, i| unsafe {
            (f.enter_continuous_time_mode)(i)
        })
    }

    /// `fmi3GetContinuousStates`; `out.len()` is the number of states.
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `out.len()` values.
        self.call_me("fmi3GetContinuousStates", |f, i| unsafe {
            (f.get_continuous_states)(i, out.as_mut_ptr(), out.len())
        })
    }

    /// `fmi3SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `x.len()` values.
        self.call_me("fmi3SetContinuousStates", |f, i| unsafe {
            (f.set_continuous_states)(i, x.as_ptr(), x.len())
        })
    }

    /// `fmi3GetContinuousStateDerivatives`, in the order of
    /// `<ContinuousStateDerivative>`.
    pub fn get_continuous_state_derivatives(&mut self, out: &mut [f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `out.len()` values.
        self.call_me("fmi3GetContinuousStateDerivatives", |f, i| unsafe {
            (f.get_continuous_state_derivatives)(i, out.as_mut_ptr(), out.len())
        })
    }

    /// `fmi3GetDirectionalDerivative`: `sensitivity = J seed` for the `unknowns`
    /// with respect to the `knowns` (scalar Float64 value references).
    ///
    /// # Panics
    /// If the seed and the knowns, or the sensitivity and the unknowns, differ in
    /// length.
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), Error> {
        assert_eq!(knowns.len(), seed.len());
        assert_eq!(unknowns.len(), sensitivity.len());
        // SAFETY: each buffer holds as many values as its length argument says.
        self.call("fmi3GetDirectionalDerivative", |f, i| unsafe {
            (f.get_directional_derivative)(
                i,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        })
    }
}

impl Drop for Instance3 {
    fn drop(&mut self) {
        if self.library.is_fatal() {
            return;
        }
        let functions = &self.library.functions;
        // SAFETY: a live instance, freed exactly once, here.
        unsafe {
            if self.state == State::Initialized {
                (functions.terminate)(self.raw());
            }
            (functions.free_instance)(self.raw());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_message_takes_the_text_as_it_is() {
        // SAFETY: NULL environment and strings are accepted.
        unsafe { log_message(std::ptr::null_mut(), 0, std::ptr::null(), std::ptr::null()) };
        let sink = LogSink::default();
        let text = CString::new("100% done").unwrap();
        // SAFETY: `sink` outlives the call; strings are valid.
        unsafe {
            log_message(
                &sink as *const LogSink as *mut c_void,
                2,
                std::ptr::null(),
                text.as_ptr(),
            )
        };
        let mut out = Vec::new();
        sink.drain_into(&mut out);
        assert_eq!(out[0].message, "100% done");
        assert_eq!(out[0].status, Status::Discard);
    }
}
