//! The fixed-step master algorithm.
//!
//! Roles are separate, as in libcosim: the *slaves* are the FMU instances
//! ([`Instance`]s, of either standard), the *algorithm* is [`Simulation`]
//! (exchange order and time grid), and recording is done by [`Observer`]s passed in
//! from outside.
//!
//! At every communication point `t_k = start + k * step` (integer nanoseconds):
//!
//! 1. **exchange**: for each connection in dependency order, read the output and set
//!    it on the input (an output with direct feedthrough is read only after the inputs
//!    it depends on have been set);
//! 2. **record**: read every input and output of every instance (inputs from the
//!    master's own copy of what it set) and hand the point to the observers; skipped
//!    entirely when there are no observers;
//! 3. **step**: `fmi2DoStep(t_k, step)` (FMI 3.0: `fmi3DoStep`) on every instance,
//!    unless `t_k` is the stop time.
//!
//! With [`Simulation::save_states_at`] every FMU's state is saved between 2 and 3 at
//! one point; [`Simulation::run_resumed`] continues from such a save (see
//! [`crate::state_file`]).
//!
//! Each output is read once per point: the exchange reads the connected ones, and
//! recording reads only the outputs no connection has read. Observers see those same
//! values.
//!
//! `fmi2Warning` is logged and the run goes on. An FMU that ends the run (its step
//! returns `fmi2Discard` and `fmi2GetBooleanStatus(fmi2Terminated)` is true; FMI 3.0:
//! `fmi3DoStep` sets `terminateSimulation`, with OK, Warning or Discard) ends it
//! normally at its last successful time: the other instances finish that step,
//! the point at that time is exchanged (no input of the ending instance is set any
//! more) and recorded, every instance is terminated
//! ([`EndReason::EndedByFmu`]). Any other `fmi2Discard`, `fmi2Error` and `fmi2Fatal`
//! stop the run at `t_k` with the FMU's message, after the observers have been
//! finished. A stop flag (Ctrl-C) and the observers' stop hook
//! ([`Observer::stop_requested`]) are honoured before the next step.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
use crate::import::model_description::MAX_ARRAY_ELEMENTS_IN_TOTAL;
use crate::import::{
    Causality, Dimension, Experiment, Fmu, Instance, Interface, LogMessage, ModelDescription,
    Status, StepResult, Value, ValueKind, VarType, Variability, Variable,
};
use crate::observer::{
    EndReason, InstanceSetup, LogEntry, Observer, Point, RecordedConnection, Role, RunEnd,
    RunSetup, Slot,
};
use crate::scenario::{CheckedScenario, CheckedSource, RecordRef, Scenario, TimeGrid};
use crate::signals::{Interpolation, SignalSource};
use crate::time::to_seconds;

mod checkpoint;

/// The harness version recorded in the MCAP metadata.
pub const HARNESS_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Output value references of one type, and where their values go in the record.
#[derive(Debug, Default)]
struct Batch<T> {
    vrs: Vec<u32>,
    slots: Vec<usize>,
    buffer: Vec<T>,
}

impl<T: Clone + Default> Batch<T> {
    fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
        self.buffer.push(T::default());
    }
}

/// Reads of all recorded outputs of one instance, batched by type.
#[derive(Debug, Default)]
struct OutputReads {
    reals: Batch<f64>,
    integers: Batch<i32>,
    booleans: Batch<bool>,
    strings: Batch<String>,
    /// FMI 3.0 outputs of the other types, and arrays: read one at a time, straight
    /// into their record slot (`vr`, kind, slot).
    others: Vec<(u32, ValueKind, usize)>,
}

/// A signal source of the run: what the scenario check found, and the file being
/// read once the run has started.
struct Source {
    checked: CheckedSource,
    reader: Option<SignalSource>,
}

/// A column of a source into an input (or tunable parameter), resolved to the value
/// reference and record slots.
#[derive(Debug, Clone, Copy)]
struct Feed {
    /// The source, and the column among its used columns (also its record position).
    source: usize,
    column: usize,
    /// The instance it sets, the value reference, and the record slot when the
    /// variable is recorded (an input is; a tunable parameter need not be).
    to: usize,
    to_vr: u32,
    to_slot: Option<usize>,
    kind: ValueKind,
    array: bool,
    /// Whether the variable may be set before initialization, where the source's
    /// value at the start time is set with the start values.
    before_initialization: bool,
}

/// The model description a signal source shows observers: one output per column it
/// feeds, typed as the input it feeds (FMI 3.0 when any is), continuous when
/// interpolated linearly, with the file as its name.
fn source_description(source: &CheckedSource) -> ModelDescription {
    let fmi3 = source
        .columns
        .iter()
        .any(|c| matches!(c.var_type, VarType::Fmi3(_)));
    let variables = source
        .columns
        .iter()
        .enumerate()
        .map(|(i, spec)| Variable {
            name: source.header.columns[spec.column].clone(),
            value_reference: i as u32,
            description: Some(format!(
                "column {} of {}",
                spec.column + 2,
                source.header.path.display()
            )),
            causality: Causality::Output,
            variability: match spec.interpolation {
                Interpolation::Linear => Variability::Continuous,
                Interpolation::Hold => Variability::Discrete,
            },
            initial: None,
            var_type: spec.var_type,
            declared_type: None,
            unit: None,
            start: None,
            min: None,
            max: None,
            derivative: None,
            structural: false,
            dimensions: spec
                .elements
                .map(|n| vec![Dimension::Fixed(n as u64)])
                .unwrap_or_default(),
        })
        .collect();
    ModelDescription {
        fmi_version: if fmi3 { "3.0" } else { "2.0" }.to_string(),
        model_name: format!(
            "signal source {}",
            source
                .header
                .path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        ),
        guid: String::new(),
        description: None,
        author: None,
        version: None,
        generation_tool: None,
        generation_date_and_time: None,
        variable_naming_convention: None,
        co_simulation: None,
        model_exchange: None,
        scheduled_execution: None,
        unit_definitions: Vec::new(),
        log_categories: Vec::new(),
        default_experiment: None,
        variables,
        outputs: Vec::new(),
        derivatives: Vec::new(),
        initial_unknowns: Vec::new(),
        event_indicators: Vec::new(),
        aliases: Vec::new(),
    }
}

/// One FMU and the bookkeeping for its instance.
struct Slave {
    fmu: Fmu,
    name: String,
    debug_logging: bool,
    /// Start values by value reference, with the variable's kind, set before
    /// initialization.
    start_values: Vec<(u32, ValueKind, Value)>,
    reads: OutputReads,
    /// Variable names by recorded slot, for messages.
    names: Vec<String>,
}

/// An instance that ended the run (`fmi2Discard` with `fmi2Terminated`).
#[derive(Debug, Clone)]
struct EndedBy {
    /// Its index in the instances.
    instance: usize,
    /// Its last successful time, ns.
    time_ns: i64,
    /// Its message.
    message: String,
    /// How it asked, for [`EndReason::EndedByFmu`].
    signal: &'static str,
    /// Whether the point at `time_ns` is still to be exchanged and recorded.
    point_pending: bool,
}

