//! Everything the report computes through the FMUs: boundaries, grids and recorded
//! runs, on one [`Engine`].
//!
//! The 1-D boundary search is the one of [`an_choi::sweep`] (a scan of `theta0` over
//! `(0, pi/2]`, then interval halving of the first failing interval down to 0.001
//! rad), written here with plain bisection: `sweep::boundaries` tries several points
//! per interval when it has more threads than intervals, so its last digit can depend
//! on the number of cores, and the report must not.

use std::f64::consts::FRAC_PI_2;

use an_choi::sweep::{
    self, BoundarySettings, Cell, Configuration, Criterion, CriterionObserver, EarlyStop, Engine,
    GridAxes, GridMap, Job, Law, Outcome, Settings, Shard, Unit, Verdict,
};
use harness::Scenario;
use harness::import::Value;
use harness::observer::MemoryRecorder;

use crate::Result;

/// The configuration the experiment ran in: the rig, reading the encoders, with the
/// gains scaled by the paper's 1.2.
pub const EXPERIMENT: &str = "rig-encoders-gains-1.2";

/// 10 ms sampling and communication step with the accurate integrator: the reference
/// of the 10 ms Euler candidates.
pub const SAMPLED_10MS: &str = "sampled-10ms";

/// The near-continuous configuration of [`sweep::configurations`].
pub const NEAR_CONTINUOUS: &str = "near-continuous";

/// The rig configuration of [`sweep::configurations`].
pub const RIG: &str = "rig";

/// Which configuration a discrepancy candidate modifies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Family {
    /// The paper's simulation, as closely as the FMUs get: [`NEAR_CONTINUOUS`].
    NearContinuous,
    /// The rig, [`RIG`].
    Rig,
}

impl Family {
    /// Both, the paper's simulation first.
    pub const BOTH: [Family; 2] = [Family::NearContinuous, Family::Rig];

    /// The name of the configuration the family starts from.
    pub fn base(self) -> &'static str {
        match self {
            Family::NearContinuous => NEAR_CONTINUOUS,
            Family::Rig => RIG,
        }
    }
}

/// One candidate explanation of the printed boundaries.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Its label in the report.
    pub label: String,
    /// The configuration it modifies.
    pub family: Family,
    /// The configuration that runs it.
    pub configuration: Configuration,
    /// The configuration it is compared with: the same but for the candidate's change.
    pub reference: String,
}

/// A derived configuration: `base` with more start values and perhaps another step.
fn derived(base: &Configuration, name: &str, description: &str, set: &[String]) -> Configuration {
    let mut c = base.clone();
    c.name = name.to_string();
    c.description = description.to_string();
    c.set.extend(set.iter().cloned());
    c
}

/// Looks a configuration up by name.
pub fn find<'a>(configurations: &'a [Configuration], name: &str) -> &'a Configuration {
    configurations
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| unreachable!("configuration {name} is defined"))
}

/// The rig's sample period, s: the controller FMU's default, which the built-in
/// scenario's communication step matches.
pub fn rig_period() -> f64 {
    pendulum_model::control::ControllerConfig::default().sample_period
}

/// The name of the configuration sampled every `ms` milliseconds with the accurate
/// integrator.
pub fn sampled_name(ms: u32) -> String {
    format!("sampled-{ms}ms")
}

/// The configurations of the main table: the six of [`sweep::configurations`], the
/// experiment's, and one sampled at each Euler step of the study shorter than the
/// rig's sample period ([`SAMPLED_10MS`]).
pub fn main_configurations() -> Vec<Configuration> {
    let mut all = sweep::configurations();
    let rig = find(&all, RIG).clone();
    let mut experiment = derived(
        &rig,
        EXPERIMENT,
        &format!(
            "the experiment of section V: the rig, the controller reading the encoders, all gains x{}",
            crate::paper::EXPERIMENT_GAIN_SCALE
        ),
        &[format!(
            "controller.gain_scale={}",
            crate::paper::EXPERIMENT_GAIN_SCALE
        )],
    );
    experiment.encoders = true;
    all.push(experiment);
    for ms in EULER_STEPS_MS {
        let h = seconds(ms);
        if f64::from(ms) / 1000.0 >= rig_period() * (1.0 - 1e-9) {
            continue;
        }
        let mut sampled = derived(
            &rig,
            &sampled_name(ms),
            &format!(
                "{ms} ms sampling and communication step, backward-difference rates, true theta and z"
            ),
            &[format!("controller.sample_period={h}")],
        );
        sampled.step = Some(f64::from(ms) / 1000.0);
        all.push(sampled);
    }
    all
}

