//! `cosim bench`: what the FMI layer and the MCAP log cost, on the default scenario.
//!
//! The built-in scenario (nonlinear law, `theta0 = 1.0` rad, 20 ms steps, 10 s: 501
//! communication points) is run three ways, interleaved round by round so that a
//! busy machine slows them alike:
//!
//! - **direct**: `pendulum_model`'s [`CartPendulum`] and [`SampledController`] called
//!   in-process, in the master's order, with the FMUs' default settings: no FMI;
//! - **FMI**: the master with no observers (so no values are read for recording):
//!   [`Simulation::start`] (instantiate, initialize), [`Simulation::advance`] to the
//!   stop time, [`Simulation::finish`] (terminate), which is what
//!   [`Simulation::run`] does; the 501 points alone are timed too;
//! - **FMI + MCAP**: [`Simulation::run`] with a [`McapWriter`] into memory, timed
//!   from creating the writer to taking its finished bytes (header, schemas,
//!   metadata, chunk compression and summary section included), once with JSON
//!   messages and once with protobuf ([`Encoding`]).
//!
//! The MCAP observer alone is weighed against the `mcap` crate itself: the points
//! and log messages of one run are captured once, then fed to a [`McapWriter`]
//! (encoding included), and the very bytes it wrote are written again by a bare
//! `mcap::Writer` loop with the same options (zstd level 1, single-threaded, the
//! same schemas, channels, metadata and message headers). The two files must be
//! byte-identical; the ratio is the observer's cost per message over the crate's.
//!
//! Loading (unzip, parse, `dlopen`) is outside these timings: the FMUs are loaded
//! once and handed from run to run ([`Simulation::into_fmus`]).
//!
//! Two more figures time a whole run as `cosim run` does it in-process: load both
//! FMUs from their `.fmu` files, run, free, with and without an MCAP file written to
//! a temporary directory.
//!
//! "MCAP adds" is a run with the log over the same run without it, minus one: for
//! the loop (FMI + MCAP over FMI) and for the whole run (with the file over without).
//!
//! Interleaved, each FMI run follows whole runs that unzip, write and delete files,
//! which leave the caches and branch predictors cold for the next run's
//! instantiation. So direct and FMI are also timed **back to back**, after the
//! interleaved rounds: each in blocks of [`BACK_TO_BACK_BLOCK`] consecutive runs
//! (the first of each block untimed), the blocks of the two alternating, as a
//! benchmark harness that repeats one function would time them. Both are held
//! against the FMI target; the difference between them is the cold start.
//!
//! [`run`] fails instead of reporting if the direct loop departs from the FMU run's
//! trajectory by more than [`TRAJECTORY_TOLERANCE`] (it is checked before timing),
//! or if any run writes MCAP bytes that differ from the first run's.

use std::fmt::Write as _;
use std::io::Cursor;
use std::path::Path;
use std::time::{Duration, Instant};

use pendulum_model::PlantParams;
use pendulum_model::control::{ControllerConfig, Law, SampledController};
use pendulum_model::plant::{CartPendulum, State};
use serde::Serialize;

pub use bench_stats::{Timing, format_duration, format_percent, median, targets, verdict};

use crate::error::{Error, Result};
use harness::import::Fmu;
use harness::import::{LogMessage, Value};
use harness::master::Simulation;
use harness::observer::{
    Encoding, EndReason, LogEntry, McapWriter, MemoryRecorder, Observer, Point, RunSetup,
};
use harness::scenario::{Scenario, TimeGrid};
use harness::time::to_seconds;

/// The initial angle of the built-in scenario (`start = { theta0 = 1.0 }`), rad.
pub const DEFAULT_THETA0: f64 = 1.0;

/// Timed runs in a row of one way in the back-to-back measurement.
pub const BACK_TO_BACK_BLOCK: usize = 10;

/// Largest difference allowed between the direct and the FMU trajectory.
pub const TRAJECTORY_TOLERANCE: f64 = 1e-12;

/// How to benchmark.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Timed repetitions of each way.
    pub runs: usize,
    /// Untimed repetitions first.
    pub warmup: usize,
    /// Where the FMUs are: the built-in scenario's paths resolve against it.
    pub base_dir: std::path::PathBuf,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            runs: 51,
            warmup: 5,
            base_dir: std::env::current_dir().unwrap_or_else(|_| ".".into()),
        }
    }
}

fn seconds(samples: &[Duration]) -> Vec<f64> {
    samples.iter().map(Duration::as_secs_f64).collect()
}

/// How the direct loop compares with the FMU run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrajectoryCheck {
    /// Points compared.
    pub points: usize,
    /// Largest absolute difference over `theta`, `theta_dot`, `z`, `z_dot` and `u`.
    pub max_abs_diff: f64,
    /// Whether every value has the same bits.
    pub bit_identical: bool,
    /// `theta` at the stop time, rad.
    pub final_theta: f64,
    /// `z` at the stop time, m.
    pub final_z: f64,
}

