//! Model Exchange in the master, through what goes wrong: the faults of an FMU that
//! the master integrates (a derivative or event indicator that is not a number, an
//! event iteration that never settles, a next event time in the past, CVODE giving
//! up), each stopping the run at its time with the outputs finished up to there; the
//! FMU asking to end the run, which ends it normally; bad solver options, refused
//! before anything runs; and the plant as Model Exchange under the Co-Simulation
//! controller.
//!
//! The faults come from `tests/fixtures/me_faults`, a one-state C FMU (x' = -x) whose
//! parameter `mode` selects the fault that begins at `t_fault` (0.55 s, between two
//! points of its 0.1 s grid), one model behind both standards' functions, compiled
//! here against the standards' headers: every fault is met through FMI 2.0 and 3.0.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::*;

/// The fixture in one standard.
struct Fixture {
    fmu: PathBuf,
    /// `fmi2` or `fmi3`, for file names.
    standard: &'static str,
    /// The function of the event iteration, for messages.
    update: &'static str,
}

/// The fixture in both standards, packaged into `dir`.
fn me_faults(dir: &Path) -> [Fixture; 2] {
    [
        Fixture {
            fmu: c_fixture_fmu(dir, &ME_FAULTS_FMI2, "MeFaults2.fmu", str::to_string),
            standard: "fmi2",
            update: "fmi2NewDiscreteStates",
        },
        Fixture {
            fmu: c_fixture_fmu(dir, &ME_FAULTS_FMI3, "MeFaults3.fmu", str::to_string),
            standard: "fmi3",
            update: "fmi3UpdateDiscreteStates",
        },
    ]
}

/// What a run left: its output, the times of the CSV rows and the MCAP messages of
/// `topic`.
struct Run {
    output: Output,
    csv_times: Vec<f64>,
    mcap_times: Vec<f64>,
    log: Vec<serde_json::Value>,
}

/// `cosim run TARGET ARGS --csv --out` into `dir`, the files named after `name`; the
/// CSV and MCAP must exist, whether or not the run failed.
fn run(dir: &Path, name: &str, target: &Path, topic: &str, args: &[&str]) -> Run {
    let (csv, mcap) = (
        dir.join(format!("{name}.csv")),
        dir.join(format!("{name}.mcap")),
    );
    let mut all = vec!["run", arg(target), "--csv", arg(&csv), "--out", arg(&mcap)];
    all.extend(args);
    let output = cosim_without_fmus(&all);
    let text = std::fs::read_to_string(&csv)
        .unwrap_or_else(|e| panic!("{name}: no CSV ({e}): {}", stderr(&output)));
    let csv_times = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let contents = read_mcap(&mcap);
    let mcap_times = contents.topics[topic]
        .iter()
        .map(|m| m.log_time as f64 * 1e-9)
        .collect();
    let log = contents
        .topics
        .get("/log")
        .map(|l| l.iter().map(|m| m.json.clone()).collect())
        .unwrap_or_default();
    Run {
        output,
        csv_times,
        mcap_times,
        log,
    }
}

/// The grid times 0, 0.1, ... up to `last`, and `extra` after them.
fn times(last: f64, extra: &[f64]) -> Vec<f64> {
    let n = (last * 10.0).round() as usize;
    (0..=n)
        .map(|k| k as f64 / 10.0)
        .chain(extra.to_vec())
        .collect()
}

fn assert_times(what: &str, actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len(), "{what}: {actual:?}");
    for (a, e) in actual.iter().zip(expected) {
        assert!((a - e).abs() < 1e-9, "{what}: {actual:?} vs {expected:?}");
    }
}

/// A run that failed: exit code 1, one line `error: INSTANCE: CAUSE... at t = T s`, the
/// same as the failure noted in the log and the summary. Returns the line and `T`.
fn failure(run: &Run, instance: &str, cause: &str) -> (String, f64) {
    let err = one_line_error(&run.output);
    let line = err.trim_end().strip_prefix("error: ").unwrap().to_string();
    assert!(line.starts_with(&format!("{instance}: {cause}")), "{line}");
    let (_, at) = line.rsplit_once(" at t = ").expect("the time");
    let t: f64 = at.strip_suffix(" s").unwrap().parse().unwrap();
    assert!(
        stdout(&run.output).contains(&format!("ended:         error: {line}")),
        "{}",
        stdout(&run.output)
    );
    assert!(
        run.log.iter().any(|m| m["name"] == "cosim"
            && m["message"].as_str() == Some(&format!("run stopped: {line}"))),
        "{:?}",
        run.log
    );
    (line, t)
}

