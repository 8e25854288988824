//! The FMI 3.0 elements of `modelDescription.xml`, read by the same [`Parser`] as FMI
//! 2.0 (one event loop, one attribute reader, one way to say where an error is), once the root said
//! `fmiVersion="3.0"`.
//!
//! What differs from FMI 2.0: variables are typed elements (`<Float64 .../>`) directly
//! in `<ModelVariables>`, arrays have `<Dimension>` children, String and Binary start
//! values are `<Start value=".."/>` children, and `<ModelStructure>` and `derivative`
//! refer to variables by value reference (unique in FMI 3.0), not by index. Value
//! references are resolved through one hash map after the document is read, so the
//! parse stays linear in its size.

use std::collections::{HashMap, HashSet};

use super::{
    Attrs, CoSimulation, Dimension, Failure, Initial, ModelDescription, ModelExchange, Parsed,
    Parser, Unknown, Value, ValueKind, VarType, Variability, Variable,
};
use ::fmi3::schema::VarType as T3;

/// An FMI 3.0 variable element whose children (`<Dimension>`, `<Start>`) are still
/// being read.
pub(super) struct PendingFmi3<'a> {
    attrs: Attrs<'a>,
    var_type: T3,
    /// `(start, valueReference, at)` of each `<Dimension>` (`at`: its byte offset).
    dimensions: Vec<(Option<u64>, Option<u32>, usize)>,
    /// The `value` of each `<Start>` child.
    starts: Vec<String>,
    /// The `name` of each `<Alias>` child.
    aliases: Vec<String>,
}

/// Which list of `<ModelStructure>` an entry belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum StructureList {
    Output,
    ContinuousStateDerivative,
    InitialUnknown,
    EventIndicator,
}

/// A `<ModelStructure>` entry before its value references are resolved.
pub(super) struct RawUnknownFmi3 {
    list: StructureList,
    value_reference: u32,
    dependencies: Option<Vec<u32>>,
    /// Its byte offset, for [`Failure::At`].
    at: usize,
}

/// The element names of the FMI 3.0 types, for messages.
fn type_names() -> String {
    T3::ALL.map(T3::as_str).join(", ")
}

