//! Scenarios: which FMUs to load, their start values, how they are connected, and
//! the time grid.
//!
//! # Format
//!
//! ```toml
//! start_time = 0.0          # optional, seconds, default 0 (may be negative)
//! step = 0.1                # communication step, seconds (whole nanoseconds)
//! stop_time = 10.0          # seconds; a whole number of steps after start_time
//! study = "an-choi"         # optional: a study whose own summary lines apply
//!
//! [fmus.source]             # an instance named `source` (letters, digits, `_`, `-`)
//! path = "fmus/Dahlquist.fmu"   # relative to this file's directory
//! start = { k = 2.0 }       # start values, typed by the modelDescription
//! debug_logging = false     # optional: fmi2SetDebugLogging(true) for all categories
//!
//! [fmus.sink]
//! path = "fmus/Feedthrough.fmu"
//!
//! [[connections]]           # an output of one instance feeds an input of another
//! from = "source.x"
//! to = "sink.Float64_continuous_input"
//!
//! [inputs.drive]            # a signal source named `drive`: a CSV time series
//! path = "drive.csv"        # relative to this file; first column the time [s]
//! interpolation = "hold"    # optional: "linear" or "hold" for all its columns
//!
//! [[connections]]           # a column of a source feeds an input (or a tunable
//! from = "drive.u"          # parameter) as an output would
//! to = "sink.Float64_discrete_input"
//!
//! record = ["sink.Float64_continuous_output"]   # optional: what MCAP and CSV hold
//! ```
//!
//! A signal source acts as an instance with one output per column (see
//! [`crate::signals`] for the file format and the values between rows). Without an
//! `interpolation`, a column feeding a continuous Real input is interpolated linearly
//! and every other column held; `linear` on a column that feeds anything but a Real is
//! refused. A column may feed several inputs of one type.
//!
//! `record` limits what the MCAP and CSV files hold to the named variables
//! (`instance.variable`, any causality, or a source's `source.column`), in the order
//! given; every connection is still exchanged and the summary still sees what it needs.
//!
//! A variable is named `<instance>.<variable>`; the instance is everything before the
//! first `.`, so FMI structured names such as `arm.joint.angle` work. Start values
//! may be set on inputs and on non-constant variables whose `initial` is `exact` or
//! `approx` (parameters, mostly). An input must be connected or have a start value
//! (from the scenario or from the modelDescription).
//!
//! `study` is a tag for whoever runs the scenario: the master only keeps it (in the
//! resolved scenario of the MCAP metadata too). The `cosim` binary prints a study's
//! own summary lines after the general summary for the studies it knows
//! (`an-choi`: the cart-pendulum lines).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::import::model_description::MAX_ARRAY_ELEMENTS_IN_TOTAL;
use crate::import::{
    Causality, Interface, ModelDescription, Value, ValueKind, VarType, Variability, Variable,
};
use crate::signals::{ColumnSpec, Interpolation, SignalHeader};
use crate::time::{self, TimeError};
/// "Did you mean" for a misspelled name, as every message of the master writes it.
pub use fmi_import::did_you_mean;

/// A scenario as written (TOML), plus command-line overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Start time, seconds.
    #[serde(default)]
    pub start_time: f64,
    /// Communication step, seconds.
    pub step: f64,
    /// Stop time, seconds.
    pub stop_time: f64,
    /// The study the scenario belongs to, if any (see the [module
    /// documentation](self)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study: Option<String>,
    /// The FMU instances, by name.
    pub fmus: BTreeMap<String, FmuEntry>,
    /// Output-to-input connections.
    #[serde(default)]
    pub connections: Vec<Connection>,
    /// Signal sources (input files), by name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inputs: BTreeMap<String, InputEntry>,
    /// What the MCAP and CSV files hold, if not every input and output: names of
    /// variables (`instance.variable`) in the order given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub record: Vec<String>,
    /// Set by `cosim run MODEL.fmu`: the run follows fmusim's and FMPy's rules for one
    /// FMU on its own. A step of an FMU that accepts variable communication steps is
    /// cut at each input event (the event lands on a communication point), and a span
    /// that is not a whole number of steps ends with a shorter step (or, for an FMU
    /// that cannot shorten one, at the last whole step).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub single_fmu: bool,
    /// `--set` overrides, applied over `start`, typed when the scenario is checked.
    #[serde(skip)]
    pub overrides: Vec<Override>,
    /// Notes for the run's summary on how the scenario was made (`cosim run MODEL.fmu`
    /// says which times it took from where).
    #[serde(skip)]
    pub notes: Vec<String>,
    /// Where relative FMU paths resolve.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The scenario's origin for messages: its path or `<built-in scenario>`.
    #[serde(skip)]
    pub source: PathBuf,
}

/// One `[fmus.<name>]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuEntry {
    /// The `.fmu` file, relative to the scenario's directory unless absolute.
    pub path: PathBuf,
    /// Start values by variable name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub start: BTreeMap<String, toml::Value>,
    /// Whether to switch the FMU's debug logging on.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub debug_logging: bool,
    /// The interface to run the FMU through (default: Co-Simulation where the FMU has
    /// it, Model Exchange otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface: Option<InterfaceChoice>,
    /// `solver`: how a Model Exchange instance is integrated (see
    /// [`SolverSettings`] for this and the keys below).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverKind>,
    /// `solver_step`, s: Euler's step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver_step: Option<f64>,
    /// `rtol`: CVODE's relative tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// `atol`: CVODE's absolute tolerance, for every state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    /// `max_step`, s: CVODE's largest step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
}

impl FmuEntry {
    /// An entry for the FMU at `path` with nothing else set.
    pub fn new(path: PathBuf) -> FmuEntry {
        FmuEntry {
            path,
            start: BTreeMap::new(),
            debug_logging: false,
            interface: None,
            solver: None,
            solver_step: None,
            rtol: None,
            atol: None,
            max_step: None,
        }
    }

    /// The Model Exchange keys given, by name, for messages.
    fn solver_keys(&self) -> Vec<&'static str> {
        let pairs = [
            ("solver", self.solver.is_some()),
            ("solver_step", self.solver_step.is_some()),
            ("rtol", self.rtol.is_some()),
            ("atol", self.atol.is_some()),
            ("max_step", self.max_step.is_some()),
        ];
        pairs
            .into_iter()
            .filter(|(_, set)| *set)
            .map(|(key, _)| key)
            .collect()
    }
}

/// The interface an instance runs through: `interface = "co-simulation"` or
/// `"model-exchange"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InterfaceChoice {
    /// The FMU steps itself.
    CoSimulation,
    /// The master integrates the FMU's equations.
    ModelExchange,
}

impl InterfaceChoice {
    /// The importer's interface.
    pub fn interface(self) -> Interface {
        match self {
            InterfaceChoice::CoSimulation => Interface::CoSimulation,
            InterfaceChoice::ModelExchange => Interface::ModelExchange,
        }
    }
}

/// A Model Exchange solver: `solver = "euler"` or `"cvode"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// Explicit Euler with a fixed step.
    Euler,
    /// SUNDIALS CVODE: BDF, Newton, dense linear solver, root finding.
    Cvode,
}

impl SolverKind {
    /// `euler` or `cvode`.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverKind::Euler => "euler",
            SolverKind::Cvode => "cvode",
        }
    }
}

/// How a Model Exchange instance is integrated, with the defaults applied: the solver
/// CVODE; Euler's step the communication step; the relative tolerance the FMU's
/// `DefaultExperiment` `tolerance`, else 1e-5 (FMPy's default); the absolute
/// tolerance `rtol` times each state's nominal value (`None` here: the nominals are
/// read from the instance); CVODE's largest step the communication step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// The solver.
    pub kind: SolverKind,
    /// Euler's step, s.
    pub step: f64,
    /// CVODE's relative tolerance.
    pub rtol: f64,
    /// CVODE's absolute tolerance for every state, if given.
    pub atol: Option<f64>,
    /// CVODE's largest step, s.
    pub max_step: f64,
}

/// One `[inputs.<name>]` table: a signal source.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputEntry {
    /// The CSV file, relative to the scenario's directory unless absolute.
    pub path: PathBuf,
    /// How values between rows are found for all its columns (default: by the type
    /// and variability of the input each column feeds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interpolation: Option<Interpolation>,
}

