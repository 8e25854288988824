//! The study's default scenario: the cart-pendulum plant under the nonlinear
//! controller, the scenario of `cosim run` without a scenario file.

use std::path::{Path, PathBuf};

use harness::Scenario;

/// The tag that marks a scenario as this study's (`study = "an-choi"`): `cosim run`
/// adds the cart-pendulum lines to its summary for such scenarios.
pub const STUDY: &str = "an-choi";

/// The built-in scenario (paths relative to the current directory); the same as
/// `scenarios/default.toml`, whose paths are relative to its own directory.
pub const BUILTIN_TOML: &str = r#"# The default scenario: the cart-pendulum plant under the nonlinear controller,
# released from theta0 = 1.0 rad, for 10 s at the controller's 20 ms sample period.
step = 0.02
stop_time = 10.0
study = "an-choi"

[fmus.plant]
path = "target/fmu/InvertedPendulum.fmu"
start = { theta0 = 1.0 }

[fmus.controller]
path = "target/fmu/NonlinearController.fmu"
start = { nonlinear = true }

[[connections]]
from = "plant.theta"
to = "controller.theta"

[[connections]]
from = "plant.z"
to = "controller.z"

[[connections]]
from = "controller.u"
to = "plant.u"
"#;

/// The built-in scenario with its paths resolved against `base_dir` (the workspace
/// root, where `target/fmu/` is).
pub fn builtin_in(base_dir: &Path) -> Scenario {
    Scenario::from_toml_str(BUILTIN_TOML, base_dir, Path::new("<built-in scenario>"))
        .unwrap_or_else(|e| unreachable!("the built-in scenario is valid TOML: {e}"))
}

/// The built-in scenario; relative paths resolve against the current directory.
pub fn builtin() -> Scenario {
    let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    builtin_in(&cwd)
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
    fn builtin_scenario_matches_the_committed_file() {
        let committed = include_str!("../../scenarios/default.toml");
        let builtin = builtin();
        let file =
            Scenario::from_toml_str(committed, Path::new("scenarios"), Path::new("default.toml"))
                .unwrap();
        assert_eq!(builtin.step, file.step);
        assert_eq!(builtin.stop_time, file.stop_time);
        assert_eq!(builtin.study, file.study);
        assert!(is_study(&builtin));
        assert_eq!(builtin.connections, file.connections);
        for (name, entry) in &builtin.fmus {
            let other = &file.fmus[name];
            assert_eq!(entry.start, other.start);
            assert_eq!(Path::new("..").join(&entry.path), other.path);
        }
        assert_eq!(builtin.fmus.len(), file.fmus.len());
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
}
