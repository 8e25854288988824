//! CVODE: accuracy against known solutions, root location and direction, restarts,
//! the stop time, and every way a system or the options can be wrong.
#![cfg(feature = "cvode")]

mod common;

use common::*;
use ode_solver::{
    Callback, Crossing, Cvode, CvodeOptions, Direction, Integrate, OdeSystem, Outcome, SetupError,
    SolveError, Solver,
};

fn cvode(states: usize, indicators: usize, rtol: f64) -> Cvode {
    Cvode::new(
        states,
        indicators,
        &CvodeOptions::new(rtol, vec![rtol; states]),
    )
    .unwrap()
}

#[test]
fn decay_is_within_the_tolerance_of_exp() {
    let mut last_error = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let mut solver = cvode(1, 0, rtol);
        solver.reset(0.0, &[1.0]).unwrap();
        let mut worst: f64 = 0.0;
        for k in 1..=10 {
            let t = 0.5 * k as f64;
            assert_eq!(
                solver.integrate_to(&mut Decay, t).unwrap(),
                Outcome::Reached { time: t }
            );
            assert_eq!(solver.time(), t);
            worst = worst.max((solver.state()[0] - (-t).exp()).abs());
        }
        // A global error, accumulated over ten calls: measured 1.5 (rtol 1e-4) to 12
        // (rtol 1e-8 and 1e-10) times the tolerance.
        assert!(worst < 20.0 * rtol, "rtol {rtol}: error {worst}");
        assert!(
            worst < last_error,
            "rtol {rtol}: error {worst} not below {last_error}"
        );
        last_error = worst;
    }
}

/// Van der Pol (mu = 1) at t = 20 from (2, 0), by an independent 8th-order
/// Dormand–Prince run at rtol = atol = 1e-14 (differential-equations 0.7.0's DOP853).
const VAN_DER_POL_20: [f64; 2] = [2.0081497621749484, -0.042508875273130436];

fn van_der_pol(rtol: f64) -> [f64; 2] {
    let options = CvodeOptions::new(rtol, vec![rtol; 2]).with_max_steps(100_000);
    let mut solver = Cvode::new(2, 0, &options).unwrap();
    solver.reset(0.0, &[2.0, 0.0]).unwrap();
    solver
        .integrate_to(&mut VanDerPol { mu: 1.0 }, 20.0)
        .unwrap();
    [solver.state()[0], solver.state()[1]]
}

#[test]
fn van_der_pol_agrees_with_a_tight_tolerance_run() {
    let tight = van_der_pol(1e-12);
    let reference_error = (tight[0] - VAN_DER_POL_20[0])
        .abs()
        .max((tight[1] - VAN_DER_POL_20[1]).abs());
    assert!(reference_error < 1e-8, "{tight:?} vs {VAN_DER_POL_20:?}");
    // Measured: 5.4e-6 at rtol 1e-6, 2.5e-6 at 1e-8 (a global error over 20 s of a
    // limit cycle, where the phase error accumulates).
    for (rtol, bound) in [(1e-6, 5e-5), (1e-8, 1e-5)] {
        let x = van_der_pol(rtol);
        let error = (x[0] - tight[0]).abs().max((x[1] - tight[1]).abs());
        assert!(
            error < bound,
            "rtol {rtol}: {x:?} vs {tight:?}, error {error}"
        );
    }
}

#[test]
fn a_stiff_linear_system_is_accurate() {
    let mut solver = cvode(2, 0, 1e-8);
    solver.reset(0.0, &[2.0, 0.0]).unwrap();
    for t in [0.001, 0.01, 0.1, 1.0, 10.0] {
        solver.integrate_to(&mut StiffLinear, t).unwrap();
        let exact = StiffLinear::exact(t);
        for (i, (x, exact)) in solver.state().iter().zip(exact).enumerate() {
            let error = (x - exact).abs();
            assert!(
                error < 1e-6 * exact.abs().max(1e-2),
                "t {t}, x{i}: error {error}"
            );
        }
    }
    // BDF does not creep along at the fast time scale once it has decayed.
    assert!(solver.stats().steps < 600, "{:?}", solver.stats());
}

#[test]
fn the_bounce_is_located_to_a_microsecond() {
    let mut solver = cvode(2, 1, 1e-8);
    let mut ball = Ball::new();
    solver.reset(0.0, &[1.0, 0.0]).unwrap();
    let outcome = solver.integrate_to(&mut ball, 3.0).unwrap();
    let Outcome::StateEvent { time, crossings } = outcome else {
        panic!("no bounce: {outcome:?}");
    };
    assert!(
        (time - fall_time(1.0)).abs() < 1e-6,
        "{time} vs {}",
        fall_time(1.0)
    );
    assert_eq!(
        crossings,
        vec![Crossing {
            indicator: 0,
            direction: Direction::Falling
        }]
    );
    assert_eq!(solver.time(), time);
    assert!(solver.state()[0].abs() < 1e-7, "{:?}", solver.state());
    assert!((solver.state()[1] + (2.0 * G).sqrt()).abs() < 1e-6);
    // CVODE never stepped past the stop time.
    assert!(ball.max_t <= 3.0);
    assert!(solver.stats().root_evals > 0);
}