/// One `[[connections]]` entry.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    /// `<instance>.<output>`.
    pub from: String,
    /// `<instance>.<input>`.
    pub to: String,
}

/// A `--set INSTANCE.VAR=VALUE` override; the value is parsed by the variable's type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Override {
    /// The instance name.
    pub instance: String,
    /// The variable name.
    pub variable: String,
    /// The value as typed.
    pub text: String,
}

impl Override {
    /// Parses `INSTANCE.VAR=VALUE`.
    pub fn parse(arg: &str) -> Result<Override> {
        let bad = |message: &str| Error::Argument {
            option: "--set",
            value: arg.to_string(),
            message: message.to_string(),
        };
        let (name, text) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected INSTANCE.VARIABLE=VALUE"))?;
        let (instance, variable) = name
            .trim()
            .split_once('.')
            .ok_or_else(|| bad("expected INSTANCE.VARIABLE=VALUE (no `.` in the name)"))?;
        if instance.is_empty() || variable.is_empty() {
            return Err(bad("expected INSTANCE.VARIABLE=VALUE"));
        }
        Ok(Override {
            instance: instance.to_string(),
            variable: variable.to_string(),
            text: text.to_string(),
        })
    }
}

/// The time grid: communication point `k` is at `start_ns + k * step_ns` for
/// `k < steps`, and the last point, `k = steps`, at `stop_ns`: one step after the one
/// before, or less when a run's span is not a whole number of steps and its FMUs accept
/// a shorter last step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimeGrid {
    /// Start time, ns (negative times are allowed).
    pub start_ns: i64,
    /// Communication step, ns (> 0).
    pub step_ns: i64,
    /// Number of steps; there are `steps + 1` communication points.
    pub steps: u64,
    /// Time of the last point, ns.
    pub stop_ns: i64,
}

impl TimeGrid {
    /// The grid of `steps` whole steps from `start_ns`.
    pub const fn regular(start_ns: i64, step_ns: i64, steps: u64) -> TimeGrid {
        TimeGrid {
            start_ns,
            step_ns,
            steps,
            stop_ns: start_ns + steps as i64 * step_ns,
        }
    }

    /// Time of communication point `k`, ns.
    pub fn time_ns(&self, k: u64) -> i64 {
        if k >= self.steps {
            self.stop_ns
        } else {
            self.start_ns + k as i64 * self.step_ns
        }
    }

    /// Whether the last step is shorter than the others.
    pub fn last_step_shortened(&self) -> bool {
        self.steps > 0 && self.stop_ns - self.time_ns(self.steps - 1) < self.step_ns
    }
}

/// A reference to a variable: instance index (into [`CheckedScenario::instances`]) and
/// variable index (into that instance's [`ModelDescription::variables`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarRef {
    /// Index of the instance.
    pub instance: usize,
    /// Index of the variable in its model description.
    pub variable: usize,
}

/// An instance of a checked scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedInstance {
    /// The instance name.
    pub name: String,
    /// Start values to set before initialization, by variable index, typed and of
    /// the variable's shape.
    pub start_values: Vec<(usize, Value)>,
    /// The element count of every array variable, by variable index (sizes from the
    /// structural parameters: the scenario's values, else their start).
    pub elements: BTreeMap<usize, usize>,
    /// Whether to switch on the FMU's debug logging.
    pub debug_logging: bool,
    /// The interface it runs through.
    pub interface: Interface,
    /// How it is integrated, for Model Exchange.
    pub solver: Option<SolverSettings>,
}

/// A connection of a checked scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CheckedConnection {
    /// The output.
    pub from: VarRef,
    /// The input.
    pub to: VarRef,
    /// The common type.
    pub var_type: VarType,
}

/// A signal source of a checked scenario: its file's header and the columns the
/// run uses.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedSource {
    /// The source's name.
    pub name: String,
    /// Its file's header.
    pub header: SignalHeader,
    /// The columns it feeds, each once, in the order first connected (an array
    /// column's element count is filled in when the FMUs' sizes are known).
    pub columns: Vec<ColumnSpec>,
}

/// A connection from a source's column to an input (or tunable parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CheckedFeed {
    /// The source, as in [`CheckedScenario::sources`].
    pub source: usize,
    /// The column, as in that source's [`CheckedSource::columns`].
    pub column: usize,
    /// The input it sets.
    pub to: VarRef,
}

/// A variable named in `record`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordRef {
    /// A variable of an FMU instance.
    Variable(VarRef),
    /// A column of a source: source and column, as in [`CheckedFeed`].
    Column {
        /// The source.
        source: usize,
        /// The column.
        column: usize,
    },
}

/// A scenario checked against the model descriptions.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedScenario {
    /// The time grid.
    pub grid: TimeGrid,
    /// Instances in name order.
    pub instances: Vec<CheckedInstance>,
    /// Connections in exchange order: every output is read after all the inputs it
    /// depends on directly have been set.
    pub connections: Vec<CheckedConnection>,
    /// Signal sources in name order.
    pub sources: Vec<CheckedSource>,
    /// Source columns into inputs, set before any connection at every point.
    pub feeds: Vec<CheckedFeed>,
    /// What `record` names, in its order; empty: every input and output.
    pub record: Vec<RecordRef>,
    /// What the run's summary should say about how its times were chosen.
    pub notes: Vec<String>,
}

/// The times of a run of one FMU on its own: each `None` is taken from the FMU's
/// `DefaultExperiment` (see [`Scenario::for_fmu`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SingleFmuTimes {
    /// Start time, s.
    pub start: Option<f64>,
    /// Stop time, s.
    pub stop: Option<f64>,
    /// Communication step, s.
    pub step: Option<f64>,
}

/// How many communication steps a run of one FMU takes when neither the FMU nor the
/// command line gives a step: fmusim's rule, `(stop - start) / 500`.
pub const DEFAULT_STEPS: i64 = 500;

/// Whether the file at `path` is a zip archive (an FMU), by its first bytes,
/// whatever its name; a file that is not is a scenario. Refuses what is not a regular
/// file.
pub fn is_zip_archive(path: &Path) -> Result<bool> {
    use std::io::Read as _;
    let mut file = crate::import::open_input(path, "an .fmu file or a scenario file")?;
    let mut magic = [0u8; 4];
    let mut read = 0;
    while read < magic.len() {
        match file.read(&mut magic[read..]) {
            Ok(0) => break,
            Ok(n) => read += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(Error::io(path, e)),
        }
    }
    // A local file header, or the end record of an empty archive.
    Ok(read == 4 && (magic == *b"PK\x03\x04" || magic == *b"PK\x05\x06"))
}

/// Line and column (1-based) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Adds a "did you mean" to serde's `unknown field `x`, expected one of `a`, `b``.
fn improve_serde_message(message: &str) -> String {
    let message = message.trim().replace('\n', " ");
    let Some(rest) = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))
    else {
        return message;
    };
    let Some((name, expected)) = rest.split_once('`') else {
        return message;
    };
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    format!("{message}{}", did_you_mean(name, candidates))
}

impl Scenario {
    /// Reads a scenario file; relative paths in it resolve against its directory.
    pub fn from_file(path: &Path) -> Result<Scenario> {
        let text = crate::import::read_input_text(path, "a scenario file (TOML)")?;
        let base = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        Scenario::from_toml_str(&text, &base, path)
    }

