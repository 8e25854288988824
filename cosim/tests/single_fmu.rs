//! `cosim run MODEL.fmu`: one FMU on its own from its DefaultExperiment, as fmusim and
//! FMPy run it, against the Reference FMUs' own results; input files with events,
//! every type and the rules between rows, their values computed here independently;
//! `--record`, `--no-mcap`, and the bad inputs, each refused with its place.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::*;

/// A CSV file as its header and rows of cells.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Table::parse(&text)
    }

    fn parse(text: &str) -> Table {
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header = reader
            .headers()
            .unwrap()
            .iter()
            .map(str::to_string)
            .collect();
        let rows = reader
            .records()
            .map(|r| r.unwrap().iter().map(str::to_string).collect())
            .collect();
        Table { header, rows }
    }

    fn column(&self, name: &str) -> Option<Vec<&str>> {
        let j = self.header.iter().position(|h| h == name)?;
        Some(self.rows.iter().map(|r| r[j].as_str()).collect())
    }
}

/// Whether two cells hold the same value: equal numbers (as `f64`, or exactly as
/// integers), or equal text.
fn same_cell(a: &str, b: &str) -> bool {
    if a == b {
        return true;
    }
    if let (Ok(x), Ok(y)) = (a.parse::<i128>(), b.parse::<i128>()) {
        return x == y;
    }
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Runs `cosim run FMU ARGS --csv --no-mcap`; returns the CSV and the summary.
fn run_csv(dir: &Path, fmu: &Path, args: &[&str]) -> (Table, String) {
    let csv = dir.join("result.csv");
    let mut all = vec!["run", arg(fmu), "--csv", arg(&csv), "--no-mcap"];
    all.extend(args);
    let summary = ok(&cosim_without_fmus(&all));
    (Table::read(&csv), summary)
}

#[test]
fn every_reference_fmu_runs_from_its_default_experiment_as_its_reference_result() {
    let cases = [
        ("fmi2", "BouncingBall"),
        ("fmi2", "Dahlquist"),
        ("fmi2", "Feedthrough"),
        ("fmi2", "Stair"),
        ("fmi2", "VanDerPol"),
        ("fmi3", "BouncingBall"),
        ("fmi3", "Dahlquist"),
        ("fmi3", "Feedthrough"),
        ("fmi3", "Stair"),
    ];
    for (standard, model) in cases {
        let dir = tempfile::tempdir().unwrap();
        let reference = Table::read(
            &reference_dir()
                .join("reference")
                .join(format!("{model}_out.csv")),
        );
        // Feedthrough gives no step: the step of its reference result.
        let step: &[&str] = if model == "Feedthrough" {
            &["--step", "0.1"]
        } else {
            &[]
        };
        let (ours, summary) = run_csv(dir.path(), &reference_fmu(standard, model), step);
        let what = format!("{standard} {model}");
        assert_eq!(ours.header[0], "time", "{what}");
        assert_eq!(ours.rows.len(), reference.rows.len(), "{what}: rows");
        let times = |t: &Table| -> Vec<f64> {
            t.column("time")
                .unwrap()
                .iter()
                .map(|c| c.parse().unwrap())
                .collect()
        };
        for (a, b) in times(&ours).iter().zip(times(&reference)) {
            // The reference was written by a loop that adds the step.
            assert!((a - b).abs() < 1e-12, "{what}: time {a} against {b}");
        }
        let mut compared = 0;
        for name in &reference.header[1..] {
            let Some(column) = ours.column(name) else {
                // The FMI 2.0 builds have fewer variables than the reference names.
                assert_eq!(standard, "fmi2", "{what}: no column {name}");
                continue;
            };
            for (row, (a, b)) in column
                .iter()
                .zip(reference.column(name).unwrap())
                .enumerate()
            {
                assert!(
                    same_cell(a, b),
                    "{what}: {name} at row {row}: {a} against {b}"
                );
            }
            compared += 1;
        }
        assert!(compared >= 1, "{what}: nothing compared");
        // The outputs, by bare name, in modelDescription order, are the columns.
        assert!(
            ours.header[1..]
                .iter()
                .all(|h| !h.contains(&format!("{model}."))),
            "{what}: {:?}",
            ours.header
        );
        if model == "Stair" {
            assert!(
                summary.contains("`Stair` ended the run at t = 9 s"),
                "{summary}"
            );
        }
    }
}

/// An input file's rows, parsed as the tests read them: times and cells.
struct Rows {
    header: Vec<String>,
    times: Vec<f64>,
    cells: Vec<Vec<String>>,
}

impl Rows {
    fn parse(text: &str) -> Rows {
        let table = Table::parse(text);
        let times = table.rows.iter().map(|r| r[0].parse().unwrap()).collect();
        let cells = table.rows.iter().map(|r| r[1..].to_vec()).collect();
        Rows {
            header: table.header,
            times,
            cells,
        }
    }

    /// The value of column `j` at `t` by the rules: the last row at or before `t`
    /// (held), or linear between it and the next (interpolated); before the first
    /// row the first, after the last the last.
    fn expected(&self, j: usize, t: f64, linear: bool) -> String {
        let last = self.times.iter().rposition(|&r| r <= t + 1e-12);
        let Some(i) = last else {
            return self.cells[0][j].clone();
        };
        if !linear || i + 1 == self.times.len() {
            return self.cells[i][j].clone();
        }
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let (v0, v1): (f64, f64) = (
            self.cells[i][j].parse().unwrap(),
            self.cells[i + 1][j].parse().unwrap(),
        );
        let w0 = (t1 - t) / (t1 - t0);
        (w0 * v0 + (1.0 - w0) * v1).to_string()
    }

    /// The event times: repeated times, and changes of held columns.
    fn events(&self, held: &[usize]) -> Vec<f64> {
        let mut events = Vec::new();
        for i in 1..self.times.len() {
            let changed = held
                .iter()
                .any(|&j| self.cells[i][j] != self.cells[i - 1][j]);
            if self.times[i] == self.times[i - 1] || changed {
                events.push(self.times[i]);
            }
        }
        events.dedup();
        events
    }
}

/// The FMI 3.0 Feedthrough's inputs, one column of each type, with a repeated time at
/// 0.25 s (an event), held columns that change at 0.73 s (between grid points) and at
/// 1.0 s, and the last row before the stop time.
const EVERY_TYPE: &str = "\
time,Float32_continuous_input,Float64_continuous_input,Float64_discrete_input,Int8_input,UInt8_input,Int16_input,UInt16_input,Int32_input,UInt32_input,Int64_input,UInt64_input,Boolean_input,String_input,Binary_input,Enumeration_input
0.05,0.5,1,2,-128,0,-32768,0,-2147483648,0,-9223372036854775808,0,0,first,00ff,1
0.25,1.5,2,3,-1,1,-1,1,-1,1,-1,1,1,second,0a0b,2
0.25,2.5,4,5,1,2,1,2,1,2,1,2,0,third,,1
0.73,3.5,8,5,1,3,1,2,1,2,1,2,0,third,,1
1.0,4.5,16,6,127,255,32767,65535,2147483647,4294967295,9223372036854775807,18446744073709551615,true,\"with, comma\",ffff,2
";

/// The columns of [`EVERY_TYPE`] that are interpolated (continuous Float32, Float64).
fn interpolated(name: &str) -> bool {
    name.ends_with("_continuous_input")
}

/// Checks every input value recorded in `mcap` (topic `/Feedthrough`) against the
/// rules applied to `rows`, at every recorded time; returns the recorded times.
fn check_inputs_follow_the_rules(mcap: &McapContents, rows: &Rows) -> Vec<f64> {
    let messages = &mcap.topics["/Feedthrough"];
    let mut times = Vec::new();
    for (seq, m) in messages.iter().enumerate() {
        assert_eq!(m.sequence as usize, seq, "sequence counts recorded points");
        let t = m.log_time as f64 / 1e9;
        times.push(t);
        for (j, name) in rows.header[1..].iter().enumerate() {
            let expected = rows.expected(j, t, interpolated(name));
            let got = &m.json[name.as_str()];
            let same = match got {
                serde_json::Value::Number(n) => same_cell(&n.to_string(), &expected),
                serde_json::Value::Bool(b) => {
                    expected == b.to_string() || expected == if *b { "1" } else { "0" }
                }
                serde_json::Value::String(s) => {
                    s == expected.trim_matches('"') || s.eq_ignore_ascii_case(&expected)
                }
                other => panic!("{name}: {other}"),
            };
            // A Float32 is set as the f32 nearest to the value computed in f64.
            let float32 = name.starts_with("Float32") && {
                let got: f32 = got.to_string().parse().unwrap();
                let expected: f64 = expected.parse().unwrap();
                got == expected as f32
            };
            assert!(
                same || float32,
                "{name} at t = {t}: {got} against {expected}"
            );
        }
    }
    times
}

#[test]
fn an_input_file_of_every_type_sets_what_the_rules_say_and_events_cut_the_steps() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("every-type.csv");
    std::fs::write(&file, EVERY_TYPE).unwrap();
    let mcap = dir.path().join("ft.mcap");
    let fmu = reference_fmu("fmi3", "Feedthrough");
    ok(&cosim_without_fmus(&[
        "run",
        arg(&fmu),
        "--input-file",
        arg(&file),
        "--step",
        "0.1",
        "--stop-time",
        "1.2",
        "--out",
        arg(&mcap),
    ]));
    let rows = Rows::parse(EVERY_TYPE);
    let contents = read_mcap(&mcap);
    let times = check_inputs_follow_the_rules(&contents, &rows);
    // The grid and the events between its points: 0.25 (a repeated time) and 0.73
    // (held columns change); 1.0 is a grid point.
    let held: Vec<usize> = rows.header[1..]
        .iter()
        .enumerate()
        .filter(|(_, n)| !interpolated(n))
        .map(|(j, _)| j)
        .collect();
    assert_eq!(rows.events(&held), [0.25, 0.73, 1.0]);
    let mut expected: Vec<f64> = (0..=12).map(|k| k as f64 / 10.0).collect();
    expected.extend([0.25, 0.73]);
    expected.sort_by(f64::total_cmp);
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (a, b) in times.iter().zip(&expected) {
        assert!((a - b).abs() < 1e-9, "{times:?}");
    }
    // The source's own topic holds what it gave.
    let given = &contents.topics["/input"];
    assert_eq!(given.len(), times.len());
    // Before the event at 0.25 s the first row's value, from it on the third row's
    // (the second of the two at 0.25 s).
    assert_eq!(given[2].json["Int8_input"], -128);
    assert_eq!(given[3].json["Int8_input"], 1);
}

