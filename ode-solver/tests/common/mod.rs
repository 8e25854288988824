//! Test problems with known solutions, and systems that misbehave on purpose.
#![allow(dead_code)]

use std::fmt;

use ode_solver::{Callback, Integrate, OdeSystem, SolveError};

/// The error the test systems return.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "model error: {}", self.0)
    }
}

impl std::error::Error for ModelError {}

/// `x' = -x`: `x(t) = x0·e^{-(t - t0)}`.
pub struct Decay;

impl OdeSystem for Decay {
    type Error = ModelError;
    fn states(&self) -> usize {
        1
    }
    fn event_indicators(&self) -> usize {
        0
    }
    fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        dx[0] = -x[0];
        Ok(())
    }
    fn indicators(&mut self, _t: f64, _x: &[f64], _z: &mut [f64]) -> Result<(), ModelError> {
        unreachable!("no indicators")
    }
}

/// Van der Pol: `x0' = x1`, `x1' = mu (1 - x0²) x1 - x0`.
pub struct VanDerPol {
    pub mu: f64,
}

impl OdeSystem for VanDerPol {
    type Error = ModelError;
    fn states(&self) -> usize {
        2
    }
    fn event_indicators(&self) -> usize {
        0
    }
    fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        dx[0] = x[1];
        dx[1] = self.mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
        Ok(())
    }
    fn indicators(&mut self, _t: f64, _x: &[f64], _z: &mut [f64]) -> Result<(), ModelError> {
        unreachable!("no indicators")
    }
}

pub const G: f64 = 9.81;

/// A falling ball: `h' = v`, `v' = -g`. Indicator 0 is the height `h`; with
/// `watch_half`, indicator 1 is `0.5 - h`, which rises when the ball passes 0.5.
/// `max_t` is the latest time it was evaluated at.
pub struct Ball {
    pub watch_half: bool,
    pub max_t: f64,
}

impl Ball {
    pub fn new() -> Ball {
        Ball {
            watch_half: false,
            max_t: f64::NEG_INFINITY,
        }
    }
}

impl OdeSystem for Ball {
    type Error = ModelError;
    fn states(&self) -> usize {
        2
    }
    fn event_indicators(&self) -> usize {
        if self.watch_half { 2 } else { 1 }
    }
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        self.max_t = self.max_t.max(t);
        dx[0] = x[1];
        dx[1] = -G;
        Ok(())
    }
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ModelError> {
        self.max_t = self.max_t.max(t);
        z[0] = x[0];
        if self.watch_half {
            z[1] = 0.5 - x[0];
        }
        Ok(())
    }
}

/// `x' = A x` with eigenvalues -1 and -1000 (eigenvectors (1, 1) and (1, -1)):
/// from (2, 0), `x(t) = e^{-t} (1, 1) + e^{-1000 t} (1, -1)`.
pub struct StiffLinear;

impl StiffLinear {
    pub fn exact(t: f64) -> [f64; 2] {
        let (slow, fast) = ((-t).exp(), (-1000.0 * t).exp());
        [slow + fast, slow - fast]
    }
}

impl OdeSystem for StiffLinear {
    type Error = ModelError;
    fn states(&self) -> usize {
        2
    }
    fn event_indicators(&self) -> usize {
        0
    }
    fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        dx[0] = -500.5 * x[0] + 499.5 * x[1];
        dx[1] = 499.5 * x[0] - 500.5 * x[1];
        Ok(())
    }
    fn indicators(&mut self, _t: f64, _x: &[f64], _z: &mut [f64]) -> Result<(), ModelError> {
        unreachable!("no indicators")
    }
}

/// How a [`Faulty`] system misbehaves once `t >= from`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// Derivative 1 is NaN.
    NanDerivative,
    /// Derivative 0 is +infinity.
    InfiniteDerivative,
    /// Indicator 0 is NaN.
    NanIndicator,
    /// `derivatives` returns an error.
    DerivativeError,
    /// `indicators` returns an error.
    IndicatorError,
    /// `derivatives` panics.
    DerivativePanic,
    /// `indicators` panics.
    IndicatorPanic,
}

