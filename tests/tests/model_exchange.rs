//! The plant as a Model Exchange FMU (issue 5), through the C ABI: the state machine
//! Instantiated → InitializationMode → EventMode ⇄ ContinuousTimeMode → Terminated, the
//! continuous states and their derivatives against the documented equations, an
//! integration driven by the importer that matches the Co-Simulation run, and every
//! refusal.

use fmu_tests::reference::Plant;
use fmu_tests::*;
use std::ptr::null_mut;

const H: f64 = 0.02;

/// A Model Exchange plant with `theta0` and `u`, initialized, in Event Mode.
fn me_plant<'a>(api: &'a Fmi2Api, fmu: &Fmu, name: &str, theta0: f64, u: f64) -> Instance<'a> {
    let me = Instance::model_exchange(api, fmu, name);
    enter_initialization(&me, fmu, theta0, u);
    assert_ok(
        &me,
        "fmi2ExitInitializationMode",
        me.exit_initialization_mode(),
    );
    me
}

/// Sets up the experiment on `me` and enters Initialization Mode with `theta0` and `u`.
fn enter_initialization(me: &Instance, fmu: &Fmu, theta0: f64, u: f64) {
    assert_ok(
        me,
        "fmi2SetupExperiment",
        me.setup_experiment(0.0, Some(1.0)),
    );
    assert_ok(
        me,
        "fmi2EnterInitializationMode",
        me.enter_initialization_mode(),
    );
    assert_ok(
        me,
        "fmi2SetReal(theta0, u)",
        me.set_real(&[fmu.vr("theta0"), fmu.vr("u")], &[theta0, u]),
    );
}

/// One event iteration, as FMPy does it: fmi2NewDiscreteStates until nothing is
/// needed (once here), then fmi2EnterContinuousTimeMode.
fn event_iteration(me: &Instance) {
    let (status, info) = me.new_discrete_states();
    assert_ok(me, "fmi2NewDiscreteStates", status);
    assert_eq!(
        (
            info.newDiscreteStatesNeeded,
            info.terminateSimulation,
            info.nominalsOfContinuousStatesChanged,
            info.valuesOfContinuousStatesChanged,
            info.nextEventTimeDefined,
        ),
        (FMI2_FALSE, FMI2_FALSE, FMI2_FALSE, FMI2_FALSE, FMI2_FALSE),
        "no discrete states, no events: {info:?}"
    );
    assert_ok(
        me,
        "fmi2EnterContinuousTimeMode",
        me.enter_continuous_time_mode(),
    );
}

/// Makes each call in turn, requiring fmi2Error and a message naming the call and
/// every needle.
#[track_caller]
fn refuse_each(instance: &Instance, calls: &[(&str, &dyn Fn() -> fmi2Status)], needles: &[&str]) {
    for (call, f) in calls {
        let status = f();
        let mut all = vec![*call];
        all.extend_from_slice(needles);
        assert_rejected(instance, call, status, &all);
    }
}

fn derivatives(me: &Instance) -> [f64; 4] {
    let (status, dx) = me.get_derivatives(4);
    assert_ok(me, "fmi2GetDerivatives", status);
    dx.try_into().expect("4 derivatives")
}

fn states(me: &Instance) -> [f64; 4] {
    let (status, x) = me.get_continuous_states(4);
    assert_ok(me, "fmi2GetContinuousStates", status);
    x.try_into().expect("4 states")
}

/// One classical Runge-Kutta step of the FMU's equations, driven through the Model
/// Exchange calls, ending with fmi2CompletedIntegratorStep.
fn rk4_step(me: &Instance, t: f64, x: [f64; 4], h: f64) -> [f64; 4] {
    let eval = |time: f64, xs: [f64; 4]| {
        assert_ok(me, "fmi2SetTime", me.set_time(time));
        assert_ok(me, "fmi2SetContinuousStates", me.set_continuous_states(&xs));
        derivatives(me)
    };
    let add = |a: [f64; 4], b: [f64; 4], s: f64| std::array::from_fn(|i| a[i] + s * b[i]);
    let k1 = eval(t, x);
    let k2 = eval(t + h / 2.0, add(x, k1, h / 2.0));
    let k3 = eval(t + h / 2.0, add(x, k2, h / 2.0));
    let k4 = eval(t + h, add(x, k3, h));
    let next: [f64; 4] =
        std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    assert_ok(me, "fmi2SetTime", me.set_time(t + h));
    assert_ok(
        me,
        "fmi2SetContinuousStates",
        me.set_continuous_states(&next),
    );
    assert_eq!(
        me.completed_integrator_step(),
        (FMI2_OK, FMI2_FALSE, FMI2_FALSE),
        "no event, no termination after a step"
    );
    next
}

