//! Tests of the XML generator: structure of the output and every rule it enforces.
use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

use super::*;
use crate::{BooleanVar, CoSimulationCaps, IntegerVar, LogCategory, ModelExchangeCaps, RealVar};

/// The model type of the test tables; the accessors are never called.
struct M;

// ---------------------------------------------------------------- a tiny DOM

/// An element of the parsed output.
#[derive(Debug)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

impl Node {
    fn from_start(e: &BytesStart) -> Node {
        let attrs = e
            .attributes()
            .map(|a| {
                let a = a.expect("attribute");
                let key = a.key.as_ref().to_owned();
                let value = a
                    .normalized_value(XmlVersion::Implicit1_0)
                    .expect("value")
                    .into_owned();
                (key, value)
            })
            .collect();
        Node {
            name: e.name().as_ref().to_owned(),
            attrs,
            children: Vec::new(),
        }
    }

    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn req(&self, key: &str) -> &str {
        self.attr(key)
            .unwrap_or_else(|| panic!("<{}> has no {key}", self.name))
    }

    fn children(&self, name: &str) -> Vec<&Node> {
        self.children.iter().filter(|c| c.name == name).collect()
    }

    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }

    fn names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name.as_str()).collect()
    }
}

/// Parses the document into its root element, checking it is well formed.
fn parse(xml: &str) -> Node {
    let mut reader = Reader::from_str(xml);
    reader.config_mut().trim_text(true);
    let mut stack: Vec<Node> = Vec::new();
    let mut root = None;
    let mut saw_decl = false;
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Decl(d) => {
                assert_eq!(d.version().unwrap().as_ref(), "1.0");
                assert_eq!(d.encoding().unwrap().unwrap().as_ref(), "UTF-8");
                saw_decl = true;
            }
            Event::Start(e) => stack.push(Node::from_start(&e)),
            Event::Empty(e) => {
                let node = Node::from_start(&e);
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => root = Some(node),
                }
            }
            Event::End(_) => {
                let node = stack.pop().expect("balanced");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => root = Some(node),
                }
            }
            Event::Text(t) => panic!("unexpected text {t:?}"),
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(saw_decl, "no XML declaration");
    root.expect("a root element")
}

// ------------------------------------------------------------ table builders

fn info() -> ModelInfo {
    ModelInfo {
        model_name: "CartPendulum",
        model_identifier: "cart_pendulum",
        description: "A cart & its pendulum",
        author: "Test",
        version: "0.1.0",
        generation_tool: "model-description tests",
        co_simulation: Some(CoSimulationCaps {
            can_handle_variable_communication_step_size: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: false,
            provides_directional_derivative: false,
        }),
        model_exchange: None,
        log_categories: &[
            LogCategory {
                name: "logStatusError",
                description: "errors",
            },
            LogCategory {
                name: "logEvents",
                description: "",
            },
        ],
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.01,
            tolerance: Some(1e-6),
        }),
        equations_html: "",
    }
}

fn real(
    name: &'static str,
    causality: Causality,
    variability: Variability,
    unit: Option<&'static str>,
) -> ScalarVariable<M> {
    ScalarVariable {
        name,
        description: "",
        causality,
        variability,
        initial: None,
        kind: Kind::Real(RealVar::output(unit, |_| 0.0)),
        depends_on: &[],
        initial_depends_on: &[],
    }
}

/// A settable Real with a start value.
fn settable(
    name: &'static str,
    causality: Causality,
    variability: Variability,
    unit: Option<&'static str>,
    start: f64,
) -> ScalarVariable<M> {
    ScalarVariable {
        kind: Kind::Real(RealVar::settable(unit, start, |_| 0.0, |_, _| {})),
        ..real(name, causality, variability, unit)
    }
}

fn real_mut(v: &mut ScalarVariable<M>) -> &mut RealVar<M> {
    match &mut v.kind {
        Kind::Real(r) => r,
        _ => panic!("not a Real"),
    }
}

