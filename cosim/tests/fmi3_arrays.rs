//! FMI 3.0 arrays through a real binary: `tests/fixtures/array_gain` is a small C FMU
//! (y = k u with u, y of the structural size n, and a fixed Int32[2] output), compiled
//! here against the standard's `fmi3Functions.h` and packaged into a temporary `.fmu`.
//! Start values, `--set`, a structural parameter fixing the size, array connections,
//! the shape check, and the CSV and MCAP forms are all exercised through the master's
//! real get/set calls.

mod common;

use common::*;
use std::path::{Path, PathBuf};

/// Builds and packages the fixture into `dir`, returns the `.fmu` path.
fn array_gain(dir: &Path) -> PathBuf {
    array_gain_fmu(dir, str::to_string)
}

/// Writes a scenario, runs it with `--csv` and `--out` (plus `extra`), returns the
/// CSV rows (header first) and the MCAP.
fn run(dir: &Path, scenario: &str, extra: &[&str]) -> (Vec<Vec<String>>, McapContents) {
    let path = dir.join("s.toml");
    std::fs::write(&path, scenario).unwrap();
    let (csv, mcap) = (dir.join("s.csv"), dir.join("s.mcap"));
    let mut args = vec!["run", arg(&path), "--csv", arg(&csv), "--out", arg(&mcap)];
    args.extend(extra);
    ok(&cosim_without_fmus(&args));
    let rows = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (rows, read_mcap(&mcap))
}

fn column<'a>(rows: &'a [Vec<String>], name: &str) -> Vec<&'a str> {
    let j = rows[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", rows[0]));
    rows[1..].iter().map(|r| r[j].as_str()).collect()
}

#[test]
fn array_start_values_outputs_and_logs() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = array_gain(dir.path());
    let scenario = format!(
        "step = 0.5\nstop_time = 1.0\n[fmus.ag]\npath = \"{}\"\nstart = {{ u = [1.0, 2.0, 3.0] }}\n",
        fmu.display()
    );
    let (rows, mcap) = run(dir.path(), &scenario, &[]);
    assert_eq!(column(&rows, "ag.u"), ["1.0 2.0 3.0"; 3]);
    assert_eq!(column(&rows, "ag.y"), ["2.0 4.0 6.0"; 3]);
    assert_eq!(column(&rows, "ag.pair"), ["3 0", "3 1", "3 2"]);
    let messages = &mcap.topics["/ag"];
    assert_eq!(messages.len(), 3);
    assert_eq!(messages[2].json["y"], serde_json::json!([2.0, 4.0, 6.0]));
    assert_eq!(messages[2].json["pair"], serde_json::json!([3, 2]));
    let (_, _, _, schema) = &mcap.channels["/ag"];
    let schema: serde_json::Value = serde_json::from_str(schema).unwrap();
    assert_eq!(schema["properties"]["y"]["type"], "array", "{schema}");

    // --set replaces the array, elements separated by spaces.
    let (rows, _) = run(
        dir.path(),
        &scenario,
        &["--set", "ag.u=5 6 7", "--set", "ag.k=0.5"],
    );
    assert_eq!(column(&rows, "ag.y"), ["2.5 3.0 3.5"; 3]);
}

#[test]
fn a_structural_parameter_sizes_the_arrays() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = array_gain(dir.path());
    let scenario = format!(
        "step = 0.5\nstop_time = 0.5\n[fmus.ag]\npath = \"{}\"\nstart = {{ n = 4, u = [1.0, 2.0, 3.0, 4.0] }}\n",
        fmu.display()
    );
    let (rows, _) = run(dir.path(), &scenario, &[]);
    assert_eq!(column(&rows, "ag.y"), ["2.0 4.0 6.0 8.0"; 2]);
    assert_eq!(column(&rows, "ag.pair"), ["4 0", "4 1"]);
    // An array start of the wrong size is refused before anything runs.
    let wrong = scenario.replace("u = [1.0, 2.0, 3.0, 4.0]", "u = [1.0, 2.0]");
    let path = dir.path().join("wrong.toml");
    std::fs::write(&path, wrong).unwrap();
    let o = cosim_without_fmus(&["run", arg(&path), "--out", arg(&dir.path().join("w.mcap"))]);
    assert!(!o.status.success());
    let e = one_line_error(&o);
    assert!(e.contains('u') && e.contains('4') && e.contains('2'), "{e}");
}

#[test]
fn arrays_connect_when_their_shapes_agree() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = array_gain(dir.path());
    let scenario = |n_b: u32| {
        format!(
            "step = 0.5\nstop_time = 1.0\n\
             [fmus.a]\npath = \"{p}\"\nstart = {{ u = [1.0, 2.0, 3.0] }}\n\
             [fmus.b]\npath = \"{p}\"\nstart = {{ n = {n_b} }}\n\
             [[connections]]\nfrom = \"a.y\"\nto = \"b.u\"\n",
            p = fmu.display()
        )
    };
    let (rows, _) = run(dir.path(), &scenario(3), &[]);
    assert_eq!(column(&rows, "b.u"), ["2.0 4.0 6.0"; 3]);
    assert_eq!(column(&rows, "b.y"), ["4.0 8.0 12.0"; 3]);
    let path = dir.path().join("mismatch.toml");
    std::fs::write(&path, scenario(4)).unwrap();
    let o = cosim_without_fmus(&["run", arg(&path), "--out", arg(&dir.path().join("m.mcap"))]);
    assert!(!o.status.success());
    let e = one_line_error(&o);
    assert!(e.contains("shape mismatch"), "{e}");
}
