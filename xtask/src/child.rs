//! A child process measured from spawn to exit: its wall time and its peak resident
//! set size, for `cargo xtask bench` (the `cosim run` children) and its single-FMU
//! runs alike.
//!
//! Linux starts a child's `ru_maxrss` at its parent's resident size when the child
//! calls `exec` (a process that forks from a 13 MB parent reports at least 13 MB),
//! and xtask itself is larger than `cosim run`. So a measured command is started by a
//! fresh copy of xtask in a small helper mode (`xtask bench -- COMMAND...`, see
//! [`peak_rss_helper`]), which reports the child's figure together with its own peak,
//! the floor under it; [`measure_child`] starts that helper and reads its report.
//!
//! The `unsafe` FFI of xtask (`wait4`, `getrusage`) is in this module.

use std::ffi::OsString;
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use bench_stats::Timing;
use serde_json::Value;

use super::Result;

/// One measured child: wall time and peak resident set size, and the peak of the
/// helper that started it (the floor under the child's figure).
pub(crate) struct ChildRun {
    pub(crate) wall: Duration,
    pub(crate) max_rss_bytes: u64,
    pub(crate) floor_bytes: u64,
}

/// The helper mode, `xtask bench -- COMMAND...`: runs COMMAND as a child (stdout
/// discarded, stderr shown) and prints one JSON object: its exit code, wall time,
/// peak resident set size from `wait4`, and this helper's own peak just before the
/// spawn (`floor_bytes`: the child's figure cannot be lower).
pub fn peak_rss_helper(command: &[String]) -> Result {
    let (program, args) = command
        .split_first()
        .ok_or_else(|| "no command to measure".to_string())?;
    let floor_bytes = own_peak_rss_bytes();
    let started = Instant::now();
    let child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("cannot start {program}: {e}"))?;
    let (status, max_rss_bytes) = wait_with_max_rss(child)?;
    let wall = started.elapsed();
    println!(
        "{}",
        serde_json::json!({
            "success": status.success(),
            "status": status.to_string(),
            "wall_s": wall.as_secs_f64(),
            "max_rss_bytes": max_rss_bytes,
            "floor_bytes": floor_bytes,
        })
    );
    Ok(())
}

/// Runs `cmd` with stderr shown and parses its stdout as one JSON value.
pub(crate) fn json_output(cmd: &mut Command, what: &str) -> Result<Value> {
    let output = cmd
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("{what}: cannot start {:?}: {e}", cmd.get_program()))?;
    if !output.status.success() {
        return Err(format!("{what} failed ({})", output.status));
    }
    serde_json::from_slice(&output.stdout)
        .map_err(|e| format!("{what} printed no JSON object ({e})"))
}

/// Runs `command` as a child of a fresh xtask in its helper mode: its wall time from
/// spawn to exit and its peak resident set size. Fails if the command fails.
pub(crate) fn measure_child(command: &[OsString], root: &Path, what: &str) -> Result<ChildRun> {
    let xtask = std::env::current_exe().map_err(|e| format!("cannot find xtask itself: {e}"))?;
    let measured = json_output(
        Command::new(xtask)
            .args(["bench", "--"])
            .args(command)
            .current_dir(root),
        &format!("measuring {what}"),
    )?;
    if measured["success"] != true {
        return Err(format!("{what} failed ({})", measured["status"]));
    }
    let bytes = |key: &str| {
        measured[key]
            .as_u64()
            .ok_or_else(|| format!("the helper reported no `{key}`"))
    };
    Ok(ChildRun {
        wall: Duration::from_secs_f64(measured["wall_s"].as_f64().unwrap_or(f64::NAN)),
        max_rss_bytes: bytes("max_rss_bytes")?,
        floor_bytes: bytes("floor_bytes")?,
    })
}

/// `ru_maxrss` is in kilobytes on Linux and the BSDs, in bytes on macOS.
#[cfg(unix)]
fn max_rss_bytes(usage: &libc::rusage) -> u64 {
    let value = u64::try_from(usage.ru_maxrss).unwrap_or(0);
    if cfg!(target_os = "macos") {
        value
    } else {
        value * 1024
    }
}