impl<'a> Parser<'a> {
    pub(super) fn open_fmi3(&mut self, parent: &str, attrs: Attrs<'a>) -> Parsed<()> {
        let element: &str = &attrs.element;
        match (parent, element) {
            ("fmiModelDescription", "CoSimulation") => {
                self.md.co_simulation = Some(CoSimulation {
                    model_identifier: attrs.required("modelIdentifier")?.to_string(),
                    needs_execution_tool: attrs.bool("needsExecutionTool")?,
                    can_handle_variable_communication_step_size: attrs
                        .bool("canHandleVariableCommunicationStepSize")?,
                    can_interpolate_inputs: false,
                    max_output_derivative_order: attrs
                        .u32("maxOutputDerivativeOrder")?
                        .unwrap_or(0),
                    can_run_asynchronuously: false,
                    can_be_instantiated_only_once_per_process: attrs
                        .bool("canBeInstantiatedOnlyOncePerProcess")?,
                    can_not_use_memory_management_functions: false,
                    can_get_and_set_fmu_state: attrs.bool("canGetAndSetFMUState")?,
                    can_serialize_fmu_state: attrs.bool("canSerializeFMUState")?,
                    provides_directional_derivative: attrs
                        .bool("providesDirectionalDerivatives")?,
                    has_event_mode: attrs.bool("hasEventMode")?,
                    provides_intermediate_update: attrs.bool("providesIntermediateUpdate")?,
                    might_return_early_from_do_step: attrs.bool("mightReturnEarlyFromDoStep")?,
                    can_return_early_after_intermediate_update: attrs
                        .bool("canReturnEarlyAfterIntermediateUpdate")?,
                    fixed_internal_step_size: attrs.f64("fixedInternalStepSize")?,
                });
            }
            ("fmiModelDescription", "ModelExchange") => {
                self.md.model_exchange = Some(ModelExchange {
                    model_identifier: attrs.required("modelIdentifier")?.to_string(),
                    can_get_and_set_fmu_state: attrs.bool("canGetAndSetFMUState")?,
                    can_serialize_fmu_state: attrs.bool("canSerializeFMUState")?,
                    provides_directional_derivative: attrs
                        .bool("providesDirectionalDerivatives")?,
                    needs_completed_integrator_step: attrs.bool("needsCompletedIntegratorStep")?,
                });
            }
            ("fmiModelDescription", "ScheduledExecution") => {
                self.md.scheduled_execution = Some(attrs.required("modelIdentifier")?.to_string());
            }
            ("TypeDefinitions", "Float64Type" | "Float32Type") => {
                if let Some(unit) = attrs.string("unit") {
                    self.simple_type_units
                        .insert(attrs.required("name")?.to_string(), unit);
                }
            }
            ("ModelVariables", _) => {
                let Some(var_type) = T3::parse(element) else {
                    return Err(Failure::At(
                        attrs.at,
                        format!(
                            "<ModelVariables> has an unknown element <{element}> \
                         (an FMI 3.0 variable is one of {})",
                            type_names()
                        ),
                    ));
                };
                self.pending_fmi3 = Some(PendingFmi3 {
                    attrs,
                    var_type,
                    dimensions: Vec::new(),
                    starts: Vec::new(),
                    aliases: Vec::new(),
                });
            }
            (_, "Dimension" | "Start" | "Alias")
                if self.pending_fmi3.is_some() && self.stack.len() >= 2 && {
                    let n = self.stack.len();
                    self.stack[n - 2] == "ModelVariables"
                } =>
            {
                let at = attrs.at;
                if element == "Alias" {
                    let name = attrs.required("name")?.to_string();
                    if let Some(p) = self.pending_fmi3.as_mut() {
                        p.aliases.push(name);
                    }
                } else if element == "Dimension" {
                    let size = attrs
                        .get("start")
                        .map(|t| {
                            t.trim()
                                .parse::<u64>()
                                .map_err(|_| attrs.invalid("start", "an unsigned integer"))
                        })
                        .transpose()?;
                    let vr = attrs.u32("valueReference")?;
                    if size.is_some() == vr.is_some() {
                        return Err(Failure::At(
                            at,
                            "<Dimension> needs exactly one of `start` and `valueReference`"
                                .to_string(),
                        ));
                    }
                    if let Some(p) = self.pending_fmi3.as_mut() {
                        p.dimensions.push((size, vr, at));
                    }
                } else {
                    let value = attrs.required("value")?.to_string();
                    if let Some(p) = self.pending_fmi3.as_mut() {
                        p.starts.push(value);
                    }
                }
            }
            ("ModelStructure", _) => {
                let list = match element {
                    "Output" => StructureList::Output,
                    "ContinuousStateDerivative" => StructureList::ContinuousStateDerivative,
                    "InitialUnknown" => StructureList::InitialUnknown,
                    "EventIndicator" => StructureList::EventIndicator,
                    // Clocked states belong to clocks, which are refused at load.
                    _ => return Ok(()),
                };
                let value_reference = attrs.required_u32("valueReference")?;
                let dependencies = attrs
                    .get("dependencies")
                    .map(|text| {
                        text.split_whitespace()
                            .map(|n| n.parse::<u32>())
                            .collect::<std::result::Result<Vec<_>, _>>()
                            .map_err(|_| {
                                attrs.invalid("dependencies", "a list of value references")
                            })
                    })
                    .transpose()?;
                self.raw_structure_fmi3.push(RawUnknownFmi3 {
                    list,
                    value_reference,
                    dependencies,
                    at: attrs.at,
                });
            }
            _ => {}
        }
        Ok(())
    }

    pub(super) fn close_fmi3(&mut self, element: &str) -> Parsed<()> {
        if self.parent() == Some("ModelVariables")
            && let Some(pending) = self.pending_fmi3.take()
        {
            debug_assert_eq!(pending.var_type.as_str(), element);
            let index = self.md.variables.len();
            for alias in &pending.aliases {
                self.md.aliases.push((alias.clone(), index));
            }
            let variable = fmi3_variable(pending)?;
            self.md.variables.push(variable);
        }
        Ok(())
    }