    /// Parses scenario TOML. `base_dir` is where relative paths resolve; `source`
    /// names the scenario in messages.
    pub fn from_toml_str(text: &str, base_dir: &Path, source: &Path) -> Result<Scenario> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e: toml::de::Error| {
            let position = e
                .span()
                .map(|span| {
                    let (line, column) = line_column(text, span.start);
                    format!("line {line}, column {column}: ")
                })
                .unwrap_or_default();
            let mut message = improve_serde_message(e.message());
            // toml says "duplicate key" and points at it: name it.
            if message.starts_with("duplicate key")
                && let Some(key) = e.span().and_then(|span| text.get(span))
            {
                message = format!("{message} `{}`", key.trim().trim_matches(['[', ']']).trim());
            }
            Error::ScenarioSyntax {
                path: source.to_owned(),
                message: format!("{position}{message}"),
            }
        })?;
        scenario.base_dir = base_dir.to_owned();
        scenario.source = source.to_owned();
        Ok(scenario)
    }

    /// The scenario of one FMU on its own, as `cosim run MODEL.fmu` (and `fmusim
    /// MODEL.fmu`, `fmpy simulate MODEL.fmu`) runs it: one instance named after the
    /// model's `modelIdentifier`, the times from `times` or else the FMU's
    /// `DefaultExperiment`, `single_fmu` set. Without a stop time the run lasts 1 s;
    /// without a step it takes [`DEFAULT_STEPS`] steps (rounded to whole nanoseconds),
    /// as fmusim does; each is noted for the summary. `fmu` is used as given.
    pub fn for_fmu(fmu: &Path, md: &ModelDescription, times: SingleFmuTimes) -> Result<Scenario> {
        let name = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone())
            .or_else(|| {
                md.model_exchange
                    .as_ref()
                    .map(|me| me.model_identifier.clone())
            })
            .ok_or_else(|| {
                Error::Import(fmi_import::Error::Unsupported {
                    fmu: fmu.to_owned(),
                    reason: "declares neither Co-Simulation nor Model Exchange".to_string(),
                })
            })?;
        let de = md.default_experiment.unwrap_or_default();
        let nanos = |what: &str, seconds: f64| -> Result<i64> {
            time::seconds_to_nanos(seconds)
                .ok()
                .and_then(|ns| i64::try_from(ns).ok())
                .ok_or_else(|| {
                    Error::scenario(
                        what,
                        format!(
                            "{} s is not a whole number of nanoseconds in range",
                            time::display_seconds(seconds)
                        ),
                    )
                })
        };
        let mut notes = Vec::new();
        let start = match times.start {
            Some(t) => nanos("--start-time", t)?,
            None => nanos("DefaultExperiment startTime", de.start_time.unwrap_or(0.0))?,
        };
        let stop = match (times.stop, de.stop_time) {
            (Some(t), _) => nanos("--stop-time", t)?,
            (None, Some(t)) => nanos("DefaultExperiment stopTime", t)?,
            (None, None) => {
                let stop = start.saturating_add(time::NANOS_PER_SECOND as i64);
                notes.push(format!(
                    "the FMU gives no stop time: the run lasts 1 s, to t = {} s, as fmusim and \
                     FMPy do (--stop-time chooses another)",
                    time::format_seconds(stop)
                ));
                stop
            }
        };
        let step = match (times.step, de.step_size) {
            (Some(h), _) => nanos("--step", h)?,
            (None, Some(h)) => nanos("DefaultExperiment stepSize", h)?,
            (None, None) => {
                let span = stop.saturating_sub(start);
                let step = ((span + DEFAULT_STEPS / 2) / DEFAULT_STEPS).max(1);
                notes.push(format!(
                    "the FMU gives no step size: (stop - start) / {DEFAULT_STEPS} = {} s, as \
                     fmusim takes it (--step chooses another)",
                    time::format_seconds(step)
                ));
                step
            }
        };
        let text = format!(
            "start_time = {}\nstop_time = {}\nstep = {}\nsingle_fmu = true\nfmus = {{}}\n",
            time::to_seconds(start),
            time::to_seconds(stop),
            time::to_seconds(step)
        );
        let mut scenario = Scenario::from_toml_str(&text, Path::new("."), fmu)?;
        scenario.fmus.insert(name, FmuEntry::new(fmu.to_owned()));
        scenario.notes = notes;
        Ok(scenario)
    }

    /// Adds the CSV file at `path` as a signal source of a single-FMU scenario (`cosim
    /// run MODEL.fmu --input-file FILE`, fmusim's `--input-file`, FMPy's `input=`): each
    /// column feeds the FMU's input, or tunable parameter, of the same name. A column
    /// that names neither is refused with its name and a "did you mean"; an input
    /// without a column keeps its start value.
    pub fn add_input_file(&mut self, path: &Path, md: &ModelDescription) -> Result<()> {
        let instance = self.fmus.keys().next().cloned().unwrap_or_default();
        let header = SignalHeader::read(path)?;
        let settable = |v: &&Variable| {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        };
        let source = if instance == "input" {
            "input_file"
        } else {
            "input"
        };
        for column in &header.columns {
            let Some((_, var)) = md.variable(column).filter(|(_, v)| settable(v)) else {
                let candidates = md
                    .variables
                    .iter()
                    .filter(settable)
                    .map(|v| v.name.as_str());
                return Err(Error::SignalFile {
                    path: path.to_owned(),
                    message: format!(
                        "column `{column}` names no input or tunable parameter of {}{}",
                        md.model_name,
                        did_you_mean(column, candidates)
                    ),
                });
            };
            self.connections.push(Connection {
                from: format!("{source}.{column}"),
                to: format!("{instance}.{}", var.name),
            });
        }
        self.inputs.insert(
            source.to_string(),
            InputEntry {
                path: path.to_owned(),
                interpolation: None,
            },
        );
        Ok(())
    }

    /// The scenario as TOML (overrides not included).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// The FMU file of an instance, resolved against [`base_dir`](Self::base_dir).
    pub fn fmu_path(&self, instance: &str) -> Option<PathBuf> {
        self.fmus
            .get(instance)
            .map(|entry| self.base_dir.join(&entry.path))
    }

    /// Checks the time settings and returns the grid.
    pub fn time_grid(&self) -> Result<TimeGrid> {
        let nanos = |name: &str, seconds: f64| -> Result<i128> {
            time::seconds_to_nanos(seconds).map_err(|e| {
                let hint = match e {
                    TimeError::NotWholeNanoseconds => " (the master counts whole nanoseconds)",
                    _ => "",
                };
                Error::scenario(
                    name,
                    format!("{} s is {e}{hint}", time::display_seconds(seconds)),
                )
            })
        };
        let step = nanos("step", self.step)?;
        let start = nanos("start_time", self.start_time)?;
        let stop = nanos("stop_time", self.stop_time)?;
        if step <= 0 {
            return Err(Error::scenario(
                "step",
                format!(
                    "must be greater than 0 (got {} s)",
                    time::display_seconds(self.step)
                ),
            ));
        }
        if stop < start {
            return Err(Error::scenario(
                "stop_time",
                format!(
                    "{} s is before start_time {} s",
                    self.stop_time, self.start_time
                ),
            ));
        }
        let span = stop - start;
        if span % step != 0 && !self.single_fmu {
            return Err(Error::scenario(
                "stop_time",
                format!(
                    "stop_time - start_time = {} s is not a whole number of steps of {} s",
                    time::format_seconds(span as i64),
                    self.step
                ),
            ));
        }
        // Each fits i64: `parse_seconds` bounds magnitudes by i64::MAX; a span that
        // does not fit is refused.
        let steps = u64::try_from(span / step).map_err(|_| {
            Error::scenario("stop_time", "the span from start_time is out of range")
        })?;
        if i64::try_from(span).is_err() {
            return Err(Error::scenario(
                "stop_time",
                "the span from start_time is out of range",
            ));
        }
        if span % step != 0 {
            // A single FMU's last step is shortened to the stop time; whether it may be
            // is the FMU's to say ([`grid_for`](Self::grid_for)).
            return Ok(TimeGrid {
                start_ns: start as i64,
                step_ns: step as i64,
                steps: steps + 1,
                stop_ns: stop as i64,
            });
        }
        Ok(TimeGrid::regular(start as i64, step as i64, steps))
    }

    /// The grid of the run with these FMUs, and a note when it is not what the times
    /// say: a single FMU that cannot shorten its last step ends at the last whole step.
    fn grid_for(&self, models: &[&ModelDescription]) -> Result<(TimeGrid, Option<String>)> {
        let grid = self.time_grid()?;
        if !grid.last_step_shortened() {
            return Ok((grid, None));
        }
        let variable = models.iter().all(|md| {
            md.co_simulation
                .as_ref()
                .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
        });
        if variable {
            return Ok((grid, None));
        }
        let whole = TimeGrid::regular(grid.start_ns, grid.step_ns, grid.steps - 1);
        let note = format!(
            "the run ends at the last whole step, t = {} s: {} s is not a whole number of steps \
             of {} s after the start, and the FMU cannot take a shorter last step \
             (canHandleVariableCommunicationStepSize is false)",
            time::format_seconds(whole.stop_ns),
            time::format_seconds(grid.stop_ns),
            time::format_seconds(grid.step_ns)
        );
        Ok((whole, Some(note)))
    }

    /// The file of a signal source, resolved against [`base_dir`](Self::base_dir).
    pub fn input_path(&self, source: &str) -> Option<PathBuf> {
        self.inputs
            .get(source)
            .map(|entry| self.base_dir.join(&entry.path))
    }

    /// Reads the header of every signal source's file, in the order of
    /// [`inputs`](Self::inputs) (by name).
    pub fn signal_headers(&self) -> Result<Vec<SignalHeader>> {
        self.inputs
            .keys()
            .map(|name| {
                let path = self.input_path(name).unwrap_or_default();
                SignalHeader::read(&path)
            })
            .collect()
    }

    /// Checks the scenario against the model descriptions of its instances (in the
    /// order of [`fmus`](Self::fmus), i.e. by name) and resolves it. A scenario with
    /// signal sources is checked with [`check_with`](Self::check_with).
    pub fn check(&self, models: &[&ModelDescription]) -> Result<CheckedScenario> {
        self.check_with(models, &[])
    }

    /// [`check`](Self::check) with the headers of the signal sources' files, in the
    /// order of [`inputs`](Self::inputs) ([`signal_headers`](Self::signal_headers)).
    pub fn check_with(
        &self,
        models: &[&ModelDescription],
        headers: &[SignalHeader],
    ) -> Result<CheckedScenario> {
        let (grid, grid_note) = self.grid_for(models)?;
        let notes = self.notes.iter().cloned().chain(grid_note).collect();
        if self.fmus.is_empty() {
            return Err(Error::scenario("fmus", "the scenario has no FMU instances"));
        }
        let names: Vec<&str> = self.fmus.keys().map(String::as_str).collect();
        if names.len() != models.len() {
            return Err(Error::scenario(
                "fmus",
                format!(
                    "{} instances but {} model descriptions were given",
                    names.len(),
                    models.len()
                ),
            ));
        }
        for name in &names {
            check_instance_name(name, "fmus")?;
        }
        let source_names: Vec<&str> = self.inputs.keys().map(String::as_str).collect();
        if source_names.len() != headers.len() {
            return Err(Error::scenario(
                "inputs",
                format!(
                    "{} signal sources but {} file headers were given",
                    source_names.len(),
                    headers.len()
                ),
            ));
        }
        for name in &source_names {
            check_instance_name(name, "inputs")?;
            if names.contains(name) {
                return Err(Error::scenario(
                    format!("inputs.{name}"),
                    format!(
                        "`{name}` is also an FMU instance; every instance and source needs its own name"
                    ),
                ));
            }
        }
        let find_instance = |item: &str, name: &str| -> Result<usize> {
            names.iter().position(|n| *n == name).ok_or_else(|| {
                Error::scenario(
                    item,
                    format!(
                        "unknown FMU instance `{name}`{}",
                        did_you_mean(name, names.iter().copied())
                    ),
                )
            })
        };

        // Start values: the scenario's, then the overrides.
        let mut starts: Vec<BTreeMap<usize, Value>> = vec![BTreeMap::new(); names.len()];
        for (i, (name, entry)) in self.fmus.iter().enumerate() {
            for (variable, value) in &entry.start {
                let item = format!("fmus.{name}.start.{variable}");
                let (index, var) = find_settable(models[i], name, variable, &item)?;
                let value = typed_toml_value(value, var).ok_or_else(|| {
                    let message = match (integer_range(var.var_type), value) {
                        _ if var.is_array() && !value.is_array() => format!(
                            "`{name}.{variable}` is an array of {}, and {} is not a TOML array",
                            var.var_type,
                            describe_toml(value)
                        ),
                        (Some((lo, hi)), toml::Value::Integer(i)) => {
                            format!(
                                "`{name}.{variable}` is {}, {} ({lo} to {hi}), and {i} is out of that range",
                                a_type(var.var_type),
                                integer_words(var.var_type)
                            )
                        }
                        (_, toml::Value::Integer(i)) if var.var_type.kind() == ValueKind::Float64 => format!(
                            "`{name}.{variable}` is a Real and the integer {i} has no exact Real value; write it as a float"
                        ),
                        _ => format!(
                            "type mismatch: `{name}.{variable}` is {} but the value is {}",
                            a_type(var.var_type),
                            describe_toml(value)
                        ),
                    };
                    Error::scenario(&item, message)
                })?;
                starts[i].insert(index, value);
            }
        }
        for o in &self.overrides {
            let item = format!("--set {}.{}={}", o.instance, o.variable, o.text);
            let i = find_instance(&item, &o.instance)?;
            let (index, var) = find_settable(models[i], &o.instance, &o.variable, &item)?;
            let value = parse_text(var, &o.text).ok_or_else(|| {
                Error::scenario(
                    &item,
                    format!(
                        "type mismatch: `{}.{}` is {}, and `{}` is not one",
                        o.instance,
                        o.variable,
                        a_type(var.var_type),
                        o.text
                    ),
                )
            })?;
            starts[i].insert(index, value);
        }

        // Connections.
        let mut connections = Vec::with_capacity(self.connections.len());
        let mut fed_by: BTreeMap<VarRef, &str> = BTreeMap::new();
        let mut sources: Vec<CheckedSource> = self
            .inputs
            .keys()
            .zip(headers)
            .map(|(name, header)| CheckedSource {
                name: name.clone(),
                header: header.clone(),
                columns: Vec::new(),
            })
            .collect();
        let mut feeds = Vec::new();
        for c in &self.connections {
            let item = format!("connection {} -> {}", c.from, c.to);
            let source = c
                .from
                .split_once('.')
                .and_then(|(instance, _)| source_names.iter().position(|n| *n == instance));
            if let Some(source) = source {
                let to = resolve_endpoint(&item, &c.to, &find_instance, models, Causality::Input)
                    .or_else(|e| {
                    tunable_target(&item, &c.to, &find_instance, models).ok_or(e)
                })?;
                let column = self.source_column(&mut sources[source], &item, c, to, models)?;
                if let Some(previous) = fed_by.insert(to, &c.from) {
                    return Err(Error::scenario(
                        &item,
                        format!("input `{}` is fed twice (also from `{previous}`)", c.to),
                    ));
                }
                feeds.push(CheckedFeed { source, column, to });
                continue;
            }
            let from = resolve_endpoint(&item, &c.from, &find_instance, models, Causality::Output)?;
            let to = resolve_endpoint(&item, &c.to, &find_instance, models, Causality::Input)?;
            let from_var = &models[from.instance].variables[from.variable];
            let to_var = &models[to.instance].variables[to.variable];
            if !from_var.var_type.connects_to(to_var.var_type) {
                return Err(Error::scenario(
                    &item,
                    format!(
                        "type mismatch: `{}` is {} but `{}` is {}",
                        c.from,
                        a_type(from_var.var_type),
                        c.to,
                        a_type(to_var.var_type)
                    ),
                ));
            }
            if let Some(previous) = fed_by.insert(to, &c.from) {
                return Err(Error::scenario(
                    &item,
                    format!("input `{}` is fed twice (also from `{previous}`)", c.to),
                ));
            }
            connections.push(CheckedConnection {
                from,
                to,
                var_type: from_var.var_type,
            });
        }

        // Every input is connected or has a start value.
        for (i, model) in models.iter().enumerate() {
            for (index, var) in model.variables.iter().enumerate() {
                let at = VarRef {
                    instance: i,
                    variable: index,
                };
                if var.causality == Causality::Input
                    && !fed_by.contains_key(&at)
                    && !starts[i].contains_key(&index)
                    && var.start.is_none()
                {
                    return Err(Error::scenario(
                        format!("{}.{}", names[i], var.name),
                        format!(
                            "input is not connected and has no start value (connect it, or set \
                             it in [fmus.{}] start)",
                            names[i]
                        ),
                    ));
                }
            }
        }

        let connections = exchange_order(&connections, models, &names)?;
        let record = self
            .record
            .iter()
            .map(|name| resolve_recorded(name, &names, models, &sources))
            .collect::<Result<Vec<_>>>()?;
        let mut instances = Vec::with_capacity(names.len());
        let mut total_elements = 0usize;
        for (i, ((name, entry), starts)) in self.fmus.iter().zip(starts).enumerate() {
            let elements = array_elements(name, models[i], &starts, &mut total_elements)?;
            for (index, value) in &starts {
                let var = &models[i].variables[*index];
                check_start_value(
                    &format!("fmus.{name}.start.{}", var.name),
                    &format!("{name}.{}", var.name),
                    var,
                    value,
                    elements.get(index).copied(),
                )?;
            }
            let (interface, solver) = interface_of(name, entry, models[i], grid)?;
            instances.push(CheckedInstance {
                name: name.clone(),
                start_values: starts.into_iter().collect(),
                elements,
                debug_logging: entry.debug_logging,
                interface,
                solver,
            });
        }
        check_shapes(&instances, models, &connections, &mut sources, &feeds)?;
        Ok(CheckedScenario {
            grid,
            instances,
            connections,
            sources,
            feeds,
            record,
            notes,
        })
    }

    /// The column of `source` that connection `c` reads, typed by the input `to` it
    /// feeds: found by name, added to the source's used columns on first use, and
    /// checked against the column's earlier uses (one type, one interpolation).
    fn source_column(
        &self,
        source: &mut CheckedSource,
        item: &str,
        c: &Connection,
        to: VarRef,
        models: &[&ModelDescription],
    ) -> Result<usize> {
        let (_, name) = c.from.split_once('.').unwrap_or_default();
        let header = &source.header;
        let index = header.column(name).ok_or_else(|| {
            Error::scenario(
                item,
                format!(
                    "`{}` has no column `{name}`{} (its columns: {})",
                    source.name,
                    did_you_mean(name, header.columns.iter().map(String::as_str)),
                    header.columns.join(", ")
                ),
            )
        })?;
        let target = &models[to.instance].variables[to.variable];
        let continuous = target.variability == Variability::Continuous
            && matches!(
                target.var_type.kind(),
                ValueKind::Float64 | ValueKind::Float32
            );
        let chosen = self.inputs.get(&source.name).and_then(|e| e.interpolation);
        let interpolation = match chosen {
            Some(Interpolation::Linear)
                if !matches!(
                    target.var_type.kind(),
                    ValueKind::Float64 | ValueKind::Float32
                ) =>
            {
                return Err(Error::scenario(
                    item,
                    format!(
                        "[inputs.{}] interpolation = \"linear\", but `{}` is {}: only Real \
                         inputs can be interpolated (use \"hold\")",
                        source.name,
                        c.to,
                        a_type(target.var_type)
                    ),
                ));
            }
            Some(chosen) => chosen,
            None if continuous => Interpolation::Linear,
            None => Interpolation::Hold,
        };
        if let Some(position) = source.columns.iter().position(|s| s.column == index) {
            let earlier = &source.columns[position];
            if earlier.var_type.kind() != target.var_type.kind()
                || earlier.var_type.is_enumeration() != target.var_type.is_enumeration()
            {
                return Err(Error::scenario(
                    item,
                    format!(
                        "type mismatch: column `{}` of `{}` feeds {} already, and `{}` is {}",
                        name,
                        source.name,
                        a_type(earlier.var_type),
                        c.to,
                        a_type(target.var_type)
                    ),
                ));
            }
            if earlier.interpolation != interpolation {
                return Err(Error::scenario(
                    item,
                    format!(
                        "column `{name}` of `{}` feeds a continuous and a discrete input; say \
                         how it is read with interpolation = \"linear\" or \"hold\" in \
                         [inputs.{}]",
                        source.name, source.name
                    ),
                ));
            }
            return Ok(position);
        }
        source.columns.push(ColumnSpec {
            column: index,
            var_type: target.var_type,
            elements: None,
            interpolation,
        });
        Ok(source.columns.len() - 1)
    }

    /// The scenario with its overrides folded into the start values, as TOML text
    /// (what the MCAP metadata records).
    pub fn resolved_toml(&self, checked: &CheckedScenario, models: &[&ModelDescription]) -> String {
        self.resolved(checked, models).to_toml()
    }

    /// The scenario with its overrides folded into the start values.
    pub(crate) fn resolved(
        &self,
        checked: &CheckedScenario,
        models: &[&ModelDescription],
    ) -> Scenario {
        let mut resolved = self.clone();
        resolved.overrides.clear();
        for ((entry, instance), model) in resolved
            .fmus
            .values_mut()
            .zip(&checked.instances)
            .zip(models)
        {
            entry.start = instance
                .start_values
                .iter()
                .map(|(index, value)| (model.variables[*index].name.clone(), value_to_toml(value)))
                .collect();
        }
        resolved
    }
}

