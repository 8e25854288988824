//! Region of attraction: many closed-loop runs through the two FMUs, in parallel.
//!
//! Every run is the built-in scenario (or another with the same instance names,
//! `plant` and `controller`) in one [`Configuration`], under one [`Law`], released
//! from `(theta0, theta_dot0, z = 0, z_dot = 0)`, and judged by a [`Criterion`]:
//!
//! - **success**: `|theta| < pi/2` at every communication point, and over the last 2 s
//!   of the 10 s run `|theta| < 0.05` rad and `|z| < 0.2` m (at every communication
//!   point with `t >= 8 s`, `t = 8 s` included);
//! - anything else is a failure: the pendulum fell ([`Verdict::Fell`]), it did not
//!   settle ([`Verdict::NotSettled`]), or an FMU stopped the run early with
//!   `fmi2Discard` or `fmi2Error`, or an output became non-finite
//!   ([`Verdict::Stopped`]).
//!
//! The bounded criterion counts the small limit cycles that encoder quantization
//! causes as upright. It is applied by an observer, [`CriterionObserver`], which reads
//! `plant.theta` and `plant.z` (the true states, whatever the controller is connected
//! to). A run is stopped as soon as its verdict is certain (the first point that breaks
//! the criterion), unless [`Settings::early_stop`] is off; the verdict is the same
//! either way.
//!
//! # Modes
//!
//! - [`boundaries`], the 1-D mode: for each configuration and law, the largest `theta0`
//!   (with `theta_dot0 = 0`) such that every `theta0'` in `(0, theta0]` succeeds, as
//!   far as sampled: a scan over `(0, pi/2]` in steps of [`BoundarySettings::scan_step`]
//!   (0.01 rad by default; `pi/2` itself, which fails at `t = 0` by the criterion, closes
//!   the scan), then bisection of the first failing interval until it is no wider than
//!   [`BoundarySettings::resolution`] (0.001 rad). The bisections of all units run in
//!   parallel, one point per unit and round, so that the points tried do not depend on
//!   the number of threads or shards.
//! - [`grid`], the 2-D mode: a `theta0 x theta_dot0` grid ([`GridAxes`]), one
//!   [`GridMap`] per configuration and law, to CSV or to a picture.
//!
//! # Parallel runs
//!
//! An [`Engine`] owns a rayon thread pool. Each of its threads loads the FMUs (unzip,
//! parse, `dlopen`) once per configuration, when the engine is made, and keeps the
//! [`Simulation`] for all its runs: between runs the instances are reset with
//! `fmi2Reset` ([`Simulation::reset`], about 15 us with the new start values) and
//! initialized again. Rebuilding the simulation for each run instead
//! ([`Simulation::with_fmus`] on the loaded FMUs: the scenario checks and metadata,
//! about 50 us, then `fmi2Instantiate` and `fmi2FreeInstance`) was measured slower, by
//! some 5 % of a 10 s run at 20 ms when such a run took 0.7 to 0.8 ms; with the runs
//! now about 0.26 ms, the 50 us alone would be a fifth of one.
//!
//! # Shards
//!
//! A sweep can be split into `N` parts ([`Shard`]): part `I` (0-based) takes the work
//! units whose index is `I` modulo `N` (a grid point in the 2-D mode, a configuration
//! and law in the 1-D mode). Each part is a [`SweepFile`] carrying the full
//! [`SweepSpec`], so that [`merge`] can refuse parts that do not belong together, and
//! report missing or duplicate ones.
//!
//! ```no_run
//! use an_choi::sweep::{self, Engine, Law, Settings};
//!
//! # fn main() -> an_choi::Result<()> {
//! let settings = Settings::new(an_choi::scenario::builtin());
//! let engine = Engine::new(settings, sweep::configurations(), None)?;
//! let units = engine.units(&[Law::Linear, Law::Nonlinear]);
//! let found = sweep::boundaries(&engine, &units, &Default::default(), &())?;
//! for b in &found {
//!     println!("{} {}: {:.3} rad", b.configuration, b.law, b.boundary);
//! }
//! # Ok(()) }
//! ```

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use harness::import::Value;
use harness::master::{HARNESS_VERSION, Simulation};
use harness::observer::{EndReason, Observer, Point, RunSetup};
use harness::scenario::{Override, Scenario, did_you_mean};
use harness::time::{NANOS_PER_SECOND, to_seconds};

/// The plant's instance name: the criterion reads `plant.theta` and `plant.z`.
pub const PLANT: &str = "plant";

/// The controller's instance name.
pub const CONTROLLER: &str = "controller";

/// The format name written into every [`SweepFile`].
pub const FORMAT: &str = "cosim-sweep";

/// The version of the [`SweepFile`] layout.
pub const FORMAT_VERSION: u32 = 1;

/// The two control laws of the controller FMU (`controller.nonlinear`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// `u = kp . x`, eq (32).
    Linear,
    /// The paper's nonlinear law, eqs (16)-(25).
    Nonlinear,
}

impl Law {
    /// Both laws, linear first.
    pub const BOTH: [Law; 2] = [Law::Linear, Law::Nonlinear];

    /// `linear` or `nonlinear`.
    pub fn name(self) -> &'static str {
        match self {
            Law::Linear => "linear",
            Law::Nonlinear => "nonlinear",
        }
    }

    /// The value of `controller.nonlinear`.
    pub fn is_nonlinear(self) -> bool {
        self == Law::Nonlinear
    }

    /// Parses `linear`, `nonlinear` or `both`.
    pub fn parse_list(text: &str) -> Result<Vec<Law>> {
        match text.trim() {
            "linear" => Ok(vec![Law::Linear]),
            "nonlinear" => Ok(vec![Law::Nonlinear]),
            "both" => Ok(Law::BOTH.to_vec()),
            _ => Err(harness::Error::Argument {
                option: "--law",
                value: text.to_string(),
                message: "expected `linear`, `nonlinear` or `both`".to_string(),
            }
            .into()),
        }
    }
}

impl fmt::Display for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// A closed-loop configuration: changes to the base scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    /// The name used by `--config`.
    pub name: String,
    /// What it models.
    pub description: String,
    /// The communication step, s, if not the base scenario's.
    pub step: Option<f64>,
    /// Start values, as `INSTANCE.VARIABLE=VALUE`.
    pub set: Vec<String>,
    /// Whether the controller reads the encoder outputs `plant.theta_enc` and
    /// `plant.z_enc` instead of `plant.theta` and `plant.z`.
    pub encoders: bool,
}

impl Configuration {
    fn new(name: &str, description: &str, set: &[&str]) -> Configuration {
        Configuration {
            name: name.to_string(),
            description: description.to_string(),
            step: None,
            set: set.iter().map(|s| s.to_string()).collect(),
            encoders: false,
        }
    }

