//! The paper's control laws and their sampled implementation (section V).

use std::collections::VecDeque;

/// Eq (29): the state-feedback gains from pole placement at `-2 ± 3j, -10, -10` on the
/// rounded eq (27) matrices, for `u = kp . [theta, theta_dot, z, z_dot]`.
pub const KP_EQ29: [f64; 4] = [3.6542, 0.6098, 1.8022, 1.8692];

/// Which control law computes `u`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Law {
    /// The paper's nonlinear law, eqs (16)-(25).
    #[default]
    Nonlinear,
    /// The linear state feedback `u = kp . x` (eq 32).
    Linear,
}

/// The linear law `u = kp1 theta + kp2 theta_dot + kp3 z + kp4 z_dot` \[V\].
pub fn linear_law(kp: &[f64; 4], x: &[f64; 4]) -> f64 {
    kp[0] * x[0] + kp[1] * x[1] + kp[2] * x[2] + kp[3] * x[3]
}

/// The nonlinear law \[V\]:
///
/// `u = kp3 z + kp4 z_dot + (kp1 theta + kp2 theta_dot + (g sin(theta) - g theta)/beta) / cos(theta)`.
///
/// It partly cancels the pendulum's nonlinearity (eq 16) and equals [`linear_law`] to
/// first order near upright. `beta` \[m/(s^2 V)\] and `g` \[m/s^2\] are the model constants
/// the law was designed with. It is undefined at `|theta| = pi/2`.
pub fn nonlinear_law(kp: &[f64; 4], beta: f64, g: f64, x: &[f64; 4]) -> f64 {
    let [theta, theta_dot, z, z_dot] = *x;
    let pendulum_part = kp[0] * theta + kp[1] * theta_dot + (g * theta.sin() - g * theta) / beta;
    kp[2] * z + kp[3] * z_dot + pendulum_part / theta.cos()
}

/// Settings of the sampled controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    pub law: Law,
    /// Design gains before scaling.
    pub kp: [f64; 4],
    /// Multiplies all four gains (the experiment used about 1.2).
    pub gain_scale: f64,
    /// `beta = G/(M+m)` \[m/(s^2 V)\] used by the nonlinear law.
    pub beta: f64,
    /// `g` \[m/s^2\] used by the nonlinear law.
    pub gravity: f64,
    /// Sampling period \[s\]; rates are backward differences over it (eq 31).
    pub sample_period: f64,
    /// How many samples later an output is applied: 0 applies `u` at the sample it was
    /// computed from; 1 is eq (30)'s one-sample delay.
    pub delay_samples: u32,
    /// Symmetric saturation of `u` \[V\]; 0 turns it off.
    pub u_limit: f64,
}

impl Default for ControllerConfig {
    /// [`ControllerConfig::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ControllerConfig {
    /// The paper's design: nonlinear law, eq (29) gains, Table 1's `beta`, 20 ms, no
    /// delay. A constant, so that the controller FMU's variable table takes its start
    /// values from it.
    pub const DEFAULT: ControllerConfig = ControllerConfig {
        law: Law::Nonlinear,
        kp: KP_EQ29,
        gain_scale: 1.0,
        beta: crate::PlantParams::TABLE_1.beta(),
        gravity: 9.8,
        sample_period: 0.02,
        delay_samples: 0,
        u_limit: 0.0,
    };

    /// The gains in use: `gain_scale * kp`.
    pub fn scaled_gains(&self) -> [f64; 4] {
        self.kp.map(|k| k * self.gain_scale)
    }

