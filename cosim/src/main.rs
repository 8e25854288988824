//! `cosim`: run FMI 2.0 and FMI 3.0 FMUs, Co-Simulation and Model Exchange, alone or in
//! scenarios, log them to MCAP, and inspect FMUs;
//! and the An & Choi study's commands (`design`, `sweep`, `merge`, `bench`).
//!
//! The binary is the wiring: the general master is the `harness` library, the study
//! is the `an-choi` library, and the argument parsing and progress bars live here.
//!
//! ```text
//! cosim run [SCENARIO.toml] [--out FILE.mcap] [--csv FILE.csv]
//!           [--set INSTANCE.VAR=VALUE]... [--stop-time S] [--step S]
//!           [--save-state FILE --at T] [--resume FILE]
//! cosim linearize FILE.fmu [--at NAME=VALUE]... [--json]
//! cosim info FILE.fmu
//! cosim design [--poles LIST] [--param NAME=VALUE]... [--q LIST] [--r R] [--json]
//! cosim sweep [SCENARIO.toml] [--config NAME]... [--grid] [--shard I/N] [--out FILE] ...
//! cosim merge PART.json... --out FILE
//! cosim bench [--runs N] [--warmup N] [--json]
//! ```
//!
//! Exit status: 0 on success (also when an FMU ended the run, with `fmi2Discard` and
//! `fmi2Terminated`), 1 on any error (one line on stderr), 2 for a usage error, and
//! `128 + signal` when `cosim run` was stopped by SIGINT (130), SIGTERM (143) or
//! SIGHUP (129): the output files are finished and in place, the unpacked FMUs
//! removed. A closed stdout is not an error: the summary is dropped and the exit
//! status is the run's own.

/// `print!` that ignores a closed stdout (`cosim run | head -0`): the run's outcome
/// and its files do not depend on whether anyone reads the summary.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `println!` that ignores a closed stdout, as [`out!`].
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod design_cmd;
mod sweep_cmd;

use std::io::IsTerminal;
use std::path::Path;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use an_choi::{PendulumSummaryObserver, Result};
use clap::{Parser, Subcommand};
use harness::import::{Limits, Status};
use harness::observer::{Encoding, EndReason, LogEntry, Point, RunEnd, RunSetup};
use harness::scenario::Override;
use harness::time::format_seconds;
use harness::{CsvWriter, Error, McapWriter, Observer, Scenario, Simulation, SummaryObserver};