    /// The base scenario with this configuration's changes, the `extra` overrides (in
    /// that order: `extra` wins) and the criterion's stop time.
    pub fn scenario(
        &self,
        base: &Scenario,
        extra: &[String],
        criterion: &Criterion,
    ) -> Result<Scenario> {
        let mut scenario = base.clone();
        if let Some(step) = self.step {
            scenario.step = step;
        }
        scenario.stop_time = criterion.duration;
        for text in self.set.iter().chain(extra) {
            scenario.overrides.push(Override::parse(text)?);
        }
        if self.encoders {
            for (from, to) in [("theta", "theta"), ("z", "z")] {
                let source = format!("{PLANT}.{from}");
                let target = format!("{CONTROLLER}.{to}");
                let connection = scenario
                    .connections
                    .iter_mut()
                    .find(|c| c.from == source && c.to == target)
                    .ok_or_else(|| {
                        harness::Error::scenario(
                            format!("configuration {}", self.name),
                            format!("the scenario has no connection {source} -> {target}"),
                        )
                    })?;
                connection.from = format!("{source}_enc");
            }
        }
        Ok(scenario)
    }
}

/// The six configurations of the study, the rig (`rig`) second.
pub fn configurations() -> Vec<Configuration> {
    let mut near_continuous = Configuration::new(
        "near-continuous",
        "1 ms sampling and communication step",
        &["controller.sample_period=0.001"],
    );
    near_continuous.step = Some(0.001);
    let mut encoders = Configuration::new(
        "rig-encoders",
        "the rig, the controller reading the encoder outputs theta_enc and z_enc",
        &[],
    );
    encoders.encoders = true;
    vec![
        near_continuous,
        Configuration::new(
            "rig",
            "the rig: 20 ms sampling, backward-difference rates, true theta and z",
            &[],
        ),
        encoders,
        Configuration::new(
            "rig-gains-1.2",
            "the rig with all gains x1.2",
            &["controller.gain_scale=1.2"],
        ),
        Configuration::new(
            "rig-delay",
            "the rig with a one-sample output delay (eq 30)",
            &["controller.delay_samples=1"],
        ),
        Configuration::new(
            "rig-decoupled",
            "the rig with the decoupled cart of eq (6)",
            &["plant.coupled=false"],
        ),
    ]
}

/// The configurations named in `names` (each a name from [`configurations`], or
/// `all`), in the order of [`configurations`], without repeats; `rig` when `names` is
/// empty.
pub fn select_configurations(names: &[String]) -> Result<Vec<Configuration>> {
    let known = configurations();
    if names.is_empty() {
        return Ok(known.into_iter().filter(|c| c.name == "rig").collect());
    }
    let mut wanted = BTreeSet::new();
    for name in names {
        for name in name.split(',').map(str::trim) {
            if name == "all" {
                wanted.extend(known.iter().map(|c| c.name.clone()));
            } else if known.iter().any(|c| c.name == name) {
                wanted.insert(name.to_string());
            } else {
                let names: Vec<&str> = known.iter().map(|c| c.name.as_str()).collect();
                return Err(harness::Error::Argument {
                    option: "--config",
                    value: name.to_string(),
                    message: format!(
                        "unknown configuration{}; expected one of {}, or all",
                        did_you_mean(name, names.iter().copied()),
                        names.join(", ")
                    ),
                }
                .into());
            }
        }
    }
    Ok(known
        .into_iter()
        .filter(|c| wanted.contains(&c.name))
        .collect())
}

/// When a run succeeds; see the [module documentation](self).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Criterion {
    /// Length of every run, s.
    pub duration: f64,
    /// `|theta|` must stay below this at every point, rad.
    pub theta_limit: f64,
    /// Length of the final window, s.
    pub window: f64,
    /// `|theta|` must stay below this over the final window, rad.
    pub theta_tolerance: f64,
    /// `|z|` must stay below this over the final window, m.
    pub z_tolerance: f64,
}

impl Criterion {
    /// The criterion of issue 4: 10 s runs, `|theta| < pi/2` throughout, and over the
    /// last 2 s `|theta| < 0.05` rad and `|z| < 0.2` m.
    pub const ISSUE: Criterion = Criterion {
        duration: 10.0,
        theta_limit: FRAC_PI_2,
        window: 2.0,
        theta_tolerance: 0.05,
        z_tolerance: 0.2,
    };
}

impl Default for Criterion {
    fn default() -> Self {
        Criterion::ISSUE
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "|theta| < {} rad throughout and, over the last {} s of a {} s run, |theta| < {} rad and |z| < {} m",
            if self.theta_limit == FRAC_PI_2 {
                "pi/2".to_string()
            } else {
                self.theta_limit.to_string()
            },
            self.window,
            self.duration,
            self.theta_tolerance,
            self.z_tolerance
        )
    }
}

/// How a run was judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The criterion held to the stop time.
    Success,
    /// `|theta|` reached the limit.
    Fell,
    /// `|theta|` or `|z|` left its tolerance in the final window.
    NotSettled,
    /// An FMU stopped the run (`fmi2Discard`, `fmi2Error`, a non-finite output) before
    /// the criterion was decided.
    Stopped,
}

impl Verdict {
    /// `success`, `fell`, `not-settled` or `stopped`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Success => "success",
            Verdict::Fell => "fell",
            Verdict::NotSettled => "not-settled",
            Verdict::Stopped => "stopped",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The verdict.
    pub verdict: Verdict,
    /// When it was decided, s: the first point that broke the criterion, the point at
    /// which an FMU stopped the run, or the stop time for a success.
    pub time: f64,
    /// For [`Verdict::Stopped`], the error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

impl Outcome {
    /// Whether the run succeeded.
    pub fn success(&self) -> bool {
        self.verdict == Verdict::Success
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.verdict {
            Verdict::Success => write!(f, "success"),
            Verdict::Fell => write!(f, "fell at t = {} s", self.time),
            Verdict::NotSettled => write!(f, "not settled at t = {} s", self.time),
            Verdict::Stopped => write!(
                f,
                "stopped at t = {} s: {}",
                self.time,
                self.message.as_deref().unwrap_or("")
            ),
        }
    }
}

/// When a [`CriterionObserver`] ends a run through the master's stop hook.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EarlyStop {
    /// Never: the run goes on to its end.
    Never,
    /// As soon as the verdict is certain (the first point that breaks the criterion).
    Decided,
    /// As soon as the pendulum has fallen.
    Fell,
}

/// Applies a [`Criterion`] to a run: reads `plant.theta` and `plant.z` at every point.
///
/// After [`finish`](Observer::finish) (or at any time), [`outcome`](Self::outcome)
/// gives the result; [`decided`](Self::decided) says when a run may be stopped, and
/// the observer's stop hook stops it then as [`EarlyStop`] says.
#[derive(Debug, Clone)]
pub struct CriterionObserver {
    criterion: Criterion,
    early_stop: EarlyStop,
    theta: (usize, usize),
    z: (usize, usize),
    window_start_ns: i64,
    stop_ns: i64,
    last_ns: Option<i64>,
    failure: Option<(Verdict, i64)>,
    end: Option<harness::observer::RunEnd>,
}

impl CriterionObserver {
    /// An observer for `criterion` that never stops a run.
    pub fn new(criterion: Criterion) -> CriterionObserver {
        CriterionObserver::stopping(criterion, EarlyStop::Never)
    }

