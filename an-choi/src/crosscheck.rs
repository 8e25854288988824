//! Reference results for the FMI cross-check (`cargo xtask crosscheck`): one FMU
//! alone, through this crate's importer, with its inputs from a table.
//!
//! # How the reference is sampled
//!
//! [`reference_run`] drives a Co-Simulation FMU the way the cross-check importers
//! (FMPy's `simulate_fmu`, the FMI Compliance Checker) do, so that they can reproduce
//! the file:
//!
//! 1. `fmi2SetupExperiment(start, stop)`, `fmi2EnterInitializationMode`, the inputs of
//!    `t_0`, `fmi2ExitInitializationMode`; row 0 is the outputs then;
//! 2. for `k = 0, 1, ...`: the inputs of `t_k`, `fmi2DoStep(t_k, step)`; row `k + 1`
//!    is the outputs right after the step, before the inputs of `t_(k+1)` are set.
//!
//! For outputs without direct feedthrough (the plant's) this is the same as what
//! `cosim run` records (after the exchange at `t_k`). An output with direct
//! feedthrough (the controller's `u`) differs: `cosim run` records it after the
//! inputs of `t_k` are set, an importer sees it before.
//!
//! The input table has a row for every communication point, so no importer has to
//! interpolate between rows.
//!
//! # Files
//!
//! [`Table::to_csv`] writes the cross-check CSV (Appendix B of the rules): a header
//! of double-quoted names, `"time"` first; comma-separated numbers in C
//! floating-point literal syntax (the shortest text that reads back to the same
//! `f64`); no trailing separators. [`ref_opt`] writes `{Model_Name}_ref.opt`.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Result;
use harness::import::{Causality, Experiment, Interface, StepResult, VarType};
use harness::scenario::TimeGrid;
use harness::time::to_seconds;

/// Real-valued signals at the communication points of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The signal names (variable names), without `time`.
    pub names: Vec<String>,
    /// Times of the rows, ns.
    pub times_ns: Vec<i64>,
    /// One row per time, one value per name.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// A table sampled from functions of time (seconds), one row per point of `grid`.
    pub fn sample(grid: &TimeGrid, signals: &[(&str, &dyn Fn(f64) -> f64)]) -> Table {
        let times_ns: Vec<i64> = (0..=grid.steps).map(|k| grid.time_ns(k)).collect();
        let rows = times_ns
            .iter()
            .map(|&t| signals.iter().map(|(_, f)| f(to_seconds(t))).collect())
            .collect();
        Table {
            names: signals.iter().map(|(n, _)| n.to_string()).collect(),
            times_ns,
            rows,
        }
    }

    /// The values of one column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }

    /// The table as a cross-check CSV file (see the [module documentation](self)).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("\"time\"");
        for name in &self.names {
            let _ = write!(out, ",\"{}\"", name.replace('"', "\"\""));
        }
        out.push('\n');
        for (&t, row) in self.times_ns.iter().zip(&self.rows) {
            out.push_str(&literal(to_seconds(t)));
            for &v in row {
                out.push(',');
                out.push_str(&literal(v));
            }
            out.push('\n');
        }
        out
    }
}

/// An `f64` as a C floating-point literal: the shortest text that reads back to the
/// same value (`0.02`, `1e-7`, `-3.5`).
fn literal(v: f64) -> String {
    serde_json::to_string(&v).unwrap_or_else(|_| v.to_string())
}

/// The `{Model_Name}_ref.opt` file: `StartTime`, `StopTime`, `StepSize`, `RelTol`,
/// one `Name, value` per line.
pub fn ref_opt(grid: &TimeGrid, rel_tol: f64) -> String {
    format!(
        "StartTime, {}\nStopTime, {}\nStepSize, {}\nRelTol, {}\n",
        literal(to_seconds(grid.start_ns)),
        literal(to_seconds(grid.stop_ns)),
        literal(to_seconds(grid.step_ns)),
        literal(rel_tol),
    )
}

