//! The report's pictures, drawn with plotters twice: as SVG and as PNG.
//!
//! Every figure is one drawing function over any plotters backend (the private
//! `Draw` trait), so the two files show the same picture. The PNG's text is
//! rasterized by plotters' `ab_glyph` font backend from DejaVu Sans compiled into
//! the binary (the `dejavu` crate), so no system font is needed; the SVG's text is
//! left to the viewer's `sans-serif` font, laid out with the same font's metrics.

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use an_choi::sweep::{GridMap, Law, Verdict};

use crate::decimals::fixed;
use crate::study::Trajectory;
use crate::{Error, Result};

/// The colour of a law's curves.
fn law_colour(law: Law) -> RGBColor {
    match law {
        Law::Linear => RGBColor(31, 119, 180),
        Law::Nonlinear => RGBColor(214, 39, 40),
    }
}

const GREY: RGBColor = RGBColor(150, 150, 150);
const FONT: &str = "sans-serif";

fn plot_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> Error {
    Error::Plot(e.to_string())
}

/// Registers DejaVu Sans as [`FONT`] for plotters, once per process.
fn register_fonts() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "DejaVu Sans (from the dejavu crate) is not a usable font".to_string())
        })
        .clone()
        .map_err(Error::Plot)
}

/// A picture that can be drawn on any plotters backend.
trait Draw {
    /// Width and height, pixels.
    const SIZE: (u32, u32);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// One figure as SVG text and as PNG bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Picture {
    /// The SVG document.
    pub svg: String,
    /// The PNG file, 8-bit RGB.
    pub png: Vec<u8>,
}

/// Draws `figure` as SVG and as PNG.
fn render<F: Draw>(figure: &F) -> Result<Picture> {
    register_fonts()?;
    let (width, height) = F::SIZE;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, F::SIZE).into_drawing_area();
        figure.draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    let mut rgb = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, F::SIZE).into_drawing_area();
        figure.draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    Ok(Picture {
        svg,
        png: encode_png(&rgb, width, height)?,
    })
}

/// `rgb` (8-bit, row by row) as a PNG file.
fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    let fail = |e: png::EncodingError| Error::Plot(format!("encoding a PNG: {e}"));
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Line art: the slowest setting is still fast here, and the files a third smaller.
    encoder.set_compression(png::Compression::Best);
    let mut writer = encoder.write_header().map_err(fail)?;
    writer.write_image_data(rgb).map_err(fail)?;
    writer.finish().map_err(fail)?;
    Ok(out)
}

/// Points drawn per curve, at most (plus the last one).
pub const CURVE_POINTS: usize = 1000;

/// Every how many recorded points a curve of `n` points is drawn.
pub fn stride(n: usize) -> usize {
    n.saturating_sub(1).div_ceil(CURVE_POINTS).max(1)
}

/// Every [`stride`]-th point, the last one always kept.
fn thin(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n == 0 {
        return Vec::new();
    }
    let stride = stride(n);
    let mut points: Vec<(f64, f64)> = (0..n).step_by(stride).map(|i| (t[i], y[i])).collect();
    if !(n - 1).is_multiple_of(stride) {
        points.push((t[n - 1], y[n - 1]));
    }
    points
}

/// `(min, max)` of the values, widened by 8 % (and to at least `floor` each way
/// around zero when `floor > 0`).
fn range(values: impl Iterator<Item = f64>, floor: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((-floor, floor), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    };
    let pad = 0.08 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Decimals for tick labels over a range of this width.
fn decimals(width: f64) -> usize {
    if width >= 2.0 {
        1
    } else if width >= 0.2 {
        2
    } else {
        3
    }
}

/// The end of a run that did not succeed, for the marker: time and text.
fn failure_note(trajectory: &Trajectory) -> Option<(f64, String)> {
    let o = &trajectory.outcome;
    let what = match o.verdict {
        Verdict::Success => return None,
        Verdict::Fell => "falls",
        Verdict::NotSettled => "not settled",
        Verdict::Stopped => "stopped",
    };
    Some((
        o.time,
        format!("{}: {what} at t = {:.2} s", trajectory.law, o.time),
    ))
}

/// Draws `theta(t)` of runs (one per law) from the same start: figs 6, 7 and 8.
/// `band` is drawn as a grey band around 0, rad.
pub fn theta_figure(
    title: &str,
    runs: &[&Trajectory],
    duration: f64,
    band: f64,
) -> Result<Picture> {
    render(&ThetaFigure {
        title,
        runs,
        duration,
        band,
    })
}

struct ThetaFigure<'a> {
    title: &'a str,
    runs: &'a [&'a Trajectory],
    duration: f64,
    band: f64,
}

