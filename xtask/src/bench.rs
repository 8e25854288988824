//! `cargo xtask bench`: every figure of the benchmark, measured in one go and printed
//! in one table.
//!
//! 1. Package the FMUs and build `cosim` in release mode.
//! 2. `cosim bench --json`: the default 10 s closed loop called directly, through the
//!    FMUs, and through the FMUs with MCAP logging, plus whole runs with the loading,
//!    all interleaved run by run; then the direct and FMI loops again, back to back
//!    (blocks of consecutive runs).
//! 3. `tests/python/bench_fmpy.py` with the project's `.venv`: the same loop mastered
//!    by FMPy.
//!
//!    Steps 2 and 3 alternate for several rounds and their timed runs are pooled, so
//!    that a change in the machine's load between them does not skew the ratio of
//!    the two.
//! 4. `cosim run` of the default scenario as a child process, several times: its wall
//!    time and its peak resident set size, from the `rusage` that `wait4` returns for
//!    that child alone.
//! 5. The region-of-attraction grid, `cosim sweep --grid` with 1 and with 2 threads.
//! 6. The scale benchmark: `cosim info` against FMPy's `read_model_description` on
//!    modelDescriptions of 10 000 to 400 000 variables (see [`scale`]).
//! 7. The single-FMU runs: `cosim run MODEL.fmu` on Reference FMUs against FMPy's
//!    `simulate_fmu`, whole processes (see [`single`](super::single)).
//!
//! Every child whose memory is measured (`cosim run` here, the single-FMU runs) is
//! started through the helper mode of a fresh xtask: see [`child`](super::child).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use bench_stats::{Target, Timing, format_duration, format_percent, median, ratio_line, verdict};
use serde_json::Value;

use super::child::{ChildRun, json_output, measure_child};
use super::{Result, build_cosim, package_fmus, python_venv, scale, workspace_root};

// The study's targets; the rest, as in the README.
use bench_stats::targets::{
    FMI_OVER_DIRECT, FMI3_OVER_FMI2, OBSERVER_OVER_BARE_MCAP, PROTOBUF_OVER_FMI,
};

const FMPY_OVER_FMI: f64 = 20.0;
const PEAK_RSS_MB: f64 = 30.0;
const GRID_WALL_S: f64 = 5.0;
const GRID_SPEEDUP: f64 = 1.8;

/// The region-of-attraction grid of the benchmark: 100 x 100 (theta0, theta_dot0)
/// points, each a 10 s closed-loop run through both FMUs.
const GRID_ARGS: [&str; 8] = [
    "sweep",
    "--grid",
    "--law",
    "nonlinear",
    "--theta0",
    "0:1.6:100",
    "--theta-dot0",
    "-8:8:100",
];
const GRID_RUNS: f64 = 10_000.0;

/// How many timed runs of each kind.
#[derive(clap::Args, Debug)]
pub struct Options {
    /// Rounds of `cosim bench` and the FMPy loop, alternating; runs are pooled (0
    /// skips them and the memory figure, for the grid or scale benchmark alone).
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
    /// Timed runs of each way per `cosim bench`.
    #[arg(long, default_value_t = 41)]
    pub runs: usize,
    /// Timed runs per FMPy loop.
    #[arg(long, default_value_t = 15)]
    pub fmpy_runs: usize,
    /// `cosim run` child processes to measure.
    #[arg(long, default_value_t = 5)]
    pub cosim_runs: usize,
    /// Rounds of the 100 x 100 region-of-attraction grid, each with 1 and with 2
    /// threads (0 skips it).
    #[arg(long, default_value_t = 3)]
    pub grid_rounds: usize,
    /// Timed runs of each reader per size of the modelDescription scale benchmark
    /// (`cosim info` vs FMPy's `read_model_description`, 10 000 to 400 000
    /// variables; 0 skips it).
    #[arg(long, default_value_t = 3)]
    pub scale_rounds: usize,
    /// Rounds of the single-FMU runs (`cosim run MODEL.fmu` against FMPy's
    /// `simulate_fmu` on Reference FMUs, an input file of a million rows among them;
    /// 0 skips them).
    #[arg(long, default_value_t = 3)]
    pub single_rounds: usize,
    /// Rounds of the Model Exchange runs (BouncingBall and VanDerPol with CVODE
    /// against FMPy's CVode, and the closed loop with the plant as Model Exchange;
    /// 0 skips them).
    #[arg(long, default_value_t = 3)]
    pub me_rounds: usize,
}