/// Runs the Co-Simulation FMU at `path` alone over `grid`, with every Real input
/// taken from `inputs` (which must have a column for each and a row for each point of
/// the grid), and returns its Real outputs in `<ModelStructure><Outputs>` order,
/// sampled as the [module documentation](self) describes. Start values are the
/// FMU's defaults.
pub fn reference_run(path: &Path, grid: &TimeGrid, inputs: &Table) -> Result<Table> {
    let bad = |message: String| fmi_import::Error::Unsupported {
        fmu: path.to_owned(),
        reason: format!("cross-check reference: {message}"),
    };
    let fmu = harness::leftovers::open_fmu(path)?;
    let md = fmu.model_description_arc();
    let expected: Vec<i64> = (0..=grid.steps).map(|k| grid.time_ns(k)).collect();
    if inputs.times_ns != expected {
        return Err(
            bad("the input table must have one row per communication point".to_string()).into(),
        );
    }
    let mut input_vrs = Vec::new();
    let mut input_columns = Vec::new();
    for v in &md.variables {
        if v.causality != Causality::Input {
            continue;
        }
        if v.var_type != VarType::Real {
            return Err(bad(format!("input `{}` is not a Real", v.name)).into());
        }
        let j = inputs
            .names
            .iter()
            .position(|n| *n == v.name)
            .ok_or_else(|| bad(format!("the input table has no column for `{}`", v.name)))?;
        input_vrs.push(v.value_reference);
        input_columns.push(j);
    }
    if let Some(extra) = inputs.names.iter().find(|n| {
        md.variable(n)
            .is_none_or(|(_, v)| v.causality != Causality::Input)
    }) {
        return Err(bad(format!("`{extra}` in the input table is not an input")).into());
    }
    let outputs: Vec<&harness::import::Variable> = md
        .outputs
        .iter()
        .map(|u| &md.variables[u.variable])
        .filter(|v| v.var_type == VarType::Real)
        .collect();
    let output_vrs: Vec<u32> = outputs.iter().map(|v| v.value_reference).collect();

    let mut instance = fmu.instantiate("reference", Interface::CoSimulation, false)?;
    let set_inputs = |instance: &mut harness::import::Instance, k: usize| {
        let values: Vec<f64> = input_columns.iter().map(|&j| inputs.rows[k][j]).collect();
        instance.set_float64(&input_vrs, &values)
    };
    let mut rows = Vec::with_capacity(expected.len());
    let mut read = |instance: &mut harness::import::Instance| -> Result<()> {
        let mut row = vec![0.0; output_vrs.len()];
        instance.get_float64(&output_vrs, &mut row)?;
        rows.push(row);
        Ok(())
    };
    instance.set_up_experiment(Experiment {
        start: to_seconds(grid.start_ns),
        stop: Some(to_seconds(grid.stop_ns)),
        tolerance: None,
    })?;
    instance.enter_initialization_mode()?;
    set_inputs(&mut instance, 0)?;
    instance.exit_initialization_mode()?;
    read(&mut instance)?;
    let h = to_seconds(grid.step_ns);
    for (k, &t) in expected[..expected.len() - 1].iter().enumerate() {
        set_inputs(&mut instance, k)?;
        if let StepResult::Ended {
            signal, message, ..
        } = instance.do_step(to_seconds(t), h)?
        {
            return Err(bad(format!(
                "it ended the run at t = {} s ({signal}: {message})",
                to_seconds(t)
            ))
            .into());
        }
        read(&mut instance)?;
    }
    instance.terminate()?;
    Ok(Table {
        names: outputs.iter().map(|v| v.name.clone()).collect(),
        times_ns: expected,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_follows_the_rules() {
        let grid = TimeGrid::regular(0, 20_000_000, 2);
        let table = Table::sample(&grid, &[("u", &|t| t * 10.0), ("y", &|_| 1e-7)]);
        assert_eq!(
            table.to_csv(),
            "\"time\",\"u\",\"y\"\n0.0,0.0,1e-7\n0.02,0.2,1e-7\n0.04,0.4,1e-7\n"
        );
        assert_eq!(
            ref_opt(&grid, 1e-4),
            "StartTime, 0.0\nStopTime, 0.04\nStepSize, 0.02\nRelTol, 0.0001\n"
        );
    }
}