/// Decay in two states with one indicator (`x0 + 1`, never zero), that misbehaves from
/// `from` on.
pub struct Faulty {
    pub fault: Fault,
    pub from: f64,
}

impl OdeSystem for Faulty {
    type Error = ModelError;
    fn states(&self) -> usize {
        2
    }
    fn event_indicators(&self) -> usize {
        1
    }
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        dx[0] = -x[0];
        dx[1] = -2.0 * x[1];
        if t >= self.from {
            match self.fault {
                Fault::NanDerivative => dx[1] = f64::NAN,
                Fault::InfiniteDerivative => dx[0] = f64::INFINITY,
                Fault::DerivativeError => return Err(ModelError(format!("no derivatives at {t}"))),
                Fault::DerivativePanic => panic!("derivatives exploded at {t}"),
                _ => {}
            }
        }
        Ok(())
    }
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ModelError> {
        z[0] = x[0] + 1.0;
        if t >= self.from {
            match self.fault {
                Fault::NanIndicator => z[0] = f64::NAN,
                Fault::IndicatorError => return Err(ModelError(format!("no indicators at {t}"))),
                Fault::IndicatorPanic => panic!("indicators exploded at {t}"),
                _ => {}
            }
        }
        Ok(())
    }
}

/// No states; one indicator `t - at`, which rises at `at`.
pub struct Clock {
    pub at: f64,
}

impl OdeSystem for Clock {
    type Error = ModelError;
    fn states(&self) -> usize {
        0
    }
    fn event_indicators(&self) -> usize {
        1
    }
    fn derivatives(&mut self, _t: f64, _x: &[f64], _dx: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ModelError> {
        assert!(x.is_empty(), "a system without states gets no state");
        z[0] = t - self.at;
        Ok(())
    }
}

/// The first bounce of a ball dropped from `h0`: `sqrt(2 h0 / g)`.
pub fn fall_time(h0: f64) -> f64 {
    (2.0 * h0 / G).sqrt()
}

/// What `solver` reports integrating a [`Faulty`] system with `fault` from time `from`,
/// started at t = 0 with both states 1, up to t = 10.
pub fn run_faulty(
    solver: &mut impl Integrate<Faulty>,
    fault: Fault,
    from: f64,
) -> SolveError<ModelError> {
    solver.reset(0.0, &[1.0, 1.0]).unwrap();
    solver
        .integrate_to(&mut Faulty { fault, from }, 10.0)
        .expect_err("the fault must stop the run")
}

/// The faults that every solver reports alike, through `run` (a solver integrating a
/// [`Faulty`] system with `fault` from time `from`): an infinite derivative at the
/// first call, a NaN indicator, an indicator's error, and a panic in either callback.
pub fn faults_are_errors(run: impl Fn(Fault, f64) -> SolveError<ModelError>) {
    let err = run(Fault::InfiniteDerivative, 0.0);
    assert!(
        matches!(
            err,
            SolveError::NonFiniteDerivative {
                index: 0,
                t: 0.0,
                value: f64::INFINITY
            }
        ),
        "{err:?}"
    );
    let err = run(Fault::NanIndicator, 0.3);
    assert!(
        matches!(err, SolveError::NonFiniteIndicator { index: 0, t, .. } if t >= 0.3),
        "{err:?}"
    );
    let err = run(Fault::IndicatorError, 0.2);
    assert!(
        matches!(&err, SolveError::System { callback: Callback::Indicators, source, .. } if source.0.starts_with("no indicators")),
        "{err:?}"
    );
    let err = run(Fault::DerivativePanic, 0.2);
    assert!(
        matches!(&err, SolveError::Panic { callback: Callback::Derivatives, message, .. } if message.starts_with("derivatives exploded")),
        "{err:?}"
    );
    let err = run(Fault::IndicatorPanic, 0.0);
    assert!(
        matches!(
            &err,
            SolveError::Panic {
                callback: Callback::Indicators,
                t: 0.0,
                ..
            }
        ),
        "{err:?}"
    );
}
