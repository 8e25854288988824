//! The nonlinear cart-pendulum: eqs (5)-(7) of the paper and their integration.

use crate::PlantParams;

/// The plant state `x = [theta, theta_dot, z, z_dot]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Pendulum angle from the upward vertical \[rad\].
    pub theta: f64,
    /// Pendulum angular rate \[rad/s\].
    pub theta_dot: f64,
    /// Cart position on the rail \[m\].
    pub z: f64,
    /// Cart velocity \[m/s\].
    pub z_dot: f64,
}

impl State {
    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.theta.is_finite()
            && self.theta_dot.is_finite()
            && self.z.is_finite()
            && self.z_dot.is_finite()
    }

    /// The state as an array in the order of the linear design, `[theta, theta_dot, z, z_dot]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.theta, self.theta_dot, self.z, self.z_dot]
    }

    /// `self + k * d`, componentwise.
    fn add_scaled(self, d: &State, k: f64) -> State {
        State {
            theta: self.theta + k * d.theta,
            theta_dot: self.theta_dot + k * d.theta_dot,
            z: self.z + k * d.z,
            z_dot: self.z_dot + k * d.z_dot,
        }
    }
}

/// How the cart's equation of motion is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CartCoupling {
    /// Eq (5): the pendulum's reaction force acts on the cart. The accelerations then
    /// solve a 2x2 linear system with mass matrix `[[M+m, m l cos], [m l cos, J + m l^2]]`.
    #[default]
    Coupled,
    /// Eq (6): the paper's simplification `z_dd = -alpha z_dot + beta u`.
    Decoupled,
}

/// The accelerations `(theta_dd, z_dd)` \[rad/s^2, m/s^2\] for state `x` and voltage `u` \[V\].
///
/// Pendulum, eq (7): `(J + m l^2) theta_dd + c theta_dot - m g l sin(theta) + m l cos(theta) z_dd = 0`.
/// Cart, coupled eq (5): `(M + m) z_dd = G u - F z_dot + m l sin(theta) theta_dot^2 - m l cos(theta) theta_dd`.
#[inline]
pub fn accelerations(x: &State, u: f64, p: &PlantParams, coupling: CartCoupling) -> (f64, f64) {
    let (sin, cos) = x.theta.sin_cos();
    let ml = p.pendulum_mass * p.com_distance;
    let pivot_inertia = p.pivot_inertia();
    // Right-hand side of eq (7) without the cart term.
    let pendulum_rhs = ml * p.gravity * sin - p.pivot_friction * x.theta_dot;
    match coupling {
        CartCoupling::Coupled => {
            let total_mass = p.cart_mass + p.pendulum_mass;
            let cart_rhs =
                p.motor_gain * u - p.cart_friction * x.z_dot + ml * sin * x.theta_dot * x.theta_dot;
            let off_diagonal = ml * cos;
            let det = total_mass * pivot_inertia - off_diagonal * off_diagonal;
            let z_dd = (pivot_inertia * cart_rhs - off_diagonal * pendulum_rhs) / det;
            let theta_dd = (total_mass * pendulum_rhs - off_diagonal * cart_rhs) / det;
            (theta_dd, z_dd)
        }
        CartCoupling::Decoupled => {
            let z_dd = -p.alpha() * x.z_dot + p.beta() * u;
            let theta_dd = (pendulum_rhs - ml * cos * z_dd) / pivot_inertia;
            (theta_dd, z_dd)
        }
    }
}

/// The time derivative of the state, `dx/dt = f(x, u)`.
#[inline]
pub fn derivatives(x: &State, u: f64, p: &PlantParams, coupling: CartCoupling) -> State {
    let (theta_dd, z_dd) = accelerations(x, u, p, coupling);
    State {
        theta: x.theta_dot,
        theta_dot: theta_dd,
        z: x.z_dot,
        z_dot: z_dd,
    }
}