/// Runs FMI 2.0 and FMI 3.0 Co-Simulation FMUs with a fixed communication step, logs
/// every exchanged value to MCAP, and inspects and linearizes FMUs.
#[derive(Debug, Parser)]
#[command(name = "cosim", version, disable_help_subcommand = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario (the built-in default when no file is given) and print a summary.
    Run(Box<RunArgs>),
    /// Linearize an FMU at an operating point from its directional derivatives:
    /// A, B, C, D (Model Exchange) or D (Co-Simulation only), and A's eigenvalues.
    Linearize {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// A parameter or input (start value) or a continuous state (set after
        /// initialization), e.g. `--at coupled=false --at theta=0.1`. Repeatable.
        #[arg(long = "at", value_name = "NAME=VALUE", allow_hyphen_values = true)]
        at: Vec<String>,
        /// Print JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
    /// Gains for the linear model of eq (26): Ackermann (eq 29) and LQR.
    Design(design_cmd::DesignArgs),
    /// Region of attraction through the FMUs: the boundary along theta0 (1-D) or a
    /// theta0 x theta_dot0 grid (2-D), in parallel.
    Sweep(sweep_cmd::SweepArgs),
    /// Join the parts of a sweep run with --shard.
    Merge(sweep_cmd::MergeArgs),
    /// Show an FMU's model information, capabilities and variables.
    Info {
        /// The `.fmu` file.
        fmu: PathBuf,
    },
    /// Print the help of `cosim` or of one of its commands (`cosim help run`).
    Help {
        /// The command, e.g. `run`.
        command: Option<String>,
    },
    /// Time the default scenario directly, through the FMUs, and with MCAP logging.
    Bench {
        /// Timed runs of each way (median and minimum are reported).
        #[arg(long, default_value_t = 51)]
        runs: usize,
        /// Untimed runs first.
        #[arg(long, default_value_t = 5)]
        warmup: usize,
        /// Print the figures as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Options of `cosim run`.
#[derive(Debug, clap::Args)]
struct RunArgs {
    /// What to run: a scenario file (TOML; relative paths in it resolve against its
    /// directory), or one FMU on its own (any file that is a zip archive), with its
    /// DefaultExperiment. Without it, the built-in default scenario.
    #[arg(value_name = "SCENARIO.toml|MODEL.fmu")]
    target: Option<PathBuf>,
    /// Where to write the MCAP log (its directory is created) [default: out/run.mcap].
    #[arg(long, value_name = "FILE.mcap", conflicts_with = "no_mcap")]
    out: Option<PathBuf>,
    /// Write no MCAP log (for runs that need only --csv, or only the summary).
    #[arg(long)]
    no_mcap: bool,
    /// Also write every communication point as CSV (one FMU on its own: `time` and its
    /// outputs by bare name, as fmusim and FMPy write results).
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Record only these variables, in this order, in the MCAP and CSV files (any
    /// variable: locals and parameters too; bare names for one FMU, INSTANCE.VAR in a
    /// scenario). One name per flag, repeatable.
    #[arg(long = "record", value_name = "NAME")]
    record: Vec<String>,
    /// Feed the FMU's inputs from a CSV time series (one FMU on its own): a header of
    /// names, the first column the time; each column sets the input (or tunable
    /// parameter) of its name, interpolated linearly if continuous, else held.
    #[arg(long, value_name = "FILE.csv")]
    input_file: Option<PathBuf>,
    /// The encoding of the instances' MCAP messages: `json` (with a JSON Schema,
    /// the default) or `protobuf` (with a FileDescriptorSet; smaller and cheaper
    /// to write). Foxglove decodes both.
    #[arg(long, value_name = "NAME", default_value = "json", value_parser = ["json", "protobuf"])]
    encoding: String,
    /// Override a start value, parsed by the variable's declared type
    /// (e.g. `--set controller.nonlinear=false`; for one FMU, the bare name). Repeatable.
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    set: Vec<String>,
    /// Override the start time, seconds (may be negative).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    start_time: Option<String>,
    /// Override the stop time, seconds.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    stop_time: Option<String>,
    /// Override the communication step, seconds.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    step: Option<String>,
    /// Save every FMU's state at the point `--at T` to FILE (JSON), after the
    /// exchange and recording of T and before its step; the run goes on to the
    /// stop time. Needs canGetAndSetFMUstate and canSerializeFMUstate.
    #[arg(long, value_name = "FILE", requires = "at")]
    save_state: Option<PathBuf>,
    /// The communication point for `--save-state`, seconds (on the step grid).
    #[arg(
        long,
        value_name = "T",
        requires = "save_state",
        allow_hyphen_values = true
    )]
    at: Option<String>,
    /// Run the FMU (one on its own) through this interface: `co-simulation` or
    /// `model-exchange` [default: Co-Simulation where the FMU has it, else Model
    /// Exchange].
    #[arg(long, value_name = "NAME", value_parser = ["co-simulation", "model-exchange"])]
    interface: Option<String>,
    /// The Model Exchange solver: `euler` (fixed step) or `cvode` (SUNDIALS CVODE: BDF,
    /// root finding on the event indicators) [default: cvode].
    #[arg(long, value_name = "NAME", value_parser = ["euler", "cvode"])]
    solver: Option<String>,
    /// Euler's step, seconds [default: the communication step].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    solver_step: Option<String>,
    /// CVODE's relative tolerance [default: the FMU's DefaultExperiment tolerance,
    /// else 1e-5].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    rtol: Option<String>,
    /// CVODE's absolute tolerance, for every state [default: rtol times each state's
    /// nominal value].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    atol: Option<String>,
    /// CVODE's largest step, seconds [default: the communication step].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    max_step: Option<String>,
    /// Continue a run from a state file of `--save-state`: its scenario (a scenario
    /// or --set/--stop-time/--step given as well must match it), from the saved
    /// point on; the MCAP holds the points from there.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
}

/// What `cosim run` runs, and the files it reads for it (for the check that no
/// output overwrites one).
struct RunTarget {
    scenario: Scenario,
    inputs: Vec<(String, PathBuf)>,
}

/// The scenario `cosim run` was asked for: a scenario file, one FMU on its own (a zip
/// archive, whatever its name), the saved scenario of `--resume`, or the built-in one;
/// with the command line's times, start values, input file and record list applied.
fn run_target(args: &RunArgs) -> Result<RunTarget> {
    let time = |option: &'static str, text: &Option<String>| -> harness::Result<Option<f64>> {
        text.as_deref().map(|t| parse_time(option, t)).transpose()
    };
    let times = harness::scenario::SingleFmuTimes {
        start: time("--start-time", &args.start_time)?,
        stop: time("--stop-time", &args.stop_time)?,
        step: time("--step", &args.step)?,
    };
    let fmu = match &args.target {
        Some(path) => harness::scenario::is_zip_archive(path)?,
        None => false,
    };
    let mut inputs = Vec::new();
    let mut scenario = match (&args.target, &args.resume) {
        (Some(path), _) if fmu => {
            let (md, _) = harness::import::inspect(path, &Limits::default())?;
            let mut scenario = Scenario::for_fmu(path, &md, times)?;
            if let Some(file) = &args.input_file {
                scenario.add_input_file(file, &md)?;
            }
            let instance = scenario.fmus.keys().next().cloned().unwrap_or_default();
            for arg in &args.set {
                scenario.overrides.push(bare_override(arg, &instance, &md)?);
            }
            for name in &args.record {
                scenario.record.push(bare_name(name, &instance, &md));
            }
            if let Some(entry) = scenario.fmus.get_mut(&instance) {
                apply_solver_args(args, entry)?;
            }
            scenario
        }
        (Some(path), _) => {
            let text_error = |e: Error| match e {
                Error::Import(fmi_import::Error::Io { source, .. })
                    if source.kind() == std::io::ErrorKind::InvalidData =>
                {
                    Error::Argument {
                        option: "run",
                        value: path.display().to_string(),
                        message: "is neither an FMU (a zip archive) nor a scenario file (TOML \
                                  text)"
                            .to_string(),
                    }
                }
                other => other,
            };
            let scenario = Scenario::from_file(path).map_err(text_error)?;
            inputs.push(("the scenario".to_string(), path.clone()));
            scenario
        }
        // --set, --stop-time or --step with --resume apply to the saved scenario,
        // whose FMUs are wherever the saved run found them.
        (None, Some(file)) => harness::state_file::StateFile::read(file)?.scenario(file)?,
        (None, None) => an_choi::scenario::builtin(),
    };
    if !fmu {
        if let Some((option, value)) = solver_arg_given(args) {
            return Err(Error::Argument {
                option,
                value: value.to_string(),
                message: "sets how one FMU run on its own is run (`cosim run MODEL.fmu`); in a \
                          scenario, set interface, solver, solver_step, rtol, atol and max_step \
                          in the instance's [fmus.<name>] table"
                    .to_string(),
            }
            .into());
        }
        if let Some(file) = &args.input_file {
            return Err(Error::Argument {
                option: "--input-file",
                value: file.display().to_string(),
                message: "feeds one FMU run on its own (`cosim run MODEL.fmu --input-file \
                          FILE`); a scenario names its signal sources in [inputs.<name>]"
                    .to_string(),
            }
            .into());
        }
        for arg in &args.set {
            scenario.overrides.push(Override::parse(arg)?);
        }
        if let Some(t) = times.start {
            scenario.start_time = t;
        }
        if let Some(t) = times.stop {
            scenario.stop_time = t;
        }
        if let Some(h) = times.step {
            scenario.step = h;
        }
        if !args.record.is_empty() {
            scenario.record = args.record.clone();
        }
    }
    inputs.extend(scenario_inputs(&scenario, None));
    for name in scenario.inputs.keys() {
        if let Some(path) = scenario.input_path(name) {
            inputs.push((format!("the input file of `{name}`"), path));
        }
    }
    if let Some(file) = &args.resume {
        inputs.push(("the state file of --resume".to_string(), file.clone()));
    }
    Ok(RunTarget { scenario, inputs })
}

