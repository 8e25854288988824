//! Model Exchange instances in the master: the FMU's equations integrated by the
//! master, with Euler or CVODE ([`ode_solver`]), between the communication points at
//! which it is exchanged with the others as a Co-Simulation FMU is.
//!
//! # One step, from `t0` to `t1`
//!
//! The solver integrates to the next time event (`nextEventTime`) or `t1`, stopping
//! early at a state event (a sign change of an event indicator: CVODE locates its
//! time, Euler sees it at the end of the step). At every stop the FMU gets the time
//! and the states there (`SetTime`, `SetContinuousStates`), and
//! `CompletedIntegratorStep` when it needs it, which may ask for an event (a step
//! event) or the end of the run. At a time, state or step event:
//!
//! - in a scenario (inputs held over the step, as for a Co-Simulation FMU) the event
//!   is handled inside the step: `EnterEventMode`, the event iteration (discrete
//!   states updated until none is needed, at most [`MAX_EVENT_UPDATES`] times),
//!   `EnterContinuousTimeMode`, the states and nominals read again and the solver
//!   restarted; and the solver is restarted at every communication point too (the
//!   inputs may jump there);
//! - in a single-FMU run the step ends at the event ([`StepEnd::Event`]): the master
//!   records the point before it, handles it ([`MeState::handle_pending`]) and
//!   records the point after it, at the same time, as fmusim and FMPy do.
//!
//! Inputs: a discrete input can only be set in Event Mode. The master enters it
//! before the exchange at a point where such inputs change ([`MeState::enter_event_mode`])
//! and runs the event iteration after it ([`MeState::leave_event_mode`]); after
//! `ExitInitializationMode` an instance is in Event Mode already, so the first point's
//! exchange is followed by the initial event iteration. In a single-FMU run the
//! continuous inputs from signal files are also set at every time the solver evaluates
//! the FMU ([`ContinuousInputs`]).
//!
//! An FMU without states or event indicators (Stair) needs no solver: its steps go
//! from event to event.

use ode_solver::{Cvode, CvodeOptions, Euler, Integrate, OdeSystem, Outcome, SolveError};

use crate::error::{Error, Result};
use crate::import::{Instance, ModelDescription};
use crate::scenario::{SolverKind, SolverSettings};

/// A time in seconds as whole nanoseconds (saturated beyond the range).
fn ns(t: f64) -> i64 {
    crate::time::nearest_nanos(t).unwrap_or(if t > 0.0 { i64::MAX } else { i64::MIN })
}

/// The most discrete-state updates of one event iteration.
pub(crate) const MAX_EVENT_UPDATES: usize = 1000;

/// Sets an instance's continuous inputs at time `t` (seconds): a single-FMU run's
/// signal files, interpolated at every time the solver evaluates the FMU.
pub(super) trait ContinuousInputs {
    /// Sets the inputs at `t`.
    fn set_at(&mut self, instance: &mut Instance, t: f64) -> Result<()>;

    /// The next time after `t_ns` at which a file has a row: the solver stops there, so
    /// that it never evaluates the FMU before a row it has passed.
    fn next_row_ns(&self, t_ns: i64) -> Option<i64>;
}

/// A Model Exchange instance as the solver sees it.
struct FmuOde<'a> {
    instance: &'a mut Instance,
    states: usize,
    indicators: usize,
    inputs: Option<&'a mut dyn ContinuousInputs>,
}

impl FmuOde<'_> {
    /// The FMU at `(t, x)`, with its inputs at `t`.
    fn set(&mut self, t: f64, x: &[f64]) -> Result<()> {
        self.instance.set_time(t)?;
        if let Some(inputs) = self.inputs.as_deref_mut() {
            inputs.set_at(self.instance, t)?;
        }
        if self.states > 0 {
            self.instance.set_continuous_states(x)?;
        }
        Ok(())
    }
}