impl Draw for ThetaFigure<'_> {
    const SIZE: (u32, u32) = (900, 480);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let ThetaFigure {
            title,
            runs,
            duration,
            band,
        } = *self;
        root.fill(&WHITE).map_err(plot_error)?;
        let (y0, y1) = range(runs.iter().flat_map(|r| r.theta.iter().copied()), 0.2);
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 20))
            .margin(12)
            .margin_right(24)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(0.0..duration, y0..y1)
            .map_err(plot_error)?;
        let d = decimals(y1 - y0);
        chart
            .configure_mesh()
            .x_desc("time t [s]")
            .y_desc("pendulum angle θ [rad]")
            .x_label_formatter(&|v| fixed(*v, 1))
            .y_label_formatter(&|v| fixed(*v, d))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, -band), (duration, band)],
                GREY.mix(0.25).filled(),
            )))
            .map_err(plot_error)?
            .label(format!("|θ| < {band} rad (criterion band)"))
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], GREY.mix(0.25).filled())
            });
        for run in runs {
            let colour = law_colour(run.law);
            let label = match failure_note(run) {
                None => format!("{} law: success", run.law),
                Some((_, note)) => {
                    format!("{} law: {}", run.law, &note[run.law.name().len() + 2..])
                }
            };
            chart
                .draw_series(LineSeries::new(
                    thin(&run.t, &run.theta),
                    colour.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        for (k, run) in runs.iter().enumerate() {
            let Some((time, note)) = failure_note(run) else {
                continue;
            };
            let colour = law_colour(run.law);
            chart
                .draw_series(DashedLineSeries::new(
                    [(time, y0), (time, y1)],
                    6,
                    4,
                    colour.stroke_width(1),
                ))
                .map_err(plot_error)?;
            let y = y1 - (y1 - y0) * (0.06 + 0.07 * k as f64);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("← {note}"),
                    (time, y),
                    (FONT, 14).into_font().color(&colour),
                )))
                .map_err(plot_error)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 14))
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(plot_error)?;
        Ok(())
    }
}

/// One panel of [`states_figure`].
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &Trajectory,
    values: &[f64],
    label: &str,
    duration: f64,
    x_desc: Option<&str>,
) -> Result<()> {
    let (y0, y1) = range(values.iter().copied(), 0.0);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(24)
        .x_label_area_size(if x_desc.is_some() { 40 } else { 22 })
        .y_label_area_size(75)
        .build_cartesian_2d(0.0..duration, y0..y1)
        .map_err(plot_error)?;
    let d = decimals(y1 - y0);
    chart
        .configure_mesh()
        .y_desc(label)
        .x_label_formatter(&|v| fixed(*v, 1))
        .y_label_formatter(&|v| fixed(*v, d))
        .x_desc(x_desc.unwrap_or(""))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .y_labels(5)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(plot_error)?;
    chart
        .draw_series(LineSeries::new(
            thin(&run.t, values),
            law_colour(run.law).stroke_width(2),
        ))
        .map_err(plot_error)?;
    if let Some((time, _)) = failure_note(run) {
        chart
            .draw_series(DashedLineSeries::new(
                [(time, y0), (time, y1)],
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(plot_error)?;
    }
    Ok(())
}

/// All four states and `u` of one run, stacked: fig 11.
pub fn states_figure(title: &str, run: &Trajectory, duration: f64) -> Result<Picture> {
    render(&StatesFigure {
        title,
        run,
        duration,
    })
}

struct StatesFigure<'a> {
    title: &'a str,
    run: &'a Trajectory,
    duration: f64,
}

impl Draw for StatesFigure<'_> {
    const SIZE: (u32, u32) = (900, 1050);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let StatesFigure {
            title,
            run,
            duration,
        } = *self;
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, (FONT, 20)).map_err(plot_error)?;
        let panels = root.split_evenly((5, 1));
        let series: [(&[f64], &str); 5] = [
            (&run.theta, "θ [rad]"),
            (&run.theta_dot, "dθ/dt [rad/s]"),
            (&run.z, "cart z [m]"),
            (&run.z_dot, "dz/dt [m/s]"),
            (&run.u, "voltage u [V]"),
        ];
        for (i, (area, (values, label))) in panels.iter().zip(series).enumerate() {
            let x_desc = (i == 4).then_some("time t [s]");
            panel(area, run, values, label, duration, x_desc)?;
        }
        Ok(())
    }
}

