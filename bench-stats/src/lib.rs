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

/// A target a ratio is held to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// At most this.
    AtMost(f64),
    /// At least this.
    AtLeast(f64),
}

/// One figure of a benchmark table: `label`, the ratio of `over`'s median to
/// `under`'s and of their minima (`decimals` decimals), and where there is a
/// `target`, it and whether the ratio of the medians meets it.
pub fn ratio_line(
    label: &str,
    over: Timing,
    under: Timing,
    decimals: usize,
    target: Option<Target>,
) -> String {
    let median = over.median_s / under.median_s;
    let line = format!(
        "{label:<58} {:>10} {:>10}",
        format!("{median:.decimals$}x"),
        format!("{:.decimals$}x", over.min_s / under.min_s),
    );
    let (bound, pass) = match target {
        None => return line,
        Some(Target::AtMost(limit)) => (format!("<= {limit}x"), median <= limit),
        Some(Target::AtLeast(limit)) => (format!(">= {limit}x"), median >= limit),
    };
    format!("{line} {bound:>9}  {}", verdict(pass))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(median_s: f64, min_s: f64) -> Timing {
        Timing {
            median_s,
            min_s,
            runs: 3,
        }
    }

    #[test]
    fn a_ratio_line_has_both_ratios_and_the_verdict_of_the_medians() {
        let (over, under) = (timing(3.0, 1.0), timing(2.0, 1.0));
        let line = ratio_line("a / b", over, under, 2, Some(Target::AtMost(1.3)));
        assert_eq!(
            line,
            format!(
                "{:<58} {:>10} {:>10} {:>9}  FAIL",
                "a / b", "1.50x", "1.00x", "<= 1.3x"
            )
        );
        let line = ratio_line("a / b", over, under, 1, Some(Target::AtLeast(1.5)));
        assert!(
            line.ends_with("  1.5x       1.0x   >= 1.5x  PASS"),
            "{line:?}"
        );
        let line = ratio_line("a / b", over, under, 2, None);
        assert_eq!(
            line,
            format!("{:<58} {:>10} {:>10}", "a / b", "1.50x", "1.00x")
        );
    }
}