/// The Jacobians of [`derivatives`] at `(x, u)`: `df/dx` (rows and columns in the order
/// `[theta, theta_dot, z, z_dot]`) and `df/du`, computed analytically.
pub fn jacobians(
    x: &State,
    u: f64,
    p: &PlantParams,
    coupling: CartCoupling,
) -> ([[f64; 4]; 4], [f64; 4]) {
    let (sin, cos) = x.theta.sin_cos();
    let ml = p.pendulum_mass * p.com_distance;
    let pivot_inertia = p.pivot_inertia();
    let omega = x.theta_dot;
    // Partial derivatives of (theta_dd, z_dd) with respect to theta, theta_dot, z_dot, u.
    // Each pair is (d theta_dd, d z_dd).
    type Partials = (f64, f64);
    let (d_theta, d_omega, d_zdot, d_u): (Partials, Partials, Partials, Partials) = match coupling {
        CartCoupling::Coupled => {
            let total_mass = p.cart_mass + p.pendulum_mass;
            let b = ml * cos;
            let det = total_mass * pivot_inertia - b * b;
            let r1 = p.motor_gain * u - p.cart_friction * x.z_dot + ml * sin * omega * omega;
            let r2 = ml * p.gravity * sin - p.pivot_friction * omega;
            let z_dd = (pivot_inertia * r1 - b * r2) / det;
            let theta_dd = (total_mass * r2 - b * r1) / det;
            // d/d(theta) of b, r1, r2 and det.
            let db = -ml * sin;
            let dr1 = ml * cos * omega * omega;
            let dr2 = ml * p.gravity * cos;
            let ddet = -2.0 * b * db;
            let theta_partials = (
                (total_mass * dr2 - db * r1 - b * dr1 - theta_dd * ddet) / det,
                (pivot_inertia * dr1 - db * r2 - b * dr2 - z_dd * ddet) / det,
            );
            // d/d(theta_dot): r1 and r2 change.
            let dr1_omega = 2.0 * ml * sin * omega;
            let dr2_omega = -p.pivot_friction;
            let omega_partials = (
                (total_mass * dr2_omega - b * dr1_omega) / det,
                (pivot_inertia * dr1_omega - b * dr2_omega) / det,
            );
            // d/d(z_dot) and d/du: only r1 changes, by -F and G.
            let zdot_partials = (
                b * p.cart_friction / det,
                -pivot_inertia * p.cart_friction / det,
            );
            let u_partials = (-b * p.motor_gain / det, pivot_inertia * p.motor_gain / det);
            (theta_partials, omega_partials, zdot_partials, u_partials)
        }
        CartCoupling::Decoupled => {
            let (alpha, beta) = (p.alpha(), p.beta());
            let z_dd = -alpha * x.z_dot + beta * u;
            (
                (
                    (ml * p.gravity * cos + ml * sin * z_dd) / pivot_inertia,
                    0.0,
                ),
                (-p.pivot_friction / pivot_inertia, 0.0),
                (ml * cos * alpha / pivot_inertia, -alpha),
                (-ml * cos * beta / pivot_inertia, beta),
            )
        }
    };
    let a = [
        [0.0, 1.0, 0.0, 0.0],
        [d_theta.0, d_omega.0, 0.0, d_zdot.0],
        [0.0, 0.0, 0.0, 1.0],
        [d_theta.1, d_omega.1, 0.0, d_zdot.1],
    ];
    (a, [0.0, d_u.0, 0.0, d_u.1])
}

/// One classical fourth-order Runge–Kutta step of length `h` \[s\] with `u` held constant.
pub fn rk4_step(x: &State, u: f64, h: f64, p: &PlantParams, coupling: CartCoupling) -> State {
    let k1 = derivatives(x, u, p, coupling);
    let k2 = derivatives(&x.add_scaled(&k1, 0.5 * h), u, p, coupling);
    let k3 = derivatives(&x.add_scaled(&k2, 0.5 * h), u, p, coupling);
    let k4 = derivatives(&x.add_scaled(&k3, h), u, p, coupling);
    State {
        theta: x.theta + h / 6.0 * (k1.theta + 2.0 * (k2.theta + k3.theta) + k4.theta),
        theta_dot: x.theta_dot
            + h / 6.0 * (k1.theta_dot + 2.0 * (k2.theta_dot + k3.theta_dot) + k4.theta_dot),
        z: x.z + h / 6.0 * (k1.z + 2.0 * (k2.z + k3.z) + k4.z),
        z_dot: x.z_dot + h / 6.0 * (k1.z_dot + 2.0 * (k2.z_dot + k3.z_dot) + k4.z_dot),
    }
}