/// Where a [`Simulation`] is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Loaded and checked; nothing instantiated.
    Loaded,
    /// Instantiated and initialized; stepping.
    Running,
    /// Finished (completed, interrupted or failed).
    Ended,
}

/// One connection, resolved to value references and record slots.
#[derive(Debug, Clone, Copy)]
struct Exchange {
    kind: ValueKind,
    /// Whether the variables are arrays (exchanged through [`Instance::get_value`]).
    array: bool,
    from: usize,
    from_vr: u32,
    from_slot: usize,
    to: usize,
    to_vr: u32,
    to_slot: usize,
}

impl Exchange {
    fn is_real_scalar(&self) -> bool {
        self.kind == ValueKind::Float64 && !self.array
    }
}

/// Connections that follow each other in dependency order, between the same two
/// instances and of type Real: one `fmi2GetReal` reads them all and one `fmi2SetReal`
/// writes them all (two angles from one FMU into another, say).
/// Merging them cannot change a value: setting an input of one instance does not
/// change the outputs of another. Any other type is exchanged one connection at a
/// time.
#[derive(Debug, Clone)]
struct ExchangeGroup {
    connections: Vec<Exchange>,
    from_vrs: Vec<u32>,
    to_vrs: Vec<u32>,
    /// The values of one exchange (Real groups).
    buffer: Vec<f64>,
}

impl ExchangeGroup {
    fn batched(&self) -> bool {
        self.connections[0].is_real_scalar()
    }

    /// Splits `exchanges`, in order, into groups.
    fn group(exchanges: &[Exchange]) -> Vec<ExchangeGroup> {
        let mut groups: Vec<ExchangeGroup> = Vec::new();
        for &e in exchanges {
            let joins = groups.last().is_some_and(|g| {
                let first = g.connections[0];
                g.batched()
                    && e.is_real_scalar()
                    && e.from == first.from
                    && e.to == first.to
                    && e.from != e.to
            });
            if !joins {
                groups.push(ExchangeGroup {
                    connections: Vec::new(),
                    from_vrs: Vec::new(),
                    to_vrs: Vec::new(),
                    buffer: Vec::new(),
                });
            }
            if let Some(g) = groups.last_mut() {
                g.connections.push(e);
                g.from_vrs.push(e.from_vr);
                g.to_vrs.push(e.to_vr);
                g.buffer.push(0.0);
            }
        }
        groups
    }
}

/// A loaded, initialized co-simulation, ready to run.
///
/// ```no_run
/// use harness::{Scenario, Simulation, MemoryRecorder};
/// # fn main() -> harness::Result<()> {
/// // Dahlquist (x' = -k x) for 10 s at 0.1 s steps, one FMU on its own.
/// let scenario = Scenario::from_file("dahlquist.toml".as_ref())?;
/// let mut simulation = Simulation::new(&scenario)?;
/// let mut recorder = MemoryRecorder::new();
/// let end = simulation.run(&mut [&mut recorder])?;
/// assert_eq!(end.points, 101);
/// let x = recorder.reals("dahlquist.x").unwrap();
/// assert!(x.last().unwrap().abs() < 0.01);
/// # Ok(()) }
/// ```
pub struct Simulation {
    grid: TimeGrid,
    setup: RunSetup,
    /// The signal sources (their record rows follow the FMUs' in `values`).
    sources: Vec<Source>,
    feeds: Vec<Feed>,
    /// Whether steps are cut at the sources' events (one FMU on its own that accepts
    /// variable steps).
    cut_at_events: bool,
    /// How many points so far were where a step was cut, off the grid.
    cuts: u64,
    /// The live instances, parallel to `slaves` once running (declared first, so
    /// they are freed first).
    instances: Vec<Instance>,
    slaves: Vec<Slave>,
    exchanges: Vec<ExchangeGroup>,
    values: Vec<Vec<Value>>,
    /// `values` before the first point, for [`reset`](Self::reset).
    initial_values: Vec<Vec<Value>>,
    /// The scenario with its start values resolved, kept up to date by
    /// [`reset`](Self::reset) for the `scenario` metadata.
    resolved: Scenario,
    k: u64,
    /// Communication points completed (exchanged, and recorded if there were
    /// observers), and the time of the last one.
    points: u64,
    last_point_ns: Option<i64>,
    logs: Vec<LogMessage>,
    stop: Option<Arc<AtomicBool>>,
    phase: Phase,
    /// Whether the observers have been finished.
    finished: bool,
    /// Where to save every FMU's state (`cosim run --save-state`), and what was saved.
    checkpoint: checkpoint::Checkpoint,
    /// The instance that ended the run, once one has.
    ended: Option<EndedBy>,
    /// The time of the current point when it is off the grid: an ending FMU's last
    /// successful time.
    off_grid_ns: Option<i64>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("grid", &self.grid)
            .field("k", &self.k)
            .finish_non_exhaustive()
    }
}

#[cold]
#[inline(never)]
fn at_time(error: Error, time_ns: i64) -> Error {
    error.at_time(time_ns)
}

/// The value of a variable that has no start value: zeros of its shape.
fn default_value(kind: ValueKind, elements: Option<usize>) -> Value {
    match elements {
        None => Value::zero(kind),
        Some(n) => Value::Array(vec![Value::zero(kind); n]),
    }
}

/// Sets typed start values, batched by type (the FMI 3.0-only types and arrays one
/// at a time).
fn set_values(instance: &mut Instance, values: &[(u32, ValueKind, &Value)]) -> Result<()> {
    let mut reals = (Vec::new(), Vec::new());
    let mut integers = (Vec::new(), Vec::new());
    let mut booleans = (Vec::new(), Vec::new());
    let mut strings = (Vec::new(), Vec::new());
    for &(vr, kind, value) in values {
        match value {
            Value::Real(v) => {
                reals.0.push(vr);
                reals.1.push(*v);
            }
            Value::Integer(v) => {
                integers.0.push(vr);
                integers.1.push(*v);
            }
            Value::Boolean(v) => {
                booleans.0.push(vr);
                booleans.1.push(*v);
            }
            Value::String(v) => {
                strings.0.push(vr);
                strings.1.push(v.clone());
            }
            other => instance.set_value(vr, kind, other)?,
        }
    }
    instance.set_float64(&reals.0, &reals.1)?;
    instance.set_int32(&integers.0, &integers.1)?;
    instance.set_boolean(&booleans.0, &booleans.1)?;
    Ok(instance.set_string(&strings.0, &strings.1)?)
}

/// Everything between `fmi2Instantiate` and `fmi2ExitInitializationMode` for one
/// instance: the start values, then what the signal sources give at the start time
/// (`fed`), so that initialization sees the inputs the first step will.
fn prepare(
    instance: &mut Instance,
    slave: &Slave,
    fed: &[(u32, ValueKind, &Value)],
    start: f64,
    stop: f64,
) -> Result<()> {
    if slave.debug_logging {
        instance.set_debug_logging(true)?;
    }
    instance.set_up_experiment(Experiment {
        start,
        stop: Some(stop),
        tolerance: None,
    })?;
    let mut values: Vec<(u32, ValueKind, &Value)> = slave
        .start_values
        .iter()
        .map(|(vr, kind, v)| (*vr, *kind, v))
        .collect();
    values.extend_from_slice(fed);
    set_values(instance, &values)?;
    Ok(instance.enter_initialization_mode()?)
}

