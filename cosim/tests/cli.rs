//! The `cosim` command line: names, exit codes, one-line errors, finished MCAP files.

mod common;

use std::process::Command;

use common::*;

#[test]
fn run_default_scenario_prints_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sub/run.mcap");
    let csv = dir.path().join("run.csv");
    let o = cosim(&["run", "--out", arg(&out), "--csv", arg(&csv)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("fell:          no"), "{text}");
    assert!(text.contains("settling time: "), "{text}");
    assert!(text.contains("max |z|:"), "{text}");
    assert!(text.contains("max |u|:"), "{text}");
    assert!(text.contains("501 points"), "{text}");
    assert_eq!(read_mcap(&out).topics["/plant"].len(), 501);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 502);
}

#[test]
fn run_with_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("linear.mcap");
    let o = cosim(&[
        "run",
        "--out",
        arg(&out),
        "--set",
        "controller.nonlinear=false",
        "--stop-time",
        "0.5",
    ]);
    // (Left running, the unsaturated linear loop diverges until the plant discards a
    // step, at about 0.8 s.)
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("fell:          yes"), "{}", stdout(&o));
    let mcap = read_mcap(&out);
    assert_eq!(mcap.topics["/plant"].len(), 26);
    assert!(mcap.metadata["cosim"]["scenario"].contains("nonlinear = false"));
}

