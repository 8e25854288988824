//! The controller's variable table and its FMI model.

use fmu_export::{FmuModel, LOG_CATEGORIES, StepError};
use model_description::{
    BooleanVar, CoSimulationCaps, DefaultExperiment, IntegerVar, Kind, ModelInfo, RealVar,
    ScalarVariable, value_reference,
};
use pendulum_model::control::{ControllerConfig, Law, SampledController};

/// The controller FMU: the measurements set at this communication point, and the
/// sampled controller with the samples it has taken.
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearController {
    /// Measured pendulum angle at this communication point \[rad\].
    pub theta: f64,
    /// Measured cart position at this communication point \[m\].
    pub z: f64,
    /// The settings, as set by the importer.
    pub config: ControllerConfig,
    /// The controller, rebuilt from `config` whenever a parameter changes (parameters
    /// are fixed, so that happens only before the first sample).
    pub sampler: SampledController,
}

impl NonlinearController {
    fn configure(&mut self, change: impl FnOnce(&mut ControllerConfig)) {
        change(&mut self.config);
        self.sampler = SampledController::new(self.config.clone());
    }

    fn gain(&mut self, i: usize, v: f64) {
        self.configure(|c| c.kp[i] = v);
    }

    fn rates(&self) -> (f64, f64) {
        self.sampler.rate_estimates(self.theta, self.z)
    }
}

type Var = ScalarVariable<NonlinearController>;

const fn parameter_real(
    unit: Option<&'static str>,
    start: f64,
    get: fn(&NonlinearController) -> f64,
    set: fn(&mut NonlinearController, f64),
) -> Kind<NonlinearController> {
    Kind::Real(RealVar::settable(unit, start, get, set))
}

/// Every input and parameter `u` may depend on during initialization.
const U_INITIAL_DEPENDENCIES: &[&str] = &[
    "theta",
    "z",
    "nonlinear",
    "kp1",
    "kp2",
    "kp3",
    "kp4",
    "gain_scale",
    "beta",
    "g",
    "delay_samples",
    "u_limit",
];

/// The controller's defaults, the start values of the table's parameters.
const DEFAULT: ControllerConfig = ControllerConfig::DEFAULT;

