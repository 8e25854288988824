//! `modelDescription.xml` generation, and the FMI 2.0 rules a table must follow.
//!
//! [`model_description_xml_fmi2`] first checks the table against the FMI 2.0.4 rules that
//! the schema alone does not express (causality/variability/initial combinations,
//! start values, references between variables, the `<ModelStructure>` sets), then
//! writes the document. The output is deterministic: no date, no machine data.
use std::collections::{BTreeMap, HashMap};
use std::io;

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesText, Event};

use crate::{
    Causality, DefaultExperiment, Initial, Kind, LogCategory, ModelInfo, ScalarVariable,
    UnitDefinition, Variability, format_real, guid, unit_definition,
};

/// Why a variable table cannot be turned into a valid modelDescription.
#[derive(Debug, thiserror::Error)]
pub enum XmlError {
    /// The table (or the model info) breaks an FMI 2.0 rule; the message names the
    /// variable or field and the rule.
    #[error("variable table: {0}")]
    Table(String),
}

/// Builds the error for a rule broken by one variable.
fn var_err(name: &str, msg: impl std::fmt::Display) -> XmlError {
    XmlError::Table(format!("variable \"{name}\": {msg}"))
}

/// Builds the error for a rule broken by the model as a whole.
fn model_err(msg: impl std::fmt::Display) -> XmlError {
    XmlError::Table(msg.to_string())
}

use fmi2::schema::allowed_initials;

impl<M> ScalarVariable<M> {
    /// The `initial` that applies to this variable: the declared one, else the FMI 2.0
    /// default for its causality and variability ([`Initial::default_for`]).
    pub fn effective_initial(&self) -> Option<Initial> {
        Initial::effective(self.initial, self.causality, self.variability)
    }
}

/// Checks that a string can be written into an XML 1.0 document.
fn check_xml_text(what: &str, text: &str) -> Result<(), XmlError> {
    match text.chars().find(|&c| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || c == '\u{FFFE}' || c == '\u{FFFF}'
    }) {
        Some(c) => Err(model_err(format!(
            "{what} contains the character U+{:04X}, which XML 1.0 cannot represent",
            c as u32
        ))),
        None => Ok(()),
    }
}

/// Whether `s` is a C identifier, as `modelIdentifier` must be.
fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

/// Everything derived from a checked table that the writer needs.
struct Structure {
    /// Units used by Real variables, by name.
    units: BTreeMap<&'static str, UnitDefinition>,
    /// For each row, the row index of the state it is the derivative of.
    state_of: Vec<Option<usize>>,
    /// `<Outputs>`: ascending row indices.
    outputs: Vec<usize>,
    /// `<Derivatives>`: ascending row indices.
    derivatives: Vec<usize>,
    /// `<InitialUnknowns>`: ascending row indices.
    initial_unknowns: Vec<usize>,
    /// Per row, the ascending row indices of `depends_on`.
    depends_on: Vec<Vec<usize>>,
    /// Per row, the ascending row indices of `initial_depends_on`.
    initial_depends_on: Vec<Vec<usize>>,
}

/// Checks the model info (everything but the variables).
fn check_info(info: &ModelInfo) -> Result<(), XmlError> {
    if info.model_name.trim().is_empty() {
        return Err(model_err("the model name is empty"));
    }
    if !is_c_identifier(info.model_identifier) {
        return Err(model_err(format!(
            "model identifier \"{}\" is not a C identifier",
            info.model_identifier
        )));
    }
    if info.co_simulation.is_none() && info.model_exchange.is_none() {
        return Err(model_err(
            "the model offers neither Co-Simulation nor Model Exchange",
        ));
    }
    for (what, text) in [
        ("the model name", info.model_name),
        ("the model description", info.description),
        ("the author", info.author),
        ("the version", info.version),
        ("the generation tool", info.generation_tool),
    ] {
        check_xml_text(what, text)?;
    }
    for (i, category) in info.log_categories.iter().enumerate() {
        if category.name.trim().is_empty() {
            return Err(model_err(format!(
                "log category {} has an empty name",
                i + 1
            )));
        }
        if info.log_categories[..i]
            .iter()
            .any(|c| c.name == category.name)
        {
            return Err(model_err(format!(
                "log category \"{}\" is declared twice",
                category.name
            )));
        }
        check_xml_text("a log category name", category.name)?;
        check_xml_text("a log category description", category.description)?;
    }
    if let Some(e) = &info.default_experiment {
        check_experiment(e)?;
    }
    Ok(())
}