/// The Euler steps of the study, ms: what a simulation of the paper's era would
/// likely use.
pub const EULER_STEPS_MS: [u32; 2] = [10, 20];

/// The voltage saturations of the study, V.
pub const U_LIMITS_V: [u32; 2] = [10, 15];

/// The `integrator` codes of the plant FMU's Euler schemes.
const EULERS: [(i32, &str); 2] = [(2, "explicit"), (3, "implicit")];

/// `ms` milliseconds in seconds, as text that parses back exactly (`0.01`).
fn seconds(ms: u32) -> String {
    format!("{}", f64::from(ms) / 1000.0)
}

/// The candidate explanations of the discrepancy study, for both families.
pub fn candidates(main: &[Configuration]) -> Vec<Candidate> {
    let rig = find(main, RIG);
    let rig_period_ms = (rig_period() * 1000.0).round() as u32;
    let mut out = Vec::new();
    for family in Family::BOTH {
        let base = find(main, family.base());
        let prefix = match family {
            Family::NearContinuous => "nc",
            Family::Rig => "rig",
        };
        for (code, scheme) in EULERS {
            for ms in EULER_STEPS_MS {
                let label = format!("{scheme} Euler, {ms} ms");
                let set = [
                    format!("plant.integrator={code}"),
                    format!("plant.integrator_step={}", seconds(ms)),
                ];
                let on_rig = |name: String| {
                    let description = format!(
                        "the rig, the plant integrated by {scheme} Euler with a {ms} ms step"
                    );
                    derived(rig, &name, &description, &set)
                };
                // The plant cannot take sub-steps longer than a communication step, so
                // in the near-continuous family an Euler step of h needs a
                // communication step (and a controller sample) of h; the reference is
                // the same sampling with the accurate integrator. At the rig's sample
                // period that is the rig's candidate itself.
                let (configuration, reference) = match family {
                    Family::NearContinuous if ms == rig_period_ms => (
                        on_rig(format!("rig-euler-{scheme}-{ms}ms")),
                        RIG.to_string(),
                    ),
                    Family::NearContinuous => {
                        let sampled = find(main, &sampled_name(ms));
                        let description = format!(
                            "{} Euler with a {ms} ms step; the controller samples every {ms} ms (the communication step)",
                            capitalized(scheme)
                        );
                        let name = format!("{prefix}-euler-{scheme}-{ms}ms");
                        (
                            derived(sampled, &name, &description, &set),
                            sampled.name.clone(),
                        )
                    }
                    Family::Rig => (
                        on_rig(format!("{prefix}-euler-{scheme}-{ms}ms")),
                        RIG.to_string(),
                    ),
                };
                out.push(Candidate {
                    label,
                    family,
                    configuration,
                    reference,
                });
            }
        }
        let mut simple: Vec<(String, String, String)> = vec![
            (
                "J read as the inertia about the pivot".to_string(),
                "j-pivot".to_string(),
                "plant.inertia_about_pivot=true".to_string(),
            ),
            (
                "J left out (J = 0)".to_string(),
                "j-zero".to_string(),
                "plant.J=0".to_string(),
            ),
            (
                format!(
                    "l = {} m, half the {} cm rod",
                    crate::paper::half_rod(),
                    crate::paper::ROD_LENGTH_CM
                ),
                format!("l-{}", crate::paper::half_rod()),
                format!("plant.l={}", crate::paper::half_rod()),
            ),
        ];
        for limit in U_LIMITS_V {
            simple.push((
                format!("u saturated at ±{limit} V"),
                format!("u-limit-{limit}"),
                format!("controller.u_limit={limit}"),
            ));
        }
        simple.push((
            format!(
                "rail limit at ±{} m, for the {} m rail",
                crate::paper::half_rail(),
                crate::paper::RAIL_LENGTH
            ),
            format!("rail-{}m", crate::paper::half_rail()),
            format!("plant.rail_limit={}", crate::paper::half_rail()),
        ));
        for (label, suffix, set) in simple {
            let name = format!("{prefix}-{suffix}");
            let description = format!("{} with {set}", base.name);
            out.push(Candidate {
                label,
                family,
                configuration: derived(base, &name, &description, &[set]),
                reference: base.name.clone(),
            });
        }
    }
    out
}

