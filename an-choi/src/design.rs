//! `cosim design`: the linear model of eq (26), its eigenvalues, and state-feedback
//! gains by pole placement (Ackermann, eqs (28)-(29)) and by LQR.
//!
//! Three designs, all for the law `u = kp1 theta + kp2 theta_dot + kp3 z + kp4 z_dot`
//! that the controller FMU takes as `kp1`..`kp4`:
//!
//! - `ackermann_eq27`: Ackermann's formula on the rounded matrices printed as eq (27),
//!   which gives eq (29) (the plant parameters do not enter);
//! - `ackermann`: the same poles on eq (26) computed from the plant parameters;
//! - `lqr`: the linear-quadratic regulator on eq (26) from the parameters, with a
//!   diagonal state weight `Q` (default `diag(1, 0, 1, 0)`: angle and cart position)
//!   and input weight `R` (default 1).
//!
//! The numerical work is [`pendulum_model::design`]; this module parses the options,
//! and renders the text and JSON.
//!
//! ```
//! use an_choi::design::{DesignOptions, design};
//!
//! let report = design(&DesignOptions::default()).unwrap();
//! let kp = report.designs["ackermann_eq27"].kp();
//! assert_eq!(kp.map(|k| (k * 1e4).round() / 1e4), [3.6542, 0.6098, 1.8022, 1.8692]);
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;

use pendulum_model::PlantParams;
use pendulum_model::design::{self, Complex, PAPER_POLES};
use pendulum_model::linear::{EQ27, LinearModel, eq26};
use serde::Serialize;

use crate::error::{Error, Result};
use harness::scenario::did_you_mean;

/// The plant parameter names, as in the plant FMU, with their units.
pub const PARAMETERS: [(&str, &str); 8] = [
    ("M", "kg"),
    ("m", "kg"),
    ("l", "m"),
    ("J", "kg m^2"),
    ("c", "kg m^2/s"),
    ("F", "kg/s"),
    ("G", "N/V"),
    ("g", "m/s^2"),
];

/// The default LQR state weight: the diagonal of `Q`.
pub const DEFAULT_Q: [f64; 4] = [1.0, 0.0, 1.0, 0.0];

/// The default LQR input weight.
pub const DEFAULT_R: f64 = 1.0;

/// What to design.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOptions {
    /// The closed-loop poles for Ackermann's formula.
    pub poles: [Complex<f64>; 4],
    /// The plant parameters of the unrounded model.
    pub params: PlantParams,
    /// The diagonal of the LQR state weight `Q`.
    pub q: [f64; 4],
    /// The LQR input weight `R`.
    pub r: f64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            poles: PAPER_POLES,
            params: PlantParams::TABLE_1,
            q: DEFAULT_Q,
            r: DEFAULT_R,
        }
    }
}

fn parameter_mut<'p>(params: &'p mut PlantParams, name: &str) -> Option<&'p mut f64> {
    Some(match name {
        "M" => &mut params.cart_mass,
        "m" => &mut params.pendulum_mass,
        "l" => &mut params.com_distance,
        "J" => &mut params.inertia,
        "c" => &mut params.pivot_friction,
        "F" => &mut params.cart_friction,
        "G" => &mut params.motor_gain,
        "g" => &mut params.gravity,
        _ => return None,
    })
}

fn parameter(params: &PlantParams, name: &str) -> f64 {
    let mut copy = *params;
    parameter_mut(&mut copy, name).map_or(f64::NAN, |v| *v)
}

/// Applies `--param NAME=VALUE` to `params`. `M`, `m` and `l` must be positive; `J`,
/// `c` and `F` at least 0; `G` and `g` finite.
pub fn apply_param(params: &mut PlantParams, arg: &str) -> harness::Result<()> {
    let bad = |message: String| harness::Error::Argument {
        option: "--param",
        value: arg.to_string(),
        message,
    };
    let (name, text) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected NAME=VALUE, e.g. l=0.25".to_string()))?;
    let name = name.trim();
    let names: Vec<&str> = PARAMETERS.iter().map(|(n, _)| *n).collect();
    let slot = parameter_mut(params, name).ok_or_else(|| {
        // Names differ only in case (M and m, G and g): suggest case-sensitively.
        let hint = did_you_mean(name, names.iter().copied().filter(|n| n.len() > 1));
        bad(format!(
            "unknown parameter `{name}`{hint}; the parameters are {}",
            names.join(", ")
        ))
    })?;
    let value: f64 = text
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| bad(format!("`{}` is not a finite number", text.trim())))?;
    let allowed = match name {
        "M" | "m" | "l" => value > 0.0,
        "J" | "c" | "F" => value >= 0.0,
        _ => true,
    };
    if !allowed {
        let rule = if matches!(name, "M" | "m" | "l") {
            "> 0"
        } else {
            ">= 0"
        };
        return Err(bad(format!("{name} must be {rule}")));
    }
    *slot = value;
    Ok(())
}