    pub(super) fn finish_fmi3(mut self) -> Parsed<ModelDescription> {
        let mut names = HashSet::with_capacity(self.md.variables.len());
        let mut by_vr: HashMap<u32, usize> = HashMap::with_capacity(self.md.variables.len());
        for (index, variable) in self.md.variables.iter_mut().enumerate() {
            if !names.insert(variable.name.as_str()) {
                return Err(Failure::Invalid(format!(
                    "the variable name `{}` is used twice",
                    variable.name
                )));
            }
            if by_vr.contains_key(&variable.value_reference) {
                return Err(Failure::Invalid(format!(
                    "the valueReference {} of `{}` is used by another variable too \
                     (FMI 3.0 value references are unique)",
                    variable.value_reference, variable.name
                )));
            }
            by_vr.insert(variable.value_reference, index);
            if variable.unit.is_none()
                && matches!(
                    variable.var_type.kind(),
                    ValueKind::Float64 | ValueKind::Float32
                )
                && let Some(declared) = &variable.declared_type
            {
                variable.unit = self.simple_type_units.get(declared).cloned();
            }
        }
        for (alias, index) in &self.md.aliases {
            if !names.insert(alias.as_str()) {
                return Err(Failure::Invalid(format!(
                    "the alias `{alias}` of `{}` is a name used already",
                    self.md.variables[*index].name
                )));
            }
        }
        let variables = &self.md.variables;
        // `what` names the referring attribute or element, `at` its position, both
        // only for the message.
        let resolve = |vr: u32, at: Option<usize>, what: &dyn Fn() -> String| {
            by_vr.get(&vr).copied().ok_or_else(|| {
                let message = format!(
                    "{} refers to valueReference {vr}, which no variable has",
                    what()
                );
                match at {
                    Some(at) => Failure::At(at, message),
                    None => Failure::Invalid(message),
                }
            })
        };
        // `derivative` and `<Dimension valueReference>` hold value references until
        // here (see `fmi3_variable`); they become indices.
        let mut resolved = Vec::with_capacity(variables.len());
        for variable in variables {
            let derivative = variable
                .derivative
                .map(|vr| {
                    resolve(vr as u32, None, &|| {
                        format!("the `derivative` attribute of `{}`", variable.name)
                    })
                })
                .transpose()?;
            let mut dimensions = Vec::with_capacity(variable.dimensions.len());
            for d in &variable.dimensions {
                dimensions.push(match *d {
                    Dimension::Fixed(n) => Dimension::Fixed(n),
                    Dimension::Variable(vr) => {
                        let what = || format!("a <Dimension> of `{}`", variable.name);
                        let p = resolve(vr as u32, None, &what)?;
                        let parameter = &variables[p];
                        let integer = fmi3_integer(parameter.var_type);
                        let fixed =
                            parameter.structural || parameter.variability == Variability::Constant;
                        if !integer || !fixed || parameter.is_array() {
                            return Err(Failure::Invalid(format!(
                                "{} refers to `{}`, which is not a scalar integer \
                                 structural parameter or constant",
                                what(),
                                parameter.name
                            )));
                        }
                        Dimension::Variable(p)
                    }
                });
            }
            resolved.push((derivative, dimensions));
        }
        for (variable, (derivative, dimensions)) in self.md.variables.iter_mut().zip(resolved) {
            variable.derivative = derivative;
            variable.dimensions = dimensions;
        }
        for raw in std::mem::take(&mut self.raw_structure_fmi3) {
            let at = Some(raw.at);
            let variable = resolve(raw.value_reference, at, &|| {
                "<ModelStructure> entry".to_string()
            })?;
            let dependencies = raw
                .dependencies
                .map(|deps| {
                    deps.into_iter()
                        .map(|d| {
                            resolve(d, at, &|| {
                                "<ModelStructure> entry (dependencies)".to_string()
                            })
                        })
                        .collect::<Parsed<Vec<_>>>()
                })
                .transpose()?;
            let unknown = Unknown {
                variable,
                dependencies,
            };
            match raw.list {
                StructureList::Output => self.md.outputs.push(unknown),
                StructureList::ContinuousStateDerivative => {
                    if self.md.variables[variable].derivative.is_none() {
                        return Err(Failure::At(
                            raw.at,
                            format!(
                                "<ContinuousStateDerivative> lists `{}`, which has no \
                             `derivative` attribute",
                                self.md.variables[variable].name
                            ),
                        ));
                    }
                    self.md.derivatives.push(unknown);
                }
                StructureList::InitialUnknown => self.md.initial_unknowns.push(unknown),
                StructureList::EventIndicator => {
                    self.md.event_indicators.push(unknown);
                    self.md.number_of_event_indicators = self.md.event_indicators.len();
                }
            }
        }
        Ok(self.md)
    }
}