/// A fixed-step Runge–Kutta scheme for the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// The fifth-order solution of the Dormand–Prince 5(4) pair, at fixed steps
    /// (six derivative evaluations per step, the seventh is reused).
    #[default]
    DormandPrince5,
    /// The classical fourth-order Runge–Kutta method (four evaluations per step).
    Rk4,
    /// Explicit (forward) Euler, first order: what a simulation of the paper's era
    /// would often have used.
    ExplicitEuler,
    /// Implicit (backward) Euler, first order, solved by Newton's method with the
    /// analytic Jacobian: numerically damped where explicit Euler adds energy.
    ImplicitEuler,
}

impl Integrator {
    /// Derivative evaluations per sub-step.
    pub fn evaluations_per_step(self) -> u32 {
        match self {
            Integrator::DormandPrince5 => 6,
            Integrator::Rk4 => 4,
            Integrator::ExplicitEuler => 1,
            // Per Newton iteration, with one Jacobian; usually two or three iterations.
            Integrator::ImplicitEuler => 1,
        }
    }
}

/// Dormand–Prince 5(4) tableau: nodes `c`, the lower-triangular `a`, and the
/// fifth-order weights (the last row of `a`, which makes the scheme first-same-as-last).
mod dopri5 {
    pub const A21: f64 = 1.0 / 5.0;
    pub const A31: f64 = 3.0 / 40.0;
    pub const A32: f64 = 9.0 / 40.0;
    pub const A41: f64 = 44.0 / 45.0;
    pub const A42: f64 = -56.0 / 15.0;
    pub const A43: f64 = 32.0 / 9.0;
    pub const A51: f64 = 19372.0 / 6561.0;
    pub const A52: f64 = -25360.0 / 2187.0;
    pub const A53: f64 = 64448.0 / 6561.0;
    pub const A54: f64 = -212.0 / 729.0;
    pub const A61: f64 = 9017.0 / 3168.0;
    pub const A62: f64 = -355.0 / 33.0;
    pub const A63: f64 = 46732.0 / 5247.0;
    pub const A64: f64 = 49.0 / 176.0;
    pub const A65: f64 = -5103.0 / 18656.0;
    pub const B1: f64 = 35.0 / 384.0;
    pub const B3: f64 = 500.0 / 1113.0;
    pub const B4: f64 = 125.0 / 192.0;
    pub const B5: f64 = -2187.0 / 6784.0;
    pub const B6: f64 = 11.0 / 84.0;
}

/// One fifth-order Dormand–Prince step of length `h` \[s\] with `u` held constant.
///
/// `k1` is `f(x)`; the function returns the new state and `f` of it, which is the next
/// step's `k1` (first same as last).
#[inline]
pub fn dopri5_step(
    x: &State,
    k1: &State,
    u: f64,
    h: f64,
    p: &PlantParams,
    coupling: CartCoupling,
) -> (State, State) {
    use dopri5::*;
    let f = |s: &State| derivatives(s, u, p, coupling);
    let combine = |terms: &[(&State, f64)]| {
        terms
            .iter()
            .fold(*x, |acc, (k, a)| acc.add_scaled(k, h * a))
    };
    let k2 = f(&combine(&[(k1, A21)]));
    let k3 = f(&combine(&[(k1, A31), (&k2, A32)]));
    let k4 = f(&combine(&[(k1, A41), (&k2, A42), (&k3, A43)]));
    let k5 = f(&combine(&[(k1, A51), (&k2, A52), (&k3, A53), (&k4, A54)]));
    let k6 = f(&combine(&[
        (k1, A61),
        (&k2, A62),
        (&k3, A63),
        (&k4, A64),
        (&k5, A65),
    ]));
    let next = combine(&[(k1, B1), (&k3, B3), (&k4, B4), (&k5, B5), (&k6, B6)]);
    let k7 = f(&next);
    (next, k7)
}