/// Parses one complex number: `-10`, `-2+3j`, `-2-3i`, `3j`, `1e-3-2.5j`.
fn parse_complex(text: &str) -> Option<Complex<f64>> {
    let t = text.trim();
    let number = |s: &str| s.parse::<f64>().ok().filter(|v| v.is_finite());
    let Some(body) = t.strip_suffix(['j', 'i']) else {
        return Some(Complex::new(number(t)?, 0.0));
    };
    // The sign that starts the imaginary part: the last + or - not at the start and
    // not in an exponent.
    let bytes = body.as_bytes();
    let split = (1..bytes.len())
        .rev()
        .find(|&k| matches!(bytes[k], b'+' | b'-') && !matches!(bytes[k - 1], b'e' | b'E'));
    let (re, im) = match split {
        Some(k) => (number(&body[..k])?, &body[k..]),
        None => (0.0, body),
    };
    let im = match im {
        "" | "+" => 1.0,
        "-" => -1.0,
        s => number(s)?,
    };
    Some(Complex::new(re, im))
}

/// Parses `--poles`: four comma-separated poles, `-2+3j,-2-3j,-10,-10`; `a±bj`
/// stands for the pair `a+bj, a-bj`. Complex poles must come in conjugate pairs.
pub fn parse_poles(text: &str) -> harness::Result<[Complex<f64>; 4]> {
    let bad = |message: String| harness::Error::Argument {
        option: "--poles",
        value: text.to_string(),
        message,
    };
    let mut poles = Vec::new();
    for item in text.split(',').map(str::trim) {
        if item.is_empty() {
            return Err(bad(
                "an empty pole (expected e.g. -2+3j,-2-3j,-10,-10)".to_string()
            ));
        }
        let pair = item.split_once('±');
        let parsed = match pair {
            Some((re, im)) => parse_complex(&format!("{re}+{im}"))
                .filter(|p| p.im != 0.0)
                .map(|p| vec![p, p.conj()]),
            None => parse_complex(item).map(|p| vec![p]),
        };
        match parsed {
            Some(p) => poles.extend(p),
            None => {
                return Err(bad(format!(
                    "`{item}` is not a pole (expected a real or complex number such as -10, -2+3j or -2±3j)"
                )));
            }
        }
    }
    let poles: [Complex<f64>; 4] = poles.try_into().map_err(|p: Vec<_>| {
        bad(format!(
            "expected 4 poles (the model has 4 states), got {}",
            p.len()
        ))
    })?;
    design::characteristic_polynomial(&poles).map_err(|e| bad(e.to_string()))?;
    Ok(poles)
}

/// Parses `--q`: the diagonal of `Q`, four comma-separated numbers `>= 0`.
pub fn parse_q(text: &str) -> harness::Result<[f64; 4]> {
    let bad = |message: String| harness::Error::Argument {
        option: "--q",
        value: text.to_string(),
        message,
    };
    let values = text
        .split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| bad(format!("`{s}` is not a finite number >= 0")))
        })
        .collect::<harness::Result<Vec<f64>>>()?;
    values.try_into().map_err(|v: Vec<f64>| {
        bad(format!(
            "expected the 4 diagonal entries of Q (theta, theta_dot, z, z_dot), got {}",
            v.len()
        ))
    })
}

/// Parses `--r`: a finite number `> 0`.
pub fn parse_r(text: &str) -> harness::Result<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| harness::Error::Argument {
            option: "--r",
            value: text.to_string(),
            message: "expected a finite number > 0".to_string(),
        })
}

/// A complex number for JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cplx {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<Complex<f64>> for Cplx {
    fn from(c: Complex<f64>) -> Self {
        Cplx { re: c.re, im: c.im }
    }
}

