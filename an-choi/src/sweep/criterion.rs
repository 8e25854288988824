//! When a run succeeds: the [`Criterion`], the [`Verdict`] and [`Outcome`] of a run,
//! and the observer that applies the criterion while the run goes.

use std::f64::consts::FRAC_PI_2;
use std::fmt;

use serde::{Deserialize, Serialize};

use harness::import::Value;
use harness::observer::{EndReason, Observer, Point, RunSetup};
use harness::time::{NANOS_PER_SECOND, to_seconds};

/// The plant's instance name: the criterion reads `plant.theta` and `plant.z`.
pub const PLANT: &str = "plant";

/// When a run succeeds; see the [module documentation](crate::sweep).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Criterion {
    /// Length of every run, s.
    pub duration: f64,
    /// `|theta|` must stay below this at every point, rad.
    pub theta_limit: f64,
    /// Length of the final window, s.
    pub window: f64,
    /// `|theta|` must stay below this over the final window, rad.
    pub theta_tolerance: f64,
    /// `|z|` must stay below this over the final window, m.
    pub z_tolerance: f64,
}

impl Criterion {
    /// The criterion of issue 4: 10 s runs, `|theta| < pi/2` throughout, and over the
    /// last 2 s `|theta| < 0.05` rad and `|z| < 0.2` m.
    pub const ISSUE: Criterion = Criterion {
        duration: 10.0,
        theta_limit: FRAC_PI_2,
        window: 2.0,
        theta_tolerance: 0.05,
        z_tolerance: 0.2,
    };
}

impl Default for Criterion {
    fn default() -> Self {
        Criterion::ISSUE
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "|theta| < {} rad throughout and, over the last {} s of a {} s run, |theta| < {} rad and |z| < {} m",
            if self.theta_limit == FRAC_PI_2 {
                "pi/2".to_string()
            } else {
                self.theta_limit.to_string()
            },
            self.window,
            self.duration,
            self.theta_tolerance,
            self.z_tolerance
        )
    }
}

/// How a run was judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The criterion held to the stop time.
    Success,
    /// `|theta|` reached the limit.
    Fell,
    /// `|theta|` or `|z|` left its tolerance in the final window.
    NotSettled,
    /// An FMU stopped the run (`fmi2Discard`, `fmi2Error`, a non-finite output) before
    /// the criterion was decided.
    Stopped,
}

impl Verdict {
    /// `success`, `fell`, `not-settled` or `stopped`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Success => "success",
            Verdict::Fell => "fell",
            Verdict::NotSettled => "not-settled",
            Verdict::Stopped => "stopped",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The verdict.
    pub verdict: Verdict,
    /// When it was decided, s: the first point that broke the criterion, the point at
    /// which an FMU stopped the run, or the stop time for a success.
    pub time: f64,
    /// For [`Verdict::Stopped`], the error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

impl Outcome {
    /// Whether the run succeeded.
    pub fn success(&self) -> bool {
        self.verdict == Verdict::Success
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.verdict {
            Verdict::Success => write!(f, "success"),
            Verdict::Fell => write!(f, "fell at t = {} s", self.time),
            Verdict::NotSettled => write!(f, "not settled at t = {} s", self.time),
            Verdict::Stopped => write!(
                f,
                "stopped at t = {} s: {}",
                self.time,
                self.message.as_deref().unwrap_or("")
            ),
        }
    }
}

/// When a [`CriterionObserver`] ends a run through the master's stop hook.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EarlyStop {
    /// Never: the run goes on to its end.
    Never,
    /// As soon as the verdict is certain (the first point that breaks the criterion).
    Decided,
    /// As soon as the pendulum has fallen.
    Fell,
}

