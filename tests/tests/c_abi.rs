//! The packaged FMUs driven through their C ABI, as an importer drives them.
//!
//! Every test unpacks the `.fmu` from `target/fmu/`, `dlopen`s its binary and calls the
//! raw `fmi2*` function pointers; nothing of the FMUs' Rust crates is linked in.
//!
//! In the Windows build of these tests (cross-compiled, run under Wine by
//! `cargo xtask test`) the same tests load the DLLs of `target/dist/`, except the last
//! two, which read the ELF library with `nm` and `ldd`; `tests/dist.rs` checks the DLLs'
//! PE headers instead.

use fmu_tests::*;
use std::ffi::{CString, c_char};
#[cfg(target_os = "linux")]
use std::process::Command;
use std::ptr::{null, null_mut};

const BOTH: [&str; 2] = [PLANT, CONTROLLER];

fn c_string(text: &str) -> CString {
    CString::new(text).expect("no NUL")
}

// -----------------------------------------------------------------------------------------
// Loading
// -----------------------------------------------------------------------------------------

#[test]
fn both_fmus_bind_all_44_functions_and_report_fmi_2_0() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        assert_eq!(fmu.model_identifier, id);
        let api = fmu.load();
        // SAFETY: both return static NUL-terminated strings.
        let (version, platform) = unsafe {
            (
                std::ffi::CStr::from_ptr((api.fmi2GetVersion)()),
                std::ffi::CStr::from_ptr((api.fmi2GetTypesPlatform)()),
            )
        };
        assert_eq!(version.to_str(), Ok("2.0"));
        assert_eq!(platform.to_str(), Ok("default"));
        assert_eq!(all_function_names().len(), 44);
        api.unload().expect("dlclose");
    }
}

// -----------------------------------------------------------------------------------------
// Happy paths
// -----------------------------------------------------------------------------------------

#[test]
fn plant_falls_from_theta0_with_no_voltage() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let plant = Instance::new(&api, &fmu, "plant");
    let vr = |name| fmu.vr(name);
    let outputs = [
        vr("theta"),
        vr("theta_dot"),
        vr("z"),
        vr("z_dot"),
        vr("theta_enc"),
        vr("z_enc"),
    ];

    assert_ok(
        &plant,
        "fmi2SetupExperiment",
        plant.setup_experiment(0.0, Some(10.0)),
    );
    assert_ok(
        &plant,
        "fmi2EnterInitializationMode",
        plant.enter_initialization_mode(),
    );
    assert_ok(
        &plant,
        "fmi2SetReal(theta0)",
        plant.set_real(&[vr("theta0")], &[0.1]),
    );
    assert_ok(
        &plant,
        "fmi2ExitInitializationMode",
        plant.exit_initialization_mode(),
    );
    assert_ok(&plant, "fmi2SetReal(u)", plant.set_real(&[vr("u")], &[0.0]));

    let (status, x0) = plant.get_real(&outputs);
    assert_ok(&plant, "fmi2GetReal", status);
    assert_eq!(
        &x0[..4],
        &[0.1, 0.0, 0.0, 0.0],
        "the initial state is theta0 and rest"
    );
    let theta_resolution = plant.real(vr("theta_resolution"));
    let z_resolution = plant.real(vr("z_resolution"));
    assert_eq!(theta_resolution, std::f64::consts::TAU / 2500.0);
    assert_eq!(z_resolution, 0.00211);

    let h = 0.02;
    let mut previous = x0;
    for k in 0..25 {
        let t = k as f64 * h;
        assert_ok(&plant, "fmi2DoStep", plant.do_step(t, h));
        let (status, x) = plant.get_real(&outputs);
        assert_ok(&plant, "fmi2GetReal", status);
        let [theta, theta_dot, z, z_dot, theta_enc, z_enc] = x[..] else {
            unreachable!()
        };
        // Gravity tips the pendulum further: theta and its rate grow.
        assert!(
            theta > previous[0],
            "theta must grow: {theta} after {}",
            previous[0]
        );
        assert!(theta_dot > previous[1], "theta_dot must grow: {theta_dot}");
        // The reaction force of the falling pendulum pushes the cart the other way.
        assert!(
            z < 0.0 && z_dot < 0.0,
            "the cart recoils: z = {z}, z_dot = {z_dot}"
        );
        // Encoders truncate toward zero to whole counts.
        assert!(theta_enc <= theta && theta - theta_enc < theta_resolution);
        assert!(z_enc >= z && z_enc - z < z_resolution);
        assert!(
            ((theta_enc / theta_resolution).round() - theta_enc / theta_resolution).abs() < 1e-9
        );
        previous = x;
    }
    // After 0.5 s from 0.1 rad the pendulum is clearly falling but not yet horizontal.
    assert!(
        previous[0] > 0.2 && previous[0] < std::f64::consts::FRAC_PI_2,
        "theta(0.5 s) = {}",
        previous[0]
    );
    let (status, time) = plant.real_status(FMI2_LAST_SUCCESSFUL_TIME);
    assert_ok(&plant, "fmi2GetRealStatus", status);
    assert!((time - 0.5).abs() < 1e-12);

    assert_ok(&plant, "fmi2Terminate", plant.terminate());
    let log = plant.free();
    assert!(
        log.is_empty(),
        "a clean run logs nothing: {:?}",
        log.records()
    );
}

#[test]
fn plant_moves_forward_under_positive_voltage() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let plant = Instance::new(&api, &fmu, "plant");
    plant.initialize(0.0);
    assert_ok(
        &plant,
        "fmi2SetReal(u)",
        plant.set_real(&[fmu.vr("u")], &[1.0]),
    );
    for k in 0..10 {
        assert_ok(&plant, "fmi2DoStep", plant.do_step(k as f64 * 0.02, 0.02));
    }
    let z = plant.real(fmu.vr("z"));
    let z_dot = plant.real(fmu.vr("z_dot"));
    let theta = plant.real(fmu.vr("theta"));
    assert!(
        z > 0.0 && z_dot > 0.0,
        "u = 1 V drives the cart forward: z = {z}"
    );
    // Accelerating the cart forward tips the pendulum backward (negative theta).
    assert!(theta < 0.0, "theta = {theta}");
}

#[test]
fn an_overlong_plant_step_is_refused_at_once() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let plant = Instance::new(&api, &fmu, "plant");
    // No stopTime: only the integrator's sub-step budget stands between a huge step
    // and a call that never returns.
    plant.initialize(0.0);
    let started = std::time::Instant::now();
    assert_rejected(
        &plant,
        "fmi2DoStep(h = 1e300)",
        plant.do_step(0.0, 1e300),
        &["fmi2DoStep", "sub-steps", "integrator_step"],
    );
    assert!(
        started.elapsed().as_secs() < 5,
        "the refusal took {:?}",
        started.elapsed()
    );
    assert_ok(
        &plant,
        "fmi2DoStep after the refusal",
        plant.do_step(0.0, 0.02),
    );
}

/// The controller's parameters as read back through `fmi2GetReal`.
fn gains(fmu: &Fmu, controller: &Instance) -> [f64; 4] {
    let (status, kp) =
        controller.get_real(&[fmu.vr("kp1"), fmu.vr("kp2"), fmu.vr("kp3"), fmu.vr("kp4")]);
    assert_eq!(status, FMI2_OK);
    let scale = controller.real(fmu.vr("gain_scale"));
    [kp[0] * scale, kp[1] * scale, kp[2] * scale, kp[3] * scale]
}

