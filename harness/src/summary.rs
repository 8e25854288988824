//! The end-of-run summary that fits any FMU: how many points were recorded, until
//! when, why the run ended, and the range of every connected Real output.
//!
//! [`SummaryObserver`] accumulates it point by point; nothing is stored but the
//! running minimum and maximum of each output it follows. The outputs are the Real
//! outputs that feed a connection; a scenario without connections (one FMU on its
//! own) has every Real output followed instead, so that its summary is not empty.
//!
//! A study can print lines of its own after this summary (the `cosim` binary does so
//! for scenarios that name a study, see [`Scenario::study`](crate::Scenario::study)).

use std::fmt;

use crate::error::Result;
use crate::import::{Causality, Value, ValueKind};
use crate::observer::{EndReason, Observer, Point, Role, RunEnd, RunSetup, Slot};
use crate::time::format_seconds;

/// The range of one Real output over the recorded points.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRange {
    /// `instance.variable`.
    pub label: String,
    /// Its unit, if declared.
    pub unit: Option<String>,
    /// Where its values are in a [`Point`].
    pub slot: Slot,
    /// The smallest and largest value, once a point has been recorded.
    pub range: Option<(f64, f64)>,
}

/// The summary of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Recorded points.
    pub points: u64,
    /// Time of the first and of the last recorded point, ns.
    pub first_time_ns: Option<i64>,
    /// Time of the last recorded point, ns.
    pub last_time_ns: Option<i64>,
    /// Why the run ended, once it has.
    pub end: Option<EndReason>,
    /// Whether the outputs are the connected ones (`false`: a scenario without
    /// connections, every Real output).
    pub connected: bool,
    /// The outputs followed, in the order of the instances and their variables.
    pub outputs: Vec<OutputRange>,
    /// How the run's times were chosen, where that is worth saying
    /// ([`RunSetup::notes`]).
    pub notes: Vec<String>,
}

/// Accumulates a [`Summary`] while the run is recorded.
#[derive(Debug, Clone, Default)]
pub struct SummaryObserver {
    summary: Option<Summary>,
}

impl SummaryObserver {
    /// A new, unstarted observer.
    pub fn new() -> Self {
        Self::default()
    }

    /// The summary so far (None before the run started).
    pub fn summary(&self) -> Option<&Summary> {
        self.summary.as_ref()
    }
}

/// The Real outputs to follow: those that feed a connection, or every one when
/// there are no connections.
fn followed_outputs(setup: &RunSetup) -> (bool, Vec<OutputRange>) {
    let connected = !setup.connections.is_empty();
    let mut outputs = Vec::new();
    // A signal source is not an FMU: its columns are the inputs they feed.
    let fmus = setup
        .instances
        .iter()
        .enumerate()
        .filter(|(_, instance)| instance.role == Role::Fmu);
    for (i, instance) in fmus {
        for (position, v) in instance.recorded_variables().enumerate() {
            let slot = Slot {
                instance: i,
                position,
            };
            let follows = v.causality == Causality::Output
                && v.var_type.kind() == ValueKind::Float64
                && !v.is_array()
                && (!connected || setup.connections.iter().any(|c| c.from == slot));
            if follows {
                outputs.push(OutputRange {
                    label: format!("{}.{}", instance.name, v.name),
                    unit: v.unit.clone(),
                    slot,
                    range: None,
                });
            }
        }
    }
    (connected, outputs)
}

