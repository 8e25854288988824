//! The reproduction report of An and Choi (1995): `report/REPORT.md` and
//! `report/figures/*.svg` and `*.png`, regenerated from scratch through the two FMUs.
//!
//! [`generate`] runs everything through the packaged FMUs in `<root>/target/fmu/`
//! (built by `cargo xtask fmus`) with the co-simulation master of the `harness`
//! crate: the 1-D boundaries of every configuration and of every candidate of the
//! discrepancy study, the 2-D region-of-attraction grids, and the recorded runs of
//! the figures. [`Report::write`] puts the result in a directory, and
//! [`Report::differences`] compares it with one, byte for byte (PNGs pixel for pixel).
//!
//! The output is deterministic: runs are independent and collected in order (rayon
//! changes only the speed), the boundary search does not depend on the number of
//! threads (see [`study`]), numbers are printed with fixed decimals, and nothing
//! records the time or the machine.
//!
//! ```no_run
//! let options = report::Options::new("/path/to/workspace".into());
//! let report = report::generate(&options).unwrap();
//! report.write("/path/to/workspace/report".as_ref()).unwrap();
//! ```

mod decimals;
pub mod figures;
pub mod markdown;
pub mod paper;
pub mod study;

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use an_choi::design::{DesignOptions, DesignReport, design};
use an_choi::sweep::{Configuration, Criterion, GridAxes, GridMap, Law};

use study::{Boundary, BoundaryRequest, Candidate, Trajectory};

/// The command that regenerates the report, as the report quotes it.
pub const COMMAND: &str = "cargo xtask reproduce";

/// Errors of [`generate`] and [`Report::write`].
#[derive(Debug)]
pub enum Error {
    /// A run, a sweep or a design failed.
    Study(an_choi::Error),
    /// A figure could not be drawn.
    Plot(String),
    /// A file could not be read or written.
    Io(PathBuf, std::io::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Study(e) => write!(f, "{e}"),
            Error::Plot(e) => write!(f, "drawing a figure: {e}"),
            Error::Io(path, e) => write!(f, "{}: {e}", path.display()),
        }
    }
}

impl std::error::Error for Error {}

impl From<an_choi::Error> for Error {
    fn from(e: an_choi::Error) -> Self {
        Error::Study(e)
    }
}

impl From<harness::Error> for Error {
    fn from(e: harness::Error) -> Self {
        Error::Study(e.into())
    }
}

/// The result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What [`generate`] needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The workspace root: the FMUs are `target/fmu/*.fmu` under it.
    pub root: PathBuf,
    /// Worker threads (all cores when `None`); the results do not depend on it.
    pub threads: Option<usize>,
    /// Print what is being computed, and how long it took, to stderr.
    pub verbose: bool,
}

impl Options {
    /// All cores, quiet.
    pub fn new(root: PathBuf) -> Options {
        Options {
            root,
            threads: None,
            verbose: false,
        }
    }
}

/// Scan step of the boundaries of the claims table (the sweep's default), rad.
pub const MAIN_SCAN_STEP: f64 = 0.01;

/// Scan step of the boundaries of the discrepancy study, rad.
pub const STUDY_SCAN_STEP: f64 = 0.05;

/// Width of the final boundary interval, rad.
pub const RESOLUTION: f64 = 0.001;

/// The 2-D grid of the near-continuous configuration (10 000 steps per run): 0.1 rad
/// by 1 rad/s.
pub const NEAR_CONTINUOUS_GRID: GridAxes = GridAxes {
    theta0: an_choi::sweep::Axis {
        min: 0.0,
        max: 1.6,
        count: 17,
    },
    theta_dot0: an_choi::sweep::Axis {
        min: -8.0,
        max: 8.0,
        count: 17,
    },
};

/// The 2-D grid of the rig configuration (500 steps per run): 0.05 rad by 0.5 rad/s.
pub const RIG_GRID: GridAxes = GridAxes {
    theta0: an_choi::sweep::Axis {
        min: 0.0,
        max: 1.6,
        count: 33,
    },
    theta_dot0: an_choi::sweep::Axis {
        min: -8.0,
        max: 8.0,
        count: 33,
    },
};