impl OdeSystem for FmuOde<'_> {
    type Error = Error;

    fn states(&self) -> usize {
        self.states
    }

    fn event_indicators(&self) -> usize {
        self.indicators
    }

    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        self.set(t, x)?;
        Ok(self.instance.get_derivatives(dx)?)
    }

    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<()> {
        self.set(t, x)?;
        Ok(self.instance.get_event_indicators(z)?)
    }
}

/// Either solver, behind one type.
type BoxedSolver = Box<dyn for<'a> Integrate<FmuOde<'a>> + Send>;

/// How a step of a Model Exchange instance ended.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum StepEnd {
    /// It reached the end of the step.
    Reached,
    /// A single-FMU run's step stopped at a time, state or step event at this time,
    /// not yet handled.
    Event(f64),
    /// The FMU asked to end the run at this time.
    Ended {
        /// The time, seconds.
        time: f64,
        /// How it asked.
        signal: &'static str,
    },
}

/// The solver and event state of one Model Exchange instance.
pub(super) struct MeState {
    settings: SolverSettings,
    /// The instance's name, the names of its states and of its event indicators'
    /// variables, for messages.
    name: String,
    state_names: Vec<String>,
    states: usize,
    indicators: usize,
    needs_completed_step: bool,
    /// Made at the first event iteration, when the nominals are known; `None` for an
    /// FMU without states and event indicators, which needs none.
    solver: Option<BoxedSolver>,
    x: Vec<f64>,
    /// `nextEventTime`, when the FMU has one.
    next_time_event: Option<f64>,
    /// Whether the instance is in Event Mode (after initialization, and between
    /// [`enter_event_mode`](Self::enter_event_mode) and
    /// [`leave_event_mode`](Self::leave_event_mode)).
    in_event_mode: bool,
    /// A single-FMU run's event, found and recorded before but not yet handled.
    pending: Option<f64>,
}

impl MeState {
    /// The state of instance `name` of the FMU `md`, just initialized (in Event Mode).
    pub(super) fn new(name: &str, md: &ModelDescription, settings: SolverSettings) -> MeState {
        let state_names = md
            .derivatives
            .iter()
            .map(|u| {
                md.variables[u.variable].derivative.map_or_else(
                    || md.variables[u.variable].name.clone(),
                    |s| md.variables[s].name.clone(),
                )
            })
            .collect::<Vec<_>>();
        MeState {
            settings,
            name: name.to_string(),
            states: state_names.len(),
            state_names,
            indicators: md.number_of_event_indicators,
            needs_completed_step: md
                .model_exchange
                .as_ref()
                .is_some_and(|me| me.needs_completed_integrator_step),
            solver: None,
            x: Vec::new(),
            next_time_event: None,
            in_event_mode: true,
            pending: None,
        }
    }

    /// Whether the instance is in Event Mode, where its discrete inputs may be set.
    pub(super) fn in_event_mode(&self) -> bool {
        self.in_event_mode
    }

    /// Whether an event found at the end of the last step awaits handling.
    pub(super) fn has_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// The solver's work so far: right-hand-side evaluations and steps.
    pub(super) fn stats(&self) -> ode_solver::Stats {
        self.solver.as_ref().map(|s| s.stats()).unwrap_or_default()
    }

    /// After the instance's state was restored (saved in Continuous-Time Mode at `time`):
    /// an event iteration, for the next event time, and the solver restarted.
    pub(super) fn restored(&mut self, instance: &mut Instance, time: f64) -> Result<()> {
        self.in_event_mode = false;
        self.pending = None;
        self.enter_event_mode(instance)?;
        // A state saved just before its run ended is not resumed past that end.
        self.leave_event_mode(instance, time).map(|_| ())
    }

    /// `EnterEventMode`, unless the instance is in it already.
    pub(super) fn enter_event_mode(&mut self, instance: &mut Instance) -> Result<()> {
        if !self.in_event_mode {
            instance.enter_event_mode()?;
            self.in_event_mode = true;
        }
        Ok(())
    }