#[test]
fn in_a_scenario_the_grid_stays_fixed_and_inputs_are_sampled_on_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("every-type.csv"), EVERY_TYPE).unwrap();
    let fmu = reference_fmu("fmi3", "Feedthrough");
    let scenario = dir.path().join("s.toml");
    let mut text = format!(
        "step = 0.1\nstop_time = 1.2\n[fmus.ft]\npath = {:?}\n[inputs.drive]\npath = \"every-type.csv\"\n",
        arg(&fmu)
    );
    let rows = Rows::parse(EVERY_TYPE);
    for name in &rows.header[1..] {
        text.push_str(&format!(
            "[[connections]]\nfrom = \"drive.{name}\"\nto = \"ft.{name}\"\n"
        ));
    }
    std::fs::write(&scenario, text).unwrap();
    let mcap = dir.path().join("s.mcap");
    ok(&cosim_without_fmus(&[
        "run",
        arg(&scenario),
        "--out",
        arg(&mcap),
    ]));
    let mut contents = read_mcap(&mcap);
    let ft = contents.topics.remove("/ft").unwrap();
    contents.topics.insert("/Feedthrough".to_string(), ft);
    let times = check_inputs_follow_the_rules(&contents, &rows);
    assert_eq!(times.len(), 13, "{times:?}");
    assert!(contents.topics.contains_key("/drive"));
}

