//! `report`: regenerates `report/REPORT.md` and `report/figures/*.svg` (and `*.png`) through the
//! FMUs (run by `cargo xtask reproduce`, which packages the FMUs first).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;

/// Regenerate the reproduction report of An and Choi (1995) through the FMUs.
#[derive(Parser)]
#[command(name = "report")]
struct Cli {
    /// The workspace root; the FMUs are read from ROOT/target/fmu/.
    #[arg(long)]
    root: Option<PathBuf>,
    /// Where to write REPORT.md and figures/ [default: ROOT/report].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads [default: all cores]; the results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Only compare with the files in the output directory; exit 1 if they differ.
    #[arg(long)]
    check: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    quiet: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let root = cli.root.unwrap_or_else(report::workspace_root);
    let out = cli.out.unwrap_or_else(|| root.join("report"));
    let mut options = report::Options::new(root);
    options.threads = cli.threads;
    options.verbose = !cli.quiet;
    let start = Instant::now();
    let generated = match report::generate(&options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if cli.check {
        return match generated.differences(&out) {
            Ok(d) if d.is_empty() => {
                if !cli.quiet {
                    eprintln!("report: {} is up to date", out.display());
                }
                ExitCode::SUCCESS
            }
            Ok(d) => {
                for line in d {
                    eprintln!("stale: {line}");
                }
                ExitCode::FAILURE
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    if let Err(e) = generated.write(&out) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    if !cli.quiet {
        eprintln!(
            "report: wrote {} and {} figures in {:.1} s",
            out.join(report::REPORT_FILE).display(),
            generated.figures.len(),
            start.elapsed().as_secs_f64()
        );
    }
    ExitCode::SUCCESS
}
