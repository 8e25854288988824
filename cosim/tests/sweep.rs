//! `cosim sweep` and `cosim merge`, and `Simulation::reset` under them: the
//! criterion on both sides of the rig boundary, shards that merge into the whole run,
//! and one-line errors. Grids are kept small: debug builds run a 10 s loop in ~10 ms.

mod common;

use std::path::Path;

use an_choi::sweep::{self, BoundarySettings, Criterion, Engine, Job, Law, Settings, Verdict};
use common::*;
use harness::import::Value;
use harness::observer::EndReason;
use harness::scenario::Override;
use harness::{MemoryRecorder, Simulation};

fn rig_engine(criterion: Criterion, early_stop: bool) -> Engine {
    let mut settings = Settings::new(default_scenario());
    settings.criterion = criterion;
    settings.early_stop = early_stop;
    let rig = sweep::select_configurations(&["rig".into()]).unwrap();
    Engine::new(settings, rig, Some(2)).unwrap()
}

fn job(law: Law, theta0: f64) -> Job {
    Job {
        configuration: 0,
        law,
        theta0,
        theta_dot0: 0.0,
    }
}

/// The criterion computed by hand from a recorded run, independently of the
/// observer: (whether it succeeds, max |theta| in the last 2 s, max |z| in it).
fn by_hand(theta0: f64, law: Law) -> (bool, f64, f64) {
    let mut scenario = default_scenario();
    for set in [
        format!("plant.theta0={theta0}"),
        format!("controller.nonlinear={}", law.is_nonlinear()),
    ] {
        scenario.overrides.push(Override::parse(&set).unwrap());
    }
    let mut recorder = MemoryRecorder::new();
    let end = Simulation::new(&scenario)
        .unwrap()
        .run(&mut [&mut recorder]);
    let theta = recorder.reals("plant.theta").unwrap();
    let z = recorder.reals("plant.z").unwrap();
    let window: Vec<usize> = (0..recorder.times_ns.len())
        .filter(|&k| recorder.times_ns[k] >= 8_000_000_000)
        .collect();
    let max = |v: &[f64]| window.iter().map(|&k| v[k].abs()).fold(0.0, f64::max);
    let upright = theta.iter().all(|t| t.abs() < std::f64::consts::FRAC_PI_2);
    let complete = end.is_ok() && recorder.times_ns.last() == Some(&10_000_000_000);
    let (max_theta, max_z) = (max(&theta), max(&z));
    (
        complete && upright && max_theta < 0.05 && max_z < 0.2,
        max_theta,
        max_z,
    )
}

#[test]
fn criterion_on_both_sides_of_the_rig_boundary() {
    let engine = rig_engine(Criterion::ISSUE, true);
    // A coarse scan keeps the test short; the full one (0.01 rad) gives the same here.
    let settings = BoundarySettings {
        scan_step: 0.1,
        ..Default::default()
    };
    let units = engine.units(&Law::BOTH);
    let found = sweep::boundaries(&engine, &units, &settings, &()).unwrap();
    // The boundaries measured with `cosim sweep` (scan step 0.01 rad).
    for (b, expected) in found.iter().zip([0.7937, 1.1231]) {
        assert!(
            (b.boundary - expected).abs() < 0.002,
            "{} {}: {}",
            b.configuration,
            b.law,
            b.boundary
        );
        assert!(b.first_failure - b.boundary <= 0.001 + 1e-12);
        assert!(b.first_failure > b.boundary);
        assert_eq!(b.failure.verdict, Verdict::Fell);
    }

    // Just inside and just outside, with and without early stopping, and by hand.
    let full = rig_engine(Criterion::ISSUE, false);
    for b in &found {
        let jobs = [job(b.law, b.boundary), job(b.law, b.first_failure)];
        let early = engine.run(&jobs, &()).unwrap();
        let late = full.run(&jobs, &()).unwrap();
        assert_eq!(early[0].verdict, Verdict::Success, "{}", b.law);
        assert_eq!(early[0].time, 10.0);
        assert_eq!(early[1].verdict, Verdict::Fell, "{}", b.law);
        assert_eq!(early, late, "{}", b.law);
        let (inside, max_theta, max_z) = by_hand(b.boundary, b.law);
        assert!(inside, "{}: {max_theta} {max_z}", b.law);
        let (outside, ..) = by_hand(b.first_failure, b.law);
        assert!(!outside, "{}", b.law);
    }
}