/// Everything computed, from which the text and the figures are made.
#[derive(Debug, Clone)]
pub struct Results {
    /// The success criterion.
    pub criterion: Criterion,
    /// `cosim design` with its defaults.
    pub design: DesignReport,
    /// The configurations of the claims table.
    pub configurations: Vec<Configuration>,
    /// The candidates of the discrepancy study.
    pub candidates: Vec<Candidate>,
    /// Every boundary, of the claims table and of the study.
    pub boundaries: Vec<Boundary>,
    /// The runs of figs 6-8, near-continuous and rig, from each angle under each law.
    pub trajectories: Vec<Trajectory>,
    /// The experiment's run (fig 11).
    pub experiment: Trajectory,
    /// When the experiment's run fails: the run from the experiment configuration's
    /// own nonlinear boundary, the closest setting that stays up.
    pub closest: Option<Trajectory>,
    /// The 2-D maps, with their axes.
    pub maps: Vec<(GridAxes, GridMap)>,
    /// Closed-loop runs made for the report.
    pub runs: u64,
}

impl Results {
    /// The boundary of a configuration under a law with a scan step.
    pub fn boundary(&self, configuration: &str, law: Law, scan_step: f64) -> &Boundary {
        self.boundaries
            .iter()
            .find(|b| b.configuration == configuration && b.law == law && b.scan_step == scan_step)
            .unwrap_or_else(|| unreachable!("boundary of {configuration} {law} computed"))
    }

    /// The figure run of a configuration, law and angle.
    pub fn trajectory(&self, configuration: &str, law: Law, theta0: f64) -> &Trajectory {
        self.trajectories
            .iter()
            .find(|t| t.configuration == configuration && t.law == law && t.theta0 == theta0)
            .unwrap_or_else(|| unreachable!("run of {configuration} {law} {theta0} recorded"))
    }
}

/// One generated figure, as SVG and as PNG.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// File name of the SVG inside `figures/` (`*.svg`).
    pub file: String,
    /// The SVG text.
    pub svg: String,
    /// The same picture as a PNG file.
    pub png: Vec<u8>,
}

impl Figure {
    /// The figure drawn as `picture`, saved as `file` (`*.svg`) and its PNG twin.
    pub fn new(file: String, picture: figures::Picture) -> Figure {
        Figure {
            file,
            svg: picture.svg,
            png: picture.png,
        }
    }

    /// File name of the PNG inside `figures/`: the SVG's, ending in `.png`.
    pub fn png_file(&self) -> String {
        let stem = self.file.strip_suffix(".svg").unwrap_or(&self.file);
        format!("{stem}.png")
    }

    /// Both files: (name, bytes).
    pub fn files(&self) -> [(String, &[u8]); 2] {
        [
            (self.file.clone(), self.svg.as_bytes()),
            (self.png_file(), self.png.as_slice()),
        ]
    }
}

/// The generated report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Report {
    /// `REPORT.md`.
    pub markdown: String,
    /// `figures/*.svg` and `*.png`, in name order.
    pub figures: Vec<Figure>,
}

/// The report's file name.
pub const REPORT_FILE: &str = "REPORT.md";

/// The figures' directory, beside the report.
pub const FIGURES_DIR: &str = "figures";

