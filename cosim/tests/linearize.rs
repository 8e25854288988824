//! `cosim linearize`: A, B, C, D from the FMUs' directional derivatives.

mod common;

use common::*;
use fmi_import::linearize::{Interface, Linearization};

/// `linearize` with the default opening options.
fn linearize(fmu: &std::path::Path, at: &[String]) -> fmi_import::Result<Linearization> {
    fmi_import::linearize::linearize(fmu, at, &fmi_import::OpenOptions::default())
}
use nalgebra::DMatrix;

/// Table 1 (MODEL.md), unrounded.
const M: f64 = 0.96;
const MP: f64 = 0.12;
const L: f64 = 0.26;
const J: f64 = 1.6e-3;
const C: f64 = 1.7e-3;
const F: f64 = 23.5;
const G: f64 = 24.7;
const GRAVITY: f64 = 9.8;

/// Eq (26): the decoupled cart's linearization at upright.
fn eq26() -> (DMatrix<f64>, DMatrix<f64>) {
    let a1 = MP * L / (J + MP * L * L);
    let a2 = 1.0 / (J + MP * L * L);
    let a3 = G / (M + MP); // beta
    let a4 = F / (M + MP); // alpha
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0,
            1.0,
            0.0,
            0.0,
            a1 * GRAVITY,
            -a2 * C,
            0.0,
            a1 * a4,
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            -a4,
        ],
    );
    let b = DMatrix::from_column_slice(4, 1, &[0.0, -a1 * a3, 0.0, a3]);
    (a, b)
}

fn assert_close(expected: &DMatrix<f64>, actual: &DMatrix<f64>, tolerance: f64, what: &str) {
    assert_eq!(expected.shape(), actual.shape(), "{what}");
    for i in 0..expected.nrows() {
        for j in 0..expected.ncols() {
            let (e, a) = (expected[(i, j)], actual[(i, j)]);
            assert!(
                (e - a).abs() <= tolerance,
                "{what}[{i}][{j}]: expected {e}, got {a}"
            );
        }
    }
}

#[test]
fn decoupled_plant_at_upright_is_eq_26() {
    let lin = linearize(&plant(), &["coupled=false".to_string()]).unwrap();
    assert_eq!(lin.interface, Interface::ModelExchange);
    assert_eq!(lin.states, ["theta", "theta_dot", "z", "z_dot"]);
    assert_eq!(
        lin.derivatives,
        ["der(theta)", "der(theta_dot)", "der(z)", "der(z_dot)"]
    );
    assert_eq!(lin.inputs, ["u"]);
    assert_eq!(
        lin.outputs,
        ["theta", "theta_dot", "z", "z_dot", "theta_enc", "z_enc"]
    );
    assert_eq!(lin.state_values, [0.0; 4]);
    let (a, b) = eq26();
    assert_close(&a, lin.a.as_ref().unwrap(), 1e-9, "A");
    assert_close(&b, lin.b.as_ref().unwrap(), 1e-9, "B");

    let expected = [5.5241, 0.0, -5.6991, -21.7593];
    assert_eq!(lin.eigenvalues.len(), 4);
    for (z, e) in lin.eigenvalues.iter().zip(expected) {
        assert!((z.re - e).abs() < 1e-4 && z.im.abs() < 1e-12, "{z} vs {e}");
    }

    // C: the states are outputs; the quantized encoders have derivative 0.
    let mut c = DMatrix::zeros(6, 4);
    for i in 0..4 {
        c[(i, i)] = 1.0;
    }
    assert_close(&c, lin.c.as_ref().unwrap(), 0.0, "C");
    assert_close(&DMatrix::zeros(6, 1), &lin.d, 0.0, "D");
}

#[test]
fn coupled_plant_differs_from_eq_26() {
    let lin = linearize(&plant(), &[]).unwrap();
    let a = lin.a.as_ref().unwrap();
    let (a26, _) = eq26();
    // The cart feels the pendulum: der(z_dot) depends on theta and theta_dot.
    assert!(a[(3, 0)].abs() > 0.1 && a[(3, 1)] != 0.0, "{a}");
    assert!((a[(1, 0)] - a26[(1, 0)]).abs() > 1.0, "{a}");
    // Still one integrator (z) and one unstable mode.
    let e = &lin.eigenvalues;
    assert!(
        e[0].re > 5.0 && e[1].re.abs() < 1e-9 && e[2].re < 0.0 && e[3].re < 0.0,
        "{e:?}"
    );
}