impl Simulation {
    /// Loads the scenario's FMUs (unpack, parse, load the binaries) and checks the
    /// scenario against their model descriptions. Nothing is instantiated or written
    /// yet: that is [`start`](Self::start), called by [`run`](Self::run).
    pub fn new(scenario: &Scenario) -> Result<Simulation> {
        // Times first: they need no FMU.
        scenario.time_grid()?;
        let mut fmus = Vec::with_capacity(scenario.fmus.len());
        for entry in scenario.fmus.values() {
            fmus.push(crate::leftovers::open_fmu(
                &scenario.base_dir.join(&entry.path),
            )?);
        }
        Simulation::with_fmus(scenario, fmus)
    }

    /// Like [`new`](Self::new), with FMUs already opened, one per instance in the
    /// order of `scenario.fmus` (by name).
    pub fn with_fmus(scenario: &Scenario, fmus: Vec<Fmu>) -> Result<Simulation> {
        let models: Vec<_> = fmus.iter().map(|f| f.model_description()).collect();
        let headers = scenario.signal_headers()?;
        let checked: CheckedScenario = scenario.check_with(&models, &headers)?;
        // One FMU on its own that accepts variable steps has its steps cut at input
        // events, as fmusim and FMPy do.
        let cut_at_events = scenario.single_fmu
            && !checked.sources.is_empty()
            && models.iter().all(|md| {
                md.co_simulation
                    .as_ref()
                    .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
            });
        let resolved = scenario.resolved(&checked, &models);
        let mut metadata = BTreeMap::new();
        metadata.insert("scenario".to_string(), resolved.to_toml());
        metadata.insert("harness_version".to_string(), HARNESS_VERSION.to_string());
        for (instance, fmu) in checked.instances.iter().zip(&fmus) {
            metadata.insert(
                format!("guid.{}", instance.name),
                fmu.model_description().guid.clone(),
            );
        }
        let grid = checked.grid;

        let mut setups = Vec::with_capacity(fmus.len());
        let mut values = Vec::with_capacity(fmus.len());
        let mut slaves = Vec::with_capacity(fmus.len());
        // slot_of[instance][variable index] = position in the record.
        let mut slot_of: Vec<BTreeMap<usize, usize>> = Vec::with_capacity(fmus.len());
        // The element count of every array variable, by instance and variable index
        // (sizes from structural parameters: the scenario's values, else their start).
        let mut elements_of: Vec<BTreeMap<usize, usize>> = Vec::with_capacity(fmus.len());
        // Outputs that a connection reads at every point: recording reuses that value.
        let connected: std::collections::BTreeSet<(usize, usize)> = checked
            .connections
            .iter()
            .map(|c| (c.from.instance, c.from.variable))
            .collect();
        let mut total_elements = 0usize;
        for (instance_index, (checked_instance, fmu)) in
            checked.instances.iter().zip(fmus).enumerate()
        {
            let model = fmu.model_description_arc();
            let starts: BTreeMap<usize, &Value> = checked_instance
                .start_values
                .iter()
                .map(|(i, v)| (*i, v))
                .collect();
            let mut recorded: Vec<usize> = model
                .variables
                .iter()
                .enumerate()
                .filter(|(_, v)| matches!(v.causality, Causality::Input | Causality::Output))
                .map(|(i, _)| i)
                .collect();
            // The other variables `record` names (locals, parameters), read at every
            // point as outputs are.
            for r in &checked.record {
                if let RecordRef::Variable(v) = r
                    && v.instance == instance_index
                    && !recorded.contains(&v.variable)
                {
                    recorded.push(v.variable);
                }
            }
            let mut elements = BTreeMap::new();
            for (index, v) in model.variables.iter().enumerate() {
                if v.is_array() {
                    let item = || format!("fmus.{}", checked_instance.name);
                    let n = model
                        .elements(index, |p| starts.get(&p).map(|v| (*v).clone()))
                        .map_err(|message| Error::scenario(item(), message))?;
                    total_elements += n;
                    if total_elements > MAX_ARRAY_ELEMENTS_IN_TOTAL {
                        return Err(Error::scenario(
                            item(),
                            format!(
                                "`{}` brings the array elements of the run to \
                                 {total_elements}, more than the limit of \
                                 {MAX_ARRAY_ELEMENTS_IN_TOTAL} in total",
                                v.name
                            ),
                        ));
                    }
                    elements.insert(index, n);
                }
            }
            for (index, value) in &checked_instance.start_values {
                let v = &model.variables[*index];
                let n = elements.get(index).copied();
                if !value.fits(v.var_type.kind(), n) {
                    return Err(Error::scenario(
                        format!("fmus.{}.start.{}", checked_instance.name, v.name),
                        match n {
                            Some(n) => format!(
                                "`{}.{}` is an array of {n} {} elements, and {value} is not one",
                                checked_instance.name, v.name, v.var_type
                            ),
                            None => format!(
                                "`{}.{}` is {}, and {value} is not one",
                                checked_instance.name,
                                v.name,
                                v.var_type.with_article()
                            ),
                        },
                    ));
                }
            }
            let mut reads = OutputReads::default();
            let mut record = Vec::with_capacity(recorded.len());
            let mut slots = BTreeMap::new();
            let mut names = Vec::with_capacity(recorded.len());
            for (slot, &index) in recorded.iter().enumerate() {
                let v = &model.variables[index];
                slots.insert(index, slot);
                names.push(v.name.clone());
                let kind = v.var_type.kind();
                let n = elements.get(&index).copied();
                let initial = starts
                    .get(&index)
                    .map(|v| (*v).clone())
                    .or_else(|| v.start.clone())
                    // An XML start of another size than the scenario's structural
                    // parameters give is not the value; the first point reads it.
                    .filter(|start| start.fits(kind, n))
                    .unwrap_or_else(|| default_value(kind, n));
                record.push(initial);
                // Inputs are recorded from the master's own copy of what it set.
                if v.causality != Causality::Input && !connected.contains(&(instance_index, index))
                {
                    let vr = v.value_reference;
                    match (kind, n) {
                        (ValueKind::Float64, None) => reads.reals.push(vr, slot),
                        (ValueKind::Int32, None) => reads.integers.push(vr, slot),
                        (ValueKind::Boolean, None) => reads.booleans.push(vr, slot),
                        (ValueKind::String, None) => reads.strings.push(vr, slot),
                        _ => reads.others.push((vr, kind, slot)),
                    }
                }
            }
            let start_values = checked_instance
                .start_values
                .iter()
                .map(|(index, value)| {
                    let v = &model.variables[*index];
                    (v.value_reference, v.var_type.kind(), value.clone())
                })
                .collect();
            elements_of.push(elements);
            setups.push(InstanceSetup {
                name: checked_instance.name.clone(),
                model_description: Arc::clone(&model),
                recorded,
                role: Role::Fmu,
            });
            values.push(record);
            slot_of.push(slots);
            slaves.push(Slave {
                fmu,
                name: checked_instance.name.clone(),
                debug_logging: checked_instance.debug_logging,
                start_values,
                reads,
                names,
            });
        }

        let mut exchanges: Vec<Exchange> = Vec::with_capacity(checked.connections.len());
        for c in &checked.connections {
            let from_n = elements_of[c.from.instance].get(&c.from.variable).copied();
            let to_n = elements_of[c.to.instance].get(&c.to.variable).copied();
            if from_n != to_n {
                let from_model = &setups[c.from.instance].model_description;
                let to_model = &setups[c.to.instance].model_description;
                let shape = |n: Option<usize>| match n {
                    None => "a scalar".to_string(),
                    Some(n) => format!("an array of {n} elements"),
                };
                let (from, to) = (
                    format!(
                        "{}.{}",
                        setups[c.from.instance].name, from_model.variables[c.from.variable].name
                    ),
                    format!(
                        "{}.{}",
                        setups[c.to.instance].name, to_model.variables[c.to.variable].name
                    ),
                );
                return Err(Error::scenario(
                    format!("connection {from} -> {to}"),
                    format!(
                        "shape mismatch: `{from}` is {} but `{to}` is {}",
                        shape(from_n),
                        shape(to_n)
                    ),
                ));
            }
        }
        exchanges.extend(checked.connections.iter().map(|c| {
            let from_model = &setups[c.from.instance].model_description;
            let to_model = &setups[c.to.instance].model_description;
            Exchange {
                kind: c.var_type.kind(),
                array: elements_of[c.from.instance].contains_key(&c.from.variable),
                from: c.from.instance,
                from_vr: from_model.variables[c.from.variable].value_reference,
                from_slot: slot_of[c.from.instance][&c.from.variable],
                to: c.to.instance,
                to_vr: to_model.variables[c.to.variable].value_reference,
                to_slot: slot_of[c.to.instance][&c.to.variable],
            }
        }));
        let connections = exchanges
            .iter()
            .map(|e| RecordedConnection {
                from: Slot {
                    instance: e.from,
                    position: e.from_slot,
                },
                to: Slot {
                    instance: e.to,
                    position: e.to_slot,
                },
            })
            .collect();
        let exchanges = ExchangeGroup::group(&exchanges);

        // The signal sources: after the FMUs in the setup and the record, their array
        // columns sized as the inputs they feed.
        let fmu_count = slaves.len();
        let mut sources = checked.sources.clone();
        let mut feeds = Vec::with_capacity(checked.feeds.len());
        for feed in &checked.feeds {
            let to = feed.to;
            let target = &setups[to.instance].model_description.variables[to.variable];
            let elements = elements_of[to.instance].get(&to.variable).copied();
            let source = &mut sources[feed.source];
            let spec = &mut source.columns[feed.column];
            if spec.elements.is_some() && spec.elements != elements {
                return Err(Error::scenario(
                    format!("inputs.{}", source.name),
                    format!(
                        "shape mismatch: column `{}` feeds arrays of different sizes",
                        source.header.columns[spec.column]
                    ),
                ));
            }
            spec.elements = elements;
            feeds.push(Feed {
                source: feed.source,
                column: feed.column,
                to: to.instance,
                to_vr: target.value_reference,
                to_slot: slot_of[to.instance].get(&to.variable).copied(),
                kind: target.var_type.kind(),
                array: elements.is_some(),
                before_initialization: target.accepts_start_value(),
            });
        }
        for source in &sources {
            let description = source_description(source);
            values.push(
                description
                    .variables
                    .iter()
                    .zip(&source.columns)
                    .map(|(v, spec)| default_value(v.var_type.kind(), spec.elements))
                    .collect(),
            );
            setups.push(InstanceSetup {
                name: source.name.clone(),
                recorded: (0..source.columns.len()).collect(),
                model_description: Arc::new(description),
                role: Role::Source,
            });
        }
        let selection = (!checked.record.is_empty()).then(|| {
            checked
                .record
                .iter()
                .map(|r| match *r {
                    RecordRef::Variable(v) => Slot {
                        instance: v.instance,
                        position: slot_of[v.instance][&v.variable],
                    },
                    RecordRef::Column { source, column } => Slot {
                        instance: fmu_count + source,
                        position: column,
                    },
                })
                .collect()
        });

        Ok(Simulation {
            grid,
            setup: RunSetup {
                grid,
                instances: setups,
                connections,
                metadata,
                selection,
                notes: checked.notes.clone(),
            },
            sources: sources
                .into_iter()
                .map(|checked| Source {
                    checked,
                    reader: None,
                })
                .collect(),
            feeds,
            cut_at_events,
            cuts: 0,
            instances: Vec::with_capacity(slaves.len()),
            slaves,
            exchanges,
            initial_values: values.clone(),
            values,
            resolved,
            k: 0,
            points: 0,
            last_point_ns: None,
            logs: Vec::new(),
            stop: None,
            phase: Phase::Loaded,
            finished: false,
            checkpoint: checkpoint::Checkpoint::default(),
            ended: None,
            off_grid_ns: None,
        })
    }

