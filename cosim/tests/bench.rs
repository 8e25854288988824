//! `cosim bench` and the benchmark library: its sanity checks hold and its report
//! carries every figure (the figures themselves are machine-dependent: not tested).

mod common;

use std::process::Command;

use an_choi::bench::{BenchOptions, run};
use common::*;

#[test]
fn the_benchmark_checks_the_direct_loop_and_the_mcap_bytes() {
    plant();
    controller();
    let report = run(&BenchOptions {
        runs: 2,
        warmup: 1,
        base_dir: workspace_root(),
    })
    .unwrap();
    assert_eq!(report.points, 501);
    assert!(report.trajectory.bit_identical, "{:?}", report.trajectory);
    assert_eq!(report.trajectory.max_abs_diff, 0.0);
    assert!(report.trajectory.final_theta.abs() < 0.01);
    assert!(report.mcap_deterministic);
    assert!(report.mcap_bytes > 10_000, "{}", report.mcap_bytes);
    for t in [
        report.direct,
        report.fmi,
        report.fmi_stepping,
        report.fmi_mcap,
        report.whole_run,
        report.whole_run_mcap,
        report.direct_back_to_back,
        report.fmi_back_to_back,
    ] {
        assert_eq!(t.runs, 2);
        assert!(t.min_s > 0.0 && t.min_s <= t.median_s, "{t:?}");
    }
    assert!(report.fmi_stepping.min_s < report.fmi.min_s);

    let table = report.table();
    for row in [
        "direct",
        "FMI / direct",
        "FMI / direct, back to back",
        "MCAP adds, loop",
        "bit-identical",
    ] {
        assert!(table.contains(row), "{row}: {table}");
    }
}

#[test]
fn cosim_bench_prints_json_with_the_ratios() {
    plant();
    controller();
    let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["bench", "--runs", "1", "--warmup", "0", "--json"])
        .current_dir(workspace_root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "fmi_over_direct",
        "fmi_stepping_over_direct",
        "fmi_over_direct_back_to_back",
        "mcap_over_fmi",
        "whole_mcap_over_whole",
    ] {
        assert!(
            json["ratios"][key]["median"].as_f64().unwrap() > 0.0,
            "{key}"
        );
    }
    assert_eq!(json["points"], 501);
    for way in ["fmi_mcap", "direct_back_to_back", "fmi_back_to_back"] {
        assert_eq!(json["samples_s"][way].as_array().unwrap().len(), 1, "{way}");
    }
    assert_eq!(json["trajectory"]["bit_identical"], true);
}

#[test]
fn cosim_bench_refuses_zero_runs() {
    plant();
    let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["bench", "--runs", "0"])
        .current_dir(workspace_root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--runs"), "{err}");
}
