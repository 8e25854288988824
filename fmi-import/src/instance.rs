//! [`Instance`]: one live instance of an FMU of either standard, for Co-Simulation or
//! Model Exchange, with safe methods.
//!
//! Written once over [`Standard`]: the guard that refuses every call after a Fatal
//! status, the one place a status becomes a `Result` ([`Instance::check`]), the
//! life-cycle state that `Drop` needs, terminate, reset and free, FMU state save and
//! restore, typed and by-kind get and set, and the Model Exchange calls.

use std::any::Any;
use std::ffi::{CString, c_char, c_void};
use std::ptr::NonNull;
use std::sync::Arc;

use crate::error::Error;
use crate::library::Library;
use crate::log::LogSink;
use crate::standard::{
    Buffer, EventInfo, Handle, InstantiateArgs, NOT_BOUND, Names, Seeds, Standard, StateHandle,
    StepFlags, Uniform, UniformMe,
};
use crate::{Interface, LogMessage, Status, Value, ValueKind};

/// The life-cycle state of an instance, as far as `Drop` needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Instantiated,
    Initializing,
    Initialized,
    Terminated,
    /// A call returned Error: only reset and freeing the instance are still allowed.
    Failed,
}

/// How a step ended, when it did not fail.
#[derive(Debug, Clone, PartialEq)]
pub enum StepResult {
    /// The step was completed.
    Completed,
    /// The FMU asks to end the simulation (FMI 2.0: `fmi2Discard` with
    /// `fmi2Terminated`; FMI 3.0: `terminateSimulation`), having got to
    /// `last_successful_time` (`None` when it cannot say).
    Ended {
        /// How it said so, for messages: `fmi2Discard with fmi2Terminated` or
        /// `fmi3DoStep with terminateSimulation`.
        signal: &'static str,
        /// How far it got, seconds.
        last_successful_time: Option<f64>,
        /// What it said (its last message, or the status).
        message: String,
    },
}

/// The experiment an instance is set up for: FMI 2.0 takes it in
/// `fmi2SetupExperiment`, FMI 3.0 when entering initialization mode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Experiment {
    /// The start time, seconds.
    pub start: f64,
    /// The stop time, if there is one.
    pub stop: Option<f64>,
    /// The tolerance, if the importer sets one.
    pub tolerance: Option<f64>,
}

/// Scratch space for conversions and pointers, reused from call to call.
#[derive(Default)]
struct Scratch {
    strings: Vec<*const c_char>,
    binaries: Vec<*const u8>,
    sizes: Vec<usize>,
}