    /// An observer for `criterion` that stops a run as `early_stop` says.
    pub fn stopping(criterion: Criterion, early_stop: EarlyStop) -> CriterionObserver {
        CriterionObserver {
            criterion,
            early_stop,
            theta: (0, 0),
            z: (0, 0),
            window_start_ns: 0,
            stop_ns: 0,
            last_ns: None,
            failure: None,
            end: None,
        }
    }

    /// Whether the run has broken the criterion already (its verdict cannot change).
    pub fn decided(&self) -> bool {
        self.failure.is_some()
    }

    /// The verdict so far. `error` is the error that ended the run, if any. A run that
    /// did not reach the stop time without breaking the criterion is
    /// [`Verdict::Stopped`].
    pub fn outcome(&self, error: Option<&harness::Error>) -> Outcome {
        if let Some((verdict, time_ns)) = self.failure {
            return Outcome {
                verdict,
                time: to_seconds(time_ns),
                message: None,
            };
        }
        let time = to_seconds(self.last_ns.unwrap_or(0));
        if self.last_ns == Some(self.stop_ns) && error.is_none() {
            return Outcome {
                verdict: Verdict::Success,
                time,
                message: None,
            };
        }
        let message = match (error, &self.end) {
            (Some(e), _) => e.to_string(),
            (None, Some(end)) => match &end.reason {
                EndReason::Failed(m) => m.clone(),
                EndReason::EndedByFmu {
                    instance, message, ..
                } => format!(
                    "`{instance}` ended the run (fmi2Discard with fmi2Terminated): {message}"
                ),
                EndReason::Interrupted => "interrupted".to_string(),
                EndReason::StoppedByObserver | EndReason::Completed => {
                    "ended before the stop time".to_string()
                }
            },
            (None, None) => "not finished".to_string(),
        };
        Outcome {
            verdict: Verdict::Stopped,
            time,
            message: Some(message.replace('\n', " ")),
        }
    }

    fn find(setup: &RunSetup, variable: &str) -> harness::Result<(usize, usize)> {
        let missing = || harness::Error::Observer {
            observer: "criterion".to_string(),
            message: format!("the scenario has no recorded `{PLANT}.{variable}`"),
        };
        let i = setup
            .instances
            .iter()
            .position(|s| s.name == PLANT)
            .ok_or_else(missing)?;
        let slot = setup.instances[i].position(variable).ok_or_else(missing)?;
        Ok((i, slot))
    }
}

fn real(point: &Point<'_>, (i, slot): (usize, usize)) -> f64 {
    match point.values[i][slot] {
        Value::Real(v) => v,
        _ => f64::NAN,
    }
}

impl Observer for CriterionObserver {
    fn start(&mut self, setup: &RunSetup) -> harness::Result<()> {
        self.theta = Self::find(setup, "theta")?;
        self.z = Self::find(setup, "z")?;
        self.stop_ns = setup.grid.stop_ns;
        let window_ns = (self.criterion.window * NANOS_PER_SECOND as f64).round() as i64;
        self.window_start_ns = self.stop_ns.saturating_sub(window_ns);
        self.last_ns = None;
        self.failure = None;
        self.end = None;
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> harness::Result<()> {
        self.last_ns = Some(point.time_ns);
        if self.failure.is_some() {
            return Ok(());
        }
        // `below` is false for NaN: NaN breaks the criterion.
        let below = |value: f64, limit: f64| value.abs() < limit;
        let theta = real(point, self.theta);
        if !below(theta, self.criterion.theta_limit) {
            self.failure = Some((Verdict::Fell, point.time_ns));
        } else if point.time_ns >= self.window_start_ns {
            let z = real(point, self.z);
            if !(below(theta, self.criterion.theta_tolerance)
                && below(z, self.criterion.z_tolerance))
            {
                self.failure = Some((Verdict::NotSettled, point.time_ns));
            }
        }
        Ok(())
    }

    fn finish(&mut self, end: &harness::observer::RunEnd) -> harness::Result<()> {
        self.end = Some(end.clone());
        Ok(())
    }

    fn stop_requested(&self) -> bool {
        match (self.early_stop, self.failure) {
            (EarlyStop::Never, _) | (_, None) => false,
            (EarlyStop::Decided, Some(_)) => true,
            (EarlyStop::Fell, Some((verdict, _))) => verdict == Verdict::Fell,
        }
    }
}

/// What every run of a sweep shares.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The base scenario (instances `plant` and `controller`).
    pub base: Scenario,
    /// Overrides applied over every configuration's, `INSTANCE.VARIABLE=VALUE`.
    pub set: Vec<String>,
    /// The success criterion.
    pub criterion: Criterion,
    /// Stop a run as soon as it breaks the criterion (the verdict is the same).
    pub early_stop: bool,
}

impl Settings {
    /// The issue's criterion, early stopping, no extra overrides.
    pub fn new(base: Scenario) -> Settings {
        Settings {
            base,
            set: Vec::new(),
            criterion: Criterion::ISSUE,
            early_stop: true,
        }
    }
}

/// One run to do: a configuration (an index into [`Engine::configurations`]), a law
/// and the initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Index of the configuration.
    pub configuration: usize,
    /// The control law.
    pub law: Law,
    /// Initial angle, rad.
    pub theta0: f64,
    /// Initial angular rate, rad/s.
    pub theta_dot0: f64,
}

/// A configuration and a law: the unit of the 1-D mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// Index of the configuration.
    pub configuration: usize,
    /// The control law.
    pub law: Law,
}

/// The simulations of one worker thread, one per configuration, loaded on first use.
struct Runner {
    engine: u64,
    simulations: HashMap<usize, Simulation>,
    observer: CriterionObserver,
}

impl Runner {
    fn run(&mut self, engine: &Engine, job: &Job) -> Result<Outcome> {
        let simulation = match self.simulations.entry(job.configuration) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(Simulation::new(&engine.scenarios[job.configuration])?)
            }
        };
        run_one(simulation, &mut self.observer, job)
    }
}

/// Resets `simulation` to the job's start values and runs it under `observer`.
/// Errors before the first point (loading, initialization, a scenario the criterion
/// cannot read) are errors; errors after it are a [`Verdict::Stopped`] outcome.
fn run_one(
    simulation: &mut Simulation,
    observer: &mut CriterionObserver,
    job: &Job,
) -> Result<Outcome> {
    simulation.reset(&[
        ("plant.theta0", Value::Real(job.theta0)),
        ("plant.theta_dot0", Value::Real(job.theta_dot0)),
        (
            "controller.nonlinear",
            Value::Boolean(job.law.is_nonlinear()),
        ),
    ])?;
    simulation.start(&mut [&mut *observer])?;
    // Ending a run the criterion has decided cannot change the verdict, so the
    // stop hook may end it there.
    let result = simulation.run(&mut [&mut *observer]);
    Ok(observer.outcome(result.as_ref().err()))
}

thread_local! {
    static RUNNER: RefCell<Option<Runner>> = const { RefCell::new(None) };
}

static ENGINE_IDS: AtomicU64 = AtomicU64::new(0);

/// Runs jobs in parallel on a rayon thread pool of its own; see the
/// [module documentation](self).
pub struct Engine {
    id: u64,
    pool: rayon::ThreadPool,
    settings: Settings,
    configurations: Vec<Configuration>,
    scenarios: Vec<Scenario>,
    guids: BTreeMap<String, String>,
    runs: AtomicU64,
}