pub fn bench(options: &Options) -> Result {
    if options.rounds > 0 && (options.runs == 0 || options.fmpy_runs == 0) {
        return Err("--runs and --fmpy-runs must be at least 1".to_string());
    }
    if options.rounds == 0
        && options.grid_rounds == 0
        && options.scale_rounds == 0
        && options.single_rounds == 0
        && options.me_rounds == 0
    {
        return Err(
            "--rounds, --grid-rounds, --scale-rounds, --single-rounds and --me-rounds are all 0: \
             nothing to measure"
                .to_string(),
        );
    }
    let root = workspace_root();
    let load_before = load_average();
    package_fmus()?;
    let cosim = build_cosim()?;
    let python = python_venv()?;

    if options.rounds > 0 {
        main_rounds(options, &cosim, &python, &root, load_before)?;
    }
    // Last, so that a failing sweep cannot take the figures above with it.
    if let Some(grid) = grid_sweeps(&cosim, &root, options.grid_rounds)? {
        print_grid(&grid, load_average());
    }
    if let Some(scale) = scale::scale_benchmark(
        &cosim,
        &python,
        &root,
        &root.join("target").join("fmu"),
        options.scale_rounds,
    )? {
        scale::print_scale(&scale, load_average());
    }
    super::single::single_fmu_benchmark(&cosim, &python, &root, options.single_rounds)?;
    super::model_exchange::model_exchange_benchmark(&cosim, &python, &root, options.me_rounds)?;
    Ok(())
}

/// The rounds of `cosim bench` and the FMPy loop, and the peak memory of `cosim
/// run`: the main table.
fn main_rounds(
    options: &Options,
    cosim: &Path,
    python: &Path,
    root: &Path,
    load_before: Option<f64>,
) -> Result {
    let mut reports = Vec::with_capacity(options.rounds);
    let mut fmpys = Vec::with_capacity(options.rounds);
    for round in 1..=options.rounds {
        eprintln!(
            "==> round {round}/{}: cosim bench ({} runs)",
            options.rounds, options.runs
        );
        reports.push(json_output(
            Command::new(cosim)
                .args(["bench", "--json", "--runs"])
                .arg(options.runs.to_string())
                .current_dir(root),
            "cosim bench",
        )?);
        eprintln!(
            "==> round {round}/{}: FMPy loop ({} runs)",
            options.rounds, options.fmpy_runs
        );
        fmpys.push(json_output(
            Command::new(python)
                .arg(root.join("tests").join("python").join("bench_fmpy.py"))
                .arg("--runs")
                .arg(options.fmpy_runs.to_string())
                .arg("--fmu-dir")
                .arg(root.join("target").join("fmu"))
                .current_dir(root),
            "tests/python/bench_fmpy.py",
        )?);
    }

    eprintln!("==> cosim run, peak memory ({} runs)", options.cosim_runs);
    let out_dir = std::env::temp_dir().join(format!("cosim-bench-{}", std::process::id()));
    let children = (0..options.cosim_runs)
        .map(|_| cosim_run(cosim, root, &out_dir))
        .collect::<Result<Vec<_>>>();
    let _ = std::fs::remove_dir_all(&out_dir);
    let children = children?;
    let load_after = load_average();

    let figures = Figures::read(&reports, &fmpys)?;
    check_fmpy_trajectory(&figures)?;
    print_table(options, &figures, &children, (load_before, load_after));
    Ok(())
}

/// Wall times of the grid sweep as a child process, seconds.
struct GridTimes {
    one_thread: Timing,
    two_threads: Timing,
    /// 1-thread wall time over 2-thread wall time, one per round, ascending.
    round_speedups: Vec<f64>,
    rounds: usize,
}

