//! Observers: everything that records a run, kept out of the stepping loop.
//!
//! The master calls [`Observer::start`] once with the [`RunSetup`] (instances, their
//! recorded variables, metadata), [`Observer::record`] at every communication point
//! after the exchange and before the step (including the last point, at the stop
//! time), [`Observer::log`] for every FMU log message, and [`Observer::finish`] once at
//! the end, also when the run stops early.
//!
//! Provided observers: [`McapWriter`], [`CsvWriter`], [`MemoryRecorder`] (for tests)
//! and the summary module's `SummaryObserver`. An observer may also end
//! a run early through its stop hook, [`Observer::stop_requested`].

mod csv;
mod mcap;

use std::collections::BTreeMap;
use std::sync::Arc;

pub use self::csv::CsvWriter;
pub use self::mcap::{
    Encoding, FOXGLOVE_LOG_SCHEMA, MCAP_LIBRARY, MCAP_ZSTD_LEVEL, McapWriter, PROTOBUF_PACKAGE,
    instance_json_schema, instance_protobuf_schema, protobuf_field_name,
};
use crate::error::Result;
pub(crate) use crate::import::push_hex;
use crate::import::{LogMessage, ModelDescription, Value, Variable};
use crate::scenario::TimeGrid;

/// What observers learn before the first point.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// The time grid.
    pub grid: TimeGrid,
    /// The instances, in the order of [`Point::values`].
    pub instances: Vec<InstanceSetup>,
    /// The scenario's connections, in exchange order, as positions in a [`Point`].
    pub connections: Vec<RecordedConnection>,
    /// Facts about the run for the record: `scenario` (the resolved scenario as
    /// TOML), `harness_version`, and `guid.<instance>` for every instance.
    pub metadata: BTreeMap<String, String>,
    /// What the files should hold when the scenario says (`record`): slots in the order
    /// given; `None`: every recorded variable.
    pub selection: Option<Vec<Slot>>,
    /// What a summary should say about how the run's times were chosen (a stop time
    /// the FMU did not give, a last step it could not shorten).
    pub notes: Vec<String>,
}

impl RunSetup {
    /// The setup of one instance recording every variable of its model, with no
    /// connections and no metadata: what an observer sees when it is tested on its
    /// own, fed points by hand.
    pub fn for_instance(
        name: &str,
        model_description: ModelDescription,
        grid: TimeGrid,
    ) -> RunSetup {
        RunSetup {
            grid,
            instances: vec![InstanceSetup {
                name: name.to_string(),
                recorded: (0..model_description.variables.len()).collect(),
                model_description: Arc::new(model_description),
                role: Role::Fmu,
            }],
            connections: Vec::new(),
            metadata: BTreeMap::new(),
            selection: None,
            notes: Vec::new(),
        }
    }

    /// The slots the files should hold, in order: the [`selection`](Self::selection),
    /// or every recorded variable of every instance for which `all` says yes.
    pub fn selected_slots(&self, all: impl Fn(&InstanceSetup) -> bool) -> Vec<Slot> {
        match &self.selection {
            Some(slots) => slots.clone(),
            None => self
                .instances
                .iter()
                .enumerate()
                .filter(|(_, instance)| all(instance))
                .flat_map(|(i, instance)| {
                    (0..instance.recorded.len()).map(move |position| Slot {
                        instance: i,
                        position,
                    })
                })
                .collect(),
        }
    }
}

/// What an instance of a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// An FMU.
    Fmu,
    /// A signal source: an input file, one "output" per column it feeds. Its
    /// model description is made up: its variables are those columns, typed as the
    /// inputs they feed.
    Source,
}

/// One instance and the variables recorded for it.
#[derive(Debug, Clone)]
pub struct InstanceSetup {
    /// The instance name.
    pub name: String,
    /// Its model description.
    pub model_description: Arc<ModelDescription>,
    /// Indices (into `model_description.variables`) of the recorded variables: every
    /// input and output, in document order, then the other variables the scenario's
    /// `record` names.
    pub recorded: Vec<usize>,
    /// An FMU or a signal source.
    pub role: Role,
}