/// Applies a [`Criterion`] to a run: reads `plant.theta` and `plant.z` at every point.
///
/// After [`finish`](Observer::finish) (or at any time), [`outcome`](Self::outcome)
/// gives the result; [`decided`](Self::decided) says when a run may be stopped, and
/// the observer's stop hook stops it then as [`EarlyStop`] says.
#[derive(Debug, Clone)]
pub struct CriterionObserver {
    criterion: Criterion,
    early_stop: EarlyStop,
    theta: (usize, usize),
    z: (usize, usize),
    window_start_ns: i64,
    stop_ns: i64,
    last_ns: Option<i64>,
    failure: Option<(Verdict, i64)>,
    end: Option<harness::observer::RunEnd>,
}

impl CriterionObserver {
    /// An observer for `criterion` that never stops a run.
    pub fn new(criterion: Criterion) -> CriterionObserver {
        CriterionObserver::stopping(criterion, EarlyStop::Never)
    }

    /// An observer for `criterion` that stops a run as `early_stop` says.
    pub fn stopping(criterion: Criterion, early_stop: EarlyStop) -> CriterionObserver {
        CriterionObserver {
            criterion,
            early_stop,
            theta: (0, 0),
            z: (0, 0),
            window_start_ns: 0,
            stop_ns: 0,
            last_ns: None,
            failure: None,
            end: None,
        }
    }

    /// Whether the run has broken the criterion already (its verdict cannot change).
    pub fn decided(&self) -> bool {
        self.failure.is_some()
    }

    /// The verdict so far. `error` is the error that ended the run, if any. A run that
    /// did not reach the stop time without breaking the criterion is
    /// [`Verdict::Stopped`].
    pub fn outcome(&self, error: Option<&harness::Error>) -> Outcome {
        if let Some((verdict, time_ns)) = self.failure {
            return Outcome {
                verdict,
                time: to_seconds(time_ns),
                message: None,
            };
        }
        let time = to_seconds(self.last_ns.unwrap_or(0));
        if self.last_ns == Some(self.stop_ns) && error.is_none() {
            return Outcome {
                verdict: Verdict::Success,
                time,
                message: None,
            };
        }
        let message = match (error, &self.end) {
            (Some(e), _) => e.to_string(),
            (None, Some(end)) => match &end.reason {
                EndReason::Failed(m) => m.clone(),
                EndReason::EndedByFmu {
                    instance, message, ..
                } => format!(
                    "`{instance}` ended the run (fmi2Discard with fmi2Terminated): {message}"
                ),
                EndReason::Interrupted => "interrupted".to_string(),
                EndReason::StoppedByObserver | EndReason::Completed => {
                    "ended before the stop time".to_string()
                }
            },
            (None, None) => "not finished".to_string(),
        };
        Outcome {
            verdict: Verdict::Stopped,
            time,
            message: Some(message.replace('\n', " ")),
        }
    }

    fn find(setup: &RunSetup, variable: &str) -> harness::Result<(usize, usize)> {
        let missing = || harness::Error::Observer {
            observer: "criterion".to_string(),
            message: format!("the scenario has no recorded `{PLANT}.{variable}`"),
        };
        let i = setup
            .instances
            .iter()
            .position(|s| s.name == PLANT)
            .ok_or_else(missing)?;
        let slot = setup.instances[i].position(variable).ok_or_else(missing)?;
        Ok((i, slot))
    }
}

fn real(point: &Point<'_>, (i, slot): (usize, usize)) -> f64 {
    match point.values[i][slot] {
        Value::Real(v) => v,
        _ => f64::NAN,
    }
}

