//! `cosim linearize`: the linear model `dx = A x + B u`, `y = C x + D u` of an FMU at
//! an operating point, from its directional derivatives (`fmi2GetDirectionalDerivative`).
//!
//! # Model Exchange (an FMU that declares `<ModelExchange>`)
//!
//! 1. `fmi2Instantiate(fmi2ModelExchange)`, `fmi2SetupExperiment`, the start values of
//!    the `--at` parameters and inputs, `fmi2EnterInitializationMode`,
//!    `fmi2ExitInitializationMode`, `fmi2NewDiscreteStates` until no new discrete
//!    states are needed, `fmi2EnterContinuousTimeMode`;
//! 2. an `--at` value for a continuous state replaces that element of
//!    `fmi2GetContinuousStates` and is set with `fmi2SetContinuousStates`;
//! 3. the states are the variables the `derivative` attributes of
//!    `<ModelStructure><Derivatives>` point to, in that order (the order of the state
//!    vector); the inputs are the Real inputs; the outputs are the Real variables of
//!    `<ModelStructure><Outputs>`;
//! 4. column `j` of `[A; C]` is the directional derivative of (derivatives, outputs)
//!    along state `j` (seed 1), column `j` of `[B; D]` along input `j`.
//!
//! # Co-Simulation only
//!
//! A Co-Simulation FMU exposes no continuous states, so only `D`, the outputs with
//! respect to the inputs, is computed, after `fmi2ExitInitializationMode`.
//!
//! # FMI 3.0 (Model Exchange)
//!
//! The same steps with the FMI 3.0 calls (`fmi3InstantiateModelExchange`,
//! `fmi3EnterInitializationMode`, `fmi3UpdateDiscreteStates`,
//! `fmi3EnterContinuousTimeMode`, `fmi3GetContinuousStates`); states, inputs and
//! outputs are the scalar Float64 ones (inputs: the continuous ones). The columns come from
//! `fmi3GetDirectionalDerivative` when `<ModelExchange>` declares
//! `providesDirectionalDerivatives`, otherwise from central differences: state `j`
//! (with `fmi3SetContinuousStates`) or input `j` (with `fmi3SetFloat64`) moved by
//! `±h`, `h = 1e-6 max(1, |value|)`, the derivatives
//! (`fmi3GetContinuousStateDerivatives`) and outputs (`fmi3GetFloat64`) read at both,
//! and the value put back; a note says which. An FMI 3.0 FMU without
//! `<ModelExchange>` is refused: a Co-Simulation FMI 3.0 FMU is not linearized.
//!
//! The eigenvalues of `A` come from nalgebra's real Schur form, sorted by decreasing
//! real part.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Complex, DMatrix};

use crate::did_you_mean;
use crate::error::{Error, Result};
use crate::{
    Causality, Experiment, Fmu, Instance, ModelDescription, OpenOptions, Value, ValueKind, VarType,
    Variability,
};

/// The interface an FMU was linearized through.
pub use crate::Interface;

/// An FMU's linear model at one operating point.
#[derive(Debug, Clone)]
pub struct Linearization {
    /// The `.fmu` file.
    pub fmu: PathBuf,
    /// `modelName`.
    pub model_name: String,
    /// How it was instantiated.
    pub interface: Interface,
    /// The `--at` values, as applied.
    pub operating_point: OperatingPoint,
    /// State names (the order of `A`'s rows and columns).
    pub states: Vec<String>,
    /// State-derivative names (the rows of `A` and `B`).
    pub derivatives: Vec<String>,
    /// Input names (the columns of `B` and `D`).
    pub inputs: Vec<String>,
    /// Output names (the rows of `C` and `D`).
    pub outputs: Vec<String>,
    /// The states at the operating point.
    pub state_values: Vec<f64>,
    /// The inputs at the operating point.
    pub input_values: Vec<f64>,
    /// `d(derivatives)/d(states)`; `None` for Co-Simulation.
    pub a: Option<DMatrix<f64>>,
    /// `d(derivatives)/d(inputs)`; `None` for Co-Simulation.
    pub b: Option<DMatrix<f64>>,
    /// `d(outputs)/d(states)`; `None` for Co-Simulation.
    pub c: Option<DMatrix<f64>>,
    /// `d(outputs)/d(inputs)`.
    pub d: DMatrix<f64>,
    /// The eigenvalues of `A`, by decreasing real part (empty without `A`).
    pub eigenvalues: Vec<Complex<f64>>,
    /// Remarks on what was and was not computed.
    pub notes: Vec<String>,
}

