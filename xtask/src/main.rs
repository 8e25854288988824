//! `cargo xtask`: the project's automation, in Rust so that it runs wherever cargo does.
//!
//! - `cargo xtask fmus`: build both FMU libraries in release mode and package them as
//!   `target/fmu/InvertedPendulum.fmu` and `target/fmu/NonlinearController.fmu`.
//! - `cargo xtask dist`: build every FMU library for Linux x86-64 and, cross-compiled,
//!   for Windows x86-64, and package the multi-platform archives into `target/dist/fmi2/`
//!   and `target/dist/fmi3/` (see [`cross`](mod@cross) for the toolchain, which it
//!   installs when missing).
//! - `cargo xtask run [ARGS]...`: package the FMUs, then `cosim run ARGS` (the default
//!   scenario when no arguments are given).
//! - `cargo xtask test`: every check and test of the project, Python included; it
//!   creates `.venv` with the pinned Python tools first, and runs `dist` and the tests of
//!   the Windows build under Wine.
//! - `cargo xtask reproduce [ARGS]...`: package the FMUs, then regenerate
//!   `report/REPORT.md` and `report/figures/` through them (`report ARGS`; `--check`
//!   only compares).
//! - `cargo xtask bench`: build release, package the FMUs, run `cosim bench`, the FMPy
//!   loop and `cosim run` (peak memory), the grid sweep and the modelDescription
//!   scale benchmark, and print every ratio in tables (see [`bench`](mod@bench)).
//! - `cargo xtask crosscheck`: package the FMUs, then write the FMI cross-check files
//!   of each (FMU, inputs, reference result, options, ReadMe) under
//!   `target/cross-check/` (the `crosscheck-files` binary of the `an-choi` crate).
//!
//! xtask depends on neither the master nor the study: it builds and runs their
//! binaries, so that the first `cargo xtask` on a fresh clone does not compile their
//! libraries in debug only to build them again in release.

mod bench;
mod child;
mod cross;
mod model_exchange;
mod scale;
mod single;

use clap::{Parser, Subcommand};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "Build, package and test the An & Choi FMUs"
)]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Build both FMUs in release mode and package them into target/fmu/.
    Fmus,
    /// Build every FMU for Linux x86-64 and Windows x86-64 and package them into
    /// target/dist/fmi2/ and target/dist/fmi3/ (installs the cross toolchain if missing).
    Dist,
    /// Package the FMUs, then run `cosim run` with the given arguments.
    Run {
        /// Arguments passed to `cosim run` (none: the built-in default scenario).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Run every check and test: fmt, clippy, docs, Rust tests, the Windows build's
    /// tests under Wine, Python tests.
    Test,
    /// Package the FMUs, then regenerate report/REPORT.md and its figures through them.
    Reproduce {
        /// Arguments passed to the `report` binary (`--check` only compares).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Build release, package the FMUs, and measure: `cosim bench`, the FMPy loop and
    /// the peak memory of `cosim run`; print every ratio in one table.
    Bench {
        #[command(flatten)]
        options: bench::Options,
        /// Helper mode, used by the benchmark itself: run COMMAND as a child and print
        /// its peak memory as JSON.
        #[arg(last = true, hide = true, value_name = "COMMAND")]
        measure: Vec<String>,
    },
    /// Package the FMUs and write their FMI cross-check files into target/cross-check/.
    Crosscheck,
}

/// An FMU this workspace builds: the cargo packages of its FMI 2.0 and FMI 3.0
/// libraries, its file-writer binary, and the modelIdentifier that names the binary
/// inside the archive.
struct FmuCrate {
    package: &'static str,
    lib_name: &'static str,
    fmi3_package: &'static str,
    fmi3_lib_name: &'static str,
    files_bin: &'static str,
    model_identifier: &'static str,
}

/// One standard's archives: where `cargo xtask fmus` puts them (under `target/fmu`)
/// and `cargo xtask dist` (under `target/dist`), the file writer's flag for the
/// standard, and where each platform's binary sits inside the archive (the standards
/// name the platforms differently).
struct Layout {
    fmu_dir: &'static str,
    dist_dir: &'static str,
    writer_flag: Option<&'static str>,
    linux_binaries: &'static str,
    windows_binaries: &'static str,
}

const FMI2: Layout = Layout {
    fmu_dir: "",
    dist_dir: "fmi2",
    writer_flag: None,
    linux_binaries: "binaries/linux64",
    windows_binaries: "binaries/win64",
};

const FMI3: Layout = Layout {
    fmu_dir: "fmi3",
    dist_dir: "fmi3",
    writer_flag: Some("--fmi3"),
    linux_binaries: "binaries/x86_64-linux",
    windows_binaries: "binaries/x86_64-windows",
};

const LAYOUTS: [Layout; 2] = [FMI2, FMI3];

const FMUS: [FmuCrate; 2] = [
    FmuCrate {
        package: "plant-fmu",
        lib_name: "plant_fmu",
        fmi3_package: "plant-fmu3",
        fmi3_lib_name: "plant_fmu3",
        files_bin: "inverted-pendulum-files",
        model_identifier: "InvertedPendulum",
    },
    FmuCrate {
        package: "controller-fmu",
        lib_name: "controller_fmu",
        fmi3_package: "controller-fmu3",
        fmi3_lib_name: "controller_fmu3",
        files_bin: "nonlinear-controller-files",
        model_identifier: "NonlinearController",
    },
];

type Result<T = ()> = std::result::Result<T, String>;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Task::Fmus => package_fmus().map(|paths| print_fmu_usage(&paths)),
        Task::Dist => cross::Toolchain::ensure()
            .and_then(|toolchain| dist(&toolchain))
            .map(|paths| print_dist_usage(&paths)),
        Task::Run { args } => package_fmus().and_then(|_| run_cosim(&args)),
        Task::Test => run_all_tests(),
        Task::Reproduce { args } => package_fmus().and_then(|_| run_report(&args)),
        Task::Bench { measure, .. } if !measure.is_empty() => child::peak_rss_helper(&measure),
        Task::Bench { options, .. } => bench::bench(&options),
        Task::Crosscheck => package_fmus().and_then(|paths| write_crosscheck_files(&paths)),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(workspace_root());
    cmd
}

