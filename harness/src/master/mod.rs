//! The fixed-step master algorithm.
//!
//! Roles are separate, as in libcosim: the *slaves* are the FMU instances
//! ([`Instance`]s, of either standard), the *algorithm* is [`Simulation`]
//! (exchange order and time grid), and recording is done by [`Observer`](crate::observer::Observer)s passed in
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
//! one point; [`Simulation::run_resumed`] continues from such a save (the state
//! file module writes and reads such saves).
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
//! ([`EndReason::EndedByFmu`](crate::observer::EndReason::EndedByFmu)). Any other `fmi2Discard`, `fmi2Error` and `fmi2Fatal`
//! stop the run at `t_k` with the FMU's message, after the observers have been
//! finished. A stop flag (Ctrl-C) and the observers' stop hook
//! ([`Observer::stop_requested`](crate::observer::Observer::stop_requested)) are honoured before the next step.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::error::{Error, Result};
use crate::import::{Fmu, Instance, LogMessage, Value};
use crate::observer::RunSetup;
use crate::scenario::{Scenario, TimeGrid};
use crate::signals::SignalSource;
pub use checkpoint::{InstanceState, SavedStates};
use plan::Plan;

mod checkpoint;
mod exchange;
mod model_exchange;
mod plan;
mod run;

/// The harness version recorded in the MCAP metadata.
pub const HARNESS_VERSION: &str = env!("CARGO_PKG_VERSION");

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
    /// The live instances, parallel to the plan's slaves once running (declared
    /// first, so they are freed first).
    instances: Vec<Instance>,
    /// The wiring, built once.
    plan: Plan,
    /// The signal sources' files once the run has started, as in the plan.
    readers: Vec<Option<SignalSource>>,
    /// The record: every instance's values, then every source's.
    values: Vec<Vec<Value>>,
    /// The solver and event state of every Model Exchange instance, parallel to
    /// `instances` once running.
    me: Vec<Option<model_exchange::MeState>>,
    /// Whether the current point is at an input event of the signal sources.
    input_event: bool,
    /// How many points so far were where a step was cut, off the grid.
    cuts: u64,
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
            .field("grid", &self.plan.grid)
            .field("k", &self.k)
            .finish_non_exhaustive()
    }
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
        let plan = Plan::build(scenario, fmus)?;
        Ok(Simulation {
            values: plan.initial_values.clone(),
            readers: (0..plan.sources.len()).map(|_| None).collect(),
            instances: Vec::with_capacity(plan.slaves.len()),
            me: Vec::new(),
            input_event: false,
            plan,
            cuts: 0,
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
            instances, plan, ..
        } = self;
        drop(instances);
        plan.slaves.into_iter().map(|slave| slave.fmu).collect()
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
                .plan
                .setup
                .instances
                .iter()
                .position(|s| s.name == instance)
                .ok_or_else(|| Error::scenario(item(), format!("no instance `{instance}`")))?;
            let model = &self.plan.setup.instances[i].model_description;
            let (index, var) = model
                .variable(variable)
                .filter(|(_, v)| v.accepts_start_value())
                .ok_or_else(|| {
                    Error::scenario(item(), format!("`{name}` cannot be given a start value"))
                })?;
            let slot = self.plan.setup.instances[i]
                .recorded
                .iter()
                .position(|&r| r == index);
            let elements = self
                .plan
                .slaves
                .get(i)
                .and_then(|slave| slave.elements.get(&index).copied());
            crate::scenario::check_start_value(&item(), name, var, value, elements)?;
            changes.push((
                i,
                var.value_reference,
                var.var_type.kind(),
                slot,
                variable,
                value,
            ));
        }

        let reusable = self.instances.len() == self.plan.slaves.len()
            && self.instances.iter_mut().all(|i| i.reset().is_ok());
        if !reusable {
            self.instances.clear();
        }
        for (i, vr, kind, slot, variable, value) in changes {
            let starts = &mut self.plan.slaves[i].start_values;
            match starts.iter_mut().find(|(v, _, _)| *v == vr) {
                Some(entry) => entry.2 = value.clone(),
                None => starts.push((vr, kind, value.clone())),
            }
            if let Some(slot) = slot {
                self.plan.initial_values[i][slot] = value.clone();
            }
            if let Some(entry) = self.plan.resolved.fmus.get_mut(&self.plan.slaves[i].name) {
                entry
                    .start
                    .insert(variable.to_string(), crate::scenario::value_to_toml(value));
            }
        }
        if !start_values.is_empty() {
            self.plan
                .setup
                .metadata
                .insert("scenario".to_string(), self.plan.resolved.to_toml());
        }
        self.values.clone_from(&self.plan.initial_values);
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
        for reader in &mut self.readers {
            *reader = None;
        }
        self.me.clear();
        self.input_event = false;
        Ok(())
    }

    /// The work of each Model Exchange instance's solver so far, by instance name:
    /// steps and right-hand-side evaluations (empty without such instances).
    pub fn solver_stats(&self) -> Vec<(String, ode_solver::Stats)> {
        self.me
            .iter()
            .zip(&self.plan.slaves)
            .filter_map(|(me, slave)| me.as_ref().map(|me| (slave.name.clone(), me.stats())))
            .collect()
    }

    /// What observers are told at the start.
    pub fn setup(&self) -> &RunSetup {
        &self.plan.setup
    }

    /// The scenario, with its start values resolved (overrides and resets folded in).
    pub fn scenario(&self) -> &Scenario {
        &self.plan.resolved
    }

    /// The time grid.
    pub fn grid(&self) -> TimeGrid {
        self.plan.grid
    }

    /// The index `k` of the current communication point.
    pub fn point_index(&self) -> u64 {
        self.k
    }

    /// The current communication time `t_k`, ns (or, at the last point of a run an
    /// FMU ended, that FMU's last successful time).
    pub fn time_ns(&self) -> i64 {
        match self.off_grid_ns {
            None => self.plan.grid.time_ns(self.k),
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
            .plan
            .setup
            .instances
            .iter()
            .position(|s| s.name == instance)?;
        let slot = self.plan.setup.instances[i].position(variable)?;
        self.values[i].get(slot)
    }
}
