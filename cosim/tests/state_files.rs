//! `cosim run --save-state FILE --at T` and `--resume FILE`: resuming is
//! bit-identical, and every kind of bad state file is refused with one line.

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use harness::import::Value;
use harness::state_file::{StateFile, load_for_resume};
use harness::{MemoryRecorder, Scenario, Simulation};

/// A full run of `scenario`, recorded.
fn full_run(scenario: &Scenario) -> MemoryRecorder {
    let mut recorder = MemoryRecorder::new();
    Simulation::new(scenario)
        .unwrap()
        .run(&mut [&mut recorder])
        .unwrap();
    recorder
}

/// A run that saves at point `k`, recorded, and its state file.
fn run_saving_at(scenario: &Scenario, k: u64) -> (MemoryRecorder, StateFile) {
    let mut recorder = MemoryRecorder::new();
    let mut simulation = Simulation::new(scenario).unwrap();
    simulation.save_states_at(k).unwrap();
    simulation.run(&mut [&mut recorder]).unwrap();
    let file = StateFile::from_simulation(&simulation).expect("the run passed the save point");
    (recorder, file)
}

/// Resumes from a state file written to `path`, recorded.
fn resume(path: &Path) -> MemoryRecorder {
    let resume = load_for_resume(path, None).unwrap();
    assert!(resume.notes.is_empty(), "{:?}", resume.notes);
    let mut simulation = resume.simulation;
    let mut recorder = MemoryRecorder::new();
    simulation
        .run_resumed(&mut [&mut recorder], &resume.states)
        .unwrap();
    recorder
}

/// Every value of every row, bit for bit (`-0.0` and `0.0` differ, as do NaNs).
fn assert_bit_identical(expected: &[Vec<Value>], actual: &[Vec<Value>]) {
    assert_eq!(expected.len(), actual.len(), "row count");
    for (k, (e, a)) in expected.iter().zip(actual).enumerate() {
        for (column, (x, y)) in e.iter().zip(a).enumerate() {
            let same = match (x, y) {
                (Value::Real(x), Value::Real(y)) => x.to_bits() == y.to_bits(),
                _ => x == y,
            };
            assert!(same, "row {k}, column {column}: {x:?} vs {y:?}");
        }
    }
}

fn check_resume_is_bit_identical(scenario: &Scenario, k: u64) {
    let full = full_run(scenario);
    let (first, file) = run_saving_at(scenario, k);
    // Saving does not disturb the run.
    assert_bit_identical(&full.rows, &first.rows);
    assert_eq!(file.states.point, k);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.json");
    file.write(&path).unwrap();

    let resumed = resume(&path);
    let k = k as usize;
    assert_eq!(resumed.columns, full.columns);
    assert_eq!(resumed.times_ns, full.times_ns[k..], "points from k on");
    assert_bit_identical(&full.rows[k..], &resumed.rows);
}

#[test]
fn resuming_the_default_run_is_bit_identical() {
    let scenario = default_scenario();
    for k in [0, 1, 250, 499, 500] {
        check_resume_is_bit_identical(&scenario, k);
    }
}

#[test]
fn resuming_other_settings_is_bit_identical() {
    // The linear law, an implicit integrator, a delayed controller: states with more
    // in them than the default run's.
    let mut scenario = default_scenario();
    for o in [
        "plant.theta0=0.3",
        "plant.integrator=3",
        "controller.nonlinear=false",
        "controller.delay_samples=2",
    ] {
        scenario
            .overrides
            .push(harness::scenario::Override::parse(o).unwrap());
    }
    scenario.stop_time = 3.0;
    check_resume_is_bit_identical(&scenario, 77);
}