fn run(cmd: &mut Command, what: &str) -> Result {
    eprintln!("==> {what}");
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: cannot start {:?}: {e}", cmd.get_program()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// The two libraries of one FMU for one platform, in the order of [`LAYOUTS`]: its
/// FMI 2.0 and FMI 3.0 builds.
type Libraries = [PathBuf; 2];

/// The built files of one FMU for Linux: its libraries and its file writer.
struct Artifacts {
    libraries: Libraries,
    writer: PathBuf,
}

/// Runs `cmd`, a cargo build of the FMU packages with `--message-format=json-...`, and
/// collects per FMU its two libraries (the files cargo names with `.{extension}`) and
/// its file writer, if the build made one.
fn collect_fmu_build(
    mut cmd: Command,
    what: &str,
    extension: &str,
) -> Result<Vec<(Libraries, Option<PathBuf>)>> {
    cmd.stdout(Stdio::piped());
    eprintln!("==> {what}");
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot start cargo: {e}"))?;
    let stdout = child.stdout.take().expect("piped stdout");
    let mut libraries = vec![None; FMUS.len()];
    let mut fmi3_libraries = vec![None; FMUS.len()];
    let mut writers = vec![None; FMUS.len()];
    let suffix = format!(".{extension}");
    for line in BufReader::new(stdout).lines() {
        let line = line.map_err(|e| format!("reading cargo's output: {e}"))?;
        let Ok(message) = serde_json::from_str::<serde_json::Value>(&line) else {
            continue;
        };
        if message["reason"] != "compiler-artifact" {
            continue;
        }
        let target_name = message["target"]["name"].as_str().unwrap_or_default();
        let library = || {
            message["filenames"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|f| f.as_str())
                .find(|f| f.ends_with(&suffix))
                .map(PathBuf::from)
        };
        for (i, fmu) in FMUS.iter().enumerate() {
            if target_name == fmu.lib_name {
                libraries[i] = library();
            } else if target_name == fmu.fmi3_lib_name {
                fmi3_libraries[i] = library();
            } else if target_name == fmu.files_bin {
                writers[i] = message["executable"].as_str().map(PathBuf::from);
            }
        }
    }
    let status = child
        .wait()
        .map_err(|e| format!("waiting for cargo: {e}"))?;
    if !status.success() {
        return Err(format!("{what} failed ({status})"));
    }
    FMUS.iter()
        .enumerate()
        .map(|(i, fmu)| {
            let library = |found: &Option<PathBuf>, package: &str| {
                found
                    .clone()
                    .ok_or_else(|| format!("cargo built no {suffix} library for {package}"))
            };
            Ok((
                [
                    library(&libraries[i], fmu.package)?,
                    library(&fmi3_libraries[i], fmu.fmi3_package)?,
                ],
                writers[i].clone(),
            ))
        })
        .collect()
}

/// The `--package` arguments of every FMU library.
fn fmu_package_args(cmd: &mut Command) {
    for fmu in &FMUS {
        cmd.args(["--package", fmu.package, "--package", fmu.fmi3_package]);
    }
}

/// Builds the FMU libraries (both standards) and file writers in release mode, in one
/// cargo run; returns their paths per FMU.
fn build_fmu_artifacts() -> Result<Vec<Artifacts>> {
    let mut cmd = cargo();
    cmd.args([
        "build",
        "--release",
        "--message-format=json-render-diagnostics",
    ]);
    fmu_package_args(&mut cmd);
    cmd.args(["--lib", "--bins"]);
    collect_fmu_build(cmd, "building the FMU libraries (release)", "so")?
        .into_iter()
        .zip(&FMUS)
        .map(|((libraries, writer), fmu)| {
            Ok(Artifacts {
                libraries,
                writer: writer
                    .ok_or_else(|| format!("cargo built no {} executable", fmu.files_bin))?,
            })
        })
        .collect()
}

/// Cross-builds the FMU libraries (both standards) for Windows x86-64 in release mode,
/// with the release profile the Linux build uses; returns the DLLs per FMU.
fn build_windows_libraries(toolchain: &cross::Toolchain) -> Result<Vec<Libraries>> {
    let mut cmd = toolchain.cargo("build");
    cmd.args(["--release", "--message-format=json-render-diagnostics"]);
    fmu_package_args(&mut cmd);
    cmd.arg("--lib");
    Ok(collect_fmu_build(
        cmd,
        &format!(
            "cross-building the FMU libraries for Windows ({}, release, into target/cross)",
            cross::WINDOWS_TARGET
        ),
        "dll",
    )?
    .into_iter()
    .map(|(libraries, _)| libraries)
    .collect())
}

/// Builds `cosim` in release mode and returns the path of the executable.
fn build_cosim() -> Result<PathBuf> {
    eprintln!("==> building cosim (release)");
    let output = cargo()
        .args([
            "build",
            "--release",
            "--package",
            "cosim",
            "--bin",
            "cosim",
            "--message-format=json-render-diagnostics",
        ])
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot start cargo: {e}"))?;
    if !output.status.success() {
        return Err(format!("building cosim failed ({})", output.status));
    }
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == "cosim")
        .find_map(|m| m["executable"].as_str().map(PathBuf::from))
        .ok_or_else(|| "cargo built no cosim executable".to_string())
}