fn capitalized(text: &str) -> String {
    let mut chars = text.chars();
    chars
        .next()
        .map(|c| c.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

/// The 1-D boundary of one configuration and law.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// The configuration.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// The scan step used, rad.
    pub scan_step: f64,
    /// The largest tried `theta0` below which every tried one succeeds, rad.
    pub boundary: f64,
    /// The smallest failing `theta0`, rad.
    pub first_failure: f64,
    /// How the run from `first_failure` failed.
    pub failure: Outcome,
    /// Scan points above the first failure that succeed anyway.
    pub successes_above: Vec<f64>,
    /// Runs made.
    pub runs: usize,
}

/// What one boundary search is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryRequest {
    /// Index of the configuration in the engine.
    pub configuration: usize,
    /// The law.
    pub law: Law,
    /// The scan step, rad.
    pub scan_step: f64,
}

struct Search {
    lo: f64,
    hi: f64,
    failure: Outcome,
    above: Vec<f64>,
    runs: usize,
}

/// The boundary of every request: all scans in one parallel batch, then one batch per
/// bisection round. `resolution` is the width of the final interval, rad.
pub fn boundaries(
    engine: &Engine,
    requests: &[BoundaryRequest],
    resolution: f64,
) -> Result<Vec<Boundary>> {
    let scans: Vec<Vec<f64>> = requests
        .iter()
        .map(|r| {
            BoundarySettings {
                scan_step: r.scan_step,
                resolution,
                theta_max: FRAC_PI_2,
            }
            .scan_points()
        })
        .collect();
    let job = |r: &BoundaryRequest, theta0: f64| Job {
        configuration: r.configuration,
        law: r.law,
        theta0,
        theta_dot0: 0.0,
    };
    let jobs: Vec<Job> = requests
        .iter()
        .zip(&scans)
        .flat_map(|(r, scan)| scan.iter().map(move |&t| job(r, t)))
        .collect();
    let outcomes = engine.run(&jobs, &())?;
    let mut searches = Vec::with_capacity(requests.len());
    let mut rest = &outcomes[..];
    for scan in &scans {
        let (chunk, tail) = rest.split_at(scan.len());
        rest = tail;
        // pi/2, the last scan point, fails at t = 0 by the criterion.
        let k = chunk
            .iter()
            .position(|o| !o.success())
            .unwrap_or(chunk.len() - 1);
        searches.push(Search {
            lo: if k == 0 { 0.0 } else { scan[k - 1] },
            hi: scan[k],
            failure: chunk[k].clone(),
            above: (k + 1..scan.len())
                .filter(|&i| chunk[i].success())
                .map(|i| scan[i])
                .collect(),
            runs: scan.len(),
        });
    }
    loop {
        let open: Vec<usize> = (0..searches.len())
            .filter(|&i| searches[i].hi - searches[i].lo > resolution * (1.0 + 1e-9))
            .collect();
        if open.is_empty() {
            break;
        }
        let jobs: Vec<Job> = open
            .iter()
            .map(|&i| job(&requests[i], 0.5 * (searches[i].lo + searches[i].hi)))
            .collect();
        let outcomes = engine.run(&jobs, &())?;
        for ((&i, job), outcome) in open.iter().zip(&jobs).zip(outcomes) {
            let s = &mut searches[i];
            s.runs += 1;
            if outcome.success() {
                s.lo = job.theta0;
            } else {
                s.hi = job.theta0;
                s.failure = outcome;
            }
        }
    }
    Ok(requests
        .iter()
        .zip(searches)
        .map(|(r, s)| Boundary {
            configuration: engine.configurations()[r.configuration].name.clone(),
            law: r.law,
            scan_step: r.scan_step,
            boundary: s.lo,
            first_failure: s.hi,
            failure: s.failure,
            successes_above: s.above,
            runs: s.runs,
        })
        .collect())
}

/// The 2-D grid of each configuration (by index) under each law, in that order.
pub fn grids(engine: &Engine, configurations: &[usize], axes: &GridAxes) -> Result<Vec<GridMap>> {
    let units: Vec<Unit> = configurations
        .iter()
        .flat_map(|&configuration| Law::BOTH.map(|law| Unit { configuration, law }))
        .collect();
    let cells: Vec<Cell> = sweep::grid(engine, &units, axes, Shard::WHOLE, &())?;
    Ok(cells
        .chunks(axes.points())
        .map(|chunk| GridMap {
            configuration: chunk[0].configuration.clone(),
            law: chunk[0].law,
            theta0: axes.theta0.values(),
            theta_dot0: axes.theta_dot0.values(),
            outcomes: chunk.iter().map(|c| c.outcome.clone()).collect(),
        })
        .collect())
}

