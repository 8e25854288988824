//! The text of `REPORT.md`, and the figures it shows, from the [`Results`].
//!
//! Every number comes from the results or from the code's constants, except the
//! paper's printed values ([`crate::paper`]), which the text marks as the paper's.
//! Numbers are printed with fixed decimals.

use std::fmt::Write as _;

use an_choi::design::format_complex;
use an_choi::sweep::{Configuration, GridMap, Law, Outcome, Verdict};
use pendulum_model::control::ControllerConfig;
use pendulum_model::design::Complex;
use pendulum_model::plant::DEFAULT_MAX_SUBSTEP;

use crate::decimals::fixed;
use crate::paper::{self, Printed};
use crate::study::{self, Boundary, Candidate, Family, Trajectory};
use crate::{
    Figure, MAIN_SCAN_STEP, RESOLUTION, Report, Result, Results, STUDY_SCAN_STEP, figures,
};

/// Three decimals.
fn f3(v: f64) -> String {
    fixed(v, 3)
}

/// A signed difference with three decimals: `+0.012`, `-0.034`, `0.000`.
fn delta(v: f64) -> String {
    let text = fixed(v, 3);
    if text.starts_with('-') || text.chars().all(|c| c == '0' || c == '.') {
        text
    } else {
        format!("+{text}")
    }
}

/// Milliseconds of a duration in seconds, as a whole number when it is one.
fn ms(seconds: f64) -> String {
    let v = seconds * 1e3;
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round() as i64)
    } else {
        fixed(v, 3)
    }
}

/// How a run ended, in words.
fn outcome_text(o: &Outcome) -> String {
    match o.verdict {
        Verdict::Success => "succeeds".to_string(),
        Verdict::Fell => format!("falls at t = {} s", fixed(o.time, 2)),
        Verdict::NotSettled => format!(
            "stays up but leaves the final band at t = {} s",
            fixed(o.time, 2)
        ),
        Verdict::Stopped => format!("is stopped by an FMU at t = {} s", fixed(o.time, 2)),
    }
}

