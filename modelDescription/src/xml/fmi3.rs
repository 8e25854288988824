//! The FMI 3.0 view of a variable table: the same checked table, written as an
//! FMI 3.0 `modelDescription.xml`.
//!
//! The table's rules are FMI 2.0's ([`analyse`]); FMI 3.0 keeps them for the kinds of
//! variables a table can hold. What changes is the spelling:
//!
//! - the type elements: Real is `<Float64>`, Integer `<Int32>`, Boolean `<Boolean>`,
//!   with the variable's attributes on the type element itself;
//! - `instantiationToken` instead of `guid`: the same value, the table's GUID, so the
//!   two builds of one table carry one identity;
//! - the capability flags' FMI 3.0 names, `providesAdjointDerivatives` (from the same
//!   partial derivatives as the directional ones) and `hasEventMode="false"`;
//! - `<ModelStructure>` lists `<Output>`, `<ContinuousStateDerivative>` and
//!   `<InitialUnknown>` elements whose `valueReference` and `dependencies` are value
//!   references, not 1-based indices;
//! - the `derivative` attribute names the state's value reference;
//! - FMI 3.0 requires an independent variable: `time` is added, with the value
//!   reference after the table's last, so every table row keeps its value reference.

use super::*;

/// The name of the independent variable the FMI 3.0 view adds.
pub const TIME_NAME: &str = "time";

/// Renders the FMI 3.0 `modelDescription.xml` of a table, with `log_categories` (the
/// FMI 3.0 build's, whose descriptions name FMI 3.0 statuses) in `<LogCategories>`.
///
/// The table is checked as for [`model_description_xml_fmi2`]; in addition it must not
/// declare an independent variable or a variable named `time`, because this view
/// adds `time` itself.
pub fn model_description_xml_fmi3<M>(
    info: &ModelInfo,
    variables: &[ScalarVariable<M>],
    log_categories: &[LogCategory],
) -> Result<String, XmlError> {
    let structure = analyse(info, variables)?;
    if let Some(v) = variables
        .iter()
        .find(|v| v.causality == Causality::Independent || v.name == TIME_NAME)
    {
        return Err(var_err(
            v.name,
            "the FMI 3.0 view adds the independent variable \"time\" itself; the table must not declare one",
        ));
    }
    let bytes = write_document(info, variables, &structure, log_categories)
        .map_err(|e| model_err(format!("writing the XML failed: {e}")))?;
    String::from_utf8(bytes).map_err(|e| model_err(format!("the XML is not UTF-8: {e}")))
}

/// Space-separated value references (row indices).
fn reference_list(rows: &[usize]) -> String {
    rows.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

fn write_document<M>(
    info: &ModelInfo,
    variables: &[ScalarVariable<M>],
    s: &Structure,
    log_categories: &[LogCategory],
) -> io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;

    let mut root: Attrs = vec![
        ("fmiVersion", "3.0".into()),
        ("modelName", info.model_name.into()),
        ("instantiationToken", guid(info, variables)),
    ];
    push_model_attributes(&mut root, info);

    w.create_element("fmiModelDescription")
        .with_attributes(root.iter().map(|(k, v)| (*k, v.as_str())))
        .write_inner_content(|w| {
            if let Some(me) = &info.model_exchange {
                let mut attrs: Attrs = vec![("modelIdentifier", info.model_identifier.into())];
                push_capabilities(
                    &mut attrs,
                    me.can_get_and_set_fmu_state,
                    me.can_serialize_fmu_state,
                    me.provides_directional_derivative,
                );
                empty(w, "ModelExchange", &attrs)?;
            }
            if let Some(cs) = &info.co_simulation {
                let mut attrs: Attrs = vec![
                    ("modelIdentifier", info.model_identifier.into()),
                    (
                        "canHandleVariableCommunicationStepSize",
                        xml_bool(cs.can_handle_variable_communication_step_size).into(),
                    ),
                ];
                push_capabilities(
                    &mut attrs,
                    cs.can_get_and_set_fmu_state,
                    cs.can_serialize_fmu_state,
                    cs.provides_directional_derivative,
                );
                attrs.push(("hasEventMode", "false".into()));
                empty(w, "CoSimulation", &attrs)?;
            }
            write_units(w, s)?;
            write_log_categories(w, log_categories)?;
            write_default_experiment(w, info)?;
            w.create_element("ModelVariables")
                .write_inner_content(|w| {
                    let time: Attrs = vec![
                        ("name", TIME_NAME.into()),
                        ("valueReference", variables.len().to_string()),
                        (
                            "description",
                            "simulation time, the independent variable".into(),
                        ),
                        ("causality", Causality::Independent.as_str().into()),
                        ("variability", Variability::Continuous.as_str().into()),
                    ];
                    empty(w, "Float64", &time)?;
                    for (i, v) in variables.iter().enumerate() {
                        write_variable(w, i, v, s)?;
                    }
                    Ok(())
                })?;
            write_model_structure(w, s)
        })?;

    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    Ok(bytes)
}