/// Checks the values of `<DefaultExperiment>`.
fn check_experiment(e: &DefaultExperiment) -> Result<(), XmlError> {
    let values = [
        ("startTime", Some(e.start_time)),
        ("stopTime", Some(e.stop_time)),
        ("stepSize", Some(e.step_size)),
        ("tolerance", e.tolerance),
    ];
    for (name, value) in values {
        if let Some(v) = value
            && !v.is_finite()
        {
            return Err(model_err(format!(
                "default experiment: {name} is not finite"
            )));
        }
    }
    if e.stop_time < e.start_time {
        return Err(model_err(
            "default experiment: stopTime is before startTime",
        ));
    }
    if e.step_size <= 0.0 {
        return Err(model_err("default experiment: stepSize must be positive"));
    }
    if e.tolerance.is_some_and(|t| t <= 0.0) {
        return Err(model_err("default experiment: tolerance must be positive"));
    }
    Ok(())
}

/// Checks the rules that concern one row on its own. Returns its effective `initial`.
fn check_row<M>(v: &ScalarVariable<M>) -> Result<Option<Initial>, XmlError> {
    let name = v.name;
    if name.is_empty() {
        return Err(model_err("a variable has an empty name"));
    }
    if name.contains(['\r', '\n', '\t']) {
        return Err(var_err(
            name,
            "a flat name must not contain carriage returns, line feeds or tabs",
        ));
    }
    check_xml_text(&format!("the name of variable \"{name}\""), name)?;
    check_xml_text(
        &format!("the description of variable \"{name}\""),
        v.description,
    )?;

    // Causality and variability (FMI 2.0 section 2.2.7).
    let Some(allowed) = allowed_initials(v.causality, v.variability) else {
        return Err(var_err(
            name,
            format!(
                "causality=\"{}\" cannot be combined with variability=\"{}\"",
                v.causality.as_str(),
                v.variability.as_str()
            ),
        ));
    };
    if v.variability == Variability::Continuous && !matches!(v.kind, Kind::Real(_)) {
        return Err(var_err(
            name,
            format!(
                "only Real variables can be continuous, this one is {}",
                v.kind.var_type().as_str()
            ),
        ));
    }

    // initial.
    if let Some(initial) = v.initial
        && !allowed.contains(&initial)
    {
        return Err(var_err(
            name,
            if allowed.is_empty() {
                format!(
                    "initial must not be given for causality=\"{}\"",
                    v.causality.as_str()
                )
            } else {
                format!(
                    "initial=\"{}\" is not allowed with causality=\"{}\" and variability=\"{}\"",
                    initial.as_str(),
                    v.causality.as_str(),
                    v.variability.as_str()
                )
            },
        ));
    }
    let initial = v.initial.or_else(|| allowed.first().copied());

    // start.
    let has_start = v.kind.start_text().is_some();
    let start_required = matches!(initial, Some(Initial::Exact | Initial::Approx))
        || v.causality == Causality::Input;
    if v.causality == Causality::Independent && has_start {
        return Err(var_err(
            name,
            "the independent variable must not have a start value",
        ));
    }
    if initial == Some(Initial::Calculated) && has_start {
        return Err(var_err(
            name,
            "it has a start value but its initial is \"calculated\" (computed by the model); \
             declare initial exact or approx, or remove the start value",
        ));
    }
    if start_required && !has_start {
        let why = if v.causality == Causality::Input {
            "inputs".to_owned()
        } else {
            format!("initial=\"{}\"", initial.map_or("", Initial::as_str))
        };
        return Err(var_err(name, format!("a start value is required ({why})")));
    }

    // Setter.
    let settable = v.kind.is_settable();
    match v.causality {
        Causality::Parameter | Causality::Input if !settable => {
            return Err(var_err(
                name,
                format!("a {} needs a setter", v.causality.as_str()),
            ));
        }
        Causality::Output | Causality::CalculatedParameter | Causality::Independent if settable => {
            return Err(var_err(
                name,
                format!(
                    "causality=\"{}\" is computed by the model and must not have a setter",
                    v.causality.as_str()
                ),
            ));
        }
        _ => {}
    }
    // A setter is what the importer calls to set a start value, so the variable must
    // be one the standard lets an importer set.
    if settable
        && !fmi2::schema::settable_before_initialization(v.causality, v.variability, initial)
    {
        return Err(var_err(
            name,
            if v.variability == Variability::Constant {
                "a constant must not have a setter"
            } else {
                "a variable with initial=\"calculated\" must not have a setter"
            },
        ));
    }

    // Values.
    match &v.kind {
        Kind::Real(r) => {
            if let Some(unit) = r.unit
                && unit_definition(unit).is_none()
            {
                return Err(var_err(
                    name,
                    format!("unit \"{unit}\" has no entry in the unit table"),
                ));
            }
            for (what, value) in [
                ("start", r.start),
                ("min", r.min),
                ("max", r.max),
                ("nominal", r.nominal),
            ] {
                if value.is_some_and(|x| !x.is_finite()) {
                    return Err(var_err(name, format!("{what} is not finite")));
                }
            }
            check_bounds(name, r.start, r.min, r.max)?;
        }
        Kind::Integer(i) => check_bounds(name, i.start, i.min, i.max)?,
        Kind::Boolean(_) => {}
    }
    Ok(initial)
}