/// A linear model and its eigenvalues.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelReport {
    /// What it is.
    pub description: String,
    /// `A`, row by row.
    pub a: [[f64; 4]; 4],
    /// `B`.
    pub b: [f64; 4],
    /// The eigenvalues of `A`, real part descending.
    pub eigenvalues: Vec<Cplx>,
}

impl ModelReport {
    fn new(description: &str, model: &LinearModel) -> ModelReport {
        ModelReport {
            description: description.to_string(),
            a: model.a,
            b: model.b,
            eigenvalues: design::eigenvalues(model).map(Cplx::from).to_vec(),
        }
    }
}

/// One set of gains, with keys named like the controller FMU's parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gains {
    /// How they were found.
    pub description: String,
    /// Gain on theta.
    pub kp1: f64,
    /// Gain on theta_dot.
    pub kp2: f64,
    /// Gain on z.
    pub kp3: f64,
    /// Gain on z_dot.
    pub kp4: f64,
    /// The eigenvalues of `A + B kp` of the model it was designed on.
    pub closed_loop_poles: Vec<Cplx>,
}

impl Gains {
    fn new(description: String, kp: [f64; 4], model: &LinearModel) -> Gains {
        let poles = design::matrix_eigenvalues(&design::closed_loop(model, &kp));
        Gains {
            description,
            kp1: kp[0],
            kp2: kp[1],
            kp3: kp[2],
            kp4: kp[3],
            closed_loop_poles: poles.map(Cplx::from).to_vec(),
        }
    }

    /// `[kp1, kp2, kp3, kp4]`.
    pub fn kp(&self) -> [f64; 4] {
        [self.kp1, self.kp2, self.kp3, self.kp4]
    }

    /// `--set controller.kp1=... --set controller.kp4=...`, for `cosim run` and
    /// `cosim sweep`.
    pub fn set_args(&self) -> String {
        self.kp()
            .iter()
            .enumerate()
            .map(|(i, k)| format!("--set controller.kp{}={k}", i + 1))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The LQR weights.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrWeights {
    /// The diagonal of `Q`.
    pub q: [f64; 4],
    /// `R`.
    pub r: f64,
}

/// Everything `cosim design` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    /// The plant parameters of the unrounded model, by name.
    pub parameters: BTreeMap<String, f64>,
    /// The parameters given with `--param`.
    pub changed: Vec<String>,
    /// `alpha = F/(M+m)`, 1/s.
    pub alpha: f64,
    /// `beta = G/(M+m)`, m/(s^2 V): the controller FMU's `beta` for these parameters.
    pub beta: f64,
    /// The requested poles.
    pub poles: Vec<Cplx>,
    /// The LQR weights.
    pub lqr_weights: LqrWeights,
    /// `eq27` (rounded, as printed) and `unrounded` (eq 26 from the parameters).
    pub models: BTreeMap<String, ModelReport>,
    /// `ackermann_eq27`, `ackermann` and `lqr`.
    pub designs: BTreeMap<String, Gains>,
}

fn design_error(design: &str) -> impl Fn(design::DesignError) -> Error + '_ {
    move |e| Error::Design {
        design: design.to_string(),
        message: e.to_string(),
    }
}