/// Runs the grid sweep `rounds` times with 1 thread and with 2 as `cosim sweep`
/// child processes timed from spawn to exit (loading the FMUs included). Each round
/// runs both back to back, in alternating order (1 then 2, then 2 then 1, ...), so
/// that a drift in the shared machine's speed over the minutes of the benchmark
/// falls on both alike; the speed-up is taken within each round. Fails if the two
/// thread counts write different results.
fn grid_sweeps(cosim: &Path, root: &Path, rounds: usize) -> Result<Option<GridTimes>> {
    if rounds == 0 {
        return Ok(None);
    }
    let out_dir = std::env::temp_dir().join(format!("cosim-grid-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let result = (|| {
        let mut walls = [Vec::new(), Vec::new()];
        for round in 1..=rounds {
            let order: [usize; 2] = if round % 2 == 1 { [1, 2] } else { [2, 1] };
            for threads in order {
                let i = threads - 1;
                eprintln!(
                    "==> round {round}/{rounds}: cosim {} --threads {threads}",
                    GRID_ARGS.join(" ")
                );
                let out = out_dir.join(format!("grid-{threads}.csv"));
                let started = Instant::now();
                let output = Command::new(cosim)
                    .args(GRID_ARGS)
                    .arg("--threads")
                    .arg(threads.to_string())
                    .arg("--out")
                    .arg(&out)
                    .current_dir(root)
                    .stdin(Stdio::null())
                    .output()
                    .map_err(|e| format!("cannot start cosim sweep: {e}"))?;
                walls[i].push(started.elapsed().as_secs_f64());
                if !output.status.success() {
                    return Err(format!(
                        "cosim sweep --threads {threads} failed ({}): {}",
                        output.status,
                        String::from_utf8_lossy(&output.stderr).trim()
                    ));
                }
            }
            let read = |threads: usize| {
                let path = out_dir.join(format!("grid-{threads}.csv"));
                std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
            };
            if read(1)? != read(2)? {
                return Err(
                    "the grid sweep wrote different results with 1 and 2 threads".to_string(),
                );
            }
        }
        let [one, two] = walls;
        let mut round_speedups: Vec<f64> = one.iter().zip(&two).map(|(a, b)| a / b).collect();
        round_speedups.sort_by(f64::total_cmp);
        Ok(Some(GridTimes {
            one_thread: Timing::of_seconds(one),
            two_threads: Timing::of_seconds(two),
            round_speedups,
            rounds,
        }))
    })();
    let _ = std::fs::remove_dir_all(&out_dir);
    result
}

fn print_grid(g: &GridTimes, load_after: Option<f64>) {
    println!();
    println!(
        "region-of-attraction grid: cosim {} --threads N (100 x 100 = 10 000 runs of 10 s through both FMUs), child process wall time, {} rounds; 1-min load average {} after",
        GRID_ARGS.join(" "),
        g.rounds,
        load_after.map_or_else(|| "?".to_string(), |l| format!("{l:.2}"))
    );
    println!(
        "{:<58} {:>10} {:>10} {:>9}  verdict",
        "", "medians", "minima", "target"
    );
    for (label, t) in [("1 thread", g.one_thread), ("2 threads", g.two_threads)] {
        println!(
            "{:<58} {:>10} {:>10} {:>9}  {}",
            format!("{label}: wall time (runs/s)"),
            format!("{:.2} s ({:.0})", t.median_s, GRID_RUNS / t.median_s),
            format!("{:.2} s ({:.0})", t.min_s, GRID_RUNS / t.min_s),
            if label == "2 threads" {
                format!("<= {GRID_WALL_S:.0} s")
            } else {
                String::new()
            },
            if label == "2 threads" {
                verdict(t.median_s <= GRID_WALL_S)
            } else {
                ""
            }
        );
    }
    println!(
        "{:<58} {:>10} {:>10} {:>9}",
        "speed-up, 2 threads over 1, from those medians (minima)",
        format!("{:.2}x", g.one_thread.median_s / g.two_threads.median_s),
        format!("{:.2}x", g.one_thread.min_s / g.two_threads.min_s),
        "",
    );
    let paired = median(&g.round_speedups);
    let (lowest, highest) = (
        g.round_speedups.first().copied().unwrap_or(f64::NAN),
        g.round_speedups.last().copied().unwrap_or(f64::NAN),
    );
    println!(
        "{:<58} {:>10} {:>10} {:>9}  {}",
        "speed-up within each round: median (range)",
        format!("{paired:.2}x"),
        format!("{lowest:.2}-{highest:.2}x"),
        format!(">= {GRID_SPEEDUP:.1}x"),
        verdict(paired >= GRID_SPEEDUP)
    );
}