/// A live instance of an FMI 2.0 or FMI 3.0 FMU, created by
/// [`Fmu::instantiate`](crate::Fmu::instantiate).
///
/// All methods are safe. Every returned status is mapped in one place: OK and Warning
/// are `Ok` (a warning also lands in the log), anything else is an [`Error::Fmi`]
/// with the FMU's last log message. The instance owns its callbacks and log sink and
/// frees itself on drop (terminate if initialized, then free; nothing at all after a
/// Fatal status of any instance of its library).
///
/// The typed getters and setters take the FMI 3.0 type names (`get_float64` is
/// `fmi2GetReal` for FMI 2.0, `get_int32` `fmi2GetInteger`); FMI 2.0 has no other
/// number types and no arrays, and asking for them is an error without a call.
///
/// # Panics
///
/// For FMI 2.0 the get/set methods panic if the value-reference and value slices
/// differ in length (FMI 3.0 takes every element of arrays: as many values as the
/// variables have elements).
pub struct Instance {
    library: Arc<Library>,
    handle: NonNull<c_void>,
    name: String,
    interface: Interface,
    /// The standard's call names (cached: they are needed on every call).
    names: &'static Names,
    state: State,
    experiment: Experiment,
    scratch: Scratch,
    // The FMU may keep pointers to these for its whole life, so they are boxed or
    // owned here and dropped only after the instance is freed.
    sink: Box<LogSink>,
    _keep_alive: Option<Box<dyn Any>>,
    _c_strings: [CString; 3],
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("interface", &self.interface)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

/// Defines the typed getter and setter of each number type.
macro_rules! numeric_accessors {
    ($($get:ident, $set:ident, $t:ty, $kind:ident;)*) => {
        $(
            #[doc = concat!("Gets `vrs` into `out` (`", stringify!($kind), "`; all elements).")]
            #[inline]
            pub fn $get(&mut self, vrs: &[u32], out: &mut [$t]) -> Result<(), Error> {
                if vrs.is_empty() {
                    return Ok(());
                }
                self.get_numeric(ValueKind::$kind, vrs, out.as_mut_ptr().cast(), out.len())
            }

            #[doc = concat!("Sets `vrs` from `values` (`", stringify!($kind), "`; all elements).")]
            #[inline]
            pub fn $set(&mut self, vrs: &[u32], values: &[$t]) -> Result<(), Error> {
                if vrs.is_empty() {
                    return Ok(());
                }
                self.set_numeric(ValueKind::$kind, vrs, values.as_ptr().cast(), values.len())
            }
        )*
    };
}

impl Instance {
    /// Instantiates for `interface`, binding that interface's functions first (a
    /// missing one is [`Error::Instantiate`] naming it). `resources` is the location
    /// of the unpacked `resources` directory in the standard's form.
    pub(crate) fn instantiate(
        library: Arc<Library>,
        interface: Interface,
        [name, token, resources]: [&str; 3],
        logging_on: bool,
    ) -> Result<Instance, Error> {
        let standard = library.standard();
        let names = standard.names();
        let (call, no_message) = names.instantiate(interface);
        let failed = |message: String| Error::Instantiate {
            call,
            instance: name.to_string(),
            message,
        };
        if library.is_fatal() {
            return Err(failed(format!(
                "an earlier call to this FMU returned {}",
                names.fatal
            )));
        }
        library.bind(interface).map_err(|symbol| {
            failed(format!(
                "the FMU declares {}, but its binary does not export `{symbol}`",
                interface.name()
            ))
        })?;
        let c_name = CString::new(name).map_err(|_| failed("the name contains NUL".into()))?;
        let c_token =
            CString::new(token).map_err(|_| failed(format!("the {} contains NUL", names.token)))?;
        let c_resources =
            CString::new(resources).map_err(|_| failed("the path contains NUL".into()))?;
        let sink = Box::new(LogSink::default());
        let args = InstantiateArgs {
            name: &c_name,
            token: &c_token,
            resources: &c_resources,
            logging_on,
            environment: &*sink as *const LogSink as *mut c_void,
        };
        // SAFETY: the strings and the sink live as long as the returned instance.
        let instantiated = unsafe { standard.instantiate(interface, &args) };
        let Some(handle) = NonNull::new(instantiated.handle) else {
            let message = sink.last_since(0).unwrap_or_else(|| no_message.to_string());
            return Err(failed(message));
        };
        Ok(Instance {
            library,
            handle,
            name: name.to_string(),
            interface,
            names,
            state: State::Instantiated,
            experiment: Experiment::default(),
            scratch: Scratch::default(),
            sink,
            _keep_alive: instantiated.keep_alive,
            _c_strings: [c_name, c_token, c_resources],
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The interface it was created for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Whether it was created for Model Exchange.
    pub fn is_model_exchange(&self) -> bool {
        self.interface == Interface::ModelExchange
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

    #[inline]
    fn standard(&self) -> &dyn Standard {
        self.library.standard()
    }

    #[inline]
    fn names(&self) -> &'static Names {
        self.names
    }

    #[inline]
    fn handle(&self) -> Handle {
        self.handle.as_ptr()
    }

    /// An error for a call that was not made.
    #[cold]
    #[inline(never)]
    fn refused(&self, call: &'static str, status: Status, message: String) -> Error {
        Error::Fmi {
            instance: self.name.clone(),
            call,
            status,
            time_ns: None,
            message: format!("not called: {message}"),
        }
    }

    /// Refuses every call after a Fatal status of this library.
    #[inline]
    fn guard(&self, call: &'static str) -> Result<(), Error> {
        if self.library.is_fatal() {
            Err(self.refused(
                call,
                Status::Fatal,
                format!("an earlier call returned {}", self.names().fatal),
            ))
        } else {
            Ok(())
        }
    }

    /// The one place where a returned status becomes a `Result`.
    ///
    /// OK is `Ok`. Warning is `Ok` too, and leaves a warning in the log (the FMU's own,
    /// or a note naming the call if it logged nothing). Everything else is an
    /// [`Error::Fmi`] carrying the FMU's last message from this call; an Error marks
    /// the instance failed, a Fatal the whole library unusable.
    #[inline]
    fn check(&mut self, call: &'static str, raw: i32, logged_before: u64) -> Result<(), Error> {
        if raw == 0 {
            Ok(())
        } else {
            self.check_not_ok(call, raw, logged_before)
        }
    }

    /// [`check`](Self::check) for every status but OK.
    #[cold]
    #[inline(never)]
    fn check_not_ok(
        &mut self,
        call: &'static str,
        raw: i32,
        logged_before: u64,
    ) -> Result<(), Error> {
        let status = self.standard().status(raw);
        match status {
            Status::Ok => Ok(()),
            Status::Warning => {
                if self.sink.received() == logged_before {
                    self.sink.push(LogMessage {
                        status,
                        category: "cosim".to_string(),
                        message: format!("{call} returned {}", status.named_for(call)),
                    });
                }
                Ok(())
            }
            _ => {
                match status {
                    Status::Fatal => self.library.set_fatal(),
                    Status::Error => self.state = State::Failed,
                    _ => {}
                }
                let mut message = self
                    .sink
                    .last_since(logged_before)
                    .unwrap_or_else(|| "the FMU logged no message".to_string());
                if raw != status.raw() {
                    message = format!("unknown status code {raw}; {message}");
                }
                Err(Error::Fmi {
                    instance: self.name.clone(),
                    call,
                    status,
                    time_ns: None,
                    message,
                })
            }
        }
    }

    /// Runs one FMI call and checks its status.
    #[inline]
    fn call(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&dyn Standard, Handle) -> i32,
    ) -> Result<(), Error> {
        self.guard(call)?;
        let before = self.sink.received();
        let raw = f(self.library.standard(), self.handle());
        self.check(call, raw, before)
    }

    /// [`call`](Self::call) for a function of one interface: refused without calling
    /// anything if the instance was created for the other.
    #[inline]
    fn call_for(
        &mut self,
        interface: Interface,
        call: &'static str,
        f: impl FnOnce(&dyn Standard, Handle) -> i32,
    ) -> Result<(), Error> {
        if self.interface != interface {
            return Err(self.refused_for_interface(call));
        }
        self.call(call, f)
    }

    /// The error for a call of the interface this instance was not created for.
    #[cold]
    #[inline(never)]
    fn refused_for_interface(&self, call: &'static str) -> Error {
        self.refused(
            call,
            Status::Error,
            format!("the instance was created for {}", self.interface.name()),
        )
    }

    /// [`call`](Self::call) of a function of [`Uniform`].
    #[inline]
    fn call_uniform(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&Uniform, Handle) -> i32,
    ) -> Result<(), Error> {
        let uniform = *self.library.uniform();
        self.call(call, |_, c| f(&uniform, c))
    }

    /// [`call_for`](Self::call_for) Model Exchange.
    #[inline]
    fn call_me(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&dyn Standard, Handle) -> i32,
    ) -> Result<(), Error> {
        self.call_for(Interface::ModelExchange, call, f)
    }