fn check_instance_name(name: &str, table: &str) -> Result<()> {
    let item = format!("{table}.{name}");
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(Error::scenario(
            item,
            "an instance name must be non-empty and consist of letters, digits, `_` and `-`",
        ));
    }
    if name == "log" {
        return Err(Error::scenario(
            item,
            "the instance name `log` is reserved (the /log topic carries FMU messages)",
        ));
    }
    Ok(())
}

/// A tunable parameter named `instance.variable` (what a signal source may feed besides
/// inputs, as FMPy's `input=` allows).
fn tunable_target(
    item: &str,
    name: &str,
    find_instance: &dyn Fn(&str, &str) -> Result<usize>,
    models: &[&ModelDescription],
) -> Option<VarRef> {
    let (instance_name, variable) = name.split_once('.')?;
    let instance = find_instance(item, instance_name).ok()?;
    let (index, var) = models[instance].variable(variable)?;
    (var.causality == Causality::Parameter && var.variability == Variability::Tunable).then_some(
        VarRef {
            instance,
            variable: index,
        },
    )
}

/// Resolves a name of `record`: `instance.variable` of any causality, or
/// `source.column` of a column the run uses.
fn resolve_recorded(
    name: &str,
    instances: &[&str],
    models: &[&ModelDescription],
    sources: &[CheckedSource],
) -> Result<RecordRef> {
    let item = format!("record {name}");
    let (instance, variable) = name.split_once('.').ok_or_else(|| {
        Error::scenario(
            &item,
            format!("`{name}` is not of the form INSTANCE.VARIABLE"),
        )
    })?;
    if let Some(i) = instances.iter().position(|n| *n == instance) {
        let model = models[i];
        return match model.variable(variable) {
            Some((index, _)) => Ok(RecordRef::Variable(VarRef {
                instance: i,
                variable: index,
            })),
            None => Err(Error::scenario(
                &item,
                format!(
                    "unknown variable `{variable}` in `{instance}` ({}){}",
                    model.model_name,
                    did_you_mean(variable, model.variables.iter().map(|v| v.name.as_str()))
                ),
            )),
        };
    }
    if let Some(s) = sources.iter().position(|s| s.name == instance) {
        let source = &sources[s];
        let used = source
            .columns
            .iter()
            .position(|c| source.header.columns[c.column] == variable);
        return used
            .map(|column| RecordRef::Column { source: s, column })
            .ok_or_else(|| {
                Error::scenario(
                    &item,
                    format!(
                        "`{instance}` feeds no input from a column `{variable}`{}",
                        did_you_mean(
                            variable,
                            source
                                .columns
                                .iter()
                                .map(|c| source.header.columns[c.column].as_str())
                        )
                    ),
                )
            });
    }
    let all = instances
        .iter()
        .copied()
        .chain(sources.iter().map(|s| s.name.as_str()));
    Err(Error::scenario(
        &item,
        format!(
            "unknown instance `{instance}`{}",
            did_you_mean(instance, all)
        ),
    ))
}