/// Checks `min <= max` and `min <= start <= max` for the bounds that are given.
fn check_bounds<T: PartialOrd + std::fmt::Display + Copy>(
    name: &str,
    start: Option<T>,
    min: Option<T>,
    max: Option<T>,
) -> Result<(), XmlError> {
    if let (Some(lo), Some(hi)) = (min, max)
        && lo > hi
    {
        return Err(var_err(name, format!("min {lo} is greater than max {hi}")));
    }
    if let Some(s) = start
        && (min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi))
    {
        return Err(var_err(name, format!("start {s} is outside [min, max]")));
    }
    Ok(())
}

/// Checks a whole table and derives the `<ModelStructure>` and `<UnitDefinitions>`.
fn analyse<M>(info: &ModelInfo, variables: &[ScalarVariable<M>]) -> Result<Structure, XmlError> {
    check_info(info)?;
    if variables.is_empty() {
        return Err(model_err("the table has no variables"));
    }
    if u32::try_from(variables.len()).is_err() {
        return Err(model_err("the table has more rows than value references"));
    }

    let mut index: HashMap<&str, usize> = HashMap::with_capacity(variables.len());
    for (i, v) in variables.iter().enumerate() {
        if let Some(first) = index.insert(v.name, i) {
            return Err(var_err(
                v.name,
                format!("the name is used twice (value references {first} and {i})"),
            ));
        }
    }

    let mut initial = Vec::with_capacity(variables.len());
    let mut units = BTreeMap::new();
    for v in variables {
        initial.push(check_row(v)?);
        if let Kind::Real(r) = &v.kind
            && let Some(unit) = r.unit
            && let Some(def) = unit_definition(unit)
        {
            units.insert(def.name, def);
        }
    }
    if let [_, second, ..] = variables
        .iter()
        .filter(|v| v.causality == Causality::Independent)
        .collect::<Vec<_>>()[..]
    {
        return Err(var_err(
            second.name,
            "there can be only one variable with causality=\"independent\"",
        ));
    }

    // States and derivatives.
    let mut state_of = vec![None; variables.len()];
    let mut derivative_of_state: HashMap<usize, usize> = HashMap::new();
    for (i, v) in variables.iter().enumerate() {
        let Kind::Real(r) = &v.kind else { continue };
        let Some(state_name) = r.derivative_of else {
            continue;
        };
        let Some(&s) = index.get(state_name) else {
            return Err(var_err(
                v.name,
                format!("derivative_of names \"{state_name}\", which is not a variable"),
            ));
        };
        if s == i {
            return Err(var_err(v.name, "a variable cannot be its own derivative"));
        }
        let state = &variables[s];
        if !matches!(state.kind, Kind::Real(_)) || state.variability != Variability::Continuous {
            return Err(var_err(
                v.name,
                format!("derivative_of names \"{state_name}\", which is not a continuous Real"),
            ));
        }
        if matches!(state.causality, Causality::Input | Causality::Independent) {
            return Err(var_err(
                v.name,
                format!(
                    "derivative_of names \"{state_name}\", whose causality \"{}\" cannot be a state",
                    state.causality.as_str()
                ),
            ));
        }
        if v.variability != Variability::Continuous
            || matches!(v.causality, Causality::Input | Causality::Independent)
        {
            return Err(var_err(
                v.name,
                "a state derivative must be a continuous local or output",
            ));
        }
        if let Some(&other) = derivative_of_state.get(&s) {
            return Err(var_err(
                v.name,
                format!(
                    "\"{}\" is already the derivative of \"{state_name}\"",
                    variables[other].name
                ),
            ));
        }
        derivative_of_state.insert(s, i);
        state_of[i] = Some(s);
    }
    let is_state: Vec<bool> = (0..variables.len())
        .map(|i| derivative_of_state.contains_key(&i))
        .collect();

    // The three unknown lists, in ascending index order by construction.
    let outputs: Vec<usize> = (0..variables.len())
        .filter(|&i| variables[i].causality == Causality::Output)
        .collect();
    let derivatives: Vec<usize> = (0..variables.len())
        .filter(|&i| state_of[i].is_some())
        .collect();
    let not_exact = |i: usize| matches!(initial[i], Some(Initial::Approx | Initial::Calculated));
    let initial_unknowns: Vec<usize> = (0..variables.len())
        .filter(|&i| {
            let v = &variables[i];
            (v.causality == Causality::Output && not_exact(i))
                || v.causality == Causality::CalculatedParameter
                // Section 2.2.8, item (3): states and derivatives, whenever <Derivatives>
                // is present (so also for a Co-Simulation FMU that exposes them).
                || ((is_state[i] || state_of[i].is_some()) && not_exact(i))
        })
        .collect();

    // Dependencies.
    let resolve = |v: &ScalarVariable<M>, list: &[&str], field: &str| {
        let mut out = Vec::with_capacity(list.len());
        for dep in list {
            let Some(&d) = index.get(dep) else {
                return Err(var_err(
                    v.name,
                    format!("{field} names \"{dep}\", which is not a variable"),
                ));
            };
            if out.contains(&d) {
                return Err(var_err(v.name, format!("{field} lists \"{dep}\" twice")));
            }
            out.push(d);
        }
        out.sort_unstable();
        Ok(out)
    };
    let mut depends_on = Vec::with_capacity(variables.len());
    let mut initial_depends_on = Vec::with_capacity(variables.len());
    for (i, v) in variables.iter().enumerate() {
        let deps = resolve(v, v.depends_on, "depends_on")?;
        if !(deps.is_empty() || outputs.contains(&i) || derivatives.contains(&i)) {
            return Err(var_err(
                v.name,
                "depends_on is only meaningful for outputs and state derivatives",
            ));
        }
        for &d in &deps {
            let known = &variables[d];
            if !(matches!(known.causality, Causality::Input | Causality::Independent)
                || is_state[d])
            {
                return Err(var_err(
                    v.name,
                    format!(
                        "depends_on lists \"{}\", but run-time dependencies can only be inputs, \
                         continuous states or the independent variable",
                        known.name
                    ),
                ));
            }
        }
        depends_on.push(deps);

        let deps = resolve(v, v.initial_depends_on, "initial_depends_on")?;
        if !deps.is_empty() && !initial_unknowns.contains(&i) {
            return Err(var_err(
                v.name,
                "initial_depends_on is only meaningful for initial unknowns \
                 (outputs, calculated parameters, states and derivatives computed during \
                 initialization)",
            ));
        }
        for &d in &deps {
            let known = &variables[d];
            if !(matches!(known.causality, Causality::Input | Causality::Independent)
                || initial[d] == Some(Initial::Exact))
            {
                return Err(var_err(
                    v.name,
                    format!(
                        "initial_depends_on lists \"{}\", but initialization dependencies can \
                         only be inputs, variables with initial=\"exact\" or the independent \
                         variable",
                        known.name
                    ),
                ));
            }
        }
        initial_depends_on.push(deps);
    }

    Ok(Structure {
        units,
        state_of,
        outputs,
        derivatives,
        initial_unknowns,
        depends_on,
        initial_depends_on,
    })
}