    /// [`call_me`](Self::call_me) of a function of [`UniformMe`].
    #[inline]
    fn call_uniform_me(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&UniformMe, Handle) -> i32,
    ) -> Result<(), Error> {
        let uniform = self.library.uniform_me().copied();
        self.call_me(call, |_, c| match &uniform {
            Some(me) => f(me, c),
            None => NOT_BOUND,
        })
    }
}

/// The life cycle.
impl Instance {
    /// `fmi2SetDebugLogging` / `fmi3SetDebugLogging` (on or off, all categories).
    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), Error> {
        let call = self.names().set_debug_logging;
        // SAFETY: a live instance.
        self.call(call, |s, c| unsafe { s.set_debug_logging(c, on) })
    }

    /// Sets up the experiment: FMI 2.0 `fmi2SetupExperiment` now; FMI 3.0 keeps it for
    /// [`enter_initialization_mode`](Self::enter_initialization_mode). Start values
    /// are set after this and before that.
    pub fn set_up_experiment(&mut self, experiment: Experiment) -> Result<(), Error> {
        self.experiment = experiment;
        let call = self.names().setup_experiment;
        self.guard(call)?;
        let before = self.sink.received();
        // SAFETY: a live instance. FMI 3.0 has no such call (`None`): nothing to do.
        match unsafe { self.standard().setup_experiment(self.handle(), &experiment) } {
            Some(raw) => self.check(call, raw, before),
            None => Ok(()),
        }
    }

    /// `fmi2EnterInitializationMode`, or `fmi3EnterInitializationMode` with the
    /// experiment of [`set_up_experiment`](Self::set_up_experiment) (start 0 and no
    /// stop time or tolerance if it was not called).
    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        let call = self.names().enter_initialization_mode;
        let experiment = self.experiment;
        // SAFETY: a live instance.
        self.call(call, |s, c| unsafe {
            s.enter_initialization_mode(c, &experiment)
        })?;
        self.state = State::Initializing;
        Ok(())
    }

    /// `fmi2ExitInitializationMode` / `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        let call = self.names().exit_initialization_mode;
        // SAFETY: a live instance.
        self.call_uniform(call, |u, c| unsafe { (u.exit_initialization_mode)(c) })?;
        self.state = State::Initialized;
        Ok(())
    }

    /// One Co-Simulation step from `time` by `step`
    /// (`noSetFMUStatePriorToCurrentPoint = true`). A step after which the FMU asks to
    /// end the run is [`StepResult::Ended`]; any other discarded step, error or fatal
    /// is the error (a discarded step's message names the last successful time).
    #[inline(always)]
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<StepResult, Error> {
        // `call_for` written out: the count of messages before the call serves both
        // the status check and the message of a step that ends the run.
        let call = self.names().do_step;
        if self.interface != Interface::CoSimulation {
            return Err(self.refused_for_interface(call));
        }
        self.guard(call)?;
        let before = self.sink.received();
        let mut flags = StepFlags::default();
        // SAFETY: a live instance.
        let raw = unsafe {
            self.library
                .standard()
                .do_step(self.handle(), time, step, &mut flags)
        };
        if raw == 0 && !flags.terminate {
            // Every step but the last: nothing to look at.
            return Ok(StepResult::Completed);
        }
        let result = self.check(call, raw, before);
        self.step_outcome(result, before, flags)
    }

    /// What a step that did not simply complete means, off the per-step path.
    #[cold]
    #[inline(never)]
    fn step_outcome(
        &mut self,
        result: Result<(), Error>,
        before: u64,
        mut flags: StepFlags,
    ) -> Result<StepResult, Error> {
        let names = self.names();
        match result {
            Err(Error::Fmi {
                status: Status::Discard,
                instance,
                call,
                time_ns,
                mut message,
            }) => {
                if !self.library.is_fatal() {
                    // SAFETY: a live instance, after a discarded step.
                    unsafe { self.standard().after_discard(self.handle(), &mut flags) };
                }
                if !flags.terminate {
                    if let Some(last) = flags.last_successful_time {
                        message.push_str(&format!(" (last successful time {last} s)"));
                    }
                    return Err(Error::Fmi {
                        instance,
                        call,
                        status: Status::Discard,
                        time_ns,
                        message,
                    });
                }
            }
            Err(e) => return Err(e),
            Ok(()) => {}
        }
        Ok(StepResult::Ended {
            signal: names.step_ended,
            last_successful_time: flags.last_successful_time,
            message: self
                .sink
                .last_since(before)
                .unwrap_or_else(|| names.step_ended_silently.to_string()),
        })
    }

    /// `fmi2Terminate` / `fmi3Terminate`, if the instance is initialized (after an
    /// Error, or before initialization, there is nothing to terminate and nothing is
    /// called).
    pub fn terminate(&mut self) -> Result<(), Error> {
        if self.state != State::Initialized {
            return Ok(());
        }
        let call = self.names().terminate;
        // SAFETY: a live instance.
        let result = self.call_uniform(call, |u, c| unsafe { (u.terminate)(c) });
        if result.is_ok() {
            self.state = State::Terminated;
        }
        result
    }

    /// `fmi2Reset` / `fmi3Reset`: back to the state right after instantiation, with
    /// every start value of the model description. Allowed in every state, also after
    /// an Error (not after a Fatal).
    pub fn reset(&mut self) -> Result<(), Error> {
        let call = self.names().reset;
        // SAFETY: a live instance.
        self.call_uniform(call, |u, c| unsafe { (u.reset)(c) })?;
        self.state = State::Instantiated;
        Ok(())
    }
}