fn integer(
    name: &'static str,
    causality: Causality,
    variability: Variability,
    start: Option<i32>,
    settable: bool,
) -> ScalarVariable<M> {
    ScalarVariable {
        name,
        description: "",
        causality,
        variability,
        initial: None,
        kind: Kind::Integer(IntegerVar {
            start,
            min: None,
            max: None,
            get: |_| 0,
            set: if settable { Some(|_, _| {}) } else { None },
        }),
        depends_on: &[],
        initial_depends_on: &[],
    }
}

fn boolean(
    name: &'static str,
    causality: Causality,
    variability: Variability,
    start: Option<bool>,
    settable: bool,
) -> ScalarVariable<M> {
    ScalarVariable {
        name,
        description: "",
        causality,
        variability,
        initial: None,
        kind: Kind::Boolean(BooleanVar {
            start,
            get: |_| false,
            set: if settable { Some(|_, _| {}) } else { None },
        }),
        depends_on: &[],
        initial_depends_on: &[],
    }
}

use Causality as C;
use Variability as V;

/// The example table (1-based indices in the comments).
fn example() -> Vec<ScalarVariable<M>> {
    let mut u = settable("u", C::Input, V::Continuous, Some("V"), 0.0); // 1
    u.description = "motor voltage <input>";
    let mut mass = settable("m", C::Parameter, V::Fixed, Some("kg"), 1.5); // 2
    real_mut(&mut mass).min = Some(0.0);
    real_mut(&mut mass).nominal = Some(1.0);
    let mut x = settable("x", C::Local, V::Continuous, Some("m"), 0.0); // 3
    x.initial = Some(Initial::Exact);
    let mut v = settable("v", C::Local, V::Continuous, Some("m/s"), 0.25); // 4
    v.initial = Some(Initial::Exact);
    let mut der_x = real("der(x)", C::Local, V::Continuous, Some("m/s")); // 5
    real_mut(&mut der_x).derivative_of = Some("x");
    der_x.depends_on = &["v"];
    der_x.initial_depends_on = &["v"];
    let mut der_v = real("der(v)", C::Local, V::Continuous, Some("m/s2")); // 6
    real_mut(&mut der_v).derivative_of = Some("v");
    der_v.depends_on = &["u"];
    der_v.initial_depends_on = &["m", "u"];
    let mut y = real("y", C::Output, V::Continuous, Some("m")); // 7
    y.depends_on = &["x"];
    y.initial_depends_on = &["x"];
    let mut k = real("k", C::CalculatedParameter, V::Fixed, Some("N/V")); // 8
    k.initial_depends_on = &["m"];
    let mut mode = integer("mode", C::Output, V::Discrete, Some(1), false); // 9
    mode.initial = Some(Initial::Exact);
    let enabled = boolean("enabled", C::Parameter, V::Fixed, Some(true), true); // 10
    let count = integer("count", C::Local, V::Discrete, None, false); // 11
    let mut time = real("time", C::Independent, V::Continuous, Some("s")); // 12
    time.description = "simulation time";
    vec![
        u, mass, x, v, der_x, der_v, y, k, mode, enabled, count, time,
    ]
}

fn xml_of(info: &ModelInfo, vars: &[ScalarVariable<M>]) -> String {
    model_description_xml_fmi2(info, vars).unwrap_or_else(|e| panic!("{e}"))
}

/// `(index, dependencies)` of each `<Unknown>` of a ModelStructure list.
fn unknowns(root: &Node, list: &str) -> Vec<(String, String)> {
    root.child("ModelStructure")
        .expect("ModelStructure")
        .child(list)
        .map(|l| {
            l.children("Unknown")
                .iter()
                .map(|u| (u.req("index").to_owned(), u.req("dependencies").to_owned()))
                .collect()
        })
        .unwrap_or_default()
}

fn pairs(v: &[(&str, &str)]) -> Vec<(String, String)> {
    v.iter()
        .map(|(a, b)| ((*a).to_owned(), (*b).to_owned()))
        .collect()
}

// -------------------------------------------------------------- the document