#[test]
fn rising_and_falling_roots_are_told_apart() {
    let mut solver = cvode(2, 2, 1e-8);
    let mut ball = Ball {
        watch_half: true,
        ..Ball::new()
    };
    solver.reset(0.0, &[1.0, 0.0]).unwrap();
    let first = solver.integrate_to(&mut ball, 3.0).unwrap();
    assert!((first.time() - fall_time(0.5)).abs() < 1e-6, "{first:?}");
    assert_eq!(
        first,
        Outcome::StateEvent {
            time: first.time(),
            crossings: vec![Crossing {
                indicator: 1,
                direction: Direction::Rising
            }]
        }
    );
    // No reset: CVODE goes on from the root.
    let second = solver.integrate_to(&mut ball, 3.0).unwrap();
    assert!((second.time() - fall_time(1.0)).abs() < 1e-6, "{second:?}");
    assert_eq!(
        second,
        Outcome::StateEvent {
            time: second.time(),
            crossings: vec![Crossing {
                indicator: 0,
                direction: Direction::Falling
            }]
        }
    );
}

#[test]
fn the_ball_bounces_again_after_a_reset() {
    let mut solver = cvode(2, 1, 1e-8);
    let mut ball = Ball::new();
    solver.reset(0.0, &[1.0, 0.0]).unwrap();
    let mut t = solver.integrate_to(&mut ball, 10.0).unwrap().time();
    let mut v = -(2.0 * G).sqrt();
    for bounce in 1..=4 {
        assert!(solver.state()[1] - v < 1e-6);
        v *= -0.7;
        // The event's new state: on the ground (exactly), going up.
        solver.reset(t, &[0.0, v]).unwrap();
        let outcome = solver.integrate_to(&mut ball, 10.0).unwrap();
        assert!(outcome.is_state_event(), "bounce {bounce}: {outcome:?}");
        let flight = 2.0 * v / G;
        assert!(
            (outcome.time() - t - flight).abs() < 1e-6,
            "bounce {bounce}: {} after {t}, expected a flight of {flight}",
            outcome.time()
        );
        t = outcome.time();
        v = -v;
    }
    assert_eq!(solver.stats().resets, 5);
}

#[test]
fn the_system_is_never_evaluated_past_t_stop() {
    let mut solver = cvode(2, 1, 1e-6);
    let mut ball = Ball::new();
    solver.reset(0.0, &[1.0, 0.0]).unwrap();
    for k in 1..=40 {
        let t_stop = 0.01 * k as f64;
        let outcome = solver.integrate_to(&mut ball, t_stop).unwrap();
        assert_eq!(outcome, Outcome::Reached { time: t_stop });
        assert!(
            ball.max_t <= t_stop,
            "evaluated at {} for a stop at {t_stop}",
            ball.max_t
        );
    }
}

#[test]
fn a_system_without_states_still_has_its_indicators_watched() {
    let mut solver = Cvode::new(0, 1, &CvodeOptions::new(1e-6, vec![])).unwrap();
    solver.reset(0.0, &[]).unwrap();
    let outcome = solver.integrate_to(&mut Clock { at: 0.5 }, 1.0).unwrap();
    assert!((outcome.time() - 0.5).abs() < 1e-9, "{outcome:?}");
    assert!(
        matches!(&outcome, Outcome::StateEvent { crossings, .. } if crossings[0].direction == Direction::Rising)
    );
    assert!(solver.state().is_empty());
    assert_eq!(solver.stats().rhs_evals, 0);
}

fn run(fault: Fault, from: f64) -> SolveError<ModelError> {
    common::run_faulty(&mut cvode(2, 1, 1e-6), fault, from)
}

#[test]
fn a_nan_derivative_is_an_error_naming_the_state_and_time() {
    let err = run(Fault::NanDerivative, 0.5);
    assert!(
        matches!(err, SolveError::NonFiniteDerivative { index: 1, t, value } if value.is_nan() && (0.5..=10.0).contains(&t)),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .starts_with("the derivative of state 1 is NaN at t = "),
        "{err}"
    );
}