impl fmt::Debug for Engine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Engine")
            .field("threads", &self.threads())
            .field("configurations", &self.configurations.len())
            .finish_non_exhaustive()
    }
}

impl Engine {
    /// An engine for these configurations on `threads` threads (all cores when
    /// `None`). Every thread loads every configuration's FMUs here, in parallel, so
    /// that a bad scenario or a missing FMU is an error now and not in a run.
    pub fn new(
        settings: Settings,
        configurations: Vec<Configuration>,
        threads: Option<usize>,
    ) -> Result<Engine> {
        let threads = match threads {
            Some(0) => {
                return Err(harness::Error::Argument {
                    option: "--threads",
                    value: "0".to_string(),
                    message: "expected at least 1".to_string(),
                }
                .into());
            }
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let scenarios = configurations
            .iter()
            .map(|c| c.scenario(&settings.base, &settings.set, &settings.criterion))
            .collect::<Result<Vec<_>>>()?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("sweep-{i}"))
            .build()
            .map_err(|e| harness::Error::Observer {
                observer: "sweep".to_string(),
                message: format!("cannot start {threads} threads: {e}"),
            })?;
        let mut engine = Engine {
            id: ENGINE_IDS.fetch_add(1, Ordering::Relaxed),
            pool,
            settings,
            configurations,
            scenarios,
            guids: BTreeMap::new(),
            runs: AtomicU64::new(0),
        };
        // Load every configuration on every thread now, in parallel: a bad scenario or
        // a missing FMU is an error here, and the sweep's timing excludes loading.
        let loaded = engine.pool.broadcast(|_| engine.prepare_thread());
        for result in loaded {
            engine.guids = result?;
        }
        Ok(engine)
    }

    /// Loads every configuration into this thread's runner, checks that the criterion
    /// can read it, and returns the FMUs' GUIDs by instance.
    fn prepare_thread(&self) -> Result<BTreeMap<String, String>> {
        RUNNER.with(|cell| {
            let mut cell = cell.borrow_mut();
            let runner = cell.insert(self.new_runner());
            let mut guids = BTreeMap::new();
            for (index, scenario) in self.scenarios.iter().enumerate() {
                let simulation = Simulation::new(scenario)?;
                let mut observer = CriterionObserver::new(self.settings.criterion);
                observer.start(simulation.setup())?;
                for (key, value) in &simulation.setup().metadata {
                    if let Some(instance) = key.strip_prefix("guid.") {
                        guids.insert(instance.to_string(), value.clone());
                    }
                }
                runner.simulations.insert(index, simulation);
            }
            Ok(guids)
        })
    }

    fn new_runner(&self) -> Runner {
        Runner {
            engine: self.id,
            simulations: HashMap::new(),
            observer: CriterionObserver::stopping(
                self.settings.criterion,
                if self.settings.early_stop {
                    EarlyStop::Decided
                } else {
                    EarlyStop::Never
                },
            ),
        }
    }

    /// The number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The configurations, as given.
    pub fn configurations(&self) -> &[Configuration] {
        &self.configurations
    }

    /// The settings, as given.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The GUIDs of the FMUs, by instance name.
    pub fn guids(&self) -> &BTreeMap<String, String> {
        &self.guids
    }

    /// Runs done so far.
    pub fn runs(&self) -> u64 {
        self.runs.load(Ordering::Relaxed)
    }

    /// Every configuration with every one of `laws`, configuration-major.
    pub fn units(&self, laws: &[Law]) -> Vec<Unit> {
        (0..self.configurations.len())
            .flat_map(|configuration| laws.iter().map(move |&law| Unit { configuration, law }))
            .collect()
    }

    /// Runs every job, in parallel; the outcomes are in the order of `jobs`.
    /// `progress` is told of each finished run.
    pub fn run(&self, jobs: &[Job], progress: &dyn Progress) -> Result<Vec<Outcome>> {
        for job in jobs {
            if job.configuration >= self.configurations.len() {
                return Err(harness::Error::Observer {
                    observer: "sweep".to_string(),
                    message: format!(
                        "job for configuration {} of {}",
                        job.configuration,
                        self.configurations.len()
                    ),
                }
                .into());
            }
        }
        self.pool.install(|| {
            jobs.par_iter()
                .with_max_len(1)
                .map(|job| {
                    let outcome = RUNNER.with(|cell| {
                        let mut cell = cell.borrow_mut();
                        let runner = match &mut *cell {
                            Some(runner) if runner.engine == self.id => runner,
                            slot => slot.insert(self.new_runner()),
                        };
                        runner.run(self, job)
                    })?;
                    self.runs.fetch_add(1, Ordering::Relaxed);
                    progress.done(1);
                    Ok(outcome)
                })
                .collect()
        })
    }
}

impl Drop for Engine {
    fn drop(&mut self) {
        // Free the instances and remove the unpacked FMUs now, on the threads that own
        // them, rather than whenever the pool's threads exit.
        let id = self.id;
        self.pool.broadcast(|_| {
            RUNNER.with(|cell| {
                let mut cell = cell.borrow_mut();
                if cell.as_ref().is_some_and(|r| r.engine == id) {
                    *cell = None;
                }
            })
        });
    }
}

/// Progress reports from a sweep (the `cosim` binary draws a bar).
pub trait Progress: Sync {
    /// `runs` more runs are planned.
    fn planned(&self, runs: u64) {
        let _ = runs;
    }

    /// `runs` runs have finished.
    fn done(&self, runs: u64) {
        let _ = runs;
    }
}

/// No progress reports.
impl Progress for () {}

/// How the 1-D boundary is searched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundarySettings {
    /// Spacing of the scan, rad.
    pub scan_step: f64,
    /// Width of the final interval, rad.
    pub resolution: f64,
    /// Upper end of the scan, rad (it is tried too).
    pub theta_max: f64,
}

impl Default for BoundarySettings {
    fn default() -> Self {
        BoundarySettings {
            scan_step: 0.01,
            resolution: 0.001,
            theta_max: FRAC_PI_2,
        }
    }
}

impl BoundarySettings {
    /// Checks that the settings are usable: positive, finite, at most a million scan
    /// points.
    pub fn check(&self) -> Result<()> {
        let bad = |option: &'static str, value: f64, message: &str| -> Result<()> {
            Err(harness::Error::Argument {
                option,
                value: value.to_string(),
                message: message.to_string(),
            }
            .into())
        };
        if !(self.theta_max.is_finite() && self.theta_max > 0.0) {
            return bad(
                "--theta-max",
                self.theta_max,
                "expected a positive angle, rad",
            );
        }
        if !(self.scan_step.is_finite() && self.scan_step > 0.0) {
            return bad(
                "--scan-step",
                self.scan_step,
                "expected a positive step, rad",
            );
        }
        if self.theta_max / self.scan_step > 1e6 {
            return bad(
                "--scan-step",
                self.scan_step,
                "more than a million scan points",
            );
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return bad(
                "--resolution",
                self.resolution,
                "expected a positive width, rad",
            );
        }
        Ok(())
    }

    /// The scan points: `k * scan_step` below `theta_max`, then `theta_max`.
    pub fn scan_points(&self) -> Vec<f64> {
        let mut points: Vec<f64> = (1..)
            .map(|k| k as f64 * self.scan_step)
            .take_while(|&t| t < self.theta_max * (1.0 - 1e-12))
            .collect();
        points.push(self.theta_max);
        points
    }
}

