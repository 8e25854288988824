//! The plant's variable table and its FMI model.

use fmu_export::{FmuModel, LOG_CATEGORIES, StepError};
use model_description::{
    BooleanVar, Causality, CoSimulationCaps, DefaultExperiment, IntegerVar, Kind,
    ModelExchangeCaps, ModelInfo, RealVar, ScalarVariable, Variability, value_reference,
};
use pendulum_model::PlantParams;
use pendulum_model::plant::{
    AdvanceError, CartCoupling, CartPendulum, DEFAULT_MAX_SUBSTEP, Integrator, State, derivatives,
    jacobians, quantize,
};

/// The cart-pendulum FMU: parameters as set by the importer, and the simulated plant.
#[derive(Debug, Clone, PartialEq)]
pub struct InvertedPendulum {
    /// Amplifier voltage \[V\], held over each communication step.
    pub u: f64,
    /// The initial state, from `theta0`, `theta_dot0`, `z0`, `z_dot0`.
    pub initial: State,
    pub coupled: bool,
    pub theta_resolution: f64,
    pub z_resolution: f64,
    /// `integrator` as its FMI Integer code.
    pub integrator_code: i32,
    /// The physical parameters as the importer set them.
    pub params: PlantParams,
    /// Whether `J` is the inertia about the pivot rather than about the centre of mass.
    pub inertia_about_pivot: bool,
    /// The simulated plant; its parameters are the FMU's parameters.
    pub plant: CartPendulum,
}

impl InvertedPendulum {
    /// Changes one physical parameter as the importer set it, and the parameters the
    /// simulated plant uses with it.
    fn set_param(&mut self, change: impl FnOnce(&mut PlantParams)) {
        change(&mut self.params);
        self.plant.params = self.effective_params();
    }

    /// The parameters of the equations: the importer's, except that with
    /// `inertia_about_pivot` the given `J` is the whole pivot inertia `J + m l^2`.
    fn effective_params(&self) -> PlantParams {
        let mut p = self.params;
        if self.inertia_about_pivot {
            p.inertia -= p.pendulum_mass * p.com_distance * p.com_distance;
        }
        p
    }

    fn state(&self) -> State {
        self.plant.state()
    }

    /// `dx/dt` at the current state and input.
    fn state_derivative(&self) -> [f64; 4] {
        derivatives(
            &self.state(),
            self.u,
            &self.plant.params,
            self.plant.coupling,
        )
        .to_array()
    }

    /// Sets one component of the initial state; before initialization the current
    /// state is the initial state, so the outputs show it.
    fn set_initial(&mut self, change: impl FnOnce(&mut State, f64), v: f64) {
        change(&mut self.initial, v);
        self.plant.set_state(self.initial);
    }
}

/// `integrator` codes.
const INTEGRATORS: [(i32, Integrator); 4] = [
    (0, Integrator::DormandPrince5),
    (1, Integrator::Rk4),
    (2, Integrator::ExplicitEuler),
    (3, Integrator::ImplicitEuler),
];

const fn real(
    unit: &'static str,
    start: f64,
    get: fn(&InvertedPendulum) -> f64,
    set: fn(&mut InvertedPendulum, f64),
) -> Kind<InvertedPendulum> {
    Kind::Real(RealVar::settable(Some(unit), start, get, set))
}

type Var = ScalarVariable<InvertedPendulum>;

