//! Closed-loop runs in parallel: the [`Engine`], its thread pool, and the
//! simulations each of its threads keeps from run to run.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use super::configuration::{Configuration, Law};
use super::criterion::{Criterion, CriterionObserver, EarlyStop, Outcome};
use crate::error::Result;
use harness::import::Value;
use harness::master::Simulation;
use harness::observer::Observer;
use harness::scenario::Scenario;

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
/// cannot read) are errors; errors after it are a
/// [`Verdict::Stopped`](super::Verdict::Stopped) outcome.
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
/// [module documentation](crate::sweep).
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