/// Values.
impl Instance {
    /// [`call`](Self::call) of a function a standard may not have (a type FMI 2.0
    /// lacks): `f` gives `None` for those, which is an error naming `kind`.
    #[inline]
    fn call_typed(
        &mut self,
        call: &'static str,
        kind: ValueKind,
        f: impl FnOnce(&dyn Standard, Handle) -> Option<i32>,
    ) -> Result<(), Error> {
        self.guard(call)?;
        let before = self.sink.received();
        match f(self.library.standard(), self.handle()) {
            Some(raw) => self.check(call, raw, before),
            None => Err(self.no_such_type(kind)),
        }
    }

    /// Gets `n` values of the number `kind` into `out`, a buffer of its C type.
    #[inline]
    fn get_numeric(
        &mut self,
        kind: ValueKind,
        vrs: &[u32],
        out: *mut c_void,
        n: usize,
    ) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: `out` holds `n` values of the C type of `kind` (the typed methods
        // pass their slices).
        let buffer = Buffer {
            vrs,
            values: out,
            n,
        };
        self.call_typed(self.names().values(kind).0, kind, |s, c| unsafe {
            s.get_values(c, kind, buffer)
        })
    }

    /// Sets `n` values of the number `kind` from `values`, a buffer of its C type.
    #[inline]
    fn set_numeric(
        &mut self,
        kind: ValueKind,
        vrs: &[u32],
        values: *const c_void,
        n: usize,
    ) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: as for `get_numeric`.
        let buffer = Buffer { vrs, values, n };
        self.call_typed(self.names().values(kind).1, kind, |s, c| unsafe {
            s.set_values(c, kind, buffer)
        })
    }

    /// The error for a type the standard does not have.
    #[cold]
    fn no_such_type(&self, kind: ValueKind) -> Error {
        let names = self.names();
        self.refused(
            names.get_set,
            Status::Error,
            format!("{} has no {kind:?} values", names.standard),
        )
    }

    numeric_accessors! {
        get_float32, set_float32, f32, Float32;
        get_int8, set_int8, i8, Int8;
        get_uint8, set_uint8, u8, UInt8;
        get_int16, set_int16, i16, Int16;
        get_uint16, set_uint16, u16, UInt16;
        get_int32, set_int32, i32, Int32;
        get_uint32, set_uint32, u32, UInt32;
        get_int64, set_int64, i64, Int64;
        get_uint64, set_uint64, u64, UInt64;
    }

    /// Gets Float64 values (FMI 2.0: Real; all elements).
    #[inline]
    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: a live instance; the buffers hold the counts passed.
        self.call(self.names.get_float64, |s, c| unsafe {
            s.get_float64(c, vrs, out)
        })
    }

    /// Sets Float64 values (FMI 2.0: Real; all elements).
    #[inline]
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: a live instance; the buffers hold the counts passed.
        self.call(self.names.set_float64, |s, c| unsafe {
            s.set_float64(c, vrs, values)
        })
    }

    /// Gets Booleans (all elements).
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.get_numeric(ValueKind::Boolean, vrs, out.as_mut_ptr().cast(), out.len())
    }

    /// Sets Booleans (all elements).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.set_numeric(
            ValueKind::Boolean,
            vrs,
            values.as_ptr().cast(),
            values.len(),
        )
    }

    /// Gets strings (all elements), copying each before the next call can free it.
    #[inline]
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.read_strings(vrs, out)
    }

    fn read_strings(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), Error> {
        let mut pointers = std::mem::take(&mut self.scratch.strings);
        pointers.clear();
        pointers.resize(out.len(), std::ptr::null());
        // SAFETY: a live instance; the buffers hold the counts passed.
        let result = self.get_numeric(
            ValueKind::String,
            vrs,
            pointers.as_mut_ptr().cast(),
            pointers.len(),
        );
        if result.is_ok() {
            for (o, &p) in out.iter_mut().zip(&pointers) {
                o.clear();
                // SAFETY: NUL-terminated strings (or NULL) valid until the next call.
                o.push_str(&unsafe { crate::standard::string_from(p) });
            }
        }
        self.scratch.strings = pointers;
        result
    }

    /// Sets strings (all elements). A string with a NUL is refused without a call.
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let call = self.names().set_string;
        let owned = values
            .iter()
            .map(|v| CString::new(v.as_str()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.refused(call, Status::Error, "the string contains NUL".into()))?;
        let pointers: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: a live instance; the strings outlive the call.
        self.set_numeric(
            ValueKind::String,
            vrs,
            pointers.as_ptr().cast(),
            pointers.len(),
        )
    }

    /// Gets binaries (FMI 3.0; all elements), copying the bytes.
    pub fn get_binary(&mut self, vrs: &[u32], out: &mut [Vec<u8>]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let call = self.names().values(ValueKind::Binary).0;
        let (mut sizes, mut values) = (
            std::mem::take(&mut self.scratch.sizes),
            std::mem::take(&mut self.scratch.binaries),
        );
        sizes.clear();
        sizes.resize(out.len(), 0);
        values.clear();
        values.resize(out.len(), std::ptr::null());
        // SAFETY: a live instance; the buffers hold the counts passed.
        let result = self.call_typed(call, ValueKind::Binary, |s, c| unsafe {
            s.get_binary(c, vrs, &mut sizes, &mut values)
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
        self.scratch.sizes = sizes;
        self.scratch.binaries = values;
        result
    }

    /// Sets binaries (FMI 3.0; all elements).
    pub fn set_binary(&mut self, vrs: &[u32], values: &[Vec<u8>]) -> Result<(), Error> {
        if vrs.is_empty() {
            return Ok(());
        }
        let call = self.names().values(ValueKind::Binary).1;
        let sizes: Vec<usize> = values.iter().map(Vec::len).collect();
        let pointers: Vec<*const u8> = values.iter().map(|v| v.as_ptr()).collect();
        // SAFETY: a live instance; the bytes outlive the call.
        self.call_typed(call, ValueKind::Binary, |s, c| unsafe {
            s.set_binary(c, vrs, &sizes, &pointers)
        })
    }
}

/// The elements of `value` (an array's, or the scalar itself) as a mutable slice of
/// values.
fn elements_mut(value: &mut Value) -> &mut [Value] {
    match value {
        Value::Array(items) => items,
        scalar => std::slice::from_mut(scalar),
    }
}

fn elements(value: &Value) -> &[Value] {
    match value {
        Value::Array(items) => items,
        scalar => std::slice::from_ref(scalar),
    }
}

/// A `match` on the kind `$kind`: each number kind (Boolean and Clock too) is
/// `$call!($args, Value variant, C type, getter, setter)`; `$rest` are the other arms.
macro_rules! by_kind {
    ($kind:expr, $call:ident!($($args:expr),*), $($rest:tt)*) => {
        match $kind {
            ValueKind::Float64 => $call!($($args),*, Real, f64, get_float64, set_float64),
            ValueKind::Float32 => $call!($($args),*, Float32, f32, get_float32, set_float32),
            ValueKind::Int8 => $call!($($args),*, Int8, i8, get_int8, set_int8),
            ValueKind::UInt8 => $call!($($args),*, UInt8, u8, get_uint8, set_uint8),
            ValueKind::Int16 => $call!($($args),*, Int16, i16, get_int16, set_int16),
            ValueKind::UInt16 => $call!($($args),*, UInt16, u16, get_uint16, set_uint16),
            ValueKind::Int32 => $call!($($args),*, Integer, i32, get_int32, set_int32),
            ValueKind::UInt32 => $call!($($args),*, UInt32, u32, get_uint32, set_uint32),
            ValueKind::Int64 => $call!($($args),*, Int64, i64, get_int64, set_int64),
            ValueKind::UInt64 => $call!($($args),*, UInt64, u64, get_uint64, set_uint64),
            ValueKind::Boolean | ValueKind::Clock => {
                $call!($($args),*, Boolean, bool, get_boolean, set_boolean)
            }
            $($rest)*
        }
    };
}

/// Reads the elements of a kind that owns its data (String, Binary) into `items`:
/// each buffer is taken out (`take`), read into by `read`, and put back (`wrap`), so
/// that its allocation is reused.
fn read_owned<T>(
    items: &mut [Value],
    take: impl Fn(&mut Value) -> T,
    wrap: impl Fn(T) -> Value,
    read: impl FnOnce(&mut [T]) -> Result<(), Error>,
) -> Result<(), Error> {
    let mut buffers: Vec<T> = items.iter_mut().map(take).collect();
    let result = read(&mut buffers);
    for (item, b) in items.iter_mut().zip(buffers) {
        *item = wrap(b);
    }
    result
}

/// Calls `f` with a buffer of `n` values: on the stack for scalars and small arrays, on
/// the heap for the others.
fn with_buffer<T: Default + Copy, R>(n: usize, f: impl FnOnce(&mut [T]) -> R) -> R {
    let mut small = [T::default(); 16];
    if n <= small.len() {
        f(&mut small[..n])
    } else {
        f(&mut vec![T::default(); n])
    }
}

/// Reads all elements of one variable of a number kind into `value`.
macro_rules! get_numeric {
    ($instance:expr, $vr:expr, $value:expr, $variant:ident, $t:ty, $get:ident, $set:ident) => {{
        let items = elements_mut($value);
        with_buffer::<$t, _>(items.len(), |buffer| {
            $instance.$get(&[$vr], buffer)?;
            for (item, &v) in items.iter_mut().zip(buffer.iter()) {
                *item = Value::$variant(v);
            }
            Ok(())
        })
    }};
}

/// Writes all elements of `value` to one variable of a number kind.
macro_rules! set_numeric {
    ($instance:expr, $vr:expr, $value:expr, $variant:ident, $t:ty, $get:ident, $set:ident) => {{
        let items = elements($value);
        with_buffer::<$t, _>(items.len(), |buffer| {
            for (slot, v) in buffer.iter_mut().zip(items) {
                match v {
                    Value::$variant(x) => *slot = *x,
                    other => {
                        return Err($instance.refused(
                            $instance.names().set,
                            Status::Error,
                            format!(
                                "a {} value for a {} variable",
                                other.type_name(),
                                stringify!($variant)
                            ),
                        ));
                    }
                }
            }
            $instance.$set(&[$vr], buffer)
        })
    }};
}

/// Values by kind, into and from [`Value`]s.
impl Instance {
    /// Refuses an array for a standard without arrays.
    fn check_shape(&self, kind: ValueKind, value: &Value) -> Result<(), Error> {
        if matches!(value, Value::Array(_)) && !self.names().has_arrays {
            return Err(self.no_such_type(kind));
        }
        Ok(())
    }

    /// Reads one variable of `kind` (a scalar, or every element of an array) into
    /// `value`, which already has the variable's shape: its elements are overwritten
    /// in place.
    pub fn get_value(&mut self, vr: u32, kind: ValueKind, value: &mut Value) -> Result<(), Error> {
        self.check_shape(kind, value)?;
        // A scalar string or binary is read straight into its value's buffer.
        match value {
            Value::String(s) => return self.get_string(&[vr], std::slice::from_mut(s)),
            Value::Binary(b) => return self.get_binary(&[vr], std::slice::from_mut(b)),
            _ => {}
        }
        by_kind! { kind, get_numeric!(self, vr, value),
            ValueKind::String => read_owned(
                elements_mut(value),
                |v| match v {
                    Value::String(s) => std::mem::take(s),
                    _ => String::new(),
                },
                Value::String,
                |strings| self.get_string(&[vr], strings),
            ),
            ValueKind::Binary => read_owned(
                elements_mut(value),
                |v| match v {
                    Value::Binary(b) => std::mem::take(b),
                    _ => Vec::new(),
                },
                Value::Binary,
                |bytes| self.get_binary(&[vr], bytes),
            ),
        }
    }

    /// Writes one variable of `kind` (a scalar, or every element of an array).
    pub fn set_value(&mut self, vr: u32, kind: ValueKind, value: &Value) -> Result<(), Error> {
        self.check_shape(kind, value)?;
        match value {
            Value::String(v) => return self.set_string(&[vr], std::slice::from_ref(v)),
            Value::Binary(b) => return self.set_binary(&[vr], std::slice::from_ref(b)),
            _ => {}
        }
        by_kind! { kind, set_numeric!(self, vr, value),
            ValueKind::String => {
                let strings: Vec<String> = elements(value)
                    .iter()
                    .map(|v| match v {
                        Value::String(s) => s.clone(),
                        other => other.to_string(),
                    })
                    .collect();
                self.set_string(&[vr], &strings)
            }
            ValueKind::Binary => {
                let bytes: Vec<Vec<u8>> = elements(value)
                    .iter()
                    .map(|v| match v {
                        Value::Binary(b) => b.clone(),
                        _ => Vec::new(),
                    })
                    .collect();
                self.set_binary(&[vr], &bytes)
            }
        }
    }
}

/// FMU states and directional derivatives.
impl Instance {
    /// Frees an FMU state, ignoring the status (the state is gone either way).
    fn free_state(&mut self, mut state: StateHandle) {
        if state.is_null() || self.library.is_fatal() {
            return;
        }
        let call = self.names().free_fmu_state;
        // SAFETY: `state` came from this instance and is freed once, here.
        let _ = self.call_uniform(call, |u, c| unsafe { (u.free_fmu_state)(c, &mut state) });
    }

    /// The instance's complete state as bytes: get the FMU state, its serialized
    /// size, serialize it, free it. The bytes are the FMU's own format; only an
    /// instance of the same FMU can read them
    /// ([`restore_serialized_state`](Self::restore_serialized_state)).
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, Error> {
        let names = self.names();
        let mut state: StateHandle = std::ptr::null_mut();
        // SAFETY: a live instance and a valid out-pointer (NULL asks for a new state).
        self.call_uniform(names.get_fmu_state, |u, c| unsafe {
            (u.get_fmu_state)(c, &mut state)
        })?;
        let result = self.serialize_handle(state);
        self.free_state(state);
        result
    }

    fn serialize_handle(&mut self, state: StateHandle) -> Result<Vec<u8>, Error> {
        let names = self.names();
        let mut size = 0usize;
        // SAFETY: `state` is this instance's; `size` is a valid out-pointer.
        self.call_uniform(names.serialized_fmu_state_size, |u, c| unsafe {
            (u.serialized_fmu_state_size)(c, state, &mut size)
        })?;
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds exactly `size` bytes.
        self.call(names.serialize_fmu_state, |s, c| unsafe {
            s.serialize_fmu_state(c, state, &mut bytes)
        })?;
        Ok(bytes)
    }

    /// Restores bytes from [`serialize_state`](Self::serialize_state): deserialize,
    /// set, free. Bytes the FMU refuses (another FMU's, corrupted) give its error and
    /// message.
    pub fn restore_serialized_state(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let names = self.names();
        let mut state: StateHandle = std::ptr::null_mut();
        // SAFETY: the buffer holds `bytes.len()` bytes; `state` is a valid out-pointer.
        self.call(names.deserialize_fmu_state, |s, c| unsafe {
            s.deserialize_fmu_state(c, bytes, &mut state)
        })?;
        // SAFETY: `state` was just created by this instance.
        let result = self.call_uniform(names.set_fmu_state, |u, c| unsafe {
            (u.set_fmu_state)(c, state)
        });
        self.free_state(state);
        result
    }

    /// `sensitivity = J seed`, with `J` the partial derivatives of the `unknowns`
    /// with respect to the `knowns` (value references of scalar Reals/Float64s).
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
        let call = self.names().get_directional_derivative;
        let seeds = Seeds {
            unknowns,
            knowns,
            seed,
        };
        // SAFETY: each buffer holds as many values as its length says.
        self.call(call, |s, c| unsafe {
            s.get_directional_derivative(c, &seeds, sensitivity)
        })
    }
}

