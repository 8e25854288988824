//! `cosim info`: a readable account of an FMU, in the manner of `fmpy info`.

use std::borrow::Cow;
use std::fmt::Write as _;

use crate::{Dimension, ModelDescription, UnpackedFmu, Value, Variable};

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn show_value(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    }
}

/// Formats the model information, default experiment, capabilities and variable
/// table of an unpacked FMU.
pub fn info_text(fmu: &UnpackedFmu) -> String {
    describe(fmu.model_description(), &fmu.platforms())
}

/// [`info_text`] of the FMU at `path`, read from the archive without extracting it.
pub fn info_of(path: &std::path::Path, limits: &crate::Limits) -> crate::Result<String> {
    let (md, platforms) = crate::inspect(path, limits)?;
    Ok(describe(&md, &platforms))
}

/// Appends `n` spaces to `out`, a slice at a time.
fn push_spaces(out: &mut String, mut n: usize) {
    const SPACES: &str = "                                                                ";
    while n > 0 {
        let chunk = n.min(SPACES.len());
        out.push_str(&SPACES[..chunk]);
        n -= chunk;
    }
}

/// Formats a model description (and the platforms the archive has binaries for).
pub fn describe(md: &ModelDescription, platforms: &[String]) -> String {
    let mut bytes = Vec::new();
    // Writing into a Vec cannot fail, and every piece is a &str.
    let _ = write_description(md, platforms, &mut bytes);
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// The text is written to the destination in pieces of about this size, so that a
/// large model's table is never held whole.
const PIECE: usize = 64 * 1024;

/// Hands `out` to `dest` once it holds a piece's worth.
fn pass_on(out: &mut String, dest: &mut dyn std::io::Write) -> std::io::Result<()> {
    if out.len() >= PIECE {
        dest.write_all(out.as_bytes())?;
        out.clear();
    }
    Ok(())
}

/// The cells of `v`'s row in the variable table. They borrow from the description
/// where they can.
fn cells<'m>(md: &'m ModelDescription, v: &'m Variable) -> [Cow<'m, str>; 7] {
    // An array's type shows its dimensions: `Float64[3]`, `Int8[n, 2]`.
    let var_type = if v.is_array() {
        let dims: Vec<String> = v
            .dimensions
            .iter()
            .map(|d| match d {
                Dimension::Fixed(n) => n.to_string(),
                Dimension::Variable(i) => md.variables[*i].name.clone(),
            })
            .collect();
        Cow::Owned(format!("{}[{}]", v.var_type.as_str(), dims.join(", ")))
    } else {
        Cow::Borrowed(v.var_type.as_str())
    };
    [
        Cow::Borrowed(v.name.as_str()),
        var_type,
        Cow::Borrowed(v.causality_name()),
        Cow::Borrowed(v.variability.as_str()),
        v.start
            .as_ref()
            .map_or(Cow::Borrowed(""), |s| Cow::Owned(show_value(s))),
        Cow::Borrowed(v.unit.as_deref().unwrap_or_default()),
        Cow::Borrowed(v.description.as_deref().unwrap_or_default()),
    ]
}

