//! The cart-pendulum lines of a run's summary: fell, settling time, max |z|, max |u|.
//!
//! `cosim run` prints them after the master's general summary
//! ([`harness::summary`]) for scenarios of this study (`study = "an-choi"`).
//! [`PendulumSummaryObserver`] looks for Real variables named `theta` (pendulum angle), `z`
//! (cart position) and `u` (control voltage) among the recorded inputs and outputs of
//! the scenario's instances, preferring an output over an input of the same name (so
//! `plant.theta` and `controller.u`). For each one it cannot find, the summary says so
//! instead of inventing a number. Statistics are accumulated point by point; nothing
//! is stored.

use std::fmt;

use harness::Result;
use harness::import::{Causality, Value, ValueKind};
use harness::observer::{Observer, Point, RunEnd, RunSetup};
use harness::summary::number;
use harness::time::format_seconds;

/// The pendulum has fallen when `|theta|` reaches this angle (rad).
pub const FALL_ANGLE: f64 = std::f64::consts::FRAC_PI_2;
/// The settling band: the settling time is the last time `|theta|` exceeds it (rad).
pub const SETTLING_BAND: f64 = 0.01;

/// When the pendulum settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Settling {
    /// `|theta|` never exceeded the band.
    NeverOutside,
    /// The last recorded point with `|theta|` above the band, in ns; the pendulum
    /// stayed inside the band from the next point to the end.
    At(i64),
    /// `|theta|` was above the band at the last recorded point.
    NotSettled,
}

/// A recorded variable the summary uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// `instance.variable`.
    pub label: String,
    /// Its unit, if declared.
    pub unit: Option<String>,
    instance: usize,
    position: usize,
}

/// The cart-pendulum summary of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct PendulumSummary {
    /// Recorded points.
    pub points: u64,
    /// The angle used, if found.
    pub theta: Option<Column>,
    /// The cart position used, if found.
    pub z: Option<Column>,
    /// The control voltage used, if found.
    pub u: Option<Column>,
    /// Whether `|theta| >= pi/2` at any point (None without `theta`).
    pub fell: Option<bool>,
    /// Largest `|theta|` (rad).
    pub max_abs_theta: Option<f64>,
    /// Settling time (None without `theta`).
    pub settling: Option<Settling>,
    /// `theta` at the last point.
    pub final_theta: Option<f64>,
    /// Largest `|z|`.
    pub max_abs_z: Option<f64>,
    /// Largest `|u|`.
    pub max_abs_u: Option<f64>,
}

/// Accumulates a [`PendulumSummary`] while the run is recorded.
#[derive(Debug, Clone, Default)]
pub struct PendulumSummaryObserver {
    summary: Option<PendulumSummary>,
    last_outside: Option<i64>,
    last_inside: bool,
}

impl PendulumSummaryObserver {
    /// A new, unstarted observer.
    pub fn new() -> Self {
        Self::default()
    }

    /// The summary so far (None before the run started).
    pub fn summary(&self) -> Option<PendulumSummary> {
        let mut summary = self.summary.clone()?;
        if summary.theta.is_some() && summary.points > 0 {
            summary.settling = Some(match self.last_outside {
                None => Settling::NeverOutside,
                Some(_) if !self.last_inside => Settling::NotSettled,
                Some(t) => Settling::At(t),
            });
        }
        Some(summary)
    }
}

fn find_column(setup: &RunSetup, name: &str) -> Option<Column> {
    let mut fallback = None;
    for (i, instance) in setup.instances.iter().enumerate() {
        for (position, v) in instance.recorded_variables().enumerate() {
            // A double of either standard: FMI 2.0 Real or FMI 3.0 Float64, a scalar.
            if v.name != name || v.var_type.kind() != ValueKind::Float64 || v.is_array() {
                continue;
            }
            let column = Column {
                label: format!("{}.{}", instance.name, v.name),
                unit: v.unit.clone(),
                instance: i,
                position,
            };
            if v.causality == Causality::Output {
                return Some(column);
            }
            fallback.get_or_insert(column);
        }
    }
    fallback
}