/// One `cosim run` of the default scenario, logging to MCAP in `out_dir`, started
/// and measured by the helper mode of a fresh xtask.
fn cosim_run(cosim: &Path, root: &Path, out_dir: &Path) -> Result<ChildRun> {
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let mut command = vec![cosim.as_os_str().to_owned(), "run".into(), "--out".into()];
    command.push(out_dir.join("run.mcap").into_os_string());
    measure_child(&command, root, "cosim run")
}

/// The 1-minute load average, where `/proc/loadavg` exists.
fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The numbers the table needs, pooled from the rounds' JSON reports.
struct Figures {
    points: u64,
    warmup: u64,
    direct: Timing,
    fmi: Timing,
    fmi_stepping: Timing,
    fmi3: Timing,
    fmi_mcap: Timing,
    fmi_protobuf: Timing,
    observer_json: Timing,
    bare_mcap_json: Timing,
    observer_protobuf: Timing,
    bare_mcap_protobuf: Timing,
    messages: u64,
    mcap_bytes_protobuf: u64,
    whole_run: Timing,
    whole_run_mcap: Timing,
    direct_back_to_back: Timing,
    fmi_back_to_back: Timing,
    fmpy: Timing,
    fmpy_warmup: u64,
    mcap_bytes: u64,
    bit_identical: bool,
    max_abs_diff: f64,
    final_theta: f64,
    final_z: f64,
    fmpy_final_theta: f64,
    fmpy_final_z: f64,
    fmpy_version: String,
}

/// The value at a dotted `path` in `v`.
fn at<'a>(v: &'a Value, path: &str) -> &'a Value {
    path.split('.').fold(v, |v, key| &v[key])
}

/// The number at `path`, the same in every report (a property of the run, not a
/// timing).
fn same_number(values: &[Value], path: &str) -> Result<f64> {
    let mut numbers = values.iter().map(|v| {
        at(v, path)
            .as_f64()
            .ok_or_else(|| format!("a benchmark report has no number `{path}`"))
    });
    let first = numbers
        .next()
        .unwrap_or_else(|| Err("no benchmark report".to_string()))?;
    for n in numbers {
        let n = n?;
        if n.to_bits() != first.to_bits() {
            return Err(format!(
                "`{path}` differs between rounds ({first} and {n}): the runs are not deterministic"
            ));
        }
    }
    Ok(first)
}

/// Every timed run at `path` (an array of seconds) of every report, pooled.
fn pooled(values: &[Value], path: &str) -> Result<Timing> {
    let mut samples = Vec::new();
    for v in values {
        let array = at(v, path)
            .as_array()
            .ok_or_else(|| format!("a benchmark report has no array `{path}`"))?;
        for s in array {
            samples.push(
                s.as_f64()
                    .ok_or_else(|| format!("`{path}` holds a non-number"))?,
            );
        }
    }
    Ok(Timing::of_seconds(samples))
}