/// The `--at` values by name, as applied.
type OperatingPoint = Vec<(String, Value)>;

/// One `--at NAME=VALUE`, resolved.
enum Setting {
    /// A start value, by value reference.
    Start(u32, Value),
    /// A continuous state, by position in the state vector.
    State(usize, f64),
}

/// Resolves the `--at` arguments against the model description.
fn resolve_settings(
    md: &ModelDescription,
    state_indices: &[usize],
    at: &[String],
) -> Result<(Vec<Setting>, OperatingPoint)> {
    let mut settings = Vec::new();
    let mut applied = Vec::new();
    for arg in at {
        let bad = |message: String| Error::Argument {
            option: "--at",
            value: arg.clone(),
            message,
        };
        let (name, text) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected NAME=VALUE".to_string()))?;
        let name = name.trim();
        let settable =
            |i: usize| md.variables[i].accepts_start_value() || state_indices.contains(&i);
        let Some((index, var)) = md.variable(name) else {
            let candidates = (0..md.variables.len())
                .filter(|&i| settable(i))
                .map(|i| md.variables[i].name.as_str());
            return Err(bad(format!(
                "unknown variable `{name}` in {}{}",
                md.model_name,
                did_you_mean(name, candidates)
            )));
        };
        let value = Value::parse(var.var_type, text).ok_or_else(|| {
            let hint = match var.var_type {
                VarType::Boolean => " (true, false, 1 or 0)",
                VarType::Integer | VarType::Enumeration => " (a 32-bit integer)",
                VarType::Real => " (a number)",
                _ => "",
            };
            bad(format!(
                "`{name}` is {}, and `{}` is not one{hint}",
                var.var_type.with_article(),
                text.trim()
            ))
        })?;
        if let Some(position) = state_indices.iter().position(|&s| s == index) {
            let Value::Real(x) = value else {
                return Err(bad(format!("the state `{name}` is not a Real")));
            };
            if !x.is_finite() {
                return Err(bad(format!("a state must be finite, got {x}")));
            }
            settings.push(Setting::State(position, x));
        } else if var.accepts_start_value() {
            settings.push(Setting::Start(var.value_reference, value.clone()));
        } else {
            let what = if state_indices.is_empty() {
                "parameters and inputs"
            } else {
                "parameters, inputs and continuous states"
            };
            return Err(bad(format!(
                "`{name}` ({} {}) cannot be set; --at sets {what}",
                var.causality.as_str(),
                var.variability.as_str()
            )));
        }
        applied.push((name.to_string(), value));
    }
    Ok((settings, applied))
}

/// The Jacobian of `unknowns` with respect to `knowns` (value references), one
/// directional derivative per column.
fn jacobian(instance: &mut Instance, unknowns: &[u32], knowns: &[u32]) -> Result<DMatrix<f64>> {
    let mut m = DMatrix::zeros(unknowns.len(), knowns.len());
    if unknowns.is_empty() {
        return Ok(m);
    }
    let mut column = vec![0.0; unknowns.len()];
    for (j, &known) in knowns.iter().enumerate() {
        instance.get_directional_derivative(unknowns, &[known], &[1.0], &mut column)?;
        for (i, &v) in column.iter().enumerate() {
            m[(i, j)] = v;
        }
    }
    Ok(m)
}

