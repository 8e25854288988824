//! `cosim design`: eq (29), eq (27)'s eigenvalues, JSON gains that feed the
//! controller, and one-line errors.

mod common;

use common::*;

#[test]
fn design_prints_eq29_and_the_eigenvalues_of_eq27() {
    let o = cosim_without_fmus(&["design"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in [
        // Eq (29), to all four printed decimals, from the rounded eq (27) matrices.
        "ackermann_eq27: Ackermann, poles -2+3j, -2-3j, -10, -10, on the rounded eq (27) \
         matrices\n  kp = [3.6542, 0.6098, 1.8022, 1.8692]",
        // Eq (27)'s eigenvalues as printed (0, 5.5232, -5.7032, -21.8), and the
        // unrounded ones.
        "rounded:\n  A = [   0.0000   1.0000   0.0000   0.0000 ]",
        "eig A = 5.5232, 0.0000, -5.7032, -21.8000",
        "eig A = 5.5241, 0.0000, -5.6991, -21.7593",
        "kp = [3.6679, 0.6127, 1.8055, 1.8781]",
        "lqr: LQR, Q = diag(1, 0, 1, 0), R = 1",
    ] {
        assert!(text.contains(part), "{part}: {text}");
    }
}

#[test]
fn json_gains_feed_the_controller() {
    let o = cosim_without_fmus(&["design", "--json", "--q", "10,0,1,0", "--r", "0.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let kp = |design: &str| -> Vec<f64> {
        (1..=4)
            .map(|i| json["designs"][design][format!("kp{i}")].as_f64().unwrap())
            .collect()
    };
    let printed = [3.6542, 0.6098, 1.8022, 1.8692];
    for (ours, paper) in kp("ackermann_eq27").iter().zip(printed) {
        assert!((ours - paper).abs() < 5e-5, "{ours} vs {paper}");
    }
    let eig = &json["models"]["eq27"]["eigenvalues"];
    let re: Vec<f64> = (0..4).map(|i| eig[i]["re"].as_f64().unwrap()).collect();
    for (ours, paper) in re.iter().zip([5.5232, 0.0, -5.7032, -21.8]) {
        assert!((ours - paper).abs() < 5e-5, "{ours} vs {paper}");
    }
    assert_eq!(json["lqr_weights"]["r"], 0.5);

    // The LQR gains, straight into the controller, stabilize the rig from 0.5 rad.
    let lqr = kp("lqr");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lqr.mcap");
    let mut args = vec![
        "run".to_string(),
        "--out".to_string(),
        out.to_str().unwrap().to_string(),
        "--set".to_string(),
        "plant.theta0=0.5".to_string(),
    ];
    for (i, k) in lqr.iter().enumerate() {
        args.push("--set".to_string());
        args.push(format!("controller.kp{}={k}", i + 1));
    }
    plant();
    controller();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = cosim_without_fmus(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("fell:          no"), "{}", stdout(&o));
}

#[test]
fn changed_parameters_change_only_the_unrounded_designs() {
    let o = cosim_without_fmus(&["design", "--param", "l=0.25", "--param", "J=0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("Table 1, with l, J changed by --param"),
        "{text}"
    );
    assert!(text.contains("l = 0.25 m, J = 0 kg m^2"), "{text}");
    assert!(
        text.contains("kp = [3.6542, 0.6098, 1.8022, 1.8692]"),
        "{text}"
    );
    assert!(
        !text.contains("kp = [3.6679, 0.6127, 1.8055, 1.8781]"),
        "{text}"
    );
}

#[test]
fn bad_input_is_a_one_line_error_naming_it() {
    for (args, needle) in [
        (
            &["design", "--poles", "-2+3k,-2-3j,-10,-10"][..],
            "`-2+3k` is not a pole",
        ),
        (
            &["design", "--poles", "-2+3j,-2-4j,-10,-10"][..],
            "no conjugate partner",
        ),
        (&["design", "--poles=-1,-2,-3"][..], "expected 4 poles"),
        (&["design", "--param", "L=0.3"][..], "unknown parameter `L`"),
        (&["design", "--param", "M=-1"][..], "M must be > 0"),
        (&["design", "--q", "1,0,1"][..], "--q `1,0,1`"),
        (&["design", "--r", "0"][..], "--r `0`"),
        (&["design", "--param", "G=0"][..], "not controllable"),
    ] {
        let o = cosim_without_fmus(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("error: "), "{err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