/// Every figure of a benchmark.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Communication points per run.
    pub points: u64,
    /// Stop time, s.
    pub stop_time_s: f64,
    /// Communication step, s.
    pub step_s: f64,
    /// Untimed repetitions before the timed ones.
    pub warmup: usize,
    /// The model code called in-process.
    pub direct: Timing,
    /// Through the FMUs, no observers: instantiate .. terminate.
    pub fmi: Timing,
    /// The 501 points of `fmi` alone (exchange and step), instances initialized.
    pub fmi_stepping: Timing,
    /// As `fmi`, through the FMI 3.0 builds of both FMUs (`target/fmu/fmi3/`).
    pub fmi3: Timing,
    /// Through the FMUs, MCAP into memory (JSON messages).
    pub fmi_mcap: Timing,
    /// Through the FMUs, MCAP into memory (protobuf messages).
    pub fmi_protobuf: Timing,
    /// The MCAP observer alone writing one run's captured messages, JSON.
    pub observer_json: Timing,
    /// A bare `mcap` crate loop writing the same bytes as `observer_json`.
    pub bare_mcap_json: Timing,
    /// The MCAP observer alone, protobuf.
    pub observer_protobuf: Timing,
    /// A bare `mcap` crate loop writing the same bytes as `observer_protobuf`.
    pub bare_mcap_protobuf: Timing,
    /// MCAP messages of one run (every instance at every point, and the log).
    pub messages: usize,
    /// Load both FMUs, run, free: no observers.
    pub whole_run: Timing,
    /// Load both FMUs, run, free, with an MCAP file.
    pub whole_run_mcap: Timing,
    /// `direct`, back to back (see the [module documentation](self)).
    pub direct_back_to_back: Timing,
    /// `fmi`, back to back.
    pub fmi_back_to_back: Timing,
    /// Size of the MCAP of one run, bytes (JSON messages).
    pub mcap_bytes: usize,
    /// Size of the MCAP of one run, bytes (protobuf messages).
    pub mcap_bytes_protobuf: usize,
    /// Whether every run wrote the same MCAP bytes.
    pub mcap_deterministic: bool,
    /// The sanity check of the direct loop.
    pub trajectory: TrajectoryCheck,
    /// Every timed run, seconds, in the order they ran, so that runs of several
    /// invocations can be pooled (`cargo xtask bench` does).
    pub samples_s: Samples,
}

/// The timed runs of each way, seconds, in the order they ran.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Samples {
    /// See [`BenchReport::direct`].
    pub direct: Vec<f64>,
    /// See [`BenchReport::fmi`].
    pub fmi: Vec<f64>,
    /// See [`BenchReport::fmi_stepping`].
    pub fmi_stepping: Vec<f64>,
    /// See [`BenchReport::fmi_mcap`].
    pub fmi_mcap: Vec<f64>,
    /// See [`BenchReport::fmi_protobuf`].
    pub fmi_protobuf: Vec<f64>,
    /// See [`BenchReport::observer_json`].
    pub observer_json: Vec<f64>,
    /// See [`BenchReport::bare_mcap_json`].
    pub bare_mcap_json: Vec<f64>,
    /// See [`BenchReport::observer_protobuf`].
    pub observer_protobuf: Vec<f64>,
    /// See [`BenchReport::bare_mcap_protobuf`].
    pub bare_mcap_protobuf: Vec<f64>,
    /// See [`BenchReport::whole_run`].
    pub whole_run: Vec<f64>,
    /// See [`BenchReport::whole_run_mcap`].
    pub whole_run_mcap: Vec<f64>,
    /// See [`BenchReport::direct_back_to_back`].
    pub direct_back_to_back: Vec<f64>,
    /// See [`BenchReport::fmi_back_to_back`].
    pub fmi_back_to_back: Vec<f64>,
    /// See [`BenchReport::fmi3`].
    pub fmi3: Vec<f64>,
}

/// A ratio of medians and the ratio of minima.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ratio {
    /// From the medians.
    pub median: f64,
    /// From the minima.
    pub min: f64,
}

impl Ratio {
    fn of(numerator: Timing, denominator: Timing) -> Ratio {
        Ratio {
            median: numerator.median_s / denominator.median_s,
            min: numerator.min_s / denominator.min_s,
        }
    }
}

impl BenchReport {
    /// FMI path (instantiate .. terminate) over the direct path.
    pub fn fmi_over_direct(&self) -> Ratio {
        Ratio::of(self.fmi, self.direct)
    }

    /// The FMI path's stepping alone (no instantiation, initialization or
    /// termination) over the direct path.
    pub fn fmi_stepping_over_direct(&self) -> Ratio {
        Ratio::of(self.fmi_stepping, self.direct)
    }

    /// [`fmi_over_direct`](Self::fmi_over_direct), both timed back to back.
    pub fn fmi_over_direct_back_to_back(&self) -> Ratio {
        Ratio::of(self.fmi_back_to_back, self.direct_back_to_back)
    }

