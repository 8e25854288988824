//! Every scenario error of the issue, checked against the real modelDescriptions
//! before anything runs.

mod common;

use common::*;
use harness::scenario::Override;
use harness::{Error, Scenario, Simulation};

/// The default scenario, 1 s long, with `connections` instead of its own.
fn with_connections(connections: &str) -> Scenario {
    let text = default_toml(&[("stop_time = 10.0", "stop_time = 1.0")]);
    let tables = &text[..text.find("[[connections]]").expect("it has connections")];
    scenario(&format!("{tables}{connections}"))
}

/// The default scenario's connections.
fn good() -> String {
    let text = default_toml(&[]);
    text[text.find("[[connections]]").expect("it has connections")..].to_string()
}

/// The scenario error message, asserting it is one.
fn scenario_error(scenario: &Scenario) -> String {
    match Simulation::new(scenario) {
        Ok(_) => panic!("the scenario was accepted"),
        Err(e @ Error::Scenario { .. }) => {
            let text = e.to_string();
            assert!(!text.contains('\n'), "one line: {text}");
            text
        }
        Err(other) => panic!("expected a scenario error, got: {other}"),
    }
}

fn assert_contains(text: &str, parts: &[&str]) {
    for part in parts {
        assert!(text.contains(part), "`{part}` not in: {text}");
    }
}

#[test]
fn the_good_scenario_is_accepted() {
    assert!(Simulation::new(&with_connections(&good())).is_ok());
}

#[test]
fn unknown_fmu_instance_gets_a_suggestion() {
    let s = with_connections(&good().replace("from = \"plant.theta\"", "from = \"plnat.theta\""));
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "plnat.theta -> controller.theta",
            "unknown FMU instance `plnat`",
            "did you mean `plant`?",
        ],
    );
}

#[test]
fn unknown_variable_gets_a_suggestion() {
    let s = with_connections(&good().replace("from = \"plant.theta\"", "from = \"plant.thetta\""));
    let e = scenario_error(&s);
    assert_contains(&e, &["unknown variable `thetta`", "did you mean `theta`?"]);

    let mut s = with_connections(&good());
    s.fmus
        .get_mut("plant")
        .unwrap()
        .start
        .insert("theta_0".into(), toml::Value::Float(0.5));
    let e = scenario_error(&s);
    assert_contains(&e, &["fmus.plant.start.theta_0", "did you mean `theta0`?"]);

    let mut s = with_connections(&good());
    s.overrides
        .push(Override::parse("controller.nonlinaer=false").unwrap());
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "--set controller.nonlinaer=false",
            "did you mean `nonlinear`?",
        ],
    );
}

#[test]
fn connection_from_a_non_output() {
    let s = with_connections(&good().replace("from = \"plant.z\"", "from = \"controller.theta\""));
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "controller.theta -> controller.z",
            "must go from an output",
            "`controller.theta` is an input",
        ],
    );
    let s = with_connections(&good().replace("from = \"plant.z\"", "from = \"plant.M\""));
    let e = scenario_error(&s);
    assert_contains(&e, &["`plant.M` is a parameter"]);
}

#[test]
fn connection_to_a_non_input() {
    let s = with_connections(&good().replace("to = \"plant.u\"", "to = \"plant.theta\""));
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "controller.u -> plant.theta",
            "must go to an input",
            "`plant.theta` is an output",
        ],
    );
}

#[test]
fn type_mismatch() {
    // A connection between a Real and an Integer: give the controller an Integer input.
    let dir = tempfile::tempdir().unwrap();
    let edited = dir.path().join("IntegerZ.fmu");
    with_model_description(&controller(), &edited, |xml| {
        xml.replace(r#"<Real unit="m" start="0.0"/>"#, r#"<Integer start="0"/>"#)
    });
    let mut s = with_connections(&good());
    s.fmus.get_mut("controller").unwrap().path = edited;
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "plant.z -> controller.z",
            "type mismatch",
            "a Real",
            "an Integer",
        ],
    );

    // A start value of the wrong type, in the file and with --set.
    let mut s = with_connections(&good());
    s.fmus
        .get_mut("plant")
        .unwrap()
        .start
        .insert("coupled".into(), toml::Value::Float(1.5));
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "fmus.plant.start.coupled",
            "type mismatch",
            "a Boolean",
            "float 1.5",
        ],
    );
    let mut s = with_connections(&good());
    s.overrides
        .push(Override::parse("controller.nonlinear=maybe").unwrap());
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "--set controller.nonlinear=maybe",
            "type mismatch",
            "a Boolean",
        ],
    );
}

#[test]
fn an_input_fed_twice() {
    let twice = format!(
        "{}\n[[connections]]\nfrom = \"plant.theta_enc\"\nto = \"controller.theta\"\n",
        good()
    );
    let e = scenario_error(&with_connections(&twice));
    assert_contains(
        &e,
        &[
            "plant.theta_enc -> controller.theta",
            "fed twice",
            "plant.theta",
        ],
    );
}