    /// Checks the settings, naming the first one out of range.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.sample_period > 0.0 && self.sample_period.is_finite()) {
            return Err(format!(
                "sample_period must be a positive number of seconds, got {}",
                self.sample_period
            ));
        }
        if self.u_limit.is_nan() || self.u_limit < 0.0 {
            return Err(format!(
                "u_limit must be >= 0 (0 turns saturation off), got {}",
                self.u_limit
            ));
        }
        if self.law == Law::Nonlinear && self.beta == 0.0 {
            return Err("beta must not be 0 for the nonlinear law".to_string());
        }
        Ok(())
    }

    /// The gradient of [`control`](Self::control) with respect to `x`, after
    /// saturation (zero where the output is clamped).
    pub fn control_gradient(&self, x: &[f64; 4]) -> [f64; 4] {
        let kp = self.scaled_gains();
        if self.u_limit > 0.0 {
            let unclamped = ControllerConfig {
                u_limit: 0.0,
                ..self.clone()
            }
            .control(x);
            if unclamped.abs() > self.u_limit {
                return [0.0; 4];
            }
        }
        match self.law {
            Law::Linear => kp,
            Law::Nonlinear => {
                let [theta, theta_dot, _, _] = *x;
                let (sin, cos) = theta.sin_cos();
                let g = self.gravity;
                let pendulum_part =
                    kp[0] * theta + kp[1] * theta_dot + (g * sin - g * theta) / self.beta;
                let d_part = kp[0] + (g * cos - g) / self.beta;
                [
                    d_part / cos + pendulum_part * sin / (cos * cos),
                    kp[1] / cos,
                    kp[2],
                    kp[3],
                ]
            }
        }
    }

    /// `u` for a full state estimate, after saturation.
    pub fn control(&self, x: &[f64; 4]) -> f64 {
        let kp = self.scaled_gains();
        let u = match self.law {
            Law::Nonlinear => nonlinear_law(&kp, self.beta, self.gravity, x),
            Law::Linear => linear_law(&kp, x),
        };
        if self.u_limit > 0.0 {
            u.clamp(-self.u_limit, self.u_limit)
        } else {
            u
        }
    }
}

/// The controller as run on the rig: it sees only `theta` and `z`, estimates the rates
/// by backward differences and optionally delays its output.
///
/// At each sample `k` the caller reads [`applied_output`](Self::applied_output) for the
/// current measurements, then calls [`complete_sample`](Self::complete_sample) with
/// the same measurements before the next sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledController {
    config: ControllerConfig,
    /// `(theta, z)` of the previous sample; `None` before the first one.
    previous: Option<(f64, f64)>,
    /// Outputs computed but not yet applied, oldest first.
    pending: VecDeque<f64>,
}

impl SampledController {
    /// A controller that has taken no sample yet.
    pub fn new(config: ControllerConfig) -> Self {
        SampledController {
            config,
            previous: None,
            pending: VecDeque::new(),
        }
    }

    /// The settings in use.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Backward-difference rates `(theta_dot_est, z_dot_est)` for the current
    /// measurements (eq 31); both 0 at the first sample.
    pub fn rate_estimates(&self, theta: f64, z: f64) -> (f64, f64) {
        match self.previous {
            None => (0.0, 0.0),
            Some((theta_prev, z_prev)) => {
                let t = self.config.sample_period;
                ((theta - theta_prev) / t, (z - z_prev) / t)
            }
        }
    }

    /// The output computed from the current measurements (before any delay).
    pub fn computed_output(&self, theta: f64, z: f64) -> f64 {
        let (theta_dot, z_dot) = self.rate_estimates(theta, z);
        self.config.control(&[theta, theta_dot, z, z_dot])
    }

    /// The output applied now: the one computed `delay_samples` samples ago, or 0 while
    /// fewer samples than that have been taken.
    pub fn applied_output(&self, theta: f64, z: f64) -> f64 {
        let delay = self.config.delay_samples as usize;
        if delay == 0 {
            self.computed_output(theta, z)
        } else if self.pending.len() == delay {
            self.pending[0]
        } else {
            0.0
        }
    }