#[test]
fn errors_of_the_system_come_back_as_they_were() {
    let err = run(Fault::DerivativeError, 0.2);
    assert!(
        matches!(&err, SolveError::System { callback: Callback::Derivatives, source, t } if source.0.starts_with("no derivatives at") && *t >= 0.2),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("model error: no derivatives at"),
        "{err}"
    );
}

#[test]
fn faults_of_the_system_are_errors_and_panics_do_not_cross_into_c() {
    common::faults_are_errors(run);
}

#[test]
fn the_solver_can_be_restarted_after_a_failure() {
    let mut solver = cvode(2, 1, 1e-6);
    solver.reset(0.0, &[1.0, 1.0]).unwrap();
    let mut faulty = Faulty {
        fault: Fault::DerivativeError,
        from: 0.5,
    };
    assert!(solver.integrate_to(&mut faulty, 1.0).is_err());
    faulty.from = f64::INFINITY;
    solver.reset(0.0, &[1.0, 1.0]).unwrap();
    solver.integrate_to(&mut faulty, 1.0).unwrap();
    assert!((solver.state()[0] - (-1.0f64).exp()).abs() < 1e-5);
}

#[test]
fn too_much_work_is_an_error_with_cvodes_name_and_message() {
    let options = CvodeOptions::new(1e-10, vec![1e-10; 2]).with_max_steps(5);
    let mut solver = Cvode::new(2, 0, &options).unwrap();
    solver.reset(0.0, &[2.0, 0.0]).unwrap();
    let err = solver
        .integrate_to(&mut VanDerPol { mu: 1.0 }, 20.0)
        .unwrap_err();
    let SolveError::Cvode {
        flag,
        name,
        t,
        message,
    } = &err
    else {
        panic!("{err:?}");
    };
    assert_eq!(*flag, -1);
    assert_eq!(name, "CV_TOO_MUCH_WORK");
    assert!(*t > 0.0 && *t < 20.0);
    let message = message.as_deref().unwrap_or_default();
    assert!(message.contains("mxstep"), "{message}");
    assert!(err.to_string().starts_with("CVODE failed at t = "), "{err}");
}

#[test]
fn max_step_bounds_the_steps() {
    let options = CvodeOptions::new(1e-6, vec![1e-6]).with_max_step(0.01);
    let mut solver = Cvode::new(1, 0, &options).unwrap();
    solver.reset(0.0, &[1.0]).unwrap();
    solver.integrate_to(&mut Decay, 1.0).unwrap();
    assert!(solver.stats().steps >= 100, "{:?}", solver.stats());
}

#[test]
fn bad_options_are_refused() {
    let new = |rtol: f64, atol: Vec<f64>| Cvode::new(2, 0, &CvodeOptions::new(rtol, atol));
    for rtol in [0.0, -1e-6, f64::NAN, f64::INFINITY] {
        let err = new(rtol, vec![1e-6; 2]).unwrap_err();
        assert!(matches!(err, SetupError::RelativeTolerance(_)), "{err:?}");
        assert!(err.to_string().contains("relative tolerance"), "{err}");
    }
    for bad in [0.0, -1e-6, f64::NAN] {
        let err = new(1e-6, vec![1e-6, bad]).unwrap_err();
        assert!(
            matches!(err, SetupError::AbsoluteTolerance { index: 1, .. }),
            "{err:?}"
        );
    }
    assert_eq!(
        new(1e-6, vec![1e-6]).unwrap_err(),
        SetupError::AbsoluteToleranceCount { states: 2, got: 1 }
    );
    for h in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        let options = CvodeOptions::new(1e-6, vec![1e-6; 2]).with_max_step(h);
        let err = Cvode::new(2, 0, &options).unwrap_err();
        assert!(matches!(err, SetupError::MaxStep(_)), "{err:?}");
        assert!(err.to_string().contains("maximum step"), "{err}");
    }
    let options = CvodeOptions::new(1e-6, vec![1e-6; 2]).with_max_steps(0);
    assert_eq!(
        Cvode::new(2, 0, &options).unwrap_err(),
        SetupError::MaxSteps
    );
}

#[test]
fn tolerances_from_nominals_are_fmusims() {
    let options = CvodeOptions::from_nominals(1e-4, &[1.0, -20.0, 0.5]);
    assert_eq!(options.atol, vec![1e-4, 20.0 * 1e-4, 0.5 * 1e-4]);
    assert_eq!(options.max_step, None);
    assert_eq!(options.max_steps, 500);
}