#[test]
fn an_unconnected_input_without_a_start_value() {
    // The real FMUs give every input a start value (as FMI requires), so remove one.
    let dir = tempfile::tempdir().unwrap();
    let edited = dir.path().join("NoStart.fmu");
    with_model_description(&controller(), &edited, |xml| {
        xml.replace(r#"<Real unit="m" start="0.0"/>"#, r#"<Real unit="m"/>"#)
    });
    let without_z = good().replace(
        "[[connections]]\nfrom = \"plant.z\"\nto = \"controller.z\"\n",
        "",
    );
    let mut s = with_connections(&without_z);
    s.fmus.get_mut("controller").unwrap().path = edited.clone();
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &["controller.z", "not connected and has no start value"],
    );

    // A start value in the scenario makes it acceptable.
    let mut s = with_connections(&without_z);
    s.fmus.get_mut("controller").unwrap().path = edited;
    s.fmus
        .get_mut("controller")
        .unwrap()
        .start
        .insert("z".into(), toml::Value::Float(0.0));
    assert!(Simulation::new(&s).is_ok());
}

#[test]
fn a_step_that_is_not_positive() {
    for step in [0.0, -0.02] {
        let mut s = with_connections(&good());
        s.step = step;
        let e = scenario_error(&s);
        assert_contains(&e, &["scenario: step", "greater than 0"]);
    }
    let mut s = with_connections(&good());
    s.step = 1e-10;
    let e = scenario_error(&s);
    assert_contains(&e, &["scenario: step", "whole number of nanoseconds"]);
}

#[test]
fn a_stop_time_before_the_start() {
    let mut s = with_connections(&good());
    s.start_time = 2.0;
    s.stop_time = 1.0;
    let e = scenario_error(&s);
    assert_contains(&e, &["scenario: stop_time", "before start_time"]);
}

#[test]
fn an_algebraic_loop() {
    // controller.u depends directly on controller.theta.
    let looped = "[[connections]]\nfrom = \"controller.u\"\nto = \"controller.theta\"\n";
    let e = scenario_error(&with_connections(looped));
    assert_contains(&e, &["algebraic loop", "controller.u -> controller.theta"]);
}

#[test]
fn a_start_value_on_an_output() {
    let mut s = with_connections(&good());
    s.fmus
        .get_mut("plant")
        .unwrap()
        .start
        .insert("theta".into(), toml::Value::Float(1.0));
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "fmus.plant.start.theta",
            "cannot be given a start value",
            "causality output",
        ],
    );
}

#[test]
fn reserved_and_malformed_instance_names() {
    let s = scenario(
        "step = 0.02\nstop_time = 1\n[fmus.log]\npath = \"target/fmu/InvertedPendulum.fmu\"\n",
    );
    assert_contains(&scenario_error(&s), &["fmus.log", "reserved"]);
    let s = scenario(
        "step = 0.02\nstop_time = 1\n[fmus.\"a.b\"]\npath = \"target/fmu/InvertedPendulum.fmu\"\n",
    );
    assert_contains(&scenario_error(&s), &["fmus.a.b", "letters, digits"]);
}

#[test]
fn unknown_scenario_keys_get_a_suggestion() {
    let root = workspace_root();
    let e = Scenario::from_toml_str(
        "step = 0.02\nstop_tme = 1\n[fmus]\n",
        &root,
        "s.toml".as_ref(),
    )
    .unwrap_err()
    .to_string();
    assert_contains(
        &e,
        &[
            "s.toml",
            "line 2",
            "unknown field `stop_tme`",
            "did you mean `stop_time`?",
        ],
    );
    let e = Scenario::from_toml_str(
        "step = 0.02\nstop_time = 1\n[fmus.p]\npaht = \"x.fmu\"\n",
        &root,
        "s.toml".as_ref(),
    )
    .unwrap_err()
    .to_string();
    assert_contains(&e, &["unknown field `paht`", "did you mean `path`?"]);
}

#[test]
fn an_integer_out_of_range_names_the_range() {
    let s = scenario(
        r#"
step = 0.02
stop_time = 1.0
[fmus.controller]
path = "target/fmu/NonlinearController.fmu"
start = { delay_samples = 10000000000, theta = 0.0, z = 0.0 }
"#,
    );
    let e = scenario_error(&s);
    assert_contains(
        &e,
        &[
            "`controller.delay_samples` is an Integer, a 32-bit integer (-2147483648 to 2147483647)",
            "10000000000 is out of that range",
        ],
    );
}

#[test]
fn a_duplicated_table_names_the_key() {
    let text =
        "step = 0.02\nstop_time = 1\n[fmus.a]\npath = \"a.fmu\"\n[fmus.a]\npath = \"b.fmu\"\n";
    let e = Scenario::from_toml_str(
        text,
        std::path::Path::new("."),
        std::path::Path::new("d.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("duplicate key `fmus.a`") || e.contains("duplicate key `a`"),
        "{e}"
    );
    assert!(e.contains("line 5"), "{e}");
}