/// Central differences of fmi2GetDerivatives through a Model Exchange instance.
fn finite_difference_a(theta: f64, theta_dot: f64, u: f64) -> DMatrix<f64> {
    let fmu = harness::Fmu::open(&plant()).unwrap();
    let mut instance = fmu
        .instantiate("fd", harness::import::Interface::ModelExchange, false)
        .unwrap();
    instance
        .set_up_experiment(harness::import::Experiment::default())
        .unwrap();
    let (_, input) = fmu
        .model_description()
        .variable("u")
        .expect("the plant's input");
    instance
        .set_float64(&[input.value_reference], &[u])
        .unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    assert!(
        !instance
            .update_discrete_states()
            .unwrap()
            .new_discrete_states_needed
    );
    instance.enter_continuous_time_mode().unwrap();
    let x0 = [theta, theta_dot, 0.05, -0.1];
    let mut a = DMatrix::zeros(4, 4);
    for j in 0..4 {
        let h = 1e-6 * (1.0 + x0[j].abs());
        let mut dx = [[0.0; 4]; 2];
        for (side, sign) in [(0, 1.0), (1, -1.0)] {
            let mut x = x0;
            x[j] += sign * h;
            instance.set_continuous_states(&x).unwrap();
            instance.get_derivatives(&mut dx[side]).unwrap();
        }
        for i in 0..4 {
            a[(i, j)] = (dx[0][i] - dx[1][i]) / (2.0 * h);
        }
    }
    a
}

#[test]
fn analytic_a_matches_finite_differences_away_from_upright() {
    let (theta, theta_dot, u) = (0.4, -0.7, 1.5);
    let at: Vec<String> = [
        format!("theta={theta}"),
        format!("theta_dot={theta_dot}"),
        "z=0.05".to_string(),
        "z_dot=-0.1".to_string(),
        format!("u={u}"),
    ]
    .into();
    let lin = linearize(&plant(), &at).unwrap();
    assert_eq!(lin.state_values, [theta, theta_dot, 0.05, -0.1]);
    assert_eq!(lin.input_values, [u]);
    let fd = finite_difference_a(theta, theta_dot, u);
    let a = lin.a.unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let scale = 1.0 + a[(i, j)].abs();
            assert!(
                (a[(i, j)] - fd[(i, j)]).abs() < 1e-6 * scale,
                "A[{i}][{j}]: {} vs {}",
                a[(i, j)],
                fd[(i, j)]
            );
        }
    }
}

#[test]
fn co_simulation_only_gives_d() {
    let lin = linearize(&controller(), &["nonlinear=false".to_string()]).unwrap();
    assert_eq!(lin.interface, Interface::CoSimulation);
    assert!(lin.a.is_none() && lin.b.is_none() && lin.c.is_none());
    assert!(lin.eigenvalues.is_empty());
    assert_eq!(lin.inputs, ["theta", "z"]);
    assert_eq!(lin.outputs, ["u", "theta_dot_est", "z_dot_est"]);
    // At the first sample the rates are 0, so u = kp1 theta + kp3 z.
    assert_eq!(lin.d[(0, 0)], 3.6542);
    assert_eq!(lin.d[(0, 1)], 1.8022);
    assert!(
        lin.notes[0].contains("Co-Simulation only"),
        "{:?}",
        lin.notes
    );
    assert!(lin.text().contains("note: Co-Simulation only"));
}

