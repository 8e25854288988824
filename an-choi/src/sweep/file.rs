//! Sweep files: what a sweep computes ([`SweepSpec`]), its results as JSON or CSV, and
//! the merge of the parts of a sharded sweep.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::boundary::{Boundary, BoundarySettings, boundaries_of};
use super::configuration::{Configuration, Law};
use super::criterion::Criterion;
use super::engine::{Engine, Progress, Unit};
use super::grid::{Cell, GridAxes, GridMap, grid};
use super::shard::Shard;
use crate::error::{Error, Result};
use harness::master::HARNESS_VERSION;

/// The format name written into every [`SweepFile`].
pub const FORMAT: &str = "cosim-sweep";

/// The version of the [`SweepFile`] layout.
pub const FORMAT_VERSION: u32 = 1;

/// What a sweep computes: equal specs give equal results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "lowercase")]
pub enum Mode {
    /// The 1-D boundary along `theta0`.
    Boundary(BoundarySettings),
    /// The 2-D grid.
    Grid(GridAxes),
}

/// Everything that determines a sweep's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The mode and its settings.
    pub mode: Mode,
    /// The configurations.
    pub configurations: Vec<Configuration>,
    /// The laws.
    pub laws: Vec<Law>,
    /// The criterion.
    pub criterion: Criterion,
    /// Extra overrides over every configuration.
    pub set: Vec<String>,
    /// The resolved base scenario, as TOML (start values of the built-in one, paths).
    pub base_scenario: String,
    /// The FMUs' GUIDs, by instance.
    pub guids: BTreeMap<String, String>,
    /// The harness version.
    pub harness_version: String,
}

impl SweepSpec {
    /// The spec of a sweep by `engine` over `laws`.
    pub fn new(engine: &Engine, mode: Mode, laws: &[Law]) -> SweepSpec {
        let mut base = engine.settings().base.clone();
        base.base_dir = Default::default();
        SweepSpec {
            mode,
            configurations: engine.configurations().to_vec(),
            laws: laws.to_vec(),
            criterion: engine.settings().criterion,
            set: engine.settings().set.clone(),
            base_scenario: base.to_toml(),
            guids: engine.guids().clone(),
            harness_version: HARNESS_VERSION.to_string(),
        }
    }

    /// Work units: boundary searches (configuration x law) or grid points.
    pub fn units(&self) -> usize {
        let pairs = self.configurations.len() * self.laws.len();
        match &self.mode {
            Mode::Boundary(_) => pairs,
            Mode::Grid(axes) => pairs * axes.points(),
        }
    }
}

/// The results of a sweep or of one shard of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Results {
    /// 1-D mode.
    Boundaries(Vec<Boundary>),
    /// 2-D mode.
    Grid(Vec<Cell>),
}

/// A sweep's output file (JSON): the spec, which part, and the results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`FORMAT_VERSION`].
    pub version: u32,
    /// What was computed.
    pub spec: SweepSpec,
    /// Which part this is ([`Shard::WHOLE`] for a whole sweep or a merge).
    pub shard: Shard,
    /// The part's results, in unit order.
    pub results: Results,
}

impl SweepFile {
    /// Runs `spec`'s sweep, or the part of it that `shard` names, on `engine`.
    /// `engine` must have the spec's configurations, settings and FMUs.
    pub fn compute(
        engine: &Engine,
        spec: SweepSpec,
        shard: Shard,
        progress: &dyn Progress,
    ) -> Result<SweepFile> {
        shard.check()?;
        let all = engine.units(&spec.laws);
        let results = match &spec.mode {
            Mode::Boundary(settings) => {
                let (indices, units): (Vec<usize>, Vec<Unit>) = all
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| shard.contains(*i))
                    .map(|(i, u)| (i, *u))
                    .unzip();
                Results::Boundaries(boundaries_of(engine, &units, &indices, settings, progress)?)
            }
            Mode::Grid(axes) => Results::Grid(grid(engine, &all, axes, shard, progress)?),
        };
        Ok(SweepFile {
            format: FORMAT.to_string(),
            version: FORMAT_VERSION,
            spec,
            shard,
            results,
        })
    }

    /// The file as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Reads a sweep file; errors name the file.
    pub fn read(path: &Path) -> Result<SweepFile> {
        let text = harness::import::read_input_text(path, "a sweep file (JSON)")?;
        let file: SweepFile = serde_json::from_str(&text).map_err(|e| Error::Sweep {
            path: path.to_owned(),
            message: format!("not a sweep file ({e})"),
        })?;
        if file.format != FORMAT || file.version != FORMAT_VERSION {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "format {} version {}, expected {FORMAT} version {FORMAT_VERSION}",
                    file.format, file.version
                ),
            });
        }
        Ok(file)
    }

    /// Writes the file: CSV when `path` ends in `.csv`, JSON otherwise; the directory
    /// is created.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = if is_csv(path) {
            self.to_csv()
        } else {
            self.to_json() + "\n"
        };
        harness::output::OutputFile::write_whole(path, text.as_bytes()).map_err(Into::into)
    }

    /// The results as CSV, one row per boundary or grid point.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        match &self.results {
            Results::Boundaries(found) => {
                out.push_str(
                    "configuration,law,boundary_rad,first_failure_rad,failure,failure_time_s,successes_above,runs\n",
                );
                for b in found {
                    out.push_str(&format!(
                        "{},{},{},{},{},{},{},{}\n",
                        b.configuration,
                        b.law,
                        b.boundary,
                        b.first_failure,
                        b.failure.verdict,
                        b.failure.time,
                        b.successes_above.len(),
                        b.runs
                    ));
                }
            }
            Results::Grid(cells) => {
                out.push_str(
                    "configuration,law,i,j,theta0_rad,theta_dot0_rad_s,success,verdict,time_s\n",
                );
                for c in cells {
                    out.push_str(&format!(
                        "{},{},{},{},{},{},{},{},{}\n",
                        c.configuration,
                        c.law,
                        c.i,
                        c.j,
                        c.theta0,
                        c.theta_dot0,
                        u8::from(c.outcome.success()),
                        c.outcome.verdict,
                        c.outcome.time
                    ));
                }
            }
        }
        out
    }

    /// The grid results as one [`GridMap`] per configuration and law (empty in the
    /// 1-D mode, and for a shard, whose grid has holes).
    pub fn maps(&self) -> Vec<GridMap> {
        let (Mode::Grid(axes), Results::Grid(cells)) = (&self.spec.mode, &self.results) else {
            return Vec::new();
        };
        if self.shard != Shard::WHOLE || cells.len() != self.spec.units() {
            return Vec::new();
        }
        cells
            .chunks(axes.points().max(1))
            .map(|chunk| GridMap {
                configuration: chunk[0].configuration.clone(),
                law: chunk[0].law,
                theta0: axes.theta0.values(),
                theta_dot0: axes.theta_dot0.values(),
                outcomes: chunk.iter().map(|c| c.outcome.clone()).collect(),
            })
            .collect()
    }
}

