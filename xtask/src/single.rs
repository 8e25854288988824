//! The single-FMU runs of `cargo xtask bench`: `cosim run MODEL.fmu` on the Modelica
//! Reference FMUs against FMPy's `simulate_fmu` on the same FMU, each a whole process
//! from spawn to exit.
//!
//! **Input files.** A CSV of 1 000 000 rows (the time every millisecond over 1000 s,
//! `Float64_continuous_input` and `Float32_continuous_input`, no events) drives the FMI
//! 3.0 Feedthrough at a 1 ms step, 1 000 001 points, through
//! - `cosim run Feedthrough.fmu --input-file FILE --no-mcap` (the file read as the run
//!   advances);
//! - the same run with constant inputs, given by a file of two rows of the same values
//!   (what reading a million rows is measured against, target: at most 1.3 times it),
//!   and with no file at all (the inputs keep their start values and are never set);
//! - the same run with a file of 1 000 rows (one a second, interpolated), for the peak
//!   memory: a run's memory must not grow with its file's length (the two within
//!   10 MB);
//! - FMPy 0.3.32's `simulate_fmu(input=read_csv(FILE))` with `output_interval` 1 ms
//!   (`tests/python/bench_fmpy_run.py`).
//!
//! No MCAP is written: its cost depends on how well the values compress (a constant
//! input compresses to nothing), not on how they were read.
//!
//! The runs of a round follow each other in an order that alternates from round to
//! round; each is started by a fresh xtask in its helper mode, which reports its wall
//! time and peak resident set size ([`super::child::measure_child`]).

use std::fmt::Write as _;
use std::path::Path;

use bench_stats::verdict;

use super::Result;
use bench_stats::Target;

use super::child::{Case, os, print_ratio, print_timings, run_rounds};

/// The input file's handling over the same run with constant inputs.
const INPUT_OVER_CONSTANT: f64 = 1.3;
/// Peak memory with the long file minus with the short one, MB.
const MEMORY_GROWTH_MB: f64 = 10.0;

const ROWS_LONG: usize = 1_000_000;
const ROWS_SHORT: usize = 1_000;
const STOP_S: &str = "1000";
const STEP_S: &str = "0.001";

/// Writes the input file of `rows` rows over 1000 s: the time, then
/// `Float64_continuous_input = sin t` and `Float32_continuous_input = cos t`, or, when
/// `constant`, 0.5 and 0.25 throughout.
fn write_input_file(path: &Path, rows: usize, constant: bool) -> Result {
    let mut text = String::with_capacity(rows * 32);
    text.push_str("time,Float64_continuous_input,Float32_continuous_input\n");
    for i in 0..rows {
        let t = i as f64 * 1000.0 / (rows.max(2) - 1) as f64;
        if constant {
            let _ = writeln!(text, "{t},0.5,0.25");
        } else {
            let _ = writeln!(text, "{t},{:.9},{:.6}", t.sin(), t.cos());
        }
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Runs the single-FMU benchmark for `rounds` rounds and prints its table (0: skip).
pub fn single_fmu_benchmark(cosim: &Path, python: &Path, root: &Path, rounds: usize) -> Result {
    if rounds == 0 {
        return Ok(());
    }
    let feedthrough = root
        .join("..")
        .join("shared")
        .join("reference-fmus")
        .join("fmi3")
        .join("Feedthrough.fmu");
    if !feedthrough.is_file() {
        return Err(format!(
            "{} is missing: the Reference FMUs belong beside the checkout",
            feedthrough.display()
        ));
    }
    let dir = std::env::temp_dir().join(format!("cosim-single-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let result = (|| {
        let (long, short, flat) = (
            dir.join("long.csv"),
            dir.join("short.csv"),
            dir.join("constant.csv"),
        );
        eprintln!("==> writing input files of {ROWS_LONG}, {ROWS_SHORT} and 2 rows");
        write_input_file(&long, ROWS_LONG, false)?;
        write_input_file(&short, ROWS_SHORT, false)?;
        write_input_file(&flat, 2, true)?;
        let cosim_run = |extra: &[&dyn AsRef<std::ffi::OsStr>]| {
            let mut command = os(&[
                &cosim,
                &"run",
                &feedthrough,
                &"--stop-time",
                &STOP_S,
                &"--step",
                &STEP_S,
                &"--no-mcap",
            ]);
            command.extend(os(extra));
            command
        };
        let mut cases = vec![
            Case::new(
                "cosim, input file of 1 000 000 rows",
                cosim_run(&[&"--input-file", &long]),
            ),
            Case::new(
                "cosim, constant inputs: a file of 2 rows",
                cosim_run(&[&"--input-file", &flat]),
            ),
            Case::new("cosim, no input file (inputs never set)", cosim_run(&[])),
            Case::new(
                "cosim, input file of 1 000 rows",
                cosim_run(&[&"--input-file", &short]),
            ),
            Case::new(
                "FMPy simulate_fmu(input=...), 1 000 000 rows",
                os(&[
                    &python,
                    &root.join("tests").join("python").join("bench_fmpy_run.py"),
                    &feedthrough,
                    &"--stop-time",
                    &STOP_S,
                    &"--output-interval",
                    &STEP_S,
                    &"--input-file",
                    &long,
                ]),
            ),
        ];
        run_rounds(&mut cases, rounds, root)?;
        print_table(&cases, rounds);
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn print_table(cases: &[Case], rounds: usize) {
    let [long, constant, unset, short, fmpy] = cases else {
        return;
    };
    println!();
    println!(
        "single-FMU runs: Reference FMU Feedthrough (FMI 3.0), {} points at {STEP_S} s, whole processes from spawn to exit, {rounds} rounds",
        ROWS_LONG + 1
    );
    println!(
        "{:<58} {:>10} {:>10} {:>9}  verdict",
        "", "medians", "minima", "target"
    );
    print_timings(cases);
    print_ratio(
        "1 000 000 rows / constant inputs",
        long,
        constant,
        2,
        Some(Target::AtMost(INPUT_OVER_CONSTANT)),
    );
    print_ratio("1 000 000 rows / no input file", long, unset, 2, None);
    print_ratio("FMPy / cosim, the same file", fmpy, long, 1, None);
    let growth = long.peak_mb() - short.peak_mb();
    println!(
        "{:<58} {:>10} {:>10} {:>9}  {}",
        "peak RSS: 1 000 rows, 1 000 000 rows (MB)",
        format!("{:.1}", short.peak_mb()),
        format!("{:.1}", long.peak_mb()),
        format!("+{MEMORY_GROWTH_MB} MB"),
        verdict(growth <= MEMORY_GROWTH_MB)
    );
}