/// The variable table. A variable's value reference is its index.
pub static VARIABLES: &[ScalarVariable<InvertedPendulum>] = &[
    Var::input(
        "u",
        "amplifier voltage, held constant over each communication step",
        Kind::Real(RealVar::settable(Some("V"), 0.0, |p| p.u, |p, v| p.u = v)),
    ),
    Var::output(
        "theta",
        "pendulum angle from the upward vertical, positive in the direction the cart must move to bring it back",
        Kind::Real(RealVar::<InvertedPendulum>::output(Some("rad"), |p| p.state().theta).with_nominal(1.0)),
    )
    .depending_on(&["theta"])
    .initially_depending_on(&["theta0"]),
    Var::output(
        "theta_dot",
        "pendulum angular rate",
        Kind::Real(RealVar::<InvertedPendulum>::output(Some("rad/s"), |p| p.state().theta_dot).with_nominal(1.0)),
    )
    .depending_on(&["theta_dot"])
    .initially_depending_on(&["theta_dot0"]),
    Var::output(
        "z",
        "cart position on the rail",
        Kind::Real(RealVar::<InvertedPendulum>::output(Some("m"), |p| p.state().z).with_nominal(1.0)),
    )
    .depending_on(&["z"])
    .initially_depending_on(&["z0"]),
    Var::output(
        "z_dot",
        "cart velocity",
        Kind::Real(RealVar::<InvertedPendulum>::output(Some("m/s"), |p| p.state().z_dot).with_nominal(1.0)),
    )
    .depending_on(&["z_dot"])
    .initially_depending_on(&["z_dot0"]),
    Var::output(
        "theta_enc",
        "pendulum encoder reading: theta quantized to whole counts of theta_resolution, truncated toward zero",
        Kind::Real(RealVar::output(Some("rad"), |p| {
            quantize(p.state().theta, p.theta_resolution)
        })),
    )
    .depending_on(&["theta"])
    .initially_depending_on(&["theta0", "theta_resolution"]),
    Var::output(
        "z_enc",
        "cart encoder reading: z quantized to whole counts of z_resolution, truncated toward zero",
        Kind::Real(RealVar::output(Some("m"), |p| quantize(p.state().z, p.z_resolution))),
    )
    .depending_on(&["z"])
    .initially_depending_on(&["z0", "z_resolution"]),
    Var::parameter(
        "theta0",
        "initial pendulum angle",
        real("rad", 0.0, |p| p.initial.theta, |p, v| p.set_initial(|s, v| s.theta = v, v)),
    ),
    Var::parameter(
        "theta_dot0",
        "initial pendulum angular rate",
        real("rad/s", 0.0, |p| p.initial.theta_dot, |p, v| {
            p.set_initial(|s, v| s.theta_dot = v, v)
        }),
    ),
    Var::parameter(
        "z0",
        "initial cart position",
        real("m", 0.0, |p| p.initial.z, |p, v| p.set_initial(|s, v| s.z = v, v)),
    ),
    Var::parameter(
        "z_dot0",
        "initial cart velocity",
        real("m/s", 0.0, |p| p.initial.z_dot, |p, v| p.set_initial(|s, v| s.z_dot = v, v)),
    ),
    Var::parameter(
        "M",
        "cart mass, with its payload (Table 1)",
        real("kg", PlantParams::TABLE_1.cart_mass, |p| p.params.cart_mass, |p, v| {
            p.set_param(|params| params.cart_mass = v)
        }),
    ),
    Var::parameter(
        "m",
        "pendulum mass (Table 1)",
        real("kg", PlantParams::TABLE_1.pendulum_mass, |p| p.params.pendulum_mass, |p, v| {
            p.set_param(|params| params.pendulum_mass = v)
        }),
    ),
    Var::parameter(
        "l",
        "distance from the pivot to the pendulum's centre of mass (Table 1)",
        real("m", PlantParams::TABLE_1.com_distance, |p| p.params.com_distance, |p, v| {
            p.set_param(|params| params.com_distance = v)
        }),
    ),
    Var::parameter(
        "J",
        "pendulum inertia about its centre of mass (Table 1)",
        real("kg.m2", PlantParams::TABLE_1.inertia, |p| p.params.inertia, |p, v| {
            p.set_param(|params| params.inertia = v)
        }),
    ),
    Var::parameter(
        "c",
        "viscous friction at the pivot (Table 1)",
        real("kg.m2/s", PlantParams::TABLE_1.pivot_friction, |p| p.params.pivot_friction, |p, v| {
            p.set_param(|params| params.pivot_friction = v)
        }),
    ),
    Var::parameter(
        "F",
        "viscous friction of the cart and motor (Table 1)",
        real("kg/s", PlantParams::TABLE_1.cart_friction, |p| p.params.cart_friction, |p, v| {
            p.set_param(|params| params.cart_friction = v)
        }),
    ),
    Var::parameter(
        "G",
        "motor force per volt of amplifier input (Table 1)",
        real("N/V", PlantParams::TABLE_1.motor_gain, |p| p.params.motor_gain, |p, v| {
            p.set_param(|params| params.motor_gain = v)
        }),
    ),
    Var::parameter(
        "g",
        "gravitational acceleration (Table 1)",
        real("m/s2", PlantParams::TABLE_1.gravity, |p| p.params.gravity, |p, v| {
            p.set_param(|params| params.gravity = v)
        }),
    ),
    Var::parameter(
        "coupled",
        "true: the cart follows eq (5), with the pendulum's reaction force; false: the paper's decoupled eq (6)",
        Kind::Boolean(BooleanVar::settable(true, |p| p.coupled, |p, v| {
            p.coupled = v;
            p.plant.coupling = if v { CartCoupling::Coupled } else { CartCoupling::Decoupled };
        })),
    ),
    Var::parameter(
        "theta_resolution",
        "pendulum encoder resolution (2 pi / 2500 for the rig's 2500-pulse encoder); 0 turns quantization off",
        Kind::Real(
            RealVar::<InvertedPendulum>::settable(Some("rad"), std::f64::consts::TAU / 2500.0, |p| p.theta_resolution, |p, v| {
                p.theta_resolution = v
            })
            .with_min(0.0),
        ),
    ),
    Var::parameter(
        "z_resolution",
        "cart encoder resolution (2.11 mm per pulse on the rig); 0 turns quantization off",
        Kind::Real(
            RealVar::<InvertedPendulum>::settable(Some("m"), 0.00211, |p| p.z_resolution, |p, v| p.z_resolution = v)
                .with_min(0.0),
        ),
    ),
    Var::parameter(
        "integrator",
        "fixed-step integration scheme: 0 = Dormand-Prince 5 (fifth order, default), 1 = classical Runge-Kutta 4, 2 = explicit Euler, 3 = implicit Euler (Newton with the analytic Jacobian)",
        Kind::Integer(IntegerVar::settable(0, 0, 3, |p| p.integrator_code, |p, v| {
            p.integrator_code = v;
            if let Some((_, integrator)) = INTEGRATORS.iter().find(|(code, _)| *code == v) {
                p.plant.integrator = *integrator;
            }
        })),
    ),
    Var::parameter(
        "integrator_step",
        "largest integrator sub-step; each communication step is split into equal sub-steps no longer than this",
        Kind::Real(
            RealVar::<InvertedPendulum>::settable(Some("s"), DEFAULT_MAX_SUBSTEP, |p| p.plant.max_substep, |p, v| {
                p.plant.max_substep = v
            })
            .with_min(1e-9),
        ),
    ),
    derivative(
        "der(theta)",
        "time derivative of theta (Model Exchange)",
        "rad/s",
        "theta",
        0,
        &["theta_dot"],
        &["theta_dot0"],
    ),
    derivative(
        "der(theta_dot)",
        "angular acceleration of the pendulum, eqs (5)/(6) and (7) (Model Exchange)",
        "rad/s2",
        "theta_dot",
        1,
        &["theta", "theta_dot", "z_dot", "u"],
        ACCELERATION_INITIAL_DEPENDENCIES,
    ),
    derivative(
        "der(z)",
        "time derivative of z (Model Exchange)",
        "m/s",
        "z",
        2,
        &["z_dot"],
        &["z_dot0"],
    ),
    derivative(
        "der(z_dot)",
        "cart acceleration, eq (5) or (6) (Model Exchange)",
        "m/s2",
        "z_dot",
        3,
        &["theta", "theta_dot", "z_dot", "u"],
        ACCELERATION_INITIAL_DEPENDENCIES,
    ),
    Var::parameter(
        "inertia_about_pivot",
        "false: J is the inertia about the centre of mass (Table 1), so the pivot inertia is J + m l^2; true: J is the inertia about the pivot",
        Kind::Boolean(BooleanVar::settable(false, |p| p.inertia_about_pivot, |p, v| {
            p.inertia_about_pivot = v;
            p.plant.params = p.effective_params();
        })),
    ),
    Var::parameter(
        "rail_limit",
        "half-length of the rail: the cart stops inelastically at |z| = rail_limit, and the impulse acts on the pendulum; 0 = an endless rail",
        Kind::Real(
            RealVar::<InvertedPendulum>::settable(Some("m"), 0.0, |p| p.plant.rail_limit, |p, v| {
                p.plant.rail_limit = v
            })
            .with_min(0.0),
        ),
    ),
];