#[test]
fn example_document_structure() {
    let vars = example();
    let xml = xml_of(&info(), &vars);
    let root = parse(&xml);

    assert_eq!(root.name, "fmiModelDescription");
    assert_eq!(root.req("fmiVersion"), "2.0");
    assert_eq!(root.req("modelName"), "CartPendulum");
    assert_eq!(root.req("guid"), guid(&info(), &vars));
    assert_eq!(root.req("description"), "A cart & its pendulum");
    assert_eq!(root.req("variableNamingConvention"), "flat");
    assert_eq!(root.req("numberOfEventIndicators"), "0");
    assert_eq!(root.attr("generationDateAndTime"), None);
    assert_eq!(
        root.names(),
        [
            "CoSimulation",
            "UnitDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );

    let cs = root.child("CoSimulation").unwrap();
    assert_eq!(cs.req("modelIdentifier"), "cart_pendulum");
    assert_eq!(cs.req("canHandleVariableCommunicationStepSize"), "true");
    assert_eq!(cs.req("canGetAndSetFMUstate"), "true");
    assert_eq!(cs.req("canSerializeFMUstate"), "false");

    let de = root.child("DefaultExperiment").unwrap();
    assert_eq!(de.req("startTime"), "0.0");
    assert_eq!(de.req("stopTime"), "10.0");
    assert_eq!(de.req("stepSize"), "0.01");
    assert_eq!(de.req("tolerance"), "1e-6");

    let cats = root.child("LogCategories").unwrap().children("Category");
    assert_eq!(cats[0].req("name"), "logStatusError");
    assert_eq!(cats[0].req("description"), "errors");
    assert_eq!(cats[1].req("name"), "logEvents");
    assert_eq!(cats[1].attr("description"), None);
}

#[test]
fn example_variables() {
    let vars = example();
    let root = parse(&xml_of(&info(), &vars));
    let svs = root
        .child("ModelVariables")
        .unwrap()
        .children("ScalarVariable");
    assert_eq!(svs.len(), vars.len());
    for (i, (sv, v)) in svs.iter().zip(&vars).enumerate() {
        assert_eq!(sv.req("name"), v.name);
        assert_eq!(sv.req("valueReference"), i.to_string());
        assert_eq!(sv.req("causality"), v.causality.as_str());
        assert_eq!(sv.req("variability"), v.variability.as_str());
        assert_eq!(sv.attr("initial"), v.initial.map(Initial::as_str));
        assert_eq!(sv.names(), [v.kind.var_type().as_str()]);
    }
    assert_eq!(svs[0].req("description"), "motor voltage <input>");
    assert_eq!(svs[2].attr("description"), None);

    let ty = |i: usize| &svs[i].children[0];
    assert_eq!(ty(0).attrs, pairs(&[("unit", "V"), ("start", "0.0")]));
    assert_eq!(
        ty(1).attrs,
        pairs(&[
            ("unit", "kg"),
            ("start", "1.5"),
            ("min", "0.0"),
            ("nominal", "1.0")
        ])
    );
    assert_eq!(ty(4).attrs, pairs(&[("unit", "m/s"), ("derivative", "3")]));
    assert_eq!(ty(5).attrs, pairs(&[("unit", "m/s2"), ("derivative", "4")]));
    assert_eq!(ty(6).attrs, pairs(&[("unit", "m")]));
    assert_eq!(ty(8).attrs, pairs(&[("start", "1")]));
    assert_eq!(ty(9).attrs, pairs(&[("start", "true")]));
    assert!(ty(10).attrs.is_empty());
}

#[test]
fn example_model_structure() {
    let root = parse(&xml_of(&info(), &example()));
    assert_eq!(
        root.child("ModelStructure").unwrap().names(),
        ["Outputs", "Derivatives", "InitialUnknowns"]
    );
    assert_eq!(unknowns(&root, "Outputs"), pairs(&[("7", "3"), ("9", "")]));
    assert_eq!(
        unknowns(&root, "Derivatives"),
        pairs(&[("5", "4"), ("6", "1")])
    );
    // der(x), der(v) (derivatives, calculated), y (output, calculated), k (calculated
    // parameter); not x, v (initial exact) nor mode (output, initial exact).
    assert_eq!(
        unknowns(&root, "InitialUnknowns"),
        pairs(&[("5", "4"), ("6", "1 2"), ("7", "3"), ("8", "2")])
    );
}

#[test]
fn example_units() {
    let root = parse(&xml_of(&info(), &example()));
    let units = root.child("UnitDefinitions").unwrap().children("Unit");
    let names: Vec<&str> = units.iter().map(|u| u.req("name")).collect();
    assert_eq!(names, ["N/V", "V", "kg", "m", "m/s", "m/s2", "s"]);
    let base = |name: &str| {
        let unit = units.iter().find(|u| u.req("name") == name).unwrap();
        assert_eq!(unit.names(), ["BaseUnit"]);
        unit.children[0].attrs.clone()
    };
    assert_eq!(
        base("V"),
        pairs(&[("kg", "1"), ("m", "2"), ("s", "-3"), ("A", "-1")])
    );
    assert_eq!(base("N/V"), pairs(&[("m", "-1"), ("s", "1"), ("A", "1")]));
    assert_eq!(base("m/s2"), pairs(&[("m", "1"), ("s", "-2")]));
}

#[test]
fn units_only_from_real_variables_and_rad() {
    let vars = vec![
        settable("angle", C::Parameter, V::Fixed, Some("rad"), 0.1),
        real("w", C::Output, V::Continuous, Some("rad/s")),
    ];
    let root = parse(&xml_of(&info(), &vars));
    let units = root.child("UnitDefinitions").unwrap().children("Unit");
    assert_eq!(units.len(), 2);
    assert_eq!(units[0].req("name"), "rad");
    assert_eq!(units[0].children[0].attrs, pairs(&[("rad", "1")]));
    assert_eq!(
        units[1].children[0].attrs,
        pairs(&[("s", "-1"), ("rad", "1")])
    );
}

#[test]
fn no_units_no_unit_definitions() {
    let vars = vec![real("y", C::Output, V::Continuous, None)];
    let root = parse(&xml_of(&info(), &vars));
    assert!(root.child("UnitDefinitions").is_none());
}

#[test]
fn text_layout() {
    let xml = xml_of(&info(), &example());
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    assert!(xml.contains("\n  <ModelVariables>\n    <!-- Index for next variable = 1 -->\n    <ScalarVariable name=\"u\""));
    assert!(xml.contains("<!-- Index for next variable = 12 -->"));
    assert!(xml.contains("\n      <Real unit=\"V\" start=\"0.0\"/>\n"));
    assert!(xml.ends_with("</fmiModelDescription>\n"));
    assert!(xml.contains("description=\"motor voltage &lt;input&gt;\""));
}

#[test]
fn deterministic() {
    assert_eq!(xml_of(&info(), &example()), xml_of(&info(), &example()));
}

#[test]
fn model_exchange_element_comes_first() {
    let mut i = info();
    i.model_exchange = Some(ModelExchangeCaps {
        can_get_and_set_fmu_state: false,
        can_serialize_fmu_state: false,
        provides_directional_derivative: true,
    });
    let root = parse(&xml_of(&i, &example()));
    assert_eq!(root.names()[..2], ["ModelExchange", "CoSimulation"]);
    let me = root.child("ModelExchange").unwrap();
    assert_eq!(me.req("modelIdentifier"), "cart_pendulum");
    assert_eq!(me.req("providesDirectionalDerivative"), "true");

    i.co_simulation = None;
    let root = parse(&xml_of(&i, &example()));
    assert_eq!(root.names()[0], "ModelExchange");
    assert!(root.child("CoSimulation").is_none());
}

#[test]
fn optional_sections_are_omitted() {
    let mut i = info();
    i.log_categories = &[];
    i.default_experiment = None;
    i.description = "";
    let vars = vec![settable("p", C::Parameter, V::Tunable, None, 2.0)];
    let root = parse(&xml_of(&i, &vars));
    assert_eq!(
        root.names(),
        ["CoSimulation", "ModelVariables", "ModelStructure"]
    );
    assert_eq!(root.attr("description"), None);
    assert!(root.child("ModelStructure").unwrap().children.is_empty());
}

/// A state with initial approx, its derivative as an output, and an approx output.
fn approx_states() -> Vec<ScalarVariable<M>> {
    let mut x = settable("x", C::Local, V::Continuous, None, 1.0);
    x.initial = Some(Initial::Approx);
    let mut dx = real("dx", C::Output, V::Continuous, None);
    real_mut(&mut dx).derivative_of = Some("x");
    dx.depends_on = &["x"];
    let mut z = real("z", C::Output, V::Continuous, None);
    z.initial = Some(Initial::Approx);
    real_mut(&mut z).start = Some(0.0);
    vec![x, dx, z]
}

#[test]
fn initial_unknowns_states_and_derivatives() {
    // An approx state is an initial unknown, and so is an approx output.
    let root = parse(&xml_of(&info(), &approx_states()));
    assert_eq!(unknowns(&root, "Outputs"), pairs(&[("2", "1"), ("3", "")]));
    assert_eq!(unknowns(&root, "Derivatives"), pairs(&[("2", "1")]));
    assert_eq!(
        unknowns(&root, "InitialUnknowns"),
        pairs(&[("1", ""), ("2", ""), ("3", "")])
    );
}

#[test]
fn no_derivatives_element_without_derivatives() {
    let vars = vec![
        settable("u", C::Input, V::Continuous, None, 0.0),
        real("y", C::Output, V::Continuous, None),
    ];
    let root = parse(&xml_of(&info(), &vars));
    assert_eq!(
        root.child("ModelStructure").unwrap().names(),
        ["Outputs", "InitialUnknowns"]
    );
}

#[test]
fn effective_initial_defaults() {
    use Initial as I;
    let cases = [
        (C::Parameter, V::Fixed, Some(I::Exact)),
        (C::Parameter, V::Tunable, Some(I::Exact)),
        (C::CalculatedParameter, V::Fixed, Some(I::Calculated)),
        (C::Input, V::Continuous, None),
        (C::Output, V::Constant, Some(I::Exact)),
        (C::Output, V::Continuous, Some(I::Calculated)),
        (C::Output, V::Discrete, Some(I::Calculated)),
        (C::Local, V::Constant, Some(I::Exact)),
        (C::Local, V::Tunable, Some(I::Calculated)),
        (C::Local, V::Continuous, Some(I::Calculated)),
        (C::Independent, V::Continuous, None),
        (C::Parameter, V::Continuous, None),
    ];
    for (c, v, expected) in cases {
        assert_eq!(Initial::default_for(c, v), expected, "{c:?} {v:?}");
    }
    let mut x = real("x", C::Local, V::Continuous, None);
    assert_eq!(x.effective_initial(), Some(I::Calculated));
    x.initial = Some(I::Exact);
    assert_eq!(x.effective_initial(), Some(I::Exact));
}

/// One row per causality/variability pair FMI 2.0 allows, with what each needs.
fn all_valid_pairs() -> Vec<ScalarVariable<M>> {
    let mut vars = Vec::new();
    let names = [
        "p_fixed",
        "p_tunable",
        "cp_fixed",
        "cp_tunable",
        "in_disc",
        "in_cont",
        "out_const",
        "out_disc",
        "out_cont",
        "loc_const",
        "loc_fixed",
        "loc_tun",
        "loc_disc",
        "loc_cont",
        "time",
    ];
    let pairs = [
        (C::Parameter, V::Fixed),
        (C::Parameter, V::Tunable),
        (C::CalculatedParameter, V::Fixed),
        (C::CalculatedParameter, V::Tunable),
        (C::Input, V::Discrete),
        (C::Input, V::Continuous),
        (C::Output, V::Constant),
        (C::Output, V::Discrete),
        (C::Output, V::Continuous),
        (C::Local, V::Constant),
        (C::Local, V::Fixed),
        (C::Local, V::Tunable),
        (C::Local, V::Discrete),
        (C::Local, V::Continuous),
        (C::Independent, V::Continuous),
    ];
    for (name, (c, v)) in names.into_iter().zip(pairs) {
        let row = match (c, Initial::default_for(c, v)) {
            (C::Parameter | C::Input, _) => settable(name, c, v, None, 1.0),
            (_, Some(Initial::Exact)) => {
                let mut r = real(name, c, v, None);
                real_mut(&mut r).start = Some(1.0);
                r
            }
            _ => real(name, c, v, None),
        };
        vars.push(row);
    }
    vars
}

#[test]
fn every_valid_pair_is_accepted() {
    let vars = all_valid_pairs();
    let root = parse(&xml_of(&info(), &vars));
    assert_eq!(
        root.child("ModelVariables").unwrap().children.len(),
        vars.len()
    );
}

/// When `$MODEL_DESCRIPTION_XML_OUT` names a directory, writes the test documents (and
/// the example's HTML page) there, so they can be checked by hand with external FMI and
/// HTML validators.
#[test]
fn write_documents_for_external_validation() {
    let Some(dir) = std::env::var_os("MODEL_DESCRIPTION_XML_OUT") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let mut both = info();
    both.model_exchange = Some(ModelExchangeCaps {
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: false,
        provides_directional_derivative: false,
    });
    let mut me_only = both;
    me_only.co_simulation = None;
    let mut bare = info();
    bare.log_categories = &[];
    bare.default_experiment = None;
    let docs = [
        ("example_me_cs.xml", xml_of(&both, &example())),
        ("example_cs.xml", xml_of(&info(), &example())),
        ("example_me.xml", xml_of(&me_only, &example())),
        ("approx_states.xml", xml_of(&info(), &approx_states())),
        ("all_valid_pairs.xml", xml_of(&info(), &all_valid_pairs())),
        (
            "one_parameter.xml",
            xml_of(&bare, &[settable("p", C::Parameter, V::Tunable, None, 2.0)]),
        ),
    ];
    for (name, xml) in docs {
        std::fs::write(dir.join(name), xml).expect("write");
    }
    let mut documented = both;
    documented.equations_html = "<p>m &#x1E8D; = k u</p>";
    let html = crate::documentation_html(&documented, &example());
    std::fs::write(dir.join("example.html"), html).expect("write");
}

// ------------------------------------------------------------------ errors

/// Asserts the table is rejected with a message containing every needle.
#[track_caller]
fn rejects(info: &ModelInfo, vars: &[ScalarVariable<M>], needles: &[&str]) {
    match model_description_xml_fmi2(info, vars) {
        Ok(_) => panic!("accepted; expected an error containing {needles:?}"),
        Err(e) => {
            let msg = e.to_string();
            for n in needles {
                assert!(msg.contains(n), "error {msg:?} does not contain {n:?}");
            }
        }
    }
}

/// The example with one row replaced.
fn example_with(i: usize, edit: impl FnOnce(&mut ScalarVariable<M>)) -> Vec<ScalarVariable<M>> {
    let mut vars = example();
    edit(&mut vars[i]);
    vars
}

#[test]
fn error_duplicate_name() {
    let vars = example_with(3, |v| v.name = "x");
    rejects(&info(), &vars, &["\"x\"", "twice"]);
}

#[test]
fn error_bad_names() {
    rejects(&info(), &example_with(0, |v| v.name = ""), &["empty name"]);
    rejects(
        &info(),
        &example_with(0, |v| v.name = "a\nb"),
        &["line feeds"],
    );
}

#[test]
fn error_unknown_dependency() {
    let vars = example_with(6, |v| v.depends_on = &["nope"]);
    rejects(&info(), &vars, &["\"y\"", "depends_on", "\"nope\""]);
    let vars = example_with(6, |v| v.initial_depends_on = &["nope"]);
    rejects(&info(), &vars, &["\"y\"", "initial_depends_on", "\"nope\""]);
    let vars = example_with(6, |v| v.depends_on = &["x", "x"]);
    rejects(&info(), &vars, &["\"y\"", "twice"]);
}

#[test]
fn error_unknown_derivative_of() {
    let vars = example_with(4, |v| real_mut(v).derivative_of = Some("nope"));
    rejects(&info(), &vars, &["\"der(x)\"", "derivative_of", "\"nope\""]);
}

#[test]
fn error_bad_derivative_of() {
    // Not a continuous Real.
    let vars = example_with(4, |v| real_mut(v).derivative_of = Some("mode"));
    rejects(
        &info(),
        &vars,
        &["\"der(x)\"", "\"mode\"", "continuous Real"],
    );
    // An input cannot be a state.
    let vars = example_with(4, |v| real_mut(v).derivative_of = Some("u"));
    rejects(&info(), &vars, &["\"der(x)\"", "\"u\"", "state"]);
    // Itself.
    let vars = example_with(4, |v| real_mut(v).derivative_of = Some("der(x)"));
    rejects(&info(), &vars, &["\"der(x)\"", "own derivative"]);
    // Two derivatives of one state.
    let vars = example_with(5, |v| real_mut(v).derivative_of = Some("x"));
    rejects(&info(), &vars, &["\"der(v)\"", "already the derivative"]);
}

#[test]
fn error_dependency_is_not_a_known() {
    // y cannot depend at run time on a parameter.
    let vars = example_with(6, |v| v.depends_on = &["m"]);
    rejects(
        &info(),
        &vars,
        &["\"y\"", "\"m\"", "inputs, continuous states"],
    );
    // Nor on another output that is not a state.
    let vars = example_with(4, |v| v.depends_on = &["y"]);
    rejects(&info(), &vars, &["\"der(x)\"", "\"y\""]);
    // During initialization, only exact variables and inputs are known.
    let vars = example_with(6, |v| v.initial_depends_on = &["k"]);
    rejects(&info(), &vars, &["\"y\"", "\"k\"", "initial=\"exact\""]);
}

#[test]
fn error_dependency_on_a_row_without_a_list() {
    // x is neither an output nor a derivative.
    let vars = example_with(2, |v| v.depends_on = &["u"]);
    rejects(&info(), &vars, &["\"x\"", "only meaningful for outputs"]);
    // mode is an output but initial exact, so not an initial unknown.
    let vars = example_with(8, |v| v.initial_depends_on = &["m"]);
    rejects(
        &info(),
        &vars,
        &["\"mode\"", "only meaningful for initial unknowns"],
    );
}

#[test]
fn error_missing_start() {
    let vars = example_with(0, |v| real_mut(v).start = None);
    rejects(
        &info(),
        &vars,
        &["\"u\"", "start value is required", "inputs"],
    );
    let vars = example_with(1, |v| real_mut(v).start = None);
    rejects(&info(), &vars, &["\"m\"", "start value is required"]);
    let vars = example_with(9, |v| {
        if let Kind::Boolean(b) = &mut v.kind {
            b.start = None;
        }
    });
    rejects(&info(), &vars, &["\"enabled\"", "start value is required"]);
    let vars = example_with(2, |v| real_mut(v).start = None);
    rejects(
        &info(),
        &vars,
        &["\"x\"", "start value is required", "exact"],
    );
}

#[test]
fn error_start_with_calculated() {
    let vars = example_with(6, |v| real_mut(v).start = Some(1.0));
    rejects(&info(), &vars, &["\"y\"", "start value", "calculated"]);
    let vars = example_with(6, |v| {
        v.initial = Some(Initial::Calculated);
        real_mut(v).start = Some(1.0);
    });
    rejects(&info(), &vars, &["\"y\"", "calculated"]);
    let vars = example_with(10, |v| {
        if let Kind::Integer(i) = &mut v.kind {
            i.start = Some(0);
        }
    });
    rejects(&info(), &vars, &["\"count\"", "calculated"]);
    let vars = example_with(11, |v| real_mut(v).start = Some(0.0));
    rejects(&info(), &vars, &["\"time\"", "independent"]);
}

#[test]
fn error_invalid_causality_variability() {
    let invalid = [
        (C::Parameter, V::Constant),
        (C::Parameter, V::Discrete),
        (C::Parameter, V::Continuous),
        (C::CalculatedParameter, V::Constant),
        (C::CalculatedParameter, V::Continuous),
        (C::Input, V::Constant),
        (C::Input, V::Fixed),
        (C::Input, V::Tunable),
        (C::Output, V::Fixed),
        (C::Output, V::Tunable),
        (C::Independent, V::Constant),
        (C::Independent, V::Discrete),
    ];
    for (c, v) in invalid {
        let vars = vec![settable("bad", c, v, None, 1.0)];
        rejects(
            &info(),
            &vars,
            &["\"bad\"", c.as_str(), v.as_str(), "cannot be combined"],
        );
    }
    let vars = vec![integer("n", C::Local, V::Continuous, None, false)];
    rejects(&info(), &vars, &["\"n\"", "only Real", "Integer"]);
}

#[test]
fn error_invalid_initial() {
    let vars = example_with(0, |v| v.initial = Some(Initial::Exact));
    rejects(&info(), &vars, &["\"u\"", "initial must not be given"]);
    let vars = example_with(1, |v| v.initial = Some(Initial::Approx));
    rejects(
        &info(),
        &vars,
        &["\"m\"", "initial=\"approx\" is not allowed"],
    );
    let vars = example_with(7, |v| v.initial = Some(Initial::Exact));
    rejects(&info(), &vars, &["\"k\"", "initial=\"exact\""]);
}

#[test]
fn error_setters() {
    let vars = example_with(0, |v| real_mut(v).set = None);
    rejects(&info(), &vars, &["\"u\"", "needs a setter"]);
    let vars = example_with(1, |v| real_mut(v).set = None);
    rejects(&info(), &vars, &["\"m\"", "needs a setter"]);
    let vars = example_with(9, |v| {
        if let Kind::Boolean(b) = &mut v.kind {
            b.set = None;
        }
    });
    rejects(&info(), &vars, &["\"enabled\"", "needs a setter"]);
    let vars = example_with(6, |v| real_mut(v).set = Some(|_, _| {}));
    rejects(&info(), &vars, &["\"y\"", "must not have a setter"]);
    let vars = example_with(7, |v| real_mut(v).set = Some(|_, _| {}));
    rejects(&info(), &vars, &["\"k\"", "must not have a setter"]);
    let vars = example_with(10, |v| {
        if let Kind::Integer(i) = &mut v.kind {
            i.set = Some(|_, _| {});
        }
    });
    rejects(&info(), &vars, &["\"count\"", "calculated", "setter"]);
}

#[test]
fn error_unknown_unit() {
    let vars = example_with(6, |v| real_mut(v).unit = Some("furlong"));
    rejects(&info(), &vars, &["\"y\"", "\"furlong\""]);
}

#[test]
fn error_values() {
    let vars = example_with(1, |v| real_mut(v).start = Some(f64::NAN));
    rejects(&info(), &vars, &["\"m\"", "start is not finite"]);
    let vars = example_with(1, |v| real_mut(v).max = Some(f64::INFINITY));
    rejects(&info(), &vars, &["\"m\"", "max is not finite"]);
    let vars = example_with(1, |v| real_mut(v).start = Some(-1.0));
    rejects(&info(), &vars, &["\"m\"", "outside"]);
    let vars = example_with(1, |v| real_mut(v).max = Some(-1.0));
    rejects(&info(), &vars, &["\"m\"", "greater than max"]);
}

#[test]
fn error_two_independent_variables() {
    let mut vars = example();
    vars.push(real("time2", C::Independent, V::Continuous, None));
    rejects(&info(), &vars, &["\"time2\"", "only one"]);
}

#[test]
fn error_model_info() {
    let mut i = info();
    i.model_identifier = "cart-pendulum";
    rejects(&i, &example(), &["\"cart-pendulum\"", "C identifier"]);
    let mut i = info();
    i.co_simulation = None;
    rejects(
        &i,
        &example(),
        &["neither Co-Simulation nor Model Exchange"],
    );
    let mut i = info();
    i.model_name = " ";
    rejects(&i, &example(), &["model name"]);
    rejects(&info(), &[], &["no variables"]);
    let mut i = info();
    i.log_categories = &[
        LogCategory {
            name: "a",
            description: "",
        },
        LogCategory {
            name: "a",
            description: "",
        },
    ];
    rejects(&i, &example(), &["\"a\"", "twice"]);
    let mut i = info();
    i.default_experiment = Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 0.0,
        tolerance: None,
    });
    rejects(&i, &example(), &["stepSize"]);
}

#[test]
fn error_control_characters() {
    let vars = example_with(0, |v| v.description = "bell\u{7}");
    rejects(&info(), &vars, &["\"u\"", "U+0007"]);
}
