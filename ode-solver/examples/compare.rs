//! The figures of the solver comparison in the crate's README: CVODE at two tolerances
//! and Euler at a few steps, on Van der Pol, a bouncing ball's first bounce and a stiff
//! linear system; the error against a reference, the work, and the median wall time.
//!
//! `cargo run -p ode-solver --release --example compare`

use std::convert::Infallible;
use std::hint::black_box;
use std::time::Instant;

use ode_solver::{Cvode, CvodeOptions, Euler, Integrate, OdeSystem, Stats};

const G: f64 = 9.81;

/// Van der Pol (mu = 1) at t = 20 from (2, 0), by an 8th-order Dormand–Prince run at
/// rtol = atol = 1e-14 (differential-equations 0.7.0's DOP853: another library's, so
/// not CVODE checking itself; CVODE at rtol = atol = 1e-12 agrees to 1.4e-9).
const VAN_DER_POL_20: [f64; 2] = [2.0081497621749484, -0.042508875273130436];

/// The stiff problem's output times.
const STIFF_TIMES: [f64; 5] = [0.001, 0.01, 0.1, 1.0, 10.0];

#[derive(Clone, Copy, PartialEq)]
enum Problem {
    VanDerPol,
    Ball,
    Stiff,
}

struct System(Problem);

impl OdeSystem for System {
    type Error = Infallible;
    fn states(&self) -> usize {
        2
    }
    fn event_indicators(&self) -> usize {
        usize::from(self.0 == Problem::Ball)
    }
    fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        match self.0 {
            Problem::VanDerPol => {
                dx[0] = x[1];
                dx[1] = (1.0 - x[0] * x[0]) * x[1] - x[0];
            }
            Problem::Ball => {
                dx[0] = x[1];
                dx[1] = -G;
            }
            Problem::Stiff => {
                dx[0] = -500.5 * x[0] + 499.5 * x[1];
                dx[1] = 499.5 * x[0] - 500.5 * x[1];
            }
        }
        Ok(())
    }
    fn indicators(&mut self, _t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Infallible> {
        z[0] = x[0];
        Ok(())
    }
}

/// Runs `solver` on `problem` and returns its error and work: for Van der Pol the
/// largest state error at t = 20, for the ball the error of the bounce time, for the
/// stiff system the largest state error at `STIFF_TIMES`.
fn run(problem: Problem, solver: &mut dyn Integrate<System>) -> (f64, Stats) {
    let mut sys = System(problem);
    let x0 = if problem == Problem::Ball {
        [1.0, 0.0]
    } else {
        [2.0, 0.0]
    };
    solver.reset(0.0, &x0).expect("a valid start");
    let error = match problem {
        Problem::VanDerPol => {
            solver.integrate_to(&mut sys, 20.0).expect("no failure");
            max_error(solver.state(), &VAN_DER_POL_20)
        }
        Problem::Ball => {
            let outcome = solver.integrate_to(&mut sys, 1.0).expect("no failure");
            assert!(outcome.is_state_event(), "no bounce before t = 1");
            (outcome.time() - (2.0 / G).sqrt()).abs()
        }
        Problem::Stiff => STIFF_TIMES
            .iter()
            .map(|&t| {
                solver.integrate_to(&mut sys, t).expect("no failure");
                let (slow, fast) = ((-t).exp(), (-1000.0 * t).exp());
                max_error(solver.state(), &[slow + fast, slow - fast])
            })
            .fold(0.0, f64::max),
    };
    (error, solver.stats())
}

fn max_error(x: &[f64], reference: &[f64]) -> f64 {
    x.iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The median of `runs` timings of `f`, in microseconds.
fn median_us(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[runs / 2]
}

fn main() {
    let problems = [
        (
            Problem::VanDerPol,
            "Van der Pol, mu = 1, 0..20 s",
            [1e-3, 1e-4],
        ),
        (Problem::Ball, "ball from 1 m, first bounce", [1e-4, 1e-5]),
        (
            Problem::Stiff,
            "stiff linear (-1, -1000), 0..10 s",
            [1e-3, 1e-4],
        ),
    ];
    println!("| problem | solver | error | RHS evals | steps | root evals | median wall time |");
    println!("|---|---|---|---|---|---|---|");
    for (problem, name, euler_steps) in problems {
        let mut solvers: Vec<(String, Box<dyn Integrate<System>>)> = Vec::new();
        for rtol in [1e-6, 1e-8] {
            let options = CvodeOptions::new(rtol, vec![rtol; 2]).with_max_steps(100_000);
            let cvode =
                Cvode::new(2, System(problem).event_indicators(), &options).expect("valid options");
            solvers.push((format!("CVODE rtol = atol = {rtol:e}"), Box::new(cvode)));
        }
        for step in euler_steps {
            let euler =
                Euler::new(2, System(problem).event_indicators(), step).expect("a valid step");
            solvers.push((format!("Euler h = {step:e}"), Box::new(euler)));
        }
        for (label, solver) in &mut solvers {
            let (error, _) = run(problem, solver.as_mut());
            let before = solver.stats();
            let runs = 51;
            let time = median_us(runs, || {
                black_box(run(problem, solver.as_mut()));
            });
            // The work of one run: the counters add up over resets.
            let after = solver.stats();
            let per_run = |a: u64, b: u64| (a - b) / runs as u64;
            println!(
                "| {name} | {label} | {error:.2e} | {} | {} | {} | {time:.0} µs |",
                per_run(after.rhs_evals, before.rhs_evals),
                per_run(after.steps, before.steps),
                per_run(after.root_evals, before.root_evals),
            );
        }
    }
}
