//! All `unsafe` code of the crate: the FMI 2.0 C API, the loaded shared library, and
//! [`Instance`], whose methods are safe.
//!
//! - [`Library::load`] opens the binary with `RTLD_NOW | RTLD_LOCAL` (private symbol
//!   binding: two FMUs exporting the same `fmi2*` names never see each other's
//!   functions) and binds all 25 common and 9 Co-Simulation functions, failing with the
//!   name of the first missing one, as FMPy does. The 10 Model Exchange functions are
//!   bound only for an instance created for Model Exchange
//!   ([`Instance::instantiate_as`]), so a Co-Simulation-only binary need not have them.
//! - [`Instance`] owns the callback struct and the log sink the FMU writes into (both
//!   boxed, because the FMU may keep pointers to them), maps every returned
//!   `fmi2Status` to a `Result` in one place ([`Instance::check`]), and frees itself in
//!   `Drop`: `fmi2Terminate` if it is initialized and healthy, then `fmi2FreeInstance`.
//!   After `fmi2Fatal` nothing is called any more, and the library is never unloaded.
//!
//! **The logger is variadic** in C (`void logger(env, instanceName, status, category,
//! message, ...)`). Stable Rust cannot define a variadic function or read a `va_list`,
//! so the callback here has the five named parameters only and takes `message` as the
//! text: on the C calling conventions of the supported platforms the named
//! arguments arrive in the same registers whether or not the callee is variadic, and
//! extra arguments are simply not read. `%%` in a message is shown as `%`; an FMU that
//! logs `("%s", text)` shows up as the literal `%s`, so FMUs meant for this master
//! should pass the (escaped) text as the format.

use std::ffi::{CStr, CString, c_char, c_void};
use std::mem::ManuallyDrop;
use std::path::Path;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::error::Error;
use crate::{LogMessage, Status};

// The C types, constants, structs and signatures are the shared FMI 2.0
// vocabulary's (`fmi2::ffi`); the symbol table below is built from its one list.
use fmi2::ffi::{
    FMI2_CO_SIMULATION, FMI2_FALSE, FMI2_LAST_SUCCESSFUL_TIME, FMI2_MODEL_EXCHANGE, FMI2_OK,
    FMI2_TERMINATED, FMI2_TRUE, fmi2Boolean as Fmi2Boolean, fmi2CallbackFunctions,
    fmi2Component as Component, fmi2EventInfo, fmi2FMUstate as FmuState, fmi2Status as Fmi2Status,
    fmi2Type, variadic_logger,
};

unsafe extern "C" {
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// Declares the bound function tables and their loaders from the shared list
/// ([`fmi2::fmi2_functions!`]): `Functions` (the common and Co-Simulation functions)
/// and `MeFunctions` (Model Exchange), so that the fields, the symbol names and their
/// signatures are the vocabulary's and cannot disagree with the exporter's.
macro_rules! function_tables {
    (common: [$($c:ident: $cs:ident => $ct:ident),*],
     co_simulation: [$($s:ident: $ss:ident => $st:ident),*],
     model_exchange: [$($m:ident: $ms:ident => $mt:ident),*]) => {
        /// Every FMI 2.0 common and Co-Simulation function, bound from the library.
        /// Some are never called; they are bound so that an incomplete library is
        /// refused at load time rather than failing in the middle of a run.
        #[allow(dead_code)]
        #[derive(Clone, Copy)]
        struct Functions {
            $( $c: fmi2::ffi::$ct, )*
            $( $s: fmi2::ffi::$st, )*
        }

        impl Functions {
            /// Looks every symbol up; the error is the first missing name.
            ///
            /// # Safety
            /// The caller asserts that each exported symbol of that name has the FMI 2.0
            /// signature of the vocabulary.
            unsafe fn bind(library: &libloading::Library) -> Result<Functions, &'static str> {
                Ok(Functions {
                    $( $c: unsafe { bind_symbol(library, stringify!($cs))? }, )*
                    $( $s: unsafe { bind_symbol(library, stringify!($ss))? }, )*
                })
            }
        }

        /// The 10 Model Exchange functions. They are bound only when an instance is
        /// created for Model Exchange ([`Instance::instantiate_as`]), so that a
        /// Co-Simulation-only binary without them still loads.
        #[allow(dead_code)]
        #[derive(Clone, Copy)]
        struct MeFunctions {
            $( $m: fmi2::ffi::$mt, )*
        }

        impl MeFunctions {
            /// As [`Functions::bind`].
            ///
            /// # Safety
            /// As [`Functions::bind`].
            unsafe fn bind(library: &libloading::Library) -> Result<MeFunctions, &'static str> {
                Ok(MeFunctions {
                    $( $m: unsafe { bind_symbol(library, stringify!($ms))? }, )*
                })
            }
        }
    };
}