#[test]
fn absolute_tolerances_can_change_between_calls() {
    let mut solver = cvode(1, 0, 1e-4);
    solver.reset(0.0, &[1.0]).unwrap();
    solver.integrate_to(&mut Decay, 1.0).unwrap();
    let loose = solver.stats().steps;
    assert_eq!(
        solver.set_absolute_tolerances(&[0.0]),
        Err(SetupError::AbsoluteTolerance {
            index: 0,
            value: 0.0
        })
    );
    assert_eq!(
        solver.set_absolute_tolerances(&[1e-4, 1e-4]),
        Err(SetupError::AbsoluteToleranceCount { states: 1, got: 2 })
    );
    solver.set_absolute_tolerances(&[1e-12]).unwrap();
    solver.reset(0.0, &[1.0]).unwrap();
    solver.integrate_to(&mut Decay, 1.0).unwrap();
    // rtol 1e-4 still rules near x = 1, but atol 1e-12 asks for more steps.
    assert!(
        solver.stats().steps - loose > loose,
        "{loose} then {:?}",
        solver.stats()
    );
}

#[test]
fn bad_starts_and_stops_are_refused() {
    let mut solver = cvode(1, 0, 1e-6);
    assert!(matches!(
        solver.integrate_to(&mut Decay, 1.0),
        Err(SolveError::NotStarted)
    ));
    assert_eq!(
        solver.reset(0.0, &[]),
        Err(SetupError::StateLength { states: 1, got: 0 })
    );
    assert!(matches!(
        solver.reset(0.0, &[f64::INFINITY]),
        Err(SetupError::NonFiniteState { index: 0, .. })
    ));
    solver.reset(1.0, &[1.0]).unwrap();
    assert!(matches!(
        solver.integrate_to(&mut Decay, 0.0),
        Err(SolveError::StopTime { .. })
    ));
    assert_eq!(
        solver.integrate_to(&mut Decay, 1.0).unwrap(),
        Outcome::Reached { time: 1.0 }
    );
    assert!(matches!(
        solver.integrate_to(&mut Ball::new(), 2.0),
        Err(SolveError::Size { .. })
    ));
}

#[test]
fn counters_add_up_over_resets() {
    let mut solver = cvode(2, 1, 1e-8);
    let mut ball = Ball::new();
    solver.reset(0.0, &[1.0, 0.0]).unwrap();
    solver.integrate_to(&mut ball, 3.0).unwrap();
    let first = solver.stats();
    assert!(first.steps > 0 && first.rhs_evals > first.steps && first.root_evals > 0);
    assert!(first.jacobian_evals > 0);
    solver.reset(solver.time(), &[0.0, 3.0]).unwrap();
    solver.integrate_to(&mut ball, 3.0).unwrap();
    let both = solver.stats();
    assert!(both.steps > first.steps);
    assert!(both.rhs_evals > first.rhs_evals);
    assert!(both.root_evals > first.root_evals);
    assert_eq!(both.resets, 2);
}

#[test]
fn many_solvers_are_made_and_dropped() {
    // Each owns a SUNDIALS context, vectors, a matrix and a linear solver: under
    // valgrind this shows that Drop frees them all.
    for _ in 0..200 {
        let mut solver = cvode(2, 1, 1e-6);
        solver.reset(0.0, &[1.0, 0.0]).unwrap();
        solver.integrate_to(&mut Ball::new(), 0.1).unwrap();
    }
    // And one dropped half-made: refused options never reach SUNDIALS.
    assert!(Cvode::new(1, 0, &CvodeOptions::new(-1.0, vec![1.0])).is_err());
}

/// A system whose derivatives fail recoverably is not a thing here: every failure is
/// final. This checks that a failure inside the Jacobian's difference quotients (a
/// trial state, not one on the solution) is reported too.
#[test]
fn a_failure_at_a_trial_state_is_reported() {
    struct Fragile;
    impl OdeSystem for Fragile {
        type Error = ModelError;
        fn states(&self) -> usize {
            1
        }
        fn event_indicators(&self) -> usize {
            0
        }
        fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
            // Fine on the solution (x = 1 - t/10 > 0.5 up to t = 5), NaN below 0.5.
            dx[0] = if x[0] >= 0.5 { -0.1 } else { f64::NAN };
            Ok(())
        }
        fn indicators(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<(), ModelError> {
            unreachable!()
        }
    }
    let mut solver = cvode(1, 0, 1e-6);
    solver.reset(0.0, &[1.0]).unwrap();
    match solver.integrate_to(&mut Fragile, 10.0) {
        Err(SolveError::NonFiniteDerivative { index: 0, .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_solver_can_move_to_another_thread() {
    fn send<T: Send>(_: &T) {}
    let mut solver = cvode(1, 0, 1e-8);
    send(&solver);
    let solver = std::thread::spawn(move || {
        solver.reset(0.0, &[1.0]).unwrap();
        solver.integrate_to(&mut Decay, 1.0).unwrap();
        solver
    })
    .join()
    .unwrap();
    assert!((solver.state()[0] - (-1.0f64).exp()).abs() < 1e-6);
}