    /// Frees the instances (if any) and hands back the loaded FMUs, in the order
    /// [`with_fmus`](Self::with_fmus) takes them, so that another run can start from
    /// them without unpacking and loading the binaries again (a benchmark's
    /// repetitions). Instances left running are freed without `fmi2Terminate`.
    pub fn into_fmus(self) -> Vec<Fmu> {
        let Simulation {
            instances, slaves, ..
        } = self;
        drop(instances);
        slaves.into_iter().map(|slave| slave.fmu).collect()
    }

    /// Instantiates every FMU, sets the start values, and runs the initialization
    /// mode: `fmi2Instantiate`, `fmi2SetupExperiment`, `fmi2Set*`,
    /// `fmi2EnterInitializationMode` for each, then `fmi2ExitInitializationMode` for
    /// each.
    fn initialize(&mut self) -> Result<()> {
        let start = to_seconds(self.grid.start_ns);
        let stop = to_seconds(self.grid.stop_ns);
        self.open_sources()?;
        let fmu_count = self.slaves.len();
        for (i, slave) in self.slaves.iter().enumerate() {
            // After a reset the instances are there already.
            if self.instances.len() == i {
                let instance = slave.fmu.instantiate(
                    &slave.name,
                    Interface::CoSimulation,
                    slave.debug_logging,
                )?;
                self.instances.push(instance);
            }
            let fed: Vec<(u32, ValueKind, &Value)> = self
                .feeds
                .iter()
                .filter(|f| f.to == i && f.before_initialization)
                .map(|f| {
                    (
                        f.to_vr,
                        f.kind,
                        &self.values[fmu_count + f.source][f.column],
                    )
                })
                .collect();
            // Kept even on failure, so that its log reaches the observers.
            prepare(&mut self.instances[i], slave, &fed, start, stop)?;
        }
        for instance in &mut self.instances {
            instance.exit_initialization_mode()?;
        }
        Ok(())
    }