#[test]
fn the_state_file_records_the_resolved_scenario_and_guids() {
    let mut scenario = default_scenario();
    scenario
        .overrides
        .push(harness::scenario::Override::parse("plant.theta0=0.5").unwrap());
    let (_, file) = run_saving_at(&scenario, 10);
    assert_eq!(file.states.time_ns, 200_000_000);
    assert!(file.scenario.contains("theta0 = 0.5"), "{}", file.scenario);
    let names: Vec<&str> = file
        .states
        .instances
        .iter()
        .map(|i| i.name.as_str())
        .collect();
    assert_eq!(names, ["controller", "plant"]);
    assert_eq!(file.states.instances[1].guid, guid_of(&plant()));
    assert_eq!(file.states.instances[0].guid, guid_of(&controller()));
    // FMU paths are absolute, so the file resumes from any directory.
    let saved = file.scenario(Path::new("state.json")).unwrap();
    assert!(saved.fmus.values().all(|e| e.path.is_absolute()));
}

#[test]
fn cli_save_and_resume_give_the_same_mcap_values() {
    let dir = tempfile::tempdir().unwrap();
    let (full, state, resumed) = (
        dir.path().join("full.mcap"),
        dir.path().join("state/at-5.json"),
        dir.path().join("resumed.mcap"),
    );
    let o = cosim(&[
        "run",
        "--out",
        arg(&full),
        "--save-state",
        arg(&state),
        "--at",
        "5",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        stdout.contains("saved the state at t = 5 s (point 250)"),
        "{stdout}"
    );
    assert!(stdout.contains("(501 points)"), "{stdout}");

    // From another directory: the saved scenario has absolute paths.
    let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", "--resume", arg(&state), "--out", arg(&resumed)])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("(251 points)"), "{text}");
    assert!(
        text.contains("resumed at t = 5 s (point 250): the summary covers the resumed part only"),
        "{text}"
    );
    assert!(
        text.contains("points:        251 (t = 5 s to 10 s)"),
        "{text}"
    );

    let (full, resumed) = (read_mcap(&full), read_mcap(&resumed));
    for topic in ["/plant", "/controller"] {
        let (a, b) = (&full.topics[topic], &resumed.topics[topic]);
        assert_eq!(b.len(), 251, "{topic}");
        for (x, y) in a[250..].iter().zip(b) {
            assert_eq!(x.sequence, y.sequence, "{topic}");
            assert_eq!(x.log_time, y.log_time, "{topic}");
            assert_eq!(x.json, y.json, "{topic} at sequence {}", x.sequence);
        }
    }
    assert_eq!(
        resumed.metadata["cosim"]["resumed_from"],
        "point 250 (t = 5 s)"
    );
}

#[test]
fn a_scenario_given_with_resume_must_match() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("s.json");
    let (_, file) = run_saving_at(&default_scenario(), 50);
    file.write(&state).unwrap();
    let out = dir.path().join("r.mcap");
    // The same scenario, given explicitly: fine.
    let o = cosim(&[
        "run",
        "scenarios/default.toml",
        "--resume",
        arg(&state),
        "--out",
        arg(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (extra, expected) in [
        (
            vec!["--set", "plant.theta0=0.9"],
            "scenario mismatch: `plant.theta0` is 0.9, but the state was saved with 1.0",
        ),
        (
            vec!["--stop-time", "5"],
            "scenario mismatch: `stop_time` is 5 s, but the state was saved with 10 s",
        ),
    ] {
        let mut args = vec!["run", "--resume", arg(&state), "--out", arg(&out)];
        args.extend(extra);
        let err = one_line_error(&cosim(&args));
        assert!(err.contains(expected), "{err}");
        assert!(err.contains("s.json"), "names the file: {err}");
        // The same from a directory without target/fmu: --set applies to the saved
        // scenario, whose FMUs are found where it saved them, so the error is the
        // mismatch and not a missing file.
        let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
            .args(&args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let err = one_line_error(&o);
        assert!(err.contains(expected), "{err}");
    }
}

#[test]
fn save_points_must_be_on_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.mcap");
    let state = dir.path().join("s.json");
    for (at, expected) in [
        ("5.01", "not a communication point"),
        ("10.02", "not within the run"),
        ("later", "not a finite decimal number"),
    ] {
        let err = one_line_error(&cosim(&[
            "run",
            "--out",
            arg(&out),
            "--save-state",
            arg(&state),
            "--at",
            at,
        ]));
        assert!(err.contains(expected), "{at}: {err}");
    }
    assert!(!state.exists());
    // --at needs --save-state and the other way round (usage errors, exit 2).
    let o = cosim(&["run", "--at", "5"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Writes `file` and returns the error of resuming from it.
fn resume_error(dir: &Path, name: &str, file: &StateFile) -> String {
    let path = dir.join(name);
    file.write(&path).unwrap();
    let out = dir.join("out.mcap");
    one_line_error(&cosim(&["run", "--resume", arg(&path), "--out", arg(&out)]))
}

#[test]
fn bad_state_files_are_refused_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let (_, good) = run_saving_at(&default_scenario(), 250);
    let text = good.to_json();
    let out = dir.join("out.mcap");
    let refuse = |name: &str, bytes: &[u8]| -> String {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        one_line_error(&cosim(&["run", "--resume", arg(&path), "--out", arg(&out)]))
    };

    let scenario_toml = std::fs::read(workspace_root().join("scenarios/default.toml")).unwrap();
    let err = refuse("scenario.json", &scenario_toml);
    assert!(err.contains("not a cosim state file"), "{err}");
    let err = refuse("run.mcap", b"\x89MCAP0\r\n binary");
    assert!(err.contains("not a cosim state file"), "{err}");
    let err = refuse(
        "v2.json",
        text.replace("\"version\": 1", "\"version\": 2").as_bytes(),
    );
    assert!(err.contains("format version 2"), "{err}");
    let err = refuse("cut.json", &text.as_bytes()[..text.len() * 2 / 3]);
    assert!(err.contains("truncated"), "{err}");
    let err = refuse(
        "k.json",
        text.replace("\"point\": 250", "\"point\": 251").as_bytes(),
    );
    assert!(err.contains("corrupted: checksum mismatch"), "{err}");
    let err = refuse("empty.json", b"");
    assert!(err.contains("not a cosim state file"), "{err}");
    let err = refuse(
        "missing.json",
        text.replace("\"time_ns\": 5000000000,", "").as_bytes(),
    );
    assert!(err.contains("corrupted: missing field `time_ns`"), "{err}");
    let err = one_line_error(&cosim(&[
        "run",
        "--resume",
        arg(&dir.join("nowhere.json")),
        "--out",
        arg(&out),
    ]));
    assert!(err.contains("nowhere.json"), "{err}");

    // A state saved from another FMU (or another build of it), caught by the GUID
    // before any FMU is called.
    let mut other = good.clone();
    other.states.instances[1].guid = "{00000000-0000-0000-0000-000000000000}".to_string();
    let err = resume_error(dir, "guid.json", &other);
    assert!(
        err.contains("instance `plant` was saved from an FMU with GUID {00000000"),
        "{err}"
    );
    assert!(err.contains(&guid_of(&plant())), "{err}");

    // A point that the saved scenario does not have.
    let mut beyond = good.clone();
    beyond.states.point = 501;
    beyond.states.time_ns = 10_020_000_000;
    let err = resume_error(dir, "beyond.json", &beyond);
    assert!(err.contains("after the scenario's last point 500"), "{err}");
    let mut off_grid = good.clone();
    off_grid.states.time_ns += 1;
    let err = resume_error(dir, "off.json", &off_grid);
    assert!(
        err.contains("point 250 of the scenario is at t = 5 s"),
        "{err}"
    );
    let mut fewer = good.clone();
    fewer.states.instances.pop();
    let err = resume_error(dir, "fewer.json", &fewer);
    assert!(err.contains("holds instances [controller]"), "{err}");
}

#[test]
fn the_fmus_own_refusal_surfaces() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let (_, good) = run_saving_at(&default_scenario(), 250);

    // The right names and GUIDs, but each FMU is handed the other one's bytes.
    let mut swapped = good.clone();
    let (a, b) = swapped.states.instances.split_at_mut(1);
    std::mem::swap(&mut a[0].state, &mut b[0].state);
    let err = resume_error(dir, "swapped.json", &swapped);
    assert!(
        err.contains("controller: fmi2DeSerializeFMUstate returned fmi2Error at t = 5 s"),
        "{err}"
    );
    assert!(err.contains("belongs to InvertedPendulum"), "{err}");

    // Bytes damaged inside the FMU's own format (the file's checksum is recomputed,
    // so only the FMU can tell).
    let mut damaged = good.clone();
    let bytes = &mut damaged.states.instances[1].state;
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    let err = resume_error(dir, "damaged.json", &damaged);
    assert!(
        err.contains("plant: fmi2DeSerializeFMUstate returned fmi2Error"),
        "{err}"
    );
    assert!(err.contains("corrupted"), "{err}");

    let mut cut = good.clone();
    cut.states.instances[1].state.truncate(20);
    let err = resume_error(dir, "cut-state.json", &cut);
    assert!(
        err.contains("plant: fmi2DeSerializeFMUstate returned fmi2Error"),
        "{err}"
    );
}

#[test]
fn fmus_without_state_support_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("NoState.fmu");
    with_model_description(&plant(), &copy, |xml| {
        xml.replace(
            "canGetAndSetFMUstate=\"true\"",
            "canGetAndSetFMUstate=\"false\"",
        )
    });
    // Absolute paths, so that the text also serves as a saved scenario.
    let scenario_text = default_toml(&[
        ("target/fmu/InvertedPendulum.fmu", copy.to_str().unwrap()),
        (
            "target/fmu/NonlinearController.fmu",
            controller().to_str().unwrap(),
        ),
    ]);
    let scenario_path = dir.path().join("no-state.toml");
    std::fs::write(&scenario_path, &scenario_text).unwrap();
    let out = dir.path().join("out.mcap");
    let state = dir.path().join("s.json");
    let err = one_line_error(&cosim(&[
        "run",
        arg(&scenario_path),
        "--out",
        arg(&out),
        "--save-state",
        arg(&state),
        "--at",
        "1",
    ]));
    assert!(
        err.contains("instance `plant` (InvertedPendulum) does not declare canGetAndSetFMUstate, which saving the state needs"),
        "{err}"
    );

    // A state file whose scenario uses that FMU (same GUID: only the XML changed).
    let (_, mut file) = run_saving_at(&default_scenario(), 5);
    file.scenario = Scenario::from_file(&scenario_path).unwrap().to_toml();
    let err = resume_error(dir.path(), "no-state.json", &file);
    assert!(
        err.contains("which resuming from a saved state needs"),
        "{err}"
    );

    // FMI 3.0 spells the capabilities `FMUState`, and the message does too.
    let copy3 = dir.path().join("NoState3.fmu");
    with_model_description(&fmu("fmi3/InvertedPendulum"), &copy3, |xml| {
        xml.replace(
            "canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\"",
            "canGetAndSetFMUState=\"false\"",
        )
    });
    let err = one_line_error(&cosim(&[
        "run",
        arg(&copy3),
        "--no-mcap",
        "--save-state",
        arg(&state),
        "--at",
        "1",
    ]));
    assert!(
        err.contains(
            "does not declare canGetAndSetFMUState or canSerializeFMUState, which saving \
             the state needs"
        ),
        "{err}"
    );
    assert!(!state.exists(), "no state file is written");
}

/// The built-in scenario with `lines` added to the plant's table.
fn with_plant(lines: &str) -> Scenario {
    let path = "path = \"target/fmu/InvertedPendulum.fmu\"";
    scenario(&default_toml(&[(path, &format!("{path}\n{lines}"))]))
}

#[test]
fn resuming_a_scenario_with_a_model_exchange_plant_is_bit_identical() {
    // In a scenario a Model Exchange instance's solver starts afresh at every point, so
    // the resumed run repeats the uninterrupted one exactly.
    let cvode = with_plant("interface = \"model-exchange\"");
    for k in [0, 1, 250, 500] {
        check_resume_is_bit_identical(&cvode, k);
    }
    let euler =
        with_plant("interface = \"model-exchange\"\nsolver = \"euler\"\nsolver_step = 0.005");
    check_resume_is_bit_identical(&euler, 123);
}

/// The rows of a CSV file, as numbers.
fn csv_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect()
}

fn bouncing_ball() -> std::path::PathBuf {
    let path = reference_fmu("fmi2", "BouncingBall");
    assert!(path.is_file(), "{} is missing", path.display());
    path
}

#[test]
fn resuming_one_model_exchange_fmu_agrees_within_the_solver_tolerance() {
    // On its own an FMU's solver runs on through the points; resumed, CVODE starts
    // afresh at the saved point (first order, a small step), so the two runs agree
    // within its tolerance (rtol 1e-5 of values around 1) and not bit for bit. The
    // ball bounces in both at the same points, each recorded before and after.
    let dir = tempfile::tempdir().unwrap();
    let (full, state, resumed) = (
        dir.path().join("full.csv"),
        dir.path().join("at-1.json"),
        dir.path().join("resumed.csv"),
    );
    let ball = bouncing_ball();
    let text = ok(&cosim_without_fmus(&[
        "run",
        arg(&ball),
        "--interface",
        "model-exchange",
        "--csv",
        arg(&full),
        "--no-mcap",
        "--save-state",
        arg(&state),
        "--at",
        "1",
    ]));
    assert!(
        text.contains("saved the state at t = 1 s (point 100)"),
        "{text}"
    );
    let text = ok(&cosim_without_fmus(&[
        "run",
        "--resume",
        arg(&state),
        "--csv",
        arg(&resumed),
        "--no-mcap",
    ]));
    assert!(
        text.contains("`BouncingBall` runs as Model Exchange (CVODE"),
        "the saved scenario keeps the interface: {text}"
    );
    let full = csv_rows(&full);
    let resumed = csv_rows(&resumed);
    let from = full.iter().position(|r| r[0] >= 1.0).unwrap();
    let full = &full[from..];
    assert_eq!(full.len(), resumed.len(), "the same bounces");
    assert!(full.len() > 201, "bounces recorded: {}", full.len());
    for (a, b) in full.iter().zip(&resumed) {
        // time, h, v: an event time moves with the solution, and v jumps there.
        for (j, bound) in [(0, 1e-4), (1, 1e-4), (2, 1e-3)] {
            assert!((a[j] - b[j]).abs() < bound, "column {j}: {a:?} vs {b:?}");
        }
    }
}

#[test]
fn a_model_exchange_fmu_without_state_support_is_refused() {
    // BouncingBall declares state support for both interfaces: a copy without it for
    // Model Exchange is refused there, and still saves as Co-Simulation.
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("BouncingBall.fmu");
    with_model_description(&bouncing_ball(), &copy, |xml| {
        let start = xml.find("<ModelExchange").unwrap();
        let end = start + xml[start..].find('>').unwrap();
        let element = xml[start..end].replace("canGetAndSetFMUstate=\"true\"", "");
        format!("{}{element}{}", &xml[..start], &xml[end..])
    });
    let state = dir.path().join("s.json");
    let args = |interface: &'static str| {
        vec![
            "run".to_string(),
            arg(&copy).to_string(),
            "--interface".to_string(),
            interface.to_string(),
            "--no-mcap".to_string(),
            "--save-state".to_string(),
            arg(&state).to_string(),
            "--at".to_string(),
            "1".to_string(),
        ]
    };
    let run = |interface| {
        let args = args(interface);
        cosim_without_fmus(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let err = one_line_error(&run("model-exchange"));
    assert!(
        err.contains(
            "instance `BouncingBall` (BouncingBall) does not declare canGetAndSetFMUstate, \
             which saving the state needs"
        ),
        "{err}"
    );
    assert!(!state.exists());
    let text = ok(&run("co-simulation"));
    assert!(text.contains("saved the state at t = 1 s"), "{text}");
}