/// The first Model Exchange option given, if any, and its value.
fn solver_arg_given(args: &RunArgs) -> Option<(&'static str, &str)> {
    [
        ("--interface", &args.interface),
        ("--solver", &args.solver),
        ("--solver-step", &args.solver_step),
        ("--rtol", &args.rtol),
        ("--atol", &args.atol),
        ("--max-step", &args.max_step),
    ]
    .into_iter()
    .find_map(|(option, value)| Some((option, value.as_deref()?)))
}

/// The Model Exchange options of `cosim run MODEL.fmu` into the FMU's entry; the
/// scenario check refuses bad values (and solver options for Co-Simulation) before
/// anything runs.
fn apply_solver_args(args: &RunArgs, entry: &mut harness::scenario::FmuEntry) -> Result<()> {
    use harness::scenario::{InterfaceChoice, SolverKind};
    let number = |option: &'static str, text: &Option<String>| -> Result<Option<f64>> {
        text.as_deref()
            .map(|t| {
                t.trim().parse::<f64>().map_err(|_| {
                    Error::Argument {
                        option,
                        value: t.to_string(),
                        message: "not a number".to_string(),
                    }
                    .into()
                })
            })
            .transpose()
    };
    if let Some(name) = &args.interface {
        entry.interface = Some(match name.as_str() {
            "model-exchange" => InterfaceChoice::ModelExchange,
            _ => InterfaceChoice::CoSimulation,
        });
    }
    if let Some(name) = &args.solver {
        entry.solver = Some(match name.as_str() {
            "euler" => SolverKind::Euler,
            _ => SolverKind::Cvode,
        });
    }
    entry.solver_step = number("--solver-step", &args.solver_step)?;
    entry.rtol = number("--rtol", &args.rtol)?;
    entry.atol = number("--atol", &args.atol)?;
    entry.max_step = number("--max-step", &args.max_step)?;
    Ok(())
}

