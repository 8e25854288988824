//! Explicit Euler with a fixed step, as fmusim runs Model Exchange FMUs.

use crate::{
    Crossing, Direction, Integrate, OdeSystem, Outcome, SetupError, SolveError, Solver, Stats,
    check,
};

/// A step end closer than this many steps to `t_stop` is taken to be `t_stop`, so that
/// rounding in `t0 + k·h` never leaves a sliver of a step before it.
const SAME_TIME: f64 = 1e-9;

/// Explicit (forward) Euler: `x(t + h) = x(t) + h·f(t, x(t))`.
///
/// The steps lie on the grid `t0 + k·step` of the last [`reset`](Solver::reset)
/// (computed as a product, not accumulated); a step that would pass `t_stop` is
/// shortened to end on it exactly, and the grid goes on from there at the next call.
///
/// After each step the event indicators are evaluated at the new point and compared
/// with their values at the previous step end, with fmusim's rule: a state event when
/// one goes from `<= 0` to `> 0` ([`Direction::Rising`]) or from `> 0` to `<= 0`
/// ([`Direction::Falling`]). The event is reported at the end of that step, with no
/// root location. The indicators at the start point are evaluated before the first
/// step after a reset, so a reset never reports an event of its own (fmusim's C
/// master starts from zeros there and can report one at its first step; FMPy
/// evaluates them, as here).
#[derive(Debug, Clone)]
pub struct Euler {
    step: f64,
    indicators: usize,
    /// The time of the last reset: the origin of the step grid.
    origin: f64,
    /// Grid steps completed since `origin`.
    k: u64,
    time: f64,
    x: Vec<f64>,
    dx: Vec<f64>,
    z: Vec<f64>,
    /// The indicators at the last step end, once known.
    previous_z: Option<Vec<f64>>,
    started: bool,
    stats: Stats,
}

impl Euler {
    /// A solver for systems of `states` states and `indicators` event indicators, with
    /// the fixed step `step` (finite and positive).
    pub fn new(states: usize, indicators: usize, step: f64) -> Result<Euler, SetupError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(SetupError::Step(step));
        }
        Ok(Euler {
            step,
            indicators,
            origin: 0.0,
            k: 0,
            time: 0.0,
            x: vec![0.0; states],
            dx: vec![0.0; states],
            z: vec![0.0; indicators],
            previous_z: None,
            started: false,
            stats: Stats::default(),
        })
    }

    /// The fixed step.
    pub fn step(&self) -> f64 {
        self.step
    }
}

impl Solver for Euler {
    fn reset(&mut self, t0: f64, x0: &[f64]) -> Result<(), SetupError> {
        check::start_point(self.x.len(), t0, x0)?;
        self.origin = t0;
        self.k = 0;
        self.time = t0;
        self.x.copy_from_slice(x0);
        self.previous_z = None;
        self.started = true;
        self.stats.resets += 1;
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn state(&self) -> &[f64] {
        &self.x
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

impl<S: OdeSystem + ?Sized> Integrate<S> for Euler {
    fn integrate_to(&mut self, sys: &mut S, t_stop: f64) -> Result<Outcome, SolveError<S::Error>> {
        if !self.started {
            return Err(SolveError::NotStarted);
        }
        check::sizes(sys, self.x.len(), self.indicators)?;
        check::stop_time(self.time, t_stop)?;
        if t_stop == self.time {
            return Ok(Outcome::Reached { time: t_stop });
        }

        if self.indicators > 0 && self.previous_z.is_none() {
            let mut z0 = vec![0.0; self.indicators];
            self.stats.root_evals += 1;
            check::indicators(sys, self.time, &self.x, &mut z0)?;
            self.previous_z = Some(z0);
        }

        while self.time < t_stop {
            let grid_next = self.origin + (self.k + 1) as f64 * self.step;
            let near_stop = self.step * SAME_TIME;
            let t_next = if grid_next >= t_stop - near_stop {
                if grid_next <= t_stop + near_stop {
                    self.k += 1;
                }
                t_stop
            } else {
                self.k += 1;
                grid_next
            };
            let h = t_next - self.time;

            self.stats.rhs_evals += 1;
            check::derivatives(sys, self.time, &self.x, &mut self.dx)?;
            for (x, dx) in self.x.iter_mut().zip(&self.dx) {
                *x += h * dx;
            }
            self.time = t_next;
            self.stats.steps += 1;
            if let Some((index, value)) = check::first_non_finite(&self.x) {
                return Err(SolveError::NonFiniteState {
                    index,
                    value,
                    t: self.time,
                });
            }

            if self.indicators > 0 {
                self.stats.root_evals += 1;
                check::indicators(sys, self.time, &self.x, &mut self.z)?;
                let previous = self
                    .previous_z
                    .as_mut()
                    .expect("the indicators at the start were evaluated above");
                let crossings = crossings(previous, &self.z);
                previous.copy_from_slice(&self.z);
                if !crossings.is_empty() {
                    return Ok(Outcome::StateEvent {
                        time: self.time,
                        crossings,
                    });
                }
            }
        }
        Ok(Outcome::Reached { time: self.time })
    }
}

/// The indicators whose sign changed from `before` to `after`, by fmusim's rule (zero
/// counts as not positive).
fn crossings(before: &[f64], after: &[f64]) -> Vec<Crossing> {
    before
        .iter()
        .zip(after)
        .enumerate()
        .filter_map(|(indicator, (&b, &a))| {
            let direction = if b <= 0.0 && a > 0.0 {
                Direction::Rising
            } else if b > 0.0 && a <= 0.0 {
                Direction::Falling
            } else {
                return None;
            };
            Some(Crossing {
                indicator,
                direction,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_is_not_positive() {
        let c = crossings(&[0.0, 1.0, -1.0, 0.0], &[1.0, 0.0, -2.0, 0.0]);
        assert_eq!(
            c,
            vec![
                Crossing {
                    indicator: 0,
                    direction: Direction::Rising
                },
                Crossing {
                    indicator: 1,
                    direction: Direction::Falling
                },
            ]
        );
    }
}