/// `a, b, c` of the printed values.
fn printed_list(values: &[Printed]) -> String {
    values
        .iter()
        .map(|p| p.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Our values in the order of the paper's: both sorted, ours placed where the
/// paper's value of the same rank stands.
fn in_paper_order(paper: &[Printed], ours: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let mut sorted: Vec<Complex<f64>> = ours.to_vec();
    sorted.sort_by(|a, b| a.re.total_cmp(&b.re));
    let mut ranks: Vec<usize> = (0..paper.len()).collect();
    ranks.sort_by(|&a, &b| paper[a].value().total_cmp(&paper[b].value()));
    let mut out = vec![Complex::new(0.0, 0.0); paper.len()];
    for (rank, &slot) in ranks.iter().enumerate() {
        out[slot] = sorted[rank];
    }
    out
}

/// Whether every one of ours agrees with the paper's value in the same place, and the
/// largest difference.
fn compare(paper: &[Printed], ours: &[Complex<f64>]) -> (bool, f64) {
    let agrees = paper
        .iter()
        .zip(ours)
        .all(|(p, o)| o.im.abs() < 1e-9 && p.agrees(o.re));
    let worst = paper
        .iter()
        .zip(ours)
        .map(|(p, o)| (o - Complex::new(p.value(), 0.0)).norm())
        .fold(0.0, f64::max);
    (agrees, worst)
}

/// `-2+3j`, `-10`: the shortest text of each part.
fn compact_complex(re: f64, im: f64) -> String {
    if im == 0.0 {
        format!("{re}")
    } else {
        format!("{re}{}{}j", if im < 0.0 { '-' } else { '+' }, im.abs())
    }
}

fn complex_list(values: &[Complex<f64>]) -> String {
    values
        .iter()
        .map(|c| format_complex(*c))
        .collect::<Vec<_>>()
        .join(", ")
}

fn agreement(agrees: bool, worst: f64) -> String {
    if agrees {
        "agrees to the printed digits".to_string()
    } else {
        format!(
            "differs from the printed values by up to {}",
            fixed(worst, 4)
        )
    }
}

/// The changes a configuration makes to the built-in scenario, in words.
fn changes(c: &Configuration) -> String {
    let mut parts = Vec::new();
    if let Some(step) = c.step {
        parts.push(format!("communication step {} ms", ms(step)));
    }
    parts.extend(c.set.iter().map(|s| format!("`{s}`")));
    if c.encoders {
        parts.push("controller reads `plant.theta_enc`, `plant.z_enc`".to_string());
    }
    if parts.is_empty() {
        "none (the built-in scenario)".to_string()
    } else {
        parts.join(", ")
    }
}

/// Whether a pair of boundaries reproduces the paper's to its printed digits.
fn reproduces(linear: f64, nonlinear: f64) -> bool {
    paper::LINEAR_BOUNDARY.agrees(linear) && paper::NONLINEAR_BOUNDARY.agrees(nonlinear)
}

/// The distance of a pair from the paper's: the larger of the two errors.
fn distance(linear: f64, nonlinear: f64) -> f64 {
    (linear - paper::LINEAR_BOUNDARY.value())
        .abs()
        .max((nonlinear - paper::NONLINEAR_BOUNDARY.value()).abs())
}

/// A configuration's (linear, nonlinear) boundaries at a scan step.
fn pair(r: &Results, configuration: &str, scan: f64) -> (f64, f64) {
    (
        r.boundary(configuration, Law::Linear, scan).boundary,
        r.boundary(configuration, Law::Nonlinear, scan).boundary,
    )
}

/// One row of a comparison of boundaries: what, the pair, the change from a
/// reference pair.
struct Row {
    label: String,
    configuration: String,
    pair: (f64, f64),
    reference: Option<(String, (f64, f64))>,
}

impl Row {
    fn delta(&self) -> Option<(f64, f64)> {
        self.reference
            .as_ref()
            .map(|(_, (l, n))| (self.pair.0 - l, self.pair.1 - n))
    }
}

/// Notes on a boundary: the failure that ends it, and successes above it.
fn boundary_note(b: &Boundary) -> String {
    let mut note = format!(
        "{}: from {} rad it {}",
        b.law,
        f3(b.first_failure),
        outcome_text(&b.failure)
    );
    if !b.successes_above.is_empty() {
        let first = b.successes_above[0];
        let last = b.successes_above[b.successes_above.len() - 1];
        let _ = write!(
            note,
            "; yet {} scan point(s) above succeed ({} to {} rad)",
            b.successes_above.len(),
            f3(first),
            f3(last)
        );
    }
    note
}

/// The settling-time cell of a run.
fn settling_cell(t: &Trajectory, tight: f64, loose: f64) -> String {
    match (t.settling_time(loose), t.settling_time(tight)) {
        (Some(a), Some(b)) => format!("{} s ({} s)", fixed(a, 2), fixed(b, 2)),
        (Some(a), None) => format!("{} s (never within {tight} rad)", fixed(a, 2)),
        _ => format!("none: it {}", outcome_text(&t.outcome)),
    }
}

/// The file name of a figure of the trajectories from one angle.
fn angle_file(figure: usize, angle: Printed) -> String {
    format!("fig{figure}-theta0-{angle}.svg")
}

fn map_file(map: &GridMap) -> String {
    format!("roa-{}-{}.svg", map.configuration, map.law)
}

/// Renders the report.
pub fn render(r: &Results) -> Result<Report> {
    let mut figures = Vec::new();
    let mut md = String::new();
    let criterion = &r.criterion;
    let loose = criterion.theta_tolerance;
    let tight = an_choi::summary::SETTLING_BAND;
    let controller = ControllerConfig::default();
    let base = an_choi::scenario::builtin();
    let nc = study::find(&r.configurations, study::NEAR_CONTINUOUS);
    let nc_step = nc.step.unwrap_or(base.step);

    // ---------------------------------------------------------------- header
    md.push_str("# Reproduction report: An and Choi (1995), linear and nonlinear stabilization of a cart-pendulum\n\n");
    let _ = writeln!(
        md,
        "Generated by `{}` from the two FMUs; do not edit by hand. `cargo test -p report` \
         regenerates it and fails when this file or a figure differs from what the FMUs give now.\n",
        crate::COMMAND
    );
    md.push_str(
        "Numbers in **bold quotes** are the paper's printed values; every other number is \
         computed by the command above.\n\n",
    );

    // ---------------------------------------------------------------- how
    md.push_str("## How it was produced\n\n");
    let _ = writeln!(
        md,
        "`{}` packages the FMUs (`cargo xtask fmus`: `target/fmu/InvertedPendulum.fmu` and \
         `target/fmu/NonlinearController.fmu`) and runs the `report` binary, which rewrites \
         `report/REPORT.md` and `report/figures/*.svg` and `*.png`. Every number below comes from closed-loop \
         co-simulations of the two FMUs by the harness master (`harness::Simulation`, through \
         `an_choi::sweep::Engine` for the many runs), {} runs in all; the gains and eigenvalues \
         come from `cosim design` (`an_choi::design`).\n",
        crate::COMMAND,
        r.runs
    );
    md.push_str(
        "Every figure is written twice from one drawing, as SVG (shown here) and as PNG beside it \
         (`report/figures/*.png`); the PNG's text is drawn from DejaVu Sans compiled into the \
         `report` binary, so no system font is needed.\n\n",
    );

    // ---------------------------------------------------------------- model
    md.push_str("## Model and success criterion\n\n");
    let _ = writeln!(
        md,
        "The model is `shared/MODEL.md`: the plant of eqs (5) and (7) with full coupling \
         (Table 1's parameters), integrated by the FMU with fixed Dormand-Prince 5 sub-steps of \
         at most {} ms; the controller FMU samples every {} ms, estimates both rates by backward \
         differences (eq 31) and applies the linear law `u = kp . x` (eq 32) or the nonlinear law \
         (eqs 16-25), with the gains of eq (29). Each run starts from `(theta0, theta_dot0, 0, 0)`.\n",
        ms(DEFAULT_MAX_SUBSTEP),
        ms(controller.sample_period)
    );
    let _ = writeln!(
        md,
        "**Success criterion** (`an_choi::sweep::Criterion::ISSUE`, the bounded criterion of the \
         sweep): a run succeeds when {}. Quoting the sweep's documentation: \"at every \
         communication point with `t >= {} s`\" for the final window, and \"The bounded criterion \
         counts the small limit cycles that encoder quantization causes as upright.\" Anything \
         else fails: the pendulum fell, it did not settle, or an FMU stopped the run.\n",
        criterion,
        fixed(criterion.duration - criterion.window, 0)
    );
    let _ = writeln!(
        md,
        "**Boundary** along `theta0` (with `theta_dot0 = 0`): the largest `theta0` such that every \
         tried `theta0'` in `(0, theta0]` succeeds: a scan of `(0, pi/2]` in steps of {} rad (the \
         sweep's default), then bisection of the first failing interval to {} rad. The search is the \
         one of `an_choi::sweep::boundaries` with plain bisection, so that the last digit does not \
         depend on the number of cores. The discrepancy study scans in steps of {} rad.\n",
        MAIN_SCAN_STEP, RESOLUTION, STUDY_SCAN_STEP
    );
    let _ = writeln!(
        md,
        "**Settling time**: the last communication point at which `|theta| > {loose} rad` (the \
         criterion's final band); in brackets, the same with `cosim run`'s summary band of \
         {tight} rad (`an_choi::summary::SETTLING_BAND`). Both only for runs that succeed.\n"
    );

    // ---------------------------------------------------------------- configurations
    md.push_str("## Configurations\n\n");
    let _ = writeln!(
        md,
        "Each configuration changes the built-in scenario of `cosim run` ({} ms communication \
         step, the controller reading the true `plant.theta` and `plant.z`). The near-continuous \
         one stands for the paper's simulation (section IV, figs 6-8): with a {} ms sample the \
         controller is all but continuous, and its backward differences all but the true rates.\n",
        ms(base.step),
        ms(nc_step)
    );
    md.push_str(
        "| configuration | what it models | changes to the built-in scenario |\n|---|---|---|\n",
    );
    for c in &r.configurations {
        let _ = writeln!(md, "| `{}` | {} | {} |", c.name, c.description, changes(c));
    }
    md.push('\n');

    // ---------------------------------------------------------------- claims
    md.push_str("## The paper's claims beside ours\n\n");
    md.push_str("| claim | paper | ours | note |\n|---|---|---|---|\n");
    let eq27 = &r.design.models["eq27"];
    let unrounded = &r.design.models["unrounded"];
    let eig = |m: &an_choi::design::ModelReport| -> Vec<Complex<f64>> {
        let values: Vec<Complex<f64>> = m
            .eigenvalues
            .iter()
            .map(|c| Complex::new(c.re, c.im))
            .collect();
        in_paper_order(&paper::EIGENVALUES, &values)
    };
    let (e27, eun) = (eig(eq27), eig(unrounded));
    let (ok, worst) = compare(&paper::EIGENVALUES, &e27);
    let _ = writeln!(
        md,
        "| eig A, on the rounded eq (27) matrices | **\"{}\"** | {} | {} |",
        printed_list(&paper::EIGENVALUES),
        complex_list(&e27),
        agreement(ok, worst)
    );
    let (ok, worst) = compare(&paper::EIGENVALUES, &eun);
    let _ = writeln!(
        md,
        "| eig A, eq (26) from Table 1 unrounded | **\"{}\"** | {} | {}; the paper's values are those of its rounded matrices |",
        printed_list(&paper::EIGENVALUES),
        complex_list(&eun),
        agreement(ok, worst)
    );
    let poles = r
        .design
        .poles
        .iter()
        .map(|c| compact_complex(c.re, c.im))
        .collect::<Vec<_>>()
        .join(", ");
    let kp_row = |key: &str, what: &str, md: &mut String| {
        let kp = r.design.designs[key].kp();
        let ours: Vec<Complex<f64>> = kp.iter().map(|&k| Complex::new(k, 0.0)).collect();
        let (ok, worst) = compare(&paper::KP, &ours);
        let _ = writeln!(
            md,
            "| kp, poles {} (Ackermann) {what} | **\"{}\"** | {} | {} |",
            poles,
            printed_list(&paper::KP),
            complex_list(&ours),
            agreement(ok, worst)
        );
    };
    kp_row("ackermann_eq27", "on the rounded eq (27) matrices", &mut md);
    kp_row("ackermann", "on eq (26) unrounded", &mut md);
    for c in &r.configurations {
        let lin = r.boundary(&c.name, Law::Linear, MAIN_SCAN_STEP);
        let non = r.boundary(&c.name, Law::Nonlinear, MAIN_SCAN_STEP);
        let verdict = if reproduces(lin.boundary, non.boundary) {
            "agrees with the paper's simulation to the printed digits"
        } else {
            "differs from the paper's simulation"
        };
        let _ = writeln!(
            md,
            "| boundary along θ0, linear / nonlinear, `{}` | **\"{}\" / \"{}\"** rad (simulation) | {} / {} rad | {verdict} ({} / {}); {}; {} |",
            c.name,
            paper::LINEAR_BOUNDARY,
            paper::NONLINEAR_BOUNDARY,
            f3(lin.boundary),
            f3(non.boundary),
            delta(lin.boundary - paper::LINEAR_BOUNDARY.value()),
            delta(non.boundary - paper::NONLINEAR_BOUNDARY.value()),
            boundary_note(lin),
            boundary_note(non)
        );
    }
    for angle in paper::FIGURE_ANGLES {
        for law in Law::BOTH {
            let nc_run = r.trajectory(study::NEAR_CONTINUOUS, law, angle.value());
            let rig_run = r.trajectory(study::RIG, law, angle.value());
            let large = angle == paper::FIGURE_ANGLES[2];
            let claim = match (large, law) {
                (false, _) => format!("about **\"{}\"** s", paper::SETTLING_TIME),
                (true, Law::Nonlinear) => format!("about **\"{}\"** s", paper::SETTLING_TIME_LARGE),
                (true, Law::Linear) => "not stabilized".to_string(),
            };
            let paper_value = match (large, law) {
                (false, _) => Some(paper::SETTLING_TIME.value()),
                (true, Law::Nonlinear) => Some(paper::SETTLING_TIME_LARGE.value()),
                (true, Law::Linear) => None,
            };
            let note = match (paper_value, nc_run.settling_time(loose)) {
                (Some(p), Some(t)) => format!("{} s from the paper's", delta(t - p)),
                (Some(_), None) => "the paper's run settles, ours does not".to_string(),
                (None, Some(_)) => "ours settles, the paper's does not".to_string(),
                (None, None) => "neither settles, as in the paper".to_string(),
            };
            let _ = writeln!(
                md,
                "| settling time, {law} law, from θ0 = **\"{angle}\"** rad | {claim} | {} | `{}`; {note}; on `{}`: {} |",
                settling_cell(nc_run, tight, loose),
                study::NEAR_CONTINUOUS,
                study::RIG,
                settling_cell(rig_run, tight, loose)
            );
        }
    }
    let e = &r.experiment;
    let window_start = criterion.duration - criterion.window;
    let stays = if e.outcome.success() { "yes" } else { "no" };
    let experiment_boundary = r.boundary(study::EXPERIMENT, Law::Nonlinear, MAIN_SCAN_STEP);
    let _ = writeln!(
        md,
        "| experiment: nonlinear law from θ0 = **\"{}\"** rad, gains ×**\"{}\"**, **\"{}\"** s sampling, encoders (`{}`): stays up | yes | {stays}: it {} | this configuration's nonlinear boundary is {} rad |",
        paper::EXPERIMENT_ANGLE,
        paper::EXPERIMENT_GAIN_SCALE,
        paper::EXPERIMENT_SAMPLE_PERIOD,
        study::EXPERIMENT,
        outcome_text(&e.outcome),
        f3(experiment_boundary.boundary)
    );
    let cart_note = |t: &Trajectory| {
        format!(
            "largest \\|z\\| {} cm over the run, {} cm over the last {} s",
            fixed(t.max_abs_z(0.0) * 100.0, 2),
            fixed(t.max_abs_z(window_start) * 100.0, 2),
            fixed(criterion.window, 0)
        )
    };
    let excursion = paper::EXPERIMENT_CART_EXCURSION.value();
    let up = if e.outcome.success() {
        Some((e, "the experiment's run".to_string()))
    } else {
        r.closest.as_ref().map(|c| {
            let what = format!(
                "the closest setting that stays up, θ0 = {} rad (the experiment's run falls)",
                f3(c.theta0)
            );
            (c, what)
        })
    };
    let (cart_ours, cart_note_text) = match &up {
        Some((t, what)) => (
            cart_note(t),
            format!(
                "{what}; over the last {} s that is {}× the paper's",
                fixed(criterion.window, 0),
                fixed(t.max_abs_z(window_start) / excursion, 1)
            ),
        ),
        None => ("none: the run falls".to_string(), String::new()),
    };
    let _ = writeln!(
        md,
        "| experiment: cart excursion | within about **\"{}\"** cm of the rail centre | {cart_ours} | {cart_note_text} |",
        fixed(excursion * 100.0, 0)
    );
    md.push('\n');

    // ---------------------------------------------------------------- figs 6-8
    md.push_str("## Figures 6, 7 and 8: θ(t) under both laws\n\n");
    let _ = writeln!(
        md,
        "Configuration `{}` ({}), the closest to the paper's simulation. Curves are plotted every \
         {} ms of the {} ms record; a dashed line marks where a run fails. The grey band is the \
         criterion's ±{loose} rad.\n",
        nc.name,
        nc.description,
        ms(nc_step
            * figures::stride(
                r.trajectory(
                    study::NEAR_CONTINUOUS,
                    Law::Linear,
                    paper::FIGURE_ANGLES[0].value()
                )
                .t
                .len()
            ) as f64),
        ms(nc_step)
    );
    for (k, angle) in paper::FIGURE_ANGLES.iter().enumerate() {
        let figure = 6 + k;
        let runs: Vec<&Trajectory> = Law::BOTH
            .iter()
            .map(|&law| r.trajectory(study::NEAR_CONTINUOUS, law, angle.value()))
            .collect();
        let title = format!(
            "Like fig. {figure}: θ(t) from θ0 = {angle} rad, {} configuration",
            nc.name
        );
        let file = angle_file(figure, *angle);
        figures.push(Figure::new(
            file.clone(),
            figures::theta_figure(&title, &runs, criterion.duration, loose)?,
        ));
        let what: Vec<String> = runs
            .iter()
            .map(|t| format!("the {} law {}", t.law, outcome_text(&t.outcome)))
            .collect();
        let _ = writeln!(
            md,
            "![{title}](figures/{file})\n\n*Like the paper's fig. {figure}: θ(t) from θ0 = **\"{angle}\"** rad (other states 0), `{}` configuration; {}.*\n",
            nc.name,
            what.join(", ")
        );
    }

    // ---------------------------------------------------------------- fig 11
    md.push_str("## Figure 11: the experiment\n\n");
    let (shown, label) = match (&r.closest, e.outcome.success()) {
        (_, true) => (
            e,
            format!(
                "the experiment's setting: configuration `{}`, nonlinear law, θ0 = **\"{}\"** rad",
                study::EXPERIMENT,
                paper::EXPERIMENT_ANGLE
            ),
        ),
        (Some(c), false) => (
            c,
            format!(
                "NOT the experiment's setting: from θ0 = **\"{}\"** rad the run {} in configuration `{}`, so this is the closest setting that stays up: the same configuration and law from θ0 = {} rad, its boundary",
                paper::EXPERIMENT_ANGLE,
                outcome_text(&e.outcome),
                study::EXPERIMENT,
                f3(c.theta0)
            ),
        ),
        (None, false) => (
            e,
            format!(
                "the experiment's setting, which fails: it {}",
                outcome_text(&e.outcome)
            ),
        ),
    };
    let title = if std::ptr::eq(shown, e) {
        format!(
            "Like fig. 11: {} law, θ0 = {} rad, {}",
            shown.law,
            f3(shown.theta0),
            shown.configuration
        )
    } else {
        format!(
            "Closest setting that stays up (θ0 = {} rad, not {}): {} law, {}",
            f3(shown.theta0),
            paper::EXPERIMENT_ANGLE,
            shown.law,
            shown.configuration
        )
    };
    figures.push(Figure::new(
        "fig11-experiment.svg".to_string(),
        figures::states_figure(&title, shown, criterion.duration)?,
    ));
    let _ = writeln!(
        md,
        "![{title}](figures/fig11-experiment.svg)\n\n*Like the paper's fig. 11: θ, dθ/dt, z, dz/dt (the plant's true states) and u, for {label}. {}; largest \\|u\\| {} V; over the last {} s, largest \\|θ\\| {} rad.*\n",
        capitalize(&cart_note(shown)),
        fixed(shown.max_abs_u(), 2),
        fixed(criterion.window, 0),
        fixed(shown.max_abs_theta(window_start), 4)
    );

    // ---------------------------------------------------------------- maps
    md.push_str("## Regions of attraction in (θ0, dθ/dt(0))\n\n");
    md.push_str(
        "Each cell is one run from `(theta0, theta_dot0, 0, 0)`, judged by the criterion above \
         (`an_choi::sweep::grid`). The cross marks the 1-D boundary of the claims table.\n\n",
    );
    md.push_str("| configuration | law | grid (θ0 × dθ/dt(0)) | runs | successes |\n|---|---|---|---|---|\n");
    for (axes, map) in &r.maps {
        let n = map.outcomes.len();
        let ok = map.outcomes.iter().filter(|o| o.success()).count();
        let _ = writeln!(
            md,
            "| `{}` | {} | {} × {}: θ0 from {} to {} rad, dθ/dt(0) from {} to {} rad/s | {n} | {ok} ({} %) |",
            map.configuration,
            map.law,
            axes.theta0.count,
            axes.theta_dot0.count,
            fixed(axes.theta0.min, 2),
            fixed(axes.theta0.max, 2),
            fixed(axes.theta_dot0.min, 1),
            fixed(axes.theta_dot0.max, 1),
            fixed(100.0 * map.success_fraction(), 1)
        );
    }
    md.push('\n');
    let _ = writeln!(
        md,
        "The near-continuous grid is coarser: its runs take {} times as many steps as the rig's.\n",
        fixed(base.step / nc_step, 0)
    );
    for (_, map) in &r.maps {
        let b = r
            .boundary(&map.configuration, map.law, MAIN_SCAN_STEP)
            .boundary;
        let title = format!(
            "Region of attraction, {} law, {} configuration",
            map.law, map.configuration
        );
        let file = map_file(map);
        figures.push(Figure::new(
            file.clone(),
            figures::roa_map(&title, map, Some(b))?,
        ));
        let _ = writeln!(md, "![{title}](figures/{file})\n");
    }

    // ---------------------------------------------------------------- discrepancy
    discrepancy(r, &mut md);

    figures.sort_by(|a, b| a.file.cmp(&b.file));
    Ok(Report {
        markdown: md,
        figures,
    })
}

fn capitalize(text: &str) -> String {
    let mut chars = text.chars();
    chars
        .next()
        .map(|c| c.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

/// The rows of one family of the study: its references first, then its candidates.
fn family_rows(r: &Results, family: Family) -> Vec<Row> {
    let scan = STUDY_SCAN_STEP;
    let mut rows = Vec::new();
    let candidates: Vec<&Candidate> = r.candidates.iter().filter(|c| c.family == family).collect();
    let mut references: Vec<&str> = vec![family.base()];
    for c in &candidates {
        if !references.contains(&c.reference.as_str()) {
            references.push(&c.reference);
        }
    }
    for name in references {
        rows.push(Row {
            label: format!("reference: `{name}`"),
            configuration: name.to_string(),
            pair: pair(r, name, scan),
            reference: None,
        });
    }
    for c in candidates {
        rows.push(Row {
            label: c.label.clone(),
            configuration: c.configuration.name.clone(),
            pair: pair(r, &c.configuration.name, scan),
            reference: Some((c.reference.clone(), pair(r, &c.reference, scan))),
        });
    }
    rows
}

/// Notes on the unusual boundaries of a row: none at all, or successes above.
fn row_notes(r: &Results, row: &Row, scan: f64) -> String {
    let mut notes = Vec::new();
    for law in Law::BOTH {
        let b = r.boundary(&row.configuration, law, scan);
        if b.boundary == 0.0 {
            notes.push(format!(
                "{law}: no tried θ0 succeeds, down to {} rad (where it {})",
                fixed(b.first_failure, 4),
                outcome_text(&b.failure)
            ));
        }
        if !b.successes_above.is_empty() {
            notes.push(format!(
                "{law}: {} scan point(s) above the boundary succeed",
                b.successes_above.len()
            ));
        }
    }
    notes.join("; ")
}

fn row_table(md: &mut String, r: &Results, rows: &[Row], scan: f64) {
    md.push_str("| explanation | configuration | linear | nonlinear | change from | Δ linear | Δ nonlinear | reproduces the paper? | notes |\n|---|---|---|---|---|---|---|---|---|\n");
    let _ = writeln!(
        md,
        "| the paper's simulation | - | **\"{}\"** | **\"{}\"** | | | | | |",
        paper::LINEAR_BOUNDARY,
        paper::NONLINEAR_BOUNDARY
    );
    for row in rows {
        let (from, dl, dn) = match (&row.reference, row.delta()) {
            (Some((name, _)), Some((dl, dn))) => (format!("`{name}`"), delta(dl), delta(dn)),
            _ => (String::new(), String::new(), String::new()),
        };
        let verdict = if reproduces(row.pair.0, row.pair.1) {
            "yes".to_string()
        } else {
            format!(
                "no (off by up to {} rad)",
                f3(distance(row.pair.0, row.pair.1))
            )
        };
        let _ = writeln!(
            md,
            "| {} | `{}` | {} | {} | {from} | {dl} | {dn} | {verdict} | {} |",
            row.label,
            row.configuration,
            f3(row.pair.0),
            f3(row.pair.1),
            row_notes(r, row, scan)
        );
    }
    md.push('\n');
}

/// The discrepancy study section.
fn discrepancy(r: &Results, md: &mut String) {
    let scan = STUDY_SCAN_STEP;
    md.push_str("## Discrepancy study\n\n");
    let (nl, nn) = pair(r, study::NEAR_CONTINUOUS, MAIN_SCAN_STEP);
    let _ = writeln!(
        md,
        "With the printed model and gains, the near-continuous configuration gives {} rad (linear) \
         and {} rad (nonlinear) against the paper's **\"{}\"** and **\"{}\"** rad: {}. Each \
         candidate explanation below changes one thing, with the gains of eq (29) kept (the \
         controller is the paper's, only the simulated plant or controller changes). All boundaries \
         in this section come from a {scan} rad scan and bisection to {RESOLUTION} rad. \"Reproduces\" \
         means both boundaries round to the paper's printed digits (within {} and {} rad).\n",
        f3(nl),
        f3(nn),
        paper::LINEAR_BOUNDARY,
        paper::NONLINEAR_BOUNDARY,
        if reproduces(nl, nn) {
            "they agree to the printed digits"
        } else {
            "they do not agree"
        },
        paper::LINEAR_BOUNDARY.half_unit(),
        paper::NONLINEAR_BOUNDARY.half_unit()
    );
    let _ = writeln!(
        md,
        "The plant splits each communication step into sub-steps no longer than \
         `integrator_step`, so an Euler step longer than the near-continuous {} ms needs a \
         communication step at least as long. In the near-continuous family the Euler candidates \
         therefore run with the controller sampling at the Euler step (a fixed-step simulation of \
         that era evaluates the control law once per step), and they are compared with the same \
         sampling under the accurate integrator, which isolates the integrator's effect. In the rig \
         family the controller keeps its {} ms sample and the plant takes whole Euler steps within \
         it.\n",
        ms(study::find(&r.configurations, study::NEAR_CONTINUOUS)
            .step
            .unwrap_or(0.0)),
        ms(study::rig_period())
    );
    if scan != MAIN_SCAN_STEP {
        let references = [study::NEAR_CONTINUOUS, study::SAMPLED_10MS, study::RIG];
        let differing: Vec<String> = references
            .iter()
            .filter(|name| {
                let (a, b) = (pair(r, name, scan), pair(r, name, MAIN_SCAN_STEP));
                (a.0 - b.0).abs().max((a.1 - b.1).abs()) > RESOLUTION * (1.0 + 1e-9)
            })
            .map(|name| {
                let (a, b) = (pair(r, name, scan), pair(r, name, MAIN_SCAN_STEP));
                format!(
                    "`{name}` ({} / {} rad here, {} / {} rad with the {MAIN_SCAN_STEP} rad scan)",
                    f3(a.0),
                    f3(a.1),
                    f3(b.0),
                    f3(b.1)
                )
            })
            .collect();
        let names: Vec<String> = references.iter().map(|n| format!("`{n}`")).collect();
        if differing.is_empty() {
            let _ = writeln!(
                md,
                "The coarser scan keeps the work small (a near-continuous run takes {} steps); on \
                 the references {} it gives the same boundaries as the claims table's \
                 {MAIN_SCAN_STEP} rad scan, to the {RESOLUTION} rad resolution.\n",
                fixed(
                    r.criterion.duration
                        / study::find(&r.configurations, study::NEAR_CONTINUOUS)
                            .step
                            .unwrap_or(1.0),
                    0
                ),
                names.join(", ")
            );
        } else {
            let _ = writeln!(
                md,
                "The coarser scan keeps the work small; on the references it differs from the \
                 claims table's {MAIN_SCAN_STEP} rad scan for {}.\n",
                differing.join("; ")
            );
        }
    }
    let mut all_rows = Vec::new();
    for family in Family::BOTH {
        let rows = family_rows(r, family);
        let _ = writeln!(
            md,
            "### Candidates on the `{}` configuration\n",
            family.base()
        );
        row_table(md, r, &rows, scan);
        all_rows.extend(rows);
    }

    // What the configurations of the claims table change.
    md.push_str("### What the sampled implementation changes\n\n");
    md.push_str(
        "From the claims table's boundaries: each row compares two configurations that differ in \
         one modelling choice.\n\n",
    );
    let factors: [(&str, &str, &str); 7] = [
        (
            "sampling at 10 ms with backward-difference rates",
            study::SAMPLED_10MS,
            study::NEAR_CONTINUOUS,
        ),
        (
            "sampling at 20 ms with backward-difference rates",
            study::RIG,
            study::NEAR_CONTINUOUS,
        ),
        ("encoder quantization", "rig-encoders", study::RIG),
        ("gains ×1.2", "rig-gains-1.2", study::RIG),
        ("one-sample output delay (eq 30)", "rig-delay", study::RIG),
        ("decoupled cart, eq (6)", "rig-decoupled", study::RIG),
        (
            "encoders and gains ×1.2 together (the experiment)",
            study::EXPERIMENT,
            study::RIG,
        ),
    ];
    let mut factor_rows = Vec::new();
    for (label, configuration, reference) in factors {
        factor_rows.push(Row {
            label: label.to_string(),
            configuration: configuration.to_string(),
            pair: pair(r, configuration, MAIN_SCAN_STEP),
            reference: Some((reference.to_string(), pair(r, reference, MAIN_SCAN_STEP))),
        });
    }
    row_table(md, r, &factor_rows, MAIN_SCAN_STEP);

    // Conclusions, from the numbers.
    md.push_str("### Conclusions\n\n");
    let mut every: Vec<&Row> = all_rows.iter().chain(&factor_rows).collect();
    let mut seen = Vec::new();
    every.retain(|row| {
        let fresh = !seen.contains(&row.configuration);
        seen.push(row.configuration.clone());
        fresh
    });
    let hits: Vec<&&Row> = every
        .iter()
        .filter(|row| reproduces(row.pair.0, row.pair.1))
        .collect();
    if hits.is_empty() {
        md.push_str(
            "- **No explanation reproduces the printed pair**: no configuration or candidate above \
             gives both boundaries to the paper's printed digits.\n",
        );
    } else {
        let names: Vec<String> = hits
            .iter()
            .map(|row| {
                format!(
                    "{} (`{}`: {} / {} rad)",
                    row.label,
                    row.configuration,
                    f3(row.pair.0),
                    f3(row.pair.1)
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "- **Reproduces the printed pair to its printed digits**: {}.",
            names.join("; ")
        );
    }
    if let Some(best) = every
        .iter()
        .min_by(|a, b| distance(a.pair.0, a.pair.1).total_cmp(&distance(b.pair.0, b.pair.1)))
    {
        let _ = writeln!(
            md,
            "- **Closest to the paper**: {} (`{}`) with {} / {} rad, {} / {} rad from the paper's \
             values.",
            best.label,
            best.configuration,
            f3(best.pair.0),
            f3(best.pair.1),
            delta(best.pair.0 - paper::LINEAR_BOUNDARY.value()),
            delta(best.pair.1 - paper::NONLINEAR_BOUNDARY.value())
        );
    }
    let linear_hits: Vec<String> = every
        .iter()
        .filter(|row| paper::LINEAR_BOUNDARY.agrees(row.pair.0))
        .map(|row| {
            format!(
                "{} (`{}`, {})",
                row.label,
                row.configuration,
                f3(row.pair.0)
            )
        })
        .collect();
    let nonlinear_hits: Vec<String> = every
        .iter()
        .filter(|row| paper::NONLINEAR_BOUNDARY.agrees(row.pair.1))
        .map(|row| {
            format!(
                "{} (`{}`, {})",
                row.label,
                row.configuration,
                f3(row.pair.1)
            )
        })
        .collect();
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join("; ")
        }
    };
    let _ = writeln!(
        md,
        "- Linear boundary alone at the printed **\"{}\"** rad: {}.",
        paper::LINEAR_BOUNDARY,
        list(&linear_hits)
    );
    let _ = writeln!(
        md,
        "- Nonlinear boundary alone at the printed **\"{}\"** rad: {}.",
        paper::NONLINEAR_BOUNDARY,
        list(&nonlinear_hits)
    );
    let mut moves: Vec<(&Row, f64, f64)> = Vec::new();
    for row in all_rows.iter().chain(&factor_rows) {
        let known = moves
            .iter()
            .any(|(m, _, _)| m.configuration == row.configuration && m.reference == row.reference);
        if let (Some((l, n)), false) = (row.delta(), known) {
            moves.push((row, l, n));
        }
    }
    moves.sort_by(|a, b| {
        b.1.abs()
            .max(b.2.abs())
            .total_cmp(&a.1.abs().max(a.2.abs()))
            .then_with(|| a.0.configuration.cmp(&b.0.configuration))
    });
    let movers: Vec<String> = moves
        .iter()
        .take(5)
        .map(|(row, l, n)| {
            format!(
                "{} (`{}` against `{}`: {} / {} rad)",
                row.label,
                row.configuration,
                row.reference.as_ref().map_or("", |(name, _)| name.as_str()),
                delta(*l),
                delta(*n)
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "- **What moves the boundaries most** (largest change of either boundary, linear / \
         nonlinear): {}.",
        movers.join("; ")
    );
    let name = |row: &Row| format!("{} (`{}`)", row.label, row.configuration);
    let raise: Vec<String> = moves
        .iter()
        .filter(|(_, l, n)| *l > RESOLUTION && *n > RESOLUTION)
        .map(|(row, _, _)| name(row))
        .collect();
    let lower: Vec<String> = moves
        .iter()
        .filter(|(_, l, n)| *l < -RESOLUTION || *n < -RESOLUTION)
        .map(|(row, _, _)| name(row))
        .collect();
    let _ = writeln!(md, "- Raise both boundaries: {}.", list(&raise));
    let _ = writeln!(md, "- Lower at least one boundary: {}.", list(&lower));
    let still: Vec<String> = moves
        .iter()
        .filter(|(_, l, n)| l.abs().max(n.abs()) <= RESOLUTION * (1.0 + 1e-9))
        .map(|(row, _, _)| format!("{} (`{}`)", row.label, row.configuration))
        .collect();
    let _ = writeln!(
        md,
        "- No change beyond the {RESOLUTION} rad resolution: {}.\n",
        list(&still)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_fixed_decimals_and_no_negative_zero() {
        assert_eq!(f3(-0.0001), "0.000");
        assert_eq!(f3(1.0), "1.000");
        assert_eq!(delta(0.0123), "+0.012");
        assert_eq!(delta(-0.0004), "0.000");
        assert_eq!(delta(-0.5), "-0.500");
        assert_eq!(ms(0.001), "1");
        assert_eq!(ms(0.0025), "2.500");
    }

    #[test]
    fn our_values_take_the_paper_order() {
        let ours = [-21.8, 5.5, 0.0, -5.7].map(|v| Complex::new(v, 0.0));
        let ordered = in_paper_order(&paper::EIGENVALUES, &ours);
        let re: Vec<f64> = ordered.iter().map(|c| c.re).collect();
        assert_eq!(re, [0.0, 5.5, -5.7, -21.8]);
        assert!(!compare(&paper::EIGENVALUES, &ordered).0);
    }
}
