//! The Model Exchange runs of `cargo xtask bench`.
//!
//! - Reference FMUs BouncingBall and VanDerPol (FMI 2.0) as Model Exchange with CVODE at
//!   `rtol` 1e-6, each over its DefaultExperiment at its step: `cosim run MODEL.fmu
//!   --interface model-exchange --solver cvode --rtol 1e-6 --no-mcap` against FMPy
//!   0.3.32's `simulate_fmu(fmi_type='ModelExchange', solver='CVode',
//!   relative_tolerance=1e-6)` at the same output interval
//!   (`tests/python/bench_fmpy_run.py`), each a whole process from spawn to exit
//!   (target: FMPy at least 10 times as long).
//! - The built-in closed loop (10 s at 20 ms) with the plant as Model Exchange
//!   (CVODE, `rtol` 1e-10) against the same loop with the Co-Simulation plant (its own
//!   Dormand-Prince integrator), whole `cosim run --no-mcap` processes; and the
//!   right-hand-side evaluations of the plant per communication step, from the run's
//!   summary.
//!
//! The runs of a round follow each other in an order that alternates from round to
//! round, each started by a fresh xtask in its helper mode
//! ([`super::child::measure_child`]).

use std::path::Path;
use std::process::Command;

use super::Result;
use bench_stats::Target;

use super::child::{Case, os, print_ratio, print_timings, run_rounds};

/// FMPy's time over cosim's, at least.
const FMPY_OVER_COSIM: f64 = 10.0;

/// The closed loop's scenario with the plant as Model Exchange, its FMU paths made
/// absolute (it is written to the temporary directory).
fn closed_loop_scenario(root: &Path) -> Result<String> {
    let path = root.join("scenarios").join("default.toml");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let fmus = root.join("target").join("fmu");
    let text = text.replace("\"../target/fmu/", &format!("\"{}/", fmus.display()));
    let plant = "[fmus.plant]\n";
    if !text.contains(plant) {
        return Err(format!("{} has no [fmus.plant] table", path.display()));
    }
    Ok(text.replace(
        plant,
        "[fmus.plant]\ninterface = \"model-exchange\"\nsolver = \"cvode\"\nrtol = 1e-10\n",
    ))
}

/// Runs the Model Exchange benchmark for `rounds` rounds and prints its table (0:
/// skip).
pub fn model_exchange_benchmark(cosim: &Path, python: &Path, root: &Path, rounds: usize) -> Result {
    if rounds == 0 {
        return Ok(());
    }
    let reference = root
        .join("..")
        .join("shared")
        .join("reference-fmus")
        .join("fmi2");
    let (ball, vdp) = (
        reference.join("BouncingBall.fmu"),
        reference.join("VanDerPol.fmu"),
    );
    for fmu in [&ball, &vdp] {
        if !fmu.is_file() {
            return Err(format!(
                "{} is missing: the Reference FMUs belong beside the checkout",
                fmu.display()
            ));
        }
    }
    let scenarios = root.join("scenarios");
    let me_scenario = std::env::temp_dir().join(format!(
        "cosim-bench-model-exchange-{}.toml",
        std::process::id()
    ));
    std::fs::write(&me_scenario, closed_loop_scenario(root)?)
        .map_err(|e| format!("cannot write {}: {e}", me_scenario.display()))?;
    let result = (|| {
        let cosim_me = |fmu: &Path, stop: &str, step: &str| {
            os(&[
                &cosim,
                &"run",
                &fmu,
                &"--interface",
                &"model-exchange",
                &"--solver",
                &"cvode",
                &"--rtol",
                &"1e-6",
                &"--stop-time",
                &stop,
                &"--step",
                &step,
                &"--no-mcap",
            ])
        };
        let fmpy_me = |fmu: &Path, stop: &str, step: &str| {
            os(&[
                &python,
                &root.join("tests").join("python").join("bench_fmpy_run.py"),
                &fmu,
                &"--stop-time",
                &stop,
                &"--output-interval",
                &step,
                &"--model-exchange",
                &"--solver",
                &"CVode",
                &"--rtol",
                &"1e-6",
            ])
        };
        let default = scenarios.join("default.toml");
        let mut cases = vec![
            Case::new(
                "cosim, BouncingBall ME, CVODE rtol 1e-6, 3 s at 0.01 s",
                cosim_me(&ball, "3", "0.01"),
            ),
            Case::new(
                "FMPy, BouncingBall ME, CVode rtol 1e-6",
                fmpy_me(&ball, "3", "0.01"),
            ),
            Case::new(
                "cosim, VanDerPol ME, CVODE rtol 1e-6, 20 s at 0.01 s",
                cosim_me(&vdp, "20", "0.01"),
            ),
            Case::new(
                "FMPy, VanDerPol ME, CVode rtol 1e-6",
                fmpy_me(&vdp, "20", "0.01"),
            ),
            Case::new(
                "cosim, closed loop, plant as ME (CVODE rtol 1e-10)",
                os(&[&cosim, &"run", &me_scenario, &"--no-mcap"]),
            ),
            Case::new(
                "cosim, closed loop, plant as Co-Simulation",
                os(&[&cosim, &"run", &default, &"--no-mcap"]),
            ),
        ];
        run_rounds(&mut cases, rounds, root)?;
        let evaluations = plant_evaluations(cosim, &me_scenario, root)?;
        print_table(&cases, rounds, evaluations);
        Ok(())
    })();
    let _ = std::fs::remove_file(&me_scenario);
    result
}