impl Observer for SummaryObserver {
    fn start(&mut self, setup: &RunSetup) -> Result<()> {
        let (connected, outputs) = followed_outputs(setup);
        self.summary = Some(Summary {
            points: 0,
            first_time_ns: None,
            last_time_ns: None,
            end: None,
            connected,
            outputs,
            notes: setup.notes.clone(),
        });
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> Result<()> {
        let Some(s) = self.summary.as_mut() else {
            return Ok(());
        };
        s.points += 1;
        s.first_time_ns.get_or_insert(point.time_ns);
        s.last_time_ns = Some(point.time_ns);
        for output in &mut s.outputs {
            if let Some(Value::Real(v)) = point.value(output.slot) {
                let v = *v;
                output.range = Some(match output.range {
                    None => (v, v),
                    Some((lo, hi)) => (lo.min(v), hi.max(v)),
                });
            }
        }
        Ok(())
    }

    fn finish(&mut self, end: &RunEnd) -> Result<()> {
        if let Some(s) = self.summary.as_mut() {
            s.end = Some(end.reason.clone());
        }
        Ok(())
    }
}

/// Four significant decimals, or scientific notation for very large or small
/// magnitudes.
pub fn number(value: f64) -> String {
    if value != 0.0 && !(1e-3..1e6).contains(&value.abs()) {
        format!("{value:.4e}")
    } else {
        format!("{value:.4}")
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.first_time_ns, self.last_time_ns) {
            (Some(first), Some(last)) => writeln!(
                f,
                "points:        {} (t = {} s to {} s)",
                self.points,
                format_seconds(first),
                format_seconds(last)
            )?,
            _ => writeln!(f, "points:        0")?,
        }
        match &self.end {
            Some(reason) => writeln!(f, "ended:         {reason}")?,
            None => writeln!(f, "ended:         not yet")?,
        }
        for note in &self.notes {
            writeln!(f, "note:          {note}")?;
        }
        let heading = if self.connected {
            "connected Real outputs"
        } else {
            "Real outputs"
        };
        if self.outputs.is_empty() {
            return write!(f, "{heading}: none");
        }
        write!(f, "{heading} (min .. max):")?;
        let width = self
            .outputs
            .iter()
            .map(|o| o.label.len())
            .max()
            .unwrap_or(0);
        for o in &self.outputs {
            let unit = o
                .unit
                .as_deref()
                .map(|u| format!(" {u}"))
                .unwrap_or_default();
            match o.range {
                Some((lo, hi)) => write!(
                    f,
                    "\n  {:width$}  {} .. {}{unit}",
                    o.label,
                    number(lo),
                    number(hi)
                )?,
                None => write!(f, "\n  {:width$}  no points", o.label)?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::import::ModelDescription;
    use crate::observer::RecordedConnection;
    use crate::scenario::TimeGrid;

    fn setup(xml_variables: &str, connections: Vec<RecordedConnection>) -> RunSetup {
        let xml = format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
<CoSimulation modelIdentifier="M"/><ModelVariables>{xml_variables}</ModelVariables></fmiModelDescription>"#
        );
        let md = ModelDescription::parse(Path::new("m.fmu"), &xml).unwrap();
        let grid = TimeGrid::regular(0, 1_000_000_000, 3);
        RunSetup {
            connections,
            ..RunSetup::for_instance("m", md, grid)
        }
    }

    fn feed(observer: &mut SummaryObserver, rows: &[&[f64]]) {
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

    const VARIABLES: &str = r#"
        <ScalarVariable name="y" valueReference="0" causality="output"><Real unit="m"/></ScalarVariable>
        <ScalarVariable name="w" valueReference="1" causality="output"><Real/></ScalarVariable>
        <ScalarVariable name="u" valueReference="2" causality="input"><Real start="0"/></ScalarVariable>"#;

    fn slot(position: usize) -> Slot {
        Slot {
            instance: 0,
            position,
        }
    }

    #[test]
    fn follows_the_connected_real_outputs_only() {
        let mut o = SummaryObserver::new();
        let link = RecordedConnection {
            from: slot(0),
            to: slot(2),
        };
        o.start(&setup(VARIABLES, vec![link])).unwrap();
        feed(
            &mut o,
            &[&[0.5, 9.0, 1.0], &[-2.0, 8.0, -3.0], &[1.5, 7.0, 0.0]],
        );
        o.finish(&RunEnd {
            reason: EndReason::Completed,
            points: 3,
            last_time_ns: Some(2_000_000_000),
        })
        .unwrap();
        let s = o.summary().unwrap();
        assert_eq!(s.points, 3);
        assert_eq!(s.outputs.len(), 1);
        assert_eq!(s.outputs[0].label, "m.y");
        assert_eq!(s.outputs[0].range, Some((-2.0, 1.5)));
        let text = s.to_string();
        assert!(text.contains("points:        3 (t = 0 s to 2 s)"), "{text}");
        assert!(
            text.contains("ended:         reached the stop time"),
            "{text}"
        );
        assert!(text.contains("m.y  -2.0000 .. 1.5000 m"), "{text}");
        assert!(!text.contains("m.w"), "{text}");
    }

    #[test]
    fn without_connections_every_real_output_is_followed() {
        let mut o = SummaryObserver::new();
        o.start(&setup(VARIABLES, Vec::new())).unwrap();
        feed(&mut o, &[&[1.0, 2.0, 0.0]]);
        o.finish(&RunEnd {
            reason: EndReason::EndedByFmu {
                instance: "m".into(),
                signal: "fmi2Discard with fmi2Terminated",
                time_ns: 0,
                message: "done".into(),
            },
            points: 1,
            last_time_ns: Some(0),
        })
        .unwrap();
        let s = o.summary().unwrap();
        let labels: Vec<&str> = s.outputs.iter().map(|o| o.label.as_str()).collect();
        assert_eq!(labels, ["m.y", "m.w"]);
        let text = s.to_string();
        assert!(text.contains("Real outputs (min .. max):"), "{text}");
        assert!(
            text.contains("ended:         `m` ended the run at t = 0 s (fmi2Discard with fmi2Terminated): done"),
            "{text}"
        );
    }
}