    /// Opens every signal source's file and reads its values at the start time into
    /// its record row.
    fn open_sources(&mut self) -> Result<()> {
        let fmu_count = self.slaves.len();
        for (s, source) in self.sources.iter_mut().enumerate() {
            let mut reader =
                SignalSource::open(&source.checked.header, source.checked.columns.clone())?;
            reader.sample(self.grid.start_ns, &mut self.values[fmu_count + s])?;
            source.reader = Some(reader);
        }
        Ok(())
    }

    /// Makes the simulation ready to run again from the start time, with the FMUs
    /// already loaded, changing the start values named in `start_values`
    /// (`("source.k", Value::Real(0.5))`; each must accept a start value and have
    /// the variable's type). The other start values stay as they were: the changes of
    /// earlier resets are kept.
    ///
    /// Instances that exist are reset with `fmi2Reset` and initialized again by the
    /// next [`start`](Self::start); if one cannot be reset (or an earlier
    /// initialization failed half-way) all are freed and instantiated anew. The
    /// `scenario` metadata shows the new start values. Works in any phase: after a
    /// completed, interrupted or failed run, or before the first.
    ///
    /// Errors (nothing is changed then): an unknown instance or variable, a variable
    /// without a settable start value, a value of the wrong type.
    pub fn reset(&mut self, start_values: &[(&str, Value)]) -> Result<()> {
        let mut changes = Vec::with_capacity(start_values.len());
        for (name, value) in start_values {
            let item = || format!("reset {name}");
            let (instance, variable) = name
                .split_once('.')
                .ok_or_else(|| Error::scenario(item(), "expected INSTANCE.VARIABLE".to_string()))?;
            let i = self
                .setup
                .instances
                .iter()
                .position(|s| s.name == instance)
                .ok_or_else(|| Error::scenario(item(), format!("no instance `{instance}`")))?;
            let model = &self.setup.instances[i].model_description;
            let (index, var) = model
                .variable(variable)
                .filter(|(_, v)| v.accepts_start_value())
                .ok_or_else(|| {
                    Error::scenario(item(), format!("`{name}` cannot be given a start value"))
                })?;
            let slot = self.setup.instances[i]
                .recorded
                .iter()
                .position(|&r| r == index);
            // The shape is the record's (an input or output), else the start value's.
            let elements = match slot {
                Some(slot) => match &self.initial_values[i][slot] {
                    Value::Array(items) => Some(items.len()),
                    _ => None,
                },
                None => match &var.start {
                    Some(Value::Array(items)) => Some(items.len()),
                    _ => var.is_array().then_some(0),
                },
            };
            if !value.fits(var.var_type.kind(), elements) {
                return Err(Error::scenario(
                    item(),
                    format!("`{name}` is a {}, and {value:?} is not one", var.var_type),
                ));
            }
            changes.push((
                i,
                var.value_reference,
                var.var_type.kind(),
                slot,
                variable,
                value,
            ));
        }

        let reusable = self.instances.len() == self.slaves.len()
            && self.instances.iter_mut().all(|i| i.reset().is_ok());
        if !reusable {
            self.instances.clear();
        }
        for (i, vr, kind, slot, variable, value) in changes {
            let starts = &mut self.slaves[i].start_values;
            match starts.iter_mut().find(|(v, _, _)| *v == vr) {
                Some(entry) => entry.2 = value.clone(),
                None => starts.push((vr, kind, value.clone())),
            }
            if let Some(slot) = slot {
                self.initial_values[i][slot] = value.clone();
            }
            if let Some(entry) = self.resolved.fmus.get_mut(&self.slaves[i].name) {
                entry
                    .start
                    .insert(variable.to_string(), crate::scenario::value_to_toml(value));
            }
        }
        if !start_values.is_empty() {
            self.setup
                .metadata
                .insert("scenario".to_string(), self.resolved.to_toml());
        }
        self.values.clone_from(&self.initial_values);
        self.k = 0;
        self.points = 0;
        self.last_point_ns = None;
        self.logs.clear();
        self.phase = Phase::Loaded;
        self.finished = false;
        self.checkpoint.forget_saved();
        self.ended = None;
        self.off_grid_ns = None;
        self.cuts = 0;
        for source in &mut self.sources {
            source.reader = None;
        }
        Ok(())
    }

    /// What observers are told at the start.
    pub fn setup(&self) -> &RunSetup {
        &self.setup
    }

    /// The scenario, with its start values resolved (overrides and resets folded in).
    pub fn scenario(&self) -> &Scenario {
        &self.resolved
    }

    /// The time grid.
    pub fn grid(&self) -> TimeGrid {
        self.grid
    }

    /// The index `k` of the current communication point.
    pub fn point_index(&self) -> u64 {
        self.k
    }

    /// The current communication time `t_k`, ns (or, at the last point of a run an
    /// FMU ended, that FMU's last successful time).
    pub fn time_ns(&self) -> i64 {
        match self.off_grid_ns {
            None => self.grid.time_ns(self.k),
            Some(t) => t,
        }
    }

    /// A flag that, once set, stops the run before the next step (for Ctrl-C).
    pub fn set_stop_flag(&mut self, flag: Arc<AtomicBool>) {
        self.stop = Some(flag);
    }

    /// The most recently recorded (or initial) value of an input or output.
    pub fn value(&self, instance: &str, variable: &str) -> Option<&Value> {
        let i = self
            .setup
            .instances
            .iter()
            .position(|s| s.name == instance)?;
        let slot = self.setup.instances[i].position(variable)?;
        self.values[i].get(slot)
    }

    /// Passes the instances' log messages to the observers, stamped `time_ns`.
    /// Checking that there are none is on the path of every point; the passing is
    /// not.
    #[inline]
    fn forward_logs(&mut self, observers: &mut [&mut dyn Observer], time_ns: i64) -> Result<()> {
        if self.instances.iter().any(Instance::has_log) {
            self.forward_waiting_logs(observers, time_ns)
        } else {
            Ok(())
        }
    }

    #[inline(never)]
    fn forward_waiting_logs(
        &mut self,
        observers: &mut [&mut dyn Observer],
        time_ns: i64,
    ) -> Result<()> {
        for (instance, setup) in self.instances.iter().zip(&self.setup.instances) {
            self.logs.clear();
            instance.drain_log(&mut self.logs);
            for message in &self.logs {
                let entry = LogEntry {
                    time_ns,
                    instance: &setup.name,
                    message,
                };
                for o in observers.iter_mut() {
                    o.log(&entry)?;
                }
            }
        }
        self.logs.clear();
        Ok(())
    }

    /// Starts the observers, then instantiates and initializes the FMUs, passing the
    /// messages they log on to the observers. Called by [`run`](Self::run) and, when
    /// needed, by [`advance`](Self::advance). Errors carry the start time.
    pub fn start(&mut self, observers: &mut [&mut dyn Observer]) -> Result<()> {
        match self.phase {
            Phase::Loaded => {}
            Phase::Running => return Ok(()),
            Phase::Ended => return Err(Error::Ended),
        }
        for o in observers.iter_mut() {
            o.start(&self.setup)?;
        }
        let start_ns = self.grid.start_ns;
        // What loading accepted but is worth saying, as warnings of the instance.
        for slave in &self.slaves {
            for warning in slave.fmu.warnings() {
                let message = LogMessage {
                    status: Status::Warning,
                    category: "cosim".to_string(),
                    message: format!("{}: {warning}", slave.fmu.path().display()),
                };
                let entry = LogEntry {
                    time_ns: start_ns,
                    instance: &slave.name,
                    message: &message,
                };
                for o in observers.iter_mut() {
                    o.log(&entry)?;
                }
            }
        }
        let result = self.initialize();
        if result.is_err() {
            self.phase = Phase::Ended;
        } else {
            self.phase = Phase::Running;
        }
        let logged = self.forward_logs(observers, start_ns);
        result.map_err(|e| at_time(e, start_ns))?;
        logged
    }