/// The initial event iteration of Model Exchange, at most 1000 updates; a request
/// to terminate, or an iteration that does not settle, is the error `fail` makes.
fn initial_event_iteration(instance: &mut Instance, fail: &dyn Fn(String) -> Error) -> Result<()> {
    match instance.iterate_events(1000) {
        Ok(info) if info.terminate_simulation => Err(fail(
            "the FMU asked to terminate during its initial event iteration".to_string(),
        )),
        Ok(_) => Ok(()),
        Err(Error::EventIteration { call, updates, .. }) => Err(fail(format!(
            "the initial event iteration did not settle after {updates} {call} calls"
        ))),
        Err(e) => Err(e),
    }
}

/// Eigenvalues by decreasing real part, then decreasing imaginary part.
fn sorted_eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    if a.nrows() == 0 || a.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let mut values: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    values.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    values
}

/// The relative step of the central differences, for an FMI 3.0 FMU without
/// directional derivatives.
const DIFFERENCE_STEP: f64 = 1e-6;

/// How the columns of the matrices are taken.
#[derive(Clone, Copy, PartialEq)]
enum Columns {
    /// `GetDirectionalDerivative`, one column per seed.
    Directional,
    /// Central differences of the derivatives and outputs.
    Differences,
}

/// Linearizes the FMU at `path` at the operating point given by `at`
/// (`NAME=VALUE`: parameters and inputs by start value, continuous states after
/// initialization). See the [module documentation](self).
pub fn linearize(path: &Path, at: &[String], options: &OpenOptions) -> Result<Linearization> {
    let fmu = Fmu::open_with(path, options)?;
    let md = fmu.model_description_arc();
    let fmi3 = md.is_fmi3();
    let fail = |message: String| Error::Linearize {
        fmu: path.to_owned(),
        message,
    };
    let interface = match (&md.model_exchange, fmi3) {
        (Some(_), _) => Interface::ModelExchange,
        (None, false) => Interface::CoSimulation,
        (None, true) => {
            return Err(fail(format!(
                "{} is an FMI 3.0 FMU without <ModelExchange>; FMI 3.0 FMUs are linearized \
                 through Model Exchange only",
                md.model_name
            )));
        }
    };
    let provides = match interface {
        Interface::ModelExchange => md
            .model_exchange
            .as_ref()
            .is_some_and(|me| me.provides_directional_derivative),
        Interface::CoSimulation => md
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.provides_directional_derivative),
    };
    // FMI 3.0 falls back to central differences; FMI 2.0 needs the derivatives.
    let columns = match (provides, fmi3) {
        (true, _) => Columns::Directional,
        (false, true) => Columns::Differences,
        (false, false) => {
            return Err(fail(format!(
                "{} does not declare providesDirectionalDerivative=\"true\" in <{}>, so it \
                 has no fmi2GetDirectionalDerivative to linearize with",
                md.model_name,
                interface.as_str()
            )));
        }
    };
    let model_exchange = interface == Interface::ModelExchange;

    // States in the order of <Derivatives>; they are only meaningful for ME.
    let (derivative_indices, state_indices): (Vec<usize>, Vec<usize>) = if model_exchange {
        md.derivatives
            .iter()
            .filter_map(|u| Some((u.variable, md.variables[u.variable].derivative?)))
            .unzip()
    } else {
        (Vec::new(), Vec::new())
    };
    let (settings, operating_point) = resolve_settings(&md, &state_indices, at)?;
    let scalar_float = |i: usize| {
        let v = &md.variables[i];
        v.var_type.kind() == ValueKind::Float64 && !v.is_array()
    };
    // FMI 3.0: continuous inputs only, since a discrete one can be set only at events,
    // not in the continuous-time mode the columns are taken in.
    let input_indices: Vec<usize> = (0..md.variables.len())
        .filter(|&i| {
            let v = &md.variables[i];
            v.causality == Causality::Input
                && scalar_float(i)
                && (!fmi3 || v.variability == Variability::Continuous)
        })
        .collect();
    let output_indices: Vec<usize> = md
        .outputs
        .iter()
        .map(|u| u.variable)
        .filter(|&i| scalar_float(i))
        .collect();
    let vrs = |indices: &[usize]| -> Vec<u32> {
        indices
            .iter()
            .map(|&i| md.variables[i].value_reference)
            .collect()
    };
    let names = |indices: &[usize]| -> Vec<String> {
        indices
            .iter()
            .map(|&i| md.variables[i].name.clone())
            .collect()
    };

    let mut instance = fmu.instantiate("linearize", interface, false)?;
    let start = md
        .default_experiment
        .and_then(|d| d.start_time)
        .unwrap_or(0.0);
    instance.set_up_experiment(Experiment {
        start,
        ..Experiment::default()
    })?;
    for setting in &settings {
        if let Setting::Start(vr, value) = setting {
            let kind = md
                .variables
                .iter()
                .find(|v| v.value_reference == *vr)
                .map_or(ValueKind::Float64, |v| v.var_type.kind());
            instance.set_value(*vr, kind, value)?;
        }
    }
    instance.enter_initialization_mode()?;
    instance.exit_initialization_mode()?;

    let nx = state_indices.len();
    let mut x = vec![0.0; nx];
    let mut notes = Vec::new();
    if model_exchange {
        initial_event_iteration(&mut instance, &fail)?;
        instance.enter_continuous_time_mode()?;
        instance.get_continuous_states(&mut x)?;
        let mut changed = false;
        for setting in &settings {
            if let Setting::State(position, value) = setting {
                x[*position] = *value;
                changed = true;
            }
        }
        if changed {
            instance.set_continuous_states(&x)?;
        }
        if nx == 0 {
            notes.push("the FMU declares no continuous states: A, B and C are empty".to_string());
        }
    } else {
        notes.push(
            "Co-Simulation only: the FMU exposes no continuous states, so only D (outputs with \
             respect to inputs) is computed, at the point right after initialization"
                .to_string(),
        );
    }
    let (derivative_vrs, state_vrs, input_vrs, output_vrs) = (
        vrs(&derivative_indices),
        vrs(&state_indices),
        vrs(&input_indices),
        vrs(&output_indices),
    );
    let mut u = vec![0.0; input_vrs.len()];
    instance.get_float64(&input_vrs, &mut u)?;

    let (a, b, c, d) = match columns {
        Columns::Directional => (
            jacobian(&mut instance, &derivative_vrs, &state_vrs)?,
            jacobian(&mut instance, &derivative_vrs, &input_vrs)?,
            jacobian(&mut instance, &output_vrs, &state_vrs)?,
            jacobian(&mut instance, &output_vrs, &input_vrs)?,
        ),
        Columns::Differences => {
            notes.push(format!(
                "the FMU declares no directional derivatives: A, B, C and D are central \
                 differences with the step {DIFFERENCE_STEP:e} max(1, |value|)"
            ));
            let (a, c) = differences(&mut instance, &output_vrs, nx, &x, Known::States)?;
            let (b, d) = differences(
                &mut instance,
                &output_vrs,
                nx,
                &u,
                Known::Inputs(&input_vrs),
            )?;
            (a, b, c, d)
        }
    };
    instance.terminate()?;
    let (a, b, c) = if model_exchange {
        (Some(a), Some(b), Some(c))
    } else {
        (None, None, None)
    };
    let eigenvalues = a.as_ref().map(sorted_eigenvalues).unwrap_or_default();
    Ok(Linearization {
        fmu: path.to_owned(),
        model_name: md.model_name.clone(),
        interface,
        operating_point,
        states: names(&state_indices),
        derivatives: names(&derivative_indices),
        inputs: names(&input_indices),
        outputs: names(&output_indices),
        state_values: x,
        input_values: u,
        a,
        b,
        c,
        d,
        eigenvalues,
        notes,
    })
}