/// Integrates `x` over `h` \[s\] in `n` equal sub-steps with `u` held constant.
pub fn integrate(
    x: &State,
    u: f64,
    h: f64,
    n: u64,
    integrator: Integrator,
    p: &PlantParams,
    coupling: CartCoupling,
) -> State {
    let dt = h / n as f64;
    let mut x = *x;
    match integrator {
        Integrator::DormandPrince5 => {
            let mut k1 = derivatives(&x, u, p, coupling);
            for _ in 0..n {
                (x, k1) = dopri5_step(&x, &k1, u, dt, p, coupling);
            }
        }
        Integrator::Rk4 => {
            for _ in 0..n {
                x = rk4_step(&x, u, dt, p, coupling);
            }
        }
        Integrator::ExplicitEuler => {
            for _ in 0..n {
                x = x.add_scaled(&derivatives(&x, u, p, coupling), dt);
            }
        }
        Integrator::ImplicitEuler => {
            for _ in 0..n {
                x = implicit_euler_step(&x, u, dt, p, coupling);
            }
        }
    }
    x
}

/// Newton iterations allowed per implicit Euler step before it is declared failed.
const NEWTON_ITERATIONS: usize = 50;

/// One implicit Euler step: solves `y = x + h f(y)` by Newton's method, starting from
/// the explicit Euler prediction. A step whose iteration does not converge returns a
/// non-finite state, which [`CartPendulum::advance`] reports.
pub fn implicit_euler_step(
    x: &State,
    u: f64,
    h: f64,
    p: &PlantParams,
    coupling: CartCoupling,
) -> State {
    use nalgebra::{Matrix4, Vector4};
    let x0 = Vector4::from(x.to_array());
    let to_state = |v: &Vector4<f64>| State {
        theta: v[0],
        theta_dot: v[1],
        z: v[2],
        z_dot: v[3],
    };
    let mut y = x0 + h * Vector4::from(derivatives(x, u, p, coupling).to_array());
    for _ in 0..NEWTON_ITERATIONS {
        let ys = to_state(&y);
        let residual = y - x0 - h * Vector4::from(derivatives(&ys, u, p, coupling).to_array());
        let (a, _) = jacobians(&ys, u, p, coupling);
        let newton = Matrix4::identity() - h * Matrix4::from_fn(|i, j| a[i][j]);
        let Some(delta) = newton.lu().solve(&residual) else {
            break;
        };
        y -= delta;
        if delta.amax() <= 1e-13 * (1.0 + y.amax()) {
            return to_state(&y);
        }
    }
    State {
        theta: f64::NAN,
        ..to_state(&y)
    }
}

/// The number of equal sub-steps of at most `max_substep` that cover `h`.
pub fn substep_count(h: f64, max_substep: f64) -> u64 {
    // A small slack so that h = n * max_substep, up to rounding, gives n and not n + 1.
    ((h / max_substep) * (1.0 - 1e-12)).ceil().max(1.0) as u64
}

/// The default integrator sub-step \[s\] for the default [`Integrator`]: the largest
/// that keeps the 20 ms closed loop within 1e-6 rad of a tight-tolerance reference
/// (see the README's accuracy table).
pub const DEFAULT_MAX_SUBSTEP: f64 = 0.005;

/// The most sub-steps one [`CartPendulum::advance`] takes (about a second of work);
/// a longer request is refused rather than left to run for minutes.
pub const MAX_SUBSTEPS: u64 = 2_000_000;

/// Why [`CartPendulum::advance`] did not take its step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AdvanceError {
    /// The state did not stay finite.
    NonFinite(NonFiniteState),
    /// The interval needs more than [`MAX_SUBSTEPS`] sub-steps.
    TooManySubsteps { h: f64, max_substep: f64 },
}

impl std::fmt::Display for AdvanceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AdvanceError::NonFinite(e) => e.fmt(f),
            AdvanceError::TooManySubsteps { h, max_substep } => write!(
                f,
                "a step of {h} s needs more than {MAX_SUBSTEPS} sub-steps of at most {max_substep} s"
            ),
        }
    }
}

impl std::error::Error for AdvanceError {}

/// The state did not stay finite; the step was not taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFiniteState {
    /// The offending state at the end of the failed step.
    pub state: State,
}

impl std::fmt::Display for NonFiniteState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the state became non-finite (theta={:.6e}, theta_dot={:.6e}, z={:.6e}, z_dot={:.6e})",
            self.state.theta, self.state.theta_dot, self.state.z, self.state.z_dot
        )
    }
}

impl std::error::Error for NonFiniteState {}