/// [`describe`] into `dest`, a piece at a time: the variable table of a large model
/// goes out as it is formatted (its column widths are taken in a first pass).
pub fn write_description(
    md: &ModelDescription,
    platforms: &[String],
    dest: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let mut out = String::with_capacity(PIECE + 4096);
    let row = |out: &mut String, key: &str, value: &str| {
        let _ = writeln!(out, "  {key:<40} {value}");
    };
    let _ = writeln!(out, "Model Info\n");
    row(&mut out, "FMI Version", &md.fmi_version);
    let mut kinds = Vec::new();
    if md.co_simulation.is_some() {
        kinds.push("Co-Simulation");
    }
    if md.model_exchange.is_some() {
        kinds.push("Model Exchange");
    }
    if md.scheduled_execution.is_some() {
        kinds.push("Scheduled Execution");
    }
    row(&mut out, "FMI Type", &kinds.join(", "));
    row(&mut out, "Model Name", &md.model_name);
    if let Some(cs) = &md.co_simulation {
        row(&mut out, "Model Identifier", &cs.model_identifier);
    } else if let Some(me) = &md.model_exchange {
        row(&mut out, "Model Identifier", &me.model_identifier);
    }
    row(
        &mut out,
        if md.is_fmi3() {
            "Instantiation Token"
        } else {
            "GUID"
        },
        &md.guid,
    );
    for (key, value) in [
        ("Description", &md.description),
        ("Author", &md.author),
        ("Version", &md.version),
        ("Generation Tool", &md.generation_tool),
        ("Generation Date", &md.generation_date_and_time),
    ] {
        if let Some(value) = value {
            row(&mut out, key, value);
        }
    }
    row(
        &mut out,
        "Platforms",
        &if platforms.is_empty() {
            "-".to_string()
        } else {
            platforms.join(", ")
        },
    );
    row(&mut out, "Variables", &md.variables.len().to_string());
    if !md.unit_definitions.is_empty() {
        row(&mut out, "Units", &md.unit_definitions.join(", "));
    }

    if let Some(de) = &md.default_experiment {
        let _ = writeln!(out, "\nDefault Experiment\n");
        for (key, value) in [
            ("Start Time", de.start_time),
            ("Stop Time", de.stop_time),
            ("Tolerance", de.tolerance),
            ("Step Size", de.step_size),
        ] {
            if let Some(value) = value {
                row(&mut out, key, &value.to_string());
            }
        }
    }

    if let Some(cs) = md.co_simulation.as_ref().filter(|_| md.is_fmi3()) {
        let _ = writeln!(out, "\nCo-Simulation Capabilities\n");
        for (key, value) in [
            ("needsExecutionTool", yes_no(cs.needs_execution_tool)),
            (
                "canHandleVariableCommunicationStepSize",
                yes_no(cs.can_handle_variable_communication_step_size),
            ),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                yes_no(cs.can_be_instantiated_only_once_per_process),
            ),
            ("canGetAndSetFMUState", yes_no(cs.can_get_and_set_fmu_state)),
            ("canSerializeFMUState", yes_no(cs.can_serialize_fmu_state)),
            (
                "providesDirectionalDerivatives",
                yes_no(cs.provides_directional_derivative),
            ),
            ("hasEventMode", yes_no(cs.has_event_mode)),
            (
                "providesIntermediateUpdate",
                yes_no(cs.provides_intermediate_update),
            ),
            (
                "mightReturnEarlyFromDoStep",
                yes_no(cs.might_return_early_from_do_step),
            ),
            (
                "canReturnEarlyAfterIntermediateUpdate",
                yes_no(cs.can_return_early_after_intermediate_update),
            ),
        ] {
            row(&mut out, key, value);
        }
        if let Some(h) = cs.fixed_internal_step_size {
            row(&mut out, "fixedInternalStepSize", &h.to_string());
        }
    } else if let Some(cs) = &md.co_simulation {
        let _ = writeln!(out, "\nCo-Simulation Capabilities\n");
        for (key, value) in [
            ("needsExecutionTool", yes_no(cs.needs_execution_tool)),
            (
                "canHandleVariableCommunicationStepSize",
                yes_no(cs.can_handle_variable_communication_step_size),
            ),
            ("canInterpolateInputs", yes_no(cs.can_interpolate_inputs)),
            ("canRunAsynchronuously", yes_no(cs.can_run_asynchronuously)),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                yes_no(cs.can_be_instantiated_only_once_per_process),
            ),
            (
                "canNotUseMemoryManagementFunctions",
                yes_no(cs.can_not_use_memory_management_functions),
            ),
            ("canGetAndSetFMUstate", yes_no(cs.can_get_and_set_fmu_state)),
            ("canSerializeFMUstate", yes_no(cs.can_serialize_fmu_state)),
            (
                "providesDirectionalDerivative",
                yes_no(cs.provides_directional_derivative),
            ),
        ] {
            row(&mut out, key, value);
        }
        row(
            &mut out,
            "maxOutputDerivativeOrder",
            &cs.max_output_derivative_order.to_string(),
        );
    }

    if !md.log_categories.is_empty() {
        let _ = writeln!(out, "\nLog Categories\n");
        for c in &md.log_categories {
            row(&mut out, &c.name, c.description.as_deref().unwrap_or(""));
        }
    }

    let _ = writeln!(out, "\nVariables\n");
    let header = [
        "Name",
        "Type",
        "Causality",
        "Variability",
        "Start",
        "Unit",
        "Description",
    ];
    // The widths of the columns in characters, in a first pass: a large model has
    // hundreds of thousands of rows, which are formatted again to be written.
    let mut widths = header.map(str::len);
    for v in &md.variables {
        for (column, cell) in widths.iter_mut().zip(cells(md, v)) {
            *column = (*column).max(cell.chars().count());
        }
    }
    // Left-aligned columns two spaces apart, the last one unpadded, no trailing space.
    let line = |out: &mut String, cells: [&str; 7]| {
        let start = out.len();
        out.push_str("  ");
        for (i, cell) in cells.iter().enumerate() {
            out.push_str(cell);
            if i + 1 < cells.len() {
                push_spaces(out, widths[i] - cell.chars().count() + 2);
            }
        }
        let trimmed = out[start..].trim_end().len();
        out.truncate(start + trimmed);
        out.push('\n');
    };
    line(&mut out, header);
    for v in &md.variables {
        let row = cells(md, v);
        line(&mut out, std::array::from_fn(|i| row[i].as_ref()));
        pass_on(&mut out, dest)?;
    }

    if !md.aliases.is_empty() {
        let _ = writeln!(out, "\nAliases\n");
        for (alias, index) in &md.aliases {
            row(&mut out, alias, &md.variables[*index].name);
            pass_on(&mut out, dest)?;
        }
    }

    if !md.outputs.is_empty() {
        let _ = writeln!(out, "\nOutput Dependencies\n");
        for u in &md.outputs {
            let name = &md.variables[u.variable].name;
            let deps = match &u.dependencies {
                None => "all inputs and states".to_string(),
                Some(d) if d.is_empty() => "none".to_string(),
                Some(d) => d
                    .iter()
                    .map(|&i| md.variables[i].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            };
            row(&mut out, name, &deps);
            pass_on(&mut out, dest)?;
        }
    }
    dest.write_all(out.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that takes `room` bytes, then fails as a closed pipe does.
    struct ClosesAfter {
        room: usize,
        taken: Vec<u8>,
    }

    impl std::io::Write for ClosesAfter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.taken.len() + buf.len() > self.room {
                return Err(std::io::ErrorKind::BrokenPipe.into());
            }
            self.taken.extend_from_slice(buf);
            Ok(buf.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_failing_destination_stops_the_listing_with_its_error() {
        let variables: String = (0..30_000)
            .map(|i| {
                format!(
                    "<ScalarVariable name=\"p{i}\" valueReference=\"{i}\" causality=\"parameter\" variability=\"fixed\"><Real start=\"{i}\"/></ScalarVariable>\n"
                )
            })
            .collect();
        let xml = format!(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"Big\" guid=\"{{g}}\">\n<CoSimulation modelIdentifier=\"Big\"/>\n<ModelVariables>\n{variables}</ModelVariables>\n<ModelStructure/>\n</fmiModelDescription>\n"
        );
        let md = ModelDescription::parse(std::path::Path::new("big.fmu"), &xml).unwrap();
        let whole = describe(&md, &[]);
        assert!(whole.len() > 4 * PIECE, "{} bytes", whole.len());
        let mut dest = ClosesAfter {
            room: 2 * PIECE + 100,
            taken: Vec::new(),
        };
        let e = write_description(&md, &[], &mut dest).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe);
        // What went out before is the start of the listing, in whole pieces.
        assert!(!dest.taken.is_empty());
        assert!(whole.as_bytes().starts_with(&dest.taken));
    }
}