impl Observer for CriterionObserver {
    fn start(&mut self, setup: &RunSetup) -> harness::Result<()> {
        self.theta = Self::find(setup, "theta")?;
        self.z = Self::find(setup, "z")?;
        self.stop_ns = setup.grid.stop_ns;
        let window_ns = (self.criterion.window * NANOS_PER_SECOND as f64).round() as i64;
        self.window_start_ns = self.stop_ns.saturating_sub(window_ns);
        self.last_ns = None;
        self.failure = None;
        self.end = None;
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> harness::Result<()> {
        self.last_ns = Some(point.time_ns);
        if self.failure.is_some() {
            return Ok(());
        }
        // `below` is false for NaN: NaN breaks the criterion.
        let below = |value: f64, limit: f64| value.abs() < limit;
        let theta = real(point, self.theta);
        if !below(theta, self.criterion.theta_limit) {
            self.failure = Some((Verdict::Fell, point.time_ns));
        } else if point.time_ns >= self.window_start_ns {
            let z = real(point, self.z);
            if !(below(theta, self.criterion.theta_tolerance)
                && below(z, self.criterion.z_tolerance))
            {
                self.failure = Some((Verdict::NotSettled, point.time_ns));
            }
        }
        Ok(())
    }

    fn finish(&mut self, end: &harness::observer::RunEnd) -> harness::Result<()> {
        self.end = Some(end.clone());
        Ok(())
    }

    fn stop_requested(&self) -> bool {
        match (self.early_stop, self.failure) {
            (EarlyStop::Never, _) | (_, None) => false,
            (EarlyStop::Decided, Some(_)) => true,
            (EarlyStop::Fell, Some((verdict, _))) => verdict == Verdict::Fell,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const PLANT_XML: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="P" guid="p">
  <CoSimulation modelIdentifier="P"/>
  <ModelVariables>
    <ScalarVariable name="theta" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    /// Feeds `(theta, z)` at 1 s steps from t = 0 (a 10 s run has 11 points) to a
    /// fresh observer and returns its outcome.
    fn judge(points: &[(f64, f64)]) -> Outcome {
        let model =
            harness::import::ModelDescription::parse(Path::new("p.fmu"), PLANT_XML).unwrap();
        let grid = harness::scenario::TimeGrid::regular(0, NANOS_PER_SECOND as i64, 10);
        let setup = RunSetup::for_instance(PLANT, model, grid);
        let mut observer = CriterionObserver::new(Criterion::ISSUE);
        observer.start(&setup).unwrap();
        for (k, &(theta, z)) in points.iter().enumerate() {
            let values = vec![vec![Value::Real(theta), Value::Real(z)]];
            let point = Point {
                index: k as u64,
                time_ns: k as i64 * NANOS_PER_SECOND as i64,
                values: &values,
            };
            observer.record(&point).unwrap();
        }
        observer.outcome(None)
    }

    #[test]
    fn criterion_verdicts() {
        let settled = [(0.0, 0.0); 11];
        assert_eq!(judge(&settled).verdict, Verdict::Success);
        assert_eq!(judge(&settled).time, 10.0);
        // Large excursions before the window are fine, as long as |theta| < pi/2.
        let mut run = settled;
        run[1] = (1.5, 5.0);
        run[7] = (-0.5, -0.19);
        assert_eq!(judge(&run).verdict, Verdict::Success);
        // Fell: |theta| reaches pi/2, whenever.
        run[3] = (-FRAC_PI_2, 0.0);
        let outcome = judge(&run);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::Fell, 3.0));
        // The window starts at t = 8 s, included.
        let mut run = settled;
        run[8] = (0.0, 0.2);
        let outcome = judge(&run);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::NotSettled, 8.0));
        run[8] = (0.0, 0.0);
        run[10] = (-0.05, 0.0);
        let outcome = judge(&run);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::NotSettled, 10.0));
        // NaN breaks the criterion.
        let mut run = settled;
        run[2] = (f64::NAN, 0.0);
        assert_eq!(judge(&run).verdict, Verdict::Fell);
        // A run that ends before the stop time did not succeed.
        let outcome = judge(&settled[..10]);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::Stopped, 9.0));
    }

    #[test]
    fn criterion_text_states_the_numbers() {
        assert_eq!(
            Criterion::ISSUE.to_string(),
            "|theta| < pi/2 rad throughout and, over the last 2 s of a 10 s run, |theta| < 0.05 rad and |z| < 0.2 m"
        );
    }
}