    /// The FMI loop with MCAP logging over the FMI loop without (1.10 = adds 10%).
    pub fn mcap_over_fmi(&self) -> Ratio {
        Ratio::of(self.fmi_mcap, self.fmi)
    }

    /// A whole run (load, run, free) with an MCAP file over one without.
    pub fn whole_mcap_over_whole(&self) -> Ratio {
        Ratio::of(self.whole_run_mcap, self.whole_run)
    }

    /// The FMI loop logged with protobuf messages over the FMI loop without logging.
    pub fn protobuf_over_fmi(&self) -> Ratio {
        Ratio::of(self.fmi_protobuf, self.fmi)
    }

    /// The closed loop through the FMI 3.0 builds over the FMI 2.0 builds.
    pub fn fmi3_over_fmi2(&self) -> Ratio {
        Ratio::of(self.fmi3, self.fmi)
    }

    /// The MCAP observer over the bare `mcap` loop writing the same bytes, JSON.
    pub fn observer_over_bare_json(&self) -> Ratio {
        Ratio::of(self.observer_json, self.bare_mcap_json)
    }

    /// The MCAP observer over the bare `mcap` loop writing the same bytes, protobuf.
    pub fn observer_over_bare_protobuf(&self) -> Ratio {
        Ratio::of(self.observer_protobuf, self.bare_mcap_protobuf)
    }

    /// The report as one JSON object, ratios included.
    pub fn to_json(&self) -> String {
        #[derive(Serialize)]
        struct Ratios {
            fmi_over_direct: Ratio,
            fmi_stepping_over_direct: Ratio,
            fmi_over_direct_back_to_back: Ratio,
            mcap_over_fmi: Ratio,
            whole_mcap_over_whole: Ratio,
            protobuf_over_fmi: Ratio,
            observer_over_bare_json: Ratio,
            observer_over_bare_protobuf: Ratio,
            fmi3_over_fmi2: Ratio,
        }
        #[derive(Serialize)]
        struct Json<'a> {
            #[serde(flatten)]
            report: &'a BenchReport,
            ratios: Ratios,
        }
        let json = Json {
            report: self,
            ratios: Ratios {
                fmi_over_direct: self.fmi_over_direct(),
                fmi_stepping_over_direct: self.fmi_stepping_over_direct(),
                fmi_over_direct_back_to_back: self.fmi_over_direct_back_to_back(),
                mcap_over_fmi: self.mcap_over_fmi(),
                whole_mcap_over_whole: self.whole_mcap_over_whole(),
                protobuf_over_fmi: self.protobuf_over_fmi(),
                observer_over_bare_json: self.observer_over_bare_json(),
                observer_over_bare_protobuf: self.observer_over_bare_protobuf(),
                fmi3_over_fmi2: self.fmi3_over_fmi2(),
            },
        };
        serde_json::to_string_pretty(&json).unwrap_or_default()
    }

    /// The report as a table for a terminal.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "default scenario: nonlinear law, theta0 = {DEFAULT_THETA0:?} rad, step {} s, {} s ({} points); {} timed runs after {} warm-up, interleaved",
            self.step_s, self.stop_time_s, self.points, self.direct.runs, self.warmup
        );
        let _ = writeln!(out);
        let _ = writeln!(out, "{:<50} {:>10} {:>10}", "per 10 s run", "median", "min");
        let rows = [
            ("direct: pendulum-model in-process, no FMI", self.direct),
            ("FMI: through the FMUs, no logging", self.fmi),
            (
                "  of which the 501 points (exchange + step)",
                self.fmi_stepping,
            ),
            ("FMI 3.0: the FMI 3.0 builds, no logging", self.fmi3),
            ("FMI + MCAP (in memory), JSON", self.fmi_mcap),
            ("FMI + MCAP (in memory), protobuf", self.fmi_protobuf),
            ("MCAP observer alone, JSON", self.observer_json),
            ("  bare mcap loop, the same bytes", self.bare_mcap_json),
            ("MCAP observer alone, protobuf", self.observer_protobuf),
            ("  bare mcap loop, the same bytes", self.bare_mcap_protobuf),
            ("whole run: load FMUs + run, no logging", self.whole_run),
            ("whole run + MCAP file", self.whole_run_mcap),
            ("back to back: direct", self.direct_back_to_back),
            ("back to back: FMI", self.fmi_back_to_back),
        ];
        for (label, t) in rows {
            let _ = writeln!(
                out,
                "{label:<50} {:>10} {:>10}",
                format_duration(t.median_s),
                format_duration(t.min_s)
            );
        }
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{:<50} {:>10} {:>10} {:>9}  verdict",
            "ratio", "medians", "minima", "target"
        );
        for (label, r) in [
            ("FMI / direct", self.fmi_over_direct()),
            (
                "  the 501 points alone / direct",
                self.fmi_stepping_over_direct(),
            ),
            (
                "FMI / direct, back to back",
                self.fmi_over_direct_back_to_back(),
            ),
        ] {
            let _ = writeln!(
                out,
                "{label:<50} {:>10} {:>10} {:>9}  {}",
                format!("{:.2}x", r.median),
                format!("{:.2}x", r.min),
                format!("<= {:.1}x", targets::FMI_OVER_DIRECT),
                verdict(r.median <= targets::FMI_OVER_DIRECT)
            );
        }
        for (label, r) in [
            (
                "MCAP adds, loop: FMI + MCAP (JSON) vs FMI",
                self.mcap_over_fmi(),
            ),
            (
                "MCAP adds, whole run: + MCAP file vs none",
                self.whole_mcap_over_whole(),
            ),
        ] {
            let _ = writeln!(
                out,
                "{label:<50} {:>10} {:>10}",
                format_percent(r.median - 1.0),
                format_percent(r.min - 1.0),
            );
        }
        for (label, r, target) in [
            (
                "FMI + MCAP (protobuf) / FMI",
                self.protobuf_over_fmi(),
                targets::PROTOBUF_OVER_FMI,
            ),
            (
                "MCAP observer / bare mcap loop, JSON",
                self.observer_over_bare_json(),
                targets::OBSERVER_OVER_BARE_MCAP,
            ),
            (
                "MCAP observer / bare mcap loop, protobuf",
                self.observer_over_bare_protobuf(),
                targets::OBSERVER_OVER_BARE_MCAP,
            ),
            (
                "FMI 3.0 builds / FMI 2.0 builds",
                self.fmi3_over_fmi2(),
                targets::FMI3_OVER_FMI2,
            ),
        ] {
            let _ = writeln!(
                out,
                "{label:<50} {:>10} {:>10} {:>9}  {}",
                format!("{:.2}x", r.median),
                format!("{:.2}x", r.min),
                format!("<= {target:.2}x"),
                verdict(r.median <= target)
            );
        }
        let _ = writeln!(out);
        let t = &self.trajectory;
        let _ = writeln!(
            out,
            "check: direct vs FMI trajectory over {} points: {} (max |diff| {:e}); MCAP {} bytes (JSON), {} bytes (protobuf), {} messages, {}",
            t.points,
            if t.bit_identical {
                "bit-identical"
            } else {
                "within tolerance"
            },
            t.max_abs_diff,
            self.mcap_bytes,
            self.mcap_bytes_protobuf,
            self.messages,
            if self.mcap_deterministic {
                "the same bytes in every run"
            } else {
                "NOT the same bytes in every run"
            }
        );
        out
    }
}

