//! The default scenario through the real FMUs, read back from MCAP.

mod common;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use an_choi::PendulumSummaryObserver;
use common::*;
use harness::observer::EndReason;
use harness::scenario::Override;
use harness::{CsvWriter, McapWriter, MemoryRecorder, Simulation, SummaryObserver};

const STEP_NS: u64 = 20_000_000;

fn run_to_mcap(path: &std::path::Path) -> harness::observer::RunEnd {
    let mut simulation = Simulation::new(&default_scenario()).unwrap();
    let mut mcap = McapWriter::create(path).unwrap();
    simulation.run(&mut [&mut mcap]).unwrap()
}

#[test]
fn default_scenario_is_recorded_at_every_communication_point() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nested/run.mcap");
    let end = run_to_mcap(&path);
    assert_eq!(end.reason, EndReason::Completed);
    assert_eq!(end.points, 501);
    assert_eq!(end.last_time_ns, Some(10_000_000_000));

    let mcap = read_mcap(&path);
    for topic in ["/plant", "/controller"] {
        let messages = &mcap.topics[topic];
        assert_eq!(messages.len(), 501, "{topic}");
        for (k, m) in messages.iter().enumerate() {
            let t = k as u64 * STEP_NS;
            assert_eq!(m.log_time, t, "{topic} log_time at k = {k}");
            assert_eq!(m.publish_time, t, "{topic} publish_time at k = {k}");
            assert_eq!(m.sequence, k as u32, "{topic} sequence");
        }
        let (encoding, _, schema_encoding, _) = &mcap.channels[topic];
        assert_eq!(encoding, "json");
        assert_eq!(schema_encoding, "jsonschema");
    }

    // Every input and output of each FMU, by name.
    let keys = |topic: &str| -> Vec<String> {
        let mut k: Vec<String> = mcap.topics[topic][0]
            .json
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect();
        k.sort();
        k
    };
    assert_eq!(
        keys("/plant"),
        [
            "theta",
            "theta_dot",
            "theta_enc",
            "u",
            "z",
            "z_dot",
            "z_enc"
        ]
    );
    assert_eq!(
        keys("/controller"),
        ["theta", "theta_dot_est", "u", "z", "z_dot_est"]
    );

    // The exchange happened before recording: the inputs equal the outputs they are
    // connected to, at every point.
    for (p, c) in mcap.topics["/plant"]
        .iter()
        .zip(&mcap.topics["/controller"])
    {
        assert_eq!(p.json["theta"], c.json["theta"]);
        assert_eq!(p.json["z"], c.json["z"]);
        assert_eq!(p.json["u"], c.json["u"]);
    }

    // Released from 1 rad, the nonlinear controller brings the pendulum upright.
    let plant_messages = &mcap.topics["/plant"];
    assert_eq!(plant_messages[0].json["theta"], 1.0);
    let theta: Vec<f64> = plant_messages
        .iter()
        .map(|m| m.json["theta"].as_f64().unwrap())
        .collect();
    assert!(
        theta.iter().all(|t| t.abs() < std::f64::consts::FRAC_PI_2),
        "it fell"
    );
    let last = plant_messages.last().unwrap();
    assert!(
        last.json["theta"].as_f64().unwrap().abs() < 0.01,
        "{:?}",
        last.json
    );
    assert!(
        last.json["theta_dot"].as_f64().unwrap().abs() < 0.01,
        "{:?}",
        last.json
    );

    // Schemas come from the modelDescription.
    let (_, name, _, schema) = &mcap.channels["/plant"];
    assert_eq!(name, "InvertedPendulum");
    let schema: serde_json::Value = serde_json::from_str(schema).unwrap();
    assert_eq!(schema["properties"]["theta"]["type"], "number");
    assert_eq!(schema["properties"]["theta"]["unit"], "rad");
    assert!(
        schema["properties"]["theta"]["description"]
            .as_str()
            .unwrap()
            .contains("pendulum angle")
    );
    let (encoding, name, schema_encoding, _) = &mcap.channels["/log"];
    assert_eq!(
        (encoding.as_str(), name.as_str(), schema_encoding.as_str()),
        ("json", "foxglove.Log", "jsonschema")
    );

    // Metadata: resolved scenario, GUIDs, version.
    let meta = &mcap.metadata["cosim"];
    assert_eq!(meta["guid.plant"], guid_of(&plant()));
    assert_eq!(meta["guid.controller"], guid_of(&controller()));
    assert_eq!(meta["harness_version"], env!("CARGO_PKG_VERSION"));
    assert!(
        meta["scenario"].contains("theta0 = 1.0"),
        "{}",
        meta["scenario"]
    );
    assert!(
        meta["scenario"].contains("nonlinear = true"),
        "{}",
        meta["scenario"]
    );

    assert!(!mcap.chunk_compression.is_empty());
    assert!(mcap.chunk_compression.iter().all(|c| c == "zstd"));
}