fn a_type(t: VarType) -> String {
    t.with_article()
}

/// The range of an integer type: FMI 2.0 Integer and Enumeration are 32-bit, the FMI
/// 3.0 integer types their own.
fn integer_range(t: VarType) -> Option<(i128, i128)> {
    match t {
        VarType::Fmi3(t) => t.integer_range(),
        _ if t.kind() == ValueKind::Int32 => Some((i32::MIN.into(), i32::MAX.into())),
        _ => None,
    }
}

/// "a 32-bit integer", "an unsigned 8-bit integer", for messages.
fn integer_words(t: VarType) -> &'static str {
    match t.kind() {
        ValueKind::Int8 => "an 8-bit integer",
        ValueKind::UInt8 => "an unsigned 8-bit integer",
        ValueKind::Int16 => "a 16-bit integer",
        ValueKind::UInt16 => "an unsigned 16-bit integer",
        ValueKind::UInt32 => "an unsigned 32-bit integer",
        ValueKind::Int64 => "a 64-bit integer",
        ValueKind::UInt64 => "an unsigned 64-bit integer",
        _ => "a 32-bit integer",
    }
}

/// A `--set` value: one scalar, or an array's elements separated by spaces.
fn parse_text(var: &Variable, text: &str) -> Option<Value> {
    if var.is_array() {
        let items = text
            .split_whitespace()
            .map(|t| Value::parse(var.var_type, t))
            .collect::<Option<Vec<_>>>()?;
        Some(Value::Array(items))
    } else {
        Value::parse(var.var_type, text)
    }
}

