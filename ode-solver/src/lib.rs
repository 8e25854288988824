//! ODE solvers for running Model Exchange FMUs, with no knowledge of FMI.
//!
//! A model is an [`OdeSystem`]: continuous states `x` with derivatives `ẋ = f(t, x)`,
//! and event indicators `z = g(t, x)` whose sign changes are state events. Two solvers
//! integrate it:
//!
//! - [`Euler`]: explicit Euler with a fixed step. A state event is seen at the end of
//!   the step in which an indicator changes sign (no root location), as fmusim does.
//! - `Cvode` (feature `cvode`, on by default): SUNDIALS CVODE, variable-order BDF with
//!   Newton iterations and a dense linear solver, locating the roots of the indicators.
//!
//! Both implement [`Solver`] and [`Integrate`]. The master's loop is:
//!
//! 1. [`Solver::reset`] at `(t0, x0)`: at the start, after every event (the states may
//!    have jumped), and at every communication point where other models change the
//!    inputs.
//! 2. [`Integrate::integrate_to`] `t_stop`: the solver advances to `t_stop` exactly, or
//!    stops earlier at a state event, and reports which ([`Outcome`]).
//!    [`Solver::state`] is then the state at [`Solver::time`]. Neither solver ever
//!    evaluates the system beyond `t_stop`.
//!
//! The system's last evaluation may have been at a trial point (a Newton iterate, a
//! difference quotient, a root search): after `integrate_to`, an FMU's states and time
//! are to be set from [`Solver::state`] and [`Solver::time`], as fmusim does after its
//! solver step.
//!
//! Every value the system returns is checked: a non-finite derivative or indicator is
//! an error naming the state or indicator and the time. An error of the system itself
//! comes back as [`SolveError::System`] with the system's own error inside, and a panic
//! in the system becomes [`SolveError::Panic`] (it never unwinds through C).
#![deny(unsafe_code)]
#![warn(missing_docs)]

mod check;
#[cfg(feature = "cvode")]
mod cvode;
mod error;
mod euler;

#[cfg(feature = "cvode")]
pub use cvode::{Cvode, CvodeOptions};
pub use error::{Callback, SetupError, SolveError};
pub use euler::Euler;

/// A system of ordinary differential equations with event indicators: what a Model
/// Exchange FMU instance looks like to a solver.
///
/// The solver calls [`derivatives`](Self::derivatives) and
/// [`indicators`](Self::indicators) at the times and states it chooses, never beyond
/// the `t_stop` of the current [`Integrate::integrate_to`]. Calls may come at trial
/// states that are not on the final solution (Newton iterations, difference-quotient
/// Jacobians, root search); the system keeps no memory of them.
pub trait OdeSystem {
    /// What a failing evaluation returns; it reaches the caller inside
    /// [`SolveError::System`].
    type Error: std::error::Error + 'static;

    /// The number of continuous states (may be zero).
    fn states(&self) -> usize;

    /// The number of event indicators (may be zero).
    fn event_indicators(&self) -> usize;

    /// Writes `ẋ = f(t, x)` into `dx` (`dx.len() == x.len() == self.states()`).
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;

    /// Writes the event indicators `z = g(t, x)` into `z`
    /// (`z.len() == self.event_indicators()`). Only called when there are indicators.
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Self::Error>;
}

/// How an event indicator crossed zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// From negative (or, for Euler, zero) to positive.
    Rising,
    /// From positive to negative (or, for Euler, zero).
    Falling,
}

/// One event indicator that crossed zero at a state event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Crossing {
    /// The index of the indicator, as in [`OdeSystem::indicators`].
    pub indicator: usize,
    /// Which way it went.
    pub direction: Direction,
}

/// Where [`Integrate::integrate_to`] stopped. In both cases [`Solver::state`] holds
/// the state at that time.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// `t_stop` was reached (`time == t_stop`, exactly).
    Reached {
        /// `t_stop`.
        time: f64,
    },
    /// A state event: one or more event indicators crossed zero at `time`
    /// (`time <= t_stop`).
    StateEvent {
        /// The time of the event: the located root (CVODE), or the end of the step in
        /// which the sign changed (Euler).
        time: f64,
        /// The indicators that crossed, in increasing index order; never empty.
        crossings: Vec<Crossing>,
    },
}

impl Outcome {
    /// The time the solver stopped at.
    pub fn time(&self) -> f64 {
        match self {
            Outcome::Reached { time } | Outcome::StateEvent { time, .. } => *time,
        }
    }

    /// Whether this is a state event.
    pub fn is_state_event(&self) -> bool {
        matches!(self, Outcome::StateEvent { .. })
    }
}

/// Work counters, summed over all resets since the solver was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Steps taken (for CVODE: internal steps accepted).
    pub steps: u64,
    /// Calls of [`OdeSystem::derivatives`], including those CVODE makes for its
    /// difference-quotient Jacobian.
    pub rhs_evals: u64,
    /// Calls of [`OdeSystem::indicators`].
    pub root_evals: u64,
    /// Jacobian evaluations (always 0 for Euler).
    pub jacobian_evals: u64,
    /// Steps rejected by the local error test (always 0 for Euler).
    pub error_test_failures: u64,
    /// Calls of [`Solver::reset`].
    pub resets: u64,
}

/// What every solver offers apart from integrating: being (re)started at a point, and
/// telling where it is.
pub trait Solver {
    /// (Re)starts the solver at time `t0` with state `x0`, forgetting its history (step
    /// size, order, the previous signs of the indicators): call it at the start, after
    /// every event and at every communication point where the inputs change.
    fn reset(&mut self, t0: f64, x0: &[f64]) -> Result<(), SetupError>;

    /// The current time: that of the last reset or of the last outcome.
    fn time(&self) -> f64;

    /// The state at [`time`](Self::time).
    fn state(&self) -> &[f64];

    /// The work done so far.
    fn stats(&self) -> Stats;
}

/// Integrating an [`OdeSystem`] of type `S`.
///
/// Generic over the system rather than the method, so that a master can hold a
/// `Box<dyn Integrate<ItsSystem>>` and choose the solver at run time.
pub trait Integrate<S: OdeSystem + ?Sized>: Solver {
    /// Advances from [`Solver::time`] to `t_stop`, or to the first state event before
    /// it. The system is never evaluated beyond `t_stop`. With `t_stop` equal to the
    /// current time it returns [`Outcome::Reached`] at once, evaluating nothing.
    ///
    /// After an error the solver's state is that of the failure (the time in the error,
    /// at best): [`Solver::reset`] it before integrating again.
    fn integrate_to(&mut self, sys: &mut S, t_stop: f64) -> Result<Outcome, SolveError<S::Error>>;
}
