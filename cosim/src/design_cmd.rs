//! The command line of `cosim design` (the work is in [`an_choi::design`]).

use an_choi::Result;
use an_choi::design::{DesignOptions, apply_param, design, parse_poles, parse_q, parse_r};

/// Options of `cosim design`.
#[derive(Debug, Clone, clap::Args)]
pub struct DesignArgs {
    /// The four closed-loop poles for Ackermann's formula, comma-separated; `a±bj`
    /// is a conjugate pair.
    #[arg(
        long,
        value_name = "LIST",
        default_value = "-2+3j,-2-3j,-10,-10",
        allow_hyphen_values = true
    )]
    pub poles: String,
    /// A plant parameter of the unrounded model (M, m, l, J, c, F, G, g, as in the
    /// plant FMU), e.g. `--param l=0.25`. Repeatable.
    #[arg(long = "param", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub param: Vec<String>,
    /// LQR: the diagonal of the state weight Q (theta, theta_dot, z, z_dot).
    #[arg(
        long,
        value_name = "LIST",
        default_value = "1,0,1,0",
        allow_hyphen_values = true
    )]
    pub q: String,
    /// LQR: the input weight R.
    #[arg(
        long,
        value_name = "R",
        default_value = "1",
        allow_hyphen_values = true
    )]
    pub r: String,
    /// Print JSON: `designs.<name>.kp1`..`kp4` for each design.
    #[arg(long)]
    pub json: bool,
}

/// `cosim design`.
pub fn main(args: DesignArgs) -> Result<()> {
    let mut options = DesignOptions {
        poles: parse_poles(&args.poles)?,
        q: parse_q(&args.q)?,
        r: parse_r(&args.r)?,
        ..Default::default()
    };
    for arg in &args.param {
        apply_param(&mut options.params, arg)?;
    }
    let report = design(&options)?;
    if args.json {
        outln!("{}", report.to_json());
    } else {
        out!("{}", report.text());
    }
    Ok(())
}