fn describe_toml(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => format!("the string {s:?}"),
        toml::Value::Integer(i) => format!("the integer {i}"),
        toml::Value::Float(f) => format!("the float {f}"),
        toml::Value::Boolean(b) => format!("the boolean {b}"),
        other => format!("a TOML {}", other.type_str()),
    }
}

/// A scenario start value for `var`: a TOML array of elements for an array
/// variable, else one scalar.
fn typed_toml_value(value: &toml::Value, var: &Variable) -> Option<Value> {
    match (var.is_array(), value) {
        (true, toml::Value::Array(items)) => Some(Value::Array(
            items
                .iter()
                .map(|item| typed_toml_scalar(item, var.var_type.kind()))
                .collect::<Option<Vec<_>>>()?,
        )),
        (true, _) => None,
        (false, value) => typed_toml_scalar(value, var.var_type.kind()),
    }
}

/// One TOML scalar as a value of `kind`: floats from floats or exactly representable
/// integers, integers in their range (UInt64 also from a decimal string, as TOML
/// integers stop at 2^63 - 1), Booleans from `true`/`false` or `1`/`0`, Binary from a
/// string of hex.
fn typed_toml_scalar(value: &toml::Value, kind: ValueKind) -> Option<Value> {
    let exact_f64 = |i: i64| {
        let f = i as f64;
        (f as i64 == i).then_some(f)
    };
    Some(match (kind, value) {
        (ValueKind::Float64, toml::Value::Float(f)) => Value::Real(*f),
        (ValueKind::Float64, toml::Value::Integer(i)) => Value::Real(exact_f64(*i)?),
        (ValueKind::Float32, toml::Value::Float(f)) => Value::Float32(*f as f32),
        (ValueKind::Float32, toml::Value::Integer(i)) => {
            let f = *i as f32;
            if f as i64 != *i {
                return None;
            }
            Value::Float32(f)
        }
        (ValueKind::Int8, toml::Value::Integer(i)) => Value::Int8(i8::try_from(*i).ok()?),
        (ValueKind::UInt8, toml::Value::Integer(i)) => Value::UInt8(u8::try_from(*i).ok()?),
        (ValueKind::Int16, toml::Value::Integer(i)) => Value::Int16(i16::try_from(*i).ok()?),
        (ValueKind::UInt16, toml::Value::Integer(i)) => Value::UInt16(u16::try_from(*i).ok()?),
        (ValueKind::Int32, toml::Value::Integer(i)) => Value::Integer(i32::try_from(*i).ok()?),
        (ValueKind::UInt32, toml::Value::Integer(i)) => Value::UInt32(u32::try_from(*i).ok()?),
        (ValueKind::Int64, toml::Value::Integer(i)) => Value::Int64(*i),
        (ValueKind::UInt64, toml::Value::Integer(i)) => Value::UInt64(u64::try_from(*i).ok()?),
        (ValueKind::UInt64 | ValueKind::Int64, toml::Value::String(s)) => {
            Value::parse_kind(kind, s)?
        }
        (ValueKind::Boolean, toml::Value::Boolean(b)) => Value::Boolean(*b),
        // The one rule for Boolean text, as `--set` and input files read it: `true`
        // and `false`, or `1` and `0`.
        (ValueKind::Boolean, toml::Value::Integer(i @ (0 | 1))) => Value::Boolean(*i == 1),
        (ValueKind::String, toml::Value::String(s)) => Value::String(s.clone()),
        (ValueKind::Binary, toml::Value::String(s)) => {
            Value::Binary(crate::import::parse_hex(s.trim())?)
        }
        _ => return None,
    })
}

/// The TOML form of a value, read back by [`typed_toml_value`]: a UInt64 above the
/// TOML integer range is a decimal string, Binary a hex string, an array an array.
pub(crate) fn value_to_toml(value: &Value) -> toml::Value {
    match value {
        Value::Real(f) => toml::Value::Float(*f),
        Value::Float32(f) => toml::Value::Float(f64::from(*f)),
        Value::Integer(i) => toml::Value::Integer(i64::from(*i)),
        Value::Int8(i) => toml::Value::Integer(i64::from(*i)),
        Value::UInt8(i) => toml::Value::Integer(i64::from(*i)),
        Value::Int16(i) => toml::Value::Integer(i64::from(*i)),
        Value::UInt16(i) => toml::Value::Integer(i64::from(*i)),
        Value::UInt32(i) => toml::Value::Integer(i64::from(*i)),
        Value::Int64(i) => toml::Value::Integer(*i),
        Value::UInt64(i) => match i64::try_from(*i) {
            Ok(i) => toml::Value::Integer(i),
            Err(_) => toml::Value::String(i.to_string()),
        },
        Value::Boolean(b) => toml::Value::Boolean(*b),
        Value::String(s) => toml::Value::String(s.clone()),
        Value::Binary(b) => toml::Value::String(crate::import::hex(b)),
        Value::Array(items) => toml::Value::Array(items.iter().map(value_to_toml).collect()),
    }
}

/// The interface instance `name` runs through (see [`FmuEntry::interface`]) and, for
/// Model Exchange, its solver settings with the defaults applied. Refuses an interface
/// the FMU does not have, solver keys on a Co-Simulation instance, and bad values.
fn interface_of(
    name: &str,
    entry: &FmuEntry,
    model: &ModelDescription,
    grid: TimeGrid,
) -> Result<(Interface, Option<SolverSettings>)> {
    let item = format!("fmus.{name}");
    let interface = match entry.interface {
        Some(choice) => choice.interface(),
        None if model.co_simulation.is_some() => Interface::CoSimulation,
        None if model.model_exchange.is_some() => Interface::ModelExchange,
        None => Interface::CoSimulation,
    };
    let declared = match interface {
        Interface::CoSimulation => model.co_simulation.is_some(),
        Interface::ModelExchange => model.model_exchange.is_some(),
    };
    if !declared {
        return Err(Error::scenario(
            format!("{item}.interface"),
            format!(
                "{} does not support {} (no <{}> element)",
                model.model_name,
                interface.name(),
                interface.as_str()
            ),
        ));
    }
    // The FMU is loaded with its Co-Simulation binary when it has one (as fmi-import
    // does): a Model Exchange instance of another binary could not be created.
    if interface == Interface::ModelExchange
        && let (Some(cs), Some(me)) = (&model.co_simulation, &model.model_exchange)
        && cs.model_identifier != me.model_identifier
    {
        return Err(Error::scenario(
            format!("{item}.interface"),
            format!(
                "the Model Exchange binary `{}` of {} differs from its Co-Simulation one \
                 `{}`; only FMUs with one binary for both run as Model Exchange",
                me.model_identifier, model.model_name, cs.model_identifier
            ),
        ));
    }
    if interface == Interface::CoSimulation {
        if let Some(key) = entry.solver_keys().first() {
            return Err(Error::scenario(
                format!("{item}.{key}"),
                format!(
                    "`{key}` is a Model Exchange setting, and `{name}` runs as Co-Simulation \
                     (set interface = \"model-exchange\" to integrate it)"
                ),
            ));
        }
        return Ok((interface, None));
    }
    let positive = |key: &str, value: Option<f64>| -> Result<Option<f64>> {
        match value {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(Error::scenario(
                format!("{item}.{key}"),
                format!("must be a finite number greater than zero, not {v}"),
            )),
            other => Ok(other),
        }
    };
    let step = time::to_seconds(grid.step_ns);
    let rtol = positive("rtol", entry.rtol)?
        .or_else(|| model.default_experiment.and_then(|d| d.tolerance))
        .filter(|t| t.is_finite() && *t > 0.0)
        .unwrap_or(1e-5);
    Ok((
        interface,
        Some(SolverSettings {
            kind: entry.solver.unwrap_or(SolverKind::Cvode),
            step: positive("solver_step", entry.solver_step)?.unwrap_or(step),
            rtol,
            atol: positive("atol", entry.atol)?,
            max_step: positive("max_step", entry.max_step)?.unwrap_or(step),
        }),
    ))
}

