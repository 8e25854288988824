//! [`CoSimInstance`]: one Co-Simulation instance of either standard, as the master
//! drives it.
//!
//! An enum rather than a trait object: the master keeps its instances in one `Vec`
//! and calls them at every point, and a `match` on two variants costs a predictable
//! branch where `dyn` would cost an indirect call and a box. The FMI 2.0 path calls
//! exactly the functions it called before (`fmi2GetReal` for a batch of Reals, ...).
//! FMI 3.0's Float64, Int32, Boolean and String share those methods (the same
//! [`Value`] variants); its other types and every array go through
//! [`get_value`](CoSimInstance::get_value) and [`set_value`](CoSimInstance::set_value),
//! one variable per call, into values whose buffers are reused.

use crate::error::Error;
use crate::ffi3::Instance3;
use crate::{Instance, LogMessage, Status, Value, ValueKind};

/// A Co-Simulation instance of an FMI 2.0 or FMI 3.0 FMU.
#[derive(Debug)]
pub enum CoSimInstance {
    /// FMI 2.0.
    Fmi2(Instance),
    /// FMI 3.0.
    Fmi3(Instance3),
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

/// The error for an FMI 2.0 instance asked for a type only FMI 3.0 has.
#[cold]
fn not_fmi2(instance: &Instance, kind: ValueKind) -> Error {
    Error::Fmi {
        instance: instance.name().to_string(),
        call: "fmi2Get/Set",
        status: Status::Error,
        time_ns: None,
        message: format!("not called: FMI 2.0 has no {kind:?} values"),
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

/// Reads all elements of one FMI 3.0 variable of a numeric kind into `value`, through
/// a stack buffer for scalars and small arrays.
macro_rules! get_numeric {
    ($instance:expr, $vr:expr, $value:expr, $get:ident, $variant:ident, $t:ty) => {{
        let items = elements_mut($value);
        let mut small = [<$t>::default(); 16];
        let mut large = Vec::new();
        let buffer: &mut [$t] = if items.len() <= small.len() {
            &mut small[..items.len()]
        } else {
            large.resize(items.len(), <$t>::default());
            &mut large
        };
        $instance.$get(&[$vr], buffer)?;
        for (item, &v) in items.iter_mut().zip(buffer.iter()) {
            *item = Value::$variant(v);
        }
        Ok(())
    }};
}

/// Writes all elements of `value` to one FMI 3.0 variable of a numeric kind.
macro_rules! set_numeric {
    ($instance:expr, $vr:expr, $value:expr, $set:ident, $variant:ident, $t:ty) => {{
        let items = elements($value);
        let mut small = [<$t>::default(); 16];
        let mut large = Vec::new();
        let buffer: &mut [$t] = if items.len() <= small.len() {
            &mut small[..items.len()]
        } else {
            large.resize(items.len(), <$t>::default());
            &mut large
        };
        for (slot, v) in buffer.iter_mut().zip(items) {
            match v {
                Value::$variant(x) => *slot = *x,
                other => {
                    return Err(Error::Fmi {
                        instance: $instance.name().to_string(),
                        call: "fmi3Set",
                        status: Status::Error,
                        time_ns: None,
                        message: format!(
                            "not called: a {} value for a {} variable",
                            other.type_name(),
                            stringify!($variant)
                        ),
                    });
                }
            }
        }
        $instance.$set(&[$vr], buffer)
    }};
}

impl CoSimInstance {
    /// The instance name.
    pub fn name(&self) -> &str {
        match self {
            CoSimInstance::Fmi2(i) => i.name(),
            CoSimInstance::Fmi3(i) => i.name(),
        }
    }

    /// Whether log messages are waiting.
    #[inline]
    pub fn has_log(&self) -> bool {
        match self {
            CoSimInstance::Fmi2(i) => i.has_log(),
            CoSimInstance::Fmi3(i) => i.has_log(),
        }
    }

    /// Moves the waiting log messages into `out`.
    pub fn drain_log(&self, out: &mut Vec<LogMessage>) {
        match self {
            CoSimInstance::Fmi2(i) => i.drain_log(out),
            CoSimInstance::Fmi3(i) => i.drain_log(out),
        }
    }

    /// The FMI 2.0 instance, if it is one (FMU states, Model Exchange).
    pub fn as_fmi2(&mut self) -> Option<&mut Instance> {
        match self {
            CoSimInstance::Fmi2(i) => Some(i),
            CoSimInstance::Fmi3(_) => None,
        }
    }

    /// The FMI 3.0 instance, if it is one (Model Exchange for `cosim linearize`).
    pub fn as_fmi3(&mut self) -> Option<&mut Instance3> {
        match self {
            CoSimInstance::Fmi3(i) => Some(i),
            CoSimInstance::Fmi2(_) => None,
        }
    }

    /// `fmi2SetDebugLogging` / `fmi3SetDebugLogging` (all categories).
    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.set_debug_logging(on),
            CoSimInstance::Fmi3(i) => i.set_debug_logging(on),
        }
    }

    /// Sets up the experiment and enters initialization mode: FMI 2.0
    /// `fmi2SetupExperiment` (start and stop; no tolerance) then
    /// `fmi2EnterInitializationMode`; FMI 3.0 `fmi3EnterInitializationMode` with the
    /// same. Start values are set before this: FMI 2.0 takes them after setup, which
    /// [`set_up_experiment`](Self::set_up_experiment) does first.
    pub fn enter_initialization_mode(&mut self, start: f64, stop: f64) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.enter_initialization_mode(),
            CoSimInstance::Fmi3(i) => i.enter_initialization_mode(start, Some(stop)),
        }
    }

    /// FMI 2.0 `fmi2SetupExperiment(start, stop)`; nothing for FMI 3.0, which takes
    /// the times in [`enter_initialization_mode`](Self::enter_initialization_mode).
    pub fn set_up_experiment(&mut self, start: f64, stop: f64) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.setup_experiment(start, Some(stop)),
            CoSimInstance::Fmi3(_) => Ok(()),
        }
    }

    /// `fmi2ExitInitializationMode` / `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.exit_initialization_mode(),
            CoSimInstance::Fmi3(i) => i.exit_initialization_mode(),
        }
    }

    /// One step from `time` by `step`. A step after which the FMU asks to end the
    /// run is [`StepResult::Ended`]; any other discarded step, error or fatal is the
    /// error (a discarded step's message names the last successful time).
    #[inline]
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<StepResult, Error> {
        match self {
            CoSimInstance::Fmi2(i) => match i.do_step(time, step) {
                Ok(()) => Ok(StepResult::Completed),
                Err(error) => fmi2_step_failure(i, error),
            },
            CoSimInstance::Fmi3(i) => match i.do_step(time, step)? {
                None => Ok(StepResult::Completed),
                Some(end) => Ok(StepResult::Ended {
                    signal: "fmi3DoStep with terminateSimulation",
                    last_successful_time: Some(end.last_successful_time),
                    message: end.message,
                }),
            },
        }
    }

    /// The complete state as bytes (`fmi2GetFMUstate` / `fmi3GetFMUState` and their
    /// serialization); only the same FMU can read them back.
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.serialize_state(),
            CoSimInstance::Fmi3(i) => i.serialize_state(),
        }
    }

    /// Restores bytes of [`serialize_state`](Self::serialize_state).
    pub fn restore_serialized_state(&mut self, bytes: &[u8]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.restore_serialized_state(bytes),
            CoSimInstance::Fmi3(i) => i.restore_serialized_state(bytes),
        }
    }

    /// `fmi2Terminate` / `fmi3Terminate`, if initialized.
    pub fn terminate(&mut self) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.terminate(),
            CoSimInstance::Fmi3(i) => i.terminate(),
        }
    }

    /// `fmi2Reset` / `fmi3Reset`.
    pub fn reset(&mut self) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.reset(),
            CoSimInstance::Fmi3(i) => i.reset(),
        }
    }

    /// `fmi2GetReal` / `fmi3GetFloat64` of scalars.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.get_real(vrs, out),
            CoSimInstance::Fmi3(i) => i.get_float64(vrs, out),
        }
    }

    /// `fmi2SetReal` / `fmi3SetFloat64` of scalars.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.set_real(vrs, values),
            CoSimInstance::Fmi3(i) => i.set_float64(vrs, values),
        }
    }

    /// `fmi2GetInteger` / `fmi3GetInt32` of scalars.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.get_integer(vrs, out),
            CoSimInstance::Fmi3(i) => i.get_int32(vrs, out),
        }
    }

    /// `fmi2SetInteger` / `fmi3SetInt32` of scalars.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.set_integer(vrs, values),
            CoSimInstance::Fmi3(i) => i.set_int32(vrs, values),
        }
    }

    /// `fmi2GetBoolean` / `fmi3GetBoolean` of scalars.
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.get_boolean(vrs, out),
            CoSimInstance::Fmi3(i) => i.get_boolean(vrs, out),
        }
    }

    /// `fmi2SetBoolean` / `fmi3SetBoolean` of scalars.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.set_boolean(vrs, values),
            CoSimInstance::Fmi3(i) => i.set_boolean(vrs, values),
        }
    }

    /// `fmi2GetString` / `fmi3GetString` of scalars.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.get_string(vrs, out),
            CoSimInstance::Fmi3(i) => i.get_string(vrs, out),
        }
    }

    /// `fmi2SetString` / `fmi3SetString` of scalars.
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Error> {
        match self {
            CoSimInstance::Fmi2(i) => i.set_string(vrs, values),
            CoSimInstance::Fmi3(i) => i.set_string(vrs, values),
        }
    }

    /// Reads one variable of `kind` (a scalar, or every element of an array) into
    /// `value`, which already has the variable's shape: its elements are overwritten
    /// in place.
    pub fn get_value(&mut self, vr: u32, kind: ValueKind, value: &mut Value) -> Result<(), Error> {
        let i = match self {
            CoSimInstance::Fmi3(i) => i,
            CoSimInstance::Fmi2(i) => {
                return match (kind, value) {
                    (ValueKind::Float64, Value::Real(v)) => {
                        i.get_real(&[vr], std::slice::from_mut(v))
                    }
                    (ValueKind::Int32, Value::Integer(v)) => {
                        i.get_integer(&[vr], std::slice::from_mut(v))
                    }
                    (ValueKind::Boolean, Value::Boolean(v)) => {
                        i.get_boolean(&[vr], std::slice::from_mut(v))
                    }
                    (ValueKind::String, Value::String(v)) => {
                        i.get_string(&[vr], std::slice::from_mut(v))
                    }
                    _ => Err(not_fmi2(i, kind)),
                };
            }
        };
        // A scalar string or binary is read straight into its value's buffer.
        match value {
            Value::String(s) => return i.get_string(&[vr], std::slice::from_mut(s)),
            Value::Binary(b) => return i.get_binary(&[vr], std::slice::from_mut(b)),
            _ => {}
        }
        match kind {
            ValueKind::Float64 => get_numeric!(i, vr, value, get_float64, Real, f64),
            ValueKind::Float32 => get_numeric!(i, vr, value, get_float32, Float32, f32),
            ValueKind::Int8 => get_numeric!(i, vr, value, get_int8, Int8, i8),
            ValueKind::UInt8 => get_numeric!(i, vr, value, get_uint8, UInt8, u8),
            ValueKind::Int16 => get_numeric!(i, vr, value, get_int16, Int16, i16),
            ValueKind::UInt16 => get_numeric!(i, vr, value, get_uint16, UInt16, u16),
            ValueKind::Int32 => get_numeric!(i, vr, value, get_int32, Integer, i32),
            ValueKind::UInt32 => get_numeric!(i, vr, value, get_uint32, UInt32, u32),
            ValueKind::Int64 => get_numeric!(i, vr, value, get_int64, Int64, i64),
            ValueKind::UInt64 => get_numeric!(i, vr, value, get_uint64, UInt64, u64),
            ValueKind::Boolean | ValueKind::Clock => {
                get_numeric!(i, vr, value, get_boolean, Boolean, bool)
            }
            ValueKind::String => {
                let items = elements_mut(value);
                let mut strings: Vec<String> = items
                    .iter_mut()
                    .map(|v| match v {
                        Value::String(s) => std::mem::take(s),
                        _ => String::new(),
                    })
                    .collect();
                let result = i.get_string(&[vr], &mut strings);
                for (item, s) in items.iter_mut().zip(strings) {
                    *item = Value::String(s);
                }
                result
            }
            ValueKind::Binary => {
                let items = elements_mut(value);
                let mut bytes: Vec<Vec<u8>> = items
                    .iter_mut()
                    .map(|v| match v {
                        Value::Binary(b) => std::mem::take(b),
                        _ => Vec::new(),
                    })
                    .collect();
                let result = i.get_binary(&[vr], &mut bytes);
                for (item, b) in items.iter_mut().zip(bytes) {
                    *item = Value::Binary(b);
                }
                result
            }
        }
    }

    /// Writes one variable of `kind` (a scalar, or every element of an array).
    pub fn set_value(&mut self, vr: u32, kind: ValueKind, value: &Value) -> Result<(), Error> {
        let i = match self {
            CoSimInstance::Fmi3(i) => i,
            CoSimInstance::Fmi2(i) => {
                return match value {
                    Value::Real(v) => i.set_real(&[vr], &[*v]),
                    Value::Integer(v) => i.set_integer(&[vr], &[*v]),
                    Value::Boolean(v) => i.set_boolean(&[vr], &[*v]),
                    Value::String(v) => i.set_string(&[vr], std::slice::from_ref(v)),
                    _ => Err(not_fmi2(i, kind)),
                };
            }
        };
        match value {
            Value::String(v) => return i.set_string(&[vr], std::slice::from_ref(v)),
            Value::Binary(b) => return i.set_binary(&[vr], std::slice::from_ref(b)),
            _ => {}
        }
        match kind {
            ValueKind::Float64 => set_numeric!(i, vr, value, set_float64, Real, f64),
            ValueKind::Float32 => set_numeric!(i, vr, value, set_float32, Float32, f32),
            ValueKind::Int8 => set_numeric!(i, vr, value, set_int8, Int8, i8),
            ValueKind::UInt8 => set_numeric!(i, vr, value, set_uint8, UInt8, u8),
            ValueKind::Int16 => set_numeric!(i, vr, value, set_int16, Int16, i16),
            ValueKind::UInt16 => set_numeric!(i, vr, value, set_uint16, UInt16, u16),
            ValueKind::Int32 => set_numeric!(i, vr, value, set_int32, Integer, i32),
            ValueKind::UInt32 => set_numeric!(i, vr, value, set_uint32, UInt32, u32),
            ValueKind::Int64 => set_numeric!(i, vr, value, set_int64, Int64, i64),
            ValueKind::UInt64 => set_numeric!(i, vr, value, set_uint64, UInt64, u64),
            ValueKind::Boolean | ValueKind::Clock => {
                set_numeric!(i, vr, value, set_boolean, Boolean, bool)
            }
            ValueKind::String => {
                let strings: Vec<String> = elements(value)
                    .iter()
                    .map(|v| match v {
                        Value::String(s) => s.clone(),
                        other => other.to_string(),
                    })
                    .collect();
                i.set_string(&[vr], &strings)
            }
            ValueKind::Binary => {
                let bytes: Vec<Vec<u8>> = elements(value)
                    .iter()
                    .map(|v| match v {
                        Value::Binary(b) => b.clone(),
                        _ => Vec::new(),
                    })
                    .collect();
                i.set_binary(&[vr], &bytes)
            }
        }
    }
}

/// What a failed `fmi2DoStep` means: [`StepResult::Ended`] when the FMU asks to end
/// the simulation (`fmi2Discard`, then `fmi2Terminated` true); otherwise the error,
/// a discarded step naming its last successful time. Off the path of every step.
#[cold]
#[inline(never)]
fn fmi2_step_failure(instance: &mut Instance, mut error: Error) -> Result<StepResult, Error> {
    let Error::Fmi {
        status: Status::Discard,
        message,
        ..
    } = &mut error
    else {
        return Err(error);
    };
    if instance.terminated_by_fmu() {
        return Ok(StepResult::Ended {
            signal: "fmi2Discard with fmi2Terminated",
            last_successful_time: instance.last_successful_time(),
            message: std::mem::take(message),
        });
    }
    if let Some(last) = instance.last_successful_time() {
        message.push_str(&format!(" (last successful time {last} s)"));
    }
    Err(error)
}