/// The 1-D boundary of one configuration and law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    /// Index of the work unit (configuration-major, then law), for merging.
    pub unit: usize,
    /// The configuration's name.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// The largest tried `theta0` such that it and every smaller tried one succeed,
    /// rad (0 when none does).
    pub boundary: f64,
    /// The smallest failing `theta0`, rad; `first_failure - boundary` is at most the
    /// resolution.
    pub first_failure: f64,
    /// How the run from `first_failure` failed.
    pub failure: Outcome,
    /// Scan points above the first failure that succeed anyway (a region that is not
    /// an interval).
    pub successes_above: Vec<f64>,
    /// Runs made.
    pub runs: usize,
}

/// The interval search of one unit.
struct Search {
    lo: f64,
    hi: f64,
    failure: Outcome,
    runs: usize,
}

/// The 1-D mode: the boundary of every unit (see the [module documentation](self)),
/// in the order of `units`; [`Boundary::unit`] is the position in `units`.
pub fn boundaries(
    engine: &Engine,
    units: &[Unit],
    settings: &BoundarySettings,
    progress: &dyn Progress,
) -> Result<Vec<Boundary>> {
    let indices: Vec<usize> = (0..units.len()).collect();
    boundaries_of(engine, units, &indices, settings, progress)
}

fn boundaries_of(
    engine: &Engine,
    units: &[Unit],
    unit_indices: &[usize],
    settings: &BoundarySettings,
    progress: &dyn Progress,
) -> Result<Vec<Boundary>> {
    settings.check()?;
    let scan = settings.scan_points();
    let job = |unit: &Unit, theta0: f64| Job {
        configuration: unit.configuration,
        law: unit.law,
        theta0,
        theta_dot0: 0.0,
    };
    let jobs: Vec<Job> = units
        .iter()
        .flat_map(|u| scan.iter().map(move |&t| job(u, t)))
        .collect();
    progress.planned(jobs.len() as u64);
    let outcomes = engine.run(&jobs, progress)?;
    let mut searches = Vec::with_capacity(units.len());
    let mut above = Vec::with_capacity(units.len());
    for chunk in outcomes.chunks(scan.len()) {
        // The last scan point, theta_max, fails at t = 0 with the issue's criterion;
        // with another one, a unit without failure has its boundary at theta_max.
        let first = chunk.iter().position(|o| !o.success());
        let (lo, hi, failure) = match first {
            Some(k) => (
                if k == 0 { 0.0 } else { scan[k - 1] },
                scan[k],
                chunk[k].clone(),
            ),
            None => (
                settings.theta_max,
                settings.theta_max,
                chunk[chunk.len() - 1].clone(),
            ),
        };
        let successes: Vec<f64> = match first {
            Some(k) => (k + 1..scan.len())
                .filter(|&i| chunk[i].success())
                .map(|i| scan[i])
                .collect(),
            None => Vec::new(),
        };
        searches.push(Search {
            lo,
            hi,
            failure,
            runs: scan.len(),
        });
        above.push(successes);
    }

    // Bisection of each first failing interval.
    let open = |s: &Search| s.hi - s.lo > settings.resolution * (1.0 + 1e-9);
    loop {
        let unresolved: Vec<usize> = (0..searches.len())
            .filter(|&i| open(&searches[i]))
            .collect();
        if unresolved.is_empty() {
            break;
        }
        // One point per interval and round: the points tried depend on the spec only,
        // not on the number of threads or shards.
        let k = 1;
        let mut jobs = Vec::with_capacity(unresolved.len() * k);
        for &i in &unresolved {
            let s = &searches[i];
            for m in 1..=k {
                let t = s.lo + (s.hi - s.lo) * m as f64 / (k + 1) as f64;
                jobs.push(job(&units[i], t));
            }
        }
        progress.planned(jobs.len() as u64);
        let outcomes = engine.run(&jobs, progress)?;
        for (&i, (points, results)) in unresolved
            .iter()
            .zip(jobs.chunks(k).zip(outcomes.chunks(k)))
        {
            let s = &mut searches[i];
            s.runs += k;
            match results.iter().position(|o| !o.success()) {
                Some(m) => {
                    if m > 0 {
                        s.lo = points[m - 1].theta0;
                    }
                    s.hi = points[m].theta0;
                    s.failure = results[m].clone();
                }
                None => s.lo = points[k - 1].theta0,
            }
        }
    }

    Ok(units
        .iter()
        .zip(searches)
        .zip(above)
        .zip(unit_indices)
        .map(|(((unit, s), successes_above), &index)| Boundary {
            unit: index,
            configuration: engine.configurations[unit.configuration].name.clone(),
            law: unit.law,
            boundary: s.lo,
            first_failure: s.hi,
            failure: s.failure,
            successes_above,
            runs: s.runs,
        })
        .collect())
}

/// One axis of the 2-D grid: `count` values from `min` to `max`, both included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// First value.
    pub min: f64,
    /// Last value (equal to `min` when `count` is 1).
    pub max: f64,
    /// Number of values.
    pub count: usize,
}

impl Axis {
    /// Value `i`: `min + i (max - min) / (count - 1)`.
    pub fn value(&self, i: usize) -> f64 {
        if self.count <= 1 {
            self.min
        } else if i + 1 == self.count {
            self.max
        } else {
            self.min + (self.max - self.min) * i as f64 / (self.count - 1) as f64
        }
    }

    /// All values.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// Parses `MIN:MAX:COUNT` (`0:1.5:100`) for the named option.
    pub fn parse(option: &'static str, text: &str) -> Result<Axis> {
        let bad = |message: &str| harness::Error::Argument {
            option,
            value: text.to_string(),
            message: message.to_string(),
        };
        let parts: Vec<&str> = text.split(':').map(str::trim).collect();
        let [min, max, count] = parts[..] else {
            return Err(bad("expected MIN:MAX:COUNT, e.g. 0:1.5:100").into());
        };
        let number = |s: &str, what: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("{what} `{s}` is not a finite number")))
        };
        let min = number(min, "MIN")?;
        let max = number(max, "MAX")?;
        let count: usize = count
            .parse()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| bad(&format!("COUNT `{count}` is not a whole number >= 1")))?;
        if max < min {
            return Err(bad("MAX is below MIN").into());
        }
        if count == 1 && max != min {
            return Err(bad("COUNT 1 needs MIN = MAX").into());
        }
        Ok(Axis { min, max, count })
    }
}

/// The two axes of the 2-D mode. The default is `theta0` from 0 to 1.6 rad and
/// `theta_dot0` from -8 to 8 rad/s, 81 values each (steps of 0.02 rad and 0.2 rad/s);
/// the map is symmetric under `(theta0, theta_dot0) -> (-theta0, -theta_dot0)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridAxes {
    /// Initial angle, rad.
    pub theta0: Axis,
    /// Initial angular rate, rad/s.
    pub theta_dot0: Axis,
}