/// The cart-pendulum as a simulated object: parameters, coupling and current state.
#[derive(Debug, Clone, PartialEq)]
pub struct CartPendulum {
    pub params: PlantParams,
    pub coupling: CartCoupling,
    pub integrator: Integrator,
    /// Largest integrator sub-step \[s\]; `advance` splits its interval into equal steps.
    pub max_substep: f64,
    /// Half-length of the rail \[m\]: the cart stops inelastically at `|z| = rail_limit`.
    /// 0: an endless rail.
    pub rail_limit: f64,
    state: State,
}

impl CartPendulum {
    /// A coupled cart-pendulum at `state`, integrated with the default sub-step.
    pub fn new(params: PlantParams, state: State) -> Self {
        CartPendulum {
            params,
            coupling: CartCoupling::Coupled,
            integrator: Integrator::default(),
            rail_limit: 0.0,
            max_substep: DEFAULT_MAX_SUBSTEP,
            state,
        }
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Replaces the current state.
    pub fn set_state(&mut self, state: State) {
        self.state = state;
    }

    /// Integrates from the current state over `h` \[s\] with `u` \[V\] held constant.
    ///
    /// If the state stops being finite the plant keeps its state from before the call.
    pub fn advance(&mut self, u: f64, h: f64) -> Result<State, AdvanceError> {
        let substeps = h / self.max_substep;
        if substeps.is_nan() || substeps > MAX_SUBSTEPS as f64 {
            return Err(AdvanceError::TooManySubsteps {
                h,
                max_substep: self.max_substep,
            });
        }
        let n = substep_count(h, self.max_substep);
        let x = if self.rail_limit > 0.0 {
            // Check the end stops after every sub-step.
            let mut x = self.state;
            for _ in 0..n {
                x = integrate(
                    &x,
                    u,
                    h / n as f64,
                    1,
                    self.integrator,
                    &self.params,
                    self.coupling,
                );
                x = end_stop(&x, self.rail_limit, &self.params);
            }
            x
        } else {
            integrate(
                &self.state,
                u,
                h,
                n,
                self.integrator,
                &self.params,
                self.coupling,
            )
        };
        if !x.is_finite() {
            return Err(AdvanceError::NonFinite(NonFiniteState { state: x }));
        }
        self.state = x;
        Ok(x)
    }
}

/// The rail's end stop: a cart beyond `|z| = rail_limit` moving outward is put back at
/// the stop and halted. The impulse that stops it also acts on the pendulum through
/// eq (7): `(J + m l^2) d(theta_dot) = -m l cos(theta) d(z_dot)`.
pub fn end_stop(x: &State, rail_limit: f64, p: &PlantParams) -> State {
    if x.z.abs() <= rail_limit || x.z * x.z_dot < 0.0 {
        return *x;
    }
    let dz_dot = -x.z_dot;
    let ml = p.pendulum_mass * p.com_distance;
    State {
        theta: x.theta,
        theta_dot: x.theta_dot - ml * x.theta.cos() * dz_dot / p.pivot_inertia(),
        z: rail_limit.copysign(x.z),
        z_dot: 0.0,
    }
}

/// An encoder reading: `value` quantized to whole counts of `resolution`, truncated
/// toward zero. A resolution of 0 returns the value unchanged.
pub fn quantize(value: f64, resolution: f64) -> f64 {
    if resolution == 0.0 {
        value
    } else {
        (value / resolution).trunc() * resolution
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_at_rest_is_an_equilibrium() {
        let p = PlantParams::TABLE_1;
        for coupling in [CartCoupling::Coupled, CartCoupling::Decoupled] {
            let d = derivatives(&State::default(), 0.0, &p, coupling);
            assert_eq!(d, State::default());
        }
    }

    #[test]
    fn coupled_accelerations_satisfy_eqs_5_and_7() {
        let p = PlantParams::TABLE_1;
        let x = State {
            theta: 0.7,
            theta_dot: -1.3,
            z: 0.1,
            z_dot: 0.4,
        };
        let u = 2.5;
        let (theta_dd, z_dd) = accelerations(&x, u, &p, CartCoupling::Coupled);
        let ml = p.pendulum_mass * p.com_distance;
        let eq5 = (p.cart_mass + p.pendulum_mass) * z_dd
            - (p.motor_gain * u - p.cart_friction * x.z_dot
                + ml * x.theta.sin() * x.theta_dot.powi(2)
                - ml * x.theta.cos() * theta_dd);
        let eq7 = p.pivot_inertia() * theta_dd + p.pivot_friction * x.theta_dot
            - ml * p.gravity * x.theta.sin()
            + ml * x.theta.cos() * z_dd;
        assert!(eq5.abs() < 1e-12, "eq (5) residual {eq5}");
        assert!(eq7.abs() < 1e-12, "eq (7) residual {eq7}");
    }

    #[test]
    fn analytic_jacobians_match_central_differences() {
        let p = PlantParams::TABLE_1;
        let points = [
            (
                State {
                    theta: 0.0,
                    theta_dot: 0.0,
                    z: 0.0,
                    z_dot: 0.0,
                },
                0.0,
            ),
            (
                State {
                    theta: 0.9,
                    theta_dot: -2.0,
                    z: 0.3,
                    z_dot: 0.7,
                },
                3.0,
            ),
            (
                State {
                    theta: -1.4,
                    theta_dot: 4.0,
                    z: -0.2,
                    z_dot: -1.1,
                },
                -6.0,
            ),
        ];
        for coupling in [CartCoupling::Coupled, CartCoupling::Decoupled] {
            for (x, u) in points {
                let (a, b) = jacobians(&x, u, &p, coupling);
                let f = |x: [f64; 4], u: f64| {
                    let s = State {
                        theta: x[0],
                        theta_dot: x[1],
                        z: x[2],
                        z_dot: x[3],
                    };
                    derivatives(&s, u, &p, coupling).to_array()
                };
                let x0 = x.to_array();
                let h = 1e-6;
                for j in 0..5 {
                    let (mut plus, mut minus) = (x0, x0);
                    let (mut u_plus, mut u_minus) = (u, u);
                    if j < 4 {
                        plus[j] += h;
                        minus[j] -= h;
                    } else {
                        u_plus += h;
                        u_minus -= h;
                    }
                    let (fp, fm) = (f(plus, u_plus), f(minus, u_minus));
                    for i in 0..4 {
                        let numeric = (fp[i] - fm[i]) / (2.0 * h);
                        let analytic = if j < 4 { a[i][j] } else { b[i] };
                        let scale = numeric.abs().max(1.0);
                        assert!(
                            (numeric - analytic).abs() < 1e-6 * scale,
                            "{coupling:?} at {x:?}: d f{i}/d x{j} {analytic} vs {numeric}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn decoupled_cart_follows_eq_6() {
        let p = PlantParams::TABLE_1;
        let x = State {
            theta: 0.3,
            theta_dot: 0.2,
            z: 0.0,
            z_dot: 0.5,
        };
        let (_, z_dd) = accelerations(&x, 1.0, &p, CartCoupling::Decoupled);
        assert!((z_dd - (-p.alpha() * 0.5 + p.beta())).abs() < 1e-12);
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        let p = PlantParams::TABLE_1;
        let x0 = State {
            theta: 0.4,
            ..State::default()
        };
        let run = |n: u32| {
            let mut x = x0;
            let h = 0.2 / n as f64;
            for _ in 0..n {
                x = rk4_step(&x, 1.0, h, &p, CartCoupling::Coupled);
            }
            x.theta
        };
        let reference = run(4096);
        let e1 = (run(8) - reference).abs();
        let e2 = (run(16) - reference).abs();
        let order = (e1 / e2).log2();
        assert!((3.5..4.5).contains(&order), "observed order {order}");
    }

    #[test]
    fn schemes_converge_at_their_order() {
        let p = PlantParams::TABLE_1;
        let x0 = State {
            theta: 0.4,
            theta_dot: -0.5,
            ..State::default()
        };
        let run = |integrator, n| {
            integrate(&x0, 1.0, 0.2, n, integrator, &p, CartCoupling::Coupled).theta
        };
        let reference = run(Integrator::DormandPrince5, 4096);
        let observed_order = |integrator, n| {
            let e1 = (run(integrator, n) - reference).abs();
            let e2 = (run(integrator, 2 * n) - reference).abs();
            (e1 / e2).log2()
        };
        let rk4 = observed_order(Integrator::Rk4, 32);
        assert!((rk4 - 4.0).abs() < 0.3, "RK4 order {rk4}");
        let euler = observed_order(Integrator::ExplicitEuler, 1024);
        assert!((euler - 1.0).abs() < 0.1, "Euler order {euler}");
        // Dormand and Prince chose the fifth-order weights to make the leading error
        // term small, so at practical step sizes the observed order is above five.
        let dp5 = observed_order(Integrator::DormandPrince5, 16);
        assert!(dp5 > 4.8, "Dormand-Prince order {dp5}");
    }

    #[test]
    fn dopri5_tableau_is_consistent() {
        use super::dopri5::*;
        // Row sums equal the nodes c = 1/5, 3/10, 4/5, 8/9, 1, and the weights sum to 1.
        let rows = [
            (A21, 0.2),
            (A31 + A32, 0.3),
            (A41 + A42 + A43, 0.8),
            (A51 + A52 + A53 + A54, 8.0 / 9.0),
            (A61 + A62 + A63 + A64 + A65, 1.0),
            (B1 + B3 + B4 + B5 + B6, 1.0),
        ];
        for (sum, c) in rows {
            assert!((sum - c).abs() < 1e-14, "{sum} vs {c}");
        }
    }

    #[test]
    fn substeps_cover_the_interval() {
        assert_eq!(substep_count(0.02, 0.005), 4);
        assert_eq!(substep_count(0.021, 0.005), 5);
        assert_eq!(substep_count(0.001, 0.005), 1);
        assert_eq!(substep_count(0.02, 0.02 / 3.0), 3);
    }

    #[test]
    fn failed_advance_keeps_the_state() {
        let mut plant = CartPendulum::new(PlantParams::TABLE_1, State::default());
        assert!(plant.advance(f64::INFINITY, 0.02).is_err());
        assert_eq!(plant.state(), State::default());
    }

    #[test]
    fn implicit_euler_solves_its_equation() {
        let p = PlantParams::TABLE_1;
        let x = State {
            theta: 0.8,
            theta_dot: -1.0,
            z: 0.1,
            z_dot: 0.4,
        };
        let h = 0.01;
        for coupling in [CartCoupling::Coupled, CartCoupling::Decoupled] {
            let y = implicit_euler_step(&x, 2.0, h, &p, coupling);
            let f = derivatives(&y, 2.0, &p, coupling);
            let residual = [
                y.theta - x.theta - h * f.theta,
                y.theta_dot - x.theta_dot - h * f.theta_dot,
                y.z - x.z - h * f.z,
                y.z_dot - x.z_dot - h * f.z_dot,
            ];
            assert!(residual.iter().all(|r| r.abs() < 1e-12), "{residual:?}");
        }
    }

    #[test]
    fn the_end_stop_halts_the_cart_and_kicks_the_pendulum() {
        let p = PlantParams::TABLE_1;
        let mut plant = CartPendulum::new(p, State::default());
        plant.rail_limit = 1.0;
        for _ in 0..200 {
            plant.advance(5.0, 0.02).unwrap();
            assert!(plant.state().z <= 1.0);
        }
        assert_eq!(plant.state().z, 1.0);
        let before = State {
            theta: 0.0,
            theta_dot: 0.0,
            z: 1.01,
            z_dot: 2.0,
        };
        let after = end_stop(&before, 1.0, &p);
        assert_eq!((after.z, after.z_dot), (1.0, 0.0));
        // Stopping the cart forward throws the pendulum forward (positive theta).
        assert!(after.theta_dot > 0.0);
        let moving_back = State {
            z_dot: -2.0,
            ..before
        };
        assert_eq!(end_stop(&moving_back, 1.0, &p), moving_back);
    }

    #[test]
    fn overlong_steps_are_refused() {
        let mut plant = CartPendulum::new(PlantParams::TABLE_1, State::default());
        assert!(matches!(
            plant.advance(0.0, 1e300),
            Err(AdvanceError::TooManySubsteps { .. })
        ));
        assert!(matches!(
            plant.advance(0.0, f64::INFINITY),
            Err(AdvanceError::TooManySubsteps { .. })
        ));
        assert_eq!(plant.state(), State::default());
    }

    #[test]
    fn quantization_truncates_toward_zero() {
        let r = 0.00211;
        assert_eq!(quantize(0.005, r), 2.0 * r);
        assert_eq!(quantize(-0.005, r), -2.0 * r);
        assert_eq!(quantize(0.002, r), 0.0);
        assert_eq!(quantize(0.123, 0.0), 0.123);
    }
}
