//! The 2-D mode: the outcomes on a `theta0 x theta_dot0` grid, and the maps drawn
//! from them.

use serde::{Deserialize, Serialize};

use super::configuration::Law;
use super::criterion::Outcome;
use super::engine::{Engine, Job, Progress, Unit};
use super::shard::Shard;
use crate::error::Result;

/// One axis of the 2-D grid: `count` values from `min` to `max`, both included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// First value.
    pub min: f64,
    /// Last value (equal to `min` when `count` is 1).
    pub max: f64,
    /// Number of values.
    pub count: usize,
}

impl Axis {
    /// Value `i`: `min + i (max - min) / (count - 1)`.
    pub fn value(&self, i: usize) -> f64 {
        if self.count <= 1 {
            self.min
        } else if i + 1 == self.count {
            self.max
        } else {
            self.min + (self.max - self.min) * i as f64 / (self.count - 1) as f64
        }
    }

    /// All values.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// Parses `MIN:MAX:COUNT` (`0:1.5:100`) for the named option.
    pub fn parse(option: &'static str, text: &str) -> Result<Axis> {
        let bad = |message: &str| harness::Error::Argument {
            option,
            value: text.to_string(),
            message: message.to_string(),
        };
        let parts: Vec<&str> = text.split(':').map(str::trim).collect();
        let [min, max, count] = parts[..] else {
            return Err(bad("expected MIN:MAX:COUNT, e.g. 0:1.5:100").into());
        };
        let number = |s: &str, what: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("{what} `{s}` is not a finite number")))
        };
        let min = number(min, "MIN")?;
        let max = number(max, "MAX")?;
        let count: usize = count
            .parse()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| bad(&format!("COUNT `{count}` is not a whole number >= 1")))?;
        if max < min {
            return Err(bad("MAX is below MIN").into());
        }
        if count == 1 && max != min {
            return Err(bad("COUNT 1 needs MIN = MAX").into());
        }
        Ok(Axis { min, max, count })
    }
}

/// The two axes of the 2-D mode. The default is `theta0` from 0 to 1.6 rad and
/// `theta_dot0` from -8 to 8 rad/s, 81 values each (steps of 0.02 rad and 0.2 rad/s);
/// the map is symmetric under `(theta0, theta_dot0) -> (-theta0, -theta_dot0)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridAxes {
    /// Initial angle, rad.
    pub theta0: Axis,
    /// Initial angular rate, rad/s.
    pub theta_dot0: Axis,
}

impl Default for GridAxes {
    fn default() -> Self {
        GridAxes {
            theta0: Axis {
                min: 0.0,
                max: 1.6,
                count: 81,
            },
            theta_dot0: Axis {
                min: -8.0,
                max: 8.0,
                count: 81,
            },
        }
    }
}

impl GridAxes {
    /// Points per configuration and law.
    pub fn points(&self) -> usize {
        self.theta0.count.saturating_mul(self.theta_dot0.count)
    }
}

/// One point of the 2-D grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Index of the run: `((unit * theta0.count) + i) * theta_dot0.count + j`.
    pub index: usize,
    /// The configuration's name.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// Index along `theta0`.
    pub i: usize,
    /// Index along `theta_dot0`.
    pub j: usize,
    /// Initial angle, rad.
    pub theta0: f64,
    /// Initial angular rate, rad/s.
    pub theta_dot0: f64,
    /// The result.
    pub outcome: Outcome,
}

/// The 2-D result of one configuration and law, ready to draw: `outcome(i, j)` is
/// the run from `(theta0[i], theta_dot0[j])`.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap {
    /// The configuration's name.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// The `theta0` values, rad (rows).
    pub theta0: Vec<f64>,
    /// The `theta_dot0` values, rad/s (columns).
    pub theta_dot0: Vec<f64>,
    /// Row-major: `outcomes[i * theta_dot0.len() + j]`.
    pub outcomes: Vec<Outcome>,
}

impl GridMap {
    /// The outcome of the run from `(theta0[i], theta_dot0[j])`.
    pub fn outcome(&self, i: usize, j: usize) -> &Outcome {
        &self.outcomes[i * self.theta_dot0.len() + j]
    }