/// The outputs of a failed run hold the points before the failure and no other.
fn finished_up_to(run: &Run, expected: &[f64]) {
    assert_times("CSV", &run.csv_times, expected);
    assert_times("MCAP", &run.mcap_times, expected);
}

#[test]
fn a_nan_derivative_stops_the_run_where_it_turns_nan() {
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        // CVODE meets it inside the step from 0.5 s, at its first evaluation from
        // 0.55 s on: the points up to 0.5 s are written.
        let name = format!("{}-cvode", f.standard);
        let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &["--set", "mode=1"]);
        let (_, t) = failure(&r, "MeFaults", "the derivative of `x` is NaN");
        assert!((0.55..0.6).contains(&t), "{name}: {t}");
        finished_up_to(&r, &times(0.5, &[]));
        // Euler evaluates at the start of its steps: at 0.6 s, recorded before the
        // step.
        let name = format!("{}-euler", f.standard);
        let args = ["--set", "mode=1", "--solver", "euler"];
        let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &args);
        let (_, t) = failure(&r, "MeFaults", "the derivative of `x` is NaN");
        assert_eq!(t, 0.6, "{name}");
        finished_up_to(&r, &times(0.6, &[]));
    }
}

#[test]
fn a_nan_or_infinite_event_indicator_stops_the_run() {
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        for (mode, value) in [("mode=2", "NaN"), ("mode=3", "inf")] {
            let name = format!("{}-{mode}", f.standard);
            let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &["--set", mode]);
            let (_, t) = failure(&r, "MeFaults", &format!("event indicator 0 is {value}"));
            assert!((0.55..0.6).contains(&t), "{name}: {t}");
            finished_up_to(&r, &times(0.5, &[]));
        }
        // Euler looks at the indicators at the end of its step, before that point is
        // recorded.
        let name = format!("{}-euler", f.standard);
        let args = ["--set", "mode=2", "--solver", "euler"];
        let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &args);
        let (_, t) = failure(&r, "MeFaults", "event indicator 0 is NaN");
        assert_eq!(t, 0.6, "{name}");
        finished_up_to(&r, &times(0.5, &[]));
    }
}

#[test]
fn an_event_iteration_that_never_settles_stops_after_1000_updates() {
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        for solver in ["cvode", "euler"] {
            let name = format!("{}-{solver}", f.standard);
            let args = ["--set", "mode=4", "--solver", solver];
            let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &args);
            let cause = format!(
                "the event iteration did not settle after 1000 {} calls",
                f.update
            );
            let (line, t) = failure(&r, "MeFaults", &cause);
            assert_eq!(t, 0.55, "{line}");
            // On its own the FMU's step ends at the time event, whose point before
            // the event is recorded; the iteration fails after it.
            finished_up_to(&r, &times(0.5, &[0.55]));
        }
    }
}

#[test]
fn a_next_event_time_in_the_past_is_refused_at_that_event() {
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        // The event at 0.75 s names 0.5 s as the next.
        let args = ["--set", "mode=5", "--set", "t_fault=0.75"];
        let r = run(dir.path(), f.standard, &f.fmu, "/MeFaults", &args);
        let (line, t) = failure(&r, "MeFaults", "its next event time 0.5 s is in the past");
        assert_eq!(t, 0.75, "{line}");
        finished_up_to(&r, &times(0.7, &[0.75]));
    }
}

#[test]
fn cvode_giving_up_stops_the_run_with_its_flag() {
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        // From 0.55 s on x' = 1e6 cos(1e6 t): more than CVODE's 500 steps per call.
        let name = format!("{}-cvode", f.standard);
        let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &["--set", "mode=6"]);
        let (line, t) = failure(&r, "MeFaults", "CVODE failed: CV_TOO_MUCH_WORK");
        assert!(line.contains("mxstep"), "CVODE's own message: {line}");
        assert!((0.55..0.6).contains(&t), "{name}: {t}");
        finished_up_to(&r, &times(0.5, &[]));
        // Euler takes its fixed steps through the same equations to the stop time.
        let name = format!("{}-euler", f.standard);
        let args = ["--set", "mode=6", "--solver", "euler"];
        let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &args);
        assert!(r.output.status.success(), "{}", stderr(&r.output));
        assert_times(&name, &r.csv_times, &times(1.0, &[]));
    }
}