/// The value reference of a variable of [`VARIABLES`].
const fn vr(name: &str) -> u32 {
    value_reference(VARIABLES, name)
}

/// Value references of the continuous states, in state order, and of the input.
const STATE_VRS: [u32; 4] = [vr("theta"), vr("theta_dot"), vr("z"), vr("z_dot")];
const U_VR: u32 = vr("u");
const THETA_ENC_VR: u32 = vr("theta_enc");
const Z_ENC_VR: u32 = vr("z_enc");
/// Value references of the four derivative variables, in state order.
const DERIVATIVE_VRS: [u32; 4] = [
    vr("der(theta)"),
    vr("der(theta_dot)"),
    vr("der(z)"),
    vr("der(z_dot)"),
];

/// What the accelerations depend on during initialization.
const ACCELERATION_INITIAL_DEPENDENCIES: &[&str] = &[
    "u",
    "theta0",
    "theta_dot0",
    "z_dot0",
    "M",
    "m",
    "l",
    "J",
    "c",
    "F",
    "G",
    "g",
    "coupled",
];

/// A state derivative: a continuous local whose value is `f(x, u)[component]`.
const fn derivative(
    name: &'static str,
    description: &'static str,
    unit: &'static str,
    state: &'static str,
    component: usize,
    depends_on: &'static [&'static str],
    initial_depends_on: &'static [&'static str],
) -> Var {
    let get: fn(&InvertedPendulum) -> f64 = match component {
        0 => |p| p.state_derivative()[0],
        1 => |p| p.state_derivative()[1],
        2 => |p| p.state_derivative()[2],
        _ => |p| p.state_derivative()[3],
    };
    let mut real = RealVar::output(Some(unit), get).with_nominal(1.0);
    real.derivative_of = Some(state);
    ScalarVariable {
        name,
        description,
        causality: Causality::Local,
        variability: Variability::Continuous,
        initial: None,
        kind: Kind::Real(real),
        depends_on,
        initial_depends_on,
    }
}

