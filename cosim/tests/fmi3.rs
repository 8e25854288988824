//! `cosim` with FMI 3.0 FMUs: `cosim info`, and what `cosim run` writes (MCAP JSON
//! with its schema, CSV) for the FMI 3.0 Reference FMU Feedthrough, which has a
//! variable of every type. The FMUs come from `../shared/reference-fmus/fmi3/`.

mod common;

use std::path::PathBuf;

use common::*;

fn fmi3(model: &str) -> PathBuf {
    reference_fmu("fmi3", model)
}

#[test]
fn info_shows_an_fmi3_fmu_with_its_token_interfaces_and_types() {
    let o = cosim_without_fmus(&["info", arg(&fmi3("Feedthrough"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in [
        "FMI Version                              3.0",
        "FMI Type                                 Co-Simulation, Model Exchange",
        "Instantiation Token                      {37B954F1-CC86-4D8F-B97F-C7C36F6670D2}",
        "canGetAndSetFMUState                     yes",
        "hasEventMode                             yes",
        "fixedInternalStepSize                    0.1",
        "x86_64-linux",
    ] {
        assert!(text.contains(part), "`{part}` missing from:\n{text}");
    }
    // Each variable with its FMI 3.0 type and start value.
    let row = |name: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row for {name}:\n{text}"))
            .split_whitespace()
            .collect::<Vec<_>>()
    };
    assert_eq!(
        row("UInt64_input")[..5],
        ["UInt64_input", "UInt64", "input", "discrete", "0"]
    );
    assert_eq!(
        row("Binary_input")[..5],
        ["Binary_input", "Binary", "input", "discrete", "666f6f"]
    );
    assert_eq!(row("Float32_continuous_output")[1], "Float32");
    assert_eq!(row("Enumeration_output")[1], "Enumeration");

    let o = cosim_without_fmus(&["info", arg(&fmi3("BouncingBall"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("\nAliases\n"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.split_whitespace().collect::<Vec<_>>() == ["h_ft", "h"]),
        "{text}"
    );
}

fn scenario_file(dir: &std::path::Path) -> PathBuf {
    let text = format!(
        r#"step = 0.1
stop_time = 0.5
[fmus.ft]
path = {:?}
start = {{ Int64_input = -9223372036854775807, UInt64_input = "18446744073709551615", Binary_input = "00ff10", Float32_continuous_input = 0.1, Int8_input = -128, Boolean_input = true }}
"#,
        fmi3("Feedthrough")
    );
    let path = dir.join("ft3.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn mcap_json_and_csv_keep_every_fmi3_type() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_file(dir.path());
    let out = dir.path().join("ft3.mcap");
    let csv = dir.path().join("ft3.csv");
    let o = cosim_without_fmus(&[
        "run",
        arg(&scenario),
        "--out",
        arg(&out),
        "--csv",
        arg(&csv),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    let mcap = read_mcap(&out);
    let (encoding, _, schema_encoding, schema) = &mcap.channels["/ft"];
    assert_eq!(
        (encoding.as_str(), schema_encoding.as_str()),
        ("json", "jsonschema")
    );
    let schema: serde_json::Value = serde_json::from_str(schema).unwrap();
    let property = |name: &str| &schema["properties"][name];
    for (name, json_type, fmi_type) in [
        ("Float32_continuous_output", "number", "Float32"),
        ("Float64_continuous_output", "number", "Float64"),
        ("Int8_output", "integer", "Int8"),
        ("UInt64_output", "integer", "UInt64"),
        ("Boolean_output", "boolean", "Boolean"),
        ("String_output", "string", "String"),
        ("Binary_output", "string", "Binary"),
        ("Enumeration_output", "integer", "Enumeration"),
    ] {
        assert_eq!(property(name)["type"], json_type, "{name}");
        assert_eq!(property(name)["fmiType"], fmi_type, "{name}");
    }
    assert_eq!(property("Int8_output")["minimum"], -128);
    assert_eq!(property("UInt64_output")["maximum"], u64::MAX);
    assert_eq!(property("Binary_output")["contentEncoding"], "base16");
    assert!(
        property("Binary_output")["description"]
            .as_str()
            .unwrap()
            .contains("lowercase hexadecimal")
    );

    let messages = &mcap.topics["/ft"];
    assert_eq!(messages.len(), 6);
    let last = &messages[5].json;
    // serde_json keeps 64-bit integers exactly.
    assert_eq!(
        last["Int64_output"].as_i64(),
        Some(-9_223_372_036_854_775_807)
    );
    assert_eq!(last["UInt64_output"].as_u64(), Some(u64::MAX));
    assert_eq!(last["Binary_output"], "00ff10");
    assert_eq!(last["Int8_output"], -128);
    assert_eq!(last["Boolean_output"], true);
    assert_eq!(
        last["Float32_continuous_output"].as_f64().map(|v| v as f32),
        Some(0.1f32)
    );

    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.last().unwrap().split(',').collect();
    let cell = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(cell("ft.Int64_output"), "-9223372036854775807");
    assert_eq!(cell("ft.UInt64_output"), "18446744073709551615");
    assert_eq!(cell("ft.Binary_output"), "00ff10");
    assert_eq!(cell("ft.Boolean_output"), "true");
    assert_eq!(cell("ft.Float32_continuous_output"), "0.1");
    assert_eq!(cell("ft.String_output"), "Set me!");
}

#[test]
fn set_overrides_fmi3_start_values_by_their_type() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario_file(dir.path());
    let out = dir.path().join("set.mcap");
    let o = cosim_without_fmus(&[
        "run",
        arg(&scenario),
        "--out",
        arg(&out),
        "--set",
        "ft.UInt16_input=65535",
        "--set",
        "ft.Binary_input=CAFE",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mcap = read_mcap(&out);
    let last = &mcap.topics["/ft"].last().unwrap().json;
    assert_eq!(last["UInt16_output"], 65535);
    assert_eq!(last["Binary_output"], "cafe");

    let o = cosim_without_fmus(&[
        "run",
        arg(&scenario),
        "--out",
        arg(&out),
        "--set",
        "ft.UInt16_input=65536",
    ]);
    let e = one_line_error(&o);
    assert!(
        e.contains("`ft.UInt16_input` is a UInt16, and `65536` is not one"),
        "{e}"
    );
}

/// `--save-state` and `--resume` with FMI 3.0 FMUs (fmi3GetFMUState,
/// fmi3SerializeFMUState and back): BouncingBall saved at t = 1 s and resumed gives
/// exactly the points of the uninterrupted run from there on, its bounces included,
/// mixed with an FMI 2.0 FMU in the same scenario.
#[test]
fn fmi3_states_save_and_resume_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("bb.toml");
    let text = format!(
        "step = 0.01\nstop_time = 3\n[fmus.ball]\npath = {:?}\n[fmus.d2]\npath = {:?}\n",
        fmi3("BouncingBall"),
        reference_fmu("fmi2", "Dahlquist")
    );
    std::fs::write(&scenario, text).unwrap();
    let full = dir.path().join("full.mcap");
    let saved = dir.path().join("saved.mcap");
    let resumed = dir.path().join("resumed.mcap");
    let state = dir.path().join("state.json");
    let o = cosim_without_fmus(&["run", arg(&scenario), "--out", arg(&full)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = cosim_without_fmus(&[
        "run",
        arg(&scenario),
        "--out",
        arg(&saved),
        "--save-state",
        arg(&state),
        "--at",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(state.is_file());
    let o = cosim_without_fmus(&["run", "--resume", arg(&state), "--out", arg(&resumed)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (full, resumed) = (read_mcap(&full), read_mcap(&resumed));
    for topic in ["/ball", "/d2"] {
        let whole = &full.topics[topic];
        let rest = &resumed.topics[topic];
        assert_eq!(whole.len(), 301, "{topic}");
        assert_eq!(rest.len(), 201, "{topic}: points 100..=300");
        for (a, b) in whole[100..].iter().zip(rest) {
            assert_eq!(a.log_time, b.log_time, "{topic}");
            assert_eq!(a.json, b.json, "{topic} at {} ns", a.log_time);
        }
    }
}
