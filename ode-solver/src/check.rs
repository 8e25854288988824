//! Calling the system: its errors wrapped with the time, its panics caught, and what it
//! returns checked for NaN and infinity. Both solvers go through here.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::{Callback, OdeSystem, SolveError};

/// `sys.derivatives(t, x, dx)`, then every `dx[i]` checked to be finite.
pub(crate) fn derivatives<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    x: &[f64],
    dx: &mut [f64],
) -> Result<(), SolveError<S::Error>> {
    // AssertUnwindSafe: after a panic the system is not used again by this call, and the
    // error tells the caller it may be in any state.
    match catch_unwind(AssertUnwindSafe(|| sys.derivatives(t, x, dx))) {
        Ok(Ok(())) => {}
        Ok(Err(source)) => {
            return Err(SolveError::System {
                callback: Callback::Derivatives,
                t,
                source,
            });
        }
        Err(payload) => {
            return Err(SolveError::Panic {
                callback: Callback::Derivatives,
                t,
                message: panic_message(payload.as_ref()),
            });
        }
    }
    match first_non_finite(dx) {
        Some((index, value)) => Err(SolveError::NonFiniteDerivative { index, value, t }),
        None => Ok(()),
    }
}

/// `sys.indicators(t, x, z)`, then every `z[i]` checked to be finite.
pub(crate) fn indicators<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    x: &[f64],
    z: &mut [f64],
) -> Result<(), SolveError<S::Error>> {
    match catch_unwind(AssertUnwindSafe(|| sys.indicators(t, x, z))) {
        Ok(Ok(())) => {}
        Ok(Err(source)) => {
            return Err(SolveError::System {
                callback: Callback::Indicators,
                t,
                source,
            });
        }
        Err(payload) => {
            return Err(SolveError::Panic {
                callback: Callback::Indicators,
                t,
                message: panic_message(payload.as_ref()),
            });
        }
    }
    match first_non_finite(z) {
        Some((index, value)) => Err(SolveError::NonFiniteIndicator { index, value, t }),
        None => Ok(()),
    }
}

/// The first value that is NaN or infinite, with its index.
pub(crate) fn first_non_finite(values: &[f64]) -> Option<(usize, f64)> {
    values
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
}

/// The text of a panic payload: `panic!("...")` gives a `&str` or a `String`.
pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic without a message)".to_owned()
    }
}

/// Refuses a start point that is not finite or has the wrong length.
pub(crate) fn start_point(states: usize, t0: f64, x0: &[f64]) -> Result<(), crate::SetupError> {
    use crate::SetupError;
    if !t0.is_finite() {
        return Err(SetupError::Time(t0));
    }
    if x0.len() != states {
        return Err(SetupError::StateLength {
            states,
            got: x0.len(),
        });
    }
    if let Some((index, value)) = first_non_finite(x0) {
        return Err(SetupError::NonFiniteState {
            index,
            value,
            t: t0,
        });
    }
    Ok(())
}

/// Refuses a system whose sizes differ from the solver's.
pub(crate) fn sizes<S: OdeSystem + ?Sized>(
    sys: &S,
    states: usize,
    indicators: usize,
) -> Result<(), SolveError<S::Error>> {
    if sys.states() != states {
        return Err(SolveError::Size {
            what: "states",
            expected: states,
            got: sys.states(),
        });
    }
    if sys.event_indicators() != indicators {
        return Err(SolveError::Size {
            what: "event indicators",
            expected: indicators,
            got: sys.event_indicators(),
        });
    }
    Ok(())
}

/// Refuses a stop time that is not finite or lies before `time`.
pub(crate) fn stop_time<E: std::error::Error + 'static>(
    time: f64,
    t_stop: f64,
) -> Result<(), SolveError<E>> {
    if t_stop.is_finite() && t_stop >= time {
        Ok(())
    } else {
        Err(SolveError::StopTime { t_stop, time })
    }
}