/// Builds and packages both FMUs in both standards: `target/fmu/<id>.fmu` (FMI 2.0)
/// and `target/fmu/fmi3/<id>.fmu` (FMI 3.0). Returns the paths of the FMI 2.0 archives
/// (what the study's commands load); the FMI 3.0 ones are [`fmi3_fmu_paths`].
fn package_fmus() -> Result<Vec<PathBuf>> {
    let artifacts = build_fmu_artifacts()?;
    let out_dir = workspace_root().join("target").join("fmu");
    let mut fmu_paths = Vec::new();
    for (fmu, built) in FMUS.iter().zip(&artifacts) {
        for (layout, library) in LAYOUTS.iter().zip(&built.libraries) {
            let fmu_path = package_fmu(
                fmu,
                layout,
                &built.writer,
                &out_dir.join(layout.fmu_dir),
                &out_dir.join("staging").join(layout.fmu_dir),
                &[(layout.linux_binaries, library)],
            )?;
            if layout.writer_flag.is_none() {
                fmu_paths.push(fmu_path);
            }
        }
    }
    Ok(fmu_paths)
}

/// `cargo xtask dist`: builds every FMU for Linux x86-64 (the build `cargo xtask fmus`
/// makes) and for Windows x86-64 (cross-compiled with `toolchain`), and packages
/// `target/dist/fmi2/<id>.fmu` and `target/dist/fmi3/<id>.fmu` with both binaries.
/// Everything else in the archives is what `cargo xtask fmus` packages. Returns the
/// archives' paths.
fn dist(toolchain: &cross::Toolchain) -> Result<Vec<PathBuf>> {
    let started = std::time::Instant::now();
    let artifacts = build_fmu_artifacts()?;
    let windows = build_windows_libraries(toolchain)?;
    let out_dir = workspace_root().join("target").join("dist");
    let mut fmu_paths = Vec::new();
    for (standard, layout) in LAYOUTS.iter().enumerate() {
        for ((fmu, built), dlls) in FMUS.iter().zip(&artifacts).zip(&windows) {
            let (so, dll) = (&built.libraries[standard], &dlls[standard]);
            fmu_paths.push(package_fmu(
                fmu,
                layout,
                &built.writer,
                &out_dir.join(layout.dist_dir),
                &out_dir.join("staging").join(layout.dist_dir),
                &[(layout.linux_binaries, so), (layout.windows_binaries, dll)],
            )?);
        }
    }
    eprintln!(
        "==> cargo xtask dist: {} archives in {:.0?}",
        fmu_paths.len(),
        started.elapsed()
    );
    Ok(fmu_paths)
}