/// The plant's steps and right-hand-side evaluations in the closed loop as Model
/// Exchange, from the summary's `solver:` line.
fn plant_evaluations(cosim: &Path, scenario: &Path, root: &Path) -> Result<(u64, u64)> {
    let output = Command::new(cosim)
        .args(["run".as_ref(), scenario.as_os_str(), "--no-mcap".as_ref()])
        .current_dir(root)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", cosim.display()))?;
    let text = String::from_utf8_lossy(&output.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("solver:") && l.contains("`plant`"))
        .ok_or_else(|| format!("no solver line for the plant in:\n{text}"))?;
    let number_before = |word: &str| -> Result<u64> {
        let head = line
            .split(word)
            .next()
            .ok_or_else(|| format!("no `{word}` in `{line}`"))?;
        head.split_whitespace()
            .last()
            .and_then(|n| n.parse().ok())
            .ok_or_else(|| format!("no number before `{word}` in `{line}`"))
    };
    Ok((number_before(" steps")?, number_before(" right-hand-side")?))
}

fn print_table(cases: &[Case], rounds: usize, (steps, rhs): (u64, u64)) {
    let [ball, ball_fmpy, vdp, vdp_fmpy, me_loop, cs_loop] = cases else {
        return;
    };
    println!();
    println!("Model Exchange runs, whole processes from spawn to exit, {rounds} rounds");
    println!(
        "{:<58} {:>10} {:>10} {:>9}  verdict",
        "", "medians", "minima", "target"
    );
    print_timings(cases);
    let at_least = || Some(Target::AtLeast(FMPY_OVER_COSIM));
    print_ratio("FMPy / cosim, BouncingBall", ball_fmpy, ball, 1, at_least());
    print_ratio("FMPy / cosim, VanDerPol", vdp_fmpy, vdp, 1, at_least());
    print_ratio(
        "closed loop: plant as ME / as Co-Simulation",
        me_loop,
        cs_loop,
        2,
        None,
    );
    println!(
        "{:<58} {:>10}",
        "plant as ME: CVODE steps per communication step",
        format!("{:.2}", steps as f64 / 500.0)
    );
    println!(
        "{:<58} {:>10}",
        "plant as ME: right-hand sides per communication step",
        format!("{:.2}", rhs as f64 / 500.0)
    );
}