#[test]
fn controller_computes_the_linear_law_from_backward_differences() {
    let fmu = Fmu::unpack(CONTROLLER);
    let api = fmu.load();
    let controller = Instance::new(&api, &fmu, "controller");
    let vr = |name| fmu.vr(name);
    assert_ok(
        &controller,
        "fmi2SetupExperiment",
        controller.setup_experiment(0.0, Some(10.0)),
    );
    assert_ok(
        &controller,
        "fmi2SetBoolean(nonlinear)",
        controller.set_boolean(&[vr("nonlinear")], &[FMI2_FALSE]),
    );
    assert_ok(
        &controller,
        "fmi2EnterInitializationMode",
        controller.enter_initialization_mode(),
    );
    assert_ok(
        &controller,
        "fmi2ExitInitializationMode",
        controller.exit_initialization_mode(),
    );
    let kp = gains(&fmu, &controller);
    assert_eq!(
        kp,
        [3.6542, 0.6098, 1.8022, 1.8692],
        "eq (29) gains are the defaults"
    );
    let period = controller.real(vr("sample_period"));
    assert_eq!(period, 0.02);

    let samples = [(0.05, 0.1), (0.06, 0.09), (0.04, 0.095), (-0.01, 0.12)];
    let mut previous: Option<(f64, f64)> = None;
    for (k, &(theta, z)) in samples.iter().enumerate() {
        assert_ok(
            &controller,
            "fmi2SetReal(theta, z)",
            controller.set_real(&[vr("theta"), vr("z")], &[theta, z]),
        );
        let (status, out) = controller.get_real(&[vr("u"), vr("theta_dot_est"), vr("z_dot_est")]);
        assert_ok(&controller, "fmi2GetReal(u)", status);
        let (theta_dot, z_dot) = match previous {
            None => (0.0, 0.0),
            Some((tp, zp)) => ((theta - tp) / period, (z - zp) / period),
        };
        if k == 0 {
            // The first sample has no rates: u = kp1 theta + kp3 z.
            assert_eq!((out[1], out[2]), (0.0, 0.0));
            assert!(
                (out[0] - (kp[0] * theta + kp[2] * z)).abs() < 1e-12,
                "u = {}",
                out[0]
            );
        }
        let expected = kp[0] * theta + kp[1] * theta_dot + kp[2] * z + kp[3] * z_dot;
        assert!(
            (out[1] - theta_dot).abs() < 1e-12 && (out[2] - z_dot).abs() < 1e-12,
            "rates {out:?}"
        );
        assert!(
            (out[0] - expected).abs() < 1e-12,
            "sample {k}: u = {} but the law gives {expected}",
            out[0]
        );
        assert_ok(
            &controller,
            "fmi2DoStep",
            controller.do_step(k as f64 * period, period),
        );
        previous = Some((theta, z));
    }
    assert_ok(&controller, "fmi2Terminate", controller.terminate());
    let log = controller.free();
    assert!(log.is_empty(), "{:?}", log.records());
}

#[test]
fn controller_computes_the_nonlinear_law_and_delays_by_one_sample() {
    let fmu = Fmu::unpack(CONTROLLER);
    let api = fmu.load();
    let vr = |name| fmu.vr(name);
    let samples = [(0.1, 0.0), (0.12, -0.01), (0.09, -0.015), (0.05, 0.0)];

    let run = |delay: i32| -> Vec<f64> {
        let controller = Instance::new(&api, &fmu, "controller");
        assert_ok(
            &controller,
            "fmi2SetInteger(delay_samples)",
            controller.set_integer(&[vr("delay_samples")], &[delay]),
        );
        controller.initialize(0.0);
        let kp = gains(&fmu, &controller);
        let beta = controller.real(vr("beta"));
        let g = controller.real(vr("g"));
        let period = controller.real(vr("sample_period"));
        let mut previous: Option<(f64, f64)> = None;
        let mut us = Vec::new();
        for (k, &(theta, z)) in samples.iter().enumerate() {
            assert_ok(
                &controller,
                "fmi2SetReal",
                controller.set_real(&[vr("theta"), vr("z")], &[theta, z]),
            );
            let u = controller.real(vr("u"));
            let (theta_dot, z_dot) = previous.map_or((0.0, 0.0), |(tp, zp)| {
                ((theta - tp) / period, (z - zp) / period)
            });
            let law = kp[2] * z
                + kp[3] * z_dot
                + (kp[0] * theta + kp[1] * theta_dot + (g * theta.sin() - g * theta) / beta)
                    / theta.cos();
            if delay == 0 {
                assert!(
                    (u - law).abs() < 1e-12,
                    "sample {k}: u = {u}, the nonlinear law gives {law}"
                );
            }
            us.push(u);
            assert_ok(
                &controller,
                "fmi2DoStep",
                controller.do_step(k as f64 * period, period),
            );
            previous = Some((theta, z));
        }
        us
    };
    let immediate = run(0);
    let delayed = run(1);
    assert_eq!(
        delayed[0], 0.0,
        "with one sample of delay nothing has arrived at k = 0"
    );
    for k in 1..samples.len() {
        assert_eq!(
            delayed[k].to_bits(),
            immediate[k - 1].to_bits(),
            "delayed u at sample {k}"
        );
    }
}

// -----------------------------------------------------------------------------------------
// Rejected calls
// -----------------------------------------------------------------------------------------

/// Names of variables with particular roles in each FMU.
struct Roles {
    input: &'static str,
    output: &'static str,
    fixed_real: &'static str,
    boolean: &'static str,
    integer: &'static str,
    /// A parameter with `min = 0`.
    non_negative: &'static str,
}

fn roles(id: &str) -> Roles {
    if id == PLANT {
        Roles {
            input: "u",
            output: "theta",
            fixed_real: "theta0",
            boolean: "coupled",
            integer: "integrator",
            non_negative: "theta_resolution",
        }
    } else {
        Roles {
            input: "theta",
            output: "u",
            fixed_real: "kp1",
            boolean: "nonlinear",
            integer: "delay_samples",
            non_negative: "u_limit",
        }
    }
}