/// Waits for `child` with `wait4`, which returns the resource usage of that child
/// alone (`RUSAGE_CHILDREN` would mix in every child waited for so far: cargo,
/// Python). Returns its exit status and peak resident set size in bytes.
#[cfg(unix)]
fn wait_with_max_rss(child: std::process::Child) -> Result<(ExitStatus, u64)> {
    use std::os::unix::process::ExitStatusExt;
    let pid = libc::pid_t::try_from(child.id()).map_err(|e| format!("child pid: {e}"))?;
    let mut status: libc::c_int = 0;
    // SAFETY: `rusage` is plain data, so all-zero is a valid value.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: `status` and `usage` are valid for writes; `pid` is our own child,
        // not yet waited for (std's `Child` only waits when asked to).
        let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
        if reaped == pid {
            break;
        }
        let error = std::io::Error::last_os_error();
        if error.kind() != std::io::ErrorKind::Interrupted {
            return Err(format!("wait4 on cosim run: {error}"));
        }
    }
    Ok((ExitStatus::from_raw(status), max_rss_bytes(&usage)))
}

#[cfg(not(unix))]
fn wait_with_max_rss(mut child: std::process::Child) -> Result<(ExitStatus, u64)> {
    let status = child
        .wait()
        .map_err(|e| format!("waiting for cosim run: {e}"))?;
    Ok((status, 0))
}

/// The peak resident set size of this process's own memory, bytes: `VmHWM` where
/// `/proc` has it (`getrusage(RUSAGE_SELF)` would include the floor inherited from
/// whoever started us), else `getrusage`.
fn own_peak_rss_bytes() -> u64 {
    let from_proc = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
            let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kb * 1024)
        });
    from_proc.unwrap_or_else(getrusage_self_max_rss)
}

#[cfg(unix)]
fn getrusage_self_max_rss() -> u64 {
    // SAFETY: `rusage` is plain data; `getrusage` only writes into it.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: a valid pointer to a `rusage`.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } == 0 {
        max_rss_bytes(&usage)
    } else {
        0
    }
}

#[cfg(not(unix))]
fn getrusage_self_max_rss() -> u64 {
    0
}

/// One kind of run: a label and its command line (the program first).
pub(crate) struct Case {
    pub(crate) label: &'static str,
    pub(crate) command: Vec<OsString>,
    pub(crate) runs: Vec<ChildRun>,
}

impl Case {
    pub(crate) fn timing(&self) -> Timing {
        Timing::of_seconds(self.runs.iter().map(|r| r.wall.as_secs_f64()).collect())
    }

    /// The largest peak resident set size of its runs, MB.
    pub(crate) fn peak_mb(&self) -> f64 {
        self.runs.iter().map(|r| r.max_rss_bytes).max().unwrap_or(0) as f64 / 1e6
    }
}

/// A command line from its parts.
pub(crate) fn os(parts: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<OsString> {
    parts.iter().map(|p| p.as_ref().to_owned()).collect()
}

impl Case {
    /// A case not yet run.
    pub(crate) fn new(label: &'static str, command: Vec<OsString>) -> Case {
        Case {
            label,
            command,
            runs: Vec::new(),
        }
    }
}

/// Runs every case once per round, in an order that alternates from round to round.
pub(crate) fn run_rounds(cases: &mut [Case], rounds: usize, root: &Path) -> Result {
    for round in 1..=rounds {
        let mut order: Vec<usize> = (0..cases.len()).collect();
        if round % 2 == 0 {
            order.reverse();
        }
        for i in order {
            eprintln!("==> round {round}/{rounds}: {}", cases[i].label);
            let run = measure_child(&cases[i].command, root, cases[i].label)?;
            cases[i].runs.push(run);
        }
    }
    Ok(())
}

/// Prints one line per case: its label, median and minimum wall time.
pub(crate) fn print_timings(cases: &[Case]) {
    for case in cases {
        let t = case.timing();
        println!(
            "{:<58} {:>10} {:>10}",
            case.label,
            bench_stats::format_duration(t.median_s),
            bench_stats::format_duration(t.min_s)
        );
    }
}

/// Prints [`bench_stats::ratio_line`] of the timings of two cases.
pub(crate) fn print_ratio(
    label: &str,
    over: &Case,
    under: &Case,
    decimals: usize,
    target: Option<bench_stats::Target>,
) {
    let line = bench_stats::ratio_line(label, over.timing(), under.timing(), decimals, target);
    println!("{line}");
}