#[test]
fn the_fmi2_feedthrough_takes_an_input_file_too() {
    let dir = tempfile::tempdir().unwrap();
    let text = "time,Float64_continuous_input,Float64_discrete_input,Int32_input,Boolean_input,String_input,Enumeration_input\n\
                0,0,0,0,0,a,1\n0.35,7,1,3,1,b,2\n0.35,-7,2,4,false,c,1\n1,0,3,5,1,d,2\n";
    let file = dir.path().join("in.csv");
    std::fs::write(&file, text).unwrap();
    let mcap = dir.path().join("ft2.mcap");
    ok(&cosim_without_fmus(&[
        "run",
        arg(&reference_fmu("fmi2", "Feedthrough")),
        "--input-file",
        arg(&file),
        "--step",
        "0.1",
        "--out",
        arg(&mcap),
    ]));
    let times = check_inputs_follow_the_rules(&read_mcap(&mcap), &Rows::parse(text));
    // 0 .. 2 s at 0.1 s, and the event at 0.35 s.
    assert_eq!(times.len(), 22);
}

#[test]
fn record_chooses_the_columns_and_their_order_and_no_mcap_writes_none() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = reference_fmu("fmi3", "BouncingBall");
    let (table, _) = run_csv(
        dir.path(),
        &fmu,
        &[
            "--record",
            "v",
            "--record",
            "g",
            "--record",
            "BouncingBall.h",
        ],
    );
    assert_eq!(table.header, ["time", "v", "g", "h"]);
    assert_eq!(table.rows[0][2], "-9.81", "the parameter g");
    // --no-mcap: nothing but the CSV, in a directory of its own.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", arg(&fmu), "--no-mcap"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        ok(&o).contains("301 points (no file written: --no-mcap)"),
        "{}",
        stdout(&o)
    );
    assert!(!dir.path().join("out").exists());
    let err = one_line_error(&cosim_without_fmus(&[
        "run",
        arg(&fmu),
        "--no-mcap",
        "--record",
        "hh",
    ]));
    assert!(
        err.contains("unknown variable `hh`") && err.contains("did you mean `h`"),
        "{err}"
    );
    // In a scenario: INSTANCE.VARIABLE, and the MCAP holds the same selection.
    let mcap = dir.path().join("r.mcap");
    let csv = dir.path().join("r.csv");
    ok(&cosim(&[
        "run",
        "--stop-time",
        "0.1",
        "--record",
        "controller.u",
        "--record",
        "plant.theta",
        "--out",
        arg(&mcap),
        "--csv",
        arg(&csv),
    ]));
    assert_eq!(
        Table::read(&csv).header,
        ["time", "controller.u", "plant.theta"]
    );
    let contents = read_mcap(&mcap);
    let keys: Vec<&String> = contents.topics["/plant"][0]
        .json
        .as_object()
        .unwrap()
        .keys()
        .collect();
    assert_eq!(keys, ["theta"]);
}