/// A variable of a single FMU named on the command line: its bare name, or
/// `INSTANCE.NAME` with the instance prefix (a bare name is tried first, as FMI names
/// may contain dots). Returns `INSTANCE.NAME`.
fn bare_name(name: &str, instance: &str, md: &harness::ModelDescription) -> String {
    match name
        .strip_prefix(instance)
        .and_then(|r| r.strip_prefix('.'))
    {
        Some(rest) if md.variable(name).is_none() => format!("{instance}.{rest}"),
        _ => format!("{instance}.{name}"),
    }
}

/// `--set NAME=VALUE` for a single FMU (see [`bare_name`]).
fn bare_override(arg: &str, instance: &str, md: &harness::ModelDescription) -> Result<Override> {
    let (name, _) = arg.split_once('=').ok_or_else(|| Error::Argument {
        option: "--set",
        value: arg.to_string(),
        message: "expected NAME=VALUE".to_string(),
    })?;
    let qualified = bare_name(name.trim(), instance, md);
    let (_, variable) = qualified.split_once('.').unwrap_or_default();
    let (_, text) = arg.split_once('=').unwrap_or_default();
    Ok(Override {
        instance: instance.to_string(),
        variable: variable.to_string(),
        text: text.to_string(),
    })
}

/// Prints FMU warnings to stderr as they happen (errors end the run and are
/// reported once, at the end; everything is in the MCAP `/log` topic).
struct WarningPrinter;