    /// The fraction of successful runs.
    pub fn success_fraction(&self) -> f64 {
        let n = self.outcomes.iter().filter(|o| o.success()).count();
        n as f64 / self.outcomes.len().max(1) as f64
    }
}

/// The jobs of the 2-D mode for a shard (all of them for [`Shard::WHOLE`]), with their
/// run indices.
fn grid_jobs(units: &[Unit], axes: &GridAxes, shard: Shard) -> (Vec<usize>, Vec<Job>) {
    let per_unit = axes.points();
    let total = units.len() * per_unit;
    let indices: Vec<usize> = (shard.index..total).step_by(shard.count).collect();
    let jobs = indices
        .iter()
        .map(|&index| {
            let unit = units[index / per_unit];
            let rest = index % per_unit;
            Job {
                configuration: unit.configuration,
                law: unit.law,
                theta0: axes.theta0.value(rest / axes.theta_dot0.count),
                theta_dot0: axes.theta_dot0.value(rest % axes.theta_dot0.count),
            }
        })
        .collect();
    (indices, jobs)
}

/// The most grid points one process computes and holds: 2^22 (4 194 304, a 2048 x
/// 2048 grid), a few hundred bytes each. A larger grid is split with `--shard`.
pub const MAX_GRID_POINTS_PER_PROCESS: usize = 1 << 22;

/// Refuses a grid whose part `shard` would hold more than
/// [`MAX_GRID_POINTS_PER_PROCESS`] points (every configuration-law pair counted),
/// suggesting how many shards would do.
fn check_grid_size(units: usize, axes: &GridAxes, shard: Shard) -> Result<()> {
    let total =
        (axes.theta0.count as u128) * (axes.theta_dot0.count as u128) * (units.max(1) as u128);
    let held = total.div_ceil(shard.count.max(1) as u128);
    let limit = MAX_GRID_POINTS_PER_PROCESS as u128;
    if held <= limit {
        return Ok(());
    }
    let parts = total.div_ceil(limit);
    Err(harness::Error::Argument {
        option: "--grid",
        value: format!(
            "{} x {} x {units} configuration-law pair(s)",
            axes.theta0.count, axes.theta_dot0.count
        ),
        message: format!(
            "{total} grid points, {held} of them in this process, more than the limit of \
             {MAX_GRID_POINTS_PER_PROCESS} points per process; split the grid with --shard I/N \
             into at least {parts} parts (and join them with `cosim merge`)"
        ),
    }
    .into())
}

/// The 2-D mode: the grid points of `shard`, for every unit.
pub fn grid(
    engine: &Engine,
    units: &[Unit],
    axes: &GridAxes,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<Vec<Cell>> {
    shard.check()?;
    check_grid_size(units.len(), axes, shard)?;
    let (indices, jobs) = grid_jobs(units, axes, shard);
    progress.planned(jobs.len() as u64);
    let outcomes = engine.run(&jobs, progress)?;
    let per_unit = axes.points();
    Ok(indices
        .into_iter()
        .zip(jobs)
        .zip(outcomes)
        .map(|((index, job), outcome)| {
            let rest = index % per_unit;
            Cell {
                index,
                configuration: engine.configurations()[job.configuration].name.clone(),
                law: job.law,
                i: rest / axes.theta_dot0.count,
                j: rest % axes.theta_dot0.count,
                theta0: job.theta0,
                theta_dot0: job.theta_dot0,
                outcome,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_include_both_ends() {
        let a = Axis::parse("--theta0", "0:1.5:4").unwrap();
        assert_eq!(a.values(), vec![0.0, 0.5, 1.0, 1.5]);
        assert_eq!(
            Axis::parse("--theta0", "1:1:1").unwrap().values(),
            vec![1.0]
        );
        for bad in [
            "0:1", "0:1:0", "1:0:3", "a:1:3", "0:1:1", "0:inf:3", "0:1:2.5",
        ] {
            let err = Axis::parse("--theta0", bad).unwrap_err().to_string();
            assert!(err.starts_with("--theta0"), "{err}");
        }
    }
}