/// Whether `path` names a CSV file.
pub fn is_csv(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Joins the parts of a sharded sweep into the whole. Every part must have the same
/// spec and the same number of parts, and every part from 0 to N-1 must be there
/// once, with exactly the units it should have.
pub fn merge(parts: &[(impl AsRef<Path>, SweepFile)]) -> Result<SweepFile> {
    let Some((first_path, first)) = parts.first() else {
        return Err(harness::Error::Argument {
            option: "merge",
            value: String::new(),
            message: "no parts given".to_string(),
        }
        .into());
    };
    let first_path = first_path.as_ref();
    let count = first.shard.count;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, part) in parts {
        let path = path.as_ref();
        let mismatch = |what: &str| Error::Sweep {
            path: path.to_owned(),
            message: format!("{what} differs from that of {}", first_path.display()),
        };
        if part.spec != first.spec {
            let what = spec_difference(&part.spec, &first.spec);
            return Err(mismatch(&format!("its sweep ({what})")));
        }
        if part.shard.count != count {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "it is part {} of {} parts, but {} is part {} of {count}",
                    part.shard.index,
                    part.shard.count,
                    first_path.display(),
                    first.shard.index
                ),
            });
        }
        if let Some(other) = seen.insert(part.shard.index, path) {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "part {} is given twice (also {})",
                    part.shard,
                    other.display()
                ),
            });
        }
        let units: Vec<usize> = match &part.results {
            Results::Boundaries(b) => b.iter().map(|b| b.unit).collect(),
            Results::Grid(c) => c.iter().map(|c| c.index).collect(),
        };
        let expected: Vec<usize> = (part.shard.index..part.spec.units())
            .step_by(count.max(1))
            .collect();
        let kind_matches = matches!(
            (&part.spec.mode, &part.results),
            (Mode::Boundary(_), Results::Boundaries(_)) | (Mode::Grid(_), Results::Grid(_))
        );
        if units != expected || !kind_matches {
            return Err(Error::Sweep {
                path: path.to_owned(),
                message: format!(
                    "part {} should have {} results (units {}, {}, ...), it has {}",
                    part.shard,
                    expected.len(),
                    part.shard.index,
                    part.shard.index + count,
                    units.len()
                ),
            });
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Sweep {
            path: first_path.to_owned(),
            message: format!(
                "its sweep has {count} parts; missing part(s) {}",
                missing.join(", ")
            ),
        });
    }
    let results = match &first.results {
        Results::Boundaries(_) => {
            let mut all: Vec<Boundary> = parts
                .iter()
                .flat_map(|(_, p)| match &p.results {
                    Results::Boundaries(b) => b.clone(),
                    Results::Grid(_) => Vec::new(),
                })
                .collect();
            all.sort_by_key(|b| b.unit);
            Results::Boundaries(all)
        }
        Results::Grid(_) => {
            let mut all: Vec<Cell> = parts
                .iter()
                .flat_map(|(_, p)| match &p.results {
                    Results::Grid(c) => c.clone(),
                    Results::Boundaries(_) => Vec::new(),
                })
                .collect();
            all.sort_by_key(|c| c.index);
            Results::Grid(all)
        }
    };
    Ok(SweepFile {
        format: FORMAT.to_string(),
        version: FORMAT_VERSION,
        spec: first.spec.clone(),
        shard: Shard::WHOLE,
        results,
    })
}

/// Which field of two specs differs, for messages.
fn spec_difference(a: &SweepSpec, b: &SweepSpec) -> &'static str {
    if a.mode != b.mode {
        "mode or its settings"
    } else if a.configurations != b.configurations {
        "configurations"
    } else if a.laws != b.laws {
        "laws"
    } else if a.criterion != b.criterion {
        "criterion"
    } else if a.set != b.set {
        "--set overrides"
    } else if a.base_scenario != b.base_scenario {
        "base scenario"
    } else if a.guids != b.guids {
        "FMU GUIDs"
    } else {
        "harness version"
    }
}
