//! A fixed-step FMI 2.0 and FMI 3.0 co-simulation master that logs to MCAP.
//!
//! It runs any FMI 2.0 or FMI 3.0 Co-Simulation FMUs (without clocks), mixed in one
//! scenario, or one FMU on its own: nothing in it knows a particular model.
//! The `cosim` binary (package `cosim`) is the command line over this library and
//! the `an-choi` study crate beside it. Importing an FMU (unpacking, the
//! modelDescription readers, loading, the instances, `info`, `linearize`) is the
//! [`fmi_import`] crate's, which this master is built on (re-exported as
//! [`import`]).
//!
//! - [`scenario`]: the TOML scenario format and its checks against the model
//!   descriptions;
//! - [`signals`]: CSV time series (input files) that feed FMU inputs, read as the run
//!   advances;
//! - [`master`]: the stepping algorithm ([`Simulation`]), time as integer nanoseconds;
//! - [`observer`]: recording, kept out of the loop: [`McapWriter`], [`CsvWriter`],
//!   [`MemoryRecorder`], and the stop hook;
//! - [`summary`]: the end-of-run summary that fits any FMU;
//! - [`state_file`]: saving every FMU's state at a point and resuming from it
//!   (`cosim run --save-state`, `--resume`);
//! - [`output`]: output files that never destroy what they should not (written
//!   atomically, devices and FIFOs straight through, links followed, outputs that are
//!   inputs refused);
//! - [`leftovers`]: what a killed run left behind, recognized by its process id.
//!
//! # Driving the master from code
//!
//! Loading (unzip, parse, `dlopen`) and the scenario checks happen in
//! [`Simulation::new`]; [`Simulation::run`] starts the observers, instantiates and
//! initializes the FMUs (microseconds), runs the loop and finishes, with whatever
//! observers you pass (none at all measures the bare FMI path: no values are even
//! read for recording):
//!
//! ```no_run
//! use harness::{McapWriter, Scenario, Simulation, SummaryObserver};
//!
//! # fn main() -> harness::Result<()> {
//! let mut scenario = Scenario::from_file("scenario.toml".as_ref())?;
//! scenario.overrides.push(harness::scenario::Override::parse("source.k=2")?);
//!
//! // Without logging:
//! let end = Simulation::new(&scenario)?.run(&mut [])?;
//! println!("{} points", end.points);
//!
//! // With MCAP logging and a summary:
//! let mut mcap = McapWriter::create("out/run.mcap".as_ref())?;
//! let mut summary = SummaryObserver::new();
//! Simulation::new(&scenario)?.run(&mut [&mut mcap, &mut summary])?;
//! println!("{}", summary.summary().unwrap());
//! # Ok(()) }
//! ```
//!
//! To step the loop yourself, call [`Simulation::advance`] (one communication point:
//! exchange, record, step) until it returns `false`, then [`Simulation::finish`]
//! (what [`Simulation::run`] does, less the stop flag and the observers' stop hook):
//!
//! ```no_run
//! # fn main() -> harness::Result<()> {
//! use harness::observer::EndReason;
//! let scenario = harness::Scenario::from_file("scenario.toml".as_ref())?;
//! let mut simulation = harness::Simulation::new(&scenario)?;
//! while simulation.advance(&mut [])? {}
//! let end = simulation.finish(&mut [], EndReason::Completed)?;
//! println!("last point at {:?} ns", end.last_time_ns);
//! # Ok(()) }
//! ```

pub mod error;
pub mod leftovers;
pub mod master;
pub mod observer;
pub mod output;
pub mod scenario;
pub mod signals;
pub mod state_file;
pub mod summary;

/// The importer this master is built on ([`fmi_import`]), under the name the master's
/// code uses for it.
pub use fmi_import as import;
/// Simulation time as integer nanoseconds ([`fmi_import::time`]).
pub use fmi_import::time;

pub use error::{Error, Result};
pub use import::{Fmu, ModelDescription};
pub use master::Simulation;
pub use observer::{CsvWriter, McapWriter, MemoryRecorder, Observer};
/// The ODE solvers of Model Exchange instances ([`ode_solver`]).
pub use ode_solver;
pub use scenario::Scenario;
pub use summary::{Summary, SummaryObserver};
