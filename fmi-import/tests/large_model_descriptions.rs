//! Large modelDescriptions parse in time linear in their size.
//!
//! Line numbers for messages were once counted from the start of the file for every
//! element, so that 40 000 variables took two minutes and 200 000 nested unknown
//! elements 46 s. These tests use bounds far above what a linear parse needs even in
//! a debug build on a slow machine, and far below what the quadratic one took: they
//! catch a return of the quadratic behaviour, not a slowdown. The speed itself is
//! measured by `cargo xtask bench` (the scale benchmark, against FMPy).

use std::path::Path;
use std::time::{Duration, Instant};

use fmi_import::ModelDescription;

/// Far above a linear parse of either document (seconds in a debug build), far
/// below the quadratic one (hours for 400 000 variables).
const BOUND: Duration = Duration::from_secs(120);

fn variables(n: usize) -> String {
    let mut xml = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"Big\" guid=\"{g}\">\n<CoSimulation modelIdentifier=\"Big\"/>\n<ModelVariables>\n",
    );
    for i in 0..n {
        xml.push_str(&format!(
            "<ScalarVariable name=\"p{i}\" valueReference=\"{i}\" causality=\"parameter\" variability=\"fixed\">\n  <Real start=\"{i}.5\"/>\n</ScalarVariable>\n"
        ));
    }
    xml.push_str("</ModelVariables>\n<ModelStructure/>\n</fmiModelDescription>\n");
    xml
}

#[test]
fn four_hundred_thousand_variables_parse_in_linear_time() {
    let xml = variables(400_000);
    let started = Instant::now();
    let md = ModelDescription::parse(Path::new("big.fmu"), &xml).unwrap();
    let elapsed = started.elapsed();
    assert_eq!(md.variables.len(), 400_000);
    assert_eq!(md.variables[399_999].name, "p399999");
    assert!(elapsed < BOUND, "{elapsed:?}");
}

#[test]
fn an_error_deep_in_a_large_file_names_its_line() {
    let mut xml = variables(50_000);
    // Variable 40 000 gets a bad causality; it starts on line 4 + 3 * 40 000 + 1.
    xml = xml.replacen(
        "name=\"p40000\" valueReference=\"40000\" causality=\"parameter\"",
        "name=\"p40000\" valueReference=\"40000\" causality=\"sideways\"",
        1,
    );
    let e = ModelDescription::parse(Path::new("big.fmu"), &xml)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 120005"), "{e}");
}

#[test]
fn two_hundred_thousand_nested_unknown_elements_parse_in_linear_time() {
    let depth = 200_000;
    let mut xml = String::from(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"Deep\" guid=\"{g}\">\n<CoSimulation modelIdentifier=\"Deep\"/>\n<VendorAnnotations>\n",
    );
    for _ in 0..depth {
        xml.push_str("<a>\n");
    }
    for _ in 0..depth {
        xml.push_str("</a>\n");
    }
    xml.push_str(
        "</VendorAnnotations>\n<ModelVariables/>\n<ModelStructure/>\n</fmiModelDescription>\n",
    );
    let started = Instant::now();
    let md = ModelDescription::parse(Path::new("deep.fmu"), &xml).unwrap();
    let elapsed = started.elapsed();
    assert!(md.variables.is_empty());
    assert!(elapsed < BOUND, "{elapsed:?}");
}

/// FMI 3.0 refers to variables by value reference (`<Output>`, `derivative`,
/// `<Dimension valueReference>`): 400 000 variables, each an output sized by a
/// structural parameter and listed in `<ModelStructure>`, resolve in linear time.
#[test]
fn four_hundred_thousand_fmi3_variables_resolve_their_references_in_linear_time() {
    let n = 400_000;
    let mut xml = String::from(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"Big\" instantiationToken=\"{t}\">\n<CoSimulation modelIdentifier=\"Big\"/>\n<ModelVariables>\n<UInt64 name=\"n\" valueReference=\"1000000\" causality=\"structuralParameter\" variability=\"fixed\" start=\"2\"/>\n",
    );
    for i in 0..n {
        xml.push_str(&format!(
            "<Float64 name=\"y{i}\" valueReference=\"{i}\" causality=\"output\">\n  <Dimension valueReference=\"1000000\"/>\n</Float64>\n"
        ));
    }
    xml.push_str("</ModelVariables>\n<ModelStructure>\n");
    for i in (0..n).rev() {
        xml.push_str(&format!(
            "<Output valueReference=\"{i}\" dependencies=\"\"/>\n"
        ));
    }
    xml.push_str("</ModelStructure>\n</fmiModelDescription>\n");
    let started = Instant::now();
    let md = ModelDescription::parse(Path::new("big3.fmu"), &xml).unwrap();
    let elapsed = started.elapsed();
    assert_eq!(md.variables.len(), n + 1);
    assert_eq!(md.outputs.len(), n);
    // The last <Output> names y0, variable 1 (after `n`).
    assert_eq!(md.outputs[n - 1].variable, 1);
    assert_eq!(md.shape(n, |_| None).unwrap(), [2]);
    assert!(elapsed < BOUND, "{elapsed:?}");
}

/// One element with `n` distinct attributes, and, if `repeat` is given, that one once
/// more at the end.
fn many_attributes(n: usize, repeat: Option<usize>) -> String {
    let mut attributes: String = (0..n).map(|i| format!(" a{i}=\"{i}\"")).collect();
    if let Some(i) = repeat {
        attributes.push_str(&format!(" a{i}=\"again\""));
    }
    format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"Wide\" guid=\"{{g}}\">\n<CoSimulation modelIdentifier=\"Wide\"/>\n<VendorAnnotations>\n<Tool name=\"t\"{attributes}/>\n</VendorAnnotations>\n<ModelVariables/>\n<ModelStructure/>\n</fmiModelDescription>\n"
    )
}

#[test]
fn an_element_with_very_many_attributes_parses_in_linear_time() {
    // Checked pair by pair, 200 000 attributes would take 2e10 comparisons.
    let n = 200_000;
    let started = Instant::now();
    let md = ModelDescription::parse(Path::new("wide.fmu"), &many_attributes(n, None)).unwrap();
    assert!(md.variables.is_empty());
    let e = ModelDescription::parse(Path::new("wide.fmu"), &many_attributes(n, Some(123_456)))
        .unwrap_err()
        .to_string();
    let elapsed = started.elapsed();
    assert!(
        e.contains("line 4: <Tool> has the attribute `a123456` more than once"),
        "{e}"
    );
    assert!(elapsed < BOUND, "{elapsed:?}");
}
