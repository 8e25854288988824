//! The command lines of `cosim sweep` and `cosim merge` (the work is in
//! [`an_choi::sweep`]).
//!
//! ```text
//! cosim sweep [SCENARIO.toml] [--config NAME|all]... [--law linear|nonlinear|both]
//!             [--scan-step RAD] [--resolution RAD]
//!             [--grid [--theta0 MIN:MAX:N] [--theta-dot0 MIN:MAX:N]]
//!             [--plant-interface co-simulation|model-exchange [--solver euler|cvode]
//!             [--rtol R]] [--set INSTANCE.VAR=VALUE]... [--threads N] [--full-runs]
//!             [--shard I/N] [--out FILE.csv|FILE.json]
//! cosim merge PART.json... --out FILE.csv|FILE.json
//! ```

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use an_choi::Result;
use an_choi::scenario::builtin;
use an_choi::sweep::{
    self, Axis, BoundarySettings, Engine, GridAxes, Law, Mode, Progress, Results, Settings, Shard,
    SweepFile, SweepSpec,
};
use harness::Scenario;

/// Options of `cosim sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// Base scenario (TOML; the built-in default when not given). It must have the
    /// instances `plant` and `controller` connected as in the built-in one.
    pub scenario: Option<PathBuf>,
    /// A configuration: near-continuous, rig (the default), rig-encoders,
    /// rig-gains-1.2, rig-delay, rig-decoupled, or all. Repeatable.
    #[arg(long = "config", value_name = "NAME")]
    pub config: Vec<String>,
    /// The control law(s).
    #[arg(long, value_name = "LAW", default_value = "both")]
    pub law: String,
    /// 1-D mode: spacing of the scan over (0, pi/2], rad.
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 0.01,
        conflicts_with = "grid"
    )]
    pub scan_step: f64,
    /// 1-D mode: width of the final bisection interval, rad.
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 0.001,
        conflicts_with = "grid"
    )]
    pub resolution: f64,
    /// 2-D mode: a theta0 x theta_dot0 grid instead of the 1-D boundary.
    #[arg(long)]
    pub grid: bool,
    /// 2-D mode: the theta0 axis, rad (both ends included).
    #[arg(
        long,
        value_name = "MIN:MAX:N",
        requires = "grid",
        allow_hyphen_values = true
    )]
    pub theta0: Option<String>,
    /// 2-D mode: the theta_dot0 axis, rad/s (both ends included).
    #[arg(
        long,
        value_name = "MIN:MAX:N",
        requires = "grid",
        allow_hyphen_values = true
    )]
    pub theta_dot0: Option<String>,
    /// Run the study's plant through this interface: `model-exchange` integrates it with
    /// the master's solver (--solver, --rtol) instead of its own integrator.
    #[arg(long, value_name = "NAME", value_parser = ["co-simulation", "model-exchange"])]
    pub plant_interface: Option<String>,
    /// The plant's Model Exchange solver: `euler` or `cvode` [default: cvode].
    #[arg(long, value_name = "NAME", value_parser = ["euler", "cvode"], requires = "plant_interface")]
    pub solver: Option<String>,
    /// CVODE's relative tolerance for the plant [default: 1e-5].
    #[arg(
        long,
        value_name = "R",
        requires = "plant_interface",
        allow_hyphen_values = true
    )]
    pub rtol: Option<f64>,
    /// Override a start value in every configuration (after the configuration's
    /// own), e.g. `--set plant.l=0.25`. Repeatable.
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run every run to the stop time, also once it has failed (the verdicts are the
    /// same; for timing).
    #[arg(long)]
    pub full_runs: bool,
    /// Compute only part I of N (I from 0): grid points, or configuration-law pairs in
    /// the 1-D mode, whose index is I modulo N. Join the parts with `cosim merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// When stderr is not a terminal (a batch job's log), report progress in a line
    /// every this many seconds.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub progress_interval: f64,
    /// Where to write the results: CSV if it ends in .csv, else JSON (with the
    /// metadata `cosim merge` needs; shards must be JSON). Default: none in the 1-D
    /// mode, out/sweep-grid.csv in the 2-D mode, out/sweep-part-I-of-N.json for a shard.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `--plant-interface`, `--solver` and `--rtol` into the plant's entry of the base
/// scenario (the scenario check refuses bad values before anything runs).
fn plant_interface(args: &SweepArgs, base: &mut Scenario) -> Result<()> {
    use harness::scenario::{InterfaceChoice, SolverKind};
    let Some(interface) = &args.plant_interface else {
        return Ok(());
    };
    let plant =
        base.fmus
            .get_mut(an_choi::sweep::PLANT)
            .ok_or_else(|| harness::Error::Argument {
                option: "--plant-interface",
                value: interface.clone(),
                message: format!("the scenario has no instance `{}`", an_choi::sweep::PLANT),
            })?;
    plant.interface = Some(match interface.as_str() {
        "model-exchange" => InterfaceChoice::ModelExchange,
        _ => InterfaceChoice::CoSimulation,
    });
    if let Some(solver) = &args.solver {
        plant.solver = Some(match solver.as_str() {
            "euler" => SolverKind::Euler,
            _ => SolverKind::Cvode,
        });
    }
    if args.rtol.is_some() {
        plant.rtol = args.rtol;
    }
    Ok(())
}

/// Options of `cosim merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// The parts (JSON files of `cosim sweep --shard`).
    #[arg(required = true, value_name = "PART.json")]
    pub parts: Vec<PathBuf>,
    /// Where to write the whole: CSV if it ends in .csv, else JSON.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The sweep's progress as a bar on stderr.
struct Bar(indicatif::ProgressBar);

impl Progress for Bar {
    fn planned(&self, runs: u64) {
        self.0.inc_length(runs);
    }

    fn done(&self, runs: u64) {
        self.0.inc(runs);
    }
}

/// The sweep's progress as a line on stderr every `every` seconds, for a stderr that
/// is a file or a pipe (a batch job's log), where a bar would not draw.
struct Lines {
    started: Instant,
    every: f64,
    state: std::sync::Mutex<LineState>,
}

#[derive(Default)]
struct LineState {
    planned: u64,
    done: u64,
    /// When the last line was printed (seconds after the start).
    last: f64,
}

impl Progress for Lines {
    fn planned(&self, runs: u64) {
        if let Ok(mut state) = self.state.lock() {
            state.planned += runs;
        }
    }

    fn done(&self, runs: u64) {
        let Ok(mut state) = self.state.lock() else {
            return;
        };
        state.done += runs;
        let elapsed = self.started.elapsed().as_secs_f64();
        if elapsed - state.last < self.every {
            return;
        }
        state.last = elapsed;
        let fraction = state.done as f64 / state.planned.max(1) as f64;
        let left = if fraction > 0.0 {
            format!(
                ", about {:.0} s left",
                elapsed * (1.0 - fraction) / fraction
            )
        } else {
            String::new()
        };
        eprintln!(
            "sweep: {}/{} runs ({:.1} %) after {elapsed:.0} s{left}",
            state.done,
            state.planned,
            100.0 * fraction
        );
    }
}

/// How the sweep reports its progress: a bar when stderr is a terminal, else a line
/// every so many seconds.
enum Reporter {
    Bar(Bar),
    Lines(Lines),
}

impl Reporter {
    fn new(every: f64) -> Reporter {
        if !std::io::stderr().is_terminal() {
            return Reporter::Lines(Lines {
                started: Instant::now(),
                every,
                state: Default::default(),
            });
        }
        let bar = indicatif::ProgressBar::new(0);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {per_sec}, {eta} left",
        ) {
            bar.set_style(style);
        }
        Reporter::Bar(Bar(bar))
    }

    fn progress(&self) -> &dyn Progress {
        match self {
            Reporter::Bar(bar) => bar,
            Reporter::Lines(lines) => lines,
        }
    }

    fn finish(&self) {
        if let Reporter::Bar(bar) = self {
            bar.0.finish_and_clear();
        }
    }
}