/// What central differences move: the continuous states, or the inputs (by value
/// reference).
enum Known<'a> {
    States,
    Inputs(&'a [u32]),
}

/// The columns of `[A; C]` (or `[B; D]`) as central differences: column `j` is
/// `(f(v + h e_j) - f(v - h e_j)) / 2h`, with `f = (derivatives, outputs)`,
/// `h = DIFFERENCE_STEP max(1, |v_j|)`, and `v` (`values`, the states or the inputs)
/// put back afterwards.
fn differences(
    instance: &mut Instance,
    output_vrs: &[u32],
    nx: usize,
    values: &[f64],
    known: Known,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let ny = output_vrs.len();
    let (mut upper, mut lower) = (
        DMatrix::zeros(nx, values.len()),
        DMatrix::zeros(ny, values.len()),
    );
    let (mut dx_plus, mut dx_minus) = (vec![0.0; nx], vec![0.0; nx]);
    let (mut y_plus, mut y_minus) = (vec![0.0; ny], vec![0.0; ny]);
    let mut moved = values.to_vec();
    let set = |instance: &mut Instance, j: usize, v: &[f64]| match known {
        Known::States => instance.set_continuous_states(v),
        Known::Inputs(vrs) => instance.set_float64(&vrs[j..=j], &v[j..=j]),
    };
    for j in 0..values.len() {
        let h = DIFFERENCE_STEP * values[j].abs().max(1.0);
        moved[j] = values[j] + h;
        set(instance, j, &moved)?;
        instance.get_derivatives(&mut dx_plus)?;
        instance.get_float64(output_vrs, &mut y_plus)?;
        moved[j] = values[j] - h;
        set(instance, j, &moved)?;
        instance.get_derivatives(&mut dx_minus)?;
        instance.get_float64(output_vrs, &mut y_minus)?;
        moved[j] = values[j];
        set(instance, j, &moved)?;
        for i in 0..nx {
            upper[(i, j)] = (dx_plus[i] - dx_minus[i]) / (2.0 * h);
        }
        for i in 0..ny {
            lower[(i, j)] = (y_plus[i] - y_minus[i]) / (2.0 * h);
        }
    }
    Ok((upper, lower))
}