/// Whether an FMI 3.0 type is an integer type (what may size an array).
fn fmi3_integer(var_type: VarType) -> bool {
    matches!(var_type, VarType::Fmi3(t) if t.integer_range().is_some() && t != T3::Enumeration)
}

/// Builds the variable of a closed FMI 3.0 element.
fn fmi3_variable(pending: PendingFmi3) -> Parsed<Variable> {
    let PendingFmi3 {
        attrs,
        var_type: t3,
        dimensions,
        starts,
        aliases: _,
    } = pending;
    let name = attrs.required("name")?.to_string();
    let value_reference = attrs.required_u32("valueReference")?;
    let fmi3_causality = match attrs.get("causality") {
        None => fmi3::schema::Causality::Local,
        Some(text) => fmi3::schema::Causality::parse(text)
            .ok_or_else(|| attrs.invalid("causality", "an FMI 3.0 causality"))?,
    };
    let floating = matches!(t3, T3::Float32 | T3::Float64);
    let variability = match attrs.get("variability") {
        None if floating => Variability::Continuous,
        None => Variability::Discrete,
        Some(text) => {
            Variability::parse(text).ok_or_else(|| attrs.invalid("variability", "a variability"))?
        }
    };
    if variability == Variability::Continuous && !floating {
        return Err(Failure::At(
            attrs.at,
            format!(
                "variable `{name}` is {} and cannot be continuous (only Float32 and \
             Float64 can)",
                VarType::Fmi3(t3).with_article()
            ),
        ));
    }
    let initial = attrs
        .get("initial")
        .map(|text| Initial::parse(text).ok_or_else(|| attrs.invalid("initial", "an initial")))
        .transpose()?;
    let var_type = VarType::Fmi3(t3);
    let kind = var_type.kind();
    let dims: Vec<Dimension> = dimensions
        .iter()
        .map(|&(size, vr, _)| match (size, vr) {
            (Some(n), _) => Dimension::Fixed(n),
            // A value reference for now; `finish_fmi3` makes it an index.
            (None, vr) => Dimension::Variable(vr.unwrap_or_default() as usize),
        })
        .collect();
    let is_array = !dims.is_empty();
    // The start texts: the attribute (space-separated for an array of numbers), or
    // the <Start> children (String, Binary).
    let texts: Vec<&str> = match (attrs.get("start"), starts.is_empty()) {
        (Some(_), false) => {
            return Err(Failure::At(
                attrs.at,
                format!("variable `{name}` has both a start attribute and <Start> elements"),
            ));
        }
        (Some(text), true) if matches!(kind, ValueKind::String | ValueKind::Binary) => {
            vec![text]
        }
        (Some(text), true) if is_array => text.split_whitespace().collect(),
        (Some(text), true) => vec![text],
        (None, _) => starts.iter().map(String::as_str).collect(),
    };
    let parse_one = |text: &str| {
        Value::parse_kind(kind, text).ok_or_else(|| {
            let range = match t3.integer_range() {
                Some((lo, hi)) => format!(" ({lo} to {hi})"),
                None if kind == ValueKind::Binary => " (hexadecimal bytes)".to_string(),
                None => String::new(),
            };
            Failure::At(
                attrs.at,
                format!("variable `{name}`: start=\"{text}\" is not a valid {t3}{range}"),
            )
        })
    };
    let start = if texts.is_empty() {
        None
    } else if is_array {
        let values = texts
            .into_iter()
            .map(parse_one)
            .collect::<Parsed<Vec<_>>>()?;
        let fixed: Option<u64> = dims.iter().try_fold(1u64, |n, d| match d {
            Dimension::Fixed(k) => n.checked_mul(*k),
            Dimension::Variable(_) => None,
        });
        if let Some(n) = fixed
            && n != values.len() as u64
        {
            return Err(Failure::At(
                attrs.at,
                format!(
                    "variable `{name}` has {} start values for its {n} elements",
                    values.len()
                ),
            ));
        }
        Some(Value::Array(values))
    } else if texts.len() > 1 {
        return Err(Failure::At(
            attrs.at,
            format!("the scalar `{name}` has {} start values", texts.len()),
        ));
    } else {
        Some(parse_one(texts[0])?)
    };
    let derivative = attrs.u32("derivative")?.map(|vr| vr as usize);
    if derivative.is_some() && !floating {
        return Err(Failure::At(
            attrs.at,
            format!(
                "variable `{name}` has a `derivative` but is {}",
                var_type.with_article()
            ),
        ));
    }
    Ok(Variable {
        name,
        value_reference,
        description: attrs.string("description"),
        causality: fmi3_causality.fmi2_rules(),
        variability,
        initial,
        var_type,
        declared_type: attrs.string("declaredType"),
        unit: attrs.string("unit"),
        start,
        min: attrs.string("min"),
        max: attrs.string("max"),
        // The state's value reference until `finish_fmi3` resolves it.
        derivative,
        structural: fmi3_causality == fmi3::schema::Causality::StructuralParameter,
        dimensions: dims,
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::model_description::{Dimension, ModelDescription, Value, VarType};

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Arrays" instantiationToken="{abc}">
  <CoSimulation modelIdentifier="Arrays" canGetAndSetFMUState="true" fixedInternalStepSize="0.1"/>
  <TypeDefinitions><Float64Type name="Length" unit="m"/></TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="u" valueReference="2" causality="input" start="1 2 3" declaredType="Length">
      <Dimension valueReference="1"/>
    </Float64>
    <Int8 name="m" valueReference="3" causality="output">
      <Dimension start="2"/><Dimension start="2"/>
    </Int8>
    <UInt64 name="big" valueReference="4" causality="input" start="18446744073709551615"/>
    <Binary name="b" valueReference="5" causality="input"><Start value="00ff"/></Binary>
    <String name="s" valueReference="6" causality="parameter" variability="fixed"><Start value="hi"/></String>
    <Float64 name="x" valueReference="7" causality="output" start="1" initial="exact"><Alias name="x_alias"/></Float64>
    <Float64 name="der(x)" valueReference="8" derivative="7"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="2"/>
    <Output valueReference="7"/>
    <ContinuousStateDerivative valueReference="8" dependencies="7"/>
    <InitialUnknown valueReference="8"/>
    <EventIndicator valueReference="7"/>
  </ModelStructure>
</fmiModelDescription>
"#;

    fn parse(xml: &str) -> Result<ModelDescription, String> {
        ModelDescription::parse(Path::new("t.fmu"), xml).map_err(|e| e.to_string())
    }

    #[test]
    fn reads_fmi3_variables_arrays_and_structure() {
        let md = parse(XML).unwrap();
        assert!(md.is_fmi3());
        assert_eq!(md.guid, "{abc}");
        let cs = md.co_simulation.as_ref().unwrap();
        assert!(cs.can_get_and_set_fmu_state);
        assert_eq!(cs.fixed_internal_step_size, Some(0.1));
        let (_, n) = md.variable("n").unwrap();
        assert!(n.structural);
        assert_eq!(n.causality_name(), "structuralParameter");
        let (u_index, u) = md.variable("u").unwrap();
        assert_eq!(u.dimensions, [Dimension::Variable(1)]);
        assert_eq!(u.unit.as_deref(), Some("m"));
        assert_eq!(
            u.start,
            Some(Value::Array(vec![
                Value::Real(1.0),
                Value::Real(2.0),
                Value::Real(3.0)
            ]))
        );
        assert_eq!(md.shape(u_index, |_| None).unwrap(), [3]);
        assert_eq!(md.shape(u_index, |_| Some(Value::UInt64(5))).unwrap(), [5]);
        let (m_index, m) = md.variable("m").unwrap();
        assert_eq!(m.var_type, VarType::Fmi3(fmi3::schema::VarType::Int8));
        assert_eq!(md.shape(m_index, |_| None).unwrap(), [2, 2]);
        assert_eq!(
            md.variable("big").unwrap().1.start,
            Some(Value::UInt64(u64::MAX))
        );
        assert_eq!(
            md.variable("b").unwrap().1.start,
            Some(Value::Binary(vec![0, 255]))
        );
        assert_eq!(
            md.variable("s").unwrap().1.start,
            Some(Value::String("hi".into()))
        );
        let (x, _) = md.variable("x").unwrap();
        assert_eq!(md.variable("x_alias").map(|(i, _)| i), Some(x));
        assert_eq!(md.aliases, [("x_alias".to_string(), x)]);
        let (dx, der) = md.variable("der(x)").unwrap();
        assert_eq!(der.derivative, Some(x));
        assert_eq!(md.outputs.len(), 2);
        assert_eq!(md.outputs[0].dependencies, Some(vec![u_index]));
        assert_eq!(md.derivatives[0].variable, dx);
        assert_eq!(md.initial_unknowns[0].variable, dx);
        assert_eq!(md.event_indicators[0].variable, x);
        assert_eq!(md.default_experiment.unwrap().step_size, None);
    }

    #[test]
    fn refuses_bad_fmi3_descriptions_with_the_reason() {
        let cases = [
            (
                r#"<Dimension valueReference="1"/>"#,
                r#"<Dimension valueReference="99"/>"#,
                "refers to valueReference 99",
            ),
            (
                r#"<Dimension valueReference="1"/>"#,
                r#"<Dimension valueReference="7"/>"#,
                "not a scalar integer structural parameter",
            ),
            (
                r#"<UInt64 name="big""#,
                r#"<Int128 name="big""#,
                "unknown element <Int128>",
            ),
            (
                r#"<Int8 name="m" valueReference="3" causality="output">"#,
                r#"<Int8 name="m" valueReference="3" causality="input" start="200 1 2 3">"#,
                "start=\"200\" is not a valid Int8 (-128 to 127)",
            ),
            (r#"start="1 2 3""#, r#"start="1 x 3""#, "start=\"x\""),
            (
                r#"<Start value="00ff"/>"#,
                r#"<Start value="0g"/>"#,
                "hexadecimal",
            ),
            (
                r#"derivative="7""#,
                r#"derivative="70""#,
                "refers to valueReference 70",
            ),
            (
                r#"valueReference="6""#,
                r#"valueReference="5""#,
                "valueReference 5 of `s` is used by another",
            ),
            (
                r#"<Output valueReference="7"/>"#,
                r#"<Output valueReference="77"/>"#,
                "refers to valueReference 77",
            ),
            (r#" instantiationToken="{abc}""#, "", "`instantiationToken`"),
            (
                r#"<Dimension start="2"/><Dimension start="2"/>"#,
                r#"<Dimension start="2" valueReference="1"/>"#,
                "exactly one of",
            ),
            (
                r#"<UInt64 name="big" valueReference="4" causality="input""#,
                r#"<UInt64 name="big" valueReference="4" causality="input" variability="continuous""#,
                "cannot be continuous",
            ),
            (
                r#"<Alias name="x_alias"/>"#,
                r#"<Alias name="u"/>"#,
                "the alias `u` of `x` is a name used already",
            ),
            (
                r#"causality="structuralParameter""#,
                r#"causality="structural""#,
                "causality=\"structural\"",
            ),
        ];
        for (from, to, expected) in cases {
            assert!(XML.contains(from), "{from}");
            let err = parse(&XML.replacen(from, to, 1)).unwrap_err();
            assert!(err.contains(expected), "{to}: {err}");
        }
        let err = parse(&XML.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="3.1""#)).unwrap_err();
        assert!(err.contains("not supported"), "{err}");
        assert!(parse(&XML.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="3.0.2""#)).is_ok());
    }
}