const EQUATIONS_HTML: &str = r#"<p>State <code>x = [theta, theta_dot, z, z_dot]</code>; <code>theta</code> is measured from the upward vertical, positive in the direction the cart must move (positive <code>u</code>) to bring the pendulum back upright.</p>
<p>Pendulum, eq (7):</p>
<pre>(J + m l^2) theta_dd + c theta_dot - m g l sin(theta) + m l cos(theta) z_dd = 0</pre>
<p>Cart with the pendulum's reaction force, eq (5) (<code>coupled = true</code>):</p>
<pre>(M + m) z_dd = G u - F z_dot + m l sin(theta) theta_dot^2 - m l cos(theta) theta_dd</pre>
<p>Eqs (5) and (7) are solved together as a 2x2 linear system in <code>(z_dd, theta_dd)</code> with mass matrix <code>[[M+m, m l cos(theta)], [m l cos(theta), J + m l^2]]</code>.</p>
<p>Decoupled cart, eq (6) (<code>coupled = false</code>):</p>
<pre>z_dd = -alpha z_dot + beta u,   alpha = F/(M+m),  beta = G/(M+m)</pre>
<p>A communication step (<code>fmi2DoStep</code> or <code>fmi3DoStep</code>) from <code>t</code> of length <code>h</code> integrates from <code>t</code> to <code>t + h</code> with <code>u</code> held constant, in equal fixed sub-steps no longer than <code>integrator_step</code>. If the state stops being finite the step returns <code>fmi2Discard</code> (FMI 2.0) or <code>fmi3Discard</code> with <code>terminateSimulation</code> (FMI 3.0), and the FMU keeps its state from the start of the step.</p>
<p>Encoders: <code>theta_enc = trunc(theta / theta_resolution) theta_resolution</code>, likewise <code>z_enc</code>.</p>"#;

/// Everything about the plant FMU that is not a variable.
pub static INFO: ModelInfo = ModelInfo {
    model_name: "InvertedPendulum",
    model_identifier: "InvertedPendulum",
    description: "Nonlinear cart-pendulum of An and Choi (1995), eqs (5)-(7) with Table 1 parameters",
    author: "an-choi-fmu contributors",
    version: env!("CARGO_PKG_VERSION"),
    generation_tool: concat!("fmu-export ", env!("CARGO_PKG_VERSION")),
    co_simulation: Some(CoSimulationCaps {
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
    }),
    model_exchange: Some(ModelExchangeCaps {
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
    }),
    log_categories: LOG_CATEGORIES,
    default_experiment: Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 10.0,
        step_size: 0.02,
        tolerance: None,
    }),
    equations_html: EQUATIONS_HTML,
};