/// A number for the table: up to 6 decimals without trailing zeros, or scientific
/// notation for very small and very large magnitudes.
fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let magnitude = v.abs();
    if (1e-4..1e7).contains(&magnitude) {
        let text = format!("{v:.6}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        if text == "-0" || text == "0" {
            format!("{v:.3e}")
        } else {
            text.to_string()
        }
    } else {
        format!("{v:.6e}")
    }
}

fn complex(z: &Complex<f64>) -> String {
    if z.im == 0.0 {
        number(z.re)
    } else {
        let sign = if z.im < 0.0 { '-' } else { '+' };
        format!("{} {sign} {}i", number(z.re), number(z.im.abs()))
    }
}

/// A matrix with row and column names, columns aligned.
fn table(out: &mut String, title: &str, m: &DMatrix<f64>, rows: &[String], columns: &[String]) {
    let _ = writeln!(out, "{title}");
    if m.nrows() == 0 || m.ncols() == 0 {
        let _ = writeln!(out, "  (empty: {} x {})", m.nrows(), m.ncols());
        return;
    }
    let cells: Vec<Vec<String>> = (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| number(m[(i, j)])).collect())
        .collect();
    let label_width = rows.iter().map(|r| r.chars().count()).max().unwrap_or(0);
    let widths: Vec<usize> = (0..m.ncols())
        .map(|j| {
            cells
                .iter()
                .map(|row| row[j].len())
                .chain([columns[j].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut header = format!("  {:label_width$}", "");
    for (name, width) in columns.iter().zip(&widths) {
        let _ = write!(header, "  {name:>width$}");
    }
    let _ = writeln!(out, "{header}");
    for (name, row) in rows.iter().zip(&cells) {
        let mut line = format!("  {name:label_width$}");
        for (cell, width) in row.iter().zip(&widths) {
            let _ = write!(line, "  {cell:>width$}");
        }
        let _ = writeln!(out, "{line}");
    }
}

fn matrix_json(m: &DMatrix<f64>) -> serde_json::Value {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>())
        .collect::<Vec<_>>()
        .into()
}

fn value_json(v: &Value) -> serde_json::Value {
    v.to_json()
}

impl Linearization {
    /// The report `cosim linearize` prints.
    pub fn text(&self) -> String {
        let mut out = String::new();
        let via = self.interface.name();
        let _ = writeln!(
            out,
            "{} ({}), linearized through {via}",
            self.model_name,
            self.fmu.display()
        );
        let point = if self.operating_point.is_empty() {
            "the start values".to_string()
        } else {
            self.operating_point
                .iter()
                .map(|(n, v)| format!("{n} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(out, "operating point: {point}");
        let pairs = |names: &[String], values: &[f64]| {
            names
                .iter()
                .zip(values)
                .map(|(n, v)| format!("{n} = {}", number(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if !self.states.is_empty() {
            let _ = writeln!(out, "  x: {}", pairs(&self.states, &self.state_values));
        }
        if !self.inputs.is_empty() {
            let _ = writeln!(out, "  u: {}", pairs(&self.inputs, &self.input_values));
        }
        for note in &self.notes {
            let _ = writeln!(out, "note: {note}");
        }
        let blocks = [
            ("A = d(der x)/dx", &self.a, &self.derivatives, &self.states),
            ("B = d(der x)/du", &self.b, &self.derivatives, &self.inputs),
            ("C = dy/dx", &self.c, &self.outputs, &self.states),
        ];
        for (title, m, rows, columns) in blocks {
            if let Some(m) = m {
                out.push('\n');
                table(&mut out, title, m, rows, columns);
            }
        }
        out.push('\n');
        table(&mut out, "D = dy/du", &self.d, &self.outputs, &self.inputs);
        if self.a.is_some() {
            let _ = writeln!(out, "\neigenvalues of A:");
            if self.eigenvalues.is_empty() {
                let _ = writeln!(out, "  (none)");
            }
            for z in &self.eigenvalues {
                let _ = writeln!(out, "  {}", complex(z));
            }
        }
        out
    }

    /// The same as JSON: names, values at the operating point, the matrices as arrays
    /// of rows (`null` where not computed), and the eigenvalues as `{re, im}`.
    pub fn to_json(&self) -> serde_json::Value {
        let optional =
            |m: &Option<DMatrix<f64>>| m.as_ref().map_or(serde_json::Value::Null, matrix_json);
        serde_json::json!({
            "fmu": self.fmu.display().to_string(),
            "model_name": self.model_name,
            "interface": self.interface.as_str(),
            "operating_point": self
                .operating_point
                .iter()
                .map(|(n, v)| (n.clone(), value_json(v)))
                .collect::<serde_json::Map<_, _>>(),
            "states": self.states,
            "state_values": self.state_values,
            "derivatives": self.derivatives,
            "inputs": self.inputs,
            "input_values": self.input_values,
            "outputs": self.outputs,
            "A": optional(&self.a),
            "B": optional(&self.b),
            "C": optional(&self.c),
            "D": matrix_json(&self.d),
            "eigenvalues": self
                .eigenvalues
                .iter()
                .map(|z| serde_json::json!({"re": z.re, "im": z.im}))
                .collect::<Vec<_>>(),
            "notes": self.notes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_compact() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(-21.759259259), "-21.759259");
        assert_eq!(number(1.5e-9), "1.500000e-9");
        assert_eq!(complex(&Complex::new(-2.0, -3.0)), "-2 - 3i");
    }

    #[test]
    fn eigenvalues_are_sorted() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0, -1.0]);
        let e = sorted_eigenvalues(&a);
        assert!(
            (e[0].re - 1.0).abs() < 1e-12 && (e[1].re + 2.0).abs() < 1e-12,
            "{e:?}"
        );
        assert!(sorted_eigenvalues(&DMatrix::zeros(0, 0)).is_empty());
    }
}