/// Writes one FMU's files in `layout`'s standard into `staging_root/<id>` with its file
/// writer, then the archive `archive_dir/<id>.fmu` with `binaries` (pairs of the folder
/// inside the archive and the library to put there).
fn package_fmu(
    fmu: &FmuCrate,
    layout: &Layout,
    writer: &Path,
    archive_dir: &Path,
    staging_root: &Path,
    binaries: &[(&str, &PathBuf)],
) -> Result<PathBuf> {
    let staging = staging_root.join(fmu.model_identifier);
    if staging.exists() {
        std::fs::remove_dir_all(&staging)
            .map_err(|e| format!("cannot clear {}: {e}", staging.display()))?;
    }
    run(
        Command::new(writer).args(layout.writer_flag).arg(&staging),
        &format!(
            "writing the {} modelDescription.xml{} and documentation",
            fmu.model_identifier,
            if layout.writer_flag.is_some() {
                " (FMI 3.0)"
            } else {
                ""
            }
        ),
    )?;
    std::fs::create_dir_all(archive_dir)
        .map_err(|e| format!("cannot create {}: {e}", archive_dir.display()))?;
    let fmu_path = archive_dir.join(format!("{}.fmu", fmu.model_identifier));
    write_fmu_archive(&fmu_path, &staging, binaries, fmu.model_identifier)?;
    Ok(fmu_path)
}

/// The FMI 3.0 archives [`package_fmus`] writes.
fn fmi3_fmu_paths() -> Vec<PathBuf> {
    let dir = workspace_root()
        .join("target")
        .join("fmu")
        .join(FMI3.fmu_dir);
    FMUS.iter()
        .map(|fmu| dir.join(format!("{}.fmu", fmu.model_identifier)))
        .collect()
}