#[test]
fn the_same_scenario_gives_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b.mcap");
    run_to_mcap(&a);
    run_to_mcap(&b);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn memory_csv_and_mcap_agree_and_summary_is_upright() {
    let dir = tempfile::tempdir().unwrap();
    let mut simulation = Simulation::new(&default_scenario()).unwrap();
    let mut memory = MemoryRecorder::new();
    let mut general = SummaryObserver::new();
    let mut summary = PendulumSummaryObserver::new();
    let csv_path = dir.path().join("run.csv");
    let mut csv = CsvWriter::create(&csv_path).unwrap();
    let mcap_path = dir.path().join("run.mcap");
    let mut mcap = McapWriter::create(&mcap_path).unwrap();
    simulation
        .run(&mut [&mut memory, &mut general, &mut summary, &mut csv, &mut mcap])
        .unwrap();
    drop(csv);
    drop(mcap);

    assert_eq!(memory.times_ns.len(), 501);
    assert_eq!(memory.times_ns[500], 10_000_000_000);
    let theta = memory.reals("plant.theta").unwrap();
    let from_mcap: Vec<f64> = read_mcap(&mcap_path).topics["/plant"]
        .iter()
        .map(|m| m.json["theta"].as_f64().unwrap())
        .collect();
    assert_eq!(theta, from_mcap, "JSON numbers round-trip exactly");

    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 502);
    assert!(lines[0].starts_with("time,controller.theta,"));
    assert!(lines[1].starts_with("0,"));
    assert!(lines[2].starts_with("0.02,"));
    assert!(lines[501].starts_with("10,"));
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header.iter().position(|h| *h == "plant.theta").unwrap();
    let csv_theta: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert_eq!(csv_theta, theta);

    // The general summary: the connected Real outputs, each with its range.
    let g = general.summary().unwrap();
    assert_eq!(g.points, 501);
    assert_eq!(g.end, Some(EndReason::Completed));
    let labels: Vec<&str> = g.outputs.iter().map(|o| o.label.as_str()).collect();
    assert_eq!(labels, ["controller.u", "plant.theta", "plant.z"]);
    let theta_max = theta.iter().copied().fold(f64::MIN, f64::max);
    let theta_min = theta.iter().copied().fold(f64::MAX, f64::min);
    assert_eq!(g.outputs[1].range, Some((theta_min, theta_max)));

    let s = summary.summary().unwrap();
    assert_eq!(s.fell, Some(false));
    assert_eq!(s.points, 501);
    assert!(
        matches!(s.settling, Some(an_choi::summary::Settling::At(t)) if t > 0 && t < 10_000_000_000)
    );
    assert!(s.max_abs_z.unwrap() > 0.0);
    assert!(s.max_abs_u.unwrap() > 0.0);
    assert_eq!(s.theta.as_ref().unwrap().label, "plant.theta");
    assert_eq!(s.u.as_ref().unwrap().label, "controller.u");
    let text = s.to_string();
    assert!(text.contains("fell:          no"), "{text}");
}

#[test]
fn linear_controller_falls_from_one_radian() {
    let mut scenario = default_scenario();
    // Left running, the unsaturated linear loop diverges until the plant discards a
    // step (at about 0.8 s); half a second is enough to see it fall.
    scenario.stop_time = 0.5;
    scenario
        .overrides
        .push(Override::parse("controller.nonlinear=false").unwrap());
    let mut summary = PendulumSummaryObserver::new();
    Simulation::new(&scenario)
        .unwrap()
        .run(&mut [&mut summary])
        .unwrap();
    let s = summary.summary().unwrap();
    assert_eq!(s.fell, Some(true));
}

#[test]
fn a_run_without_observers_steps_the_same_loop() {
    let mut simulation = Simulation::new(&default_scenario()).unwrap();
    let end = simulation.run(&mut []).unwrap();
    assert_eq!(end.reason, EndReason::Completed);
    assert_eq!(end.points, 501);
    assert_eq!(simulation.point_index(), 500);
    assert_eq!(simulation.time_ns(), 10_000_000_000);
}