#[test]
fn model_exchange_happy_path_matches_the_equations_and_co_simulation() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let me = Instance::model_exchange(&api, &fmu, "me");
    // Nominals may be asked for before initialization.
    assert_eq!(me.get_nominals(4), (FMI2_OK, vec![1.0; 4]));
    enter_initialization(&me, &fmu, 0.1, 1.0);
    assert_eq!(states(&me), [0.1, 0.0, 0.0, 0.0], "in Initialization Mode");
    assert_eq!(me.get_event_indicators(0).0, FMI2_OK);
    assert_ok(
        &me,
        "fmi2ExitInitializationMode",
        me.exit_initialization_mode(),
    );
    event_iteration(&me);

    // The derivatives are the documented equations, and the der(...) variables.
    let reference = Plant::TABLE_1;
    let der_vrs: Vec<u32> = ["der(theta)", "der(theta_dot)", "der(z)", "der(z_dot)"]
        .iter()
        .map(|n| fmu.vr(n))
        .collect();
    assert_eq!(der_vrs, [24, 25, 26, 27], "the value references of issue 5");
    for x in [
        [0.1, 0.0, 0.0, 0.0],
        [-0.7, 1.5, 0.3, -0.4],
        [1.2, -2.0, -0.5, 1.0],
    ] {
        for u in [0.0, 1.0, -4.5] {
            assert_ok(&me, "fmi2SetContinuousStates", me.set_continuous_states(&x));
            assert_ok(&me, "fmi2SetReal(u)", me.set_real(&[fmu.vr("u")], &[u]));
            let dx = derivatives(&me);
            let expected = reference.derivatives(x, u);
            for i in 0..4 {
                assert!(
                    (dx[i] - expected[i]).abs() <= 1e-12 * expected[i].abs().max(1.0),
                    "dx[{i}] at {x:?}, u = {u}: {} vs the equations' {}",
                    dx[i],
                    expected[i]
                );
            }
            let (status, via_get_real) = me.get_real(&der_vrs);
            assert_ok(&me, "fmi2GetReal(der)", status);
            assert_eq!(
                via_get_real, dx,
                "fmi2GetReal(der(...)) = fmi2GetDerivatives"
            );
            assert_eq!(states(&me), x);
            let (status, outputs) =
                me.get_real(&["theta", "theta_dot", "z", "z_dot"].map(|n| fmu.vr(n)));
            assert_ok(&me, "fmi2GetReal(states)", status);
            assert_eq!(outputs, x, "the outputs are the continuous states");
        }
    }

    // Integrate 1 s from theta0 = 0.1 with u = 1 V, then -1 V from 0.5 s (set in Event
    // Mode), with RK4 at 1 ms through the Model Exchange calls; the same run in
    // Co-Simulation gives the same trajectory at every communication point.
    let cs = Instance::new(&api, &fmu, "cs");
    assert_ok(
        &cs,
        "fmi2SetReal(theta0, u)",
        cs.set_real(&[fmu.vr("theta0"), fmu.vr("u")], &[0.1, 1.0]),
    );
    cs.initialize(0.0);
    let me = me_plant(&api, &fmu, "me run", 0.1, 1.0);
    event_iteration(&me);
    let mut x = states(&me);
    let mut reference_x = x;
    let (substeps, h) = (20, 1e-3);
    let (mut worst_cs, mut worst_reference) = (0.0_f64, 0.0_f64);
    for k in 0..50 {
        let t = k as f64 * H;
        if k == 25 {
            assert_ok(&me, "fmi2EnterEventMode", me.enter_event_mode());
            assert_ok(
                &me,
                "fmi2SetReal(u) in Event Mode",
                me.set_real(&[fmu.vr("u")], &[-1.0]),
            );
            event_iteration(&me);
            assert_ok(&cs, "fmi2SetReal(u)", cs.set_real(&[fmu.vr("u")], &[-1.0]));
        }
        let u = if k < 25 { 1.0 } else { -1.0 };
        for s in 0..substeps {
            x = rk4_step(&me, t + s as f64 * h, x, h);
            reference_x = reference.rk4(reference_x, u, h);
        }
        assert_ok(&cs, "fmi2DoStep", cs.do_step(t, H));
        let (status, y) = cs.get_real(&["theta", "theta_dot", "z", "z_dot"].map(|n| fmu.vr(n)));
        assert_ok(&cs, "fmi2GetReal", status);
        assert_eq!(states(&me), x);
        for i in [0, 2] {
            worst_cs = worst_cs.max((x[i] - y[i]).abs());
            worst_reference = worst_reference.max((x[i] - reference_x[i]).abs());
        }
    }
    eprintln!(
        "Model Exchange RK4 (1 ms) vs Co-Simulation (Dormand-Prince 5): max |error| of theta and z {worst_cs:.2e}; vs the equations integrated in the test: {worst_reference:.2e}"
    );
    assert!(worst_cs <= 1e-8, "ME vs CS: {worst_cs:e}");
    assert!(
        worst_reference <= 1e-12,
        "ME vs the equations: {worst_reference:e}"
    );
    assert!(
        x[0] < 0.0 && x[2] > 0.0,
        "the cart drove forward and tipped the pendulum back: {x:?}"
    );

    assert_ok(&me, "fmi2Terminate", me.terminate());
    // Still readable in Terminated.
    assert_eq!(states(&me), x);
    derivatives(&me);
    assert_eq!(me.get_nominals(4), (FMI2_OK, vec![1.0; 4]));
    assert_eq!(me.get_event_indicators(0).0, FMI2_OK);
    assert_ok(&me, "fmi2Reset", me.reset());
    assert_eq!(me.get_nominals(4), (FMI2_OK, vec![1.0; 4]));
    assert_rejected(
        &me,
        "fmi2GetContinuousStates after fmi2Reset",
        me.get_continuous_states(4).0,
        &["illegal call sequence", "Instantiated"],
    );
    // After the reset it is a Model Exchange instance again, with the start values.
    me.initialize(0.0);
    event_iteration(&me);
    assert_eq!(states(&me), [0.0; 4]);
    let log = me.free();
    assert!(
        log.is_empty(),
        "a clean run logs nothing: {:?}",
        log.records()
    );
}

