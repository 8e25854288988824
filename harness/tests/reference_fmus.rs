//! The master against FMUs nobody here wrote: the Modelica Association's Reference
//! FMUs (FMI 2.0 and FMI 3.0 builds), with their own reference results, from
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

use std::io::{Read, Write};

use harness::import::{Value, hex};
use harness::observer::EndReason;
use harness::scenario::SolverKind;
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

fn fmu3(model: &str) -> PathBuf {
    reference_dir().join("fmi3").join(format!("{model}.fmu"))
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

/// The scenario of the FMU at `path` on its own with its DefaultExperiment (the step
/// `fallback_step` where it gives none).
fn alone_at(path: PathBuf, fallback_step: f64) -> Scenario {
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

/// Whether a recorded value equals the text of a reference cell exactly (an array
/// cell holds its elements separated by spaces).
fn same(value: &Value, text: &str) -> bool {
    match value {
        Value::Real(v) => text.parse::<f64>().ok() == Some(*v),
        Value::Float32(v) => text.parse::<f32>().ok() == Some(*v),
        Value::Integer(v) => text.parse::<i32>().ok() == Some(*v),
        Value::Int8(v) => text.parse::<i8>().ok() == Some(*v),
        Value::UInt8(v) => text.parse::<u8>().ok() == Some(*v),
        Value::Int16(v) => text.parse::<i16>().ok() == Some(*v),
        Value::UInt16(v) => text.parse::<u16>().ok() == Some(*v),
        Value::UInt32(v) => text.parse::<u32>().ok() == Some(*v),
        Value::Int64(v) => text.parse::<i64>().ok() == Some(*v),
        Value::UInt64(v) => text.parse::<u64>().ok() == Some(*v),
        Value::Boolean(v) => text == if *v { "true" } else { "false" },
        Value::String(v) => text == v,
        Value::Binary(v) => text == hex(v),
        Value::Array(items) => {
            let cells: Vec<&str> = text.split_whitespace().collect();
            cells.len() == items.len() && items.iter().zip(cells).all(|(v, t)| same(v, t))
        }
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

/// Runs each of `models` (the FMU at `path_of(model)` and the number of its output
/// columns) alone with its DefaultExperiment and checks every output against its
/// reference CSV. Every run completes, except Stair's, which the FMU ends at 9 s with
/// a `signal` naming how.
fn assert_reference_results(
    path_of: impl Fn(&str) -> PathBuf,
    models: &[(&str, usize)],
    stair_signal: &str,
) {
    for &(model, outputs) in models {
        let (recorder, reason) = run(&alone_at(path_of(model), 0.1));
        let compared = assert_matches(&recorder, "m", &reference_csv(&format!("{model}_out.csv")));
        assert_eq!(compared, outputs, "{model}: columns compared");
        if model == "Stair" {
            assert!(
                matches!(&reason, EndReason::EndedByFmu { instance, time_ns, signal, .. }
                    if instance == "m" && *time_ns == 9_000_000_000
                        && signal.contains(stair_signal)),
                "{reason:?}"
            );
        } else {
            assert_eq!(reason, EndReason::Completed, "{model}");
        }
    }
}

/// Stair at 0.2 s steps: the run ends at 9 s, with `counter` at 10, after 46 points,
/// and the observers are told why.
fn assert_stair_ends_at_nine_seconds(path: PathBuf) {
    let (recorder, reason) = run(&alone_at(path, 0.2));
    assert_eq!(recorder.times_ns.last(), Some(&9_000_000_000));
    assert_eq!(
        recorder.column("m.counter").unwrap().last(),
        Some(&&Value::Integer(10))
    );
    assert_eq!(recorder.end.as_ref().unwrap().reason, reason);
    assert_eq!(recorder.end.as_ref().unwrap().points, 46);
}

#[test]
fn every_fmi2_reference_fmu_matches_its_reference_result() {
    assert_reference_results(
        fmu2,
        &[
            ("BouncingBall", 2),
            ("Dahlquist", 1),
            ("Feedthrough", 6),
            ("Stair", 1),
            ("VanDerPol", 2),
        ],
        "fmi2Terminated",
    );
}

#[test]
fn stair_ends_the_run_at_nine_seconds_with_counter_ten() {
    assert_stair_ends_at_nine_seconds(fmu2("Stair"));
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

/// FMI 2.0 Dahlquist's state through the Feedthrough at `feedthrough` (either
/// standard), in one scenario: the pass-through equals Dahlquist's own reference
/// result at every row (Feedthrough has direct feedthrough, so its output is read after
/// its input is set at the same point).
fn assert_dahlquist_through(feedthrough: PathBuf) {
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
        feedthrough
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
fn dahlquist_into_feedthrough_equals_the_dahlquist_reference() {
    assert_dahlquist_through(fmu2("Feedthrough"));
}

#[test]
fn every_fmi3_reference_fmu_matches_its_reference_result() {
    assert_reference_results(
        fmu3,
        &[
            ("BouncingBall", 2),
            ("Dahlquist", 1),
            // Every FMI 3.0 type: Float32 (2), Float64 (2), the eight integer types,
            // Boolean, String, Binary, Enumeration.
            ("Feedthrough", 16),
            ("Stair", 1),
        ],
        "terminateSimulation",
    );
}

#[test]
fn fmi3_stair_ends_the_run_at_nine_seconds_with_counter_ten() {
    assert_stair_ends_at_nine_seconds(fmu3("Stair"));
}

/// FMI 2.0 Dahlquist's state into an FMI 3.0 Feedthrough's Float64 input.
#[test]
fn fmi2_dahlquist_into_fmi3_feedthrough_equals_the_dahlquist_reference() {
    assert_dahlquist_through(fmu3("Feedthrough"));
}

/// Two FMI 3.0 Feedthrough instances, one connection of every type, with start
/// values at the edges of each type's range: every bit arrives.
#[test]
fn fmi3_feedthrough_into_feedthrough_carries_every_type_exactly() {
    let path = fmu3("Feedthrough");
    let cases: Vec<(&str, &str, Value)> = vec![
        ("Float32_continuous", "0.1", Value::Float32(0.1)),
        (
            "Float32_discrete",
            "-3.4028235e38",
            Value::Float32(f32::MIN),
        ),
        ("Float64_continuous", "3.25", Value::Real(3.25)),
        ("Float64_discrete", "-1e-300", Value::Real(-1e-300)),
        ("Int8", "-128", Value::Int8(i8::MIN)),
        ("UInt8", "255", Value::UInt8(u8::MAX)),
        ("Int16", "-32768", Value::Int16(i16::MIN)),
        ("UInt16", "65535", Value::UInt16(u16::MAX)),
        ("Int32", "-2147483648", Value::Integer(i32::MIN)),
        ("UInt32", "4294967295", Value::UInt32(u32::MAX)),
        // Neither survives a trip through f64.
        (
            "Int64",
            "-9223372036854775807",
            Value::Int64(-9_223_372_036_854_775_807),
        ),
        (
            "UInt64",
            "\"18446744073709551615\"",
            Value::UInt64(u64::MAX),
        ),
        ("Boolean", "true", Value::Boolean(true)),
        (
            "String",
            "\"a, \\\"quoted\\\" string\"",
            Value::String("a, \"quoted\" string".to_string()),
        ),
        ("Binary", "\"00ff10\"", Value::Binary(vec![0, 255, 16])),
        ("Enumeration", "2", Value::Int64(2)),
    ];
    let starts: Vec<String> = cases
        .iter()
        .map(|(name, toml, _)| format!("{name}_input = {toml}"))
        .collect();
    let mut text = format!(
        "step = 0.1\nstop_time = 1\n[fmus.a]\npath = {path:?}\nstart = {{ {} }}\n[fmus.b]\npath = {path:?}\n",
        starts.join(", ")
    );
    for (name, _, _) in &cases {
        text.push_str(&format!(
            "[[connections]]\nfrom = \"a.{name}_output\"\nto = \"b.{name}_input\"\n"
        ));
    }
    let scenario = Scenario::from_toml_str(&text, Path::new("."), Path::new("ft3.toml"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let (recorder, reason) = run(&scenario);
    assert_eq!(reason, EndReason::Completed);
    assert_eq!(recorder.times_ns.len(), 11);
    for (name, _, expected) in &cases {
        for column in [
            format!("a.{name}_output"),
            format!("b.{name}_input"),
            format!("b.{name}_output"),
        ] {
            let values = recorder.column(&column).unwrap();
            assert!(
                values.iter().all(|v| *v == expected),
                "{column}: {values:?}, expected {expected:?} throughout"
            );
        }
    }
}

/// Connections between different types, and start values of the wrong type or out
/// of range, are refused naming both sides.
#[test]
fn mismatched_fmi3_types_are_refused_by_name() {
    let ft3 = fmu3("Feedthrough");
    let ft2 = fmu2("Feedthrough");
    let scenario = |extra: &str| {
        let text = format!(
            "step = 0.1\nstop_time = 1\n[fmus.a]\npath = {ft3:?}\n[fmus.b]\npath = {ft3:?}\n[fmus.c]\npath = {ft2:?}\n{extra}"
        );
        let scenario =
            Scenario::from_toml_str(&text, Path::new("."), Path::new("bad.toml")).unwrap();
        match Simulation::new(&scenario) {
            Ok(_) => panic!("accepted: {extra}"),
            Err(e) => e.to_string(),
        }
    };
    let connect = |from: &str, to: &str| {
        scenario(&format!(
            "[[connections]]\nfrom = \"{from}\"\nto = \"{to}\"\n"
        ))
    };
    let e = connect("a.Int8_output", "b.Int16_input");
    assert!(
        e.contains("type mismatch") && e.contains("an Int8") && e.contains("an Int16"),
        "{e}"
    );
    let e = connect("a.Float32_continuous_output", "c.Float64_continuous_input");
    assert!(e.contains("a Float32") && e.contains("a Real"), "{e}");
    let e = connect("a.Enumeration_output", "c.Enumeration_input");
    assert!(e.contains("type mismatch"), "{e}");
    let e = scenario("[fmus.a.start]\nInt8_input = 200\n");
    assert!(
        e.contains("`a.Int8_input` is an Int8, an 8-bit integer (-128 to 127), and 200 is out of that range"),
        "{e}"
    );
    let e = scenario("[fmus.a.start]\nBinary_input = \"abc\"\n");
    assert!(e.contains("`a.Binary_input` is a Binary"), "{e}");
}

/// Copies a Reference FMU with its modelDescription.xml edited.
fn with_model_description(src: &Path, dst: &Path, edit: impl Fn(&str) -> String) {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for i in 0..archive.len() {
        let mut member = archive.by_index(i).unwrap();
        let name = member.name().unwrap().to_string();
        if member.is_dir() {
            out.add_directory(name, options).unwrap();
            continue;
        }
        let mut bytes = Vec::new();
        member.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            bytes = edit(std::str::from_utf8(&bytes).unwrap()).into_bytes();
        }
        out.start_file(name, options).unwrap();
        out.write_all(&bytes).unwrap();
    }
    out.finish().unwrap();
}

#[test]
fn fmi3_fmus_without_co_simulation_run_as_model_exchange_and_others_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let me_only = dir.path().join("me_only.fmu");
    with_model_description(&fmu3("Dahlquist"), &me_only, |xml| {
        let start = xml.find("<CoSimulation").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        let stripped = format!("{}{}", &xml[..start], &xml[end..]);
        assert!(stripped.contains("<ModelExchange"));
        stripped
    });
    // It loads, and runs as Model Exchange without being told: with Euler at the
    // communication step, the Reference FMUs' own Co-Simulation algorithm, it repeats
    // the reference result to the last bits (x + h (-k x) is rounded differently from
    // the FMU's own step); with CVODE it follows x = e^-t within the tolerance.
    let fmu = Fmu::open(&me_only).unwrap();
    assert!(fmu.model_description().co_simulation.is_none());
    let reference = reference_csv("Dahlquist_out.csv");
    for solver in [SolverKind::Euler, SolverKind::Cvode] {
        let mut scenario = alone_at(me_only.clone(), 0.1);
        scenario.fmus.get_mut("m").unwrap().solver = Some(solver);
        let (recorder, reason) = run(&scenario);
        assert_eq!(reason, EndReason::Completed, "{solver:?}");
        assert_eq!(recorder.times_ns.len(), reference.rows.len(), "{solver:?}");
        let x = recorder.column("m.x").unwrap();
        for (k, row) in reference.rows.iter().enumerate() {
            let Value::Real(x) = *x[k] else {
                panic!("{:?}", x[k])
            };
            let t: f64 = row[0].parse().unwrap();
            let expected = match solver {
                SolverKind::Euler => row[1].parse::<f64>().unwrap(),
                SolverKind::Cvode => (-t).exp(),
            };
            let bound = match solver {
                SolverKind::Euler => 1e-12 * expected,
                SolverKind::Cvode => 1e-4,
            };
            assert!(
                (x - expected).abs() <= bound,
                "{solver:?} at t = {t}: {x} vs {expected}"
            );
        }
    }

    let neither = dir.path().join("se_only.fmu");
    with_model_description(&fmu3("Dahlquist"), &neither, |xml| {
        let start = xml.find("<ModelExchange").unwrap();
        let end = xml.find("<LogCategories").unwrap();
        format!(
            "{}<ScheduledExecution modelIdentifier=\"Dahlquist\"/>\n  {}",
            &xml[..start],
            &xml[end..]
        )
    });
    let e = Fmu::open(&neither).unwrap_err().to_string();
    assert!(
        e.contains(
            "not a Co-Simulation or Model Exchange FMU (it supports Scheduled Execution only)"
        ),
        "{e}"
    );

    let clocked = dir.path().join("clocked.fmu");
    with_model_description(&fmu3("Dahlquist"), &clocked, |xml| {
        xml.replace(
            "</ModelVariables>",
            r#"<Clock name="tick" valueReference="99" causality="input" intervalVariability="constant" intervalDecimal="0.1"/>
  </ModelVariables>"#,
        )
    });
    let e = Fmu::open(&clocked).unwrap_err().to_string();
    assert!(e.contains("it has Clock variables (`tick`)"), "{e}");

    let wrong_token = dir.path().join("token.fmu");
    with_model_description(&fmu3("Dahlquist"), &wrong_token, |xml| {
        let start = xml.find("instantiationToken=\"").unwrap() + 20;
        format!(
            "{}{{0000}}{}",
            &xml[..start],
            &xml[xml[start..].find('"').unwrap() + start..]
        )
    });
    let fmu = Fmu::open(&wrong_token).unwrap();
    let e = fmu
        .instantiate("t", harness::import::Interface::CoSimulation, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("fmi3InstantiateCoSimulation failed"), "{e}");
}

/// FMI 3.0 into FMI 2.0 for every type the two share (Float64/Real, Int32/Integer,
/// Boolean, String), and FMI 2.0 back into FMI 3.0: a C `bool` becomes an
/// `fmi2Boolean` int and back without changing.
#[test]
fn fmi3_and_fmi2_feedthroughs_exchange_every_shared_type_both_ways() {
    let text = format!(
        r#"step = 0.1
stop_time = 1
[fmus.a3]
path = {:?}
start = {{ Float64_continuous_input = -0.125, Int32_input = 2147483647, Boolean_input = true, String_input = "from 3" }}
[fmus.b2]
path = {:?}
[fmus.c3]
path = {:?}
[[connections]]
from = "a3.Float64_continuous_output"
to = "b2.Float64_continuous_input"
[[connections]]
from = "a3.Int32_output"
to = "b2.Int32_input"
[[connections]]
from = "a3.Boolean_output"
to = "b2.Boolean_input"
[[connections]]
from = "a3.String_output"
to = "b2.String_input"
[[connections]]
from = "b2.Float64_continuous_output"
to = "c3.Float64_continuous_input"
[[connections]]
from = "b2.Int32_output"
to = "c3.Int32_input"
[[connections]]
from = "b2.Boolean_output"
to = "c3.Boolean_input"
[[connections]]
from = "b2.String_output"
to = "c3.String_input"
"#,
        fmu3("Feedthrough"),
        fmu2("Feedthrough"),
        fmu3("Feedthrough")
    );
    let scenario = Scenario::from_toml_str(&text, Path::new("."), Path::new("mix.toml")).unwrap();
    let (recorder, reason) = run(&scenario);
    assert_eq!(reason, EndReason::Completed);
    for (name, expected) in [
        ("Float64_continuous", Value::Real(-0.125)),
        ("Int32", Value::Integer(i32::MAX)),
        ("Boolean", Value::Boolean(true)),
        ("String", Value::String("from 3".to_string())),
    ] {
        for column in [
            format!("b2.{name}_input"),
            format!("b2.{name}_output"),
            format!("c3.{name}_input"),
            format!("c3.{name}_output"),
        ] {
            let values = recorder.column(&column).unwrap();
            assert!(
                values.iter().all(|v| **v == expected),
                "{column}: {values:?}, expected {expected:?} throughout"
            );
        }
    }
}

/// An FMI 3.0 `<Alias>` names its variable in a scenario: BouncingBall's `h_ft`
/// (h shown in feet; the value is h) feeds Feedthrough, which passes on h.
#[test]
fn an_fmi3_alias_names_its_variable_in_a_connection() {
    let text = format!(
        "step = 0.01\nstop_time = 1\n[fmus.ball]\npath = {:?}\n[fmus.ft]\npath = {:?}\n\
         [[connections]]\nfrom = \"ball.h_ft\"\nto = \"ft.Float64_continuous_input\"\n",
        fmu3("BouncingBall"),
        fmu3("Feedthrough")
    );
    let scenario = Scenario::from_toml_str(&text, Path::new("."), Path::new("a.toml")).unwrap();
    let (recorder, reason) = run(&scenario);
    assert_eq!(reason, EndReason::Completed);
    assert!(
        recorder.column("ball.h_ft").is_none(),
        "recorded once, as h"
    );
    let h = recorder.reals("ball.h").unwrap();
    assert_eq!(recorder.reals("ft.Float64_continuous_output").unwrap(), h);
    assert!(h.iter().any(|&x| x < 0.5), "the ball fell");
}