#[test]
fn set_takes_the_bare_name_and_the_instance_prefix() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = reference_fmu("fmi2", "Dahlquist");
    let (bare, _) = run_csv(dir.path(), &fmu, &["--set", "k=2"]);
    let (prefixed, _) = run_csv(dir.path(), &fmu, &["--set", "Dahlquist.k=2"]);
    let (default, _) = run_csv(dir.path(), &fmu, &[]);
    assert_eq!(bare.rows, prefixed.rows);
    assert_ne!(bare.rows, default.rows);
}

#[test]
fn times_default_as_fmusim_and_the_last_step_follows_the_fmu() {
    let dir = tempfile::tempdir().unwrap();
    // Feedthrough gives no step: (2 - 0) / 500.
    let (table, summary) = run_csv(dir.path(), &reference_fmu("fmi3", "Feedthrough"), &[]);
    assert_eq!(table.rows.len(), 501);
    assert!(
        summary.contains("(stop - start) / 500 = 0.004 s"),
        "{summary}"
    );
    // No stop time: 1 s after the start, said in the summary.
    let no_stop = dir.path().join("nostop.fmu");
    with_model_description(&reference_fmu("fmi3", "Dahlquist"), &no_stop, |xml| {
        xml.replace("stopTime=\"10\"", "")
    });
    let (table, summary) = run_csv(dir.path(), &no_stop, &["--start-time", "-0.5"]);
    assert!(
        summary.contains("the run lasts 1 s, to t = 0.5 s"),
        "{summary}"
    );
    assert_eq!(table.rows.first().unwrap()[0], "-0.5");
    assert_eq!(table.rows.last().unwrap()[0], "0.5");
    // A span that is not a whole number of steps: a shorter last step ...
    let (table, _) = run_csv(
        dir.path(),
        &reference_fmu("fmi3", "Dahlquist"),
        &["--stop-time", "1", "--step", "0.3"],
    );
    let times: Vec<&str> = table.rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(times, ["0", "0.3", "0.6", "0.9", "1"]);
    // ... or, for an FMU that cannot take one, the run ends at the last whole step.
    let fixed = dir.path().join("fixed.fmu");
    with_model_description(&reference_fmu("fmi3", "Dahlquist"), &fixed, |xml| {
        xml.replace(
            "canHandleVariableCommunicationStepSize=\"true\"",
            "canHandleVariableCommunicationStepSize=\"false\"",
        )
    });
    let (table, summary) = run_csv(dir.path(), &fixed, &["--stop-time", "1", "--step", "0.3"]);
    let times: Vec<&str> = table.rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(times, ["0", "0.3", "0.6", "0.9"]);
    assert!(
        summary.contains("the run ends at the last whole step, t = 0.9 s"),
        "{summary}"
    );
}