/// Defines the Model Exchange getters of a vector of doubles, each calling the
/// [`UniformMe`] function of its name.
macro_rules! vector_calls {
    ($($(#[doc = $doc:literal])* $name:ident;)*) => {
        $(
            $(#[doc = $doc])*
            pub fn $name(&mut self, out: &mut [f64]) -> Result<(), Error> {
                let call = self.names().$name;
                // SAFETY: the buffer holds `out.len()` values.
                self.call_uniform_me(call, |f, c| unsafe {
                    (f.$name)(c, out.as_mut_ptr(), out.len())
                })
            }
        )*
    };
}

/// Model Exchange: refused without a call on an instance created for Co-Simulation.
impl Instance {
    /// `fmi2EnterEventMode` / `fmi3EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result<(), Error> {
        let call = self.names().enter_event_mode;
        // SAFETY: a live instance.
        self.call_uniform_me(call, |f, c| unsafe { (f.enter_event_mode)(c) })
    }

    /// `fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates`.
    pub fn update_discrete_states(&mut self) -> Result<EventInfo, Error> {
        let call = self.names().update_discrete_states;
        let mut info = EventInfo::default();
        // SAFETY: a live instance and a valid out-pointer.
        self.call_me(call, |s, c| unsafe {
            s.update_discrete_states(c, &mut info)
        })?;
        Ok(info)
    }

    /// The event iteration: the discrete states are updated until they need no
    /// further update or the FMU asks to terminate, at most `limit` times (more is
    /// [`Error::EventIteration`]). The result combines the updates: the last
    /// `nextEventTime`, and each flag set if any update set it.
    pub fn iterate_events(&mut self, limit: usize) -> Result<EventInfo, Error> {
        let mut combined = EventInfo::default();
        for _ in 0..limit {
            let info = self.update_discrete_states()?;
            combined.terminate_simulation |= info.terminate_simulation;
            combined.nominals_of_continuous_states_changed |=
                info.nominals_of_continuous_states_changed;
            combined.values_of_continuous_states_changed |=
                info.values_of_continuous_states_changed;
            combined.next_event_time = info.next_event_time;
            if info.terminate_simulation || !info.new_discrete_states_needed {
                return Ok(combined);
            }
        }
        Err(Error::EventIteration {
            instance: self.name.clone(),
            call: self.names().update_discrete_states,
            updates: limit,
            time_ns: None,
        })
    }

    /// `fmi2EnterContinuousTimeMode` / `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), Error> {
        let call = self.names().enter_continuous_time_mode;
        // SAFETY: a live instance.
        self.call_uniform_me(call, |f, c| unsafe { (f.enter_continuous_time_mode)(c) })
    }

    /// `CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`: returns
    /// `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Error> {
        let call = self.names().completed_integrator_step;
        let mut out = (false, false);
        // SAFETY: a live instance and valid out-pointers.
        self.call_me(call, |s, c| unsafe {
            s.completed_integrator_step(c, &mut out)
        })?;
        Ok(out)
    }

    /// `fmi2SetTime` / `fmi3SetTime`.
    pub fn set_time(&mut self, time: f64) -> Result<(), Error> {
        let call = self.names().set_time;
        // SAFETY: a live instance.
        self.call_uniform_me(call, |f, c| unsafe { (f.set_time)(c, time) })
    }

    /// Sets the continuous states; `x.len()` is their number.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Error> {
        let call = self.names().set_continuous_states;
        // SAFETY: the buffer holds `x.len()` values.
        self.call_uniform_me(call, |f, c| unsafe {
            (f.set_continuous_states)(c, x.as_ptr(), x.len())
        })
    }

    vector_calls! {
        /// Gets the continuous states; `out.len()` is their number.
        get_continuous_states;
        /// The state derivatives (`fmi2GetDerivatives`,
        /// `fmi3GetContinuousStateDerivatives`), in the order of the states.
        get_derivatives;
        /// The nominal values of the continuous states.
        get_nominals_of_continuous_states;
        /// The event indicators; `out.len()` is their number.
        get_event_indicators;
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.library.is_fatal() {
            // Fatal: "it is not possible to call any other function".
            return;
        }
        let (uniform, handle) = (self.library.uniform(), self.handle());
        // SAFETY: a live instance, freed exactly once, here.
        unsafe {
            // Terminate is allowed once initialized (not in initialization mode).
            if self.state == State::Initialized {
                (uniform.terminate)(handle);
            }
            (uniform.free_instance)(handle);
        }
    }
}