    /// The event iteration at `time`, `EnterContinuousTimeMode`, and the solver
    /// (re)started from the states the FMU has now. Nothing if the instance is not in
    /// Event Mode. Returns the end of the run if the FMU asks for it.
    pub(super) fn leave_event_mode(
        &mut self,
        instance: &mut Instance,
        time: f64,
    ) -> Result<Option<StepEnd>> {
        if !self.in_event_mode {
            return Ok(None);
        }
        let info = instance
            .iterate_events(MAX_EVENT_UPDATES)
            .map_err(|e| match e {
                crate::import::Error::EventIteration { call, updates, .. } => self.failure(
                    time,
                    format!("the event iteration did not settle after {updates} {call} calls"),
                ),
                other => Error::Import(other),
            })?;
        if info.terminate_simulation {
            return Ok(Some(StepEnd::Ended {
                time,
                signal: "terminateSimulation in the event iteration",
            }));
        }
        if let Some(next) = info.next_event_time
            && (!next.is_finite() || ns(next) < ns(time))
        {
            return Err(self.failure(time, format!("its next event time {next} s is in the past")));
        }
        self.next_time_event = info.next_event_time;
        instance.enter_continuous_time_mode()?;
        self.in_event_mode = false;
        self.restart(instance, time).map(|()| None)
    }

    /// Reads the states (and, for a new solver, the nominals) and restarts the solver at
    /// `time`.
    fn restart(&mut self, instance: &mut Instance, time: f64) -> Result<()> {
        if self.states == 0 && self.indicators == 0 {
            return Ok(());
        }
        self.x.resize(self.states, 0.0);
        if self.states > 0 {
            instance.get_continuous_states(&mut self.x)?;
        }
        if self.solver.is_none() {
            self.solver = Some(self.make_solver(instance)?);
        }
        let solver = self.solver.as_mut().expect("made above");
        solver
            .reset(time, &self.x)
            .map_err(|e| Error::ModelExchange {
                instance: self.name.clone(),
                time_ns: ns(time),
                message: format!("the solver cannot start: {e}"),
            })
    }

    /// The solver of the settings, for this instance's states and indicators.
    fn make_solver(&self, instance: &mut Instance) -> Result<BoxedSolver> {
        let s = &self.settings;
        let setup = |e: ode_solver::SetupError| Error::ModelExchange {
            instance: self.name.clone(),
            time_ns: 0,
            message: format!("the {} solver cannot be set up: {e}", s.kind.as_str()),
        };
        Ok(match s.kind {
            SolverKind::Euler => {
                Box::new(Euler::new(self.states, self.indicators, s.step).map_err(setup)?)
            }
            SolverKind::Cvode => {
                let atol = match s.atol {
                    Some(atol) => vec![atol; self.states],
                    None => {
                        let mut nominals = vec![1.0; self.states];
                        if self.states > 0 {
                            instance.get_nominals_of_continuous_states(&mut nominals)?;
                        }
                        nominals.iter().map(|n| n.abs() * s.rtol).collect()
                    }
                };
                let options = CvodeOptions::new(s.rtol, atol).with_max_step(s.max_step);
                Box::new(Cvode::new(self.states, self.indicators, &options).map_err(setup)?)
            }
        })
    }

    /// Handles the event of the last step of a single-FMU run (recorded before it): Event
    /// Mode, the event iteration, Continuous-Time Mode.
    pub(super) fn handle_pending(&mut self, instance: &mut Instance) -> Result<Option<StepEnd>> {
        let Some(time) = self.pending.take() else {
            return Ok(None);
        };
        self.enter_event_mode(instance)?;
        self.leave_event_mode(instance, time)
    }

