//! The explicit Euler solver: exact numbers, the step grid, state events at step ends,
//! and every way a system or the options can be wrong.

mod common;

use common::*;
use ode_solver::{
    Callback, Crossing, Direction, Euler, Integrate, Outcome, SetupError, SolveError, Solver,
};

/// Euler's own recurrence for `x' = -x`, step by step.
fn euler_decay(x0: f64, steps: &[f64]) -> f64 {
    steps.iter().fold(x0, |x, h| x + h * -x)
}

#[test]
fn decay_follows_the_product_formula_exactly() {
    let mut euler = Euler::new(1, 0, 0.1).unwrap();
    euler.reset(0.0, &[1.0]).unwrap();
    let outcome = euler.integrate_to(&mut Decay, 1.0).unwrap();
    assert_eq!(outcome, Outcome::Reached { time: 1.0 });
    assert_eq!(euler.time(), 1.0);

    // Ten steps on the grid k·0.1, each h = t_{k+1} - t_k as the solver computes it.
    let grid: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
    let mut steps: Vec<f64> = grid.windows(2).map(|w| w[1] - w[0]).collect();
    // The last grid point, 10 · 0.1, is 1.0 itself.
    *steps.last_mut().unwrap() = 1.0 - grid[9];
    assert_eq!(euler.state()[0], euler_decay(1.0, &steps));
    // ... which is (1 - h)^n up to rounding.
    assert!((euler.state()[0] - 0.9f64.powi(10)).abs() < 1e-15);
    assert_eq!(euler.stats().steps, 10);
    assert_eq!(euler.stats().rhs_evals, 10);
    assert_eq!(euler.stats().root_evals, 0);
}

#[test]
fn the_last_step_is_shortened_to_hit_t_stop() {
    let mut euler = Euler::new(1, 0, 0.1).unwrap();
    euler.reset(0.0, &[1.0]).unwrap();
    euler.integrate_to(&mut Decay, 0.25).unwrap();
    assert_eq!(euler.time(), 0.25);
    assert_eq!(euler.stats().steps, 3);
    let x = euler.state()[0];
    assert_eq!(x, euler_decay(1.0, &[0.1, 0.2 - 0.1, 0.25 - 0.2]));
    assert!((x - 0.9 * 0.9 * 0.95).abs() < 1e-15);

    // The grid goes on from the reset time: 0.3, 0.4, 0.5.
    euler.integrate_to(&mut Decay, 0.5).unwrap();
    assert_eq!(euler.stats().steps, 6);
    let expected = euler_decay(
        x,
        &[
            0.30000000000000004 - 0.25,
            0.4 - 0.30000000000000004,
            0.5 - 0.4,
        ],
    );
    assert_eq!(euler.state()[0], expected);
}

#[test]
fn a_reset_moves_the_grid() {
    let mut euler = Euler::new(1, 0, 0.1).unwrap();
    euler.reset(0.05, &[2.0]).unwrap();
    euler.integrate_to(&mut Decay, 0.25).unwrap();
    // 0.05 → 0.15 → 0.25: two steps of 0.1.
    assert_eq!(euler.stats().steps, 2);
    assert!((euler.state()[0] - 2.0 * 0.81).abs() < 1e-15);
    assert_eq!(euler.stats().resets, 1);
}

#[test]
fn a_stop_time_within_rounding_of_a_grid_point_takes_no_sliver_step() {
    let mut euler = Euler::new(1, 0, 0.1).unwrap();
    euler.reset(0.0, &[1.0]).unwrap();
    // 3 · 0.1 = 0.30000000000000004, just past 0.3.
    euler.integrate_to(&mut Decay, 0.3).unwrap();
    assert_eq!(euler.stats().steps, 3);
    euler.integrate_to(&mut Decay, 0.4).unwrap();
    assert_eq!(euler.stats().steps, 4);
}

#[test]
fn integrating_to_the_current_time_does_nothing() {
    let mut euler = Euler::new(1, 0, 0.1).unwrap();
    euler.reset(1.0, &[1.0]).unwrap();
    assert_eq!(
        euler.integrate_to(&mut Decay, 1.0).unwrap(),
        Outcome::Reached { time: 1.0 }
    );
    assert_eq!(euler.state(), &[1.0]);
    assert_eq!(euler.stats().rhs_evals, 0);
}

#[test]
fn a_state_event_is_reported_at_the_end_of_the_step_that_crosses() {
    let h = 0.01;
    let mut euler = Euler::new(2, 1, h).unwrap();
    let mut ball = Ball::new();
    euler.reset(0.0, &[1.0, 0.0]).unwrap();
    let outcome = euler.integrate_to(&mut ball, 3.0).unwrap();
    let Outcome::StateEvent { time, crossings } = outcome else {
        panic!("no bounce: {outcome:?}");
    };
    assert_eq!(
        crossings,
        vec![Crossing {
            indicator: 0,
            direction: Direction::Falling
        }]
    );
    // On the grid, after the true bounce time and less than a step... or so after it:
    // Euler's fall lags the exact one by about h/2 · v.
    let k = (time / h).round();
    assert!((time - k * h).abs() < 1e-12, "{time} is not on the grid");
    assert!(time > fall_time(1.0), "{time}");
    assert!(time < fall_time(1.0) + 3.0 * h, "{time}");
    assert!(euler.state()[0] <= 0.0);
    assert_eq!(euler.time(), time);

    // The step before ended above the ground: one step less, no event.
    let mut again = Euler::new(2, 1, h).unwrap();
    again.reset(0.0, &[1.0, 0.0]).unwrap();
    let before = time - h;
    assert_eq!(
        again.integrate_to(&mut Ball::new(), before).unwrap(),
        Outcome::Reached { time: before }
    );
    assert!(again.state()[0] > 0.0);
}

