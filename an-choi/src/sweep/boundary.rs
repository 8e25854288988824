//! The 1-D mode: for each configuration and law, the boundary along `theta0`, found by
//! a scan and the bisection of its first failing interval.

use std::f64::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

use super::configuration::Law;
use super::criterion::Outcome;
use super::engine::{Engine, Job, Progress, Unit};
use crate::error::Result;

/// How the 1-D boundary is searched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundarySettings {
    /// Spacing of the scan, rad.
    pub scan_step: f64,
    /// Width of the final interval, rad.
    pub resolution: f64,
    /// Upper end of the scan, rad (it is tried too).
    pub theta_max: f64,
}

impl Default for BoundarySettings {
    fn default() -> Self {
        BoundarySettings {
            scan_step: 0.01,
            resolution: 0.001,
            theta_max: FRAC_PI_2,
        }
    }
}

impl BoundarySettings {
    /// Checks that the settings are usable: positive, finite, at most a million scan
    /// points.
    pub fn check(&self) -> Result<()> {
        let bad = |option: &'static str, value: f64, message: &str| -> Result<()> {
            Err(harness::Error::Argument {
                option,
                value: value.to_string(),
                message: message.to_string(),
            }
            .into())
        };
        if !(self.theta_max.is_finite() && self.theta_max > 0.0) {
            return bad(
                "--theta-max",
                self.theta_max,
                "expected a positive angle, rad",
            );
        }
        if !(self.scan_step.is_finite() && self.scan_step > 0.0) {
            return bad(
                "--scan-step",
                self.scan_step,
                "expected a positive step, rad",
            );
        }
        if self.theta_max / self.scan_step > 1e6 {
            return bad(
                "--scan-step",
                self.scan_step,
                "more than a million scan points",
            );
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return bad(
                "--resolution",
                self.resolution,
                "expected a positive width, rad",
            );
        }
        Ok(())
    }

    /// The scan points: `k * scan_step` below `theta_max`, then `theta_max`.
    pub fn scan_points(&self) -> Vec<f64> {
        let mut points: Vec<f64> = (1..)
            .map(|k| k as f64 * self.scan_step)
            .take_while(|&t| t < self.theta_max * (1.0 - 1e-12))
            .collect();
        points.push(self.theta_max);
        points
    }
}

/// The 1-D boundary of one configuration and law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    /// Index of the work unit (configuration-major, then law), for merging.
    pub unit: usize,
    /// The configuration's name.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// The largest tried `theta0` such that it and every smaller tried one succeed,
    /// rad (0 when none does).
    pub boundary: f64,
    /// The smallest failing `theta0`, rad; `first_failure - boundary` is at most the
    /// resolution.
    pub first_failure: f64,
    /// How the run from `first_failure` failed.
    pub failure: Outcome,
    /// Scan points above the first failure that succeed anyway (a region that is not
    /// an interval).
    pub successes_above: Vec<f64>,
    /// Runs made.
    pub runs: usize,
}

/// The interval search of one unit.
struct Search {
    lo: f64,
    hi: f64,
    failure: Outcome,
    runs: usize,
}

/// The 1-D mode: the boundary of every unit (see the [module documentation](crate::sweep)),
/// in the order of `units`; [`Boundary::unit`] is the position in `units`.
pub fn boundaries(
    engine: &Engine,
    units: &[Unit],
    settings: &BoundarySettings,
    progress: &dyn Progress,
) -> Result<Vec<Boundary>> {
    let indices: Vec<usize> = (0..units.len()).collect();
    boundaries_of(engine, units, &indices, settings, progress)
}

pub(super) fn boundaries_of(
    engine: &Engine,
    units: &[Unit],
    unit_indices: &[usize],
    settings: &BoundarySettings,
    progress: &dyn Progress,
) -> Result<Vec<Boundary>> {
    settings.check()?;
    let scan = settings.scan_points();
    let job = |unit: &Unit, theta0: f64| Job {
        configuration: unit.configuration,
        law: unit.law,
        theta0,
        theta_dot0: 0.0,
    };
    let jobs: Vec<Job> = units
        .iter()
        .flat_map(|u| scan.iter().map(move |&t| job(u, t)))
        .collect();
    progress.planned(jobs.len() as u64);
    let outcomes = engine.run(&jobs, progress)?;
    let mut searches = Vec::with_capacity(units.len());
    let mut above = Vec::with_capacity(units.len());
    for chunk in outcomes.chunks(scan.len()) {
        // The last scan point, theta_max, fails at t = 0 with the criterion;
        // with another one, a unit without failure has its boundary at theta_max.
        let first = chunk.iter().position(|o| !o.success());
        let (lo, hi, failure) = match first {
            Some(k) => (
                if k == 0 { 0.0 } else { scan[k - 1] },
                scan[k],
                chunk[k].clone(),
            ),
            None => (
                settings.theta_max,
                settings.theta_max,
                chunk[chunk.len() - 1].clone(),
            ),
        };
        let successes: Vec<f64> = match first {
            Some(k) => (k + 1..scan.len())
                .filter(|&i| chunk[i].success())
                .map(|i| scan[i])
                .collect(),
            None => Vec::new(),
        };
        searches.push(Search {
            lo,
            hi,
            failure,
            runs: scan.len(),
        });
        above.push(successes);
    }

    // Bisection of each first failing interval.
    let open = |s: &Search| s.hi - s.lo > settings.resolution * (1.0 + 1e-9);
    loop {
        let unresolved: Vec<usize> = (0..searches.len())
            .filter(|&i| open(&searches[i]))
            .collect();
        if unresolved.is_empty() {
            break;
        }
        // One point per interval and round: the points tried depend on the spec only,
        // not on the number of threads or shards.
        let k = 1;
        let mut jobs = Vec::with_capacity(unresolved.len() * k);
        for &i in &unresolved {
            let s = &searches[i];
            for m in 1..=k {
                let t = s.lo + (s.hi - s.lo) * m as f64 / (k + 1) as f64;
                jobs.push(job(&units[i], t));
            }
        }
        progress.planned(jobs.len() as u64);
        let outcomes = engine.run(&jobs, progress)?;
        for (&i, (points, results)) in unresolved
            .iter()
            .zip(jobs.chunks(k).zip(outcomes.chunks(k)))
        {
            let s = &mut searches[i];
            s.runs += k;
            match results.iter().position(|o| !o.success()) {
                Some(m) => {
                    if m > 0 {
                        s.lo = points[m - 1].theta0;
                    }
                    s.hi = points[m].theta0;
                    s.failure = results[m].clone();
                }
                None => s.lo = points[k - 1].theta0,
            }
        }
    }

    Ok(units
        .iter()
        .zip(searches)
        .zip(above)
        .zip(unit_indices)
        .map(|(((unit, s), successes_above), &index)| Boundary {
            unit: index,
            configuration: engine.configurations()[unit.configuration].name.clone(),
            law: unit.law,
            boundary: s.lo,
            first_failure: s.hi,
            failure: s.failure,
            successes_above,
            runs: s.runs,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scan_points_end_at_theta_max() {
        let s = BoundarySettings::default();
        let points = s.scan_points();
        assert_eq!(points.len(), 158);
        assert_eq!(points[0], 0.01);
        assert!((points[156] - 1.57).abs() < 1e-12);
        assert_eq!(points[157], FRAC_PI_2);
    }
}