/// The closed loop with the model code called directly, in the master's order: at
/// each communication point read `theta` and `z`, compute `u` (the controller's
/// output for those measurements), hand the point to `record`, then (unless it is
/// the last point) end the controller's sample and integrate the plant over one step
/// with `u` held. The settings are the FMUs' defaults with `theta0` and the
/// nonlinear law of the built-in scenario. Returns the final state.
pub fn direct_closed_loop(grid: TimeGrid, mut record: impl FnMut(&State, f64)) -> Result<State> {
    let h = to_seconds(grid.step_ns);
    // The FMUs learn their parameters at run time (fmi2SetReal before
    // initialization), so the direct loop must not let the compiler fold Table 1
    // and the gains into the equations as constants: that would time a model no
    // FMU could be, and count the difference as FMI overhead.
    let mut plant = CartPendulum::new(
        std::hint::black_box(PlantParams::TABLE_1),
        State {
            theta: DEFAULT_THETA0,
            ..State::default()
        },
    );
    let mut controller = SampledController::new(std::hint::black_box(ControllerConfig {
        law: Law::Nonlinear,
        ..ControllerConfig::default()
    }));
    for k in 0..=grid.steps {
        let x = plant.state();
        let u = controller.applied_output(x.theta, x.z);
        record(&x, u);
        if k == grid.steps {
            break;
        }
        controller.complete_sample(x.theta, x.z);
        plant.advance(u, h).map_err(|e| Error::Benchmark {
            message: format!("direct loop at k = {k}: {e}"),
        })?;
    }
    Ok(plant.state())
}

fn bench_error(message: impl Into<String>) -> Error {
    Error::Benchmark {
        message: message.into(),
    }
}