#[test]
fn no_event_at_the_first_step_after_a_reset() {
    // fmusim's C Euler compares the first step with zeros and reports a state event
    // there; here the indicators at the start point are the reference.
    let mut euler = Euler::new(2, 1, 0.01).unwrap();
    euler.reset(0.0, &[1.0, 0.0]).unwrap();
    assert_eq!(
        euler.integrate_to(&mut Ball::new(), 0.01).unwrap(),
        Outcome::Reached { time: 0.01 }
    );
    // The start indicators and the one step end.
    assert_eq!(euler.stats().root_evals, 2);
}

#[test]
fn the_ball_bounces_again_after_a_reset() {
    let h = 0.001;
    let mut euler = Euler::new(2, 1, h).unwrap();
    let mut ball = Ball::new();
    euler.reset(0.0, &[1.0, 0.0]).unwrap();
    let first = euler.integrate_to(&mut ball, 3.0).unwrap().time();
    let v = euler.state()[1];
    // As the Reference FMUs' BouncingBall does: h at the smallest positive value, so
    // that the restart does not count as a crossing.
    euler.reset(first, &[f64::MIN_POSITIVE, -0.7 * v]).unwrap();
    let second = euler.integrate_to(&mut ball, 3.0).unwrap();
    assert!(second.is_state_event());
    let flight = 2.0 * 0.7 * -v / G;
    assert!(
        (second.time() - first - flight).abs() < 2.0 * h,
        "{} after {first}, expected a flight of {flight}",
        second.time()
    );
}

#[test]
fn rising_crossings_are_reported() {
    let mut euler = Euler::new(2, 2, 0.01).unwrap();
    let mut ball = Ball {
        watch_half: true,
        ..Ball::new()
    };
    euler.reset(0.0, &[1.0, 0.0]).unwrap();
    let Outcome::StateEvent { time, crossings } = euler.integrate_to(&mut ball, 3.0).unwrap()
    else {
        panic!("no event");
    };
    assert_eq!(
        crossings,
        vec![Crossing {
            indicator: 1,
            direction: Direction::Rising
        }]
    );
    assert!(
        time > fall_time(0.5) && time < fall_time(0.5) + 0.03,
        "{time}"
    );
}

fn run(fault: Fault, from: f64) -> SolveError<ModelError> {
    common::run_faulty(&mut Euler::new(2, 1, 0.1).unwrap(), fault, from)
}

#[test]
fn a_nan_derivative_is_an_error_naming_the_state_and_time() {
    let err = run(Fault::NanDerivative, 0.5);
    assert!(
        matches!(err, SolveError::NonFiniteDerivative { index: 1, t, value } if value.is_nan() && (0.5..0.7).contains(&t)),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("derivative of state 1 is NaN at t = 0.5"),
        "{err}"
    );
}

#[test]
fn errors_of_the_system_come_back_as_they_were() {
    let err = run(Fault::DerivativeError, 0.2);
    let SolveError::System {
        callback: Callback::Derivatives,
        t,
        source,
    } = &err
    else {
        panic!("{err:?}");
    };
    assert!(*t >= 0.2 && *t < 0.4);
    assert!(source.0.starts_with("no derivatives at"));
    assert!(std::error::Error::source(&err).is_some());
}

#[test]
fn faults_of_the_system_are_errors() {
    common::faults_are_errors(run);
}

#[test]
fn bad_steps_are_refused() {
    for step in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let err = Euler::new(1, 0, step).unwrap_err();
        assert!(matches!(err, SetupError::Step(s) if s.to_bits() == step.to_bits()));
        assert!(err.to_string().contains("Euler step"), "{err}");
    }
}

#[test]
fn bad_starts_and_stops_are_refused() {
    let mut euler = Euler::new(1, 0, 0.1).unwrap();
    assert!(matches!(
        euler.integrate_to(&mut Decay, 1.0),
        Err(SolveError::NotStarted)
    ));
    assert_eq!(
        euler.reset(0.0, &[1.0, 2.0]),
        Err(SetupError::StateLength { states: 1, got: 2 })
    );
    assert!(matches!(
        euler.reset(0.0, &[f64::NAN]),
        Err(SetupError::NonFiniteState { index: 0, .. })
    ));
    assert!(matches!(
        euler.reset(f64::NAN, &[1.0]),
        Err(SetupError::Time(_))
    ));
    euler.reset(1.0, &[1.0]).unwrap();
    assert!(matches!(
        euler.integrate_to(&mut Decay, 0.5),
        Err(SolveError::StopTime { .. })
    ));
    assert!(matches!(
        euler.integrate_to(&mut Decay, f64::INFINITY),
        Err(SolveError::StopTime { .. })
    ));
    // A system of another size.
    assert!(matches!(
        euler.integrate_to(&mut VanDerPol { mu: 1.0 }, 2.0),
        Err(SolveError::Size {
            what: "states",
            expected: 1,
            got: 2
        })
    ));
}

#[test]
fn a_master_can_choose_the_solver_at_run_time() {
    let mut solvers: Vec<Box<dyn Integrate<Decay>>> =
        vec![Box::new(Euler::new(1, 0, 0.001).unwrap())];
    #[cfg(feature = "cvode")]
    solvers.push(Box::new(
        ode_solver::Cvode::new(1, 0, &ode_solver::CvodeOptions::new(1e-8, vec![1e-10])).unwrap(),
    ));
    for solver in &mut solvers {
        solver.reset(0.0, &[1.0]).unwrap();
        solver.integrate_to(&mut Decay, 1.0).unwrap();
        assert!((solver.state()[0] - (-1.0f64).exp()).abs() < 1e-3);
    }
}
