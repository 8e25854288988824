//! The statistics, formatting and targets of the project's benchmarks, shared by
//! `cosim bench` (in the `an-choi` study crate) and `cargo xtask bench`, which pools
//! the samples of several `cosim bench` runs and adds FMPy, memory and grid figures.
//! A crate of its own so that `xtask` needs neither the master nor the study to
//! build: it only runs their binaries.

use std::time::Duration;

use serde::Serialize;

/// Targets the figures are held against.
pub mod targets {
    /// FMI path over the direct path, at most.
    pub const FMI_OVER_DIRECT: f64 = 1.2;
    /// A run logged with the binary (protobuf) encoding over the run without
    /// logging, at most.
    pub const PROTOBUF_OVER_FMI: f64 = 2.0;
    /// The MCAP observer over a bare `mcap` crate loop writing the same bytes with
    /// the same options, at most.
    pub const OBSERVER_OVER_BARE_MCAP: f64 = 1.25;
    /// The closed loop through the FMI 3.0 builds over the FMI 2.0 builds, at most.
    pub const FMI3_OVER_FMI2: f64 = 1.05;
}

/// The spread of one measurement, seconds per 10 s run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Median.
    pub median_s: f64,
    /// Fastest.
    pub min_s: f64,
    /// Repetitions.
    pub runs: usize,
}

impl Timing {
    /// The median and minimum of `samples` (NaN when there are none).
    pub fn of(samples: &[Duration]) -> Timing {
        Timing::of_seconds(samples.iter().map(Duration::as_secs_f64).collect())
    }

    /// The median and minimum of `samples`, seconds (NaN when there are none).
    pub fn of_seconds(mut samples: Vec<f64>) -> Timing {
        samples.sort_by(f64::total_cmp);
        Timing {
            median_s: median(&samples),
            min_s: samples.first().copied().unwrap_or(f64::NAN),
            runs: samples.len(),
        }
    }
}

/// The median of `sorted` (ascending), NaN when it is empty.
pub fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    }
}

/// `PASS` or `FAIL`.
pub fn verdict(pass: bool) -> &'static str {
    if pass { "PASS" } else { "FAIL" }
}

/// Seconds as `0.742 ms` or `12.3 ms`.
pub fn format_duration(seconds: f64) -> String {
    let ms = seconds * 1e3;
    if ms < 10.0 {
        format!("{ms:.3} ms")
    } else if ms < 1000.0 {
        format!("{ms:.1} ms")
    } else {
        format!("{seconds:.2} s")
    }
}

/// A fraction as `+12.3%`.
pub fn format_percent(fraction: f64) -> String {
    format!("{:+.1}%", fraction * 100.0)
}
