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
//! - [`grid`](fn@grid), the 2-D mode: a `theta0 x theta_dot0` grid ([`GridAxes`]), one
//!   [`GridMap`] per configuration and law, to CSV or to a picture.
//!
//! # Parallel runs
//!
//! An [`Engine`] owns a rayon thread pool. Each of its threads loads the FMUs (unzip,
//! parse, `dlopen`) once per configuration, when the engine is made, and keeps the
//! [`Simulation`] for all its runs: between runs the instances are reset with
//! `fmi2Reset` ([`Simulation::reset`], with the new start values) and initialized
//! again. Rebuilding the simulation for each run instead ([`Simulation::with_fmus`] on
//! the loaded FMUs: the scenario checks and metadata, then `fmi2Instantiate` and
//! `fmi2FreeInstance`) is slower; the README's measured figures give both, from
//! `cargo run --release -p an-choi --example instance_reuse`.
//!
//! [`Simulation`]: harness::master::Simulation
//! [`Simulation::reset`]: harness::master::Simulation::reset
//! [`Simulation::with_fmus`]: harness::master::Simulation::with_fmus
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

mod boundary;
mod configuration;
mod criterion;
mod engine;
mod file;
mod grid;
mod shard;

pub use boundary::{Boundary, BoundarySettings, boundaries};
pub use configuration::{CONTROLLER, Configuration, Law, configurations, select_configurations};
pub use criterion::{Criterion, CriterionObserver, EarlyStop, Outcome, PLANT, Verdict};
pub use engine::{Engine, Job, Progress, Settings, Unit};
pub use file::{FORMAT, FORMAT_VERSION, Mode, Results, SweepFile, SweepSpec, is_csv, merge};
pub use grid::{Axis, Cell, GridAxes, GridMap, MAX_GRID_POINTS_PER_PROCESS, grid};
pub use shard::Shard;