impl InstanceSetup {
    /// The recorded variables, in the order of the values in a [`Point`].
    pub fn recorded_variables(&self) -> impl Iterator<Item = &Variable> + '_ {
        self.recorded
            .iter()
            .map(|&i| &self.model_description.variables[i])
    }

    /// Position of a recorded variable by name.
    pub fn position(&self, variable: &str) -> Option<usize> {
        self.recorded_variables().position(|v| v.name == variable)
    }
}

/// Where a recorded variable's value is in a [`Point`]: `values[instance][position]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    /// The instance, as in [`RunSetup::instances`].
    pub instance: usize,
    /// The position in [`InstanceSetup::recorded`].
    pub position: usize,
}

/// One connection: an output that feeds an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordedConnection {
    /// The output.
    pub from: Slot,
    /// The input it sets.
    pub to: Slot,
}

/// The values at one communication point.
#[derive(Debug, Clone, Copy)]
pub struct Point<'a> {
    /// The point's sequence number, counting from 0 at the start time: `k` on the
    /// grid, plus the points before it where a step was cut at an input event.
    pub index: u64,
    /// `t_k` in nanoseconds.
    pub time_ns: i64,
    /// Per instance (as in [`RunSetup::instances`]), the recorded values in the order
    /// of [`InstanceSetup::recorded`].
    pub values: &'a [Vec<Value>],
}

impl Point<'_> {
    /// The value in one slot.
    pub fn value(&self, slot: Slot) -> Option<&Value> {
        self.values.get(slot.instance)?.get(slot.position)
    }
}

/// One log message, stamped with the communication point it arose at.
#[derive(Debug, Clone, Copy)]
pub struct LogEntry<'a> {
    /// `t_k` in nanoseconds.
    pub time_ns: i64,
    /// The instance name, or `cosim` for the master's own messages.
    pub instance: &'a str,
    /// The message.
    pub message: &'a LogMessage,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EndReason {
    /// Every point up to the stop time was recorded.
    Completed,
    /// An FMU ended the run: its `fmi2DoStep` returned `fmi2Discard` and
    /// `fmi2GetBooleanStatus(fmi2Terminated)` said true (FMI 3.0: `fmi3DoStep` said
    /// `terminateSimulation`). The point at its last successful time was exchanged
    /// and recorded (unless it was the point the step started from, recorded
    /// already), and every instance was terminated: a normal end, as in FMPy and
    /// `fmusim`.
    EndedByFmu {
        /// The instance that ended the run.
        instance: String,
        /// How it said so: `fmi2Discard with fmi2Terminated` or
        /// `fmi3DoStep with terminateSimulation`.
        signal: &'static str,
        /// Its last successful time, ns: the time of the last recorded point.
        time_ns: i64,
        /// What it said (its last log message, or the status it returned).
        message: String,
    },
    /// An observer's [`stop_requested`](Observer::stop_requested) hook ended the run
    /// after a point (a sweep's criterion, once its verdict is certain).
    StoppedByObserver,
    /// A stop was requested (Ctrl-C) and honoured at the next step.
    Interrupted,
    /// An FMU call failed or a value was unusable; the text is the error.
    Failed(String),
}

impl EndReason {
    /// Whether the run ended without an error (every reason but
    /// [`Failed`](Self::Failed)).
    pub fn is_success(&self) -> bool {
        !matches!(self, EndReason::Failed(_))
    }
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndReason::Completed => write!(f, "reached the stop time"),
            EndReason::EndedByFmu {
                instance,
                signal,
                time_ns,
                message,
            } => write!(
                f,
                "`{instance}` ended the run at t = {} s ({signal}): {}",
                crate::time::format_seconds(*time_ns),
                message.replace('\n', " ")
            ),
            EndReason::StoppedByObserver => write!(f, "stopped by an observer"),
            EndReason::Interrupted => write!(f, "interrupted"),
            EndReason::Failed(message) => write!(f, "error: {}", message.replace('\n', " ")),
        }
    }
}

/// The end of a run, as told to [`Observer::finish`] and returned by
/// `Simulation::run`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunEnd {
    /// Why it ended.
    pub reason: EndReason,
    /// How many communication points were completed (exchanged, and recorded when
    /// there were observers).
    pub points: u64,
    /// Time of the last completed point, ns.
    pub last_time_ns: Option<i64>,
}

/// Something that records a run. See the [module documentation](self).
pub trait Observer {
    /// Called once, before the first point.
    fn start(&mut self, setup: &RunSetup) -> Result<()>;