#[test]
fn run_a_scenario_file_with_paths_relative_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.mcap");
    let o = cosim(&["run", "scenarios/default.toml", "--out", arg(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `cosim run` on the plant alone for 0.1 s (`study` line: `study = "an-choi"` or
/// nothing); returns its standard output.
fn run_plant_alone(study: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("plant-only.toml");
    std::fs::write(
        &scenario,
        format!(
            "step = 0.02\nstop_time = 0.1\n{study}\n[fmus.cart]\npath = {:?}\nstart = {{ theta0 = 0.1 }}\n",
            plant().to_str().unwrap()
        ),
    )
    .unwrap();
    let o = cosim(&[
        "run",
        arg(&scenario),
        "--out",
        arg(&dir.path().join("r.mcap")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    stdout(&o)
}

#[test]
fn the_summary_falls_back_to_an_input_named_u() {
    let text = run_plant_alone("study = \"an-choi\"");
    assert!(text.contains("fell:          no"), "{text}");
    assert!(text.contains("max |u|:       0.0000 V (cart.u)"), "{text}");
}

#[test]
fn a_scenario_of_no_study_gets_the_general_summary_only() {
    let text = run_plant_alone("");
    assert!(
        text.contains("points:        6 (t = 0 s to 0.1 s)"),
        "{text}"
    );
    assert!(
        text.contains("ended:         reached the stop time"),
        "{text}"
    );
    // No connections: every Real output is followed.
    assert!(text.contains("Real outputs (min .. max):"), "{text}");
    assert!(text.contains("cart.theta"), "{text}");
    for line in ["fell:", "settling time:", "max |z|:", "max |u|:"] {
        assert!(!text.contains(line), "{text}");
    }
}

#[test]
fn scenario_errors_are_one_line_with_a_suggestion() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.mcap");
    let o = cosim(&[
        "run",
        "--out",
        arg(&out),
        "--set",
        "controller.nonlinaer=false",
    ]);
    let err = one_line_error(&o);
    assert!(err.contains("did you mean `nonlinear`?"), "{err}");
    assert!(!out.exists(), "nothing is written for an invalid scenario");

    let o = cosim(&["run", "--out", arg(&out), "--set", "nonlinear"]);
    assert!(one_line_error(&o).contains("--set `nonlinear`"));
    let o = cosim(&["run", "--out", arg(&out), "--step", "0"]);
    assert!(one_line_error(&o).contains("step: must be greater than 0"));
    let o = cosim(&["run", "--out", arg(&out), "--step", "-0.02"]);
    assert!(one_line_error(&o).contains("step: must be greater than 0"));
    let o = cosim(&["run", "--out", arg(&out), "--stop-time", "abc"]);
    assert!(one_line_error(&o).contains("--stop-time `abc`"));
    let o = cosim(&["run", "no/such/scenario.toml"]);
    assert!(one_line_error(&o).contains("no/such/scenario.toml"));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "step = [\n").unwrap();
    let o = cosim(&["run", arg(&bad)]);
    assert!(one_line_error(&o).contains("bad.toml: line"));
}

#[test]
fn an_fmu_error_stops_the_run_and_the_mcap_is_finished() {
    // The controller refuses a step other than its 20 ms sample period.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("failed.mcap");
    let o = cosim(&["run", "--out", arg(&out), "--step", "0.01"]);
    let err = one_line_error(&o);
    assert!(
        err.contains("controller: fmi2DoStep returned fmi2Error at t = 0 s: "),
        "{err}"
    );
    let mcap = read_mcap(&out);
    assert_eq!(mcap.topics["/plant"].len(), 1);
    assert_eq!(mcap.topics["/controller"].len(), 1);
    let log = &mcap.topics["/log"];
    assert!(
        log.iter()
            .any(|m| m.json["name"] == "controller" && m.json["level"] == 4),
        "the FMU's own message is in /log: {log:?}"
    );
    assert!(log.iter().any(|m| m.json["name"] == "cosim"));
}

#[test]
fn a_plant_that_ends_the_run_ends_it_normally() {
    // An absurd gain drives the plant's state to overflow: the plant discards the
    // step with fmi2Terminated, which ends the run normally at its last successful
    // time (the start of that step), as in FMPy.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("discard.mcap");
    let o = cosim(&[
        "run",
        "--out",
        arg(&out),
        "--set",
        "controller.gain_scale=1e300",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("ended:         `plant` ended the run at t = 0 s (fmi2Discard with fmi2Terminated): fmi2DoStep: step from t=0 s failed: the state became non-finite"),
        "{text}"
    );
    let mcap = read_mcap(&out);
    assert_eq!(mcap.topics["/plant"].len(), 1);
    // The pendulum lines still follow for the study's scenario.
    assert!(text.contains("max |u|:"), "{text}");
    // The end is in the log too.
    let log = &mcap.topics["/log"];
    assert!(
        log.iter().any(|m| m.json["name"] == "cosim"
            && m.json["message"]
                .as_str()
                .unwrap()
                .contains("run ended: `plant` ended the run")),
        "{log:?}"
    );
}

#[test]
fn an_initialization_error_names_the_instance_and_call() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("init.mcap");
    let o = cosim(&["run", "--out", arg(&out), "--set", "plant.M=-1"]);
    let err = one_line_error(&o);
    assert!(
        err.contains("plant: fmi2ExitInitializationMode returned fmi2Error"),
        "{err}"
    );
    assert!(
        !err.contains("logged no message"),
        "the FMU's own reason: {err}"
    );
    // The MCAP file is finished, with no points and the FMU's message in /log.
    let mcap = read_mcap(&out);
    assert!(!mcap.topics.contains_key("/plant"));
    let log = &mcap.topics["/log"];
    assert!(
        log.iter()
            .any(|m| m.json["name"] == "plant" && m.json["level"] == 4),
        "{log:?}"
    );
    assert_eq!(
        mcap.channels["/plant"].0, "json",
        "the channel exists without messages"
    );
}

#[test]
fn info_lists_variables_and_capabilities() {
    let o = cosim(&["info", arg(&plant())]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in [
        "InvertedPendulum",
        "canHandleVariableCommunicationStepSize",
        "theta0",
        "rad",
        "Step Size",
    ] {
        assert!(text.contains(part), "`{part}` missing from:\n{text}");
    }
    let o = cosim(&["info", "missing.fmu"]);
    one_line_error(&o);
}

#[test]
fn usage_errors_exit_2_with_one_line() {
    let o = cosim(&["run", "--bogus"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    let o = cosim(&["--help"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("run"));
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_the_run_and_finishes_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("interrupted.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", "--out", arg(&out), "--stop-time", "100000"])
        .current_dir(workspace_root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (its partial file exists: the named file
    // appears only when finished), then interrupt it.
    wait_for("the partial MCAP file", || {
        !entries(dir.path(), ".interrupted.mcap.").is_empty()
    });
    assert!(!out.exists(), "the named file appears only when finished");
    std::thread::sleep(std::time::Duration::from_millis(200));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "stderr: {}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let mcap = read_mcap(&out);
    let n = mcap.topics["/plant"].len();
    assert!(n > 1 && n < 5_000_001, "{n} points");
    let last = mcap.topics["/plant"].last().unwrap();
    assert_eq!(last.log_time, (n as u64 - 1) * 20_000_000);
}

#[test]
fn cosim_without_arguments_lists_every_subcommand() {
    let o = cosim_without_fmus(&[]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    for command in [
        "run",
        "linearize",
        "design",
        "sweep",
        "merge",
        "info",
        "bench",
    ] {
        assert!(err.contains(&format!("`cosim {command}`")), "{err}");
    }
}
