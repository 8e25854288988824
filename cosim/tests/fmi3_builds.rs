//! The FMI 3.0 builds of our FMUs through `cosim`: the default scenario with the FMI 3.0
//! pair (`scenarios/default-fmi3.toml`) gives the FMI 2.0 pair's numbers at every point,
//! one scenario may mix the two standards, and `cosim linearize` finds the same A, B, C,
//! D through FMI 3.0 Model Exchange.

mod common;

use common::*;
use std::path::Path;

fn fmi3(name: &str) -> String {
    fmu(&format!("fmi3/{name}")).to_string_lossy().into_owned()
}

/// Runs a scenario file into `dir`, returns (MCAP contents, CSV text, stdout).
fn run(dir: &Path, scenario: &str, name: &str) -> (McapContents, String, String) {
    let mcap = dir.join(format!("{name}.mcap"));
    let csv = dir.join(format!("{name}.csv"));
    let o = cosim(&["run", scenario, "--out", arg(&mcap), "--csv", arg(&csv)]);
    let out = ok(&o);
    (
        read_mcap(&mcap),
        std::fs::read_to_string(&csv).unwrap(),
        out,
    )
}

#[test]
fn the_default_scenario_gives_the_same_numbers_in_both_standards() {
    fmi3("InvertedPendulum");
    fmi3("NonlinearController");
    let dir = tempfile::tempdir().unwrap();
    let (m2, csv2, out2) = run(dir.path(), "scenarios/default.toml", "fmi2");
    let (m3, csv3, out3) = run(dir.path(), "scenarios/default-fmi3.toml", "fmi3");
    // Every value at every point, to the last bit (the CSV writes shortest round-trip
    // decimals), and the same summary.
    assert_eq!(csv2, csv3);
    assert_eq!(csv2.lines().count(), 502, "a header and 501 points");
    let summary = |out: &str| {
        out.lines()
            .filter(|l| !l.starts_with("wrote "))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(summary(&out2), summary(&out3));
    // The MCAP messages carry the same values; only the schemas (the FMI types) and
    // the metadata (tokens, paths) may differ.
    for topic in ["/plant", "/controller"] {
        let (a, b) = (&m2.topics[topic], &m3.topics[topic]);
        assert_eq!(a.len(), 501);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!((x.log_time, &x.json), (y.log_time, &y.json), "{topic}");
        }
        let (_, _, _, schema3) = &m3.channels[topic];
        assert!(schema3.contains("Float64"), "{schema3}");
        let (_, _, _, schema2) = &m2.channels[topic];
        assert!(schema2.contains("Real"), "{schema2}");
    }
}

#[test]
fn one_scenario_mixes_the_standards() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("mixed.toml");
    // The default scenario for 4 s, the plant's FMI 3.0 build under the controller's
    // FMI 2.0 build.
    let mut mixed_scenario = default_scenario();
    mixed_scenario.stop_time = 4.0;
    for (instance, path) in [
        ("plant", fmi3("InvertedPendulum").into()),
        ("controller", controller()),
    ] {
        mixed_scenario.fmus.get_mut(instance).unwrap().path = path;
    }
    std::fs::write(&scenario, mixed_scenario.to_toml()).unwrap();
    let (_, mixed, _) = run(dir.path(), arg(&scenario), "mixed");
    let (_, fmi2, _) = run(dir.path(), "scenarios/default.toml", "fmi2");
    // The mixed run is the first 4 s of the FMI 2.0 run.
    let lines: Vec<&str> = fmi2.lines().take(mixed.lines().count()).collect();
    assert_eq!(mixed.lines().collect::<Vec<_>>(), lines);
    assert_eq!(mixed.lines().count(), 202);
}

#[test]
fn linearize_finds_the_same_matrices_through_fmi3_model_exchange() {
    let plant3 = fmi3("InvertedPendulum");
    for at in [None, Some("coupled=false"), Some("theta=0.3")] {
        let mut args2 = vec!["linearize", "target/fmu/InvertedPendulum.fmu", "--json"];
        let mut args3 = vec!["linearize", plant3.as_str(), "--json"];
        if let Some(at) = at {
            args2.extend(["--at", at]);
            args3.extend(["--at", at]);
        }
        let json = |args: &[&str]| -> serde_json::Value {
            let o = cosim(args);
            serde_json::from_str(&ok(&o)).unwrap()
        };
        let (l2, l3) = (json(&args2), json(&args3));
        for key in [
            "A",
            "B",
            "C",
            "D",
            "eigenvalues",
            "states",
            "inputs",
            "outputs",
            "interface",
        ] {
            assert_eq!(l2[key], l3[key], "{key} at {at:?}");
        }
        assert_eq!(l3["interface"], "ModelExchange");
        assert!(l3["A"].as_array().is_some_and(|a| a.len() == 4));
    }
}

#[test]
fn save_and_resume_work_with_the_fmi3_pair() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("at2s.state");
    let whole = dir.path().join("whole.csv");
    let rest = dir.path().join("rest.csv");
    ok(&cosim(&[
        "run",
        "scenarios/default-fmi3.toml",
        "--save-state",
        arg(&state),
        "--at",
        "2",
        "--csv",
        arg(&whole),
        "--out",
        arg(&dir.path().join("w.mcap")),
    ]));
    ok(&cosim(&[
        "run",
        "--resume",
        arg(&state),
        "--csv",
        arg(&rest),
        "--out",
        arg(&dir.path().join("r.mcap")),
    ]));
    let whole = std::fs::read_to_string(&whole).unwrap();
    let rest = std::fs::read_to_string(&rest).unwrap();
    // The resumed run's rows are the uninterrupted run's rows from t = 2 s on.
    let tail: Vec<&str> = rest.lines().skip(1).collect();
    assert!(!tail.is_empty());
    let whole_rows: Vec<&str> = whole.lines().collect();
    let start = whole_rows
        .iter()
        .position(|l| *l == tail[0])
        .expect("the resumed run starts on a row of the whole run");
    assert_eq!(&whole_rows[start..start + tail.len()], &tail[..]);
    assert!(
        tail[0].starts_with("2,") || tail[0].starts_with("2.0"),
        "{}",
        tail[0]
    );
}