/// Writes the `.fmu` zip: `modelDescription.xml`, `documentation/index.html` and, for
/// each of `binaries`, `<folder>/<modelIdentifier>.<extension>` (cargo names the
/// library `lib<crate>.so` or `<crate>.dll`). Entries carry a fixed timestamp so the
/// same build gives the same archive.
fn write_fmu_archive(
    fmu_path: &Path,
    staging: &Path,
    binaries: &[(&str, &PathBuf)],
    model_identifier: &str,
) -> Result {
    use zip::write::SimpleFileOptions;
    let mut members = vec![
        (
            "modelDescription.xml".to_string(),
            staging.join("modelDescription.xml"),
            0o644,
        ),
        (
            "documentation/index.html".to_string(),
            staging.join("documentation").join("index.html"),
            0o644,
        ),
    ];
    for (binary_dir, library) in binaries {
        let extension = library
            .extension()
            .and_then(|e| e.to_str())
            .ok_or_else(|| format!("{} has no extension", library.display()))?;
        members.push((
            format!("{binary_dir}/{model_identifier}.{extension}"),
            library.to_path_buf(),
            0o755,
        ));
    }
    let partial = fmu_path.with_extension("fmu.partial");
    let file = std::fs::File::create(&partial)
        .map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, source, mode) in members {
        let bytes =
            std::fs::read(&source).map_err(|e| format!("cannot read {}: {e}", source.display()))?;
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(mode);
        zip.start_file(name.as_str(), options)
            .and_then(|()| zip.write_all(&bytes).map_err(Into::into))
            .map_err(|e| format!("cannot add {name} to {}: {e}", fmu_path.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("cannot finish {}: {e}", fmu_path.display()))?;
    std::fs::rename(&partial, fmu_path)
        .map_err(|e| format!("cannot write {}: {e}", fmu_path.display()))
}

fn print_fmu_usage(paths: &[PathBuf]) {
    println!("FMUs (FMI 2.0):");
    for p in paths {
        println!("  {}", p.display());
    }
    println!("FMUs (FMI 3.0):");
    for p in fmi3_fmu_paths() {
        println!("  {}", p.display());
    }
    println!();
    println!("Load them in FMPy, for example:");
    println!("  fmpy info target/fmu/InvertedPendulum.fmu");
    println!(
        "  python -c \"import fmpy; r = fmpy.simulate_fmu('target/fmu/InvertedPendulum.fmu', stop_time=1.0, output_interval=0.02, start_values={{'theta0': 0.1}}); print(r[-1])\""
    );
}

fn print_dist_usage(paths: &[PathBuf]) {
    println!("FMUs for Linux x86-64 and Windows x86-64:");
    for p in paths {
        println!("  {}", p.display());
    }
    println!();
    println!(
        "The FMI 2.0 archives carry {}/*.so and {}/*.dll, the FMI 3.0 ones {}/*.so and {}/*.dll.",
        FMI2.linux_binaries, FMI2.windows_binaries, FMI3.linux_binaries, FMI3.windows_binaries
    );
}

fn run_cosim(args: &[String]) -> Result {
    let mut cmd = cargo();
    cmd.args([
        "run",
        "--release",
        "--package",
        "cosim",
        "--bin",
        "cosim",
        "--",
        "run",
    ]);
    cmd.args(args);
    run(&mut cmd, "cosim run")?;
    if let Some(mcap) = mcap_written_by(args) {
        eprintln!(
            "==> open {mcap} in Foxglove (app.foxglove.dev or the desktop app: Open local file), \
             with the layout foxglove/cosim-layout.json (README: Looking at a run in Foxglove)"
        );
    }
    Ok(())
}

/// The MCAP file `cosim run ARGS` writes: `--out FILE`, else `out/run.mcap`; `None`
/// with `--no-mcap`.
fn mcap_written_by(args: &[String]) -> Option<String> {
    let mut out = "out/run.mcap".to_string();
    let mut words = args.iter();
    while let Some(word) = words.next() {
        if word == "--no-mcap" {
            return None;
        } else if word == "--out" {
            out = words.next()?.clone();
        } else if let Some(path) = word.strip_prefix("--out=") {
            out = path.to_string();
        }
    }
    Some(out)
}

/// `crosscheck-files ROOT FMU...` of the study crate, in release.
fn write_crosscheck_files(fmus: &[PathBuf]) -> Result {
    let mut cmd = cargo();
    cmd.args([
        "run",
        "--release",
        "--package",
        "an-choi",
        "--bin",
        "crosscheck-files",
        "--",
    ]);
    cmd.arg(workspace_root()).args(fmus);
    run(&mut cmd, "writing the FMI cross-check files")
}

fn run_report(args: &[String]) -> Result {
    let mut cmd = cargo();
    cmd.args(["run", "--release", "--package", "report", "--"]);
    cmd.args(args);
    run(&mut cmd, "report")
}

/// The Python interpreter of the project's virtual environment, created and filled
/// from the pinned requirements if needed.
fn python_venv() -> Result<PathBuf> {
    let root = workspace_root();
    let venv = root.join(".venv");
    let python = venv.join("bin").join("python");
    if !python.exists() {
        let system_python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string());
        run(
            Command::new(&system_python).args(["-m", "venv"]).arg(&venv),
            "creating the Python virtual environment .venv",
        )?;
    }
    run(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                // Not --quiet: the first install downloads and builds for minutes, and
                // pip's lines are the only sign of life.
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(root.join("tests").join("python").join("requirements.txt")),
        "installing the pinned Python test tools",
    )?;
    Ok(python)
}

/// What the workspace's build needs besides Rust and a C compiler: `ode-solver` builds
/// SUNDIALS CVODE from source with CMake, and binds it with bindgen, which loads libclang.
const BUILD_PACKAGES: [&str; 2] = ["cmake", "libclang-dev"];

