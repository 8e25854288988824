//! The master against FMUs nobody here wrote: the Modelica Association's Reference
//! FMUs (FMI 2.0 builds), with their own reference results, from
//! `../shared/reference-fmus/` beside the workspace.
//!
//! Every FMU runs with its `DefaultExperiment` (Feedthrough declares no step: it runs
//! at the step of its reference result, 0.1 s) and every output of the reference CSV
//! is compared at every row. The values must be **equal**: these FMUs are
//! deterministic, and the master passes them exactly the communication times and
//! steps their reference runs used, so any difference would be a bug of the master
//! (a value read at the wrong time, a lost type). The times are compared within
//! 1e-12 s only because the reference CSVs were written by a loop that adds the step
//! (`0.30000000000000004`), where the master counts integer nanoseconds (`0.3`).

use std::path::{Path, PathBuf};

use harness::import::Value;
use harness::observer::EndReason;
use harness::{Fmu, MemoryRecorder, Scenario, Simulation};

/// Time tolerance, seconds (see the module documentation).
const TIME_TOLERANCE: f64 = 1e-12;

fn reference_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference-fmus");
    assert!(
        dir.join("fmi2").is_dir(),
        "{} is missing: the Reference FMUs belong beside the workspace (../shared/reference-fmus)",
        dir.display()
    );
    dir
}

fn fmu2(model: &str) -> PathBuf {
    reference_dir().join("fmi2").join(format!("{model}.fmu"))
}

/// A reference CSV: its header and its rows, as text.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn reference_csv(name: &str) -> Table {
    let path = reference_dir().join("reference").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    Table { header, rows }
}

/// The scenario of one FMU on its own with its DefaultExperiment.
fn alone(model: &str, fallback_step: f64) -> Scenario {
    let path = fmu2(model);
    let fmu = Fmu::open(&path).unwrap();
    let de = fmu.model_description().default_experiment.unwrap();
    let text = format!(
        "start_time = {}\nstep = {}\nstop_time = {}\n[fmus.m]\npath = {:?}\n",
        de.start_time.unwrap_or(0.0),
        de.step_size.unwrap_or(fallback_step),
        de.stop_time.unwrap(),
        path.to_str().unwrap()
    );
    Scenario::from_toml_str(&text, Path::new("."), Path::new("reference.toml")).unwrap()
}

fn run(scenario: &Scenario) -> (MemoryRecorder, EndReason) {
    let mut recorder = MemoryRecorder::new();
    let end = Simulation::new(scenario)
        .unwrap()
        .run(&mut [&mut recorder])
        .unwrap();
    (recorder, end.reason)
}

/// Whether a recorded value equals the text of a reference cell exactly.
fn same(value: &Value, text: &str) -> bool {
    match value {
        Value::Real(v) => text.parse::<f64>().ok() == Some(*v),
        Value::Integer(v) => text.parse::<i32>().ok() == Some(*v),
        Value::Boolean(v) => text == if *v { "true" } else { "false" },
        Value::String(v) => text == v,
    }
}

/// Compares every row and every column the recording has (`<instance>.<name>`) with
/// the reference; returns how many columns were compared.
fn assert_matches(recorder: &MemoryRecorder, instance: &str, reference: &Table) -> usize {
    assert_eq!(
        recorder.times_ns.len(),
        reference.rows.len(),
        "{instance}: points against reference rows"
    );
    let mut compared = 0;
    for (c, name) in reference.header.iter().enumerate().skip(1) {
        let Some(column) = recorder.column(&format!("{instance}.{name}")) else {
            continue;
        };
        compared += 1;
        for (k, row) in reference.rows.iter().enumerate() {
            assert!(
                same(column[k], &row[c]),
                "{instance}.{name} at row {k} (t = {}): {:?}, reference {}",
                row[0],
                column[k],
                row[c]
            );
        }
    }
    for (k, row) in reference.rows.iter().enumerate() {
        let t = recorder.times_ns[k] as f64 * 1e-9;
        let reference_t: f64 = row[0].parse().unwrap();
        assert!(
            (t - reference_t).abs() <= TIME_TOLERANCE,
            "row {k}: t = {t}, reference {reference_t}"
        );
    }
    compared
}

#[test]
fn every_fmi2_reference_fmu_matches_its_reference_result() {
    for (model, outputs) in [
        ("BouncingBall", 2),
        ("Dahlquist", 1),
        ("Feedthrough", 6),
        ("Stair", 1),
        ("VanDerPol", 2),
    ] {
        let (recorder, reason) = run(&alone(model, 0.1));
        let compared = assert_matches(&recorder, "m", &reference_csv(&format!("{model}_out.csv")));
        assert_eq!(compared, outputs, "{model}: columns compared");
        if model == "Stair" {
            assert!(
                matches!(&reason, EndReason::EndedByFmu { instance, time_ns, .. }
                    if instance == "m" && *time_ns == 9_000_000_000),
                "{reason:?}"
            );
        } else {
            assert_eq!(reason, EndReason::Completed, "{model}");
        }
    }
}