#[test]
fn terminate_simulation_ends_the_run_normally() {
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        for (mode, how, at, expected) in [
            // Asked after the step that reached 0.6 s: that point is the last.
            (
                "mode=7",
                "terminateSimulation in CompletedIntegratorStep",
                "0.6",
                times(0.6, &[]),
            ),
            // Asked by the event iteration of the time event at 0.55 s, after the
            // point before the event was recorded.
            (
                "mode=8",
                "terminateSimulation in the event iteration",
                "0.55",
                times(0.5, &[0.55, 0.55]),
            ),
        ] {
            for solver in ["cvode", "euler"] {
                let name = format!("{}-{mode}-{solver}", f.standard);
                let args = ["--set", mode, "--solver", solver];
                let r = run(dir.path(), &name, &f.fmu, "/MeFaults", &args);
                let text = ok(&r.output);
                let ended =
                    format!("ended:         `MeFaults` ended the run at t = {at} s ({how})");
                assert!(text.contains(&ended), "{name}: {text}");
                assert!(
                    text.contains(&format!("({} points)", expected.len())),
                    "{name}: {text}"
                );
                assert!(stderr(&r.output).is_empty(), "{}", stderr(&r.output));
                assert_times(&name, &r.csv_times, &expected);
                assert_times(&name, &r.mcap_times, &expected);
                assert!(
                    r.log.iter().any(|m| m["name"] == "cosim"
                        && m["message"]
                            .as_str()
                            .unwrap()
                            .starts_with("run ended: `MeFaults` ended the run")),
                    "{name}: {:?}",
                    r.log
                );
            }
        }
    }
}

#[test]
fn in_a_scenario_the_same_faults_stop_the_run_inside_the_step() {
    // In a scenario an event is handled inside the step that meets it: no point is
    // recorded at 0.55 s unless the run ends there.
    let dir = tempfile::tempdir().unwrap();
    for f in me_faults(dir.path()) {
        let scenario = |start: &str, solver: &str| {
            let path = dir.path().join("s.toml");
            std::fs::write(
                &path,
                format!(
                    "step = 0.1\nstop_time = 1.0\n[fmus.m]\npath = {:?}\n\
                     interface = \"model-exchange\"\nsolver = \"{solver}\"\n\
                     start = {{ {start} }}\n",
                    arg(&f.fmu)
                ),
            )
            .unwrap();
            path
        };
        for solver in ["cvode", "euler"] {
            let endless = format!(
                "the event iteration did not settle after 1000 {} calls",
                f.update
            );
            for (k, (start, cause, at, last)) in [
                ("mode = 4", endless.as_str(), Some(0.55), 0.5),
                (
                    "mode = 5, t_fault = 0.75",
                    "its next event time 0.5 s is in the past",
                    Some(0.75),
                    0.7,
                ),
                (
                    "mode = 1",
                    "the derivative of `x` is NaN",
                    None,
                    if solver == "euler" { 0.6 } else { 0.5 },
                ),
            ]
            .into_iter()
            .enumerate()
            {
                let name = format!("{}-fault{k}-{solver}", f.standard);
                let r = run(dir.path(), &name, &scenario(start, solver), "/m", &[]);
                let (line, t) = failure(&r, "m", cause);
                match at {
                    Some(at) => assert_eq!(t, at, "{name}: {line}"),
                    None if solver == "euler" => assert_eq!(t, 0.6, "{name}: {line}"),
                    None => assert!((0.55..0.6).contains(&t), "{name}: {line}"),
                }
                finished_up_to(&r, &times(last, &[]));
            }
            for (mode, how, at, expected) in [
                (7, "CompletedIntegratorStep", "0.6", times(0.6, &[])),
                (8, "the event iteration", "0.55", times(0.5, &[0.55])),
            ] {
                let name = format!("{}-s{mode}-{solver}", f.standard);
                let path = scenario(&format!("mode = {mode}"), solver);
                let r = run(dir.path(), &name, &path, "/m", &[]);
                let text = ok(&r.output);
                let ended = format!(
                    "ended:         `m` ended the run at t = {at} s (terminateSimulation in {how})"
                );
                assert!(text.contains(&ended), "{name}: {text}");
                assert_times(&name, &r.csv_times, &expected);
                assert_times(&name, &r.mcap_times, &expected);
            }
        }
    }
}