#[test]
fn model_exchange_refusals_are_logged_and_change_nothing() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let me = Instance::model_exchange(&api, &fmu, "me");

    // --- Instantiated and Initialization Mode ---
    refuse_each(
        &me,
        &[
            ("fmi2SetTime", &|| me.set_time(0.0)),
            ("fmi2EnterEventMode", &|| me.enter_event_mode()),
            ("fmi2GetDerivatives", &|| me.get_derivatives(4).0),
            ("fmi2GetContinuousStates", &|| me.get_continuous_states(4).0),
            ("fmi2GetEventIndicators", &|| me.get_event_indicators(0).0),
            ("fmi2DoStep", &|| me.do_step(0.0, H)),
        ],
        &["illegal call sequence", "Instantiated"],
    );
    assert_ok(&me, "fmi2SetupExperiment", me.setup_experiment(0.0, None));
    assert_ok(
        &me,
        "fmi2EnterInitializationMode",
        me.enter_initialization_mode(),
    );
    refuse_each(
        &me,
        &[
            ("fmi2SetTime", &|| me.set_time(0.0)),
            ("fmi2EnterContinuousTimeMode", &|| {
                me.enter_continuous_time_mode()
            }),
            ("fmi2NewDiscreteStates", &|| me.new_discrete_states().0),
            ("fmi2GetDerivatives", &|| me.get_derivatives(4).0),
            ("fmi2GetNominalsOfContinuousStates", &|| {
                me.get_nominals(4).0
            }),
            ("fmi2DoStep", &|| me.do_step(0.0, H)),
        ],
        &["illegal call sequence", "InitializationMode"],
    );
    assert_ok(
        &me,
        "fmi2SetReal(theta0)",
        me.set_real(&[fmu.vr("theta0")], &[0.2]),
    );
    assert_ok(
        &me,
        "fmi2ExitInitializationMode",
        me.exit_initialization_mode(),
    );

    // --- Event Mode ---
    refuse_each(
        &me,
        &[
            ("fmi2SetContinuousStates", &|| {
                me.set_continuous_states(&[0.0; 4])
            }),
            ("fmi2CompletedIntegratorStep", &|| {
                me.completed_integrator_step().0
            }),
            ("fmi2ExitInitializationMode", &|| {
                me.exit_initialization_mode()
            }),
            ("fmi2DoStep", &|| me.do_step(0.0, H)),
            ("fmi2GetRealStatus", &|| {
                me.real_status(FMI2_LAST_SUCCESSFUL_TIME).0
            }),
        ],
        &["illegal call sequence", "EventMode"],
    );
    // SAFETY: a NULL event info, on purpose.
    let status = unsafe { (api.fmi2NewDiscreteStates)(me.c, null_mut()) };
    assert_rejected(
        &me,
        "fmi2NewDiscreteStates(NULL)",
        status,
        &["fmi2NewDiscreteStates", "NULL"],
    );
    assert_ok(
        &me,
        "fmi2EnterContinuousTimeMode",
        me.enter_continuous_time_mode(),
    );

    // --- Continuous-Time Mode ---
    let x = [0.2, -0.3, 0.05, 0.1];
    assert_ok(&me, "fmi2SetContinuousStates", me.set_continuous_states(&x));
    let dx = derivatives(&me);
    let unchanged = || {
        assert_eq!(states(&me), x, "a refused call changed the states");
        assert_eq!(
            derivatives(&me),
            dx,
            "a refused call changed the derivatives"
        );
    };
    for n in [0, 1, 3, 5] {
        let values = vec![0.5; n];
        assert_rejected(
            &me,
            &format!("fmi2SetContinuousStates(nx = {n})"),
            me.set_continuous_states(&values),
            &[
                "fmi2SetContinuousStates",
                &format!("nx is {n}, but the model has 4 continuous states"),
            ],
        );
        unchanged();
        refuse_each(
            &me,
            &[
                ("fmi2GetDerivatives", &|| me.get_derivatives(n).0),
                ("fmi2GetContinuousStates", &|| me.get_continuous_states(n).0),
                ("fmi2GetNominalsOfContinuousStates", &|| {
                    me.get_nominals(n).0
                }),
            ],
            &[&format!("nx is {n}")],
        );
    }
    for i in 0..4 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut values = x;
            values[i] = bad;
            assert_rejected(
                &me,
                &format!("fmi2SetContinuousStates with x[{i}] = {bad}"),
                me.set_continuous_states(&values),
                &["fmi2SetContinuousStates", &format!("x[{i}] must be finite")],
            );
            unchanged();
        }
    }
    // SAFETY: NULL arrays with nx = 4, on purpose.
    let status = unsafe { (api.fmi2SetContinuousStates)(me.c, std::ptr::null(), 4) };
    assert_rejected(
        &me,
        "fmi2SetContinuousStates(NULL, 4)",
        status,
        &["x is NULL"],
    );
    let status = unsafe { (api.fmi2GetDerivatives)(me.c, null_mut(), 4) };
    assert_rejected(&me, "fmi2GetDerivatives(NULL, 4)", status, &["NULL"]);
    let status = unsafe { (api.fmi2GetEventIndicators)(me.c, null_mut(), 0) };
    assert_ok(&me, "fmi2GetEventIndicators(NULL, 0)", status);
    for ni in [1, 4] {
        assert_rejected(
            &me,
            &format!("fmi2GetEventIndicators(ni = {ni})"),
            me.get_event_indicators(ni).0,
            &[&format!(
                "ni is {ni}, but the model has no event indicators"
            )],
        );
    }
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_rejected(
            &me,
            &format!("fmi2SetTime({bad})"),
            me.set_time(bad),
            &["fmi2SetTime", "time must be finite"],
        );
    }
    let mut flag = 0;
    // SAFETY: one NULL flag at a time, on purpose.
    let status =
        unsafe { (api.fmi2CompletedIntegratorStep)(me.c, FMI2_TRUE, null_mut(), &mut flag) };
    assert_rejected(
        &me,
        "fmi2CompletedIntegratorStep(NULL, ...)",
        status,
        &["must not be NULL"],
    );
    let status =
        unsafe { (api.fmi2CompletedIntegratorStep)(me.c, FMI2_TRUE, &mut flag, null_mut()) };
    assert_rejected(
        &me,
        "fmi2CompletedIntegratorStep(..., NULL)",
        status,
        &["must not be NULL"],
    );
    assert_rejected(
        &me,
        "a fixed parameter in Continuous-Time Mode",
        me.set_real(&[fmu.vr("theta0")], &[0.5]),
        &["theta0", "fixed parameter"],
    );
    unchanged();
    refuse_each(
        &me,
        &[
            ("fmi2NewDiscreteStates", &|| me.new_discrete_states().0),
            ("fmi2EnterContinuousTimeMode", &|| {
                me.enter_continuous_time_mode()
            }),
            ("fmi2DoStep", &|| me.do_step(0.0, H)),
            ("fmi2EnterInitializationMode", &|| {
                me.enter_initialization_mode()
            }),
        ],
        &["illegal call sequence", "ContinuousTimeMode"],
    );
    unchanged();
    // The input is settable and moves the derivatives.
    assert_ok(&me, "fmi2SetReal(u)", me.set_real(&[fmu.vr("u")], &[2.0]));
    assert_ne!(derivatives(&me)[3], dx[3]);
    assert_ok(&me, "fmi2Terminate", me.terminate());

    // --- Terminated ---
    refuse_each(
        &me,
        &[
            ("fmi2SetContinuousStates", &|| me.set_continuous_states(&x)),
            ("fmi2SetTime", &|| me.set_time(0.0)),
            ("fmi2EnterEventMode", &|| me.enter_event_mode()),
            ("fmi2Terminate", &|| me.terminate()),
        ],
        &["illegal call sequence", "Terminated"],
    );
    assert_eq!(states(&me), x);
}