/// The variable table. A variable's value reference is its index.
pub static VARIABLES: &[ScalarVariable<NonlinearController>] = &[
    Var::input(
        "theta",
        "measured pendulum angle from the upward vertical",
        Kind::Real(RealVar::settable(Some("rad"), 0.0, |c| c.theta, |c, v| c.theta = v)),
    ),
    Var::input(
        "z",
        "measured cart position",
        Kind::Real(RealVar::settable(Some("m"), 0.0, |c| c.z, |c, v| c.z = v)),
    ),
    Var::output(
        "u",
        "control voltage applied at this sample: computed from the inputs set now and the sample stored by the previous communication step (delayed by delay_samples, saturated at u_limit)",
        Kind::Real(RealVar::output(Some("V"), |c| c.sampler.applied_output(c.theta, c.z))),
    )
    .depending_on(&["theta", "z"])
    .initially_depending_on(U_INITIAL_DEPENDENCIES),
    Var::output(
        "theta_dot_est",
        "backward-difference estimate of the pendulum rate at this sample, (theta_k - theta_(k-1)) / sample_period; 0 at the first sample",
        Kind::Real(RealVar::output(Some("rad/s"), |c| c.rates().0)),
    )
    .depending_on(&["theta", "z"]),
    Var::output(
        "z_dot_est",
        "backward-difference estimate of the cart velocity at this sample, (z_k - z_(k-1)) / sample_period; 0 at the first sample",
        Kind::Real(RealVar::output(Some("m/s"), |c| c.rates().1)),
    )
    .depending_on(&["theta", "z"]),
    Var::parameter(
        "nonlinear",
        "true: the paper's nonlinear law (eqs 16-25); false: the linear law u = kp . x (eq 32)",
        Kind::Boolean(BooleanVar::settable(matches!(DEFAULT.law, Law::Nonlinear), |c| c.config.law == Law::Nonlinear, |c, v| {
            c.configure(|cfg| cfg.law = if v { Law::Nonlinear } else { Law::Linear })
        })),
    ),
    Var::parameter(
        "kp1",
        "gain on theta, eq (29)",
        parameter_real(Some("V/rad"), DEFAULT.kp[0], |c| c.config.kp[0], |c, v| c.gain(0, v)),
    ),
    Var::parameter(
        "kp2",
        "gain on theta_dot, eq (29)",
        parameter_real(Some("V.s/rad"), DEFAULT.kp[1], |c| c.config.kp[1], |c, v| c.gain(1, v)),
    ),
    Var::parameter(
        "kp3",
        "gain on z, eq (29)",
        parameter_real(Some("V/m"), DEFAULT.kp[2], |c| c.config.kp[2], |c, v| c.gain(2, v)),
    ),
    Var::parameter(
        "kp4",
        "gain on z_dot, eq (29)",
        parameter_real(Some("V.s/m"), DEFAULT.kp[3], |c| c.config.kp[3], |c, v| c.gain(3, v)),
    ),
    Var::parameter(
        "gain_scale",
        "multiplies all four gains (the experiment used about 1.2)",
        parameter_real(None, DEFAULT.gain_scale, |c| c.config.gain_scale, |c, v| {
            c.configure(|cfg| cfg.gain_scale = v)
        }),
    ),
    Var::parameter(
        "beta",
        "beta = G/(M+m) of the model the nonlinear law was designed for (Table 1)",
        parameter_real(
            Some("m/s2/V"),
            DEFAULT.beta,
            |c| c.config.beta,
            |c, v| c.configure(|cfg| cfg.beta = v),
        ),
    ),
    Var::parameter(
        "g",
        "gravitational acceleration used by the nonlinear law",
        parameter_real(Some("m/s2"), DEFAULT.gravity, |c| c.config.gravity, |c, v| {
            c.configure(|cfg| cfg.gravity = v)
        }),
    ),
    Var::parameter(
        "sample_period",
        "sampling period; every communication step must be exactly this long",
        Kind::Real(
            RealVar::<NonlinearController>::settable(Some("s"), DEFAULT.sample_period, |c| c.config.sample_period, |c, v| {
                c.configure(|cfg| cfg.sample_period = v)
            })
            .with_min(1e-9),
        ),
    ),
    Var::parameter(
        "delay_samples",
        "samples between computing u and applying it: 0 applies it at once, 1 is the one-sample delay of eq (30); u is 0 until the first delayed value arrives",
        Kind::Integer(IntegerVar::settable(
            DEFAULT.delay_samples as i32,
            0,
            1000,
            |c| c.config.delay_samples as i32,
            |c, v| c.configure(|cfg| cfg.delay_samples = v.max(0) as u32),
        )),
    ),
    Var::parameter(
        "u_limit",
        "symmetric saturation of u; 0 turns it off",
        Kind::Real(
            RealVar::<NonlinearController>::settable(Some("V"), DEFAULT.u_limit, |c| c.config.u_limit, |c, v| {
                c.configure(|cfg| cfg.u_limit = v)
            })
            .with_min(0.0),
        ),
    ),
];