/// The refusal of `cosim run ARGS --out DIR/never.mcap --csv DIR/never.csv`: one line,
/// exit code `code`, and nothing written.
fn refused(dir: &Path, args: &[&str], code: i32) -> String {
    let (mcap, csv) = (dir.join("never.mcap"), dir.join("never.csv"));
    let mut all = args.to_vec();
    all.extend(["--out", arg(&mcap), "--csv", arg(&csv)]);
    let o = cosim_without_fmus(&all);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{args:?}: one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        stdout(&o).is_empty(),
        "{args:?}: nothing ran: {}",
        stdout(&o)
    );
    assert!(!mcap.exists() && !csv.exists(), "{args:?}: nothing written");
    err
}

#[test]
fn bad_solver_options_on_the_command_line_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let [f, _] = me_faults(dir.path());
    let fmu = arg(&f.fmu);
    let positive = "must be a finite number greater than zero, not";
    for (option, value, expected) in [
        ("--rtol", "-1", format!("fmus.MeFaults.rtol: {positive} -1")),
        ("--rtol", "0", format!("fmus.MeFaults.rtol: {positive} 0")),
        (
            "--atol",
            "-1e-9",
            format!("fmus.MeFaults.atol: {positive} -0.000000001"),
        ),
        (
            "--solver-step",
            "0",
            format!("fmus.MeFaults.solver_step: {positive} 0"),
        ),
        (
            "--solver-step",
            "-0.01",
            format!("fmus.MeFaults.solver_step: {positive} -0.01"),
        ),
        (
            "--max-step",
            "inf",
            format!("fmus.MeFaults.max_step: {positive} inf"),
        ),
        (
            "--max-step",
            "NaN",
            format!("fmus.MeFaults.max_step: {positive} NaN"),
        ),
        (
            "--rtol",
            "tight",
            "--rtol `tight`: not a number".to_string(),
        ),
    ] {
        let err = refused(dir.path(), &["run", fmu, option, value], 1);
        assert!(err.contains(&expected), "{option} {value}: {err}");
    }
    // Names outside the lists are usage errors (exit code 2) that list the names.
    let err = refused(dir.path(), &["run", fmu, "--solver", "rk4"], 2);
    assert!(
        err.contains("invalid value 'rk4' for '--solver <NAME>'")
            && err.contains("[possible values: euler, cvode]"),
        "{err}"
    );
    let err = refused(dir.path(), &["run", fmu, "--interface", "me"], 2);
    assert!(
        err.contains("[possible values: co-simulation, model-exchange]"),
        "{err}"
    );
}

#[test]
fn an_interface_the_fmu_lacks_or_solver_options_for_co_simulation_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let [f, _] = me_faults(dir.path());
    // The controller is Co-Simulation only.
    let controller = controller();
    let err = refused(
        dir.path(),
        &["run", arg(&controller), "--interface", "model-exchange"],
        1,
    );
    assert!(
        err.contains(
            "fmus.NonlinearController.interface: NonlinearController does not support Model \
             Exchange (no <ModelExchange> element)"
        ),
        "{err}"
    );
    // And the fixture Model Exchange only.
    let err = refused(
        dir.path(),
        &["run", arg(&f.fmu), "--interface", "co-simulation"],
        1,
    );
    assert!(
        err.contains("MeFaults does not support Co-Simulation (no <CoSimulation> element)"),
        "{err}"
    );
    // A solver option for an FMU that runs as Co-Simulation: the plant has both
    // interfaces and runs as Co-Simulation unless told otherwise.
    for (option, value, key) in [
        ("--rtol", "1e-6", "rtol"),
        ("--solver", "euler", "solver"),
        ("--max-step", "0.01", "max_step"),
    ] {
        let err = refused(dir.path(), &["run", arg(&plant()), option, value], 1);
        assert!(
            err.contains(&format!(
                "fmus.InvertedPendulum.{key}: `{key}` is a Model Exchange setting, and \
                 `InvertedPendulum` runs as Co-Simulation (set interface = \
                 \"model-exchange\" to integrate it)"
            )),
            "{option}: {err}"
        );
        let err = refused(
            dir.path(),
            &[
                "run",
                arg(&plant()),
                "--interface",
                "co-simulation",
                option,
                value,
            ],
            1,
        );
        assert!(
            err.contains("is a Model Exchange setting"),
            "{option}: {err}"
        );
    }
}