/// The element count of every array variable of instance `name`, by variable index,
/// from its structural parameters (`starts`, else their start values), adding them to
/// `total`: more than [`MAX_ARRAY_ELEMENTS_IN_TOTAL`] in one run is refused.
fn array_elements(
    name: &str,
    model: &ModelDescription,
    starts: &BTreeMap<usize, Value>,
    total: &mut usize,
) -> Result<BTreeMap<usize, usize>> {
    let mut elements = BTreeMap::new();
    for (index, v) in model.variables.iter().enumerate() {
        if v.is_array() {
            let item = || format!("fmus.{name}");
            let n = model
                .elements(index, |p| starts.get(&p).cloned())
                .map_err(|message| Error::scenario(item(), message))?;
            *total += n;
            if *total > MAX_ARRAY_ELEMENTS_IN_TOTAL {
                return Err(Error::scenario(
                    item(),
                    format!(
                        "`{}` brings the array elements of the run to {total}, more than the \
                         limit of {MAX_ARRAY_ELEMENTS_IN_TOTAL} in total",
                        v.name
                    ),
                ));
            }
            elements.insert(index, n);
        }
    }
    Ok(elements)
}

/// The one check of a start value against its variable (`name`, `INSTANCE.VARIABLE`,
/// of `elements` elements if an array), for the scenario's start values and
/// overrides and for [`Simulation::reset`](crate::Simulation::reset): its type and
/// shape. `item` names where it was given.
pub(crate) fn check_start_value(
    item: &str,
    name: &str,
    var: &Variable,
    value: &Value,
    elements: Option<usize>,
) -> Result<()> {
    if value.fits(var.var_type.kind(), elements) {
        return Ok(());
    }
    Err(Error::scenario(
        item,
        match elements {
            Some(n) => format!(
                "`{name}` is an array of {n} {} elements, and {value} is not one",
                var.var_type
            ),
            None => format!(
                "`{name}` is {}, and {value} is not one",
                var.var_type.with_article()
            ),
        },
    ))
}

/// Refuses a connection or feed between variables of different shapes (a scalar and
/// an array, arrays of different sizes), and sizes the sources' array columns as the
/// inputs they feed.
fn check_shapes(
    instances: &[CheckedInstance],
    models: &[&ModelDescription],
    connections: &[CheckedConnection],
    sources: &mut [CheckedSource],
    feeds: &[CheckedFeed],
) -> Result<()> {
    let elements = |v: VarRef| instances[v.instance].elements.get(&v.variable).copied();
    let full_name = |v: VarRef| {
        format!(
            "{}.{}",
            instances[v.instance].name, models[v.instance].variables[v.variable].name
        )
    };
    for c in connections {
        let (from_n, to_n) = (elements(c.from), elements(c.to));
        if from_n != to_n {
            let shape = |n: Option<usize>| match n {
                None => "a scalar".to_string(),
                Some(n) => format!("an array of {n} elements"),
            };
            let (from, to) = (full_name(c.from), full_name(c.to));
            return Err(Error::scenario(
                format!("connection {from} -> {to}"),
                format!(
                    "shape mismatch: `{from}` is {} but `{to}` is {}",
                    shape(from_n),
                    shape(to_n)
                ),
            ));
        }
    }
    for feed in feeds {
        let n = elements(feed.to);
        let source = &mut sources[feed.source];
        let spec = &mut source.columns[feed.column];
        if spec.elements.is_some() && spec.elements != n {
            return Err(Error::scenario(
                format!("inputs.{}", source.name),
                format!(
                    "shape mismatch: column `{}` feeds arrays of different sizes",
                    source.header.columns[spec.column]
                ),
            ));
        }
        spec.elements = n;
    }
    Ok(())
}

/// Looks up a variable whose start value may be set.
fn find_settable<'m>(
    model: &'m ModelDescription,
    instance: &str,
    variable: &str,
    item: &str,
) -> Result<(usize, &'m crate::import::Variable)> {
    let (index, var) = model.variable(variable).ok_or_else(|| {
        let settable = model
            .variables
            .iter()
            .filter(|v| v.accepts_start_value())
            .map(|v| v.name.as_str());
        let mut hint = did_you_mean(variable, settable);
        if hint.is_empty() {
            hint = did_you_mean(variable, model.variables.iter().map(|v| v.name.as_str()));
        }
        Error::scenario(
            item,
            format!(
                "unknown variable `{variable}` in `{instance}` ({}){hint}",
                model.model_name
            ),
        )
    })?;
    if !var.accepts_start_value() {
        return Err(Error::scenario(
            item,
            format!(
                "`{instance}.{variable}` cannot be given a start value (causality {}, variability \
                 {}, initial {})",
                var.causality.as_str(),
                var.variability.as_str(),
                var.effective_initial().map_or("none", |i| i.as_str())
            ),
        ));
    }
    Ok((index, var))
}

/// Resolves `instance.variable` and checks its causality.
fn resolve_endpoint(
    item: &str,
    name: &str,
    find_instance: &dyn Fn(&str, &str) -> Result<usize>,
    models: &[&ModelDescription],
    wanted: Causality,
) -> Result<VarRef> {
    let (instance_name, variable) = name.split_once('.').ok_or_else(|| {
        Error::scenario(
            item,
            format!("`{name}` is not of the form INSTANCE.VARIABLE"),
        )
    })?;
    let instance = find_instance(item, instance_name)?;
    let model = models[instance];
    let role = if wanted == Causality::Output {
        "output"
    } else {
        "input"
    };
    let Some((index, var)) = model.variable(variable) else {
        let same_role = model
            .variables
            .iter()
            .filter(|v| v.causality == wanted)
            .map(|v| v.name.as_str());
        let mut hint = did_you_mean(variable, same_role);
        if hint.is_empty() {
            hint = did_you_mean(variable, model.variables.iter().map(|v| v.name.as_str()));
        }
        return Err(Error::scenario(
            item,
            format!(
                "unknown variable `{variable}` in `{instance_name}` ({}){hint}",
                model.model_name
            ),
        ));
    };
    if var.causality != wanted {
        let direction = if wanted == Causality::Output {
            "from"
        } else {
            "to"
        };
        return Err(Error::scenario(
            item,
            format!(
                "a connection must go {direction} an {role}, but `{name}` is {} {}",
                if matches!(
                    var.causality,
                    Causality::Input | Causality::Output | Causality::Independent
                ) {
                    "an"
                } else {
                    "a"
                },
                var.causality.as_str()
            ),
        ));
    }
    Ok(VarRef {
        instance,
        variable: index,
    })
}