/// Each rejected call on `probe` must leave it exactly like `twin`, which gets only the
/// legal calls: checked after every rejection by reading every variable of both (or, in
/// `Instantiated` where reading is illegal, by a legal empty `fmi2SetReal`).
#[test]
fn bad_calls_are_rejected_logged_and_change_nothing() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let r = roles(id);
        let vr = |name| fmu.vr(name);
        let probe = Instance::new(&api, &fmu, "probe");
        let twin = Instance::new(&api, &fmu, "twin");
        let unknown_vr = fmu.variables.len() as fmi2ValueReference + 7;
        let both = |f: &dyn Fn(&Instance) -> fmi2Status, call: &str| {
            assert_ok(&probe, call, f(&probe));
            assert_ok(&twin, call, f(&twin));
        };
        let still_instantiated =
            || assert_ok(&probe, "empty fmi2SetReal", probe.set_real(&[], &[]));
        let unchanged = || {
            assert_eq!(
                exact_snapshot(&fmu, &probe),
                exact_snapshot(&fmu, &twin),
                "{id}: a rejected call changed the instance"
            );
            probe.log.take();
        };

        // --- Instantiated ---
        assert_rejected(
            &probe,
            "fmi2DoStep before initialization",
            probe.do_step(0.0, 0.02),
            &["fmi2DoStep", "illegal call sequence", "Instantiated"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2GetReal in Instantiated",
            probe.get_real(&[vr(r.output)]).0,
            &["fmi2GetReal", "illegal call sequence", "Instantiated"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2ExitInitializationMode in Instantiated",
            probe.exit_initialization_mode(),
            &["fmi2ExitInitializationMode", "illegal call sequence"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2Terminate in Instantiated",
            probe.terminate(),
            &["fmi2Terminate", "illegal call sequence"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2GetRealStatus in Instantiated",
            probe.real_status(FMI2_LAST_SUCCESSFUL_TIME).0,
            &["fmi2GetRealStatus", "illegal call sequence"],
        );
        still_instantiated();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_rejected(
                &probe,
                "non-finite fmi2SetReal",
                probe.set_real(&[vr(r.input)], &[bad]),
                &[r.input, "finite"],
            );
            still_instantiated();
        }
        assert_rejected(
            &probe,
            "value below min",
            probe.set_real(&[vr(r.non_negative)], &[-1.0]),
            &[r.non_negative, "below its minimum"],
        );
        still_instantiated();
        // Both integers have the range min = 0 (the plant's integrator goes to 3, the
        // controller's delay to 1000).
        let integer_max = if id == PLANT { 3 } else { 1000 };
        for (bad, why) in [
            (-1, "below its minimum"),
            (integer_max + 1, "above its maximum"),
        ] {
            assert_rejected(
                &probe,
                &format!("{} = {bad}", r.integer),
                probe.set_integer(&[vr(r.integer)], &[bad]),
                &[r.integer, why, &bad.to_string()],
            );
            still_instantiated();
        }
        assert_rejected(
            &probe,
            "unknown value reference",
            probe.set_real(&[unknown_vr], &[1.0]),
            &["unknown value reference", &unknown_vr.to_string()],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2SetReal on a Boolean",
            probe.set_real(&[vr(r.boolean)], &[1.0]),
            &["fmi2SetReal", r.boolean, "Boolean", "not a Real"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2SetInteger on a Real",
            probe.set_integer(&[vr(r.fixed_real)], &[1]),
            &["fmi2SetInteger", "not an Integer"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "fmi2SetReal on an output",
            probe.set_real(&[vr(r.output)], &[0.5]),
            &["cannot set", r.output, "output"],
        );
        still_instantiated();
        // A valid element followed by an invalid one: nothing is applied.
        assert_rejected(
            &probe,
            "partly invalid fmi2SetReal",
            probe.set_real(&[vr(r.input), unknown_vr], &[0.25, 1.0]),
            &["unknown value reference"],
        );
        still_instantiated();
        // SAFETY (this and the raw calls below): NULL only where the test means it, and
        // every other pointer is valid for the length passed.
        let status = unsafe { (api.fmi2SetReal)(probe.c, null(), 1, [1.0].as_ptr()) };
        assert_rejected(
            &probe,
            "fmi2SetReal with vr NULL",
            status,
            &["fmi2SetReal", "vr is NULL"],
        );
        still_instantiated();
        let status = unsafe { (api.fmi2SetReal)(probe.c, [vr(r.input)].as_ptr(), 1, null()) };
        assert_rejected(
            &probe,
            "fmi2SetReal with value NULL",
            status,
            &["fmi2SetReal", "value is NULL"],
        );
        still_instantiated();
        assert_rejected(
            &probe,
            "unknown log category",
            probe.set_debug_logging(true, &["logNonsense"]),
            &["fmi2SetDebugLogging", "unknown log category", "logNonsense"],
        );
        still_instantiated();
        let status = unsafe { (api.fmi2SetDebugLogging)(probe.c, FMI2_TRUE, 2, null()) };
        assert_rejected(
            &probe,
            "fmi2SetDebugLogging with categories NULL",
            status,
            &["categories is NULL"],
        );
        still_instantiated();
        let status = unsafe {
            (api.fmi2SetDebugLogging)(probe.c, FMI2_TRUE, 1, [null::<c_char>()].as_ptr())
        };
        assert_rejected(
            &probe,
            "fmi2SetDebugLogging with a NULL category",
            status,
            &["category is NULL"],
        );
        still_instantiated();

        both(
            &|i| i.set_real(&[vr(r.input)], &[0.05]),
            "fmi2SetReal(input)",
        );
        both(
            &|i| i.setup_experiment(0.0, Some(1.0)),
            "fmi2SetupExperiment",
        );
        both(
            &|i| i.enter_initialization_mode(),
            "fmi2EnterInitializationMode",
        );
        unchanged();

        // --- InitializationMode ---
        assert_rejected(
            &probe,
            "fmi2DoStep in InitializationMode",
            probe.do_step(0.0, 0.02),
            &["fmi2DoStep", "illegal call sequence", "InitializationMode"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2SetupExperiment in InitializationMode",
            probe.setup_experiment(0.0, None),
            &["fmi2SetupExperiment", "illegal call sequence"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2EnterInitializationMode twice",
            probe.enter_initialization_mode(),
            &["fmi2EnterInitializationMode", "illegal call sequence"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2GetInteger on a Real",
            probe.get_integer(&[vr(r.output)]).0,
            &["fmi2GetInteger", r.output, "is a Real, not an Integer"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2GetBoolean on a Real",
            probe.get_boolean(&[vr(r.output)]).0,
            &["fmi2GetBoolean", "is a Real, not a Boolean"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2GetReal on an Integer",
            probe.get_real(&[vr(r.integer)]).0,
            &["fmi2GetReal", r.integer, "Integer, not a Real"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2GetReal of an unknown vr",
            probe.get_real(&[unknown_vr]).0,
            &["fmi2GetReal", "unknown value reference"],
        );
        unchanged();
        let mut out = [0.0_f64; 2];
        let status = unsafe { (api.fmi2GetReal)(probe.c, null(), 2, out.as_mut_ptr()) };
        assert_rejected(
            &probe,
            "fmi2GetReal with vr NULL",
            status,
            &["fmi2GetReal", "vr is NULL"],
        );
        unchanged();
        let status = unsafe { (api.fmi2GetReal)(probe.c, [vr(r.output)].as_ptr(), 1, null_mut()) };
        assert_rejected(
            &probe,
            "fmi2GetReal with value NULL",
            status,
            &["fmi2GetReal", "value is NULL"],
        );
        unchanged();
        let mut text: [fmi2String; 1] = [null()];
        let status =
            unsafe { (api.fmi2GetString)(probe.c, [vr(r.output)].as_ptr(), 1, text.as_mut_ptr()) };
        assert_rejected(
            &probe,
            "fmi2GetString on a Real",
            status,
            &["fmi2GetString", "not a String"],
        );
        assert!(
            text[0].is_null(),
            "a rejected fmi2GetString wrote its output"
        );
        unchanged();

        both(
            &|i| i.exit_initialization_mode(),
            "fmi2ExitInitializationMode",
        );
        unchanged();

        // --- StepComplete ---
        assert_rejected(
            &probe,
            "fmi2ExitInitializationMode twice",
            probe.exit_initialization_mode(),
            &[
                "fmi2ExitInitializationMode",
                "illegal call sequence",
                "StepComplete",
            ],
        );
        unchanged();
        assert_rejected(
            &probe,
            "fmi2SetupExperiment after initialization",
            probe.setup_experiment(0.0, None),
            &["fmi2SetupExperiment", "illegal call sequence"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "a fixed parameter after initialization",
            probe.set_real(&[vr(r.fixed_real)], &[0.3]),
            &[r.fixed_real, "fixed parameter"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "a fixed Boolean after initialization",
            probe.set_boolean(&[vr(r.boolean)], &[FMI2_FALSE]),
            &[r.boolean, "fixed parameter"],
        );
        unchanged();
        assert_rejected(
            &probe,
            "a fixed Integer after initialization",
            probe.set_integer(&[vr(r.integer)], &[1]),
            &[r.integer, "fixed parameter"],
        );
        unchanged();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_rejected(
                &probe,
                "non-finite input",
                probe.set_real(&[vr(r.input)], &[bad]),
                &["must be finite"],
            );
            unchanged();
        }
        for h in [0.0, -0.02, f64::NAN, f64::INFINITY] {
            assert_rejected(
                &probe,
                &format!("fmi2DoStep(h = {h})"),
                probe.do_step(0.0, h),
                &["fmi2DoStep", "communicationStepSize"],
            );
            unchanged();
        }
        for t in [0.5, f64::NAN] {
            assert_rejected(
                &probe,
                &format!("fmi2DoStep(t = {t})"),
                probe.do_step(t, 0.02),
                &["fmi2DoStep", "currentCommunicationPoint"],
            );
            unchanged();
        }
        assert_rejected(
            &probe,
            "fmi2DoStep beyond stopTime",
            probe.do_step(0.0, 2.0),
            &["fmi2DoStep", "stopTime"],
        );
        unchanged();
        if id == CONTROLLER {
            assert_rejected(
                &probe,
                "fmi2DoStep(h != sample_period)",
                probe.do_step(0.0, 0.01),
                &["fmi2DoStep", "sample_period"],
            );
            unchanged();
        }
        let mut value = 0.0;
        for kind in [FMI2_DO_STEP_STATUS, FMI2_TERMINATED, 99] {
            let status = unsafe { (api.fmi2GetRealStatus)(probe.c, kind, &mut value) };
            assert_rejected(
                &probe,
                &format!("fmi2GetRealStatus({kind})"),
                status,
                &["fmi2GetRealStatus"],
            );
        }
        let status =
            unsafe { (api.fmi2GetRealStatus)(probe.c, FMI2_LAST_SUCCESSFUL_TIME, null_mut()) };
        assert_rejected(
            &probe,
            "fmi2GetRealStatus with value NULL",
            status,
            &["value is NULL"],
        );
        let mut status_value = FMI2_OK;
        let status =
            unsafe { (api.fmi2GetStatus)(probe.c, FMI2_DO_STEP_STATUS, &mut status_value) };
        assert_rejected(
            &probe,
            "fmi2GetStatus",
            status,
            &["fmi2GetStatus", "not available"],
        );
        let mut flag = 0;
        let status = unsafe { (api.fmi2GetIntegerStatus)(probe.c, FMI2_DO_STEP_STATUS, &mut flag) };
        assert_rejected(
            &probe,
            "fmi2GetIntegerStatus",
            status,
            &["fmi2GetIntegerStatus"],
        );
        let status =
            unsafe { (api.fmi2GetBooleanStatus)(probe.c, FMI2_LAST_SUCCESSFUL_TIME, &mut flag) };
        assert_rejected(
            &probe,
            "fmi2GetBooleanStatus(fmi2LastSuccessfulTime)",
            status,
            &["fmi2GetBooleanStatus"],
        );
        unchanged();

        // The instance still steps, in lockstep with its twin.
        both(
            &|i| i.set_real(&[vr(r.input)], &[0.07]),
            "fmi2SetReal(input)",
        );
        for k in 0..5 {
            let t = k as f64 * 0.02;
            both(&|i| i.do_step(t, 0.02), "fmi2DoStep");
            unchanged();
        }
        both(&|i| i.terminate(), "fmi2Terminate");

        // --- Terminated ---
        assert_rejected(
            &probe,
            "fmi2DoStep after fmi2Terminate",
            probe.do_step(0.1, 0.02),
            &["fmi2DoStep", "illegal call sequence", "Terminated"],
        );
        assert_rejected(
            &probe,
            "fmi2SetReal after fmi2Terminate",
            probe.set_real(&[vr(r.input)], &[0.0]),
            &["fmi2SetReal", "illegal call sequence"],
        );
        assert_rejected(
            &probe,
            "fmi2Terminate twice",
            probe.terminate(),
            &["fmi2Terminate", "illegal call sequence"],
        );
        unchanged();
        let log = probe.free();
        for record in log.records() {
            record
                .text()
                .expect("every message is a safe printf format");
        }
        assert!(
            twin.free().is_empty(),
            "{id}: the twin made only legal calls and logged nothing"
        );
    }
}

#[test]
fn a_null_component_is_rejected_by_every_function() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        // A live instance in the same library must not be touched by the NULL calls.
        let bystander = Instance::new(&api, &fmu, "bystander");
        bystander.initialize(0.0);
        let before = exact_snapshot(&fmu, &bystander);
        let mut checked = 0;
        for name in all_function_names() {
            // SAFETY: a NULL component; every other argument is valid.
            if let Some(status) = unsafe { api.call_by_name(null_mut(), name) } {
                assert_eq!(
                    status,
                    FMI2_ERROR,
                    "{id}: {name}(NULL) returned {}",
                    status_name(status)
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 40, "every function with a component and a status");
        // SAFETY: fmi2FreeInstance(NULL) is a no-op per the standard.
        unsafe { (api.fmi2FreeInstance)(null_mut()) };
        assert_eq!(exact_snapshot(&fmu, &bystander), before);
        // With no component there is no logger to report to; nothing reached this one.
        assert!(bystander.log.is_empty(), "{:?}", bystander.log.records());
        assert_ok(&bystander, "fmi2DoStep", bystander.do_step(0.0, 0.02));
    }
}

/// What is still not provided logs why: the input and output derivatives, asynchronous
/// stepping and the String status on every instance, and every Model Exchange function
/// on a Co-Simulation instance (both FMUs; the controller has no Model Exchange at all,
/// see `fmi2_instantiate_refuses_bad_arguments_with_a_message`).
#[test]
fn unsupported_functions_log_why() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let instance = Instance::new(&api, &fmu, "unsupported");
        for phase in ["Instantiated", "StepComplete", "Terminated"] {
            match phase {
                "StepComplete" => instance.initialize(0.0),
                "Terminated" => assert_ok(&instance, "fmi2Terminate", instance.terminate()),
                _ => {}
            }
            for &name in UNSUPPORTED_FUNCTIONS.iter().chain(MODEL_EXCHANGE_FUNCTIONS) {
                // SAFETY: a live instance; these calls change nothing.
                let status = unsafe { api.call_by_name(instance.c, name) }.expect("has a status");
                let text = assert_rejected(&instance, name, status, &[name]);
                let illegal = text.contains("illegal call sequence");
                let why = if MODEL_EXCHANGE_FUNCTIONS.contains(&name) {
                    text.contains("a Model Exchange function, but this instance was created for Co-Simulation")
                } else if name == "fmi2GetStringStatus" {
                    text.contains("is not available")
                } else {
                    text.contains("not supported")
                };
                assert!(
                    why || illegal,
                    "{id}: {name} in {phase} does not say why: {text}"
                );
                if !illegal {
                    let reason = match name {
                        "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives" => {
                            "canInterpolateInputs is false and maxOutputDerivativeOrder is 0"
                        }
                        "fmi2CancelStep" => "fmi2DoStep always completes synchronously",
                        "fmi2GetStringStatus" => "completes every fmi2DoStep synchronously",
                        _ => "Co-Simulation",
                    };
                    assert!(text.contains(reason), "{id}: {name} in {phase}: {text}");
                }
            }
            match phase {
                "StepComplete" => assert_ok(&instance, "fmi2DoStep", instance.do_step(0.0, 0.02)),
                "Instantiated" => {
                    assert_ok(&instance, "empty fmi2SetReal", instance.set_real(&[], &[]))
                }
                _ => assert_ok(
                    &instance,
                    "fmi2GetReal",
                    instance.get_real(&[fmu.vr(roles(id).output)]).0,
                ),
            }
        }
    }
}

#[test]
fn fmi2_instantiate_refuses_bad_arguments_with_a_message() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let guid = c_string(&fmu.guid);
        let resources = c_string(&fmu.resource_location);
        let wrong_guid = c_string("{00000000-0000-0000-0000-000000000000}");
        let name = c_string("refused");
        let empty = c_string("");
        let mut cases: Vec<(&str, *const c_char, fmi2Type, *const c_char, &str)> = vec![
            (
                "a wrong GUID",
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                wrong_guid.as_ptr(),
                "GUID mismatch",
            ),
            (
                "a NULL GUID",
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                null(),
                "fmuGUID is NULL",
            ),
            (
                "an empty instance name",
                empty.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                "instanceName",
            ),
            (
                "a NULL instance name",
                null(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                "instanceName",
            ),
            (
                "an unknown fmuType",
                name.as_ptr(),
                7,
                guid.as_ptr(),
                "unknown fmuType 7",
            ),
        ];
        // The plant declares Model Exchange too; the controller is Co-Simulation only.
        if id == CONTROLLER {
            cases.push((
                "Model Exchange",
                name.as_ptr(),
                FMI2_MODEL_EXCHANGE,
                guid.as_ptr(),
                "NonlinearController does not support Model Exchange",
            ));
        }
        for (what, instance_name, fmu_type, guid_arg, needle) in cases {
            let log = LogBook::new();
            let callbacks = log.callbacks();
            // SAFETY: all strings are NUL-terminated or NULL on purpose.
            let c = unsafe {
                (api.fmi2Instantiate)(
                    instance_name,
                    fmu_type,
                    guid_arg,
                    resources.as_ptr(),
                    &*callbacks,
                    FMI2_FALSE,
                    FMI2_FALSE,
                )
            };
            let records = log.records();
            assert!(
                c.is_null(),
                "{id}: fmi2Instantiate with {what} returned an instance"
            );
            let texts: Vec<String> = records
                .iter()
                .map(|r| r.text().expect("printf-safe"))
                .collect();
            assert!(
                records
                    .iter()
                    .any(|r| r.status == FMI2_ERROR && r.category == "logStatusError")
                    && texts
                        .iter()
                        .any(|t| t.contains("fmi2Instantiate") && t.contains(needle)),
                "{id}: fmi2Instantiate with {what} did not log {needle:?}: {records:?}"
            );
        }
        // The right arguments still work after all that.
        let instance = Instance::new(&api, &fmu, "accepted");
        instance.initialize(0.0);
        assert_ok(&instance, "fmi2DoStep", instance.do_step(0.0, 0.02));
        if id == PLANT {
            // Model Exchange is accepted, silently, and initializes into Event Mode.
            let me = Instance::model_exchange(&api, &fmu, "accepted ME");
            me.initialize(0.0);
            assert_ok(
                &me,
                "fmi2EnterContinuousTimeMode",
                me.enter_continuous_time_mode(),
            );
            assert!(me.free().is_empty(), "a clean ME instance logs nothing");
        }
    }
}

#[test]
fn fmi2_instantiate_without_callbacks_or_logger_returns_null() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let guid = c_string(&fmu.guid);
        let resources = c_string(&fmu.resource_location);
        let name = c_string("no callbacks");
        let log = LogBook::new();
        let mut no_logger = *log.callbacks();
        no_logger.logger = None;
        for (what, functions) in [
            ("NULL functions", null::<fmi2CallbackFunctions>()),
            ("functions without a logger", &no_logger as *const _),
        ] {
            // SAFETY: valid strings; `functions` is NULL or a valid struct on purpose.
            let c = unsafe {
                (api.fmi2Instantiate)(
                    name.as_ptr(),
                    FMI2_CO_SIMULATION,
                    guid.as_ptr(),
                    resources.as_ptr(),
                    functions,
                    FMI2_FALSE,
                    FMI2_TRUE,
                )
            };
            assert!(
                c.is_null(),
                "{id}: fmi2Instantiate with {what} returned an instance"
            );
        }
        assert!(log.records().is_empty(), "{:?}", log.records());
        // A logger is all it takes.
        let instance = Instance::new(&api, &fmu, "with a logger");
        instance.initialize(0.0);
        assert_ok(&instance, "fmi2DoStep", instance.do_step(0.0, 0.02));
    }
}

// -----------------------------------------------------------------------------------------
// Discard and non-finite values
// -----------------------------------------------------------------------------------------

#[test]
fn a_non_finite_plant_state_is_discarded_and_reported() {
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let plant = Instance::new(&api, &fmu, "blow-up");
    let all_reals: Vec<fmi2ValueReference> = fmu
        .variables
        .iter()
        .filter(|v| v.var_type == VarType::Real)
        .map(|v| v.value_reference)
        .collect();
    assert_ok(
        &plant,
        "fmi2SetReal(theta0)",
        plant.set_real(&[fmu.vr("theta0")], &[0.1]),
    );
    plant.initialize(0.0);
    assert_ok(&plant, "fmi2DoStep", plant.do_step(0.0, 0.02));
    assert_ok(&plant, "fmi2DoStep", plant.do_step(0.02, 0.02));
    let (status, terminated) = plant.boolean_status(FMI2_TERMINATED);
    assert_eq!((status, terminated), (FMI2_OK, FMI2_FALSE));

    assert_ok(
        &plant,
        "fmi2SetReal(u = 1e300)",
        plant.set_real(&[fmu.vr("u")], &[1e300]),
    );
    // Every Real, including u and the state derivatives that depend on it, as the
    // failed step must leave them.
    let before = snapshot(&fmu, &plant).0;
    let status = plant.do_step(0.04, 1.0);
    let records = plant.log.take();
    assert_eq!(
        status,
        FMI2_DISCARD,
        "{}; log {records:?}",
        status_name(status)
    );
    assert!(
        records.iter().any(|r| r.status == FMI2_DISCARD
            && r.category == "logStatusDiscard"
            && r.text()
                .is_ok_and(|t| t.contains("fmi2DoStep") && t.contains("non-finite"))),
        "the discard is logged: {records:?}"
    );

    let (status, terminated) = plant.boolean_status(FMI2_TERMINATED);
    assert_eq!(
        (status, terminated),
        (FMI2_OK, FMI2_TRUE),
        "fmi2Terminated after fmi2Discard"
    );
    let (status, last) = plant.real_status(FMI2_LAST_SUCCESSFUL_TIME);
    assert_eq!(status, FMI2_OK);
    assert!(
        (last - 0.04).abs() < 1e-15,
        "fmi2LastSuccessfulTime = {last}, the failed step started at 0.04"
    );
    let theta = plant.real(fmu.vr("theta"));
    assert!(theta.is_finite());
    // The state from before the failed step is kept.
    let after = snapshot(&fmu, &plant).0;
    for (i, vr) in all_reals.iter().enumerate() {
        assert_eq!(
            after[i].to_bits(),
            before[i].to_bits(),
            "vr {vr} changed in the discarded step"
        );
    }
    assert_rejected(
        &plant,
        "fmi2DoStep after fmi2Discard",
        plant.do_step(0.04, 0.02),
        &["fmi2DoStep", "illegal call sequence", "StepFailed"],
    );
    assert_rejected(
        &plant,
        "fmi2SetReal after fmi2Discard",
        plant.set_real(&[fmu.vr("u")], &[0.0]),
        &["illegal call sequence"],
    );
    assert_ok(&plant, "fmi2Terminate after fmi2Discard", plant.terminate());
    let (status, terminated) = plant.boolean_status(FMI2_TERMINATED);
    assert_eq!((status, terminated), (FMI2_OK, FMI2_TRUE));
    snapshot(&fmu, &plant);

    // fmi2Reset clears it all.
    assert_ok(&plant, "fmi2Reset", plant.reset());
    plant.initialize(0.0);
    assert_ok(&plant, "fmi2DoStep", plant.do_step(0.0, 0.02));
    assert_eq!(plant.boolean_status(FMI2_TERMINATED), (FMI2_OK, FMI2_FALSE));
    assert_eq!(
        plant.real_status(FMI2_LAST_SUCCESSFUL_TIME),
        (FMI2_OK, 0.02)
    );
}

#[test]
fn get_real_never_returns_ok_with_a_non_finite_value() {
    // Plant: a finite but huge theta0 overflows the encoder reading theta_enc.
    let fmu = Fmu::unpack(PLANT);
    let api = fmu.load();
    let plant = Instance::new(&api, &fmu, "huge");
    assert_ok(
        &plant,
        "fmi2SetReal(theta0)",
        plant.set_real(&[fmu.vr("theta0")], &[1.7e308]),
    );
    assert_ok(
        &plant,
        "fmi2EnterInitializationMode",
        plant.enter_initialization_mode(),
    );
    assert_eq!(plant.real(fmu.vr("theta")), 1.7e308);
    let (status, values) = plant.get_real(&[fmu.vr("theta"), fmu.vr("theta_enc")]);
    assert_rejected(
        &plant,
        "fmi2GetReal(theta_enc) when it overflows",
        status,
        &["theta_enc", "not finite"],
    );
    assert!(
        values.iter().all(|v| v.is_finite() || v.is_nan()),
        "{values:?}"
    );

    // Controller: gains times a huge angle overflow u.
    let fmu = Fmu::unpack(CONTROLLER);
    let api = fmu.load();
    let controller = Instance::new(&api, &fmu, "huge");
    assert_ok(
        &controller,
        "fmi2SetBoolean",
        controller.set_boolean(&[fmu.vr("nonlinear")], &[FMI2_FALSE]),
    );
    assert_ok(
        &controller,
        "fmi2SetReal(gain_scale)",
        controller.set_real(&[fmu.vr("gain_scale")], &[1e300]),
    );
    controller.initialize(0.0);
    assert_ok(
        &controller,
        "fmi2SetReal(theta)",
        controller.set_real(&[fmu.vr("theta")], &[1e10]),
    );
    let (status, _) = controller.get_real(&[fmu.vr("u")]);
    assert_rejected(
        &controller,
        "fmi2GetReal(u) when it overflows",
        status,
        &["u", "not finite"],
    );
    // Back to a finite value: reading works again.
    assert_ok(
        &controller,
        "fmi2SetReal(theta)",
        controller.set_real(&[fmu.vr("theta")], &[0.0]),
    );
    assert_eq!(controller.real(fmu.vr("u")), 0.0);
}

// -----------------------------------------------------------------------------------------
// Reset and logging
// -----------------------------------------------------------------------------------------

/// A run with non-default parameters; returns every value after every step, exactly.
fn scripted_run(
    fmu: &Fmu,
    instance: &Instance,
) -> Vec<(Vec<u64>, Vec<fmi2Integer>, Vec<fmi2Boolean>)> {
    let vr = |name| fmu.vr(name);
    let mut trace = Vec::new();
    if fmu.model_identifier == PLANT {
        assert_eq!(
            instance.set_real(&[vr("theta0"), vr("z_dot0")], &[0.15, -0.2]),
            FMI2_OK
        );
        assert_eq!(
            instance.set_boolean(&[vr("coupled")], &[FMI2_FALSE]),
            FMI2_OK
        );
        assert_eq!(instance.set_integer(&[vr("integrator")], &[1]), FMI2_OK);
    } else {
        assert_eq!(
            instance.set_boolean(&[vr("nonlinear")], &[FMI2_FALSE]),
            FMI2_OK
        );
        assert_eq!(instance.set_integer(&[vr("delay_samples")], &[1]), FMI2_OK);
        assert_eq!(
            instance.set_real(&[vr("gain_scale"), vr("u_limit")], &[1.2, 0.3]),
            FMI2_OK
        );
    }
    instance.initialize(0.0);
    trace.push(exact_snapshot(fmu, instance));
    for k in 0..20 {
        let signal = (k as f64 * 0.7).sin() * 0.1;
        let input = if fmu.model_identifier == PLANT {
            "u"
        } else {
            "theta"
        };
        assert_eq!(instance.set_real(&[vr(input)], &[signal]), FMI2_OK);
        assert_eq!(instance.do_step(k as f64 * 0.02, 0.02), FMI2_OK);
        trace.push(exact_snapshot(fmu, instance));
    }
    trace
}

#[test]
fn reset_returns_to_the_start_values() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let fresh = Instance::new(&api, &fmu, "fresh");
        assert_eq!(fresh.enter_initialization_mode(), FMI2_OK);
        let start_values = exact_snapshot(&fmu, &fresh);

        let instance = Instance::new(&api, &fmu, "reset");
        let first = scripted_run(&fmu, &instance);
        assert_ok(&instance, "fmi2Reset", instance.reset());
        assert_rejected(
            &instance,
            "fmi2GetReal after fmi2Reset",
            instance.get_real(&[fmu.vr(roles(id).input)]).0,
            &["illegal call sequence", "Instantiated"],
        );
        assert_ok(
            &instance,
            "fmi2EnterInitializationMode",
            instance.enter_initialization_mode(),
        );
        assert_eq!(
            exact_snapshot(&fmu, &instance),
            start_values,
            "{id}: after fmi2Reset every variable has its start value"
        );
        for var in fmu
            .variables
            .iter()
            .filter(|v| v.is_settable() && v.var_type == VarType::Real)
        {
            assert_eq!(
                Some(instance.real(var.value_reference)),
                var.start_value(),
                "{id}: {} after reset",
                var.name
            );
        }
        // Reset from InitializationMode too, then the same run gives identical results.
        assert_ok(&instance, "fmi2Reset", instance.reset());
        let second = scripted_run(&fmu, &instance);
        assert_eq!(first, second, "{id}: the run after fmi2Reset differs");
        let from_fresh = scripted_run(&fmu, &Instance::new(&api, &fmu, "other"));
        assert_eq!(first, from_fresh, "{id}: a fresh instance's run differs");
        // Reset from Terminated.
        assert_eq!(instance.terminate(), FMI2_OK);
        assert_ok(&instance, "fmi2Reset", instance.reset());
        assert_eq!(scripted_run(&fmu, &instance), first);
    }
}

#[test]
fn debug_logging_switches_call_logging_on_and_off() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let calls = |log: &[LogRecord]| -> Vec<String> {
            log.iter()
                .filter(|r| r.category == "logCalls")
                .map(|r| {
                    assert_eq!(r.status, FMI2_OK, "{r:?}");
                    r.text().expect("printf-safe")
                })
                .collect()
        };

        let quiet = Instance::new(&api, &fmu, "quiet");
        quiet.initialize(0.0);
        assert_eq!(quiet.do_step(0.0, 0.02), FMI2_OK);
        assert!(
            calls(&quiet.log.take()).is_empty(),
            "{id}: logCalls is off unless asked for"
        );

        assert_ok(
            &quiet,
            "fmi2SetDebugLogging(on, logCalls)",
            quiet.set_debug_logging(true, &["logCalls"]),
        );
        assert_eq!(quiet.set_real(&[fmu.vr(roles(id).input)], &[0.01]), FMI2_OK);
        assert_eq!(quiet.do_step(0.02, 0.02), FMI2_OK);
        let logged = calls(&quiet.log.take());
        assert!(
            logged.iter().any(|t| t.starts_with("fmi2SetReal(")),
            "{id}: {logged:?}"
        );
        assert!(
            logged
                .iter()
                .any(|t| t.starts_with("fmi2DoStep(") && t.contains("0.02")),
            "{id}: {logged:?}"
        );

        assert_eq!(quiet.set_debug_logging(false, &["logCalls"]), FMI2_OK);
        assert_eq!(quiet.do_step(0.04, 0.02), FMI2_OK);
        assert!(quiet.log.take().is_empty(), "{id}: logCalls switched off");

        // Every category by an empty list; off by an empty list leaves the errors on.
        assert_eq!(quiet.set_debug_logging(true, &[]), FMI2_OK);
        assert_eq!(quiet.do_step(0.06, 0.02), FMI2_OK);
        assert!(!calls(&quiet.log.take()).is_empty());
        assert_eq!(quiet.set_debug_logging(false, &[]), FMI2_OK);
        assert_eq!(quiet.do_step(0.08, 0.02), FMI2_OK);
        assert!(quiet.log.take().is_empty());
        assert_rejected(
            &quiet,
            "a bad step with errors on",
            quiet.do_step(0.1, -1.0),
            &["communicationStepSize"],
        );

        // The status categories can be switched off and on by name.
        assert_eq!(quiet.set_debug_logging(false, &["logStatusError"]), FMI2_OK);
        assert_eq!(quiet.do_step(0.1, -1.0), FMI2_ERROR);
        assert!(
            quiet.log.take().is_empty(),
            "{id}: logStatusError switched off"
        );
        assert_eq!(quiet.set_debug_logging(true, &["logStatusError"]), FMI2_OK);
        assert_rejected(
            &quiet,
            "a bad step with errors back on",
            quiet.do_step(0.1, -1.0),
            &["communicationStepSize"],
        );

        // loggingOn = fmi2True at instantiation turns logCalls on from the start.
        let chatty = Instance::with_logging(&api, &fmu, "chatty", true);
        let logged = calls(&chatty.log.take());
        assert!(
            logged.iter().any(|t| t.starts_with("fmi2Instantiate(")),
            "{id}: {logged:?}"
        );
        chatty.initialize(0.0);
        let logged = calls(&chatty.log.take());
        for call in [
            "fmi2SetupExperiment(",
            "fmi2EnterInitializationMode()",
            "fmi2ExitInitializationMode()",
        ] {
            assert!(
                logged.iter().any(|t| t.starts_with(call)),
                "{id}: {call} missing from {logged:?}"
            );
        }
        let log = chatty.free();
        let logged = calls(&log.take());
        assert!(
            logged.iter().any(|t| t.starts_with("fmi2FreeInstance")),
            "{id}: {logged:?}"
        );
    }
}

#[test]
fn messages_with_percent_signs_are_escaped_printf_formats() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        // The instance name is a separate argument of the logger, not part of the format.
        let instance = Instance::new(&api, &fmu, "tank %s %n 100%");

        // An importer-supplied category name is quoted in the error message.
        let category = "log%sCalls%n 50%";
        assert_eq!(instance.set_debug_logging(true, &[category]), FMI2_ERROR);
        let records = instance.log.take();
        let record = records
            .iter()
            .find(|r| r.status == FMI2_ERROR)
            .unwrap_or_else(|| panic!("{id}: nothing logged: {records:?}"));
        assert_eq!(record.instance_name, "tank %s %n 100%");
        assert!(
            record.format.contains("log%%sCalls%%n 50%%"),
            "{id}: the format is {:?}",
            record.format
        );
        let text = record.text().expect("the format has no conversion but %%");
        assert!(
            text.contains(&format!("\"{category}\"")),
            "{id}: printf would print {text:?}"
        );

        // A GUID with printf conversions is quoted in the mismatch message.
        let log = LogBook::new();
        let callbacks = log.callbacks();
        let name = c_string("guid %d");
        let guid = c_string("{%s%s%n%%}");
        // SAFETY: valid strings and callbacks.
        let c = unsafe {
            (api.fmi2Instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                null(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(c.is_null());
        let records = log.records();
        assert_eq!(records.len(), 1, "{records:?}");
        assert_eq!(records[0].instance_name, "guid %d");
        assert!(
            records[0].format.contains("{%%s%%s%%n%%%%}"),
            "{:?}",
            records[0].format
        );
        assert!(
            records[0]
                .text()
                .expect("printf-safe")
                .contains("{%s%s%n%%}")
        );
    }
}

// -----------------------------------------------------------------------------------------
// Several instances
// -----------------------------------------------------------------------------------------

/// A plant run from `theta0` under a voltage sequence; the theta trace, exactly.
fn plant_trace(fmu: &Fmu, plant: &Instance, theta0: f64, steps: usize) -> Vec<u64> {
    assert_eq!(plant.set_real(&[fmu.vr("theta0")], &[theta0]), FMI2_OK);
    plant.initialize(0.0);
    (0..steps)
        .map(|k| {
            let u = 0.5 * (k as f64 * 0.1 + theta0).sin();
            assert_eq!(plant.set_real(&[fmu.vr("u")], &[u]), FMI2_OK);
            assert_eq!(plant.do_step(k as f64 * 0.02, 0.02), FMI2_OK);
            plant.real(fmu.vr("theta")).to_bits()
        })
        .collect()
}

/// A controller fed a measurement sequence derived from `offset`; the u trace, exactly.
fn controller_trace(fmu: &Fmu, controller: &Instance, offset: f64, steps: usize) -> Vec<u64> {
    controller.initialize(0.0);
    (0..steps)
        .map(|k| {
            let theta = 0.1 * (k as f64 * 0.05 + offset).sin();
            let z = 0.05 * (k as f64 * 0.03 - offset).cos();
            assert_eq!(
                controller.set_real(&[fmu.vr("theta"), fmu.vr("z")], &[theta, z]),
                FMI2_OK
            );
            let u = controller.real(fmu.vr("u"));
            assert_eq!(controller.do_step(k as f64 * 0.02, 0.02), FMI2_OK);
            u.to_bits()
        })
        .collect()
}

fn trace(fmu: &Fmu, instance: &Instance, parameter: f64, steps: usize) -> Vec<u64> {
    if fmu.model_identifier == PLANT {
        plant_trace(fmu, instance, parameter, steps)
    } else {
        controller_trace(fmu, instance, parameter, steps)
    }
}

#[test]
fn two_interleaved_instances_are_independent() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let alone_a = trace(&fmu, &Instance::new(&api, &fmu, "a"), 0.1, 50);
        let alone_b = trace(&fmu, &Instance::new(&api, &fmu, "b"), 0.2, 50);
        assert_ne!(alone_a, alone_b);

        let a = Instance::new(&api, &fmu, "a");
        let b = Instance::new(&api, &fmu, "b");
        let vr = |name| fmu.vr(name);
        let (mut trace_a, mut trace_b) = (Vec::new(), Vec::new());
        if id == PLANT {
            // Interleave every call: set, init and step a, then b, alternately.
            assert_eq!(a.set_real(&[vr("theta0")], &[0.1]), FMI2_OK);
            assert_eq!(b.set_real(&[vr("theta0")], &[0.2]), FMI2_OK);
            a.initialize(0.0);
            b.initialize(0.0);
            for k in 0..50 {
                for (inst, theta0, out) in [(&a, 0.1, &mut trace_a), (&b, 0.2, &mut trace_b)] {
                    let u = 0.5 * (k as f64 * 0.1 + theta0).sin();
                    assert_eq!(inst.set_real(&[vr("u")], &[u]), FMI2_OK);
                    assert_eq!(inst.do_step(k as f64 * 0.02, 0.02), FMI2_OK);
                    out.push(inst.real(vr("theta")).to_bits());
                }
            }
        } else {
            a.initialize(0.0);
            b.initialize(0.0);
            for k in 0..50 {
                for (inst, offset, out) in [(&a, 0.1, &mut trace_a), (&b, 0.2, &mut trace_b)] {
                    let theta = 0.1 * (k as f64 * 0.05 + offset).sin();
                    let z = 0.05 * (k as f64 * 0.03 - offset).cos();
                    assert_eq!(inst.set_real(&[vr("theta"), vr("z")], &[theta, z]), FMI2_OK);
                    out.push(inst.real(vr("u")).to_bits());
                    assert_eq!(inst.do_step(k as f64 * 0.02, 0.02), FMI2_OK);
                }
            }
        }
        assert_eq!(trace_a, alone_a, "{id}: instance a was disturbed by b");
        assert_eq!(trace_b, alone_b, "{id}: instance b was disturbed by a");

        // The same FMU loaded a second time (another dlopen of another copy) is independent too.
        let other_copy = Fmu::unpack_private(id);
        let other_api = other_copy.load();
        let c = Instance::new(&other_api, &other_copy, "c");
        assert_eq!(trace(&other_copy, &c, 0.1, 50), alone_a);
    }
}