#[test]
fn two_pairs_of_the_same_fmus_run_independently() {
    // Four libraries with identical symbol names in one process (RTLD_LOCAL), and two
    // instances of each model that must not share state.
    let one = default_toml(&[("stop_time = 10.0", "stop_time = 2.0")]);
    let pair = &one[one.find("[fmus.plant]").expect("it has a plant")..];
    let text = format!(
        "{one}\n{}",
        pair.replace("plant", "plant2")
            .replace("controller", "controller2")
    );
    let mut memory = MemoryRecorder::new();
    Simulation::new(&scenario(&text))
        .unwrap()
        .run(&mut [&mut memory])
        .unwrap();
    assert_eq!(memory.times_ns.len(), 101);
    assert_eq!(memory.reals("plant.theta"), memory.reals("plant2.theta"));
    assert_eq!(memory.reals("controller.u"), memory.reals("controller2.u"));
}

#[test]
fn a_stop_request_ends_the_run_after_the_current_point() {
    let mut simulation = Simulation::new(&default_scenario()).unwrap();
    simulation.set_stop_flag(Arc::new(AtomicBool::new(true)));
    let mut memory = MemoryRecorder::new();
    let end = simulation.run(&mut [&mut memory]).unwrap();
    assert_eq!(end.reason, EndReason::Interrupted);
    assert_eq!(end.points, 1);
    assert_eq!(memory.end.as_ref().unwrap().reason, EndReason::Interrupted);
    assert!(
        memory
            .logs
            .iter()
            .any(|(_, who, m)| who == "cosim" && m.message.contains("interrupted"))
    );
}

#[test]
fn the_committed_default_scenario_file_runs() {
    let path = workspace_root().join("scenarios/default.toml");
    let scenario = harness::Scenario::from_file(&path).unwrap();
    assert!(an_choi::scenario::is_study(&scenario));
    let mut summary = PendulumSummaryObserver::new();
    Simulation::new(&scenario)
        .unwrap()
        .run(&mut [&mut summary])
        .unwrap();
    assert_eq!(summary.summary().unwrap().fell, Some(false));
}

#[test]
fn debug_logging_reaches_the_observers_stamped_with_the_step_start() {
    let text = r#"
step = 0.02
stop_time = 0.04
[fmus.plant]
path = "target/fmu/InvertedPendulum.fmu"
debug_logging = true
[fmus.controller]
path = "target/fmu/NonlinearController.fmu"
[[connections]]
from = "controller.u"
to = "plant.u"
"#;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("debug.mcap");
    let mut memory = MemoryRecorder::new();
    let mut mcap = McapWriter::create(&path).unwrap();
    let end = Simulation::new(&scenario(text))
        .unwrap()
        .run(&mut [&mut memory, &mut mcap])
        .unwrap();
    drop(mcap);
    assert_eq!(end.points, 3);
    let steps: Vec<i64> = memory
        .logs
        .iter()
        .filter(|(_, who, m)| who == "plant" && m.message.contains("fmi2DoStep"))
        .map(|(t, _, _)| *t)
        .collect();
    assert_eq!(
        steps,
        [0, STEP_NS as i64],
        "each step's messages carry the step's start time"
    );
    assert!(
        memory.logs.iter().all(|(_, who, _)| who == "plant"),
        "only the plant logs"
    );

    let log = &read_mcap(&path).topics["/log"];
    assert_eq!(log.len(), memory.logs.len());
    for (m, (t, who, message)) in log.iter().zip(&memory.logs) {
        assert_eq!(m.log_time as i64, *t);
        assert_eq!(m.json["name"], who.as_str());
        assert_eq!(m.json["message"], message.message.as_str());
        assert_eq!(m.json["file"], message.category.as_str());
        assert_eq!(m.json["level"], 2);
        assert_eq!(m.json["timestamp"]["sec"], t / 1_000_000_000);
        assert_eq!(m.json["timestamp"]["nsec"], t % 1_000_000_000);
    }
    assert_eq!(
        log.iter().map(|m| m.sequence).collect::<Vec<_>>(),
        (0..log.len() as u32).collect::<Vec<_>>()
    );
}

#[test]
fn the_loop_can_be_stepped_without_run() {
    let mut simulation = Simulation::new(&default_scenario()).unwrap();
    let mut memory = MemoryRecorder::new();
    let mut points = 0;
    while simulation.advance(&mut [&mut memory]).unwrap() {
        points += 1;
    }
    assert_eq!(points, 500);
    // Past the end, advance does nothing more.
    assert!(!simulation.advance(&mut [&mut memory]).unwrap());
    let end = simulation
        .finish(&mut [&mut memory], EndReason::Completed)
        .unwrap();
    assert_eq!(end.points, 501);
    assert_eq!(memory.times_ns.len(), 501);
    assert!(matches!(
        simulation.advance(&mut []),
        Err(harness::Error::Ended)
    ));
    assert!(simulation.value("plant.theta", "x").is_none());
    assert!(matches!(
        simulation.value("plant", "theta"),
        Some(harness::import::Value::Real(_))
    ));
}