impl Observer for WarningPrinter {
    fn start(&mut self, _setup: &RunSetup) -> harness::Result<()> {
        Ok(())
    }

    fn record(&mut self, _point: &Point<'_>) -> harness::Result<()> {
        Ok(())
    }

    fn log(&mut self, entry: &LogEntry<'_>) -> harness::Result<()> {
        if entry.message.status == Status::Warning && entry.instance != "cosim" {
            let m = entry.message;
            let category = if m.category.is_empty() {
                String::new()
            } else {
                format!(" [{}]", m.category)
            };
            eprintln!(
                "warning: {}{category} at t = {} s: {}",
                entry.instance,
                format_seconds(entry.time_ns),
                m.message.replace('\n', " ")
            );
        }
        Ok(())
    }
}

/// A progress bar on stderr, shown only when stderr is a terminal and the run has
/// taken longer than half a second.
struct Progress {
    total: u64,
    started: Instant,
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    fn new() -> Self {
        Progress {
            total: 0,
            started: Instant::now(),
            bar: None,
        }
    }
}

impl Observer for Progress {
    fn start(&mut self, setup: &RunSetup) -> harness::Result<()> {
        self.total = setup.grid.steps + 1;
        self.started = Instant::now();
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> harness::Result<()> {
        if self.bar.is_none() && self.started.elapsed() > Duration::from_millis(500) {
            // Hidden until styled and given its first time, so that no frame shows
            // an empty `t =  s`.
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(self.total),
                indicatif::ProgressDrawTarget::hidden(),
            );
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} points, t = {msg} s, {eta} left",
            ) {
                bar.set_style(style);
            }
            bar.set_message(format_seconds(point.time_ns));
            bar.set_position(point.index + 1);
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_message(format_seconds(point.time_ns));
            bar.set_position(point.index + 1);
        }
        Ok(())
    }

    fn finish(&mut self, _end: &RunEnd) -> harness::Result<()> {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
        Ok(())
    }
}

fn parse_time(option: &'static str, text: &str) -> harness::Result<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| Error::Argument {
            option,
            value: text.to_string(),
            message: "expected a number of seconds".to_string(),
        })
}

/// How `cosim run` ended, for the exit status.
struct RunOutcome {
    /// The signal that stopped the run, and the time of the last point written.
    stopped_by: Option<(i32, Option<i64>)>,
}

/// The signals that stop `cosim run` cleanly: the next step is not taken, the
/// files are finished, and the exit status is `128 + signal`.
const STOP_SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];