impl Figures {
    fn read(reports: &[Value], fmpys: &[Value]) -> Result<Figures> {
        let cosim = |way: &str| pooled(reports, &format!("samples_s.{way}"));
        Ok(Figures {
            points: same_number(reports, "points")? as u64,
            warmup: same_number(reports, "warmup")? as u64,
            direct: cosim("direct")?,
            fmi: cosim("fmi")?,
            fmi_stepping: cosim("fmi_stepping")?,
            fmi_mcap: cosim("fmi_mcap")?,
            fmi_protobuf: cosim("fmi_protobuf")?,
            observer_json: cosim("observer_json")?,
            bare_mcap_json: cosim("bare_mcap_json")?,
            observer_protobuf: cosim("observer_protobuf")?,
            fmi3: cosim("fmi3")?,
            bare_mcap_protobuf: cosim("bare_mcap_protobuf")?,
            messages: same_number(reports, "messages")? as u64,
            mcap_bytes_protobuf: same_number(reports, "mcap_bytes_protobuf")? as u64,
            whole_run: cosim("whole_run")?,
            whole_run_mcap: cosim("whole_run_mcap")?,
            direct_back_to_back: cosim("direct_back_to_back")?,
            fmi_back_to_back: cosim("fmi_back_to_back")?,
            fmpy: pooled(fmpys, "samples_s")?,
            fmpy_warmup: same_number(fmpys, "warmup")? as u64,
            mcap_bytes: same_number(reports, "mcap_bytes")? as u64,
            bit_identical: reports
                .iter()
                .all(|r| r["trajectory"]["bit_identical"] == true),
            max_abs_diff: same_number(reports, "trajectory.max_abs_diff")?,
            final_theta: same_number(reports, "trajectory.final_theta")?,
            final_z: same_number(reports, "trajectory.final_z")?,
            fmpy_final_theta: same_number(fmpys, "final_theta")?,
            fmpy_final_z: same_number(fmpys, "final_z")?,
            fmpy_version: fmpys
                .first()
                .and_then(|f| f["fmpy_version"].as_str())
                .unwrap_or("?")
                .to_string(),
        })
    }
}

/// The FMPy loop must compute cosim's trajectory, or its time means nothing.
fn check_fmpy_trajectory(f: &Figures) -> Result {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12;
    if close(f.final_theta, f.fmpy_final_theta) && close(f.final_z, f.fmpy_final_z) {
        Ok(())
    } else {
        Err(format!(
            "the FMPy loop ends at theta = {}, z = {}, cosim at theta = {}, z = {}: they do not run the same loop",
            f.fmpy_final_theta, f.fmpy_final_z, f.final_theta, f.final_z
        ))
    }
}