impl Report {
    /// Writes `REPORT.md` and `figures/*.svg` and `*.png` into `dir` (created), and
    /// removes figure files in `figures/` that the report no longer has.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let figures = dir.join(FIGURES_DIR);
        std::fs::create_dir_all(&figures).map_err(|e| Error::Io(figures.clone(), e))?;
        for stale in figure_files(&figures)? {
            if !self.has_file(&stale) {
                let path = figures.join(&stale);
                std::fs::remove_file(&path).map_err(|e| Error::Io(path, e))?;
            }
        }
        for figure in &self.figures {
            for (name, bytes) in figure.files() {
                let path = figures.join(name);
                std::fs::write(&path, bytes).map_err(|e| Error::Io(path, e))?;
            }
        }
        let path = dir.join(REPORT_FILE);
        std::fs::write(&path, &self.markdown).map_err(|e| Error::Io(path, e))
    }

    /// Whether `name` is one of the figure files.
    fn has_file(&self, name: &str) -> bool {
        self.figures
            .iter()
            .any(|f| f.file == name || f.png_file() == name)
    }

    /// How the files in `dir` differ from this report: one line per file that is
    /// missing, different or extra (SVG and PNG files in `figures/` only). Empty when
    /// equal.
    pub fn differences(&self, dir: &Path) -> Result<Vec<String>> {
        let mut out = Vec::new();
        let mut compare = |path: PathBuf, expected: &[u8]| match std::fs::read(&path) {
            Ok(bytes) if same_contents(&path, &bytes, expected) => {}
            Ok(_) => out.push(format!("{} differs", path.display())),
            Err(_) => out.push(format!("{} is missing", path.display())),
        };
        compare(dir.join(REPORT_FILE), self.markdown.as_bytes());
        let figures = dir.join(FIGURES_DIR);
        for figure in &self.figures {
            for (name, bytes) in figure.files() {
                compare(figures.join(name), bytes);
            }
        }
        if figures.is_dir() {
            for name in figure_files(&figures)? {
                if !self.has_file(&name) {
                    out.push(format!(
                        "{} is not part of the report",
                        figures.join(name).display()
                    ));
                }
            }
        }
        Ok(out)
    }
}

/// Whether two versions of the report file `path` say the same: the same bytes, or
/// for a PNG the same size and pixels (so that another version of the PNG encoder
/// does not make an unchanged picture stale).
pub fn same_contents(path: &Path, a: &[u8], b: &[u8]) -> bool {
    if a == b {
        return true;
    }
    if path.extension().is_some_and(|e| e == "png") {
        return matches!((decode_png(a), decode_png(b)), (Some(x), Some(y)) if x == y);
    }
    false
}

/// A PNG's width, height, colour type, bit depth and pixels, if it decodes.
fn decode_png(bytes: &[u8]) -> Option<(u32, u32, png::ColorType, png::BitDepth, Vec<u8>)> {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .ok()?;
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).ok()?;
    pixels.truncate(info.buffer_size());
    Some((
        info.width,
        info.height,
        info.color_type,
        info.bit_depth,
        pixels,
    ))
}

