//! What the sweep engine saves by keeping its simulations from run to run.
//!
//! One run of the region-of-attraction sweep (the rig configuration: 10 s at 20 ms
//! steps, the nonlinear law, `theta_dot0 = 0`, judged by the criterion) is made two
//! ways on FMUs loaded once:
//!
//! - **reused**, as the engine does: [`Simulation::reset`] to the run's start values
//!   (`fmi2Reset`), then `start` and `run` on the same simulation;
//! - **rebuilt**: [`Simulation::with_fmus`] for a scenario with the run's start values
//!   (the scenario checks and metadata), then `start` (`fmi2Instantiate` ...) and
//!   `run`, then [`Simulation::into_fmus`] (`fmi2FreeInstance`).
//!
//! The two alternate run by run over a few initial angles, and must give the same
//! outcomes. Printed: the median and minimum of `reset` alone, of `with_fmus` alone,
//! and of a whole run each way.
//!
//! Run from the workspace root, after `cargo xtask fmus`:
//! `cargo run --release -p an-choi --example instance_reuse`

use std::time::{Duration, Instant};

use an_choi::bench::Timing;
use an_choi::sweep::{self, Criterion, CriterionObserver, EarlyStop, Outcome};
use harness::import::Value;
use harness::master::Simulation;
use harness::scenario::{Override, Scenario};

/// Timed runs of each way.
const RUNS: usize = 600;
/// Untimed runs of each way first.
const WARM_UP: usize = 30;
/// The initial angles, rad, taken in turn: all inside the rig's region of attraction,
/// so that every run lasts the full 10 s.
const THETA0: [f64; 4] = [0.3, 0.5, 0.7, 0.9];

type Error = Box<dyn std::error::Error>;

/// The start values of the run from `theta0`, as the engine sets them.
fn start_values(theta0: f64) -> [(&'static str, Value); 3] {
    [
        ("plant.theta0", Value::Real(theta0)),
        ("plant.theta_dot0", Value::Real(0.0)),
        ("controller.nonlinear", Value::Boolean(true)),
    ]
}

/// A run of the kept simulation: reset, start, run. Returns (reset alone, the whole
/// run, the outcome).
fn reused(
    simulation: &mut Simulation,
    observer: &mut CriterionObserver,
    theta0: f64,
) -> Result<(Duration, Duration, Outcome), Error> {
    let started = Instant::now();
    simulation.reset(&start_values(theta0))?;
    let reset = started.elapsed();
    simulation.start(&mut [&mut *observer])?;
    let result = simulation.run(&mut [&mut *observer]);
    let whole = started.elapsed();
    Ok((reset, whole, observer.outcome(result.as_ref().err())))
}

/// A run of a new simulation on the loaded `fmus`: with_fmus, start, run,
/// into_fmus. Returns (with_fmus alone, the whole run, the outcome) and the FMUs.
fn rebuilt(
    base: &Scenario,
    fmus: Vec<harness::import::Fmu>,
    observer: &mut CriterionObserver,
    theta0: f64,
) -> Result<(Duration, Duration, Outcome, Vec<harness::import::Fmu>), Error> {
    let mut scenario = base.clone();
    for (name, value) in start_values(theta0) {
        let text = match value {
            Value::Real(v) => format!("{name}={v}"),
            Value::Boolean(b) => format!("{name}={b}"),
            _ => unreachable!("the start values are Real and Boolean"),
        };
        scenario.overrides.push(Override::parse(&text)?);
    }
    let started = Instant::now();
    let mut simulation = Simulation::with_fmus(&scenario, fmus)?;
    let built = started.elapsed();
    simulation.start(&mut [&mut *observer])?;
    let result = simulation.run(&mut [&mut *observer]);
    let outcome = observer.outcome(result.as_ref().err());
    let fmus = simulation.into_fmus();
    let whole = started.elapsed();
    Ok((built, whole, outcome, fmus))
}

fn open_fmus(scenario: &Scenario) -> Result<Vec<harness::import::Fmu>, Error> {
    let mut fmus = Vec::new();
    for entry in scenario.fmus.values() {
        fmus.push(harness::leftovers::open_fmu(
            &scenario.base_dir.join(&entry.path),
        )?);
    }
    Ok(fmus)
}

fn print_row(label: &str, samples: &[Duration]) {
    let t = Timing::of(samples);
    println!(
        "{label:<52} {:>9.1} µs {:>9.1} µs",
        t.median_s * 1e6,
        t.min_s * 1e6
    );
}

fn main() -> Result<(), Error> {
    let criterion = Criterion::ISSUE;
    let rig = sweep::configurations()
        .into_iter()
        .find(|c| c.name == "rig")
        .ok_or("no configuration `rig`")?;
    let scenario = rig.scenario(&an_choi::scenario::builtin(), &[], &criterion)?;
    let mut kept = Simulation::with_fmus(&scenario, open_fmus(&scenario)?)?;
    let mut fmus = open_fmus(&scenario)?;
    let mut observer = CriterionObserver::stopping(criterion, EarlyStop::Decided);

    let (mut resets, mut reused_runs) = (Vec::new(), Vec::new());
    let (mut builds, mut rebuilt_runs) = (Vec::new(), Vec::new());
    for k in 0..WARM_UP + RUNS {
        let theta0 = THETA0[k % THETA0.len()];
        // Alternate which way goes first.
        let (first, second) = if k % 2 == 0 {
            let a = reused(&mut kept, &mut observer, theta0)?;
            let b = rebuilt(&scenario, fmus, &mut observer, theta0)?;
            (a, b)
        } else {
            let b = rebuilt(&scenario, fmus, &mut observer, theta0)?;
            let a = reused(&mut kept, &mut observer, theta0)?;
            (a, b)
        };
        let (reset, reused_whole, reused_outcome) = first;
        let (built, rebuilt_whole, rebuilt_outcome, back) = second;
        fmus = back;
        if reused_outcome != rebuilt_outcome || !reused_outcome.success() {
            return Err(format!(
                "from theta0 = {theta0}: reused {reused_outcome}, rebuilt {rebuilt_outcome}"
            )
            .into());
        }
        if k >= WARM_UP {
            resets.push(reset);
            reused_runs.push(reused_whole);
            builds.push(built);
            rebuilt_runs.push(rebuilt_whole);
        }
    }

    println!(
        "instance reuse: the rig, 10 s at 20 ms, nonlinear law from theta0 = {THETA0:?} rad; {RUNS} runs each way after {WARM_UP}, alternating"
    );
    println!("{:<52} {:>12} {:>12}", "", "median", "min");
    print_row("reset alone (fmi2Reset, the new start values)", &resets);
    print_row("with_fmus alone (scenario checks, metadata)", &builds);
    print_row("a run, the simulation reused (reset .. run)", &reused_runs);
    print_row(
        "a run, a new simulation (with_fmus .. into_fmus)",
        &rebuilt_runs,
    );
    let (reused, rebuilt) = (Timing::of(&reused_runs), Timing::of(&rebuilt_runs));
    println!(
        "{:<52} {:>11.2}x {:>11.2}x",
        "new simulation / reused",
        rebuilt.median_s / reused.median_s,
        rebuilt.min_s / reused.min_s
    );
    Ok(())
}