fmi2::fmi2_functions!(function_tables);

/// Looks one function up by its symbol.
///
/// # Safety
/// `T` must be the function-pointer type of the symbol's FMI 2.0 signature.
pub(super) unsafe fn bind_symbol<T: Copy>(
    library: &libloading::Library,
    symbol: &'static str,
) -> Result<T, &'static str> {
    // SAFETY: as the caller asserts.
    unsafe { library.get::<T>(symbol.as_bytes()) }
        .map(|f| *f)
        .map_err(|_| symbol)
}

/// What `fmi2NewDiscreteStates` reports (`fmi2EventInfo`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventInfo {
    /// `newDiscreteStatesNeeded`: call `fmi2NewDiscreteStates` again.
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

/// The interface an instance is created for (`fmi2Type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceType {
    /// `fmi2ModelExchange`.
    ModelExchange,
    /// `fmi2CoSimulation`.
    CoSimulation,
}

impl InterfaceType {
    fn raw(self) -> fmi2Type {
        match self {
            InterfaceType::ModelExchange => FMI2_MODEL_EXCHANGE,
            InterfaceType::CoSimulation => FMI2_CO_SIMULATION,
        }
    }
}

/// Why a library could not be loaded.
pub(crate) enum LoadFailure {
    /// The dynamic loader refused it.
    Open(libloading::Error),
    /// A function is not exported.
    MissingSymbol(&'static str),
}

/// Opens a shared library with private symbol binding (`RTLD_NOW | RTLD_LOCAL`).
pub(super) fn open_private(path: &Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: loading a library runs its initializers. An FMU's binary is trusted
    // to be an FMU: that is the premise of importing it at all.
    #[cfg(unix)]
    let library: libloading::Library = unsafe {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
        UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL)
    }?
    .into();
    #[cfg(not(unix))]
    let library = unsafe { libloading::Library::new(path) }?;
    Ok(library)
}

/// A loaded FMU binary with its function table.
pub(crate) struct Library {
    functions: Functions,
    /// The unpacked FMU (resources the FMU may read); removed after the library is
    /// unloaded, because fields drop after `Drop::drop`.
    _directory: Arc<tempfile::TempDir>,
    /// Set after any call returned `fmi2Fatal`: from then on no function of this
    /// library is called, and it is never unloaded.
    fatal: AtomicBool,
    library: ManuallyDrop<libloading::Library>,
}

impl Library {
    /// Opens `path` privately and binds every FMI 2.0 function.
    pub(crate) fn load(
        path: &Path,
        directory: Arc<tempfile::TempDir>,
    ) -> Result<Library, LoadFailure> {
        let library = open_private(path).map_err(LoadFailure::Open)?;
        // SAFETY: the symbols are FMI 2.0 functions with the declared signatures; the
        // pointers stay valid because `library` is kept alive (and only unloaded after
        // the last `Instance`, which holds an `Arc<Library>`, is gone).
        let functions = unsafe { Functions::bind(&library) }.map_err(LoadFailure::MissingSymbol)?;
        Ok(Library {
            functions,
            _directory: directory,
            fatal: AtomicBool::new(false),
            library: ManuallyDrop::new(library),
        })
    }

    /// `fmi2GetVersion()`, e.g. `"2.0"`.
    pub(crate) fn version(&self) -> String {
        // SAFETY: callable at any time; returns a static string or NULL.
        unsafe { string_from((self.functions.get_version)()) }
    }

    /// `fmi2GetTypesPlatform()`, `"default"` for standard FMUs.
    pub(crate) fn types_platform(&self) -> String {
        // SAFETY: as for `version`.
        unsafe { string_from((self.functions.get_types_platform)()) }
    }

    fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::SeqCst)
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        if !self.is_fatal() {
            // SAFETY: dropped exactly once, here; no instance is alive (each holds an Arc).
            unsafe { ManuallyDrop::drop(&mut self.library) };
        }
    }
}