#[test]
fn a_run_an_fmu_stops_is_a_failure() {
    // With no limit on theta, the unsaturated linear loop from 1.3 rad diverges until
    // the plant discards a step.
    let criterion = Criterion {
        theta_limit: f64::INFINITY,
        ..Criterion::ISSUE
    };
    let engine = rig_engine(criterion, true);
    let outcome = &engine.run(&[job(Law::Linear, 1.3)], &()).unwrap()[0];
    assert_eq!(outcome.verdict, Verdict::Stopped, "{outcome:?}");
    assert!(outcome.time < 2.0, "{outcome:?}");
    let message = outcome.message.as_deref().unwrap();
    assert!(message.contains("fmi2Discard"), "{message}");
    // And the next run on the same (reset) instances is unaffected.
    let next = &engine.run(&[job(Law::Nonlinear, 0.5)], &()).unwrap()[0];
    assert_eq!(next.verdict, Verdict::Success);
}

#[test]
fn reset_reruns_equal_fresh_runs() {
    let scenario = default_scenario();
    let mut reused = Simulation::new(&scenario).unwrap();
    // A run the plant ends first (the linear loop from 1.3 rad diverges until the
    // plant discards the step from 0.78 s, with fmi2Terminated).
    reused
        .reset(&[
            ("plant.theta0", Value::Real(1.3)),
            ("controller.nonlinear", Value::Boolean(false)),
        ])
        .unwrap();
    let end = reused.run(&mut []).unwrap();
    match &end.reason {
        EndReason::EndedByFmu {
            instance, message, ..
        } => {
            assert_eq!(instance, "plant");
            assert!(message.contains("non-finite"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    for (theta0, nonlinear) in [(0.7, true), (0.3, false), (0.7, true)] {
        reused
            .reset(&[
                ("plant.theta0", Value::Real(theta0)),
                ("controller.nonlinear", Value::Boolean(nonlinear)),
            ])
            .unwrap();
        let mut again = MemoryRecorder::new();
        let end = reused.run(&mut [&mut again]).unwrap();
        assert_eq!(end.reason, EndReason::Completed);

        let mut fresh_scenario = scenario.clone();
        for set in [
            format!("plant.theta0={theta0}"),
            format!("controller.nonlinear={nonlinear}"),
        ] {
            fresh_scenario
                .overrides
                .push(Override::parse(&set).unwrap());
        }
        let mut fresh = MemoryRecorder::new();
        Simulation::new(&fresh_scenario)
            .unwrap()
            .run(&mut [&mut fresh])
            .unwrap();
        assert_eq!(again.rows, fresh.rows, "theta0 {theta0}");
        let metadata = &again.setup.as_ref().unwrap().metadata;
        assert!(
            metadata["scenario"].contains(&format!("theta0 = {theta0}")),
            "{}",
            metadata["scenario"]
        );
        assert_eq!(
            metadata["scenario"],
            fresh.setup.as_ref().unwrap().metadata["scenario"]
        );
    }
    // Bad start values change nothing and say what is wrong.
    for (name, value, needle) in [
        (
            "plant.nope",
            Value::Real(1.0),
            "cannot be given a start value",
        ),
        (
            "plant.theta",
            Value::Real(1.0),
            "cannot be given a start value",
        ),
        ("cart.theta0", Value::Real(1.0), "no instance `cart`"),
        ("plant.theta0", Value::Boolean(true), "is a Real"),
        ("theta0", Value::Real(1.0), "expected INSTANCE.VARIABLE"),
    ] {
        let err = reused.reset(&[(name, value)]).unwrap_err().to_string();
        assert!(err.contains(needle), "{name}: {err}");
    }
    // Nothing was reset either: the ended run stays ended until a reset.
    assert!(reused.run(&mut []).is_err());
    reused.reset(&[]).unwrap();
    let mut after = MemoryRecorder::new();
    reused.run(&mut [&mut after]).unwrap();
    assert!(after.setup.unwrap().metadata["scenario"].contains("theta0 = 0.7"));
    assert_eq!(after.rows.len(), 501);
}

#[test]
fn criterion_observer_reads_the_true_state_with_encoders() {
    let mut settings = Settings::new(default_scenario());
    settings.set = vec!["plant.theta_resolution=0.05".to_string()];
    let configs = sweep::select_configurations(&["rig".into(), "rig-encoders".into()]).unwrap();
    let engine = Engine::new(settings, configs, Some(1)).unwrap();
    let jobs: Vec<Job> = (0..2)
        .map(|configuration| Job {
            configuration,
            ..job(Law::Nonlinear, 0.5)
        })
        .collect();
    let outcomes = engine.run(&jobs, &()).unwrap();
    // Quantized to 0.05 rad the controller cannot hold theta within 0.05 rad; with the
    // true angle it can: the encoders are connected, and the criterion reads theta.
    assert_eq!(outcomes[0].verdict, Verdict::Success);
    assert_ne!(outcomes[1].verdict, Verdict::Success, "{:?}", outcomes[1]);
}

#[test]
fn shards_merge_into_the_whole_grid() {
    let dir = tempfile::tempdir().unwrap();
    let grid = [
        "sweep",
        "--grid",
        "--theta0",
        "0.2:1.4:3",
        "--theta-dot0",
        "-2:2:3",
        "--config",
        "rig",
        "--config",
        "rig-delay",
    ];
    let whole_json = dir.path().join("whole.json");
    let whole_csv = dir.path().join("whole.csv");
    let text = ok(&cosim(
        &[&grid[..], &["--out", arg(&whole_json), "--threads", "2"]].concat(),
    ));
    assert!(text.contains("36 runs in "), "{text}");
    assert!(text.contains("runs/s"), "{text}");
    ok(&cosim(
        &[&grid[..], &["--out", arg(&whole_csv), "--threads", "1"]].concat(),
    ));
    let mut parts = Vec::new();
    for (i, threads) in [(0, "1"), (1, "2")] {
        let part = dir.path().join(format!("part{i}.json"));
        let shard = format!("{i}/2");
        let text = ok(&cosim(
            &[
                &grid[..],
                &["--shard", &shard, "--out", arg(&part), "--threads", threads],
            ]
            .concat(),
        ));
        assert!(text.contains("18 runs in "), "{text}");
        parts.push(part);
    }
    let merged_json = dir.path().join("merged.json");
    let merged_csv = dir.path().join("merged.csv");
    // In any order.
    ok(&cosim(&[
        "merge",
        arg(&parts[1]),
        arg(&parts[0]),
        "--out",
        arg(&merged_json),
    ]));
    ok(&cosim(&[
        "merge",
        arg(&parts[0]),
        arg(&parts[1]),
        "--out",
        arg(&merged_csv),
    ]));
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    assert_eq!(read(&merged_json), read(&whole_json));
    assert_eq!(read(&merged_csv), read(&whole_csv));
    let csv = read(&whole_csv);
    assert_eq!(csv.lines().count(), 1 + 36);
    assert!(
        csv.starts_with(
            "configuration,law,i,j,theta0_rad,theta_dot0_rad_s,success,verdict,time_s\n\
             rig,linear,0,0,0.2,-2,1,success,10\n"
        ),
        "{csv}"
    );

    // The grid as maps, from the library.
    let file = sweep::SweepFile::read(&whole_json).unwrap();
    let maps = file.maps();
    assert_eq!(maps.len(), 4);
    assert_eq!(
        (maps[1].configuration.as_str(), maps[1].law),
        ("rig", Law::Nonlinear)
    );
    assert_eq!(maps[0].theta0, [0.2, 0.8, 1.4]);
    assert!(maps[0].outcome(0, 1).success());
    assert!(!maps[0].outcome(2, 1).success());

    // Errors: a missing part, a part twice, a part of another sweep, a whole sweep
    // among parts, not a sweep file.
    let merge = |files: &[&Path]| {
        let mut args = vec!["merge"];
        args.extend(files.iter().map(|p| arg(p)));
        args.extend(["--out", arg(&merged_json)]);
        one_line_error(&cosim(&args))
    };
    let err = merge(&[&parts[1]]);
    assert!(err.contains("missing part(s) 0/2"), "{err}");
    let err = merge(&[&parts[0], &parts[1], &parts[1]]);
    assert!(err.contains("part1.json: part 1/2 is given twice"), "{err}");
    let other = dir.path().join("other.json");
    let text = read(&parts[1]).replacen("\"count\": 3", "\"count\": 4", 1);
    std::fs::write(&other, text).unwrap();
    let err = merge(&[&parts[0], &other]);
    assert!(
        err.contains("other.json: its sweep (mode or its settings) differs from that of"),
        "{err}"
    );
    let err = merge(&[&parts[0], &whole_json]);
    assert!(err.contains("whole.json: it is part 0 of 1 parts"), "{err}");
    let err = merge(&[&whole_csv]);
    assert!(err.contains("whole.csv: not a sweep file"), "{err}");
    let truncated = dir.path().join("truncated.json");
    let mut file = sweep::SweepFile::read(&parts[0]).unwrap();
    if let sweep::Results::Grid(cells) = &mut file.results {
        cells.pop();
    }
    file.write(&truncated).unwrap();
    let err = merge(&[&truncated, &parts[1]]);
    assert!(err.contains("part 0/2 should have 18 results"), "{err}");
}

#[test]
fn shards_merge_into_the_whole_boundary_search() {
    let dir = tempfile::tempdir().unwrap();
    let search = [
        "sweep",
        "--scan-step",
        "0.25",
        "--law",
        "nonlinear",
        "--config",
        "rig",
        "--config",
        "rig-decoupled",
    ];
    let whole = dir.path().join("whole.json");
    let text = ok(&cosim(&[&search[..], &["--out", arg(&whole)]].concat()));
    assert!(text.contains("rig              nonlinear"), "{text}");
    assert!(text.contains("rig-decoupled    nonlinear"), "{text}");
    let parts: Vec<_> = (0..2)
        .map(|i| dir.path().join(format!("p{i}.json")))
        .collect();
    for (i, part) in parts.iter().enumerate() {
        let shard = format!("{i}/2");
        let text = ok(&cosim(
            &[&search[..], &["--shard", &shard, "--out", arg(part)]].concat(),
        ));
        assert_eq!(text.matches(" nonlinear ").count(), 1, "{text}");
    }
    let merged = dir.path().join("merged.json");
    ok(&cosim(&[
        "merge",
        arg(&parts[1]),
        arg(&parts[0]),
        "--out",
        arg(&merged),
    ]));
    assert_eq!(
        std::fs::read_to_string(&merged).unwrap(),
        std::fs::read_to_string(&whole).unwrap()
    );
}

#[test]
fn bad_sweep_input_is_a_one_line_error() {
    for (args, needle) in [
        (
            &["sweep", "--shard", "2/2"][..],
            "--shard `2/2`: expected 0 <= I < N",
        ),
        (&["sweep", "--shard", "1"][..], "--shard `1`: expected I/N"),
        (
            &["sweep", "--shard", "a/2"][..],
            "`a` is not a whole number",
        ),
        (
            &["sweep", "--shard", "0/2", "--out", "x.csv"][..],
            "a shard is written as JSON",
        ),
        (
            &["sweep", "--config", "rigg"][..],
            "unknown configuration (did you mean `rig`?)",
        ),
        (&["sweep", "--law", "quadratic"][..], "--law `quadratic`"),
        (
            &["sweep", "--grid", "--theta0", "1:0:3"][..],
            "--theta0 `1:0:3`: MAX is below MIN",
        ),
        (&["sweep", "--scan-step", "0"][..], "--scan-step `0`"),
        (
            &["sweep", "--set", "plant.nope=1"][..],
            "unknown variable `nope`",
        ),
        (&["sweep", "--threads", "0"][..], "--threads `0`"),
        (
            &[
                "sweep",
                "--plant-interface",
                "model-exchange",
                "--rtol",
                "-1",
            ][..],
            "fmus.plant.rtol",
        ),
    ] {
        let err = one_line_error(&cosim(args));
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // Refused by the argument parser (exit code 2), naming the value or option.
    for (args, needle) in [
        (
            &[
                "sweep",
                "--plant-interface",
                "model-exchange",
                "--solver",
                "rk4",
            ][..],
            "invalid value 'rk4'",
        ),
        (&["sweep", "--rtol", "1e-6"][..], "--plant-interface"),
    ] {
        let output = cosim(args);
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// The study's plant as Model Exchange (CVODE at a tight tolerance) finds the rig's
/// boundary where the Co-Simulation plant with its own integrator does.
#[test]
fn the_plant_as_model_exchange_finds_the_same_boundary() {
    let boundary = |extra: &[&str]| -> String {
        let mut args = vec!["sweep", "--config", "rig", "--law", "nonlinear"];
        args.extend_from_slice(extra);
        let output = cosim(&args);
        assert!(output.status.success(), "{args:?}: {output:?}");
        let text = String::from_utf8(output.stdout).unwrap();
        let row = text
            .lines()
            .find(|l| l.starts_with("rig "))
            .unwrap_or_else(|| panic!("no result row in {text}"));
        row.split_whitespace().nth(2).unwrap().to_string()
    };
    let co_simulation = boundary(&[]);
    let model_exchange = boundary(&["--plant-interface", "model-exchange", "--rtol", "1e-8"]);
    assert_eq!(model_exchange, co_simulation);
    let euler = boundary(&["--plant-interface", "model-exchange", "--solver", "euler"]);
    assert!(!euler.is_empty());
}