#[test]
fn instances_step_in_parallel_threads() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let api = fmu.load();
        let parameters = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3];
        let steps = 300;
        let sequential: Vec<Vec<u64>> = parameters
            .iter()
            .map(|&p| trace(&fmu, &Instance::new(&api, &fmu, "sequential"), p, steps))
            .collect();
        let parallel: Vec<Vec<u64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = parameters
                .iter()
                .map(|&p| {
                    let instance = Instance::new(&api, &fmu, &format!("thread {p}"));
                    let fmu = &fmu;
                    scope.spawn(move || trace(fmu, &instance, p, steps))
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("thread"))
                .collect()
        });
        assert_eq!(
            parallel, sequential,
            "{id}: parallel instances disturbed each other"
        );
    }
}

#[test]
fn load_use_free_unload_100_times() {
    for id in BOTH {
        // A private copy: no other test has this file loaded, so every drop of the library
        // is its last dlclose.
        let fmu = Fmu::unpack_private(id);
        let mut results = Vec::new();
        for round in 0..100 {
            let api = fmu.load();
            let instance = Instance::new(&api, &fmu, &format!("round {round}"));
            results.push(trace(&fmu, &instance, 0.1, 5));
            let log = instance.free();
            assert!(log.is_empty(), "{:?}", log.records());
            api.unload()
                .unwrap_or_else(|e| panic!("{id}: round {round}: {e}"));
        }
        assert!(
            results.windows(2).all(|w| w[0] == w[1]),
            "{id}: results changed between loads"
        );
    }
}