/// The `*.svg` and `*.png` file names in `dir`, sorted.
fn figure_files(dir: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::Io(dir.to_owned(), e))? {
        let entry = entry.map_err(|e| Error::Io(dir.to_owned(), e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".svg") || name.ends_with(".png") {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// Prints a phase's duration when verbose.
struct Phases {
    verbose: bool,
    start: Instant,
    last: Instant,
}

impl Phases {
    fn new(verbose: bool) -> Phases {
        let now = Instant::now();
        Phases {
            verbose,
            start: now,
            last: now,
        }
    }

    fn done(&mut self, what: &str, runs: u64) {
        let now = Instant::now();
        if self.verbose {
            eprintln!(
                "report: {what}: {:.1} s ({runs} runs so far, {:.1} s in all)",
                (now - self.last).as_secs_f64(),
                (now - self.start).as_secs_f64()
            );
        }
        self.last = now;
    }
}

/// Computes everything the report shows.
pub fn compute(options: &Options) -> Result<Results> {
    let mut phases = Phases::new(options.verbose);
    let base = an_choi::scenario::builtin_in(&options.root);
    let criterion = Criterion::ISSUE;
    let design = design(&DesignOptions::default())?;

    let configurations = study::main_configurations();
    let candidates = study::candidates(&configurations);
    let mut all = configurations.clone();
    for c in &candidates {
        if !all.iter().any(|a| a.name == c.configuration.name) {
            all.push(c.configuration.clone());
        }
    }
    let index = |name: &str| {
        all.iter()
            .position(|c| c.name == name)
            .unwrap_or_else(|| unreachable!("configuration {name} is defined"))
    };
    let mut requests: Vec<BoundaryRequest> = Vec::new();
    let mut request = |configuration: usize, scan_step: f64| {
        for law in Law::BOTH {
            let r = BoundaryRequest {
                configuration,
                law,
                scan_step,
            };
            if !requests.contains(&r) {
                requests.push(r);
            }
        }
    };
    for c in &configurations {
        request(index(&c.name), MAIN_SCAN_STEP);
    }
    for c in &candidates {
        request(index(&c.configuration.name), STUDY_SCAN_STEP);
        request(index(&c.reference), STUDY_SCAN_STEP);
    }
    let engine = study::engine(&base, all.clone(), options.threads)?;
    phases.done("loading the FMUs for every configuration", engine.runs());

    let boundaries = study::boundaries(&engine, &requests, RESOLUTION)?;
    phases.done("boundaries", engine.runs());

    let maps_of = [
        (study::NEAR_CONTINUOUS, NEAR_CONTINUOUS_GRID),
        (study::RIG, RIG_GRID),
    ];
    let mut maps = Vec::new();
    for (name, axes) in maps_of {
        for map in study::grids(&engine, &[index(name)], &axes)? {
            maps.push((axes, map));
        }
    }
    phases.done("2-D grids", engine.runs());
    let mut runs = engine.runs();
    drop(engine);

    let mut trajectories = Vec::new();
    for name in [study::NEAR_CONTINUOUS, study::RIG] {
        let configuration = study::find(&all, name);
        for angle in paper::FIGURE_ANGLES {
            for law in Law::BOTH {
                trajectories.push(study::trajectory(
                    &base,
                    &criterion,
                    configuration,
                    law,
                    angle.value(),
                )?);
                runs += 1;
            }
        }
    }
    let experiment_configuration = study::find(&all, study::EXPERIMENT);
    let experiment = study::trajectory(
        &base,
        &criterion,
        experiment_configuration,
        Law::Nonlinear,
        paper::EXPERIMENT_ANGLE.value(),
    )?;
    runs += 1;
    let closest = if experiment.outcome.success() {
        None
    } else {
        let b = boundaries
            .iter()
            .find(|b| {
                b.configuration == study::EXPERIMENT
                    && b.law == Law::Nonlinear
                    && b.scan_step == MAIN_SCAN_STEP
            })
            .map_or(0.0, |b| b.boundary);
        if b > 0.0 {
            runs += 1;
            Some(study::trajectory(
                &base,
                &criterion,
                experiment_configuration,
                Law::Nonlinear,
                b,
            )?)
        } else {
            None
        }
    };
    phases.done("recorded runs", runs);

    Ok(Results {
        criterion,
        design,
        configurations,
        candidates,
        boundaries,
        trajectories,
        experiment,
        closest,
        maps,
        runs,
    })
}

/// Computes everything and renders the text and the figures.
pub fn generate(options: &Options) -> Result<Report> {
    let results = compute(options)?;
    let start = Instant::now();
    let report = markdown::render(&results)?;
    if options.verbose {
        eprintln!(
            "report: text and figures: {:.1} s",
            start.elapsed().as_secs_f64()
        );
    }
    Ok(report)
}

/// The workspace this crate was built in (the parent of its manifest directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(pixels: &[u8], compression: png::Compression) -> Vec<u8> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, 2, 1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(compression);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(pixels).unwrap();
        writer.finish().unwrap();
        out
    }

    #[test]
    fn pngs_compare_by_pixels_other_files_by_bytes() {
        let pixels = [255, 0, 0, 0, 0, 255];
        let fast = png(&pixels, png::Compression::Fast);
        let best = png(&pixels, png::Compression::Best);
        let other = png(&[255, 0, 0, 0, 0, 254], png::Compression::Best);
        let (a_png, a_svg) = (Path::new("a.png"), Path::new("a.svg"));
        assert_ne!(fast, best, "the two encodings should differ in bytes");
        assert!(same_contents(a_png, &fast, &best));
        assert!(!same_contents(a_png, &best, &other));
        assert!(!same_contents(a_png, &best, b"not a png"));
        assert!(!same_contents(a_svg, &fast, &best));
        assert!(same_contents(a_svg, b"<svg/>", b"<svg/>"));
    }
}
