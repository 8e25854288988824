//! The study's default scenario: the cart-pendulum plant under the nonlinear
//! controller, the scenario of `cosim run` without a scenario file.

use std::path::{Path, PathBuf};

use harness::Scenario;

/// The tag that marks a scenario as this study's (`study = "an-choi"`): `cosim run`
/// adds the cart-pendulum lines to its summary for such scenarios.
pub const STUDY: &str = "an-choi";

/// The text of `scenarios/default.toml`: the default scenario, with its paths
/// relative to `scenarios/` (`../target/fmu/...`). The built-in scenario is this text
/// with its paths taken from the directory above instead ([`builtin_in`]).
pub const DEFAULT_TOML: &str = include_str!("../../scenarios/default.toml");

/// The text of `scenarios/default-fmi3.toml`: the default scenario with the FMI 3.0
/// builds of both FMUs, paths relative to `scenarios/`.
pub const DEFAULT_FMI3_TOML: &str = include_str!("../../scenarios/default-fmi3.toml");

/// The built-in scenario with its paths resolved against `base_dir` (the workspace
/// root, where `target/fmu/` is): `scenarios/default.toml` as if it were in
/// `base_dir`, so its plant is `base_dir/target/fmu/InvertedPendulum.fmu`.
pub fn builtin_in(base_dir: &Path) -> Scenario {
    from_scenarios_dir(DEFAULT_TOML, base_dir, "<built-in scenario>")
}

/// The built-in scenario with the FMI 3.0 builds (`scenarios/default-fmi3.toml`),
/// resolved against `base_dir` as [`builtin_in`] resolves the FMI 2.0 one.
pub fn builtin_fmi3_in(base_dir: &Path) -> Scenario {
    from_scenarios_dir(
        DEFAULT_FMI3_TOML,
        base_dir,
        "<built-in scenario, FMI 3.0 builds>",
    )
}

/// The built-in scenario; relative paths resolve against the current directory.
pub fn builtin() -> Scenario {
    let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    builtin_in(&cwd)
}

/// A scenario file of `scenarios/` read as if it were in the directory above, the
/// workspace root `base_dir`: each FMU path, written relative to `scenarios/` as
/// `../target/fmu/...`, becomes `target/fmu/...`, the path as the scenario records it.
fn from_scenarios_dir(text: &str, base_dir: &Path, source: &str) -> Scenario {
    let mut scenario = Scenario::from_toml_str(text, base_dir, Path::new(source))
        .unwrap_or_else(|e| unreachable!("the scenarios of scenarios/ are valid TOML: {e}"));
    for entry in scenario.fmus.values_mut() {
        entry.path = entry
            .path
            .strip_prefix("..")
            .unwrap_or_else(|_| {
                unreachable!(
                    "the FMU paths of scenarios/ start with `..`, not {}",
                    entry.path.display()
                )
            })
            .to_owned();
    }
    scenario
}

/// Whether a scenario is this study's (its `study` tag is [`STUDY`]).
pub fn is_study(scenario: &Scenario) -> bool {
    scenario.study.as_deref() == Some(STUDY)
}

#[cfg(test)]
mod tests {
    use super::*;
    use harness::scenario::TimeGrid;

    #[test]
    fn the_builtin_scenario_is_the_committed_file_resolved_from_the_workspace_root() {
        let base = Path::new("/workspace");
        let builtin = builtin_in(base);
        assert_eq!(builtin.base_dir, base);
        assert_eq!(builtin.source, Path::new("<built-in scenario>"));
        // The paths as the scenario records them (the MCAP metadata, state files), and
        // as they resolve.
        for (instance, file) in [
            ("plant", "InvertedPendulum.fmu"),
            ("controller", "NonlinearController.fmu"),
        ] {
            assert_eq!(
                builtin.fmus[instance].path,
                Path::new("target").join("fmu").join(file)
            );
            assert_eq!(
                builtin.fmu_path(instance).unwrap(),
                base.join("target").join("fmu").join(file)
            );
        }
        assert_eq!(builtin.fmus.len(), 2);
        assert!(is_study(&builtin));
        // Read as the file it is, it names the same FMUs.
        let file = Scenario::from_toml_str(
            DEFAULT_TOML,
            &base.join("scenarios"),
            Path::new("default.toml"),
        )
        .unwrap();
        for instance in ["plant", "controller"] {
            assert_eq!(
                Path::new("..").join(&builtin.fmus[instance].path),
                file.fmus[instance].path
            );
        }
        let grid = builtin.time_grid().unwrap();
        assert_eq!(
            grid,
            TimeGrid {
                start_ns: 0,
                step_ns: 20_000_000,
                steps: 500,
                stop_ns: 10_000_000_000
            }
        );
    }

    #[test]
    fn builtin_resolves_against_the_current_directory() {
        let cwd = std::env::current_dir().unwrap();
        assert_eq!(builtin(), builtin_in(&cwd));
        assert_eq!(
            builtin().fmu_path("plant").unwrap(),
            cwd.join("target/fmu/InvertedPendulum.fmu")
        );
    }

    #[test]
    fn the_fmi3_builtin_differs_only_in_its_fmus() {
        let base = Path::new("/workspace");
        let (fmi2, fmi3) = (builtin_in(base), builtin_fmi3_in(base));
        let mut mapped = fmi2.clone();
        for entry in mapped.fmus.values_mut() {
            let file = entry.path.file_name().unwrap().to_owned();
            entry.path = Path::new("target/fmu/fmi3").join(file);
        }
        mapped.source = fmi3.source.clone();
        assert_eq!(fmi3, mapped);
    }
}