/// The capability flags both interface elements carry, in FMI 3.0's spelling; the
/// adjoint derivatives come from the same partial derivatives as the directional ones.
fn push_capabilities(attrs: &mut Attrs, get_set: bool, serialize: bool, derivatives: bool) {
    attrs.push(("canGetAndSetFMUState", xml_bool(get_set).into()));
    attrs.push(("canSerializeFMUState", xml_bool(serialize).into()));
    attrs.push((
        "providesDirectionalDerivatives",
        xml_bool(derivatives).into(),
    ));
    attrs.push(("providesAdjointDerivatives", xml_bool(derivatives).into()));
}

/// One variable: its type element carries every attribute.
fn write_variable<M>(
    w: &mut Writer<Vec<u8>>,
    row: usize,
    v: &ScalarVariable<M>,
    s: &Structure,
) -> io::Result<()> {
    let mut attrs = variable_attributes(row, v);
    let element = match &v.kind {
        Kind::Real(r) => {
            if let Some(unit) = r.unit {
                attrs.push(("unit", unit.into()));
            }
            for (key, value) in [
                ("min", r.min),
                ("max", r.max),
                ("nominal", r.nominal),
                ("start", r.start),
            ] {
                if let Some(x) = value {
                    attrs.push((key, format_real(x)));
                }
            }
            if let Some(state) = s.state_of[row] {
                attrs.push(("derivative", state.to_string()));
            }
            "Float64"
        }
        Kind::Integer(i) => {
            for (key, value) in [("min", i.min), ("max", i.max), ("start", i.start)] {
                if let Some(x) = value {
                    attrs.push((key, x.to_string()));
                }
            }
            "Int32"
        }
        Kind::Boolean(b) => {
            if let Some(x) = b.start {
                attrs.push(("start", xml_bool(x).into()));
            }
            "Boolean"
        }
    };
    empty(w, element, &attrs)
}

/// `<ModelStructure>`: the outputs, the state derivatives and the initial unknowns, in
/// that order (the schema's), each by value reference with its dependencies.
fn write_model_structure(w: &mut Writer<Vec<u8>>, s: &Structure) -> io::Result<()> {
    type UnknownList<'a> = (&'static str, &'a [usize], &'a [Vec<usize>]);
    let lists: [UnknownList; 3] = [
        ("Output", &s.outputs, &s.depends_on),
        ("ContinuousStateDerivative", &s.derivatives, &s.depends_on),
        ("InitialUnknown", &s.initial_unknowns, &s.initial_depends_on),
    ];
    if lists.iter().all(|(_, rows, _)| rows.is_empty()) {
        return empty(w, "ModelStructure", &Vec::new());
    }
    w.create_element("ModelStructure")
        .write_inner_content(|w| {
            for (name, rows, deps) in lists {
                for &row in rows {
                    let attrs: Attrs = vec![
                        ("valueReference", row.to_string()),
                        ("dependencies", reference_list(&deps[row])),
                    ];
                    empty(w, name, &attrs)?;
                }
            }
            Ok(())
        })?;
    Ok(())
}
