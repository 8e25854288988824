//! The two control laws and the study's closed-loop configurations, each a set of
//! changes to the base scenario.

use std::collections::BTreeSet;
use std::fmt;

use serde::{Deserialize, Serialize};

use super::criterion::{Criterion, PLANT};
use crate::error::Result;
use harness::scenario::{Override, Scenario, did_you_mean};

/// The controller's instance name.
pub const CONTROLLER: &str = "controller";

/// The two control laws of the controller FMU (`controller.nonlinear`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// `u = kp . x`, eq (32).
    Linear,
    /// The paper's nonlinear law, eqs (16)-(25).
    Nonlinear,
}

impl Law {
    /// Both laws, linear first.
    pub const BOTH: [Law; 2] = [Law::Linear, Law::Nonlinear];

    /// `linear` or `nonlinear`.
    pub fn name(self) -> &'static str {
        match self {
            Law::Linear => "linear",
            Law::Nonlinear => "nonlinear",
        }
    }

    /// The value of `controller.nonlinear`.
    pub fn is_nonlinear(self) -> bool {
        self == Law::Nonlinear
    }

    /// Parses `linear`, `nonlinear` or `both`.
    pub fn parse_list(text: &str) -> Result<Vec<Law>> {
        match text.trim() {
            "linear" => Ok(vec![Law::Linear]),
            "nonlinear" => Ok(vec![Law::Nonlinear]),
            "both" => Ok(Law::BOTH.to_vec()),
            _ => Err(harness::Error::Argument {
                option: "--law",
                value: text.to_string(),
                message: "expected `linear`, `nonlinear` or `both`".to_string(),
            }
            .into()),
        }
    }
}

impl fmt::Display for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// A closed-loop configuration: changes to the base scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    /// The name used by `--config`.
    pub name: String,
    /// What it models.
    pub description: String,
    /// The communication step, s, if not the base scenario's.
    pub step: Option<f64>,
    /// Start values, as `INSTANCE.VARIABLE=VALUE`.
    pub set: Vec<String>,
    /// Whether the controller reads the encoder outputs `plant.theta_enc` and
    /// `plant.z_enc` instead of `plant.theta` and `plant.z`.
    pub encoders: bool,
}

impl Configuration {
    fn new(name: &str, description: &str, set: &[&str]) -> Configuration {
        Configuration {
            name: name.to_string(),
            description: description.to_string(),
            step: None,
            set: set.iter().map(|s| s.to_string()).collect(),
            encoders: false,
        }
    }

    /// The base scenario with this configuration's changes, the `extra` overrides (in
    /// that order: `extra` wins) and the criterion's stop time.
    pub fn scenario(
        &self,
        base: &Scenario,
        extra: &[String],
        criterion: &Criterion,
    ) -> Result<Scenario> {
        let mut scenario = base.clone();
        if let Some(step) = self.step {
            scenario.step = step;
        }
        scenario.stop_time = criterion.duration;
        for text in self.set.iter().chain(extra) {
            scenario.overrides.push(Override::parse(text)?);
        }
        if self.encoders {
            for (from, to) in [("theta", "theta"), ("z", "z")] {
                let source = format!("{PLANT}.{from}");
                let target = format!("{CONTROLLER}.{to}");
                let connection = scenario
                    .connections
                    .iter_mut()
                    .find(|c| c.from == source && c.to == target)
                    .ok_or_else(|| {
                        harness::Error::scenario(
                            format!("configuration {}", self.name),
                            format!("the scenario has no connection {source} -> {target}"),
                        )
                    })?;
                connection.from = format!("{source}_enc");
            }
        }
        Ok(scenario)
    }
}

/// The six configurations of the study, the rig (`rig`) second.
pub fn configurations() -> Vec<Configuration> {
    let mut near_continuous = Configuration::new(
        "near-continuous",
        "1 ms sampling and communication step",
        &["controller.sample_period=0.001"],
    );
    near_continuous.step = Some(0.001);
    let mut encoders = Configuration::new(
        "rig-encoders",
        "the rig, the controller reading the encoder outputs theta_enc and z_enc",
        &[],
    );
    encoders.encoders = true;
    vec![
        near_continuous,
        Configuration::new(
            "rig",
            "the rig: 20 ms sampling, backward-difference rates, true theta and z",
            &[],
        ),
        encoders,
        Configuration::new(
            "rig-gains-1.2",
            "the rig with all gains x1.2",
            &["controller.gain_scale=1.2"],
        ),
        Configuration::new(
            "rig-delay",
            "the rig with a one-sample output delay (eq 30)",
            &["controller.delay_samples=1"],
        ),
        Configuration::new(
            "rig-decoupled",
            "the rig with the decoupled cart of eq (6)",
            &["plant.coupled=false"],
        ),
    ]
}

/// The configurations named in `names` (each a name from [`configurations`], or
/// `all`), in the order of [`configurations`], without repeats; `rig` when `names` is
/// empty.
pub fn select_configurations(names: &[String]) -> Result<Vec<Configuration>> {
    let known = configurations();
    if names.is_empty() {
        return Ok(known.into_iter().filter(|c| c.name == "rig").collect());
    }
    let mut wanted = BTreeSet::new();
    for name in names {
        for name in name.split(',').map(str::trim) {
            if name == "all" {
                wanted.extend(known.iter().map(|c| c.name.clone()));
            } else if known.iter().any(|c| c.name == name) {
                wanted.insert(name.to_string());
            } else {
                let names: Vec<&str> = known.iter().map(|c| c.name.as_str()).collect();
                return Err(harness::Error::Argument {
                    option: "--config",
                    value: name.to_string(),
                    message: format!(
                        "unknown configuration{}; expected one of {}, or all",
                        did_you_mean(name, names.iter().copied()),
                        names.join(", ")
                    ),
                }
                .into());
            }
        }
    }
    Ok(known
        .into_iter()
        .filter(|c| wanted.contains(&c.name))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configurations_are_selected_by_name() {
        let names: Vec<String> = select_configurations(&[])
            .unwrap()
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(names, ["rig"]);
        assert_eq!(select_configurations(&["all".into()]).unwrap().len(), 6);
        let two = select_configurations(&["rig-delay".into(), "rig,rig".into()]).unwrap();
        assert_eq!(two.len(), 2);
        assert_eq!(two[0].name, "rig");
        let err = select_configurations(&["rig-delya".into()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("did you mean `rig-delay`"), "{err}");
    }
}