/// `true`/`false`, as `xs:boolean` spells them.
fn xml_bool(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// Space-separated 1-based indices.
fn index_list(rows: &[usize]) -> String {
    rows.iter()
        .map(|r| (r + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Attribute list under construction: `(name, value)` in writing order.
type Attrs = Vec<(&'static str, String)>;

/// Writes `<name attrs.../>`.
fn empty(w: &mut Writer<Vec<u8>>, name: &str, attrs: &Attrs) -> io::Result<()> {
    w.create_element(name)
        .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())))
        .write_empty()?;
    Ok(())
}

/// Renders `modelDescription.xml` for a model.
///
/// Value references are row indices. `<ModelStructure>` is derived from the table:
/// `<Outputs>` are the rows with causality output, `<Derivatives>` the rows with a
/// `derivative_of`, and `<InitialUnknowns>` the outputs whose effective `initial` is
/// approx or calculated, the calculated parameters and, when `<Derivatives>` is
/// present, the states and derivatives whose effective `initial` is approx or
/// calculated (FMI 2.0 section 2.2.8). Each `<Unknown>` gets a `dependencies`
/// attribute from `depends_on` (outputs, derivatives) or `initial_depends_on`
/// (initial unknowns); an empty list is written as `dependencies=""`.
///
/// The table is checked first; an [`XmlError`] names the variable (or model field)
/// and the rule it breaks:
///
/// - model: empty name; `model_identifier` not a C identifier; neither Co-Simulation
///   nor Model Exchange; an empty table; empty or duplicate log category names;
///   a non-finite, negative-step or reversed default experiment;
/// - names: empty, duplicate, or containing CR, LF or TAB;
/// - a causality/variability pair the FMI 2.0 table does not allow, or a non-Real
///   continuous variable;
/// - an `initial` not allowed for the pair (any `initial` on inputs and the
///   independent variable);
/// - no start value although one is required (inputs, effective initial exact or
///   approx), or a start value although none is allowed (effective initial
///   calculated, the independent variable);
/// - a missing setter on a parameter or input, or a setter on an output, calculated
///   parameter, the independent variable, a constant or a calculated variable;
/// - a unit without an entry in [`unit_definition`]; a non-finite start, min, max or
///   nominal; `min > max` or a start outside `[min, max]`;
/// - a `derivative_of` naming an unknown variable, itself, or something that is not
///   a continuous local/output Real, a derivative that is not itself continuous
///   local/output, or two derivatives of one state; more than one independent
///   variable;
/// - a dependency naming an unknown variable or listed twice; `depends_on` on a row
///   that is neither an output nor a derivative, or listing something that is not an
///   input, a state or the independent variable; `initial_depends_on` on a row that
///   is not an initial unknown, or listing something that is not an input, a
///   variable with effective initial exact, or the independent variable;
/// - text that XML 1.0 cannot represent (control characters).
pub fn model_description_xml_fmi2<M>(
    info: &ModelInfo,
    variables: &[ScalarVariable<M>],
) -> Result<String, XmlError> {
    let structure = analyse(info, variables)?;
    let bytes = write_document(info, variables, &structure)
        .map_err(|e| model_err(format!("writing the XML failed: {e}")))?;
    String::from_utf8(bytes).map_err(|e| model_err(format!("the XML is not UTF-8: {e}")))
}

/// Writes the checked table.
fn write_document<M>(
    info: &ModelInfo,
    variables: &[ScalarVariable<M>],
    s: &Structure,
) -> io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;

    let mut root: Attrs = vec![
        ("fmiVersion", "2.0".into()),
        ("modelName", info.model_name.into()),
        ("guid", guid(info, variables)),
    ];
    push_model_attributes(&mut root, info);
    root.push(("numberOfEventIndicators", "0".into()));

    w.create_element("fmiModelDescription")
        .with_attributes(root.iter().map(|(k, v)| (*k, v.as_str())))
        .write_inner_content(|w| {
            if let Some(me) = &info.model_exchange {
                let attrs: Attrs = vec![
                    ("modelIdentifier", info.model_identifier.into()),
                    (
                        "canGetAndSetFMUstate",
                        xml_bool(me.can_get_and_set_fmu_state).into(),
                    ),
                    (
                        "canSerializeFMUstate",
                        xml_bool(me.can_serialize_fmu_state).into(),
                    ),
                    (
                        "providesDirectionalDerivative",
                        xml_bool(me.provides_directional_derivative).into(),
                    ),
                ];
                empty(w, "ModelExchange", &attrs)?;
            }
            if let Some(cs) = &info.co_simulation {
                let attrs: Attrs = vec![
                    ("modelIdentifier", info.model_identifier.into()),
                    (
                        "canHandleVariableCommunicationStepSize",
                        xml_bool(cs.can_handle_variable_communication_step_size).into(),
                    ),
                    (
                        "canGetAndSetFMUstate",
                        xml_bool(cs.can_get_and_set_fmu_state).into(),
                    ),
                    (
                        "canSerializeFMUstate",
                        xml_bool(cs.can_serialize_fmu_state).into(),
                    ),
                    (
                        "providesDirectionalDerivative",
                        xml_bool(cs.provides_directional_derivative).into(),
                    ),
                ];
                empty(w, "CoSimulation", &attrs)?;
            }
            write_units(w, s)?;
            write_log_categories(w, info.log_categories)?;
            write_default_experiment(w, info)?;
            w.create_element("ModelVariables")
                .write_inner_content(|w| {
                    for (i, v) in variables.iter().enumerate() {
                        write_variable(w, i, v, s)?;
                    }
                    Ok(())
                })?;
            write_model_structure(w, s)?;
            Ok(())
        })?;

    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    Ok(bytes)
}

/// `<UnitDefinitions>`, sorted by unit name; omitted when no Real has a unit.
fn write_units(w: &mut Writer<Vec<u8>>, s: &Structure) -> io::Result<()> {
    if s.units.is_empty() {
        return Ok(());
    }
    w.create_element("UnitDefinitions")
        .write_inner_content(|w| {
            for def in s.units.values() {
                let unit = w.create_element("Unit").with_attribute(("name", def.name));
                if def.base.is_dimensionless() {
                    // <BaseUnit> is optional; without it the unit is dimensionless.
                    unit.write_empty()?;
                } else {
                    unit.write_inner_content(|w| {
                        let attrs: Attrs = def
                            .base
                            .exponents()
                            .iter()
                            .filter(|&&(_, e)| e != 0)
                            .map(|&(k, e)| (k, e.to_string()))
                            .collect();
                        empty(w, "BaseUnit", &attrs)
                    })?;
                }
            }
            Ok(())
        })?;
    Ok(())
}

/// The root attributes after the identity, as both standards spell them: the
/// non-empty `description`, `author`, `version` and `generationTool`, and
/// `variableNamingConvention`.
fn push_model_attributes(root: &mut Attrs, info: &ModelInfo) {
    for (key, value) in [
        ("description", info.description),
        ("author", info.author),
        ("version", info.version),
        ("generationTool", info.generation_tool),
    ] {
        if !value.is_empty() {
            root.push((key, value.into()));
        }
    }
    root.push(("variableNamingConvention", "flat".into()));
}

/// `<DefaultExperiment>`, when the model has one (the same in both standards).
fn write_default_experiment(w: &mut Writer<Vec<u8>>, info: &ModelInfo) -> io::Result<()> {
    if let Some(e) = &info.default_experiment {
        let mut attrs: Attrs = vec![
            ("startTime", format_real(e.start_time)),
            ("stopTime", format_real(e.stop_time)),
        ];
        if let Some(t) = e.tolerance {
            attrs.push(("tolerance", format_real(t)));
        }
        attrs.push(("stepSize", format_real(e.step_size)));
        empty(w, "DefaultExperiment", &attrs)?;
    }
    Ok(())
}

/// `<LogCategories>`; omitted when there are none.
fn write_log_categories(w: &mut Writer<Vec<u8>>, categories: &[LogCategory]) -> io::Result<()> {
    if categories.is_empty() {
        return Ok(());
    }
    w.create_element("LogCategories").write_inner_content(|w| {
        for c in categories {
            let mut attrs: Attrs = vec![("name", c.name.into())];
            if !c.description.is_empty() {
                attrs.push(("description", c.description.into()));
            }
            empty(w, "Category", &attrs)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// The attributes every variable has in both standards, in their order: `name`,
/// `valueReference` (the row), `description`, `causality`, `variability`, `initial`.
fn variable_attributes<M>(row: usize, v: &ScalarVariable<M>) -> Attrs {
    let mut attrs: Attrs = vec![("name", v.name.into()), ("valueReference", row.to_string())];
    if !v.description.is_empty() {
        attrs.push(("description", v.description.into()));
    }
    attrs.push(("causality", v.causality.as_str().into()));
    attrs.push(("variability", v.variability.as_str().into()));
    if let Some(initial) = v.initial {
        attrs.push(("initial", initial.as_str().into()));
    }
    attrs
}

/// One `<ScalarVariable>` with its type element, preceded by an index comment.
fn write_variable<M>(
    w: &mut Writer<Vec<u8>>,
    row: usize,
    v: &ScalarVariable<M>,
    s: &Structure,
) -> io::Result<()> {
    w.write_event(Event::Comment(BytesText::from_escaped(format!(
        " Index for next variable = {} ",
        row + 1
    ))))?;
    let attrs = variable_attributes(row, v);

    let (element, type_attrs): (&str, Attrs) = match &v.kind {
        Kind::Real(r) => {
            let mut a: Attrs = Vec::new();
            if let Some(unit) = r.unit {
                a.push(("unit", unit.into()));
            }
            for (key, value) in [
                ("start", r.start),
                ("min", r.min),
                ("max", r.max),
                ("nominal", r.nominal),
            ] {
                if let Some(x) = value {
                    a.push((key, format_real(x)));
                }
            }
            if let Some(state) = s.state_of[row] {
                a.push(("derivative", (state + 1).to_string()));
            }
            ("Real", a)
        }
        Kind::Integer(i) => {
            let mut a: Attrs = Vec::new();
            for (key, value) in [("start", i.start), ("min", i.min), ("max", i.max)] {
                if let Some(x) = value {
                    a.push((key, x.to_string()));
                }
            }
            ("Integer", a)
        }
        Kind::Boolean(b) => {
            let mut a: Attrs = Vec::new();
            if let Some(x) = b.start {
                a.push(("start", xml_bool(x).into()));
            }
            ("Boolean", a)
        }
    };
    w.create_element("ScalarVariable")
        .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())))
        .write_inner_content(|w| empty(w, element, &type_attrs))?;
    Ok(())
}

/// `<ModelStructure>` with its non-empty unknown lists.
fn write_model_structure(w: &mut Writer<Vec<u8>>, s: &Structure) -> io::Result<()> {
    // (element, its rows, the dependency list of each row)
    type UnknownList<'a> = (&'static str, &'a [usize], &'a [Vec<usize>]);
    let lists: [UnknownList; 3] = [
        ("Outputs", &s.outputs, &s.depends_on),
        ("Derivatives", &s.derivatives, &s.depends_on),
        (
            "InitialUnknowns",
            &s.initial_unknowns,
            &s.initial_depends_on,
        ),
    ];
    if lists.iter().all(|(_, rows, _)| rows.is_empty()) {
        empty(w, "ModelStructure", &Vec::new())?;
        return Ok(());
    }
    w.create_element("ModelStructure")
        .write_inner_content(|w| {
            for (name, rows, deps) in lists {
                if rows.is_empty() {
                    continue;
                }
                w.create_element(name).write_inner_content(|w| {
                    for &row in rows {
                        let attrs: Attrs = vec![
                            ("index", (row + 1).to_string()),
                            ("dependencies", index_list(&deps[row])),
                        ];
                        empty(w, "Unknown", &attrs)?;
                    }
                    Ok(())
                })?;
            }
            Ok(())
        })?;
    Ok(())
}

mod fmi3;
pub use fmi3::{TIME_NAME, model_description_xml_fmi3};

#[cfg(test)]
mod tests;