#[test]
fn stair_ends_the_run_at_nine_seconds_with_counter_ten() {
    let (recorder, reason) = run(&alone("Stair", 0.2));
    assert_eq!(recorder.times_ns.last(), Some(&9_000_000_000));
    assert_eq!(
        recorder.column("m.counter").unwrap().last(),
        Some(&&Value::Integer(10))
    );
    // The observers were told why.
    assert_eq!(recorder.end.as_ref().unwrap().reason, reason);
    assert_eq!(recorder.end.as_ref().unwrap().points, 46);
}

/// Two Feedthrough instances, the outputs of `a` into the inputs of `b`, one
/// connection of every FMI 2 type.
#[test]
fn feedthrough_into_feedthrough_carries_every_type() {
    let path = fmu2("Feedthrough");
    let text = format!(
        r#"step = 0.1
stop_time = 2
[fmus.a]
path = {path:?}
start = {{ Float64_continuous_input = 3.25, Float64_discrete_input = -1e-300, Int32_input = -2147483648, Boolean_input = true, String_input = "a, \"quoted\" string", Enumeration_input = 2 }}
[fmus.b]
path = {path:?}
[[connections]]
from = "a.Float64_continuous_output"
to = "b.Float64_continuous_input"
[[connections]]
from = "a.Float64_discrete_output"
to = "b.Float64_discrete_input"
[[connections]]
from = "a.Int32_output"
to = "b.Int32_input"
[[connections]]
from = "a.Boolean_output"
to = "b.Boolean_input"
[[connections]]
from = "a.String_output"
to = "b.String_input"
[[connections]]
from = "a.Enumeration_output"
to = "b.Enumeration_input"
"#
    );
    let scenario = Scenario::from_toml_str(&text, Path::new("."), Path::new("ft.toml")).unwrap();
    let (recorder, reason) = run(&scenario);
    assert_eq!(reason, EndReason::Completed);
    assert_eq!(recorder.times_ns.len(), 21);
    for (name, expected) in [
        ("Float64_continuous", Value::Real(3.25)),
        ("Float64_discrete", Value::Real(-1e-300)),
        ("Int32", Value::Integer(i32::MIN)),
        ("Boolean", Value::Boolean(true)),
        ("String", Value::String("a, \"quoted\" string".to_string())),
        ("Enumeration", Value::Integer(2)),
    ] {
        for column in [
            format!("a.{name}_output"),
            format!("b.{name}_input"),
            format!("b.{name}_output"),
        ] {
            let values = recorder.column(&column).unwrap();
            assert!(
                values.iter().all(|v| **v == expected),
                "{column}: {values:?}, expected {expected:?} throughout"
            );
        }
    }
}

/// Dahlquist's state through Feedthrough: the pass-through equals Dahlquist's own
/// reference result at every row (Feedthrough has direct feedthrough, so its output is
/// read after its input is set at the same point).
#[test]
fn dahlquist_into_feedthrough_equals_the_dahlquist_reference() {
    let text = format!(
        r#"step = 0.1
stop_time = 10
[fmus.dahlquist]
path = {:?}
[fmus.ft]
path = {:?}
[[connections]]
from = "dahlquist.x"
to = "ft.Float64_continuous_input"
"#,
        fmu2("Dahlquist"),
        fmu2("Feedthrough")
    );
    let scenario = Scenario::from_toml_str(&text, Path::new("."), Path::new("d.toml")).unwrap();
    let (recorder, reason) = run(&scenario);
    assert_eq!(reason, EndReason::Completed);
    let mut reference = reference_csv("Dahlquist_out.csv");
    assert_eq!(assert_matches(&recorder, "dahlquist", &reference), 1);
    reference.header[1] = "Float64_continuous_output".to_string();
    assert_eq!(assert_matches(&recorder, "ft", &reference), 1);
}

#[test]
fn fmi3_fmus_are_refused_with_a_clear_message() {
    for model in ["BouncingBall", "Dahlquist", "Feedthrough", "Stair"] {
        let path = reference_dir().join("fmi3").join(format!("{model}.fmu"));
        let err = Fmu::open(&path).unwrap_err().to_string();
        assert!(
            err.contains("fmiVersion \"3.0\" is not supported") && err.contains("FMI 2.0"),
            "{err}"
        );
    }
}