    /// Step 1 at `t_k`: what the signal sources give, then every connection, in
    /// dependency order.
    fn exchange(&mut self) -> Result<()> {
        let time_ns = self.time_ns();
        let ended = self.ended.as_ref().map(|e| e.instance);
        if !self.sources.is_empty() {
            self.feed(time_ns, ended)?;
        }
        for g in &mut self.exchanges {
            if ended == Some(g.connections[0].to) {
                // An instance that ended the run takes no more inputs; what feeds
                // it is still read, for the record.
                for e in &g.connections {
                    read_source(
                        &mut self.instances,
                        &self.slaves,
                        &mut self.values,
                        e,
                        time_ns,
                    )?;
                }
                continue;
            }
            if !(g.batched() && batched_exchange(&mut self.instances, &mut self.values, g)?) {
                // One connection at a time: other types, and a batch that read a
                // value that is not finite, which this repeats so that the
                // connections before that one are set and recorded and the error
                // names it, as without batching.
                for e in &g.connections {
                    exchange_one(
                        &mut self.instances,
                        &self.slaves,
                        &mut self.values,
                        e,
                        time_ns,
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Reads every source at `time_ns` into its record row and sets its columns on the
    /// inputs they feed (not on an instance that ended the run).
    #[inline(never)]
    fn feed(&mut self, time_ns: i64, ended: Option<usize>) -> Result<()> {
        let fmu_count = self.slaves.len();
        for (s, source) in self.sources.iter_mut().enumerate() {
            if let Some(reader) = source.reader.as_mut() {
                reader.sample(time_ns, &mut self.values[fmu_count + s])?;
            }
        }
        for f in &self.feeds {
            if ended == Some(f.to) {
                continue;
            }
            let (fmus, sources) = self.values.split_at_mut(fmu_count);
            let value = &sources[f.source][f.column];
            set_one(&mut self.instances[f.to], f.to_vr, f.kind, f.array, value)?;
            if let Some(slot) = f.to_slot {
                fmus[f.to][slot].assign(value);
            }
        }
        Ok(())
    }

    /// Step 2 at `t_k`: read the outputs no connection has read, and hand the point
    /// to the observers.
    fn record(&mut self, observers: &mut [&mut dyn Observer]) -> Result<()> {
        if observers.is_empty() {
            return Ok(());
        }
        let time_ns = self.time_ns();
        for ((slave, instance), record) in self
            .slaves
            .iter_mut()
            .zip(&mut self.instances)
            .zip(&mut self.values)
        {
            read_batches(instance, slave, record, time_ns)?;
            let r = &slave.reads;
            for &(vr, kind, slot) in &r.others {
                instance.get_value(vr, kind, &mut record[slot])?;
                check_finite(instance, &slave.names, slot, &record[slot], time_ns)?;
            }
        }
        let point = Point {
            index: self.k + self.cuts,
            time_ns,
            values: &self.values,
        };
        for o in observers.iter_mut() {
            o.record(&point)?;
        }
        Ok(())
    }

    /// Step 3: `fmi2DoStep(t_k, step)` on every instance; then `k += 1`. Returns
    /// whether another point follows: not when an instance ended the run at `t_k`
    /// itself.
    fn step(&mut self) -> Result<bool> {
        let t_k = self.time_ns();
        let next_grid = self.grid.time_ns(self.k + 1);
        let end = if self.cut_at_events {
            self.next_input_event(t_k, next_grid)?
        } else {
            next_grid
        };
        let t = to_seconds(t_k);
        let h = to_seconds(end - t_k);
        for (i, instance) in self.instances.iter_mut().enumerate() {
            if let StepResult::Ended {
                signal,
                last_successful_time,
                message,
            } = instance.do_step(t, h)?
            {
                let ended = ended_by_fmu(signal, last_successful_time, message, i, t_k, end);
                // The first instance to end the run is the one named.
                self.ended.get_or_insert(ended);
            }
        }
        if end == next_grid {
            self.k += 1;
            self.off_grid_ns = None;
        } else {
            // A step cut at an input event: the next point is off the grid.
            self.cuts += 1;
            self.off_grid_ns = Some(end);
        }
        let Some(ended) = &mut self.ended else {
            return Ok(true);
        };
        if ended.time_ns <= t_k {
            // Nothing was done since the point already recorded.
            ended.point_pending = false;
            return Ok(false);
        }
        if ended.time_ns != end {
            self.off_grid_ns = Some(ended.time_ns);
        }
        Ok(true)
    }

    /// Where a step from `t_k` ends when steps are cut at input events: the first
    /// event of any source after `t_k`, if it comes before `next_grid`.
    #[inline(never)]
    fn next_input_event(&mut self, t_k: i64, next_grid: i64) -> Result<i64> {
        let mut end = next_grid;
        for source in &mut self.sources {
            if let Some(reader) = source.reader.as_mut()
                && let Some(event) = reader.next_event(t_k, end)?
            {
                end = end.min(event);
            }
        }
        Ok(end)
    }

    /// One communication point: exchange and record at `t_k`, then, unless `t_k` is
    /// the stop time, step to `t_{k+1}`. Returns whether another point follows.
    /// Errors, and the messages the FMUs log meanwhile (also those of the step), carry
    /// the time `t_k`.
    pub fn advance(&mut self, observers: &mut [&mut dyn Observer]) -> Result<bool> {
        match self.phase {
            Phase::Loaded => self.start(observers)?,
            Phase::Running => {}
            Phase::Ended => return Err(Error::Ended),
        }
        if self.last_point_ns == Some(self.grid.stop_ns)
            || self.ended.as_ref().is_some_and(|e| !e.point_pending)
        {
            // The last point is done; only `finish` remains.
            return Ok(false);
        }
        let time_ns = self.time_ns();
        let result = self.advance_inner(observers);
        let logged = self.forward_logs(observers, time_ns);
        if result.is_err() {
            self.phase = Phase::Ended;
        }
        let more = result.map_err(|e| at_time(e, time_ns))?;
        logged?;
        Ok(more)
    }

    fn advance_inner(&mut self, observers: &mut [&mut dyn Observer]) -> Result<bool> {
        self.exchange()?;
        self.record(observers)?;
        self.save_if_due()?;
        self.points += 1;
        self.last_point_ns = Some(self.time_ns());
        if let Some(ended) = &mut self.ended {
            ended.point_pending = false;
            return Ok(false);
        }
        if self.k >= self.grid.steps {
            return Ok(false);
        }
        self.step()
    }

    fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
    }

    /// Runs from the current point to the stop time (or a stop request) and finishes
    /// the observers, whatever happens.
    ///
    /// Returns how the run ended: [`EndReason::Completed`] or
    /// [`EndReason::Interrupted`]. A failed FMI call or an unusable value is an error;
    /// the observers have been told ([`EndReason::Failed`]) and finished by then, so an
    /// MCAP file is complete and readable up to the point of failure.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunEnd> {
        self.run_after(observers, |_| Ok(()))
    }

    /// [`start`](Self::start), then `prepare`, then the points to the stop time (or a
    /// stop request), and [`finish`](Self::finish) whatever happened: the body of
    /// [`run`](Self::run) and of resuming from saved states.
    fn run_after(
        &mut self,
        observers: &mut [&mut dyn Observer],
        prepare: impl FnOnce(&mut Self) -> Result<()>,
    ) -> Result<RunEnd> {
        let outcome = self
            .start(observers)
            .and_then(|()| prepare(self))
            .and_then(|()| self.run_loop(observers));
        let reason = match &outcome {
            Ok(reason) => reason.clone(),
            Err(e) => EndReason::Failed(e.to_string()),
        };
        let finished = self.finish(observers, reason);
        outcome?;
        finished
    }

    /// The one run loop: points until the stop time, an FMU ends the run, a stop
    /// request, or an observer's stop hook.
    fn run_loop(&mut self, observers: &mut [&mut dyn Observer]) -> Result<EndReason> {
        loop {
            if !self.advance(observers)? {
                return Ok(self.end_reason());
            }
            if self.stop_requested() {
                return Ok(EndReason::Interrupted);
            }
            if observers.iter().any(|o| o.stop_requested()) {
                return Ok(EndReason::StoppedByObserver);
            }
        }
    }

    /// How a run that ran out of points ended: an FMU ended it, or it completed.
    fn end_reason(&self) -> EndReason {
        match &self.ended {
            Some(e) => EndReason::EndedByFmu {
                instance: self.slaves[e.instance].name.clone(),
                signal: e.signal,
                time_ns: self.last_point_ns.unwrap_or(e.time_ns),
                message: e.message.clone(),
            },
            None => EndReason::Completed,
        }
    }

    /// Terminates the instances (unless the run failed), notes how the run ended in
    /// the log, and finishes the observers. Called by [`run`](Self::run). Idempotent.
    pub fn finish(
        &mut self,
        observers: &mut [&mut dyn Observer],
        reason: EndReason,
    ) -> Result<RunEnd> {
        let end = RunEnd {
            reason: reason.clone(),
            points: self.points,
            last_time_ns: self.last_point_ns,
        };
        let note_time_ns = self.last_point_ns.unwrap_or_else(|| self.time_ns());
        if self.finished {
            return Ok(end);
        }
        self.finished = true;
        self.phase = Phase::Ended;
        let mut first_error = None;
        if !matches!(reason, EndReason::Failed(_)) {
            for instance in &mut self.instances {
                if let Err(e) = instance.terminate() {
                    first_error.get_or_insert(e.into());
                }
            }
        }
        if let Err(e) = self.forward_logs(observers, note_time_ns) {
            first_error.get_or_insert(e);
        }
        let note = match &reason {
            EndReason::Completed | EndReason::StoppedByObserver => None,
            EndReason::EndedByFmu { .. } => Some((Status::Ok, format!("run ended: {reason}"))),
            EndReason::Interrupted => Some((
                Status::Warning,
                format!(
                    "interrupted: stopped after t = {} s",
                    crate::time::format_seconds(note_time_ns)
                ),
            )),
            EndReason::Failed(message) => Some((Status::Error, format!("run stopped: {message}"))),
        };
        if let Some((status, message)) = note {
            let message = LogMessage {
                status,
                category: "cosim".to_string(),
                message,
            };
            let entry = LogEntry {
                time_ns: note_time_ns,
                instance: "cosim",
                message: &message,
            };
            for o in observers.iter_mut() {
                if let Err(e) = o.log(&entry) {
                    first_error.get_or_insert(e);
                }
            }
        }
        for o in observers.iter_mut() {
            if let Err(e) = o.finish(&end) {
                first_error.get_or_insert(e);
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(end),
        }
    }
}

/// A Real [`ExchangeGroup`] in one `fmi2GetReal` and one `fmi2SetReal`.
///
/// Returns `Ok(false)`, having set and recorded nothing, when a value read is not
/// finite: the caller then repeats the group connection by connection. A failed
/// call is its error (with the FMU's message); the group's values are then not
/// recorded, and which of a failed `fmi2SetReal`'s values the FMU kept is up to it,
/// as the standard leaves it.
#[inline]
fn batched_exchange(
    instances: &mut [Instance],
    values: &mut [Vec<Value>],
    g: &mut ExchangeGroup,
) -> Result<bool> {
    let (from, to) = (g.connections[0].from, g.connections[0].to);
    instances[from].get_float64(&g.from_vrs, &mut g.buffer)?;
    if !g.buffer.iter().all(|v| v.is_finite()) {
        return Ok(false);
    }
    instances[to].set_float64(&g.to_vrs, &g.buffer)?;
    for (e, &v) in g.connections.iter().zip(&g.buffer) {
        put_real(&mut values[from][e.from_slot], v);
        put_real(&mut values[to][e.to_slot], v);
    }
    Ok(true)
}

/// The end of the run an FMU asked for in its step from `t_k` to `t_next`: at its
/// last successful time (between the two, within a microsecond of either that point;
/// `t_next` if it cannot say). Off the path of every step.
#[cold]
#[inline(never)]
fn ended_by_fmu(
    signal: &'static str,
    last_successful_time: Option<f64>,
    message: String,
    index: usize,
    t_k: i64,
    t_next: i64,
) -> EndedBy {
    let time_ns = match last_successful_time {
        Some(t) if t.is_finite() => {
            let ns = (t * crate::time::NANOS_PER_SECOND as f64).round();
            // Within a microsecond of a grid point is that point.
            let ns = ns.clamp(t_k as f64, t_next as f64) as i64;
            if t_next - ns < 1_000 {
                t_next
            } else if ns - t_k < 1_000 {
                t_k
            } else {
                ns
            }
        }
        _ => t_next,
    };
    EndedBy {
        instance: index,
        time_ns,
        message,
        signal,
        point_pending: true,
    }
}

/// Reads the batched outputs of one instance (scalar Float64/Real, Int32/Integer,
/// Boolean, String) into its record, refusing a value that is not finite.
#[inline]
fn read_batches(
    instance: &mut Instance,
    slave: &mut Slave,
    record: &mut [Value],
    time_ns: i64,
) -> Result<()> {
    let r = &mut slave.reads;
    instance.get_float64(&r.reals.vrs, &mut r.reals.buffer)?;
    for (&slot, &v) in r.reals.slots.iter().zip(&r.reals.buffer) {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                instance: slave.name.clone(),
                variable: slave.names[slot].clone(),
                value: v,
                time_ns,
            });
        }
        put_real(&mut record[slot], v);
    }
    instance.get_int32(&r.integers.vrs, &mut r.integers.buffer)?;
    for (&slot, &v) in r.integers.slots.iter().zip(&r.integers.buffer) {
        match &mut record[slot] {
            Value::Integer(x) => *x = v,
            other => *other = Value::Integer(v),
        }
    }
    instance.get_boolean(&r.booleans.vrs, &mut r.booleans.buffer)?;
    for (&slot, &v) in r.booleans.slots.iter().zip(&r.booleans.buffer) {
        match &mut record[slot] {
            Value::Boolean(x) => *x = v,
            other => *other = Value::Boolean(v),
        }
    }
    instance.get_string(&r.strings.vrs, &mut r.strings.buffer)?;
    for (&slot, v) in r.strings.slots.iter().zip(&r.strings.buffer) {
        record[slot] = Value::String(v.clone());
    }
    Ok(())
}

/// Stores a Real in a record slot, in place when it holds one already (always, but
/// for the first point): assigning a new `Value` would run its drop glue, which
/// since arrays and binaries is a call, at every value of every point.
#[inline]
fn put_real(slot: &mut Value, v: f64) {
    match slot {
        Value::Real(x) => *x = v,
        other => *other = Value::Real(v),
    }
}

/// Refuses a float value (or array element) that is not finite.
#[inline]
fn check_finite(
    instance: &Instance,
    names: &[String],
    slot: usize,
    value: &Value,
    time_ns: i64,
) -> Result<()> {
    let bad = match value {
        Value::Array(items) => items
            .iter()
            .filter_map(Value::as_f64)
            .find(|v| !v.is_finite()),
        scalar => scalar.as_f64().filter(|v| !v.is_finite()),
    };
    match bad {
        None => Ok(()),
        Some(value) => Err(Error::NonFinite {
            instance: instance.name().to_string(),
            variable: names[slot].clone(),
            value,
            time_ns,
        }),
    }
}

/// Reads the source of a connection into the record without setting its target.
fn read_source(
    instances: &mut [Instance],
    slaves: &[Slave],
    values: &mut [Vec<Value>],
    e: &Exchange,
    time_ns: i64,
) -> Result<()> {
    read_output(&mut instances[e.from], &slaves[e.from], values, e, time_ns)
}

/// The error for an output that is not a finite number.
#[cold]
#[inline(never)]
fn non_finite(source: &Instance, slave: &Slave, slot: usize, value: f64, time_ns: i64) -> Error {
    Error::NonFinite {
        instance: source.name().to_string(),
        variable: slave.names[slot].clone(),
        value,
        time_ns,
    }
}

/// Reads a connection's source output, checked, into its record slot.
fn read_output(
    source: &mut Instance,
    slave: &Slave,
    values: &mut [Vec<Value>],
    e: &Exchange,
    time_ns: i64,
) -> Result<()> {
    let vr = [e.from_vr];
    let value = match (e.kind, e.array) {
        (ValueKind::Float64, false) => {
            let mut v = [0.0];
            source.get_float64(&vr, &mut v)?;
            if !v[0].is_finite() {
                return Err(non_finite(source, slave, e.from_slot, v[0], time_ns));
            }
            Value::Real(v[0])
        }
        (ValueKind::Int32, false) => {
            let mut v = [0];
            source.get_int32(&vr, &mut v)?;
            Value::Integer(v[0])
        }
        (ValueKind::Boolean, false) => {
            let mut v = [false];
            source.get_boolean(&vr, &mut v)?;
            Value::Boolean(v[0])
        }
        (ValueKind::String, false) => {
            let mut v = [String::new()];
            source.get_string(&vr, &mut v)?;
            let [s] = v;
            Value::String(s)
        }
        (kind, _) => {
            // In place: the slot has the variable's kind and shape.
            let slot = &mut values[e.from][e.from_slot];
            source.get_value(e.from_vr, kind, slot)?;
            return check_finite(source, &slave.names, e.from_slot, slot, time_ns);
        }
    };
    values[e.from][e.from_slot] = value;
    Ok(())
}

/// Sets one value on `target`: scalars of the four FMI 2.0 kinds through their own
/// setter, everything else (the FMI 3.0 types, arrays) through `set_value`.
fn set_one(
    target: &mut Instance,
    vr: u32,
    kind: ValueKind,
    array: bool,
    value: &Value,
) -> Result<()> {
    let vrs = [vr];
    Ok(match value {
        Value::Real(v) if !array => target.set_float64(&vrs, &[*v]),
        Value::Integer(v) if !array => target.set_int32(&vrs, &[*v]),
        Value::Boolean(v) if !array => target.set_boolean(&vrs, &[*v]),
        Value::String(v) if !array => target.set_string(&vrs, std::slice::from_ref(v)),
        other => target.set_value(vr, kind, other),
    }?)
}

/// One connection of a type that is not batched: get, check, set, record.
fn exchange_one(
    instances: &mut [Instance],
    slaves: &[Slave],
    values: &mut [Vec<Value>],
    e: &Exchange,
    time_ns: i64,
) -> Result<()> {
    read_output(&mut instances[e.from], &slaves[e.from], values, e, time_ns)?;
    let value = &values[e.from][e.from_slot];
    set_one(&mut instances[e.to], e.to_vr, e.kind, e.array, value)?;
    if (e.from, e.from_slot) != (e.to, e.to_slot) {
        let value = values[e.from][e.from_slot].clone();
        values[e.to][e.to_slot] = value;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exchange(kind: ValueKind, from: usize, to: usize, vr: u32) -> Exchange {
        Exchange {
            kind,
            array: false,
            from,
            from_vr: vr,
            from_slot: vr as usize,
            to,
            to_vr: 100 + vr,
            to_slot: vr as usize,
        }
    }

    #[test]
    fn only_consecutive_real_connections_between_two_instances_are_grouped() {
        let real = ValueKind::Float64;
        let exchanges = [
            exchange(real, 0, 1, 0),
            exchange(real, 0, 1, 1),
            exchange(real, 1, 0, 2),
            exchange(ValueKind::Int32, 0, 1, 3),
            exchange(ValueKind::Int32, 0, 1, 4),
            exchange(real, 0, 1, 5),
            exchange(real, 0, 2, 6),
            exchange(real, 2, 2, 7),
            exchange(real, 2, 2, 8),
        ];
        let groups = ExchangeGroup::group(&exchanges);
        let shape: Vec<Vec<u32>> = groups.iter().map(|g| g.from_vrs.clone()).collect();
        assert_eq!(
            shape,
            [
                vec![0, 1],
                vec![2],
                vec![3],
                vec![4],
                vec![5],
                vec![6],
                vec![7],
                vec![8]
            ]
        );
        assert_eq!(groups[0].to_vrs, [100, 101]);
        assert_eq!(groups[0].buffer.len(), 2);
        assert!(groups[0].batched() && !groups[2].batched());
        // Every connection is kept, in order.
        let flat: Vec<u32> = groups
            .iter()
            .flat_map(|g| g.connections.iter().map(|e| e.from_vr))
            .collect();
        assert_eq!(flat, (0..9).collect::<Vec<_>>());
    }
}