/// Runs the three designs.
pub fn design(options: &DesignOptions) -> Result<DesignReport> {
    let p = &options.params;
    let unrounded = eq26(p);
    let parameters = PARAMETERS
        .iter()
        .map(|(name, _)| (name.to_string(), parameter(p, name)))
        .collect();
    let changed = PARAMETERS
        .iter()
        .filter(|(name, _)| parameter(p, name) != parameter(&PlantParams::TABLE_1, name))
        .map(|(name, _)| name.to_string())
        .collect();
    let poles_text = options
        .poles
        .iter()
        .map(|c| match c.im {
            0.0 => format!("{}", c.re),
            im if im < 0.0 => format!("{}-{}j", c.re, -im),
            im => format!("{}+{im}j", c.re),
        })
        .collect::<Vec<_>>()
        .join(", ");

    let mut designs = BTreeMap::new();
    let kp =
        design::ackermann(&EQ27, &options.poles).map_err(design_error("Ackermann on eq (27)"))?;
    designs.insert(
        "ackermann_eq27".to_string(),
        Gains::new(
            format!("Ackermann, poles {poles_text}, on the rounded eq (27) matrices"),
            kp,
            &EQ27,
        ),
    );
    let kp = design::ackermann(&unrounded, &options.poles)
        .map_err(design_error("Ackermann on the unrounded model"))?;
    designs.insert(
        "ackermann".to_string(),
        Gains::new(
            format!("Ackermann, poles {poles_text}, on eq (26) from the parameters"),
            kp,
            &unrounded,
        ),
    );
    let q = design::Matrix4::from_diagonal(&design::Vector4::from(options.q));
    let lqr = design::lqr(&unrounded, &q, options.r)
        .map_err(design_error("LQR on the unrounded model"))?;
    designs.insert(
        "lqr".to_string(),
        Gains::new(
            format!(
                "LQR, Q = diag({}), R = {}, on eq (26) from the parameters",
                options.q.map(|v| v.to_string()).join(", "),
                options.r
            ),
            lqr.kp,
            &unrounded,
        ),
    );

    let mut models = BTreeMap::new();
    models.insert(
        "eq27".to_string(),
        ModelReport::new("eq (27): the matrices as printed, rounded", &EQ27),
    );
    models.insert(
        "unrounded".to_string(),
        ModelReport::new("eq (26) from the plant parameters", &unrounded),
    );
    Ok(DesignReport {
        parameters,
        changed,
        alpha: p.alpha(),
        beta: p.beta(),
        poles: options.poles.map(Cplx::from).to_vec(),
        lqr_weights: LqrWeights {
            q: options.q,
            r: options.r,
        },
        models,
        designs,
    })
}

/// A number to 4 decimals, without a sign on zero.
fn fixed4(v: f64) -> String {
    let v = if v.abs() < 5e-5 { 0.0 } else { v };
    format!("{v:.4}")
}

/// `-2.0000+3.0000j`, or `-10.0000` for a real number.
pub fn format_complex(c: Complex<f64>) -> String {
    // A repeated real pole comes out of the eigenvalue solver with an imaginary part
    // of about sqrt(eps); what rounds to 0 is printed as real.
    if fixed4(c.im) == "0.0000" {
        fixed4(c.re)
    } else {
        let sign = if c.im < 0.0 { '-' } else { '+' };
        format!("{}{sign}{}j", fixed4(c.re), fixed4(c.im.abs()))
    }
}

fn complex_list(values: &[Cplx]) -> String {
    values
        .iter()
        .map(|c| format_complex(Complex::new(c.re, c.im)))
        .collect::<Vec<_>>()
        .join(", ")
}