    /// The partial derivatives of the applied output with respect to the current
    /// measurements, `(du/dtheta, du/dz)`, through the rate estimates.
    pub fn applied_output_partials(&self, theta: f64, z: f64) -> (f64, f64) {
        if self.config.delay_samples > 0 {
            // The applied output was computed at an earlier sample.
            return (0.0, 0.0);
        }
        let (theta_dot, z_dot) = self.rate_estimates(theta, z);
        let gradient = self.config.control_gradient(&[theta, theta_dot, z, z_dot]);
        let rate_factor = self.rate_factor();
        (
            gradient[0] + gradient[1] * rate_factor,
            gradient[2] + gradient[3] * rate_factor,
        )
    }

    /// `d(rate estimate)/d(measurement)`: `1 / sample_period` once a previous sample
    /// exists, 0 at the first sample.
    pub fn rate_factor(&self) -> f64 {
        if self.previous.is_some() {
            1.0 / self.config.sample_period
        } else {
            0.0
        }
    }

    /// What the controller remembers between samples, as numbers: a flag for whether a
    /// previous sample exists, that sample `(theta, z)`, then the pending outputs.
    pub fn memory(&self) -> Vec<f64> {
        let (flag, (theta, z)) = match self.previous {
            Some(p) => (1.0, p),
            None => (0.0, (0.0, 0.0)),
        };
        let mut words = vec![flag, theta, z];
        words.extend(self.pending.iter());
        words
    }

    /// Restores what [`memory`](Self::memory) returned.
    pub fn restore_memory(&mut self, words: &[f64]) -> Result<(), String> {
        let [flag, theta, z, pending @ ..] = words else {
            return Err(format!(
                "expected at least 3 words of controller memory, got {}",
                words.len()
            ));
        };
        if pending.len() > self.config.delay_samples as usize {
            return Err(format!(
                "{} pending outputs, but delay_samples is {}",
                pending.len(),
                self.config.delay_samples
            ));
        }
        self.previous = (*flag != 0.0).then_some((*theta, *z));
        self.pending = pending.iter().copied().collect();
        Ok(())
    }