/// The default scenario's text with absolute paths and `plant` and `controller` lines
/// added to their tables.
fn pendulum_scenario(plant: &str, controller: &str) -> String {
    let plant_path = "path = \"target/fmu/InvertedPendulum.fmu\"";
    let controller_path = "path = \"target/fmu/NonlinearController.fmu\"";
    default_toml(&[
        (
            plant_path,
            &format!("path = {:?}\n{plant}", arg(&common::plant())),
        ),
        (
            controller_path,
            &format!("path = {:?}\n{controller}", arg(&common::controller())),
        ),
    ])
}

#[test]
fn bad_solver_keys_in_a_scenario_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let me = "interface = \"model-exchange\"\n";
    let positive = "must be a finite number greater than zero, not";
    for (plant, controller, expected) in [
        (
            format!("{me}rtol = -1e-6"),
            "",
            format!("scenario: fmus.plant.rtol: {positive} -0.000001"),
        ),
        (
            format!("{me}rtol = 0"),
            "",
            format!("fmus.plant.rtol: {positive} 0"),
        ),
        (
            format!("{me}solver = \"euler\"\nsolver_step = 0"),
            "",
            format!("fmus.plant.solver_step: {positive} 0"),
        ),
        (
            format!("{me}solver_step = -0.02"),
            "",
            format!("fmus.plant.solver_step: {positive} -0.02"),
        ),
        (
            format!("{me}max_step = inf"),
            "",
            format!("fmus.plant.max_step: {positive} inf"),
        ),
        (
            format!("{me}max_step = nan"),
            "",
            format!("fmus.plant.max_step: {positive} NaN"),
        ),
        (
            format!("{me}solver = \"rk4\""),
            "",
            // The line is counted in the written file below.
            "bad.toml: line {line}, column 10: unknown variant `rk4`, expected `euler` or \
             `cvode`"
                .to_string(),
        ),
        (
            "interface = \"model exchange\"".to_string(),
            "",
            "unknown variant `model exchange`, expected `co-simulation` or `model-exchange`"
                .to_string(),
        ),
        // A Model Exchange key on an instance that runs as Co-Simulation.
        (
            "rtol = 1e-6".to_string(),
            "",
            "fmus.plant.rtol: `rtol` is a Model Exchange setting, and `plant` runs as \
             Co-Simulation (set interface = \"model-exchange\" to integrate it)"
                .to_string(),
        ),
        (
            "interface = \"co-simulation\"\nsolver = \"cvode\"".to_string(),
            "",
            "fmus.plant.solver: `solver` is a Model Exchange setting".to_string(),
        ),
        (
            String::new(),
            me,
            "fmus.controller.interface: NonlinearController does not support Model Exchange \
             (no <ModelExchange> element)"
                .to_string(),
        ),
    ] {
        let text = pendulum_scenario(&plant, controller);
        let line = text
            .lines()
            .position(|l| l.contains("rk4"))
            .map_or(0, |i| i + 1);
        let expected = expected.replace("{line}", &line.to_string());
        std::fs::write(&path, text).unwrap();
        let err = refused(dir.path(), &["run", arg(&path)], 1);
        assert!(err.contains(&expected), "{plant} / {controller}: {err}");
    }
}