impl DesignReport {
    /// The JSON form.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The text form.
    pub fn text(&self) -> String {
        let mut out = String::new();
        let changed = if self.changed.is_empty() {
            "Table 1".to_string()
        } else {
            format!(
                "Table 1, with {} changed by --param",
                self.changed.join(", ")
            )
        };
        let _ = writeln!(out, "Plant parameters ({changed}):");
        let line: Vec<String> = PARAMETERS
            .iter()
            .map(|(name, unit)| format!("{name} = {} {unit}", self.parameters[*name]))
            .collect();
        let _ = writeln!(out, "  {}", line.join(", "));
        let _ = writeln!(
            out,
            "  alpha = F/(M+m) = {} 1/s, beta = G/(M+m) = {} m/(s^2 V)",
            fixed4(self.alpha),
            fixed4(self.beta)
        );
        let _ = writeln!(
            out,
            "\nLinear model, eq (26): dx/dt = A x + B u, x = [theta, theta_dot, z, z_dot]"
        );
        for key in ["eq27", "unrounded"] {
            let m = &self.models[key];
            let _ = writeln!(out, "\n{}:", m.description);
            for (i, row) in m.a.iter().enumerate() {
                let cells: Vec<String> = row.iter().map(|v| format!("{:>9}", fixed4(*v))).collect();
                let label = if i == 0 { "  A = " } else { "      " };
                let b_label = if i == 0 { "B = " } else { "    " };
                let _ = writeln!(
                    out,
                    "{label}[{} ]   {b_label}[{:>9} ]",
                    cells.join(""),
                    fixed4(m.b[i])
                );
            }
            let _ = writeln!(out, "  eig A = {}", complex_list(&m.eigenvalues));
        }
        let _ = writeln!(
            out,
            "\nGains for u = kp1 theta + kp2 theta_dot + kp3 z + kp4 z_dot (the controller's kp1..kp4):"
        );
        for key in ["ackermann_eq27", "ackermann", "lqr"] {
            let g = &self.designs[key];
            let _ = writeln!(out, "\n{key}: {}", g.description);
            let _ = writeln!(out, "  kp = [{}]", g.kp().map(fixed4).join(", "));
            let _ = writeln!(
                out,
                "  closed-loop poles: {}",
                complex_list(&g.closed_loop_poles)
            );
            let _ = writeln!(out, "  {}", g.set_args());
        }
        if !self.changed.is_empty() {
            let _ = writeln!(
                out,
                "\nThe nonlinear law also uses beta: add --set controller.beta={}{}.",
                self.beta,
                if self.changed.iter().any(|n| n == "g") {
                    format!(" --set controller.g={}", self.parameters["g"])
                } else {
                    String::new()
                }
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poles_parse_in_every_spelling() {
        let expected = PAPER_POLES;
        assert_eq!(parse_poles("-2+3j,-2-3j,-10,-10").unwrap(), expected);
        assert_eq!(parse_poles(" -2+3i , -2-3i,-10,-1e1").unwrap(), expected);
        assert_eq!(parse_poles("-2±3j,-10,-10").unwrap(), expected);
        let p = parse_poles("-1,-2,-1e-1+2e0j,-1e-1-2e0j").unwrap();
        assert_eq!(p[2], Complex::new(-0.1, 2.0));
        let p = parse_poles("1j,-j,-1,-2").unwrap();
        assert_eq!(p[0], Complex::new(0.0, 1.0));
        assert_eq!(p[1], Complex::new(0.0, -1.0));
    }

    #[test]
    fn bad_poles_are_one_line_errors_naming_them() {
        for (text, needle) in [
            ("-2+xj,-2-3j,-10,-10", "`-2+xj` is not a pole"),
            ("-2+3j,-2-4j,-10,-10", "no conjugate partner"),
            ("-2+3j,-2-3j,-10", "expected 4 poles"),
            ("-2+3j,,-10,-10", "empty pole"),
            ("-1,-2,-3,nan", "`nan` is not a pole"),
        ] {
            let err = parse_poles(text).unwrap_err().to_string();
            assert!(err.starts_with(&format!("--poles `{text}`")), "{err}");
            assert!(err.contains(needle), "{err}");
            assert!(!err.contains('\n'));
        }
    }

    #[test]
    fn params_are_checked() {
        let mut p = PlantParams::TABLE_1;
        apply_param(&mut p, "l=0.25").unwrap();
        apply_param(&mut p, "J = 0").unwrap();
        assert_eq!((p.com_distance, p.inertia), (0.25, 0.0));
        for (arg, needle) in [
            ("K=1", "unknown parameter `K`"),
            ("mass=1", "unknown parameter `mass`"),
            ("l", "expected NAME=VALUE"),
            ("l=abc", "`abc` is not a finite number"),
            ("m=0", "m must be > 0"),
            ("F=-1", "F must be >= 0"),
        ] {
            let err = apply_param(&mut p, arg).unwrap_err().to_string();
            assert!(err.contains(needle), "{err}");
            assert!(err.starts_with("--param"), "{err}");
        }
    }

    #[test]
    fn weights_are_checked() {
        assert_eq!(parse_q("1,0,1,0").unwrap(), DEFAULT_Q);
        assert!(parse_q("1,0,1").is_err());
        assert!(parse_q("1,-1,1,0").is_err());
        assert_eq!(parse_r("0.5").unwrap(), 0.5);
        assert!(parse_r("0").is_err());
    }

    #[test]
    fn default_design_reproduces_eq29_and_the_eigenvalues() {
        let report = design(&DesignOptions::default()).unwrap();
        let text = report.text();
        for part in [
            "kp = [3.6542, 0.6098, 1.8022, 1.8692]",
            "kp = [3.6679, 0.6127, 1.8055, 1.8781]",
            "eig A = 5.5232, 0.0000, -5.7032, -21.8000",
            "eig A = 5.5241, 0.0000, -5.6991, -21.7593",
            "Q = diag(1, 0, 1, 0), R = 1",
        ] {
            assert!(text.contains(part), "{part}: {text}");
        }
        // The LQR gain stabilizes the model it was designed on.
        assert!(
            report.designs["lqr"]
                .closed_loop_poles
                .iter()
                .all(|p| p.re < 0.0)
        );
    }
}