    /// Ends the current sample: stores the measurements for the next rate estimate and
    /// queues this sample's output.
    pub fn complete_sample(&mut self, theta: f64, z: f64) {
        let delay = self.config.delay_samples as usize;
        if delay > 0 {
            let u = self.computed_output(theta, z);
            self.pending.push_back(u);
            if self.pending.len() > delay {
                self.pending.pop_front();
            }
        }
        self.previous = Some((theta, z));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nonlinear_minus_linear(theta: f64, theta_dot: f64) -> f64 {
        let c = ControllerConfig::default();
        let x = [theta, theta_dot, 0.01, -0.02];
        nonlinear_law(&c.kp, c.beta, c.gravity, &x) - linear_law(&c.kp, &x)
    }

    #[test]
    fn nonlinear_law_equals_linear_law_to_third_order() {
        // Along a ray (theta, theta_dot) = s (a, b) the difference is O(s^3): halving s
        // divides it by 8.
        for (a, b) in [(1.0, 0.0), (0.5, 2.0), (-1.0, 1.0)] {
            let d1 = nonlinear_minus_linear(1e-2 * a, 1e-2 * b);
            let d2 = nonlinear_minus_linear(5e-3 * a, 5e-3 * b);
            let ratio = d1 / d2;
            assert!((ratio - 8.0).abs() < 0.05, "ratio {ratio} for ({a}, {b})");
        }
    }

    #[test]
    fn nonlinear_law_matches_its_series_expansion() {
        // u_nl - u_lin = (kp1 theta + kp2 theta_dot) theta^2 / 2 - g theta^3 / (6 beta) + O(s^5)
        let c = ControllerConfig::default();
        let (theta, theta_dot) = (2e-3, -3e-3);
        let expected = (c.kp[0] * theta + c.kp[1] * theta_dot) * theta * theta / 2.0
            - c.gravity * theta.powi(3) / (6.0 * c.beta);
        let got = nonlinear_minus_linear(theta, theta_dot);
        assert!(
            ((got - expected) / expected).abs() < 1e-4,
            "{got} vs {expected}"
        );
    }

    #[test]
    fn first_sample_has_zero_rates_then_backward_differences() {
        let mut c = SampledController::new(ControllerConfig::default());
        assert_eq!(c.rate_estimates(0.3, 0.1), (0.0, 0.0));
        c.complete_sample(0.3, 0.1);
        let (td, zd) = c.rate_estimates(0.28, 0.11);
        assert!((td - (-1.0)).abs() < 1e-12);
        assert!((zd - 0.5).abs() < 1e-12);
    }

    #[test]
    fn one_sample_delay_applies_the_previous_output() {
        let config = ControllerConfig {
            delay_samples: 1,
            law: Law::Linear,
            ..ControllerConfig::default()
        };
        let undelayed = ControllerConfig {
            delay_samples: 0,
            ..config.clone()
        };
        let mut delayed = SampledController::new(config);
        let mut reference = SampledController::new(undelayed);
        let samples = [(0.1, 0.0), (0.09, 0.01), (0.07, 0.03), (0.04, 0.02)];
        let mut previous_u = 0.0;
        for &(theta, z) in &samples {
            assert_eq!(delayed.applied_output(theta, z), previous_u);
            previous_u = reference.applied_output(theta, z);
            delayed.complete_sample(theta, z);
            reference.complete_sample(theta, z);
        }
    }

    #[test]
    fn control_gradient_matches_central_differences() {
        for law in [Law::Nonlinear, Law::Linear] {
            let config = ControllerConfig {
                law,
                gain_scale: 1.2,
                ..ControllerConfig::default()
            };
            let x = [0.7, -1.1, 0.05, 0.3];
            let gradient = config.control_gradient(&x);
            for (j, analytic) in gradient.iter().enumerate() {
                let h = 1e-6;
                let (mut plus, mut minus) = (x, x);
                plus[j] += h;
                minus[j] -= h;
                let numeric = (config.control(&plus) - config.control(&minus)) / (2.0 * h);
                assert!(
                    (numeric - analytic).abs() < 1e-6 * numeric.abs().max(1.0),
                    "{law:?} d u / d x{j}: {analytic} vs {numeric}"
                );
            }
        }
        let saturated = ControllerConfig {
            u_limit: 0.1,
            ..ControllerConfig::default()
        };
        assert_eq!(saturated.control_gradient(&[1.0, 0.0, 0.0, 0.0]), [0.0; 4]);
    }

    #[test]
    fn memory_round_trips() {
        let config = ControllerConfig {
            delay_samples: 2,
            ..ControllerConfig::default()
        };
        let mut c = SampledController::new(config.clone());
        for (theta, z) in [(0.3, 0.0), (0.25, 0.01), (0.2, 0.03)] {
            c.complete_sample(theta, z);
        }
        let mut restored = SampledController::new(config);
        restored.restore_memory(&c.memory()).unwrap();
        assert_eq!(restored, c);
        assert!(restored.restore_memory(&[1.0]).is_err());
        assert!(
            restored
                .restore_memory(&[1.0, 0.0, 0.0, 1.0, 2.0, 3.0])
                .is_err()
        );
    }

    #[test]
    fn saturation_and_gain_scale() {
        let config = ControllerConfig {
            law: Law::Linear,
            gain_scale: 1.2,
            u_limit: 1.0,
            ..ControllerConfig::default()
        };
        assert_eq!(config.control(&[1.0, 0.0, 0.0, 0.0]), 1.0);
        assert_eq!(config.control(&[-1.0, 0.0, 0.0, 0.0]), -1.0);
        let u = config.control(&[0.1, 0.0, 0.0, 0.0]);
        assert!((u - 1.2 * KP_EQ29[0] * 0.1).abs() < 1e-12);
    }

    #[test]
    fn invalid_settings_are_named() {
        let bad = ControllerConfig {
            sample_period: 0.0,
            ..ControllerConfig::default()
        };
        assert!(bad.validate().unwrap_err().contains("sample_period"));
        let bad = ControllerConfig {
            u_limit: -1.0,
            ..ControllerConfig::default()
        };
        assert!(bad.validate().unwrap_err().contains("u_limit"));
    }
}