/// Orders the connections so that each output is read after every input it depends
/// on directly (per `<ModelStructure>`) has been set; a cycle is an algebraic loop.
fn exchange_order(
    connections: &[CheckedConnection],
    models: &[&ModelDescription],
    names: &[&str],
) -> Result<Vec<CheckedConnection>> {
    let n = connections.len();
    // before[j]: connections that must run before j (those feeding an input that
    // connection j's output depends on).
    let mut before: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
    for (j, later) in connections.iter().enumerate() {
        for (i, earlier) in connections.iter().enumerate() {
            if earlier.to.instance == later.from.instance
                && models[later.from.instance]
                    .output_depends_on(later.from.variable, earlier.to.variable)
            {
                before[j].insert(i);
            }
        }
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        // The first connection (in file order) whose prerequisites are all done.
        let next = (0..n).find(|&j| !done[j] && before[j].iter().all(|&i| done[i]));
        match next {
            Some(j) => {
                done[j] = true;
                order.push(connections[j]);
            }
            None => {
                let name = |r: VarRef| {
                    format!(
                        "{}.{}",
                        names[r.instance], models[r.instance].variables[r.variable].name
                    )
                };
                let stuck: Vec<String> = (0..n)
                    .filter(|&j| !done[j])
                    .map(|j| {
                        format!(
                            "{} -> {}",
                            name(connections[j].from),
                            name(connections[j].to)
                        )
                    })
                    .collect();
                return Err(Error::scenario(
                    "connections",
                    format!(
                        "algebraic loop: outputs with direct feedthrough feed each other ({})",
                        stuck.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_times(start: f64, step: f64, stop: f64) -> Scenario {
        let text = "step = 1.0\nstop_time = 1.0\n[fmus.a]\npath = \"a.fmu\"\n";
        let mut s = Scenario::from_toml_str(text, Path::new("."), Path::new("s.toml")).unwrap();
        s.start_time = start;
        s.step = step;
        s.stop_time = stop;
        s
    }

    #[test]
    fn time_checks() {
        let err = with_times(0.0, 0.0, 1.0)
            .time_grid()
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("step") && err.contains("greater than 0"),
            "{err}"
        );
        let err = with_times(0.0, -0.02, 1.0)
            .time_grid()
            .unwrap_err()
            .to_string();
        assert!(err.contains("greater than 0"), "{err}");
        let err = with_times(2.0, 0.02, 1.0)
            .time_grid()
            .unwrap_err()
            .to_string();
        assert!(err.contains("before start_time"), "{err}");
        let err = with_times(0.0, 1e-10, 1.0)
            .time_grid()
            .unwrap_err()
            .to_string();
        assert!(err.contains("whole number of nanoseconds"), "{err}");
        let err = with_times(0.0, 0.02, 1.01)
            .time_grid()
            .unwrap_err()
            .to_string();
        assert!(err.contains("whole number of steps"), "{err}");
        assert_eq!(with_times(1.0, 0.5, 1.0).time_grid().unwrap().steps, 0);
    }

    #[test]
    fn syntax_errors_are_one_line_with_a_hint() {
        let err = Scenario::from_toml_str(
            "stpe = 0.02\nstop_time = 1\n[fmus]\n",
            Path::new("."),
            Path::new("s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(!err.contains('\n'), "{err}");
        assert!(err.contains("line 1"), "{err}");
        assert!(err.contains("did you mean `step`?"), "{err}");
        let err = Scenario::from_toml_str("step = \n", Path::new("."), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(!err.contains('\n'), "{err}");
    }

    #[test]
    fn overrides_parse() {
        let o = Override::parse("sink.enabled=false").unwrap();
        assert_eq!(
            (o.instance.as_str(), o.variable.as_str(), o.text.as_str()),
            ("sink", "enabled", "false")
        );
        let o = Override::parse("robot.arm.angle=1").unwrap();
        assert_eq!(o.variable, "arm.angle");
        assert!(Override::parse("nonlinear=false").is_err());
        assert!(Override::parse("robot.angle0").is_err());
        assert!(Override::parse(".x=1").is_err());
    }

    #[test]
    fn suggestions() {
        assert_eq!(
            did_you_mean("sorce", ["source", "sink"]),
            " (did you mean `source`?)"
        );
        assert_eq!(
            did_you_mean("anlge", ["angle", "x"]),
            " (did you mean `angle`?)"
        );
        assert_eq!(
            did_you_mean("Angle", ["angle", "x"]),
            " (did you mean `angle`?)"
        );
        assert_eq!(did_you_mean("voltage", ["angle", "x"]), "");
    }

    const GAIN: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="Gain" guid="g">
  <CoSimulation modelIdentifier="Gain"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="3" causality="input"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    fn gain() -> ModelDescription {
        ModelDescription::parse(Path::new("gain.fmu"), GAIN).unwrap()
    }

    fn two_gains(connections: &str) -> Result<CheckedScenario> {
        let text = format!(
            "step = 0.1\nstop_time = 1\n[fmus.a]\npath = \"a.fmu\"\nstart = {{ n = 1 }}\n[fmus.b]\npath = \"b.fmu\"\nstart = {{ n = 2 }}\n{connections}"
        );
        let s = Scenario::from_toml_str(&text, Path::new("."), Path::new("t.toml")).unwrap();
        let g = gain();
        s.check(&[&g, &g])
    }

    #[test]
    fn orders_direct_feedthrough_after_its_inputs() {
        let checked = two_gains(
            "[[connections]]\nfrom = \"b.y\"\nto = \"a.u\"\n[[connections]]\nfrom = \"a.y\"\nto = \"b.u\"\n",
        );
        let err = checked.unwrap_err().to_string();
        assert!(err.contains("algebraic loop"), "{err}");
        let checked = two_gains("[[connections]]\nfrom = \"b.y\"\nto = \"a.u\"\n").unwrap();
        assert_eq!(checked.connections.len(), 1);
        assert_eq!(
            checked.instances[0].start_values,
            vec![(3, Value::Integer(1))]
        );
    }

    #[test]
    fn chain_is_sorted() {
        let text = "step = 0.1\nstop_time = 1\n\
            [fmus.a]\npath = \"a.fmu\"\nstart = { n = 1 }\n\
            [fmus.b]\npath = \"b.fmu\"\nstart = { n = 1 }\n\
            [fmus.c]\npath = \"c.fmu\"\nstart = { n = 1, u = 1.0 }\n\
            [[connections]]\nfrom = \"b.y\"\nto = \"a.u\"\n\
            [[connections]]\nfrom = \"c.y\"\nto = \"b.u\"\n";
        let s = Scenario::from_toml_str(text, Path::new("."), Path::new("t.toml")).unwrap();
        let g = gain();
        let checked = s.check(&[&g, &g, &g]).unwrap();
        // c.y -> b.u must come before b.y (which depends on b.u) -> a.u.
        assert_eq!(checked.connections[0].from.instance, 2);
        assert_eq!(checked.connections[1].from.instance, 1);
    }

    const ARRAYS: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="A" instantiationToken="t">
  <CoSimulation modelIdentifier="A"/>
  <ModelVariables>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="u" valueReference="2" causality="input" start="0 0 0"><Dimension valueReference="1"/></Float64>
    <UInt64 name="big" valueReference="3" causality="input" start="0"/>
    <Binary name="b" valueReference="4" causality="input"><Start value="00"/></Binary>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    fn check_arrays(start: &str, set: &[&str]) -> Result<CheckedScenario> {
        let text = format!(
            "step = 0.1\nstop_time = 1\n[fmus.a]\npath = \"a.fmu\"\nstart = {{ {start} }}\n"
        );
        let mut s = Scenario::from_toml_str(&text, Path::new("."), Path::new("t.toml")).unwrap();
        for o in set {
            s.overrides.push(Override::parse(o).unwrap());
        }
        let md = ModelDescription::parse(Path::new("a.fmu"), ARRAYS).unwrap();
        s.check(&[&md])
    }

    #[test]
    fn fmi3_start_values_take_arrays_64_bit_integers_and_hex() {
        let checked = check_arrays(
            "u = [1.0, 2, -3.5], big = \"18446744073709551615\", b = \"C0FFEE\", n = 3",
            &[],
        )
        .unwrap();
        let starts: BTreeMap<usize, Value> =
            checked.instances[0].start_values.iter().cloned().collect();
        assert_eq!(
            starts[&1],
            Value::Array(vec![Value::Real(1.0), Value::Real(2.0), Value::Real(-3.5)])
        );
        assert_eq!(starts[&2], Value::UInt64(u64::MAX));
        assert_eq!(starts[&3], Value::Binary(vec![0xc0, 0xff, 0xee]));
        assert_eq!(starts[&0], Value::UInt64(3));
        // --set: an array's elements separated by spaces.
        let checked = check_arrays("", &["a.u=4 5 6", "a.big=7"]).unwrap();
        let starts: BTreeMap<usize, Value> =
            checked.instances[0].start_values.iter().cloned().collect();
        assert_eq!(
            starts[&1],
            Value::Array(vec![Value::Real(4.0), Value::Real(5.0), Value::Real(6.0)])
        );
        // The resolved scenario writes them back in a form that reads again.
        assert_eq!(
            value_to_toml(&Value::UInt64(u64::MAX)),
            toml::Value::String("18446744073709551615".into())
        );
        assert_eq!(
            value_to_toml(&starts[&1]),
            toml::Value::Array(vec![4.0.into(), 5.0.into(), 6.0.into()])
        );

        let err = check_arrays("u = 1.0", &[]).unwrap_err().to_string();
        assert!(
            err.contains("`a.u` is an array of Float64, and the float 1 is not a TOML array"),
            "{err}"
        );
        let err = check_arrays("u = [1.0, \"x\"]", &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("type mismatch: `a.u`"), "{err}");
        let err = check_arrays("big = -1", &[]).unwrap_err().to_string();
        assert!(
            err.contains("an unsigned 64-bit integer (0 to 18446744073709551615), and -1 is out of that range"),
            "{err}"
        );
        let err = check_arrays("b = \"abc\"", &[]).unwrap_err().to_string();
        assert!(err.contains("`a.b` is a Binary"), "{err}");
    }
}