/// Runs the FMUs once with a [`MemoryRecorder`] and the direct loop once, and
/// compares `theta`, `theta_dot`, `z`, `z_dot` and `u` at every point.
fn check_trajectory(scenario: &Scenario, fmus: Vec<Fmu>) -> Result<(TrajectoryCheck, Vec<Fmu>)> {
    let mut simulation = Simulation::with_fmus(scenario, fmus)?;
    let mut recorder = MemoryRecorder::new();
    simulation.run(&mut [&mut recorder])?;
    let fmus = simulation.into_fmus();
    let column = |name: &str| {
        recorder
            .reals(name)
            .ok_or_else(|| bench_error(format!("the FMU run recorded no Real `{name}`")))
    };
    let fmu_columns = [
        column("plant.theta")?,
        column("plant.theta_dot")?,
        column("plant.z")?,
        column("plant.z_dot")?,
        column("controller.u")?,
    ];
    let mut direct_columns: [Vec<f64>; 5] = Default::default();
    direct_closed_loop(scenario.time_grid()?, |x, u| {
        for (c, v) in direct_columns
            .iter_mut()
            .zip([x.theta, x.theta_dot, x.z, x.z_dot, u])
        {
            c.push(v);
        }
    })?;
    let mut max_abs_diff = 0.0f64;
    let mut bit_identical = true;
    for (name, (f, d)) in ["theta", "theta_dot", "z", "z_dot", "u"]
        .iter()
        .zip(fmu_columns.iter().zip(&direct_columns))
    {
        if f.len() != d.len() {
            return Err(bench_error(format!(
                "`{name}`: the FMU run recorded {} points, the direct loop {}",
                f.len(),
                d.len()
            )));
        }
        for (a, b) in f.iter().zip(d) {
            bit_identical &= a.to_bits() == b.to_bits();
            let diff = (a - b).abs();
            // A NaN, once seen, stays.
            if diff.is_nan() || diff > max_abs_diff {
                max_abs_diff = diff;
            }
        }
    }
    let check = TrajectoryCheck {
        points: fmu_columns[0].len(),
        max_abs_diff,
        bit_identical,
        final_theta: *fmu_columns[0].last().unwrap_or(&f64::NAN),
        final_z: *fmu_columns[2].last().unwrap_or(&f64::NAN),
    };
    if max_abs_diff.is_nan() || max_abs_diff > TRAJECTORY_TOLERANCE {
        return Err(bench_error(format!(
            "the direct loop departs from the FMU run by {max_abs_diff:e} (tolerance {TRAJECTORY_TOLERANCE:e}): they do not run the same model"
        )));
    }
    Ok((check, fmus))
}

/// One run of the direct loop, timed.
fn timed_direct_run(grid: TimeGrid) -> Result<Duration> {
    let started = Instant::now();
    let end = direct_closed_loop(grid, |_, _| {})?;
    let elapsed = started.elapsed();
    std::hint::black_box(end);
    Ok(elapsed)
}

/// One FMI run from loaded FMUs, no observers: what [`Simulation::run`] does, with
/// the clock read around the stepping too. Returns (instantiate .. terminate, the
/// 501 points alone).
fn timed_fmi_run(scenario: &Scenario, fmus: Vec<Fmu>) -> Result<(Duration, Duration, Vec<Fmu>)> {
    let mut simulation = Simulation::with_fmus(scenario, fmus)?;
    let started = Instant::now();
    simulation.start(&mut [])?;
    let stepping = Instant::now();
    while simulation.advance(&mut [])? {}
    let stepped = stepping.elapsed();
    simulation.finish(&mut [], EndReason::Completed)?;
    let elapsed = started.elapsed();
    Ok((elapsed, stepped, simulation.into_fmus()))
}

/// One FMI run from loaded FMUs with an MCAP log into memory: [`Simulation::run`]
/// and the writer (creating it, and taking its bytes at the end) are timed.
fn timed_mcap_run(
    scenario: &Scenario,
    fmus: Vec<Fmu>,
    encoding: Encoding,
) -> Result<(Duration, Vec<u8>, Vec<Fmu>)> {
    let mut simulation = Simulation::with_fmus(scenario, fmus)?;
    let started = Instant::now();
    let mut writer =
        McapWriter::with_encoding(Cursor::new(Vec::new()), Path::new("<memory>"), encoding)?;
    simulation.run(&mut [&mut writer])?;
    let bytes = writer.into_inner()?.into_inner();
    let elapsed = started.elapsed();
    Ok((elapsed, bytes, simulation.into_fmus()))
}

/// Everything the observers of one run saw: the setup, every point, every log
/// message, so that an observer can be timed alone. Not a [`MemoryRecorder`]: that
/// flattens each point into one row, and splitting the rows back into instances
/// would be timed with the observer.
#[derive(Default)]
struct Capture {
    setup: Option<RunSetup>,
    points: Vec<(u64, i64, Vec<Vec<Value>>)>,
    logs: Vec<(i64, String, LogMessage)>,
}

impl Observer for Capture {
    fn start(&mut self, setup: &RunSetup) -> harness::Result<()> {
        self.setup = Some(setup.clone());
        Ok(())
    }

    fn record(&mut self, point: &Point<'_>) -> harness::Result<()> {
        self.points
            .push((point.index, point.time_ns, point.values.to_vec()));
        Ok(())
    }

    fn log(&mut self, entry: &LogEntry<'_>) -> harness::Result<()> {
        self.logs.push((
            entry.time_ns,
            entry.instance.to_string(),
            entry.message.clone(),
        ));
        Ok(())
    }
}