impl FmuModel for InvertedPendulum {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [ScalarVariable<Self>] {
        VARIABLES
    }

    fn new() -> Self {
        InvertedPendulum {
            u: 0.0,
            initial: State::default(),
            coupled: true,
            theta_resolution: 0.0,
            z_resolution: 0.0,
            integrator_code: 0,
            params: PlantParams::TABLE_1,
            inertia_about_pivot: false,
            plant: CartPendulum::new(PlantParams::TABLE_1, State::default()),
        }
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        let p = &self.params;
        let positive = [
            ("M", p.cart_mass),
            ("m", p.pendulum_mass),
            ("l", p.com_distance),
            ("integrator_step", self.plant.max_substep),
        ];
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(format!("{name} must be > 0, got {v}"));
            }
        }
        for (name, v) in [
            ("J", p.inertia),
            ("c", p.pivot_friction),
            ("F", p.cart_friction),
        ] {
            if v < 0.0 {
                return Err(format!("{name} must be >= 0, got {v}"));
            }
        }
        if self.plant.params.pivot_inertia() <= 0.0 {
            return Err(format!(
                "with inertia_about_pivot, J is the pivot inertia and must be > 0, got {}",
                self.params.inertia
            ));
        }
        self.plant.set_state(self.initial);
        Ok(())
    }

    fn internal_state(&self) -> Vec<f64> {
        self.state().to_array().to_vec()
    }

    fn restore_internal_state(&mut self, words: &[f64]) -> Result<(), String> {
        let [theta, theta_dot, z, z_dot] = <[f64; 4]>::try_from(words)
            .map_err(|_| format!("expected the 4 plant states, got {} words", words.len()))?;
        self.plant.set_state(State {
            theta,
            theta_dot,
            z,
            z_dot,
        });
        Ok(())
    }

    fn partial_derivative(&self, unknown: u32, known: u32) -> Option<f64> {
        let column = if known == U_VR {
            4
        } else {
            STATE_VRS.iter().position(|&vr| vr == known)?
        };
        let (a, b) = jacobians(
            &self.state(),
            self.u,
            &self.plant.params,
            self.plant.coupling,
        );
        let identity = |row: usize| f64::from(u8::from(row == column));
        if let Some(row) = STATE_VRS.iter().position(|&vr| vr == unknown) {
            return Some(identity(row));
        }
        if let Some(row) = DERIVATIVE_VRS.iter().position(|&vr| vr == unknown) {
            return Some(if column == 4 { b[row] } else { a[row][column] });
        }
        // An encoder reading is piecewise constant: its derivative is 0 between counts,
        // or that of the true value when quantization is off.
        let (row, resolution) = match unknown {
            THETA_ENC_VR => (0, self.theta_resolution),
            Z_ENC_VR => (2, self.z_resolution),
            _ => return None,
        };
        Some(if resolution == 0.0 {
            identity(row)
        } else {
            0.0
        })
    }

    fn state_count() -> usize {
        4
    }

    fn continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.state().to_array());
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.plant.set_state(State {
            theta: x[0],
            theta_dot: x[1],
            z: x[2],
            z_dot: x[3],
        });
    }

    fn state_derivatives(&self, dx: &mut [f64]) {
        dx.copy_from_slice(&self.state_derivative());
    }

    fn state_nominals(&self, x: &mut [f64]) {
        x.fill(1.0);
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), StepError> {
        match self.plant.advance(self.u, h) {
            Ok(_) => Ok(()),
            Err(e @ AdvanceError::NonFinite(_)) => {
                Err(StepError::Discard(format!("{e} with u = {:.6e} V", self.u)))
            }
            Err(e @ AdvanceError::TooManySubsteps { .. }) => Err(StepError::Error(format!(
                "{e}; take shorter communication steps or raise integrator_step"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_derivative_value_references_follow_the_states() {
        for (state, derivative) in STATE_VRS.into_iter().zip(DERIVATIVE_VRS) {
            let Kind::Real(real) = &VARIABLES[derivative as usize].kind else {
                panic!("{} is not a Real", VARIABLES[derivative as usize].name);
            };
            assert_eq!(real.derivative_of, Some(VARIABLES[state as usize].name));
        }
    }
}