fn print_table(
    options: &Options,
    f: &Figures,
    children: &[ChildRun],
    load: (Option<f64>, Option<f64>),
) {
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load_text = |l: Option<f64>| l.map_or_else(|| "?".to_string(), |l| format!("{l:.2}"));
    println!();
    println!(
        "cargo xtask bench: the default scenario (nonlinear law, theta0 = 1 rad, 20 ms steps, 10 s = {} points)",
        f.points
    );
    println!(
        "{cpus} CPUs, 1-min load average {} before, {} after; {} rounds of cosim bench ({} runs after {} warm-up, the ways interleaved, then as many back to back) then FMPy {} ({} runs after {} warm-up), runs pooled; {} cosim run children",
        load_text(load.0),
        load_text(load.1),
        options.rounds,
        options.runs,
        f.warmup,
        f.fmpy_version,
        options.fmpy_runs,
        f.fmpy_warmup,
        children.len()
    );
    println!();

    let cosim_wall = Timing::of_seconds(children.iter().map(|c| c.wall.as_secs_f64()).collect());
    println!("{:<58} {:>10} {:>10}", "time per 10 s run", "median", "min");
    for (label, t) in [
        (
            "1. FMI + MCAP: cosim through the FMUs, MCAP in memory",
            f.fmi_mcap,
        ),
        ("1p. the same, protobuf messages", f.fmi_protobuf),
        ("2. FMI: cosim through the FMUs, no logging", f.fmi),
        (
            "   of which the 501 points (exchange + step)",
            f.fmi_stepping,
        ),
        ("2'. the same through the FMI 3.0 builds", f.fmi3),
        ("3. direct: pendulum-model in-process, no FMI", f.direct),
        (
            "4. FMPy: FMU2Slave loop on the same FMUs, no logging",
            f.fmpy,
        ),
        (
            "2. FMI, back to back (blocks of consecutive runs)",
            f.fmi_back_to_back,
        ),
        (
            "3. direct, back to back (blocks of consecutive runs)",
            f.direct_back_to_back,
        ),
        ("whole run: load both FMUs + 2., in-process", f.whole_run),
        ("whole run + MCAP file", f.whole_run_mcap),
        ("`cosim run` child process (default scenario)", cosim_wall),
        (
            "MCAP observer alone, one run's messages, JSON",
            f.observer_json,
        ),
        ("  bare mcap crate loop, the same bytes", f.bare_mcap_json),
        ("MCAP observer alone, protobuf", f.observer_protobuf),
        (
            "  bare mcap crate loop, the same bytes",
            f.bare_mcap_protobuf,
        ),
    ] {
        println!(
            "{label:<58} {:>10} {:>10}",
            format_duration(t.median_s),
            format_duration(t.min_s)
        );
    }
    println!();

    let ratio = |a: Timing, b: Timing| (a.median_s / b.median_s, a.min_s / b.min_s);
    println!(
        "{:<58} {:>10} {:>10} {:>9}  verdict",
        "figure", "medians", "minima", "target"
    );
    for (label, over, under, target) in [
        ("FMI / direct (2. / 3.)", f.fmi, f.direct, FMI_OVER_DIRECT),
        (
            "  the 501 points alone / direct",
            f.fmi_stepping,
            f.direct,
            FMI_OVER_DIRECT,
        ),
        (
            "FMI / direct, back to back",
            f.fmi_back_to_back,
            f.direct_back_to_back,
            FMI_OVER_DIRECT,
        ),
        (
            "logged with protobuf / unlogged (1p. / 2.)",
            f.fmi_protobuf,
            f.fmi,
            PROTOBUF_OVER_FMI,
        ),
        (
            "MCAP observer / bare mcap loop, JSON",
            f.observer_json,
            f.bare_mcap_json,
            OBSERVER_OVER_BARE_MCAP,
        ),
        (
            "MCAP observer / bare mcap loop, protobuf",
            f.observer_protobuf,
            f.bare_mcap_protobuf,
            OBSERVER_OVER_BARE_MCAP,
        ),
        (
            "FMI 3.0 builds / FMI 2.0 builds (2'. / 2.)",
            f.fmi3,
            f.fmi,
            FMI3_OVER_FMI2,
        ),
    ] {
        let target = Some(Target::AtMost(target));
        println!("{}", ratio_line(label, over, under, 2, target));
    }
    for (label, (median, min)) in [
        (
            "MCAP adds, loop: 1. vs 2. (JSON; no target)",
            ratio(f.fmi_mcap, f.fmi),
        ),
        (
            "MCAP adds, whole run: + MCAP file vs none (no target)",
            ratio(f.whole_run_mcap, f.whole_run),
        ),
    ] {
        println!(
            "{label:<58} {:>10} {:>10}",
            format_percent(median - 1.0),
            format_percent(min - 1.0),
        );
    }
    let target = Some(Target::AtLeast(FMPY_OVER_FMI));
    println!(
        "{}",
        ratio_line("FMPy / FMI (4. / 2.)", f.fmpy, f.fmi, 1, target)
    );
    let peak = children.iter().map(|c| c.max_rss_bytes).max().unwrap_or(0);
    // Megabytes of 10^6 bytes: the stricter reading of "30 MB".
    let mb = |bytes: u64| bytes as f64 / 1e6;
    if peak > 0 {
        println!(
            "{:<58} {:>10} {:>10} {:>9}  {}",
            format!("`cosim run` peak RSS (largest of {})", children.len()),
            format!("{:.1} MB", mb(peak)),
            "",
            format!("<= {PEAK_RSS_MB:.0} MB"),
            verdict(mb(peak) <= PEAK_RSS_MB)
        );
    } else {
        println!("`cosim run` peak RSS: not measured on this platform");
    }
    println!();
    println!(
        "checks: direct vs FMI trajectory {} (max |diff| {:e}); the FMPy loop ends where cosim does (theta = {:e} rad); MCAP of one run: {} bytes with JSON, {} bytes with protobuf, {} messages, the same bytes in every run; the bare mcap loop writes the observer's bytes exactly",
        if f.bit_identical {
            "bit-identical"
        } else {
            "within 1e-12"
        },
        f.max_abs_diff,
        f.final_theta,
        f.mcap_bytes,
        f.mcap_bytes_protobuf,
        f.messages
    );
    let floor = children.iter().map(|c| c.floor_bytes).max().unwrap_or(0);
    if peak > 0 {
        println!(
            "peak RSS: wait4 on each `cosim run`, started by a helper whose own peak ({:.1} MB) is the floor under the figure{}",
            mb(floor),
            if peak <= floor {
                "; the figure is that floor, so the true peak is lower"
            } else {
                ""
            }
        );
    }
}