fn run_all_tests() -> Result {
    cross::ensure_system_packages(&BUILD_PACKAGES, "building SUNDIALS CVODE for ode-solver")?;
    run(
        cargo().args(["fmt", "--all", "--check"]),
        "cargo fmt --check",
    )?;
    run(
        cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--all-features",
            "--",
            "-D",
            "warnings",
        ]),
        "cargo clippy",
    )?;
    run(
        cargo()
            .args(["doc", "--workspace", "--no-deps"])
            .env("RUSTDOCFLAGS", "-D warnings"),
        "cargo doc",
    )?;
    let python = python_venv()?;
    package_fmus()?;
    run(cargo().args(["test", "--workspace"]), "cargo test")?;
    // Each criterion benchmark once, in its test mode: a benchmark that no longer runs
    // (say, an instantiation the FMU now refuses) fails here rather than in front of
    // the next person to measure.
    run(
        cargo().args(["test", "--workspace", "--bench", "*"]),
        "the benchmarks, once each",
    )?;
    // The Python tests run target/release/cosim.
    build_cosim()?;
    // The Windows build: `cargo xtask dist`, then the tests of its DLLs under Wine. The
    // Python tests below check the target/dist archives too.
    let started = std::time::Instant::now();
    let toolchain = cross::Toolchain::ensure()?;
    dist(&toolchain)?;
    windows_tests(&toolchain)?;
    eprintln!(
        "==> the Windows part (toolchain, cross build, dist, tests under Wine) took {:.0?}",
        started.elapsed()
    );
    run(
        Command::new(&python)
            .args(["-m", "pytest", "-q"])
            .arg(workspace_root().join("tests").join("python"))
            .current_dir(workspace_root()),
        "Python tests",
    )
}

/// The tests of the Windows build, after [`dist`]: the importer-side tests of `tests/`
/// cross-compiled for Windows and run under Wine against the DLLs in `target/dist`
/// (the parts that need Linux-only tools are compiled out there, and the Windows-only
/// checks in), then `tests/tests/dist.rs` on Linux: the archives' members, the DLLs' PE
/// headers, and the trajectory driver run natively and, cross-compiled, under Wine.
fn windows_tests(toolchain: &cross::Toolchain) -> Result {
    // The code only the Windows build compiles (the DLL pinning, the Windows tests)
    // meets the same lints as the rest. Clippy 1.96 asks for `const` on Windows'
    // `thread_local!`s that have it already (the macro expands differently there):
    // that one lint is off for this target.
    run(
        toolchain.cargo("clippy").args([
            "--package",
            "fmu-export",
            "--package",
            "fmu-tests",
            "--all-targets",
            "--all-features",
            "--",
            "-D",
            "warnings",
            "-A",
            "clippy::missing_const_for_thread_local",
        ]),
        "cargo clippy for Windows (fmu-export, tests/)",
    )?;
    let wine = cross::Wine::ensure()?;
    let mut cmd = toolchain.cargo("test");
    cmd.args(["--package", "fmu-tests"])
        .env("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER", wine.runner());
    wine.configure(&mut cmd);
    run(
        &mut cmd,
        "the tests of tests/, cross-compiled for Windows, under Wine against the target/dist DLLs",
    )?;
    let driver = cross::cross_target_dir()
        .join(cross::WINDOWS_TARGET)
        .join("debug")
        .join("fmu-trajectories.exe");
    let mut cmd = cargo();
    cmd.args([
        "test",
        "--package",
        "fmu-tests",
        "--features",
        "dist",
        "--test",
        "dist",
    ])
    .env("FMU_TESTS_WINDOWS_DRIVER", &driver)
    .env("FMU_TESTS_WINE", wine.runner());
    wine.configure(&mut cmd);
    run(
        &mut cmd,
        "the target/dist archives from Linux, and the trajectory driver natively and under Wine (tests/tests/dist.rs)",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_names_the_mcap_it_wrote() {
        let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(mcap_written_by(&[]).as_deref(), Some("out/run.mcap"));
        assert_eq!(
            mcap_written_by(&args(&["s.toml", "--out", "x.mcap"])).as_deref(),
            Some("x.mcap")
        );
        assert_eq!(
            mcap_written_by(&args(&["--out=y.mcap", "--csv", "y.csv"])).as_deref(),
            Some("y.mcap")
        );
        assert_eq!(mcap_written_by(&args(&["--no-mcap"])), None);
    }
}