impl Default for GridAxes {
    fn default() -> Self {
        GridAxes {
            theta0: Axis {
                min: 0.0,
                max: 1.6,
                count: 81,
            },
            theta_dot0: Axis {
                min: -8.0,
                max: 8.0,
                count: 81,
            },
        }
    }
}

impl GridAxes {
    /// Points per configuration and law.
    pub fn points(&self) -> usize {
        self.theta0.count.saturating_mul(self.theta_dot0.count)
    }
}

/// One point of the 2-D grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Index of the run: `((unit * theta0.count) + i) * theta_dot0.count + j`.
    pub index: usize,
    /// The configuration's name.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// Index along `theta0`.
    pub i: usize,
    /// Index along `theta_dot0`.
    pub j: usize,
    /// Initial angle, rad.
    pub theta0: f64,
    /// Initial angular rate, rad/s.
    pub theta_dot0: f64,
    /// The result.
    pub outcome: Outcome,
}

/// The 2-D result of one configuration and law, ready to draw: `outcome(i, j)` is
/// the run from `(theta0[i], theta_dot0[j])`.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap {
    /// The configuration's name.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// The `theta0` values, rad (rows).
    pub theta0: Vec<f64>,
    /// The `theta_dot0` values, rad/s (columns).
    pub theta_dot0: Vec<f64>,
    /// Row-major: `outcomes[i * theta_dot0.len() + j]`.
    pub outcomes: Vec<Outcome>,
}

impl GridMap {
    /// The outcome of the run from `(theta0[i], theta_dot0[j])`.
    pub fn outcome(&self, i: usize, j: usize) -> &Outcome {
        &self.outcomes[i * self.theta_dot0.len() + j]
    }

    /// The fraction of successful runs.
    pub fn success_fraction(&self) -> f64 {
        let n = self.outcomes.iter().filter(|o| o.success()).count();
        n as f64 / self.outcomes.len().max(1) as f64
    }
}

/// The jobs of the 2-D mode for a shard (all of them for [`Shard::WHOLE`]), with their
/// run indices.
fn grid_jobs(units: &[Unit], axes: &GridAxes, shard: Shard) -> (Vec<usize>, Vec<Job>) {
    let per_unit = axes.points();
    let total = units.len() * per_unit;
    let indices: Vec<usize> = (shard.index..total).step_by(shard.count).collect();
    let jobs = indices
        .iter()
        .map(|&index| {
            let unit = units[index / per_unit];
            let rest = index % per_unit;
            Job {
                configuration: unit.configuration,
                law: unit.law,
                theta0: axes.theta0.value(rest / axes.theta_dot0.count),
                theta_dot0: axes.theta_dot0.value(rest % axes.theta_dot0.count),
            }
        })
        .collect();
    (indices, jobs)
}

/// The most grid points one process computes and holds: 2^22 (4 194 304, a 2048 x
/// 2048 grid), a few hundred bytes each. A larger grid is split with `--shard`.
pub const MAX_GRID_POINTS_PER_PROCESS: usize = 1 << 22;

/// Refuses a grid whose part `shard` would hold more than
/// [`MAX_GRID_POINTS_PER_PROCESS`] points (every configuration-law pair counted),
/// suggesting how many shards would do.
fn check_grid_size(units: usize, axes: &GridAxes, shard: Shard) -> Result<()> {
    let total =
        (axes.theta0.count as u128) * (axes.theta_dot0.count as u128) * (units.max(1) as u128);
    let held = total.div_ceil(shard.count.max(1) as u128);
    let limit = MAX_GRID_POINTS_PER_PROCESS as u128;
    if held <= limit {
        return Ok(());
    }
    let parts = total.div_ceil(limit);
    Err(harness::Error::Argument {
        option: "--grid",
        value: format!(
            "{} x {} x {units} configuration-law pair(s)",
            axes.theta0.count, axes.theta_dot0.count
        ),
        message: format!(
            "{total} grid points, {held} of them in this process, more than the limit of \
             {MAX_GRID_POINTS_PER_PROCESS} points per process; split the grid with --shard I/N \
             into at least {parts} parts (and join them with `cosim merge`)"
        ),
    }
    .into())
}