#[test]
fn a_file_that_is_neither_an_fmu_nor_a_scenario_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let binary = dir.path().join("model.fmu");
    std::fs::write(&binary, [0u8, 159, 146, 150, 1, 2, 3]).unwrap();
    let err = one_line_error(&cosim_without_fmus(&["run", arg(&binary)]));
    assert!(
        err.contains("is neither an FMU (a zip archive) nor a scenario file (TOML text)"),
        "{err}"
    );
    // Named anything, a zip archive is an FMU.
    let renamed = dir.path().join("bouncing.toml");
    std::fs::copy(reference_fmu("fmi3", "BouncingBall"), &renamed).unwrap();
    let (table, _) = run_csv(dir.path(), &renamed, &[]);
    assert_eq!(table.rows.len(), 301);
}

/// Runs Feedthrough with the input file `text`; returns the one-line error.
fn bad_input_file(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.csv");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("never.mcap");
    let o = cosim_without_fmus(&[
        "run",
        arg(&reference_fmu("fmi3", "Feedthrough")),
        "--input-file",
        arg(&file),
        "--step",
        "0.1",
        "--out",
        arg(&out),
    ]);
    let err = one_line_error(&o);
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "bad.csv")
        .collect();
    // A file refused before the run leaves nothing; one that fails during the run
    // leaves its finished MCAP, as any failed run does.
    assert!(left.is_empty() || left == ["never.mcap"], "{left:?}");
    err
}

#[test]
fn bad_input_files_name_their_file_line_and_column() {
    let cases: BTreeMap<&str, &str> = [
        (
            "time,Float64_continuous_input\n0,1\n1,2\n0.5,3\n",
            "line 4, column 1: the time goes backwards",
        ),
        (
            "time,Int8_input\n0,1\n1,1000\n",
            "line 3, column 2 (`Int8_input`): `1000` is not an Int8",
        ),
        (
            "time,Float64_continuous_input\n0,nan\n",
            "line 2, column 2 (`Float64_continuous_input`): `nan` is not a finite number",
        ),
        ("time,Float64_continuous_input\n0,1,2\n", "line 2: 3 cells"),
        ("", "the file is empty"),
        (
            "time,Int8_input,Int8_input\n0,1,1\n",
            "column 3: `Int8_input` is also column 2",
        ),
        (
            "time,Float64_continuous_inptu\n0,1\n",
            "column `Float64_continuous_inptu` names no input or tunable parameter of Feedthrough (did you mean `Float64_continuous_input`?)",
        ),
        (
            "time,Boolean_input\n0,maybe\n",
            "`maybe` is not a Boolean",
        ),
    ]
    .into_iter()
    .collect();
    for (text, expected) in cases {
        let err = bad_input_file(text);
        assert!(err.contains(expected), "{text:?}: {err}");
        assert!(err.contains("bad.csv"), "{err}");
    }
}

#[test]
fn a_source_column_into_two_types_and_linear_on_a_held_input_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("in.csv"), "time,x\n0,1\n1,2\n").unwrap();
    let fmu = reference_fmu("fmi3", "Feedthrough");
    let write = |extra: &str, connections: &[(&str, &str)]| {
        let mut text = format!(
            "step = 0.1\nstop_time = 1\n[fmus.ft]\npath = {:?}\n[inputs.drive]\npath = \"in.csv\"\n{extra}",
            arg(&fmu)
        );
        for (from, to) in connections {
            text.push_str(&format!(
                "[[connections]]\nfrom = \"{from}\"\nto = \"{to}\"\n"
            ));
        }
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        one_line_error(&cosim_without_fmus(&["run", arg(&path), "--no-mcap"]))
    };
    let err = write(
        "",
        &[
            ("drive.x", "ft.Float64_continuous_input"),
            ("drive.x", "ft.Int8_input"),
        ],
    );
    assert!(
        err.contains("type mismatch: column `x` of `drive` feeds a Float64 already"),
        "{err}"
    );
    let err = write(
        "interpolation = \"linear\"\n",
        &[("drive.x", "ft.Int8_input")],
    );
    assert!(
        err.contains("only Real inputs can be interpolated"),
        "{err}"
    );
    let err = write("", &[("drive.y", "ft.Int8_input")]);
    assert!(err.contains("`drive` has no column `y`"), "{err}");
    let err = write("", &[("drive.x", "ft.Float64_continuous_output")]);
    assert!(err.contains("a connection must go to an input"), "{err}");
    let err = one_line_error(&cosim(&[
        "run",
        "--input-file",
        arg(&dir.path().join("in.csv")),
    ]));
    assert!(err.contains("feeds one FMU run on its own"), "{err}");
}