fn real(point: &Point<'_>, column: &Option<Column>) -> Option<f64> {
    let c = column.as_ref()?;
    match point.values.get(c.instance)?.get(c.position)? {
        Value::Real(x) => Some(*x),
        _ => None,
    }
}

fn max_abs(current: &mut Option<f64>, value: Option<f64>) {
    if let Some(v) = value {
        let v = v.abs();
        *current = Some(current.map_or(v, |c| c.max(v)));
    }
}

impl Observer for PendulumSummaryObserver {
    fn start(&mut self, setup: &RunSetup) -> Result<()> {
        self.summary = Some(PendulumSummary {
            points: 0,
            theta: find_column(setup, "theta"),
            z: find_column(setup, "z"),
            u: find_column(setup, "u"),
            fell: None,
            max_abs_theta: None,
            settling: None,
            final_theta: None,
            max_abs_z: None,
            max_abs_u: None,
        });
        self.last_outside = None;
        self.last_inside = true;
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> Result<()> {
        let Some(s) = self.summary.as_mut() else {
            return Ok(());
        };
        s.points += 1;
        if let Some(theta) = real(point, &s.theta) {
            let fell = theta.abs() >= FALL_ANGLE;
            s.fell = Some(s.fell.unwrap_or(false) || fell);
            max_abs(&mut s.max_abs_theta, Some(theta));
            s.final_theta = Some(theta);
            if theta.abs() > SETTLING_BAND {
                self.last_outside = Some(point.time_ns);
                self.last_inside = false;
            } else {
                self.last_inside = true;
            }
        }
        max_abs(&mut s.max_abs_z, real(point, &s.z));
        max_abs(&mut s.max_abs_u, real(point, &s.u));
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd) -> Result<()> {
        Ok(())
    }
}

fn missing(f: &mut fmt::Formatter<'_>, what: &str, name: &str) -> fmt::Result {
    writeln!(
        f,
        "{what}: cannot compute: the scenario records no Real variable named `{name}`"
    )
}

fn with_unit(value: f64, column: &Column) -> String {
    match &column.unit {
        Some(unit) => format!("{} {unit}", number(value)),
        None => number(value),
    }
}

impl fmt::Display for PendulumSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.theta, self.fell, self.max_abs_theta) {
            (Some(c), Some(fell), Some(max)) => writeln!(
                f,
                "fell:          {} (max |{}| = {} rad; falling is |theta| >= pi/2)",
                if fell { "yes" } else { "no" },
                c.label,
                number(max)
            )?,
            (Some(_), _, _) => writeln!(f, "fell:          unknown (no points)")?,
            (None, _, _) => missing(f, "fell", "theta")?,
        }
        match (&self.theta, self.settling) {
            (Some(c), Some(Settling::At(t))) => writeln!(
                f,
                "settling time: {} s (last time |{}| > {SETTLING_BAND} rad)",
                format_seconds(t),
                c.label
            )?,
            (Some(c), Some(Settling::NeverOutside)) => writeln!(
                f,
                "settling time: 0 s (|{}| never exceeded {SETTLING_BAND} rad)",
                c.label
            )?,
            (Some(c), Some(Settling::NotSettled)) => writeln!(
                f,
                "settling time: not settled (|{}| = {} rad > {SETTLING_BAND} rad at the end)",
                c.label,
                number(self.final_theta.unwrap_or(f64::NAN).abs())
            )?,
            (Some(_), None) => writeln!(f, "settling time: unknown (no points)")?,
            (None, _) => missing(f, "settling time", "theta")?,
        }
        match (&self.z, self.max_abs_z) {
            (Some(c), Some(v)) => writeln!(f, "max |z|:       {} ({})", with_unit(v, c), c.label)?,
            (Some(_), None) => writeln!(f, "max |z|:       unknown (no points)")?,
            (None, _) => missing(f, "max |z|", "z")?,
        }
        match (&self.u, self.max_abs_u) {
            (Some(c), Some(v)) => write!(f, "max |u|:       {} ({})", with_unit(v, c), c.label),
            (Some(_), None) => write!(f, "max |u|:       unknown (no points)"),
            (None, _) => write!(
                f,
                "max |u|: cannot compute: the scenario records no Real variable named `u`"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use harness::import::ModelDescription;
    use harness::scenario::TimeGrid;

    fn setup(xml_variables: &str) -> RunSetup {
        let xml = format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
<CoSimulation modelIdentifier="M"/><ModelVariables>{xml_variables}</ModelVariables></fmiModelDescription>"#
        );
        let md = ModelDescription::parse(Path::new("m.fmu"), &xml).unwrap();
        let grid = TimeGrid::regular(0, 1_000_000_000, 3);
        RunSetup::for_instance("m", md, grid)
    }

    fn feed(observer: &mut PendulumSummaryObserver, rows: &[&[f64]]) {
        for (k, row) in rows.iter().enumerate() {
            let values = vec![row.iter().map(|&x| Value::Real(x)).collect::<Vec<_>>()];
            let point = Point {
                index: k as u64,
                time_ns: k as i64 * 1_000_000_000,
                values: &values,
            };
            observer.record(&point).unwrap();
        }
    }

    #[test]
    fn settling_time_is_the_last_time_outside_the_band() {
        let mut o = PendulumSummaryObserver::new();
        o.start(&setup(
            r#"<ScalarVariable name="theta" valueReference="0" causality="output"><Real unit="rad"/></ScalarVariable>
               <ScalarVariable name="z" valueReference="1" causality="output"><Real unit="m"/></ScalarVariable>
               <ScalarVariable name="u" valueReference="2" causality="input"><Real start="0"/></ScalarVariable>"#,
        ))
        .unwrap();
        feed(
            &mut o,
            &[
                &[0.5, -2.0, 1.0],
                &[-0.02, 1.0, -3.0],
                &[0.005, 0.0, 0.0],
                &[0.0, 0.0, 0.0],
            ],
        );
        let s = o.summary().unwrap();
        assert_eq!(s.fell, Some(false));
        assert_eq!(s.settling, Some(Settling::At(1_000_000_000)));
        assert_eq!(s.max_abs_z, Some(2.0));
        assert_eq!(s.max_abs_u, Some(3.0));
        assert_eq!(s.u.as_ref().unwrap().label, "m.u");
        assert!(s.to_string().contains("settling time: 1 s"), "{s}");

        let mut o = PendulumSummaryObserver::new();
        o.start(&setup(r#"<ScalarVariable name="theta" valueReference="0" causality="output"><Real/></ScalarVariable>"#))
            .unwrap();
        feed(&mut o, &[&[0.0], &[1.6], &[0.2]]);
        let s = o.summary().unwrap();
        assert_eq!(s.fell, Some(true));
        assert_eq!(s.settling, Some(Settling::NotSettled));
        let text = s.to_string();
        assert!(text.contains("not settled"), "{text}");
        assert!(text.contains("max |z|: cannot compute"), "{text}");
        assert!(text.contains("max |u|: cannot compute"), "{text}");
    }

    #[test]
    fn without_theta_nothing_is_invented() {
        let mut o = PendulumSummaryObserver::new();
        o.start(&setup(r#"<ScalarVariable name="y" valueReference="0" causality="output"><Real/></ScalarVariable>"#))
            .unwrap();
        feed(&mut o, &[&[1.0]]);
        let s = o.summary().unwrap();
        assert_eq!((s.fell, s.settling), (None, None));
        let text = s.to_string();
        assert!(text.contains("fell: cannot compute"), "{text}");
        assert!(text.contains("settling time: cannot compute"), "{text}");
    }
}