/// The colour and legend text of a verdict in the maps.
fn verdict_style(verdict: Verdict) -> (RGBColor, &'static str) {
    match verdict {
        Verdict::Success => (RGBColor(44, 160, 44), "success"),
        Verdict::Fell => (RGBColor(214, 214, 214), "fell (|θ| reached π/2)"),
        Verdict::NotSettled => (
            RGBColor(255, 187, 120),
            "upright, not settled by the window",
        ),
        Verdict::Stopped => (RGBColor(80, 80, 80), "stopped by an FMU"),
    }
}

/// A 2-D region-of-attraction map: one coloured cell per run, `theta0` across and
/// `theta_dot0` up; `boundary` (the 1-D result, if given) is marked on `theta_dot0 = 0`.
pub fn roa_map(title: &str, map: &GridMap, boundary: Option<f64>) -> Result<Picture> {
    render(&RoaMap {
        title,
        map,
        boundary,
    })
}

struct RoaMap<'a> {
    title: &'a str,
    map: &'a GridMap,
    boundary: Option<f64>,
}

impl Draw for RoaMap<'_> {
    const SIZE: (u32, u32) = (820, 620);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let RoaMap {
            title,
            map,
            boundary,
        } = *self;
        root.fill(&WHITE).map_err(plot_error)?;
        let half = |v: &[f64]| {
            if v.len() > 1 {
                0.5 * (v[1] - v[0])
            } else {
                0.5
            }
        };
        let (dx, dy) = (half(&map.theta0), half(&map.theta_dot0));
        let x = (map.theta0[0] - dx)..(map.theta0[map.theta0.len() - 1] + dx);
        let y = (map.theta_dot0[0] - dy)..(map.theta_dot0[map.theta_dot0.len() - 1] + dy);
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 19))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x, y)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("initial angle θ0 [rad]")
            .y_desc("initial rate dθ/dt(0) [rad/s]")
            .x_label_formatter(&|v| fixed(*v, 1))
            .y_label_formatter(&|v| fixed(*v, 1))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(plot_error)?;
        for verdict in [
            Verdict::Success,
            Verdict::NotSettled,
            Verdict::Fell,
            Verdict::Stopped,
        ] {
            let (colour, text) = verdict_style(verdict);
            let cells: Vec<Rectangle<(f64, f64)>> = (0..map.theta0.len())
                .flat_map(|i| (0..map.theta_dot0.len()).map(move |j| (i, j)))
                .filter(|&(i, j)| map.outcome(i, j).verdict == verdict)
                .map(|(i, j)| {
                    let (cx, cy) = (map.theta0[i], map.theta_dot0[j]);
                    Rectangle::new([(cx - dx, cy - dy), (cx + dx, cy + dy)], colour.filled())
                })
                .collect();
            let count = cells.len();
            if count == 0 {
                continue;
            }
            chart
                .draw_series(cells)
                .map_err(plot_error)?
                .label(format!(
                    "{text}: {count} run{}",
                    if count == 1 { "" } else { "s" }
                ))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled())
                });
        }
        if let Some(b) = boundary {
            chart
                .draw_series(std::iter::once(Cross::new(
                    (b, 0.0),
                    7,
                    BLACK.stroke_width(2),
                )))
                .map_err(plot_error)?
                .label(format!("1-D boundary along θ0: {b:.3} rad"))
                .legend(|(x, y)| Cross::new((x + 7, y), 5, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 13))
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(plot_error)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use an_choi::sweep::Outcome;

    /// A decaying swing and a fall, one per law.
    fn runs() -> Vec<Trajectory> {
        let t: Vec<f64> = (0..=500).map(|k| k as f64 * 0.02).collect();
        let run = |law, theta: Vec<f64>, verdict, time| Trajectory {
            configuration: "test".to_string(),
            law,
            theta0: 1.0,
            theta_dot: vec![0.0; theta.len()],
            z: vec![0.0; theta.len()],
            z_dot: vec![0.0; theta.len()],
            u: vec![0.0; theta.len()],
            t: t[..theta.len()].to_vec(),
            theta,
            outcome: Outcome {
                verdict,
                time,
                message: None,
            },
        };
        vec![
            run(
                Law::Nonlinear,
                t.iter().map(|t| (-t).exp() * (5.0 * t).cos()).collect(),
                Verdict::Success,
                10.0,
            ),
            run(
                Law::Linear,
                t[..60].iter().map(|t| 1.0 + t * t).collect(),
                Verdict::Fell,
                1.18,
            ),
        ]
    }

    /// Decodes a PNG: (width, height, RGB bytes).
    fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
        let mut reader = decoder.read_info().expect("a PNG header");
        let mut rgb = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgb).expect("PNG image data");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        rgb.truncate(info.buffer_size());
        (info.width, info.height, rgb)
    }

    #[test]
    fn figures_are_drawn_as_svg_and_as_png_with_text() {
        let runs = runs();
        let refs: Vec<&Trajectory> = runs.iter().collect();
        let picture = theta_figure("θ(t) test", &refs, 10.0, 0.05).unwrap();
        assert!(picture.svg.starts_with("<svg"), "{}", &picture.svg[..40]);
        assert!(picture.svg.contains("pendulum angle θ [rad]"));
        let (width, height, rgb) = decode(&picture.png);
        assert_eq!((width, height), ThetaFigure::SIZE);
        // Both laws' colours are drawn, and text: dark grey pixels, which no curve has.
        let pixels: Vec<[u8; 3]> = rgb.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
        for law in [Law::Linear, Law::Nonlinear] {
            let c = law_colour(law);
            assert!(pixels.contains(&[c.0, c.1, c.2]), "{law} curve");
        }
        let dark = pixels.iter().filter(|p| p.iter().all(|&v| v < 80)).count();
        assert!(
            dark > 2000,
            "only {dark} dark pixels: no text or axes drawn"
        );
        // The same drawing again gives the same bytes.
        assert_eq!(
            theta_figure("θ(t) test", &refs, 10.0, 0.05).unwrap(),
            picture
        );
    }

    #[test]
    fn the_caption_is_rendered_into_the_png() {
        let runs = runs();
        let refs: Vec<&Trajectory> = runs.iter().collect();
        let with = decode(&theta_figure("A caption", &refs, 10.0, 0.05).unwrap().png).2;
        let without = decode(&theta_figure("", &refs, 10.0, 0.05).unwrap().png).2;
        assert_ne!(with, without, "the caption changed no pixel");
    }

    #[test]
    fn thinning_keeps_the_ends() {
        let t: Vec<f64> = (0..10 * CURVE_POINTS + 1)
            .map(|i| i as f64 * 1e-3)
            .collect();
        assert_eq!(stride(t.len()), 10);
        let p = thin(&t, &t);
        assert_eq!(p.len(), CURVE_POINTS + 1);
        assert_eq!(p[0], (0.0, 0.0));
        assert_eq!(p.last().unwrap().0, t[t.len() - 1]);
        let p = thin(&t[..12], &t[..12]);
        assert_eq!(p.len(), 12);
        let p = thin(&t[..CURVE_POINTS + 3], &t[..CURVE_POINTS + 3]);
        assert_eq!(p.len(), CURVE_POINTS / 2 + 2);
    }
}