// -----------------------------------------------------------------------------------------
// The binaries
// -----------------------------------------------------------------------------------------

#[cfg(target_os = "linux")]
fn run(program: &str, args: &[&std::ffi::OsStr]) -> String {
    let output = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {program}: {e}"));
    assert!(
        output.status.success(),
        "{program} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8 output")
}

#[test]
#[cfg(target_os = "linux")]
fn binaries_export_exactly_the_44_fmi2_functions() {
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let listing = run(
            "nm",
            &[
                "-D".as_ref(),
                "--defined-only".as_ref(),
                fmu.library_path.as_os_str(),
            ],
        );
        let mut symbols: Vec<&str> = listing
            .lines()
            .filter_map(|l| l.split_whitespace().last())
            .collect();
        symbols.sort_unstable();
        let foreign: Vec<&&str> = symbols.iter().filter(|s| !s.starts_with("fmi2")).collect();
        assert!(
            foreign.is_empty(),
            "{id} exports more than fmi2* symbols: {foreign:?}"
        );
        let mut expected = all_function_names();
        expected.sort_unstable();
        assert_eq!(
            symbols, expected,
            "{id}: the exported symbols are not the 44 FMI 2.0 functions"
        );
    }
}

#[test]
#[cfg(target_os = "linux")]
fn binaries_link_only_libc_libm_libgcc_s_and_the_loader() {
    let allowed = [
        "linux-vdso.so",
        "libc.so",
        "libm.so",
        "libgcc_s.so",
        "ld-linux",
    ];
    for id in BOTH {
        let fmu = Fmu::unpack(id);
        let listing = run("ldd", &[fmu.library_path.as_os_str()]);
        let libraries: Vec<&str> = listing
            .lines()
            .filter_map(|l| l.split_whitespace().next())
            .collect();
        assert!(!libraries.is_empty(), "ldd printed nothing for {id}");
        for library in libraries {
            let file = library.rsplit('/').next().unwrap_or(library);
            assert!(
                allowed.iter().any(|a| file.starts_with(a)),
                "{id} links {library}, beyond libc, libm, libgcc_s and the loader:\n{listing}"
            );
        }
    }
}