/// The captured run through a [`McapWriter`] alone, into memory, timed from creating
/// the writer to taking its bytes. The log messages follow the points of their time,
/// as in a run.
fn timed_observer(capture: &Capture, encoding: Encoding) -> Result<(Duration, Vec<u8>)> {
    let setup = capture
        .setup
        .as_ref()
        .ok_or_else(|| bench_error("the captured run has no setup"))?;
    let started = Instant::now();
    let mut writer =
        McapWriter::with_encoding(Cursor::new(Vec::new()), Path::new("<memory>"), encoding)?;
    writer.start(setup)?;
    let mut logs = capture.logs.iter().peekable();
    for (index, time_ns, values) in &capture.points {
        let point = Point {
            index: *index,
            time_ns: *time_ns,
            values,
        };
        writer.record(&point)?;
        while let Some((_, instance, message)) = logs.next_if(|(t, _, _)| t <= time_ns) {
            writer.log(&LogEntry {
                time_ns: *time_ns,
                instance,
                message,
            })?;
        }
    }
    let bytes = writer.into_inner()?.into_inner();
    Ok((started.elapsed(), bytes))
}

/// What a bare `mcap` loop needs to write `bytes` again: its schemas and channels in
/// id order, its metadata, and every message with its header, in file order.
struct McapContent {
    channels: Vec<std::sync::Arc<mcap::Channel<'static>>>,
    metadata: std::collections::BTreeMap<String, String>,
    messages: Vec<(mcap::records::MessageHeader, Vec<u8>)>,
}

fn mcap_content(bytes: &[u8], setup: &RunSetup) -> Result<McapContent> {
    let bad = |e: mcap::McapError| bench_error(format!("reading the observer's MCAP back: {e}"));
    let summary = mcap::Summary::read(bytes)
        .map_err(bad)?
        .ok_or_else(|| bench_error("the observer's MCAP has no summary"))?;
    let mut channels: Vec<_> = summary.channels.values().cloned().collect();
    channels.sort_by_key(|c| c.id);
    let mut messages = Vec::new();
    for message in mcap::MessageStream::new(bytes).map_err(bad)? {
        let message = message.map_err(bad)?;
        messages.push((
            mcap::records::MessageHeader {
                channel_id: message.channel.id,
                sequence: message.sequence,
                log_time: message.log_time,
                publish_time: message.publish_time,
            },
            message.data.into_owned(),
        ));
    }
    Ok(McapContent {
        channels,
        metadata: setup.metadata.clone(),
        messages,
    })
}

/// The bare `mcap` crate loop: the same options as [`McapWriter`] (the compression
/// of `encoding`), the same
/// schemas, channels, metadata and messages; timed from creating the writer to
/// taking its bytes.
fn timed_bare_mcap(content: &McapContent, encoding: Encoding) -> Result<(Duration, Vec<u8>)> {
    let bad = |e: mcap::McapError| bench_error(format!("the bare mcap loop: {e}"));
    let started = Instant::now();
    let mut writer = mcap::WriteOptions::new()
        .compression(encoding.compression())
        .compression_level(harness::observer::MCAP_ZSTD_LEVEL)
        .compression_threads(0)
        .library(harness::observer::MCAP_LIBRARY)
        .create(Cursor::new(Vec::new()))
        .map_err(bad)?;
    let no_metadata = std::collections::BTreeMap::new();
    for channel in &content.channels {
        let schema_id = match &channel.schema {
            Some(schema) => writer
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .map_err(bad)?,
            None => 0,
        };
        writer
            .add_channel(
                schema_id,
                &channel.topic,
                &channel.message_encoding,
                &no_metadata,
            )
            .map_err(bad)?;
    }
    writer
        .write_metadata(&mcap::records::Metadata {
            name: "cosim".to_string(),
            metadata: content.metadata.clone(),
        })
        .map_err(bad)?;
    for (header, data) in &content.messages {
        writer.write_to_known_channel(header, data).map_err(bad)?;
    }
    writer.finish().map_err(bad)?;
    let bytes = writer.into_inner().into_inner();
    Ok((started.elapsed(), bytes))
}

/// A whole run as `cosim run` does it: load, run, free; with `mcap_path`, logged to
/// that file.
fn timed_whole_run(scenario: &Scenario, mcap_path: Option<&Path>) -> Result<Duration> {
    let started = Instant::now();
    let mut simulation = Simulation::new(scenario)?;
    match mcap_path {
        Some(path) => {
            let mut writer = McapWriter::create(path)?;
            simulation.run(&mut [&mut writer])?;
            writer.finish()?;
        }
        None => {
            simulation.run(&mut [])?;
        }
    }
    drop(simulation);
    Ok(started.elapsed())
}