/// The Co-Simulation functions belong to Co-Simulation instances: the FMI 2.0 Model
/// Exchange state machine (section 3.2.3) contains none of them, in any state, and the
/// export refuses the Model Exchange functions on a Co-Simulation instance with a
/// message (`model_exchange_functions_are_refused_on_a_co_simulation_instance`).
#[test]
fn co_simulation_functions_are_refused_on_a_model_exchange_instance() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let me = me_plant(&api, &fmu, "me", 0.1, 0.0);
    event_iteration(&me);
    let mut accepted = Vec::new();
    for state in ["EventMode", "Terminated"] {
        if state == "Terminated" {
            assert_ok(&me, "fmi2Terminate", me.terminate());
        }
        for &name in CO_SIMULATION_FUNCTIONS {
            // SAFETY: a live instance; plausible arguments.
            let status = unsafe { api.call_by_name(me.c, name) }.expect("a status");
            if status == FMI2_ERROR {
                assert_rejected(&me, name, status, &[name]);
            } else {
                me.log.take();
                accepted.push(format!(
                    "{name} in {state} returned {}",
                    status_name(status)
                ));
            }
        }
    }
    assert!(
        accepted.is_empty(),
        "Co-Simulation functions accepted on a Model Exchange instance: {accepted:?}"
    );
}

#[test]
fn model_exchange_functions_are_refused_on_a_co_simulation_instance() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let cs = Instance::new(&api, &fmu, "cs");
    assert_ok(&cs, "fmi2SetupExperiment", cs.setup_experiment(0.0, None));
    assert_ok(
        &cs,
        "fmi2EnterInitializationMode",
        cs.enter_initialization_mode(),
    );
    // Allowed in Initialization Mode by the state machine, refused for the instance kind.
    refuse_each(
        &cs,
        &[
            ("fmi2GetContinuousStates", &|| cs.get_continuous_states(4).0),
            ("fmi2GetEventIndicators", &|| cs.get_event_indicators(0).0),
        ],
        &["a Model Exchange function, but this instance was created for Co-Simulation"],
    );
    assert_ok(
        &cs,
        "fmi2ExitInitializationMode",
        cs.exit_initialization_mode(),
    );
    assert_ok(&cs, "fmi2DoStep", cs.do_step(0.0, H));
}