/// `cosim sweep`.
pub fn sweep(args: SweepArgs) -> Result<()> {
    let mut base = match &args.scenario {
        Some(path) => Scenario::from_file(path)?,
        None => builtin(),
    };
    plant_interface(&args, &mut base)?;
    if !(args.progress_interval.is_finite() && args.progress_interval > 0.0) {
        return Err(harness::Error::Argument {
            option: "--progress-interval",
            value: args.progress_interval.to_string(),
            message: "expected a number of seconds greater than 0".to_string(),
        }
        .into());
    }
    let configurations = sweep::select_configurations(&args.config)?;
    let laws = Law::parse_list(&args.law)?;
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::WHOLE);
    let mode = if args.grid {
        let defaults = GridAxes::default();
        Mode::Grid(GridAxes {
            theta0: match &args.theta0 {
                Some(text) => Axis::parse("--theta0", text)?,
                None => defaults.theta0,
            },
            theta_dot0: match &args.theta_dot0 {
                Some(text) => Axis::parse("--theta-dot0", text)?,
                None => defaults.theta_dot0,
            },
        })
    } else {
        let settings = BoundarySettings {
            scan_step: args.scan_step,
            resolution: args.resolution,
            ..Default::default()
        };
        settings.check()?;
        Mode::Boundary(settings)
    };
    let out = match (&args.out, shard == Shard::WHOLE, &mode) {
        (Some(path), _, _) => Some(path.clone()),
        (None, false, _) => Some(PathBuf::from(format!(
            "out/sweep-part-{}-of-{}.json",
            shard.index, shard.count
        ))),
        (None, true, Mode::Grid(_)) => Some(PathBuf::from("out/sweep-grid.csv")),
        (None, true, Mode::Boundary(_)) => None,
    };
    if let Some(path) = &out
        && shard != Shard::WHOLE
        && sweep::is_csv(path)
    {
        return Err(harness::Error::Argument {
            option: "--out",
            value: path.display().to_string(),
            message: "a shard is written as JSON, for `cosim merge`".to_string(),
        }
        .into());
    }

    if let Some(path) = &out {
        let inputs = crate::scenario_inputs(&base, args.scenario.as_deref());
        crate::check_outputs(&[("--out", path)], &inputs)?;
    }
    let mut settings = Settings::new(base);
    settings.set = args.set.clone();
    settings.early_stop = !args.full_runs;
    let criterion = settings.criterion;
    let loading = Instant::now();
    let engine = Engine::new(settings, configurations, args.threads)?;
    let spec = SweepSpec::new(&engine, mode, &laws);
    let reporter = Reporter::new(args.progress_interval);
    let started = Instant::now();
    let file = SweepFile::compute(&engine, spec, shard, reporter.progress())?;
    let elapsed = started.elapsed().as_secs_f64();
    reporter.finish();

    outln!("criterion: {criterion}");
    if shard != Shard::WHOLE {
        outln!("shard {shard}");
    }
    match &file.results {
        Results::Boundaries(found) => {
            if let Mode::Boundary(s) = &file.spec.mode {
                outln!(
                    "boundary along theta0 (theta_dot0 = 0): scan step {} rad over (0, pi/2], bisected to {} rad",
                    s.scan_step,
                    s.resolution
                );
            }
            outln!(
                "{:<16} {:<9} {:>14} {:>14}  first failure",
                "configuration",
                "law",
                "boundary [rad]",
                "fails at [rad]"
            );
            for b in found {
                let mut note = b.failure.to_string();
                if !b.successes_above.is_empty() {
                    note.push_str(&format!(
                        "; {} scan point(s) above it succeed (from {} rad)",
                        b.successes_above.len(),
                        b.successes_above[0]
                    ));
                }
                outln!(
                    "{:<16} {:<9} {:>14.4} {:>14.4}  {note}",
                    b.configuration,
                    b.law,
                    b.boundary,
                    b.first_failure
                );
            }
        }
        Results::Grid(cells) => {
            for map in file.maps() {
                outln!(
                    "{:<16} {:<9} {:5.1} % of {} grid points succeed",
                    map.configuration,
                    map.law,
                    100.0 * map.success_fraction(),
                    map.outcomes.len()
                );
            }
            if file.maps().is_empty() {
                let ok = cells.iter().filter(|c| c.outcome.success()).count();
                outln!("{ok} of {} grid points succeed", cells.len());
            }
        }
    }
    if let Some(path) = &out {
        file.write(path)?;
        outln!("wrote {}", path.display());
    }
    let runs = engine.runs();
    outln!(
        "{runs} runs in {elapsed:.2} s on {} thread(s): {:.0} runs/s (loading the FMUs: {:.2} s more)",
        engine.threads(),
        runs as f64 / elapsed.max(1e-9),
        started.duration_since(loading).as_secs_f64()
    );
    Ok(())
}

/// `cosim merge`.
pub fn merge(args: MergeArgs) -> Result<()> {
    let inputs: Vec<(String, PathBuf)> = args
        .parts
        .iter()
        .map(|p| ("the part".to_string(), p.clone()))
        .collect();
    crate::check_outputs(&[("--out", &args.out)], &inputs)?;
    let parts = args
        .parts
        .iter()
        .map(|path| SweepFile::read(path).map(|file| (path.clone(), file)))
        .collect::<Result<Vec<_>>>()?;
    let whole = sweep::merge(&parts)?;
    whole.write(&args.out)?;
    outln!("merged {} part(s) into {}", parts.len(), args.out.display());
    Ok(())
}