#[test]
fn cli_prints_tables_and_json() {
    let o = cosim(&[
        "linearize",
        "target/fmu/InvertedPendulum.fmu",
        "--at",
        "coupled=false",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    for expected in [
        "linearized through Model Exchange",
        "operating point: coupled = false",
        "A = d(der x)/dx",
        "der(theta_dot)",
        "-21.759259",
        "eigenvalues of A:\n  5.524107\n  0\n  -5.699148\n  -21.759259\n",
    ] {
        assert!(text.contains(expected), "{expected:?} in\n{text}");
    }

    let o = cosim(&[
        "linearize",
        "target/fmu/InvertedPendulum.fmu",
        "--at",
        "coupled=false",
        "--json",
    ]);
    assert!(o.status.success());
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (a, b) = eq26();
    for i in 0..4 {
        for j in 0..4 {
            let v = json["A"][i][j].as_f64().unwrap();
            assert!((v - a[(i, j)]).abs() <= 1e-9, "A[{i}][{j}] = {v}");
        }
        let v = json["B"][i][0].as_f64().unwrap();
        assert!((v - b[(i, 0)]).abs() <= 1e-9, "B[{i}] = {v}");
    }
    assert_eq!(json["interface"], "ModelExchange");
    assert_eq!(json["operating_point"]["coupled"], false);
    assert_eq!(json["states"][0], "theta");
    let re: Vec<f64> = json["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| z["re"].as_f64().unwrap())
        .collect();
    assert!((re[3] + 21.7593).abs() < 1e-4, "{re:?}");

    let o = cosim(&["linearize", "target/fmu/NonlinearController.fmu", "--json"]);
    assert!(o.status.success());
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["A"].is_null());
    assert_eq!(json["D"][0].as_array().unwrap().len(), 2);
}

#[test]
fn bad_operating_points_are_one_line_errors() {
    let fmu = "target/fmu/InvertedPendulum.fmu";
    for (at, expected) in [
        (
            "thetta=0.1",
            "--at `thetta=0.1`: unknown variable `thetta` in InvertedPendulum (did you mean `theta`?)",
        ),
        (
            "couplde=false",
            "unknown variable `couplde` in InvertedPendulum (did you mean `coupled`?)",
        ),
        (
            "coupled=maybe",
            "`coupled` is a Boolean, and `maybe` is not one (true, false, 1 or 0)",
        ),
        (
            "theta=fast",
            "`theta` is a Real, and `fast` is not one (a number)",
        ),
        (
            "integrator=1.5",
            "`integrator` is an Integer, and `1.5` is not one (a 32-bit integer)",
        ),
        (
            "theta_enc=0",
            "`theta_enc` (output continuous) cannot be set",
        ),
        ("theta", "--at `theta`: expected NAME=VALUE"),
        ("theta=inf", "a state must be finite"),
    ] {
        let err = one_line_error(&cosim(&["linearize", fmu, "--at", at]));
        assert!(err.contains(expected), "{at}: {err}");
    }
    // An operating point the FMU itself refuses.
    let err = one_line_error(&cosim(&["linearize", fmu, "--at", "M=-1"]));
    assert!(err.contains("fmi2ExitInitializationMode"), "{err}");
}

#[test]
fn fmus_without_directional_derivatives_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (source, name, element) in [
        (plant(), "NoDerivativesPlant.fmu", "<ModelExchange>"),
        (
            controller(),
            "NoDerivativesController.fmu",
            "<CoSimulation>",
        ),
    ] {
        let copy = dir.path().join(name);
        with_model_description(&source, &copy, |xml| {
            xml.replace(
                "providesDirectionalDerivative=\"true\"",
                "providesDirectionalDerivative=\"false\"",
            )
        });
        let err = one_line_error(&cosim(&["linearize", copy.to_str().unwrap()]));
        assert!(
            err.contains(&format!(
                "does not declare providesDirectionalDerivative=\"true\" in {element}"
            )),
            "{err}"
        );
        assert!(err.contains(name), "names the FMU: {err}");
    }
}

/// FMI 3.0 through Model Exchange: the Reference FMUs declare no directional
/// derivatives, so the columns are central differences of exactly linear models.
#[test]
fn fmi3_reference_fmus_linearize_through_model_exchange() {
    let lin = linearize(
        &reference_fmu("fmi3", "Dahlquist"),
        &["k=3".to_string(), "x=2".to_string()],
    )
    .unwrap();
    assert_eq!(lin.interface, Interface::ModelExchange);
    assert_eq!(lin.states, ["x"]);
    assert_eq!(lin.derivatives, ["der(x)"]);
    assert_eq!(lin.outputs, ["x"]);
    assert_eq!(lin.state_values, [2.0]);
    assert_close(
        &DMatrix::from_row_slice(1, 1, &[-3.0]),
        lin.a.as_ref().unwrap(),
        1e-6,
        "Dahlquist A",
    );
    assert_close(
        &DMatrix::from_row_slice(1, 1, &[1.0]),
        lin.c.as_ref().unwrap(),
        1e-6,
        "Dahlquist C",
    );
    assert!((lin.eigenvalues[0].re + 3.0).abs() < 1e-6);
    assert!(lin.notes.iter().any(|n| n.contains("central differences")));

    let lin = linearize(&reference_fmu("fmi3", "BouncingBall"), &[]).unwrap();
    assert_eq!(lin.states, ["h", "v"]);
    assert_close(
        &DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        lin.a.as_ref().unwrap(),
        1e-6,
        "BouncingBall A",
    );
    assert_close(
        &DMatrix::identity(2, 2),
        lin.c.as_ref().unwrap(),
        1e-6,
        "BouncingBall C",
    );

    // Feedthrough: no states; D of its continuous Float64 input (the discrete one
    // cannot be moved in continuous-time mode).
    let lin = linearize(
        &reference_fmu("fmi3", "Feedthrough"),
        &["Float64_continuous_input=2".to_string()],
    )
    .unwrap();
    assert!(lin.states.is_empty());
    assert_eq!(lin.inputs, ["Float64_continuous_input"]);
    assert_eq!(lin.input_values, [2.0]);
    assert_eq!(
        lin.outputs,
        ["Float64_continuous_output", "Float64_discrete_output"]
    );
    assert_close(
        &DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
        &lin.d,
        1e-6,
        "Feedthrough D",
    );
}

#[test]
fn an_fmi3_fmu_without_model_exchange_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("cs_only.fmu");
    with_model_description(&reference_fmu("fmi3", "Dahlquist"), &copy, |xml| {
        let start = xml.find("<ModelExchange").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        format!("{}{}", &xml[..start], &xml[end..])
    });
    let err = one_line_error(&cosim(&["linearize", copy.to_str().unwrap()]));
    assert!(err.contains("FMI 3.0 FMU without <ModelExchange>"), "{err}");
}