/// `runs` direct and `runs` FMI runs, timed back to back: blocks of
/// [`BACK_TO_BACK_BLOCK`] runs of one way in a row, each block after one untimed
/// run, the two ways' blocks alternating.
fn back_to_back(
    scenario: &Scenario,
    grid: TimeGrid,
    mut fmus: Vec<Fmu>,
    runs: usize,
) -> Result<(Vec<Duration>, Vec<Duration>, Vec<Fmu>)> {
    let mut direct = Vec::with_capacity(runs);
    let mut fmi = Vec::with_capacity(runs);
    while direct.len() < runs {
        let block = BACK_TO_BACK_BLOCK.min(runs - direct.len());
        for i in 0..=block {
            let elapsed = timed_direct_run(grid)?;
            if i > 0 {
                direct.push(elapsed);
            }
        }
        for i in 0..=block {
            let (elapsed, _, back) = timed_fmi_run(scenario, fmus)?;
            fmus = back;
            if i > 0 {
                fmi.push(elapsed);
            }
        }
    }
    Ok((direct, fmi, fmus))
}

/// Runs the benchmark; see the [module documentation](self).
pub fn run(options: &BenchOptions) -> Result<BenchReport> {
    if options.runs == 0 {
        return Err(harness::Error::Argument {
            option: "--runs",
            value: "0".to_string(),
            message: "at least one run is needed".to_string(),
        }
        .into());
    }
    let scenario = crate::scenario::builtin_in(&options.base_dir);
    let grid = scenario.time_grid()?;
    let mut fmus = Vec::new();
    for entry in scenario.fmus.values() {
        fmus.push(harness::leftovers::open_fmu(
            &scenario.base_dir.join(&entry.path),
        )?);
    }
    let (trajectory, mut fmus) = check_trajectory(&scenario, fmus)?;
    // The same scenario through the FMI 3.0 builds, which must give the same numbers.
    let scenario3 = crate::scenario::builtin_fmi3_in(&options.base_dir);
    let mut fmus3 = Vec::new();
    for entry in scenario3.fmus.values() {
        fmus3.push(harness::leftovers::open_fmu(
            &scenario3.base_dir.join(&entry.path),
        )?);
    }
    let (trajectory3, back) = check_trajectory(&scenario3, fmus3)?;
    fmus3 = back;
    if !trajectory3.bit_identical || trajectory3.points != trajectory.points {
        return Err(bench_error(format!(
            "the FMI 3.0 builds do not reproduce the direct loop bit for bit (max |diff| {:e})",
            trajectory3.max_abs_diff
        )));
    }

    let temp = tempfile::tempdir().map_err(|e| harness::Error::io(std::env::temp_dir(), e))?;
    let mcap_path = temp.path().join("bench.mcap");

    let mut direct = Vec::with_capacity(options.runs);
    let mut fmi = Vec::with_capacity(options.runs);
    let mut fmi_stepping = Vec::with_capacity(options.runs);
    let mut fmi3 = Vec::with_capacity(options.runs);
    let mut fmi_mcap = Vec::with_capacity(options.runs);
    let mut fmi_protobuf = Vec::with_capacity(options.runs);
    let mut observer = [
        Vec::with_capacity(options.runs),
        Vec::with_capacity(options.runs),
    ];
    let mut bare = [
        Vec::with_capacity(options.runs),
        Vec::with_capacity(options.runs),
    ];

    // One run's messages, for the observer alone and the bare mcap loop; the bare
    // loop must write exactly the observer's bytes.
    let mut capture = Capture::default();
    let mut simulation = Simulation::with_fmus(&scenario, fmus)?;
    simulation.run(&mut [&mut capture])?;
    fmus = simulation.into_fmus();
    let setup = capture
        .setup
        .clone()
        .ok_or_else(|| bench_error("the captured run has no setup"))?;
    let encodings = [Encoding::Json, Encoding::Protobuf];
    let mut contents = Vec::new();
    for encoding in encodings {
        let (_, bytes) = timed_observer(&capture, encoding)?;
        let content = mcap_content(&bytes, &setup)?;
        let (_, again) = timed_bare_mcap(&content, encoding)?;
        if again != bytes {
            return Err(bench_error(format!(
                "the bare mcap loop does not write the observer's bytes ({encoding})"
            )));
        }
        contents.push(content);
    }
    let messages = contents[0].messages.len();
    let mut protobuf_bytes: Option<Vec<u8>> = None;
    let mut whole = Vec::with_capacity(options.runs);
    let mut whole_mcap = Vec::with_capacity(options.runs);
    let mut reference: Option<Vec<u8>> = None;
    let mut mcap_deterministic = true;
    for round in 0..options.warmup + options.runs {
        let timed = round >= options.warmup;

        let elapsed = timed_direct_run(grid)?;
        if timed {
            direct.push(elapsed);
        }

        // The FMI 2.0 and FMI 3.0 runs alternate which goes first, so that neither
        // always runs in the other's wake.
        for fmi3_first in [round % 2 == 1, round % 2 == 0] {
            if fmi3_first {
                let (elapsed, _, back) = timed_fmi_run(&scenario3, fmus3)?;
                fmus3 = back;
                if timed {
                    fmi3.push(elapsed);
                }
            } else {
                let (elapsed, stepped, back) = timed_fmi_run(&scenario, fmus)?;
                fmus = back;
                if timed {
                    fmi.push(elapsed);
                    fmi_stepping.push(stepped);
                }
            }
        }

        let (elapsed, bytes, back) = timed_mcap_run(&scenario, fmus, Encoding::Json)?;
        fmus = back;
        if timed {
            fmi_mcap.push(elapsed);
        }
        match &reference {
            None => reference = Some(bytes),
            Some(first) => mcap_deterministic &= *first == bytes,
        }
        let (elapsed, bytes, back) = timed_mcap_run(&scenario, fmus, Encoding::Protobuf)?;
        fmus = back;
        if timed {
            fmi_protobuf.push(elapsed);
        }
        match &protobuf_bytes {
            None => protobuf_bytes = Some(bytes),
            Some(first) => mcap_deterministic &= *first == bytes,
        }
        for (i, (encoding, content)) in encodings.iter().zip(&contents).enumerate() {
            let (elapsed, _) = timed_observer(&capture, *encoding)?;
            if timed {
                observer[i].push(elapsed);
            }
            let (elapsed, _) = timed_bare_mcap(content, *encoding)?;
            if timed {
                bare[i].push(elapsed);
            }
        }

        let elapsed = timed_whole_run(&scenario, None)?;
        if timed {
            whole.push(elapsed);
        }
        let elapsed = timed_whole_run(&scenario, Some(&mcap_path))?;
        if timed {
            whole_mcap.push(elapsed);
        }
    }
    let (direct_back_to_back, fmi_back_to_back, fmus) =
        back_to_back(&scenario, grid, fmus, options.runs)?;
    drop(fmus);
    drop(fmus3);
    let reference = reference.unwrap_or_default();
    let from_file = std::fs::read(&mcap_path).map_err(|e| harness::Error::io(&mcap_path, e))?;
    mcap_deterministic &= from_file == reference;
    if !mcap_deterministic {
        return Err(bench_error(
            "the MCAP bytes differ from run to run: the log is not deterministic",
        ));
    }

    Ok(BenchReport {
        points: grid.steps + 1,
        stop_time_s: to_seconds(grid.stop_ns),
        step_s: to_seconds(grid.step_ns),
        warmup: options.warmup,
        direct: Timing::of(&direct),
        fmi: Timing::of(&fmi),
        fmi_stepping: Timing::of(&fmi_stepping),
        fmi3: Timing::of(&fmi3),
        fmi_mcap: Timing::of(&fmi_mcap),
        fmi_protobuf: Timing::of(&fmi_protobuf),
        observer_json: Timing::of(&observer[0]),
        bare_mcap_json: Timing::of(&bare[0]),
        observer_protobuf: Timing::of(&observer[1]),
        bare_mcap_protobuf: Timing::of(&bare[1]),
        messages,
        whole_run: Timing::of(&whole),
        whole_run_mcap: Timing::of(&whole_mcap),
        direct_back_to_back: Timing::of(&direct_back_to_back),
        fmi_back_to_back: Timing::of(&fmi_back_to_back),
        samples_s: Samples {
            direct: seconds(&direct),
            fmi: seconds(&fmi),
            fmi_stepping: seconds(&fmi_stepping),
            fmi_mcap: seconds(&fmi_mcap),
            fmi_protobuf: seconds(&fmi_protobuf),
            observer_json: seconds(&observer[0]),
            bare_mcap_json: seconds(&bare[0]),
            observer_protobuf: seconds(&observer[1]),
            bare_mcap_protobuf: seconds(&bare[1]),
            whole_run: seconds(&whole),
            whole_run_mcap: seconds(&whole_mcap),
            direct_back_to_back: seconds(&direct_back_to_back),
            fmi_back_to_back: seconds(&fmi_back_to_back),
            fmi3: seconds(&fmi3),
        },
        mcap_bytes: reference.len(),
        mcap_bytes_protobuf: protobuf_bytes.as_ref().map_or(0, Vec::len),
        mcap_deterministic,
        trajectory,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_takes_the_median_and_the_minimum() {
        let ms = |v: u64| Duration::from_millis(v);
        let odd = Timing::of(&[ms(3), ms(1), ms(2)]);
        assert_eq!((odd.median_s, odd.min_s, odd.runs), (0.002, 0.001, 3));
        let even = Timing::of(&[ms(4), ms(1), ms(2), ms(3)]);
        assert_eq!(even.median_s, 0.0025);
    }

    #[test]
    fn the_direct_loop_settles_the_pendulum() {
        let grid = crate::scenario::builtin().time_grid().unwrap();
        let mut points = 0;
        let end = direct_closed_loop(grid, |_, _| points += 1).unwrap();
        assert_eq!(points, 501);
        assert!(end.theta.abs() < 0.01, "theta = {}", end.theta);
    }

    #[test]
    fn durations_and_percentages_print_readably() {
        assert_eq!(format_duration(0.000742), "0.742 ms");
        assert_eq!(format_duration(0.0123), "12.3 ms");
        assert_eq!(format_percent(0.123), "+12.3%");
        assert_eq!(format_percent(-0.05), "-5.0%");
    }
}
