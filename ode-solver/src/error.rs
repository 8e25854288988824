//! The crate's errors: [`SetupError`] for options and (re)starts, [`SolveError`] for
//! integrating. Every variant renders as one line that names what went wrong and
//! where, so that a command line can print `error: {err}`.

use std::fmt;

/// Which of the system's functions a [`SolveError`] comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Callback {
    /// [`OdeSystem::derivatives`](crate::OdeSystem::derivatives).
    Derivatives,
    /// [`OdeSystem::indicators`](crate::OdeSystem::indicators).
    Indicators,
}

impl fmt::Display for Callback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Callback::Derivatives => "the derivatives",
            Callback::Indicators => "the event indicators",
        })
    }
}

/// Options refused when a solver is made, a (re)start refused, or CVODE failing to set
/// itself up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    /// The Euler step is zero, negative or not finite.
    #[error("the Euler step must be finite and greater than zero, not {0}")]
    Step(f64),

    /// The relative tolerance is zero, negative or not finite.
    #[error("the relative tolerance must be finite and greater than zero, not {0}")]
    RelativeTolerance(f64),

    /// An absolute tolerance is zero, negative or not finite.
    #[error(
        "the absolute tolerance of state {index} must be finite and greater than zero, not {value}"
    )]
    AbsoluteTolerance {
        /// The state it belongs to.
        index: usize,
        /// The value given.
        value: f64,
    },

    /// There is not one absolute tolerance per state.
    #[error("{got} absolute tolerances for {states} states: give one per state")]
    AbsoluteToleranceCount {
        /// The number of states.
        states: usize,
        /// The number of tolerances given.
        got: usize,
    },

    /// The maximum step is zero, negative or not finite.
    #[error("the maximum step must be finite and greater than zero, not {0}")]
    MaxStep(f64),

    /// The maximum number of steps per call is zero.
    #[error("the maximum number of steps per call must be at least 1")]
    MaxSteps,

    /// A start state has the wrong length.
    #[error("a start state of {got} values for a solver of {states} states")]
    StateLength {
        /// The solver's number of states.
        states: usize,
        /// The length given.
        got: usize,
    },

    /// A start time that is not finite.
    #[error("the start time must be finite, not {0}")]
    Time(f64),

    /// A start state with a value that is not finite.
    #[error("state {index} is {value} at the start time {t}")]
    NonFiniteState {
        /// The state.
        index: usize,
        /// Its value.
        value: f64,
        /// The start time.
        t: f64,
    },

    /// CVODE failed while being set up or restarted.
    #[error("{function} failed: {name} ({flag}){}", message_suffix(message))]
    Cvode {
        /// The SUNDIALS function that failed.
        function: &'static str,
        /// Its return flag.
        flag: i32,
        /// The flag's name (`CVodeGetReturnFlagName`).
        name: String,
        /// CVODE's own message, if it gave one.
        message: Option<String>,
    },
}

/// Integration failing.
#[derive(Debug, thiserror::Error)]
pub enum SolveError<E: std::error::Error + 'static> {
    /// The system returned an error; it is inside, as the system returned it.
    #[error("{callback} failed at t = {t}: {source}")]
    System {
        /// Which function failed.
        callback: Callback,
        /// The time it was called at.
        t: f64,
        /// The system's error.
        #[source]
        source: E,
    },

    /// The system panicked; the panic was caught at the solver's boundary.
    #[error("{callback} panicked at t = {t}: {message}")]
    Panic {
        /// Which function panicked.
        callback: Callback,
        /// The time it was called at.
        t: f64,
        /// The panic's message, if it had one of text.
        message: String,
    },

    /// A derivative that is NaN or infinite.
    #[error("the derivative of state {index} is {value} at t = {t}")]
    NonFiniteDerivative {
        /// The state.
        index: usize,
        /// The value returned.
        value: f64,
        /// The time.
        t: f64,
    },

    /// An event indicator that is NaN or infinite.
    #[error("event indicator {index} is {value} at t = {t}")]
    NonFiniteIndicator {
        /// The indicator.
        index: usize,
        /// The value returned.
        value: f64,
        /// The time.
        t: f64,
    },

    /// A state that became NaN or infinite (an overflow of the solution).
    #[error("state {index} became {value} at t = {t}")]
    NonFiniteState {
        /// The state.
        index: usize,
        /// Its value.
        value: f64,
        /// The time.
        t: f64,
    },

    /// `integrate_to` before the first `reset`.
    #[error("the solver has no start point: call reset(t0, x0) before integrate_to")]
    NotStarted,

    /// A stop time before the current time, or not finite.
    #[error("cannot integrate to t = {t_stop} from t = {time}")]
    StopTime {
        /// The stop time asked for.
        t_stop: f64,
        /// The solver's time.
        time: f64,
    },

    /// The system's size differs from the solver's.
    #[error("the system has {got} {what}, the solver was made for {expected}")]
    Size {
        /// "states" or "event indicators".
        what: &'static str,
        /// The solver's number.
        expected: usize,
        /// The system's number.
        got: usize,
    },

    /// CVODE gave up (too much work, repeated error-test or convergence failures, ...).
    #[error("CVODE failed at t = {t}: {name} ({flag}){}", message_suffix(message))]
    Cvode {
        /// CVODE's return flag.
        flag: i32,
        /// The flag's name (`CVodeGetReturnFlagName`).
        name: String,
        /// The time CVODE had reached.
        t: f64,
        /// CVODE's own message, if it gave one.
        message: Option<String>,
    },

    /// CVODE failing in a call other than `CVode` itself (setting the stop time, reading
    /// the roots).
    #[error(transparent)]
    Setup(#[from] SetupError),
}

fn message_suffix(message: &Option<String>) -> String {
    match message {
        Some(m) => format!(": {m}"),
        None => String::new(),
    }
}