/// A recorded closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The configuration.
    pub configuration: String,
    /// The law.
    pub law: Law,
    /// Initial angle, rad.
    pub theta0: f64,
    /// Communication times, s.
    pub t: Vec<f64>,
    /// `plant.theta`, rad.
    pub theta: Vec<f64>,
    /// `plant.theta_dot`, rad/s.
    pub theta_dot: Vec<f64>,
    /// `plant.z`, m.
    pub z: Vec<f64>,
    /// `plant.z_dot`, m/s.
    pub z_dot: Vec<f64>,
    /// `controller.u`, V.
    pub u: Vec<f64>,
    /// The criterion's verdict; the recording stops where the pendulum falls.
    pub outcome: Outcome,
}

impl Trajectory {
    /// The last recorded time at which `|theta| > band`: `Some(0.0)` if never, `None`
    /// when `|theta| > band` at the last recorded point (or the run failed).
    pub fn settling_time(&self, band: f64) -> Option<f64> {
        if !self.outcome.success() {
            return None;
        }
        match self.theta.iter().rposition(|th| th.abs() > band) {
            None => Some(0.0),
            Some(i) if i + 1 == self.theta.len() => None,
            Some(i) => Some(self.t[i]),
        }
    }

    /// The largest `|z|` at or after `from` s, m.
    pub fn max_abs_z(&self, from: f64) -> f64 {
        self.t
            .iter()
            .zip(&self.z)
            .filter(|(t, _)| **t >= from - 1e-9)
            .map(|(_, z)| z.abs())
            .fold(0.0, f64::max)
    }

    /// The largest `|theta|` at or after `from` s, rad.
    pub fn max_abs_theta(&self, from: f64) -> f64 {
        self.t
            .iter()
            .zip(&self.theta)
            .filter(|(t, _)| **t >= from - 1e-9)
            .map(|(_, th)| th.abs())
            .fold(0.0, f64::max)
    }

    /// The largest `|u|`, V.
    pub fn max_abs_u(&self) -> f64 {
        self.u.iter().map(|u| u.abs()).fold(0.0, f64::max)
    }
}

/// Runs `configuration` under `law` from `theta0` (other states 0) and records it,
/// judged by the criterion; a run that falls is recorded up to the fall.
pub fn trajectory(
    base: &Scenario,
    criterion: &Criterion,
    configuration: &Configuration,
    law: Law,
    theta0: f64,
) -> Result<Trajectory> {
    let scenario = configuration.scenario(base, &[], criterion)?;
    let mut simulation = harness::Simulation::new(&scenario)?;
    simulation.reset(&[
        ("plant.theta0", Value::Real(theta0)),
        ("controller.nonlinear", Value::Boolean(law.is_nonlinear())),
    ])?;
    let mut recorder = MemoryRecorder::new();
    // A fall decides the verdict: the stop hook ends the run there.
    let mut judge = CriterionObserver::stopping(*criterion, EarlyStop::Fell);
    simulation.start(&mut [&mut recorder, &mut judge])?;
    let result = simulation.run(&mut [&mut recorder, &mut judge]);
    let outcome = judge.outcome(result.as_ref().err());
    let column = |name: &str| recorder.reals(name).unwrap_or_default();
    Ok(Trajectory {
        configuration: configuration.name.clone(),
        law,
        theta0,
        t: recorder
            .times_ns
            .iter()
            .map(|&ns| ns as f64 * 1e-9)
            .collect(),
        theta: column("plant.theta"),
        theta_dot: column("plant.theta_dot"),
        z: column("plant.z"),
        z_dot: column("plant.z_dot"),
        u: column("controller.u"),
        outcome,
    })
}

/// The engine for these configurations, on the base scenario with the issue's
/// criterion.
pub fn engine(
    base: &Scenario,
    configurations: Vec<Configuration>,
    threads: Option<usize>,
) -> Result<Engine> {
    Ok(Engine::new(
        Settings::new(base.clone()),
        configurations,
        threads,
    )?)
}

/// Whether an outcome is a fall.
pub fn fell(outcome: &Outcome) -> bool {
    outcome.verdict == Verdict::Fell
}