    /// Called at every communication point, after the exchange, before the step.
    fn record(&mut self, point: &Point<'_>) -> Result<()>;

    /// Called for every FMU log message (and the master's own notes).
    fn log(&mut self, entry: &LogEntry<'_>) -> Result<()> {
        let _ = entry;
        Ok(())
    }

    /// Called once at the end, however the run ended.
    fn finish(&mut self, end: &RunEnd) -> Result<()> {
        let _ = end;
        Ok(())
    }

    /// The stop hook: asked after every recorded point but the last; `true` ends the
    /// run there ([`EndReason::StoppedByObserver`]), as a criterion does once its
    /// verdict cannot change. Never by default.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Appends the JSON form of a value: numbers in the shortest text that reads back
/// to the same `f64` (or `f32`), integers of every width exactly (non-finite values
/// never get here: the master refuses them), Binary as a string of lowercase hex,
/// arrays as JSON arrays.
pub(crate) fn push_json_value(buf: &mut Vec<u8>, value: &Value) {
    match value {
        // The shortest round-trip text, as serde_json writes it (with the same
        // formatter, called directly: this is on the path of every logged value).
        Value::Real(v) => buf.extend_from_slice(zmij::Buffer::new().format_finite(*v).as_bytes()),
        Value::Integer(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::Boolean(v) => buf.extend_from_slice(if *v { b"true" } else { b"false" }),
        // Writing to a Vec cannot fail.
        Value::String(v) => {
            let _ = serde_json::to_writer(&mut *buf, v);
        }
        Value::Float32(v) => {
            buf.extend_from_slice(zmij::Buffer::new().format_finite(*v).as_bytes())
        }
        Value::Int8(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::UInt8(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::Int16(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::UInt16(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::UInt32(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::Int64(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::UInt64(v) => buf.extend_from_slice(itoa::Buffer::new().format(*v).as_bytes()),
        Value::Binary(v) => {
            buf.push(b'"');
            push_hex(buf, v);
            buf.push(b'"');
        }
        Value::Array(items) => {
            buf.push(b'[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    buf.push(b',');
                }
                push_json_value(buf, item);
            }
            buf.push(b']');
        }
    }
}

/// Records everything in memory, for tests.
#[derive(Debug, Clone, Default)]
pub struct MemoryRecorder {
    /// The setup, once started.
    pub setup: Option<RunSetup>,
    /// Column names, `instance.variable`, in the order of [`rows`](Self::rows).
    pub columns: Vec<String>,
    /// Time of each recorded point, ns.
    pub times_ns: Vec<i64>,
    /// One row per point: all instances' values, flattened.
    pub rows: Vec<Vec<Value>>,
    /// Log messages: time, instance, message.
    pub logs: Vec<(i64, String, LogMessage)>,
    /// How the run ended, once finished.
    pub end: Option<RunEnd>,
}

impl MemoryRecorder {
    /// An empty recorder.
    pub fn new() -> Self {
        Self::default()
    }

    /// The values of one column (`"source.x"`).
    pub fn column(&self, name: &str) -> Option<Vec<&Value>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|row| &row[i]).collect())
    }

    /// The values of a Real column as `f64`.
    pub fn reals(&self, name: &str) -> Option<Vec<f64>> {
        self.column(name)?
            .into_iter()
            .map(|v| match v {
                Value::Real(x) => Some(*x),
                _ => None,
            })
            .collect()
    }
}

impl Observer for MemoryRecorder {
    fn start(&mut self, setup: &RunSetup) -> Result<()> {
        self.columns = setup
            .instances
            .iter()
            .flat_map(|i| {
                i.recorded_variables()
                    .map(move |v| format!("{}.{}", i.name, v.name))
            })
            .collect();
        self.setup = Some(setup.clone());
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> Result<()> {
        self.times_ns.push(point.time_ns);
        self.rows
            .push(point.values.iter().flatten().cloned().collect());
        Ok(())
    }

    fn log(&mut self, entry: &LogEntry<'_>) -> Result<()> {
        self.logs.push((
            entry.time_ns,
            entry.instance.to_string(),
            entry.message.clone(),
        ));
        Ok(())
    }

    fn finish(&mut self, end: &RunEnd) -> Result<()> {
        self.end = Some(end.clone());
        Ok(())
    }
}