    /// One step from `t0` to `t1` (seconds; `t1_ns` its nanoseconds), see the [module
    /// documentation](self). `single`: a single-FMU run, whose events end the step and
    /// whose solver is not restarted at communication points.
    pub(super) fn step(
        &mut self,
        instance: &mut Instance,
        (t0, t1, t1_ns): (f64, f64, i64),
        mut inputs: Option<&mut dyn ContinuousInputs>,
        single: bool,
    ) -> Result<StepEnd> {
        if !single {
            // The inputs may have jumped at t0: the solver starts afresh.
            self.restart(instance, t0)?;
        }
        let mut t = t0;
        loop {
            // A time event at the end of the step ends it there, as an event (in a
            // single-FMU run its point before the event is then recorded once).
            let time_event = self.next_time_event.filter(|&te| ns(te) <= t1_ns);
            let mut target = time_event.unwrap_or(t1);
            // Never before a row of an input file that the step has passed.
            let row = inputs.as_deref().and_then(|i| i.next_row_ns(ns(t)));
            let at_row = row.filter(|&r| self.settings.kind == SolverKind::Cvode && r < ns(target));
            if let Some(r) = at_row {
                target = crate::time::to_seconds(r);
            }
            let outcome = match self.solver.as_mut() {
                Some(solver) => {
                    let mut ode = FmuOde {
                        instance: &mut *instance,
                        states: self.states,
                        indicators: self.indicators,
                        // A shorter-lived view of the inputs, for this call only.
                        inputs: inputs
                            .as_deref_mut()
                            .map(|i| i as &mut dyn ContinuousInputs),
                    };
                    let outcome = solver.integrate_to(&mut ode, target);
                    outcome.map_err(|e| self.solve_error(e))?
                }
                None => Outcome::Reached { time: target },
            };
            let time = outcome.time();
            instance.set_time(time)?;
            if let Some(solver) = &self.solver
                && self.states > 0
            {
                instance.set_continuous_states(solver.state())?;
            }
            if let Some(inputs) = inputs.as_deref_mut() {
                inputs.set_at(instance, time)?;
            }
            let (step_event, terminate) = if self.needs_completed_step {
                instance.completed_integrator_step()?
            } else {
                (false, false)
            };
            if terminate {
                return Ok(StepEnd::Ended {
                    time,
                    signal: "terminateSimulation in CompletedIntegratorStep",
                });
            }
            let reached_time_event =
                time_event.is_some_and(|te| at_row.is_none() && ns(te) <= ns(time));
            if reached_time_event || outcome.is_state_event() || step_event {
                if single {
                    self.pending = Some(time);
                    return Ok(StepEnd::Event(time));
                }
                instance.enter_event_mode()?;
                self.in_event_mode = true;
                if let Some(end) = self.leave_event_mode(instance, time)? {
                    return Ok(end);
                }
            }
            if ns(time) >= t1_ns {
                return Ok(StepEnd::Reached);
            }
            t = time;
        }
    }

    /// The error of a failing solver, naming the instance, the time and the cause.
    fn solve_error(&self, e: SolveError<Error>) -> Error {
        let name = |i: usize| {
            self.state_names
                .get(i)
                .map_or_else(|| format!("state {i}"), |n| format!("`{n}`"))
        };
        let (t, message) = match e {
            SolveError::System { t, source, .. } => return source.at_time(ns(t)),
            SolveError::NonFiniteDerivative { index, value, t } => {
                (t, format!("the derivative of {} is {value}", name(index)))
            }
            SolveError::NonFiniteIndicator { index, value, t } => {
                (t, format!("event indicator {index} is {value}"))
            }
            SolveError::NonFiniteState { index, value, t } => {
                (t, format!("{} became {value}", name(index)))
            }
            SolveError::Panic { t, message, .. } => {
                (t, format!("evaluating it panicked: {message}"))
            }
            SolveError::Cvode {
                t, name, message, ..
            } => (
                t,
                format!(
                    "CVODE failed: {name}{}",
                    message.map(|m| format!(" ({m})")).unwrap_or_default()
                ),
            ),
            other => (
                self.solver.as_ref().map_or(0.0, |s| s.time()),
                other.to_string(),
            ),
        };
        self.failure(t, message)
    }

    fn failure(&self, time: f64, message: String) -> Error {
        Error::ModelExchange {
            instance: self.name.clone(),
            time_ns: ns(time),
            message,
        }
    }
}