/// The name of a stop signal.
fn signal_name(signal: i32) -> &'static str {
    match signal {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

/// Installs the handlers of [`STOP_SIGNALS`]: each sets `stop` and records itself
/// in `caught`. From then on they no longer end the process.
fn handle_stop_signals(stop: &Arc<AtomicBool>, caught: &Arc<AtomicUsize>) {
    for signal in STOP_SIGNALS {
        let installed =
            signal_hook::flag::register_usize(signal, Arc::clone(caught), signal as usize)
                .and_then(|_| signal_hook::flag::register(signal, Arc::clone(stop)));
        if let Err(e) = installed {
            eprintln!(
                "warning: {} will not stop the run cleanly ({e})",
                signal_name(signal)
            );
        }
    }
}

/// The files a scenario reads: its own file (when it has one) and every instance's
/// FMU, each with the role that names it in messages.
fn scenario_inputs(scenario: &Scenario, file: Option<&Path>) -> Vec<(String, PathBuf)> {
    let mut inputs: Vec<(String, PathBuf)> = file
        .map(|f| ("the scenario".to_string(), f.to_owned()))
        .into_iter()
        .collect();
    for name in scenario.fmus.keys() {
        if let Some(path) = scenario.fmu_path(name) {
            inputs.push((format!("the FMU of instance `{name}`"), path));
        }
    }
    inputs
}

/// Refuses, before anything runs, an output that is one of the run's inputs or another
/// output (see [`harness::output::check_distinct`]).
fn check_outputs(outputs: &[(&str, &Path)], inputs: &[(String, PathBuf)]) -> harness::Result<()> {
    use harness::output::RunFile;
    let outputs: Vec<RunFile<'_>> = outputs
        .iter()
        .map(|&(role, path)| RunFile { role, path })
        .collect();
    let inputs: Vec<RunFile<'_>> = inputs
        .iter()
        .map(|(role, path)| RunFile { role, path })
        .collect();
    harness::output::check_distinct(&outputs, &inputs)
}

fn run(args: RunArgs) -> Result<RunOutcome> {
    let RunTarget { scenario, inputs } = run_target(&args)?;
    let RunArgs {
        target,
        out,
        no_mcap,
        csv,
        encoding,
        set,
        start_time,
        stop_time,
        step,
        save_state,
        at,
        resume,
        ..
    } = args;
    let encoding = Encoding::parse(&encoding).unwrap_or_default();
    let out = (!no_mcap).then(|| out.unwrap_or_else(|| PathBuf::from("out/run.mcap")));
    // From here on SIGINT, SIGTERM and SIGHUP stop the run cleanly, also while the
    // FMUs load: what was unpacked is removed on the way out.
    let stop = Arc::new(AtomicBool::new(false));
    let caught = Arc::new(AtomicUsize::new(0));
    handle_stop_signals(&stop, &caught);
    let stopped = || {
        stop.load(Ordering::SeqCst)
            .then(|| caught.load(Ordering::SeqCst) as i32)
    };
    // With --resume, a scenario on the command line must match the saved one.
    let given = target.is_some()
        || !set.is_empty()
        || start_time.is_some()
        || stop_time.is_some()
        || step.is_some();
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    outputs.extend(out.as_deref().map(|o| ("--out", o)));
    outputs.extend(csv.as_deref().map(|c| ("--csv", c)));
    outputs.extend(save_state.as_deref().map(|s| ("--save-state", s)));
    check_outputs(&outputs, &inputs)?;

    let (mut simulation, resume_states) = match &resume {
        Some(file) => {
            let resume = harness::state_file::load_for_resume(file, given.then_some(&scenario))?;
            for note in &resume.notes {
                eprintln!("note: {note}");
            }
            (resume.simulation, Some(resume.states))
        }
        None => match Simulation::new(&scenario) {
            Ok(simulation) => (simulation, None),
            // A load cut short by a stop signal (an interrupted read, say) is the
            // signal's outcome, not an error of the FMU.
            Err(_) if stopped().is_some() => {
                return Ok(RunOutcome {
                    stopped_by: stopped().map(|signal| (signal, None)),
                });
            }
            Err(e) => return Err(e.into()),
        },
    };
    if let Some(signal) = stopped() {
        // Stopped while loading: nothing has run and nothing was written.
        return Ok(RunOutcome {
            stopped_by: Some((signal, None)),
        });
    }
    if let Some(text) = &at {
        let k = harness::state_file::point_at(&simulation.grid(), text)?;
        if let Some(saved) = &resume_states
            && k < saved.point
        {
            return Err(Error::Argument {
                option: "--at",
                value: text.clone(),
                message: format!(
                    "before t = {} s, where the resumed run starts",
                    format_seconds(saved.time_ns)
                ),
            }
            .into());
        }
        simulation.save_states_at(k)?;
    }
    simulation.set_stop_flag(Arc::clone(&stop));

    let mut mcap = out
        .as_deref()
        .map(|out| McapWriter::create_with(out, encoding))
        .transpose()?;
    let single_fmu = simulation.scenario().single_fmu;
    let mut csv_writer = csv
        .as_deref()
        .map(|path| CsvWriter::create(path).map(|w| if single_fmu { w.single_fmu() } else { w }))
        .transpose()?;
    let mut summary = SummaryObserver::new();
    // The study's own lines, for the study's scenarios only.
    let mut pendulum =
        an_choi::scenario::is_study(simulation.scenario()).then(PendulumSummaryObserver::new);
    let mut warnings = WarningPrinter;
    let mut progress = std::io::stderr().is_terminal().then(Progress::new);

    let mut observers: Vec<&mut dyn Observer> = vec![&mut summary, &mut warnings];
    if let Some(m) = mcap.as_mut() {
        observers.push(m);
    }
    if let Some(c) = csv_writer.as_mut() {
        observers.push(c);
    }
    if let Some(p) = pendulum.as_mut() {
        observers.push(p);
    }
    if let Some(p) = progress.as_mut() {
        observers.push(p);
    }
    let result = match &resume_states {
        Some(states) => simulation.run_resumed(&mut observers, states),
        None => simulation.run(&mut observers),
    };
    drop(observers);
    // Written even if the run failed after the save point.
    let mut saved_note = None;
    if let Some(path) = &save_state {
        match harness::state_file::StateFile::from_simulation(&simulation) {
            Some(file) => {
                file.write(path)?;
                saved_note = Some(format!(
                    "saved the state at t = {} s (point {}) to {}",
                    format_seconds(file.states.time_ns),
                    file.states.point,
                    path.display()
                ));
            }
            None if result.is_ok() => {
                eprintln!("warning: the run stopped before --at; no state was saved");
            }
            None => {}
        }
    }

    if let Some(s) = summary.summary()
        && s.points > 0
    {
        if let Some(saved) = &resume_states {
            outln!(
                "resumed at t = {} s (point {}): the summary covers the resumed part only",
                format_seconds(saved.time_ns),
                saved.point
            );
        }
        outln!("{s}");
        if let Some(p) = pendulum.as_ref().and_then(PendulumSummaryObserver::summary) {
            outln!("{p}");
        }
        for (instance, stats) in simulation.solver_stats() {
            outln!(
                "solver:        `{instance}`: {} steps, {} right-hand-side evaluations, {} \
                 event-indicator evaluations",
                stats.steps,
                stats.rhs_evals,
                stats.root_evals
            );
        }
    }
    let end = result?;
    let written: Vec<String> = out
        .iter()
        .chain(&csv)
        .map(|p| p.display().to_string())
        .collect();
    if written.is_empty() {
        outln!("{} points (no file written: --no-mcap)", end.points);
    } else {
        outln!("wrote {} ({} points)", written.join(" and "), end.points);
    }
    if let Some(note) = saved_note {
        outln!("{note}");
    }
    Ok(RunOutcome {
        stopped_by: (end.reason == EndReason::Interrupted).then(|| {
            (
                stopped().unwrap_or(signal_hook::consts::SIGINT),
                end.last_time_ns,
            )
        }),
    })
}

fn info(fmu: PathBuf) -> Result<()> {
    use std::io::Write as _;
    let (md, platforms, warnings) = harness::import::inspect_warnings(&fmu, &Limits::default())?;
    for warning in warnings {
        eprintln!("warning: {}: {warning}", fmu.display());
    }
    // A closed stdout ends the listing quietly, as for `out!`.
    let mut stdout = std::io::stdout().lock();
    let _ = fmi_import::info::write_description(&md, &platforms, &mut stdout)
        .and_then(|()| stdout.flush());
    // The process ends after this command: freeing a large model's hundreds of
    // thousands of strings one by one would cost a tenth of the parse, for nothing.
    std::mem::forget(md);
    Ok(())
}

fn linearize(fmu: PathBuf, at: Vec<String>, json: bool) -> Result<()> {
    let linearization =
        fmi_import::linearize::linearize(&fmu, &at, &harness::leftovers::open_options())?;
    if json {
        let text = serde_json::to_string_pretty(&linearization.to_json()).unwrap_or_default();
        outln!("{text}");
    } else {
        out!("{}", linearization.text());
    }
    Ok(())
}

fn bench(runs: usize, warmup: usize, json: bool) -> Result<()> {
    let options = an_choi::bench::BenchOptions {
        runs,
        warmup,
        ..Default::default()
    };
    let report = an_choi::bench::run(&options)?;
    if json {
        outln!("{}", report.to_json());
    } else {
        out!("{}", report.table());
    }
    Ok(())
}

/// `cosim help [COMMAND]`: what `cosim [COMMAND] --help` prints.
fn help(command: Option<&str>) -> Result<()> {
    use clap::CommandFactory as _;
    let mut cli = Cli::command();
    let text = match command {
        None => cli.render_long_help(),
        Some(name) => {
            let names: Vec<String> = cli
                .get_subcommands()
                .map(|c| c.get_name().to_string())
                .collect();
            let Some(sub) = cli.find_subcommand_mut(name) else {
                return Err(Error::Argument {
                    option: "help",
                    value: name.to_string(),
                    message: format!(
                        "no such command{}; the commands are {}",
                        harness::scenario::did_you_mean(name, names.iter().map(String::as_str)),
                        names.join(", ")
                    ),
                }
                .into());
            };
            let mut sub = sub.clone().bin_name(format!("cosim {name}"));
            sub.render_long_help()
        }
    };
    out!("{text}");
    Ok(())
}

fn main() -> ExitCode {
    // A bug must still end in one line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let payload = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let location = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "error: internal error{location}: {}",
            payload.replace('\n', " ")
        );
    }));

    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    let _ = e.print();
                    return ExitCode::SUCCESS;
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    use clap::CommandFactory as _;
                    let names: Vec<String> = Cli::command()
                        .get_subcommands()
                        .filter(|c| c.get_name() != "help")
                        .map(|c| format!("`cosim {}`", c.get_name()))
                        .collect();
                    eprintln!(
                        "error: a command is required: {} (see `cosim --help`)",
                        names.join(", ")
                    );
                    return ExitCode::from(2);
                }
                _ => {}
            }
            // clap's message spans several lines; keep what precedes "Usage:".
            let text = e.to_string();
            let cause: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:"))
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            eprintln!("{} (see `cosim --help`)", cause.join(" "));
            return ExitCode::from(2);
        }
    };
    // What killed runs left in the temporary directory, once their process is gone.
    harness::leftovers::remove_stale();
    let result = match cli.command {
        Command::Run(args) => run(*args).map(|o| o.stopped_by),
        Command::Linearize { fmu, at, json } => linearize(fmu, at, json).map(|()| None),
        Command::Info { fmu } => info(fmu).map(|()| None),
        Command::Design(args) => design_cmd::main(args).map(|()| None),
        Command::Sweep(args) => sweep_cmd::sweep(args).map(|()| None),
        Command::Merge(args) => sweep_cmd::merge(args).map(|()| None),
        Command::Bench { runs, warmup, json } => bench(runs, warmup, json).map(|()| None),
        Command::Help { command } => help(command.as_deref()).map(|()| None),
    };
    match result {
        Ok(None) => ExitCode::SUCCESS,
        Ok(Some((signal, last))) => {
            match last {
                Some(t) => eprintln!(
                    "interrupted by {}: stopped after t = {} s; the output is complete up to there",
                    signal_name(signal),
                    format_seconds(t)
                ),
                None => eprintln!(
                    "interrupted by {} while loading the FMUs; nothing was run or written, and what was unpacked is removed",
                    signal_name(signal)
                ),
            }
            ExitCode::from(128 + signal as u8)
        }
        Err(e) => {
            eprintln!("error: {}", e.to_string().replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