#[test]
fn model_exchange_options_with_a_scenario_are_refused_and_point_at_its_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, pendulum_scenario("", "")).unwrap();
    for (option, value) in [
        ("--solver", "euler"),
        ("--interface", "model-exchange"),
        ("--rtol", "1e-6"),
        ("--atol", "1e-9"),
        ("--solver-step", "0.001"),
        ("--max-step", "0.01"),
    ] {
        // A scenario file, and the built-in scenario.
        for target in [vec!["run", arg(&path)], vec!["run"]] {
            let mut args = target.clone();
            args.extend([option, value]);
            let err = refused(dir.path(), &args, 1);
            assert!(
                err.contains(&format!(
                    "{option} `{value}`: sets how one FMU run on its own is run (`cosim run \
                     MODEL.fmu`); in a scenario, set interface, solver, solver_step, rtol, \
                     atol and max_step in the instance's [fmus.<name>] table"
                )),
                "{args:?}: {err}"
            );
        }
    }
}

/// One column of a CSV file, as numbers.
fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let j = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    lines
        .map(|l| l.split(',').nth(j).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn the_plant_as_model_exchange_runs_under_the_co_simulation_controller() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("mixed.toml");
    let run_with = |name: &str, plant: &str| {
        std::fs::write(&scenario, pendulum_scenario(plant, "")).unwrap();
        let (csv, mcap) = (
            dir.path().join(format!("{name}.csv")),
            dir.path().join(format!("{name}.mcap")),
        );
        let o = cosim(&[
            "run",
            arg(&scenario),
            "--csv",
            arg(&csv),
            "--out",
            arg(&mcap),
        ]);
        (ok(&o), csv, read_mcap(&mcap))
    };
    // The reference: the plant steps itself.
    let (text, reference, _) = run_with("cs", "");
    assert!(!text.contains("runs as"), "{text}");
    assert!(!text.contains("solver:"), "{text}");
    let (theta, z) = (
        csv_column(&reference, "plant.theta"),
        csv_column(&reference, "plant.z"),
    );
    let me = "interface = \"model-exchange\"\n";
    let mut euler_errors = Vec::new();
    for (plant, note, steps, bound) in [
        (
            me.to_string(),
            "CVODE, rtol 1e-5, atol rtol × nominal, max step 0.02 s",
            500..5000,
            1e-3,
        ),
        (
            format!("{me}rtol = 1e-8\natol = 1e-10"),
            "CVODE, rtol 1e-8, atol 1e-10, max step 0.02 s",
            500..20000,
            1e-5,
        ),
        (
            format!("{me}solver = \"euler\""),
            "Euler, step 0.02 s",
            500..501,
            0.5,
        ),
        (
            format!("{me}solver = \"euler\"\nsolver_step = 0.001"),
            "Euler, step 0.001 s",
            10000..10001,
            0.05,
        ),
    ] {
        let (text, csv, mcap) = run_with("me", &plant);
        assert!(
            text.contains("points:        501 (t = 0 s to 10 s)"),
            "{text}"
        );
        assert!(
            text.contains("ended:         reached the stop time"),
            "{text}"
        );
        assert!(
            text.contains(&format!(
                "note:          `plant` runs as Model Exchange ({note})"
            )),
            "{plant}: {text}"
        );
        // The controller runs as Co-Simulation, the only interface it has.
        assert!(!text.contains("`controller` runs as"), "{text}");
        let solver = text
            .lines()
            .find_map(|l| l.strip_prefix("solver:        `plant`: "))
            .unwrap_or_else(|| panic!("{text}"));
        let n: u64 = solver.split(' ').next().unwrap().parse().unwrap();
        assert!(steps.contains(&n), "{plant}: {solver}");
        // Every point is recorded, for both instances.
        for topic in ["/plant", "/controller"] {
            let times: Vec<u64> = mcap.topics[topic].iter().map(|m| m.log_time).collect();
            let grid: Vec<u64> = (0..=500).map(|k| k * 20_000_000).collect();
            assert_eq!(times, grid, "{plant}: {topic}");
        }
        // And follows the plant's own integration within what the solver promises.
        let error = |column: &[f64], name: &str| {
            let mine = csv_column(&csv, name);
            assert_eq!(mine.len(), 501);
            mine.iter()
                .zip(column)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (e_theta, e_z) = (error(&theta, "plant.theta"), error(&z, "plant.z"));
        assert!(e_theta < bound && e_z < bound, "{plant}: {e_theta}, {e_z}");
        if plant.contains("euler") {
            euler_errors.push(e_theta);
        }
    }
    // Euler converges: a step 20 times smaller is well over 5 times closer.
    assert!(euler_errors[1] * 5.0 < euler_errors[0], "{euler_errors:?}");
}