/// Copies a C string (NULL is empty), replacing invalid UTF-8.
///
/// # Safety
/// `pointer` is NULL or points to a NUL-terminated string.
pub(super) unsafe fn string_from(pointer: *const c_char) -> String {
    if pointer.is_null() {
        String::new()
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(pointer) }
            .to_string_lossy()
            .into_owned()
    }
}

/// Where the logger callback puts messages; boxed and owned by its [`Instance`].
///
/// The master asks after every FMI call whether the call logged anything, and drains
/// the sink at every communication point; both are atomic reads while nothing is
/// logged, so that a quiet FMU costs no lock per call.
#[derive(Default)]
pub(super) struct LogSink {
    pending: Mutex<Vec<LogMessage>>,
    /// Messages received since the instance was created (to tell whether the last
    /// call logged anything). Written under the `pending` lock.
    received: AtomicU64,
    /// Whether `pending` may hold messages. Written under the `pending` lock.
    unread: AtomicBool,
}

impl LogSink {
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<LogMessage>> {
        self.pending.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(super) fn push(&self, message: LogMessage) {
        let mut pending = self.lock();
        pending.push(message);
        self.unread.store(true, Ordering::Release);
        self.received.fetch_add(1, Ordering::AcqRel);
    }

    #[inline]
    pub(super) fn received(&self) -> u64 {
        self.received.load(Ordering::Acquire)
    }

    /// Whether messages are waiting to be drained.
    #[inline]
    pub(super) fn has_unread(&self) -> bool {
        self.unread.load(Ordering::Acquire)
    }

    /// The text of the most recent message received after `since` messages.
    pub(super) fn last_since(&self, since: u64) -> Option<String> {
        if self.received() <= since {
            return None;
        }
        self.lock().last().map(|m| m.message.clone())
    }

    #[inline]
    pub(super) fn drain_into(&self, out: &mut Vec<LogMessage>) {
        if !self.unread.load(Ordering::Acquire) {
            return;
        }
        let mut pending = self.lock();
        out.append(&mut pending);
        self.unread.store(false, Ordering::Release);
    }
}

/// Turns a printf format that has no arguments into its text (`%%` is `%`).
fn unescape_percent(format: &str) -> String {
    format.replace("%%", "%")
}

/// The logger handed to every instance. `env` is the instance's [`LogSink`].
unsafe extern "C" fn logger(
    env: *mut c_void,
    _instance_name: *const c_char,
    status: Fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    // A panic must not unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the `componentEnvironment` this crate passed to
        // fmi2Instantiate, a `LogSink` that outlives the component; the strings are
        // NUL-terminated or NULL per the FMI standard.
        let sink = unsafe { &*(env as *const LogSink) };
        let (category, message) = unsafe { (string_from(category), string_from(message)) };
        sink.push(LogMessage {
            status: Status::from_raw(status),
            category,
            message: unescape_percent(&message),
        });
    }));
}

/// The life-cycle state of an instance of either standard ([`Instance`],
/// [`Instance3`](super::Instance3)), as far as `Drop` needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum State {
    Instantiated,
    Initializing,
    Initialized,
    Terminated,
    /// A call returned `fmi2Error` (`fmi3Error`): only reset and freeing the instance
    /// are still allowed.
    Failed,
}

/// A live FMI 2.0 Co-Simulation instance, created by
/// [`Fmu::instantiate`](crate::Fmu::instantiate).
///
/// All methods are safe. Every returned `fmi2Status` is mapped in one place:
/// `fmi2OK` and `fmi2Warning` are `Ok` (a warning also lands in the log), anything
/// else is an [`Error::Fmi`] with the FMU's last log message. The instance owns its
/// callbacks and log sink and frees itself on drop (`fmi2Terminate` if initialized,
/// then `fmi2FreeInstance`; nothing at all after `fmi2Fatal`).
///
/// # Panics
///
/// The get/set methods panic if the value-reference and value slices differ in
/// length.
pub struct Instance {
    library: Arc<Library>,
    component: NonNull<c_void>,
    name: String,
    state: State,
    /// Scratch space for Boolean get/set, to avoid allocating per call.
    booleans: Vec<Fmi2Boolean>,
    /// The Model Exchange functions, for an instance created for Model Exchange.
    model_exchange: Option<MeFunctions>,
    // The FMU may keep pointers to these for its whole life, so they are boxed or
    // owned here and dropped only after fmi2FreeInstance.
    _callbacks: Box<fmi2CallbackFunctions>,
    sink: Box<LogSink>,
    _c_strings: [CString; 3],
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

impl Instance {
    /// `fmi2Instantiate` for Co-Simulation. `resource_uri` is the `file:` URI of the
    /// unpacked `resources` directory.
    pub(crate) fn instantiate(
        library: Arc<Library>,
        name: &str,
        guid: &str,
        resource_uri: &str,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        Instance::instantiate_as(
            library,
            InterfaceType::CoSimulation,
            name,
            guid,
            resource_uri,
            logging_on,
        )
    }