/// The 2-D mode: the grid points of `shard`, for every unit.
pub fn grid(
    engine: &Engine,
    units: &[Unit],
    axes: &GridAxes,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<Vec<Cell>> {
    shard.check()?;
    check_grid_size(units.len(), axes, shard)?;
    let (indices, jobs) = grid_jobs(units, axes, shard);
    progress.planned(jobs.len() as u64);
    let outcomes = engine.run(&jobs, progress)?;
    let per_unit = axes.points();
    Ok(indices
        .into_iter()
        .zip(jobs)
        .zip(outcomes)
        .map(|((index, job), outcome)| {
            let rest = index % per_unit;
            Cell {
                index,
                configuration: engine.configurations[job.configuration].name.clone(),
                law: job.law,
                i: rest / axes.theta_dot0.count,
                j: rest % axes.theta_dot0.count,
                theta0: job.theta0,
                theta_dot0: job.theta_dot0,
                outcome,
            }
        })
        .collect())
}

/// Part `index` of `count` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, from 0.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// The whole sweep, in one part.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`, `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = |message: &str| harness::Error::Argument {
            option: "--shard",
            value: text.to_string(),
            message: message.to_string(),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N, e.g. 0/4 (I counts from 0)"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{i}` is not a whole number")))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{n}` is not a whole number")))?;
        if count == 0 {
            return Err(bad("N must be at least 1 (`0/1` is the whole sweep)").into());
        }
        let shard = Shard { index, count };
        shard.check().map_err(|_| {
            bad(&format!(
                "expected 0 <= I < N (I counts from 0: the parts of {count} are 0/{count} to {}/{count})",
                count.saturating_sub(1)
            ))
        })?;
        Ok(shard)
    }

    fn check(&self) -> Result<()> {
        if self.count == 0 || self.index >= self.count {
            return Err(harness::Error::Argument {
                option: "--shard",
                value: format!("{}/{}", self.index, self.count),
                message: "expected 0 <= I < N".to_string(),
            }
            .into());
        }
        Ok(())
    }

    /// Whether work unit `index` belongs to this part.
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a sweep computes: equal specs give equal results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "lowercase")]
pub enum Mode {
    /// The 1-D boundary along `theta0`.
    Boundary(BoundarySettings),
    /// The 2-D grid.
    Grid(GridAxes),
}

/// Everything that determines a sweep's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The mode and its settings.
    pub mode: Mode,
    /// The configurations.
    pub configurations: Vec<Configuration>,
    /// The laws.
    pub laws: Vec<Law>,
    /// The criterion.
    pub criterion: Criterion,
    /// Extra overrides over every configuration.
    pub set: Vec<String>,
    /// The resolved base scenario, as TOML (start values of the built-in one, paths).
    pub base_scenario: String,
    /// The FMUs' GUIDs, by instance.
    pub guids: BTreeMap<String, String>,
    /// The harness version.
    pub harness_version: String,
}

impl SweepSpec {
    /// The spec of a sweep by `engine` over `laws`.
    pub fn new(engine: &Engine, mode: Mode, laws: &[Law]) -> SweepSpec {
        let mut base = engine.settings.base.clone();
        base.base_dir = Default::default();
        SweepSpec {
            mode,
            configurations: engine.configurations.clone(),
            laws: laws.to_vec(),
            criterion: engine.settings.criterion,
            set: engine.settings.set.clone(),
            base_scenario: base.to_toml(),
            guids: engine.guids.clone(),
            harness_version: HARNESS_VERSION.to_string(),
        }
    }

    /// Work units: boundary searches (configuration x law) or grid points.
    pub fn units(&self) -> usize {
        let pairs = self.configurations.len() * self.laws.len();
        match &self.mode {
            Mode::Boundary(_) => pairs,
            Mode::Grid(axes) => pairs * axes.points(),
        }
    }
}

/// The results of a sweep or of one shard of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Results {
    /// 1-D mode.
    Boundaries(Vec<Boundary>),
    /// 2-D mode.
    Grid(Vec<Cell>),
}

/// A sweep's output file (JSON): the spec, which part, and the results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`FORMAT_VERSION`].
    pub version: u32,
    /// What was computed.
    pub spec: SweepSpec,
    /// Which part this is ([`Shard::WHOLE`] for a whole sweep or a merge).
    pub shard: Shard,
    /// The part's results, in unit order.
    pub results: Results,
}

impl SweepFile {
    /// Runs `spec`'s sweep, or the part of it that `shard` names, on `engine`.
    /// `engine` must have the spec's configurations, settings and FMUs.
    pub fn compute(
        engine: &Engine,
        spec: SweepSpec,
        shard: Shard,
        progress: &dyn Progress,
    ) -> Result<SweepFile> {
        shard.check()?;
        let all = engine.units(&spec.laws);
        let results = match &spec.mode {
            Mode::Boundary(settings) => {
                let (indices, units): (Vec<usize>, Vec<Unit>) = all
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| shard.contains(*i))
                    .map(|(i, u)| (i, *u))
                    .unzip();
                Results::Boundaries(boundaries_of(engine, &units, &indices, settings, progress)?)
            }
            Mode::Grid(axes) => Results::Grid(grid(engine, &all, axes, shard, progress)?),
        };
        Ok(SweepFile {
            format: FORMAT.to_string(),
            version: FORMAT_VERSION,
            spec,
            shard,
            results,
        })
    }

    /// The file as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Reads a sweep file; errors name the file.
    pub fn read(path: &Path) -> Result<SweepFile> {
        let text = harness::import::read_input_text(path, "a sweep file (JSON)")?;
        let file: SweepFile = serde_json::from_str(&text).map_err(|e| Error::Sweep {
            path: path.to_owned(),
            message: format!("not a sweep file ({e})"),
        })?;
        if file.format != FORMAT || file.version != FORMAT_VERSION {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "format {} version {}, expected {FORMAT} version {FORMAT_VERSION}",
                    file.format, file.version
                ),
            });
        }
        Ok(file)
    }

    /// Writes the file: CSV when `path` ends in `.csv`, JSON otherwise; the directory
    /// is created.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = if is_csv(path) {
            self.to_csv()
        } else {
            self.to_json() + "\n"
        };
        harness::output::OutputFile::write_whole(path, text.as_bytes()).map_err(Into::into)
    }

    /// The results as CSV, one row per boundary or grid point.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        match &self.results {
            Results::Boundaries(found) => {
                out.push_str(
                    "configuration,law,boundary_rad,first_failure_rad,failure,failure_time_s,successes_above,runs\n",
                );
                for b in found {
                    out.push_str(&format!(
                        "{},{},{},{},{},{},{},{}\n",
                        b.configuration,
                        b.law,
                        b.boundary,
                        b.first_failure,
                        b.failure.verdict,
                        b.failure.time,
                        b.successes_above.len(),
                        b.runs
                    ));
                }
            }
            Results::Grid(cells) => {
                out.push_str(
                    "configuration,law,i,j,theta0_rad,theta_dot0_rad_s,success,verdict,time_s\n",
                );
                for c in cells {
                    out.push_str(&format!(
                        "{},{},{},{},{},{},{},{},{}\n",
                        c.configuration,
                        c.law,
                        c.i,
                        c.j,
                        c.theta0,
                        c.theta_dot0,
                        u8::from(c.outcome.success()),
                        c.outcome.verdict,
                        c.outcome.time
                    ));
                }
            }
        }
        out
    }

    /// The grid results as one [`GridMap`] per configuration and law (empty in the
    /// 1-D mode, and for a shard, whose grid has holes).
    pub fn maps(&self) -> Vec<GridMap> {
        let (Mode::Grid(axes), Results::Grid(cells)) = (&self.spec.mode, &self.results) else {
            return Vec::new();
        };
        if self.shard != Shard::WHOLE || cells.len() != self.spec.units() {
            return Vec::new();
        }
        cells
            .chunks(axes.points().max(1))
            .map(|chunk| GridMap {
                configuration: chunk[0].configuration.clone(),
                law: chunk[0].law,
                theta0: axes.theta0.values(),
                theta_dot0: axes.theta_dot0.values(),
                outcomes: chunk.iter().map(|c| c.outcome.clone()).collect(),
            })
            .collect()
    }
}

/// Whether `path` names a CSV file.
pub fn is_csv(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Joins the parts of a sharded sweep into the whole. Every part must have the same
/// spec and the same number of parts, and every part from 0 to N-1 must be there
/// once, with exactly the units it should have.
pub fn merge(parts: &[(impl AsRef<Path>, SweepFile)]) -> Result<SweepFile> {
    let Some((first_path, first)) = parts.first() else {
        return Err(harness::Error::Argument {
            option: "merge",
            value: String::new(),
            message: "no parts given".to_string(),
        }
        .into());
    };
    let first_path = first_path.as_ref();
    let count = first.shard.count;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, part) in parts {
        let path = path.as_ref();
        let mismatch = |what: &str| Error::Sweep {
            path: path.to_owned(),
            message: format!("{what} differs from that of {}", first_path.display()),
        };
        if part.spec != first.spec {
            let what = spec_difference(&part.spec, &first.spec);
            return Err(mismatch(&format!("its sweep ({what})")));
        }
        if part.shard.count != count {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "it is part {} of {} parts, but {} is part {} of {count}",
                    part.shard.index,
                    part.shard.count,
                    first_path.display(),
                    first.shard.index
                ),
            });
        }
        if let Some(other) = seen.insert(part.shard.index, path) {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "part {} is given twice (also {})",
                    part.shard,
                    other.display()
                ),
            });
        }
        let units: Vec<usize> = match &part.results {
            Results::Boundaries(b) => b.iter().map(|b| b.unit).collect(),
            Results::Grid(c) => c.iter().map(|c| c.index).collect(),
        };
        let expected: Vec<usize> = (part.shard.index..part.spec.units())
            .step_by(count.max(1))
            .collect();
        let kind_matches = matches!(
            (&part.spec.mode, &part.results),
            (Mode::Boundary(_), Results::Boundaries(_)) | (Mode::Grid(_), Results::Grid(_))
        );
        if units != expected || !kind_matches {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "part {} should have {} results (units {}, {}, ...), it has {}",
                    part.shard,
                    expected.len(),
                    part.shard.index,
                    part.shard.index + count,
                    units.len()
                ),
            });
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Sweep {
            path: first_path.to_owned(),
            message: format!(
                "its sweep has {count} parts; missing part(s) {}",
                missing.join(", ")
            ),
        });
    }
    let results = match &first.results {
        Results::Boundaries(_) => {
            let mut all: Vec<Boundary> = parts
                .iter()
                .flat_map(|(_, p)| match &p.results {
                    Results::Boundaries(b) => b.clone(),
                    Results::Grid(_) => Vec::new(),
                })
                .collect();
            all.sort_by_key(|b| b.unit);
            Results::Boundaries(all)
        }
        Results::Grid(_) => {
            let mut all: Vec<Cell> = parts
                .iter()
                .flat_map(|(_, p)| match &p.results {
                    Results::Grid(c) => c.clone(),
                    Results::Boundaries(_) => Vec::new(),
                })
                .collect();
            all.sort_by_key(|c| c.index);
            Results::Grid(all)
        }
    };
    Ok(SweepFile {
        format: FORMAT.to_string(),
        version: FORMAT_VERSION,
        spec: first.spec.clone(),
        shard: Shard::WHOLE,
        results,
    })
}

/// Which field of two specs differs, for messages.
fn spec_difference(a: &SweepSpec, b: &SweepSpec) -> &'static str {
    if a.mode != b.mode {
        "mode or its settings"
    } else if a.configurations != b.configurations {
        "configurations"
    } else if a.laws != b.laws {
        "laws"
    } else if a.criterion != b.criterion {
        "criterion"
    } else if a.set != b.set {
        "--set overrides"
    } else if a.base_scenario != b.base_scenario {
        "base scenario"
    } else if a.guids != b.guids {
        "FMU GUIDs"
    } else {
        "harness version"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        assert_eq!(Shard::parse("0/4").unwrap(), Shard { index: 0, count: 4 });
        assert_eq!(
            Shard::parse(" 3 / 4 ").unwrap(),
            Shard { index: 3, count: 4 }
        );
        for bad in ["4/4", "1/0", "x/2", "1", "1/2/3", "-1/2", ""] {
            let err = Shard::parse(bad).unwrap_err().to_string();
            assert!(err.starts_with("--shard"), "{bad}: {err}");
            assert!(!err.contains('\n'), "{err}");
        }
        let parts: Vec<Shard> = (0..3).map(|index| Shard { index, count: 3 }).collect();
        for unit in 0..10 {
            assert_eq!(parts.iter().filter(|s| s.contains(unit)).count(), 1);
        }
    }

    #[test]
    fn axes_parse_and_include_both_ends() {
        let a = Axis::parse("--theta0", "0:1.5:4").unwrap();
        assert_eq!(a.values(), vec![0.0, 0.5, 1.0, 1.5]);
        assert_eq!(
            Axis::parse("--theta0", "1:1:1").unwrap().values(),
            vec![1.0]
        );
        for bad in [
            "0:1", "0:1:0", "1:0:3", "a:1:3", "0:1:1", "0:inf:3", "0:1:2.5",
        ] {
            let err = Axis::parse("--theta0", bad).unwrap_err().to_string();
            assert!(err.starts_with("--theta0"), "{err}");
        }
    }

    #[test]
    fn scan_points_end_at_theta_max() {
        let s = BoundarySettings::default();
        let points = s.scan_points();
        assert_eq!(points.len(), 158);
        assert_eq!(points[0], 0.01);
        assert!((points[156] - 1.57).abs() < 1e-12);
        assert_eq!(points[157], FRAC_PI_2);
    }

    #[test]
    fn configurations_are_selected_by_name() {
        let names: Vec<String> = select_configurations(&[])
            .unwrap()
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(names, ["rig"]);
        assert_eq!(select_configurations(&["all".into()]).unwrap().len(), 6);
        let two = select_configurations(&["rig-delay".into(), "rig,rig".into()]).unwrap();
        assert_eq!(two.len(), 2);
        assert_eq!(two[0].name, "rig");
        let err = select_configurations(&["rig-delya".into()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("did you mean `rig-delay`"), "{err}");
    }

    const PLANT_XML: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="P" guid="p">
  <CoSimulation modelIdentifier="P"/>
  <ModelVariables>
    <ScalarVariable name="theta" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    /// Feeds `(theta, z)` at 1 s steps from t = 0 (a 10 s run has 11 points) to a
    /// fresh observer and returns its outcome.
    fn judge(points: &[(f64, f64)]) -> Outcome {
        let model =
            harness::import::ModelDescription::parse(Path::new("p.fmu"), PLANT_XML).unwrap();
        let grid = harness::scenario::TimeGrid::regular(0, NANOS_PER_SECOND as i64, 10);
        let setup = RunSetup::for_instance(PLANT, model, grid);
        let mut observer = CriterionObserver::new(Criterion::ISSUE);
        observer.start(&setup).unwrap();
        for (k, &(theta, z)) in points.iter().enumerate() {
            let values = vec![vec![Value::Real(theta), Value::Real(z)]];
            let point = Point {
                index: k as u64,
                time_ns: k as i64 * NANOS_PER_SECOND as i64,
                values: &values,
            };
            observer.record(&point).unwrap();
        }
        observer.outcome(None)
    }

    #[test]
    fn criterion_verdicts() {
        let settled = [(0.0, 0.0); 11];
        assert_eq!(judge(&settled).verdict, Verdict::Success);
        assert_eq!(judge(&settled).time, 10.0);
        // Large excursions before the window are fine, as long as |theta| < pi/2.
        let mut run = settled;
        run[1] = (1.5, 5.0);
        run[7] = (-0.5, -0.19);
        assert_eq!(judge(&run).verdict, Verdict::Success);
        // Fell: |theta| reaches pi/2, whenever.
        run[3] = (-FRAC_PI_2, 0.0);
        let outcome = judge(&run);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::Fell, 3.0));
        // The window starts at t = 8 s, included.
        let mut run = settled;
        run[8] = (0.0, 0.2);
        let outcome = judge(&run);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::NotSettled, 8.0));
        run[8] = (0.0, 0.0);
        run[10] = (-0.05, 0.0);
        let outcome = judge(&run);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::NotSettled, 10.0));
        // NaN breaks the criterion.
        let mut run = settled;
        run[2] = (f64::NAN, 0.0);
        assert_eq!(judge(&run).verdict, Verdict::Fell);
        // A run that ends before the stop time did not succeed.
        let outcome = judge(&settled[..10]);
        assert_eq!((outcome.verdict, outcome.time), (Verdict::Stopped, 9.0));
    }

    #[test]
    fn criterion_text_states_the_numbers() {
        assert_eq!(
            Criterion::ISSUE.to_string(),
            "|theta| < pi/2 rad throughout and, over the last 2 s of a 10 s run, |theta| < 0.05 rad and |z| < 0.2 m"
        );
    }
}