const EQUATIONS_HTML: &str = r#"<p>Only <code>theta</code> and <code>z</code> are measured. At sample <code>k</code> the rates are backward differences (eq 31), 0 at the first sample:</p>
<pre>theta_dot_est = (theta_k - theta_(k-1)) / sample_period,   z_dot_est = (z_k - z_(k-1)) / sample_period</pre>
<p>With <code>kp = gain_scale [kp1, kp2, kp3, kp4]</code> and <code>x = [theta, theta_dot_est, z, z_dot_est]</code>:</p>
<p>Linear law (<code>nonlinear = false</code>), eq (32):</p>
<pre>u = kp1 theta + kp2 theta_dot + kp3 z + kp4 z_dot</pre>
<p>Nonlinear law (<code>nonlinear = true</code>), eqs (16)-(25) with <code>k1 = -beta kp1</code>, <code>k2 = -beta kp2</code>, <code>k3 = -kp3</code>, <code>k4 = -kp4</code>, <code>q = 1/beta</code>:</p>
<pre>u = kp3 z + kp4 z_dot + (kp1 theta + kp2 theta_dot + (g sin(theta) - g theta) / beta) / cos(theta)</pre>
<p>It equals the linear law to first order near upright and is undefined at <code>|theta| = pi/2</code>. The result is clamped to <code>[-u_limit, u_limit]</code> when <code>u_limit &gt; 0</code>.</p>
<p>Sampling: at communication point <code>t_k</code> the master sets <code>theta</code> and <code>z</code> and reads <code>u</code>; the communication step from <code>t_k</code> (<code>fmi2DoStep</code> or <code>fmi3DoStep</code>, of length <code>sample_period</code>) stores them as the previous sample. With <code>delay_samples = d &gt; 0</code> the <code>u</code> read at sample <code>k</code> is the one computed at sample <code>k - d</code> (0 before that).</p>"#;

/// Everything about the controller FMU that is not a variable.
pub static INFO: ModelInfo = ModelInfo {
    model_name: "NonlinearController",
    model_identifier: "NonlinearController",
    description: "Sampled nonlinear (or linear) stabilizing controller of An and Choi (1995) with backward-difference rates",
    author: "an-choi-fmu contributors",
    version: env!("CARGO_PKG_VERSION"),
    generation_tool: concat!("fmu-export ", env!("CARGO_PKG_VERSION")),
    co_simulation: Some(CoSimulationCaps {
        can_handle_variable_communication_step_size: false,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
    }),
    model_exchange: None,
    log_categories: LOG_CATEGORIES,
    default_experiment: Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 10.0,
        step_size: DEFAULT.sample_period,
        tolerance: None,
    }),
    equations_html: EQUATIONS_HTML,
};

/// The value reference of a variable of [`VARIABLES`].
const fn vr(name: &str) -> u32 {
    value_reference(VARIABLES, name)
}

/// Value references of the inputs and outputs, for the partial derivatives.
const THETA_VR: u32 = vr("theta");
const Z_VR: u32 = vr("z");
const U_VR: u32 = vr("u");
const THETA_DOT_VR: u32 = vr("theta_dot_est");
const Z_DOT_VR: u32 = vr("z_dot_est");

/// Relative tolerance on `h == sample_period`.
const PERIOD_TOLERANCE: f64 = 1e-9;

impl FmuModel for NonlinearController {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [ScalarVariable<Self>] {
        VARIABLES
    }

    fn new() -> Self {
        let config = ControllerConfig::default();
        NonlinearController {
            theta: 0.0,
            z: 0.0,
            sampler: SampledController::new(config.clone()),
            config,
        }
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        self.config.validate()
    }

    fn internal_state(&self) -> Vec<f64> {
        self.sampler.memory()
    }

    fn restore_internal_state(&mut self, words: &[f64]) -> Result<(), String> {
        self.sampler.restore_memory(words)
    }

    fn partial_derivative(&self, unknown: u32, known: u32) -> Option<f64> {
        let (du_dtheta, du_dz) = self.sampler.applied_output_partials(self.theta, self.z);
        let rate = self.sampler.rate_factor();
        match (unknown, known) {
            (U_VR, THETA_VR) => Some(du_dtheta),
            (U_VR, Z_VR) => Some(du_dz),
            (THETA_DOT_VR, THETA_VR) | (Z_DOT_VR, Z_VR) => Some(rate),
            (THETA_DOT_VR | Z_DOT_VR, THETA_VR | Z_VR) => Some(0.0),
            _ => None,
        }
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), StepError> {
        let period = self.config.sample_period;
        if (h - period).abs() > PERIOD_TOLERANCE * period {
            return Err(StepError::Error(format!(
                "communicationStepSize {h} s differs from sample_period {period} s; the controller takes one sample per step, so every step must be sample_period long"
            )));
        }
        self.sampler.complete_sample(self.theta, self.z);
        Ok(())
    }
}