    /// `fmi2Instantiate` for `interface`. For Model Exchange the 10 Model Exchange
    /// functions are bound first; a missing one is [`Error::Instantiate`] naming it.
    pub(crate) fn instantiate_as(
        library: Arc<Library>,
        interface: InterfaceType,
        name: &str,
        guid: &str,
        resource_uri: &str,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        let failed = |message: String| Error::Instantiate {
            call: "fmi2Instantiate",
            instance: name.to_string(),
            message,
        };
        if library.is_fatal() {
            return Err(failed(
                "an earlier call to this FMU returned fmi2Fatal".into(),
            ));
        }
        let model_exchange = match interface {
            InterfaceType::CoSimulation => None,
            // SAFETY: the symbols are FMI 2.0 Model Exchange functions with the declared
            // signatures, valid while `library` (held by the instance) is loaded.
            InterfaceType::ModelExchange => Some(
                unsafe { MeFunctions::bind(&library.library) }.map_err(|symbol| {
                    failed(format!(
                        "the FMU declares Model Exchange, but its binary does not export `{symbol}`"
                    ))
                })?,
            ),
        };
        let c_name = CString::new(name).map_err(|_| failed("the name contains NUL".into()))?;
        let c_guid = CString::new(guid).map_err(|_| failed("the GUID contains NUL".into()))?;
        let c_uri =
            CString::new(resource_uri).map_err(|_| failed("the path contains NUL".into()))?;
        let sink = Box::new(LogSink::default());
        let callbacks = Box::new(fmi2CallbackFunctions {
            // The FMU calls it as variadic (see the module documentation).
            logger: Some(variadic_logger(logger)),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &*sink as *const LogSink as *mut c_void,
        });
        // SAFETY: all pointers are valid NUL-terminated strings or the boxed callback
        // struct, which live as long as the returned instance.
        let component = unsafe {
            (library.functions.instantiate)(
                c_name.as_ptr(),
                interface.raw(),
                c_guid.as_ptr(),
                c_uri.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        let Some(component) = NonNull::new(component) else {
            let message = sink.last_since(0).unwrap_or_else(|| {
                "it returned NULL without a log message; check that the GUID in \
                 modelDescription.xml matches the binary"
                    .to_string()
            });
            return Err(failed(message));
        };
        Ok(Instance {
            library,
            component,
            name: name.to_string(),
            state: State::Instantiated,
            booleans: Vec::new(),
            model_exchange,
            _callbacks: callbacks,
            sink,
            _c_strings: [c_name, c_guid, c_uri],
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether messages are waiting for [`drain_log`](Self::drain_log).
    #[inline]
    pub fn has_log(&self) -> bool {
        self.sink.unread.load(Ordering::Acquire)
    }

    /// Moves the log messages received so far into `out`.
    pub fn drain_log(&self, out: &mut Vec<LogMessage>) {
        self.sink.drain_into(out);
    }

    fn component(&self) -> Component {
        self.component.as_ptr()
    }

    /// Refuses every call after `fmi2Fatal` of this library.
    #[inline]
    fn guard(&self, call: &'static str) -> Result<(), Error> {
        if self.library.is_fatal() {
            Err(self.refused_after_fatal(call))
        } else {
            Ok(())
        }
    }

    /// The error of [`guard`](Self::guard), off the path of every call.
    #[cold]
    #[inline(never)]
    fn refused_after_fatal(&self, call: &'static str) -> Error {
        Error::Fmi {
            instance: self.name.clone(),
            call,
            status: Status::Fatal,
            time_ns: None,
            message: "not called: an earlier call returned fmi2Fatal".to_string(),
        }
    }

    /// The one place where an `fmi2Status` becomes a `Result`.
    ///
    /// `fmi2OK` is `Ok`. `fmi2Warning` is `Ok` too, and leaves a warning in the log
    /// (the FMU's own, or a note naming the call if it logged nothing). Everything else
    /// is an [`Error::Fmi`] carrying the FMU's last message from this call.
    #[inline]
    fn check(
        &mut self,
        call: &'static str,
        raw: Fmi2Status,
        logged_before: u64,
    ) -> Result<(), Error> {
        if raw == FMI2_OK {
            Ok(())
        } else {
            self.check_not_ok(call, raw, logged_before)
        }
    }

    /// [`check`](Self::check) for every status but `fmi2OK`.
    #[cold]
    #[inline(never)]
    fn check_not_ok(
        &mut self,
        call: &'static str,
        raw: Fmi2Status,
        logged_before: u64,
    ) -> Result<(), Error> {
        let status = Status::from_raw(raw);
        status_failure(
            &self.sink,
            &self.library.fatal,
            &mut self.state,
            &self.name,
            call,
            (raw, status),
            logged_before,
        )
    }

    /// Runs one FMI call and checks its status.
    #[inline]
    fn call(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&Functions, Component) -> Fmi2Status,
    ) -> Result<(), Error> {
        self.guard(call)?;
        let before = self.sink.received();
        let raw = f(&self.library.functions, self.component());
        self.check(call, raw, before)
    }

    /// `fmi2SetDebugLogging(on, all categories)`.
    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), Error> {
        let on = if on { FMI2_TRUE } else { FMI2_FALSE };
        // SAFETY: a live component; zero categories means "all".
        self.call("fmi2SetDebugLogging", |f, c| unsafe {
            (f.set_debug_logging)(c, on, 0, std::ptr::null())
        })
    }

    /// `fmi2SetupExperiment` without tolerance.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        let (defined, stop) = match stop {
            Some(stop) => (FMI2_TRUE, stop),
            None => (FMI2_FALSE, 0.0),
        };
        // SAFETY: a live component.
        self.call("fmi2SetupExperiment", |f, c| unsafe {
            (f.setup_experiment)(c, FMI2_FALSE, 0.0, start, defined, stop)
        })
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call("fmi2EnterInitializationMode", |f, c| unsafe {
            (f.enter_initialization_mode)(c)
        })?;
        self.state = State::Initializing;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call("fmi2ExitInitializationMode", |f, c| unsafe {
            (f.exit_initialization_mode)(c)
        })?;
        self.state = State::Initialized;
        Ok(())
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call("fmi2DoStep", |f, c| unsafe {
            (f.do_step)(c, time, step, FMI2_TRUE)
        })
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`, after a discarded step.
    pub fn last_successful_time(&mut self) -> Option<f64> {
        if self.guard("fmi2GetRealStatus").is_err() {
            return None;
        }
        let mut value = 0.0;
        // SAFETY: a live component and a valid out-pointer.
        let raw = unsafe {
            (self.library.functions.get_real_status)(
                self.component(),
                FMI2_LAST_SUCCESSFUL_TIME,
                &mut value,
            )
        };
        (Status::from_raw(raw) == Status::Ok).then_some(value)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`, after a discarded step: whether the
    /// FMU asks the master to end the simulation. `false` when the FMU cannot say.
    pub fn terminated_by_fmu(&mut self) -> bool {
        if self.guard("fmi2GetBooleanStatus").is_err() {
            return false;
        }
        let mut value = FMI2_FALSE;
        // SAFETY: a live component and a valid out-pointer.
        let raw = unsafe {
            (self.library.functions.get_boolean_status)(
                self.component(),
                FMI2_TERMINATED,
                &mut value,
            )
        };
        Status::from_raw(raw) == Status::Ok && value != FMI2_FALSE
    }

    /// `fmi2Terminate`, if the instance is initialized (after `fmi2Error`, or before
    /// initialization, there is nothing to terminate and nothing is called).
    pub fn terminate(&mut self) -> Result<(), Error> {
        if self.state != State::Initialized {
            return Ok(());
        }
        // SAFETY: a live component.
        let result = self.call("fmi2Terminate", |f, c| unsafe { (f.terminate)(c) });
        if result.is_ok() {
            self.state = State::Terminated;
        }
        result
    }

    /// `fmi2Reset`: back to the state right after `fmi2Instantiate`, with every start
    /// value of the model description. Allowed in every state, also after `fmi2Error`
    /// (not after `fmi2Fatal`).
    pub fn reset(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call("fmi2Reset", |f, c| unsafe { (f.reset)(c) })?;
        self.state = State::Instantiated;
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both buffers hold `vrs.len()` elements.
        self.call("fmi2GetReal", |f, c| unsafe {
            (f.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both buffers hold `vrs.len()` elements.
        self.call("fmi2GetInteger", |f, c| unsafe {
            (f.get_integer)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let mut scratch = std::mem::take(&mut self.booleans);
        scratch.clear();
        scratch.resize(vrs.len(), FMI2_FALSE);
        // SAFETY: both buffers hold `vrs.len()` elements.
        let result = self.call("fmi2GetBoolean", |f, c| unsafe {
            (f.get_boolean)(c, vrs.as_ptr(), vrs.len(), scratch.as_mut_ptr())
        });
        for (o, &b) in out.iter_mut().zip(&scratch) {
            *o = b != FMI2_FALSE;
        }
        self.booleans = scratch;
        result
    }

    /// `fmi2GetString`; the strings are copied before the next call can free them.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), Error> {
        assert_eq!(vrs.len(), out.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let mut pointers = vec![std::ptr::null::<c_char>(); vrs.len()];
        // SAFETY: both buffers hold `vrs.len()` elements.
        self.call("fmi2GetString", |f, c| unsafe {
            (f.get_string)(c, vrs.as_ptr(), vrs.len(), pointers.as_mut_ptr())
        })?;
        for (o, &p) in out.iter_mut().zip(&pointers) {
            // SAFETY: the FMU returned NUL-terminated strings (or NULL), valid until
            // its next call.
            *o = unsafe { string_from(p) };
        }
        Ok(())
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both buffers hold `vrs.len()` elements.
        self.call("fmi2SetReal", |f, c| unsafe {
            (f.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both buffers hold `vrs.len()` elements.
        self.call("fmi2SetInteger", |f, c| unsafe {
            (f.set_integer)(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let mut scratch = std::mem::take(&mut self.booleans);
        scratch.clear();
        scratch.extend(
            values
                .iter()
                .map(|&b| if b { FMI2_TRUE } else { FMI2_FALSE }),
        );
        // SAFETY: both buffers hold `vrs.len()` elements.
        let result = self.call("fmi2SetBoolean", |f, c| unsafe {
            (f.set_boolean)(c, vrs.as_ptr(), vrs.len(), scratch.as_ptr())
        });
        self.booleans = scratch;
        result
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let owned = values
            .iter()
            .map(|v| CString::new(v.as_str()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| Error::Fmi {
                instance: self.name.clone(),
                call: "fmi2SetString",
                status: Status::Error,
                time_ns: None,
                message: "not called: the string contains NUL".to_string(),
            })?;
        let pointers: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: both buffers hold `vrs.len()` elements; the strings outlive the call.
        self.call("fmi2SetString", |f, c| unsafe {
            (f.set_string)(c, vrs.as_ptr(), vrs.len(), pointers.as_ptr())
        })
    }
}

/// FMU states, directional derivatives and Model Exchange.
impl Instance {
    /// Runs one Model Exchange call and checks its status; refused without calling
    /// anything if the instance was created for Co-Simulation.
    fn call_me(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&MeFunctions, Component) -> Fmi2Status,
    ) -> Result<(), Error> {
        self.guard(call)?;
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
        let raw = f(&functions, self.component());
        self.check(call, raw, before)
    }

    /// `fmi2FreeFMUstate`, ignoring its status (the state is gone either way).
    fn free_state(&mut self, mut state: FmuState) {
        if state.is_null() || self.library.is_fatal() {
            return;
        }
        // SAFETY: `state` came from this instance's fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate and is freed once, here.
        let _ = self.call("fmi2FreeFMUstate", |f, c| unsafe {
            (f.free_fmu_state)(c, &mut state)
        });
    }

    /// The instance's complete state as bytes: `fmi2GetFMUstate`,
    /// `fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`, then `fmi2FreeFMUstate`.
    /// The bytes are the FMU's own format; only an instance of the same FMU can read
    /// them ([`restore_serialized_state`](Self::restore_serialized_state)).
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, Error> {
        let mut state: FmuState = std::ptr::null_mut();
        // SAFETY: a live component and a valid out-pointer (NULL asks for a new state).
        self.call("fmi2GetFMUstate", |f, c| unsafe {
            (f.get_fmu_state)(c, &mut state)
        })?;
        let result = self.serialize_handle(state);
        self.free_state(state);
        result
    }

    fn serialize_handle(&mut self, state: FmuState) -> Result<Vec<u8>, Error> {
        let mut size = 0usize;
        // SAFETY: `state` is this instance's; `size` is a valid out-pointer.
        self.call("fmi2SerializedFMUstateSize", |f, c| unsafe {
            (f.serialized_fmu_state_size)(c, state, &mut size)
        })?;
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds exactly `size` bytes.
        self.call("fmi2SerializeFMUstate", |f, c| unsafe {
            (f.serialize_fmu_state)(c, state, bytes.as_mut_ptr().cast(), size)
        })?;
        Ok(bytes)
    }

    /// Restores bytes from [`serialize_state`](Self::serialize_state):
    /// `fmi2DeSerializeFMUstate`, `fmi2SetFMUstate`, then `fmi2FreeFMUstate`. Bytes the
    /// FMU refuses (another FMU's, corrupted) give its `fmi2Error` and message.
    pub fn restore_serialized_state(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let mut state: FmuState = std::ptr::null_mut();
        // SAFETY: the buffer holds `bytes.len()` bytes; `state` is a valid out-pointer.
        self.call("fmi2DeSerializeFMUstate", |f, c| unsafe {
            (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut state)
        })?;
        // SAFETY: `state` was just created by this instance.
        let result = self.call("fmi2SetFMUstate", |f, c| unsafe {
            (f.set_fmu_state)(c, state)
        });
        self.free_state(state);
        result
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J dv_known`, with `J` the partial
    /// derivatives of the `unknowns` with respect to the `knowns` (value references).
    ///
    /// # Panics
    /// If `dv_known` and `knowns`, or `dv_unknown` and `unknowns`, differ in length.
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), Error> {
        assert_eq!(knowns.len(), dv_known.len());
        assert_eq!(unknowns.len(), dv_unknown.len());
        // SAFETY: each buffer holds as many elements as its length argument says.
        self.call("fmi2GetDirectionalDerivative", |f, c| unsafe {
            (f.get_directional_derivative)(
                c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        })
    }

    /// Whether the instance was created for Model Exchange.
    pub fn is_model_exchange(&self) -> bool {
        self.model_exchange.is_some()
    }

    /// `fmi2EnterEventMode` (Model Exchange).
    pub fn enter_event_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call_me("fmi2EnterEventMode", |f, c| unsafe {
            (f.enter_event_mode)(c)
        })
    }

    /// `fmi2NewDiscreteStates` (Model Exchange).
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, Error> {
        let mut info = fmi2EventInfo::default();
        // SAFETY: a live component and a valid out-pointer.
        self.call_me("fmi2NewDiscreteStates", |f, c| unsafe {
            (f.new_discrete_states)(c, &mut info)
        })?;
        Ok(EventInfo {
            new_discrete_states_needed: info.new_discrete_states_needed != FMI2_FALSE,
            terminate_simulation: info.terminate_simulation != FMI2_FALSE,
            nominals_of_continuous_states_changed: info.nominals_of_continuous_states_changed
                != FMI2_FALSE,
            values_of_continuous_states_changed: info.values_of_continuous_states_changed
                != FMI2_FALSE,
            next_event_time: (info.next_event_time_defined != FMI2_FALSE)
                .then_some(info.next_event_time),
        })
    }

    /// `fmi2EnterContinuousTimeMode` (Model Exchange).
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call_me("fmi2EnterContinuousTimeMode", |f, c| unsafe {
            (f.enter_continuous_time_mode)(c)
        })
    }

    /// `fmi2CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`
    /// (Model Exchange): returns `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Error> {
        let (mut event, mut terminate) = (FMI2_FALSE, FMI2_FALSE);
        // SAFETY: a live component and valid out-pointers.
        self.call_me("fmi2CompletedIntegratorStep", |f, c| unsafe {
            (f.completed_integrator_step)(c, FMI2_TRUE, &mut event, &mut terminate)
        })?;
        Ok((event != FMI2_FALSE, terminate != FMI2_FALSE))
    }

    /// `fmi2SetTime` (Model Exchange).
    pub fn set_time(&mut self, time: f64) -> Result<(), Error> {
        // SAFETY: a live component.
        self.call_me("fmi2SetTime", |f, c| unsafe { (f.set_time)(c, time) })
    }

    /// `fmi2SetContinuousStates` (Model Exchange); `x.len()` is `nx`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `x.len()` elements.
        self.call_me("fmi2SetContinuousStates", |f, c| unsafe {
            (f.set_continuous_states)(c, x.as_ptr(), x.len())
        })
    }

    /// `fmi2GetContinuousStates` (Model Exchange); `out.len()` is `nx`.
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `out.len()` elements.
        self.call_me("fmi2GetContinuousStates", |f, c| unsafe {
            (f.get_continuous_states)(c, out.as_mut_ptr(), out.len())
        })
    }

    /// `fmi2GetDerivatives` (Model Exchange); `out.len()` is `nx`.
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `out.len()` elements.
        self.call_me("fmi2GetDerivatives", |f, c| unsafe {
            (f.get_derivatives)(c, out.as_mut_ptr(), out.len())
        })
    }

    /// `fmi2GetNominalsOfContinuousStates` (Model Exchange); `out.len()` is `nx`.
    pub fn get_nominals_of_continuous_states(&mut self, out: &mut [f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `out.len()` elements.
        self.call_me("fmi2GetNominalsOfContinuousStates", |f, c| unsafe {
            (f.get_nominals_of_continuous_states)(c, out.as_mut_ptr(), out.len())
        })
    }

    /// `fmi2GetEventIndicators` (Model Exchange); `out.len()` is `ni`.
    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> Result<(), Error> {
        // SAFETY: the buffer holds `out.len()` elements.
        self.call_me("fmi2GetEventIndicators", |f, c| unsafe {
            (f.get_event_indicators)(c, out.as_mut_ptr(), out.len())
        })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.library.is_fatal() {
            // fmi2Fatal: "it is not possible to call any other function".
            return;
        }
        let functions = &self.library.functions;
        // SAFETY: a live component, freed exactly once, here.
        unsafe {
            // fmi2Terminate is allowed once initialized (not in initialization mode).
            if self.state == State::Initialized {
                (functions.terminate)(self.component());
            }
            (functions.free_instance)(self.component());
        }
    }
}

/// What a status other than OK (`raw`, read as `status`) means, for an instance of
/// either standard: `Ok` for a Warning (with a note in the log when the FMU logged
/// nothing with it), else the error, with the FMU's last message of the call. An Error
/// marks the instance failed, a Fatal the whole library unusable.
pub(super) fn status_failure(
    sink: &LogSink,
    fatal: &AtomicBool,
    state: &mut State,
    instance: &str,
    call: &'static str,
    (raw, status): (i32, Status),
    logged_before: u64,
) -> Result<(), Error> {
    match status {
        Status::Ok => Ok(()),
        Status::Warning => {
            if sink.received() == logged_before {
                sink.push(LogMessage {
                    status,
                    category: "cosim".to_string(),
                    message: format!("{call} returned {}", status.named_for(call)),
                });
            }
            Ok(())
        }
        _ => {
            match status {
                Status::Fatal => fatal.store(true, Ordering::SeqCst),
                Status::Error => *state = State::Failed,
                _ => {}
            }
            let mut message = sink
                .last_since(logged_before)
                .unwrap_or_else(|| "the FMU logged no message".to_string());
            if raw != status.raw() {
                message = format!("unknown status code {raw}; {message}");
            }
            Err(Error::Fmi {
                instance: instance.to_string(),
                call,
                status,
                time_ns: None,
                message,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_escapes_become_text() {
        assert_eq!(unescape_percent("100%% done"), "100% done");
        assert_eq!(unescape_percent("plain"), "plain");
    }

    #[test]
    fn logger_ignores_a_null_environment() {
        // SAFETY: NULL environment and NULL strings are accepted.
        unsafe {
            logger(
                std::ptr::null_mut(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        let sink = LogSink::default();
        let msg = CString::new("hello %%").unwrap();
        // SAFETY: `sink` outlives the call; strings are valid.
        unsafe {
            logger(
                &sink as *const LogSink as *mut c_void,
                std::ptr::null(),
                1,
                std::ptr::null(),
                msg.as_ptr(),
            )
        };
        let mut out = Vec::new();
        sink.drain_into(&mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].message, "hello %");
        assert_eq!(out[0].status, Status::Warning);
    }
}
