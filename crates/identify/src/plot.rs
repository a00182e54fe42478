//! SVG plots of data against fit, one per identification step, in the layout
//! of the paper's figures: Fig. 3 (range finder), Fig. 5 (static curves),
//! Fig. 6 (step response), and the noise PSD / Allan deviation of section II-C.
//!
//! Each function returns the SVG text (plotters' SVG backend, no system fonts).

use crate::error::{IdentifyError, Result};
use crate::motor_static::{MotorStaticData, MotorStaticFit};
use crate::motor_step::{MotorStepData, MotorStepFit};
use crate::noise::NoiseReport;
use crate::range_finder::{RangeFinderData, RangeFinderFit};
use plotters::prelude::*;

/// The legend of `chart`'s labelled series at `position`, on a translucent white box with a black border.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

/// Colours of M1..M4 and of the axes x, y, z.
const PALETTE: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];
const FONT: &str = "sans-serif";

/// Four significant digits, exponent form when very small or large (axis labels, legends).
fn sig(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() {
        return format!("{x}");
    }
    if (1e-3..1e5).contains(&a) {
        let d = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.2e}")
    }
}

fn err<E: std::fmt::Display>(e: E) -> IdentifyError {
    IdentifyError::Plot(e.to_string())
}

/// `(lo, hi)` of the values, widened by `pad` of the span (or ±1 when constant).
fn span(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let d = if hi > lo {
        (hi - lo) * pad
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - d, hi + d)
}

/// `(lo, hi)` of the positive values, widened by a factor, for a log axis.
fn log_span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    // at least a factor 20, so that a decade mark (a labelled tick) falls inside
    let (lo, hi) = (lo / 1.3, hi * 1.3);
    let widen = (20.0 / (hi / lo)).max(1.0).sqrt();
    (lo / widen, hi * widen)
}

/// Paper Fig. 3: measured distance against ADC count with the fitted curve, and the residuals.
pub fn range_finder_svg(data: &RangeFinderData, fit: &RangeFinderFit) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, bottom) = root.split_vertically(480);
        let (x0, x1) = span(data.adc.iter().copied(), 0.05);
        let (y0, y1) = span(data.distance_cm.iter().copied(), 0.08);
        let mut chart = ChartBuilder::on(&top)
            .caption(
                format!(
                    "Range finder (paper Fig. 3): z = {:.0} / (adc + {:.1}) + ({:.2}) cm",
                    fit.a, fit.b, fit.c
                ),
                (FONT, 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("ADC count")
            .y_desc("distance (cm)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(
                data.adc
                    .iter()
                    .zip(&data.distance_cm)
                    .map(|(x, z)| Circle::new((*x, *z), 3, PALETTE[0].filled())),
            )
            .map_err(err)?
            .label("measured")
            .legend(|(x, y)| Circle::new((x, y), 3, PALETTE[0].filled()));
        let curve: Vec<(f64, f64)> = (0..=200)
            .map(|k| x0 + (x1 - x0) * k as f64 / 200.0)
            .filter(|x| x + fit.b > 0.0)
            .map(|x| (x, fit.distance_cm(x)))
            .filter(|(_, z)| *z >= y0 && *z <= y1)
            .collect();
        chart
            .draw_series(LineSeries::new(curve, PALETTE[1].stroke_width(2)))
            .map_err(err)?
            .label(format!("fit, rms {:.3} cm", fit.rms_residual_cm))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[1].stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        let (r0, r1) = span(fit.residuals_cm.iter().copied().chain([0.0]), 0.1);
        let mut res = ChartBuilder::on(&bottom)
            .caption("residual, fit minus measured", (FONT, 14))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, r0..r1)
            .map_err(err)?;
        res.configure_mesh()
            .x_desc("ADC count")
            .y_desc("residual (cm)")
            .draw()
            .map_err(err)?;
        res.draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.mix(0.5)))
            .map_err(err)?;
        res.draw_series(
            data.adc
                .iter()
                .zip(&fit.residuals_cm)
                .map(|(x, r)| Circle::new((*x, *r), 3, PALETTE[1].filled())),
        )
        .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Paper Fig. 5: tachometer points and fitted static curves of each motor, the
/// hover operating points (Table II) marked.
pub fn motor_static_svg(data: &MotorStaticData, fit: &MotorStaticFit) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (x0, x1) = span(data.pwm_us.iter().copied(), 0.03);
        let (_, y1) = span(data.omega_rad_s.iter().copied().chain([fit.omega0_rad_s]), 0.08);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Motor static curves (paper Fig. 5, Tables I-II), omega0 = {:.1} rad/s",
                    fit.omega0_rad_s
                ),
                (FONT, 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, 0.0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("PWM (us)")
            .y_desc("omega (rad/s)")
            .draw()
            .map_err(err)?;
        for m in &fit.motors {
            let c = PALETTE[(m.motor as usize - 1) % 4];
            let pts: Vec<(f64, f64)> = (0..data.motor.len())
                .filter(|&i| data.motor[i] == m.motor)
                .map(|i| (data.pwm_us[i], data.omega_rad_s[i]))
                .collect();
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 2, c.mix(0.6).filled())))
                .map_err(err)?;
            let hi = pts.iter().map(|p| p.0).fold(m.dead_zone_us, f64::max);
            let curve: Vec<(f64, f64)> = (0..=200)
                .map(|k| m.dead_zone_us + (hi - m.dead_zone_us) * k as f64 / 200.0)
                .map(|p| (p, m.omega_ss(p)))
                .collect();
            chart
                .draw_series(LineSeries::new(curve, c.stroke_width(2)))
                .map_err(err)?
                .label(format!(
                    "M{}: PWM_d {:.0} us, PWM_0 {:.1} us, k {:.3} (rad/s)/us",
                    m.motor, m.dead_zone_us, m.pwm0_us, m.gain_rad_s_per_us
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart
                .draw_series([Cross::new((m.pwm0_us, fit.omega0_rad_s), 6, BLACK.stroke_width(2))])
                .map_err(err)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Paper Fig. 6: the recorded step response with the fitted first-order curve, and the PWM.
pub fn motor_step_svg(data: &MotorStepData, fit: &MotorStepFit) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 650)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, bottom) = root.split_vertically(470);
        let (t0, t1) = span(data.t_s.iter().copied(), 0.0);
        let (y0, y1) = span(data.omega_rad_s.iter().copied(), 0.08);
        let mut chart = ChartBuilder::on(&top)
            .caption(
                format!(
                    "Motor step response (paper Fig. 6): tau = {:.4} +/- {:.4} s",
                    fit.tau_s, fit.tau_std_s
                ),
                (FONT, 18),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("omega (rad/s)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(
                data.t_s
                    .iter()
                    .zip(&data.omega_rad_s)
                    .map(|(t, w)| Circle::new((*t, *w), 2, PALETTE[0].filled())),
            )
            .map_err(err)?
            .label("tachometer")
            .legend(|(x, y)| Circle::new((x, y), 3, PALETTE[0].filled()));
        let [a, b] = fit.window_rows;
        let (wa, wb) = (data.t_s[a], data.t_s[b]);
        let curve: Vec<(f64, f64)> = (0..=400)
            .map(|k| wa + (wb - wa) * k as f64 / 400.0)
            .map(|t| (t, fit.omega_at(t)))
            .collect();
        chart
            .draw_series(LineSeries::new(curve, PALETTE[1].stroke_width(2)))
            .map_err(err)?
            .label(format!("first order, rms {:.2} rad/s", fit.rms_residual_rad_s))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PALETTE[1].stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        let (p0, p1) = span(data.pwm_us.iter().copied(), 0.1);
        let mut pwm = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(t0..t1, p0..p1)
            .map_err(err)?;
        pwm.configure_mesh()
            .x_desc("t (s)")
            .y_desc("PWM (us)")
            .draw()
            .map_err(err)?;
        pwm.draw_series(LineSeries::new(
            data.t_s.iter().copied().zip(data.pwm_us.iter().copied()),
            BLACK,
        ))
        .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Section II-C noise: per sensor (gyro, accelerometer, heading) a row with the
/// Welch PSD (two-sided, the reported level dashed) and the Allan deviation, log-log.
pub fn noise_svg(report: &NoiseReport, title: &str) -> Result<String> {
    let groups: Vec<(&str, &str)> = [
        ("gyr", "gyro"),
        ("acc", "accelerometer"),
        ("mag", "magnetometer"),
        ("heading", "heading"),
    ]
    .into_iter()
    .filter(|(p, _)| report.curves.iter().any(|c| c.name.starts_with(p)))
    .collect();
    let mut svg = String::new();
    {
        let rows = groups.len().max(1);
        let root = SVGBackend::with_string(&mut svg, (1000, 40 + 330 * rows as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (head, body) = root.split_vertically(40);
        head.draw_text(title, &(FONT, 20).into_text_style(&head), (10, 10))
            .map_err(err)?;
        let cells = body.split_evenly((rows, 2));
        for (r, (prefix, label)) in groups.iter().enumerate() {
            let curves: Vec<_> = report.curves.iter().filter(|c| c.name.starts_with(prefix)).collect();
            let unit = report.units.get(&curves[0].name).map_or("", |u| u.psd);
            // PSD, two-sided (the N of docs/conventions.md), DC and Nyquist bins left out
            let inner = |v: &[f64]| v[1..v.len().saturating_sub(1).max(1)].to_vec();
            let (f0, f1) = log_span(curves.iter().flat_map(|c| inner(&c.psd.freq_hz)));
            let (p0, p1) = log_span(curves.iter().flat_map(|c| inner(&c.psd.one_sided)).map(|p| p / 2.0));
            let mut chart = ChartBuilder::on(&cells[2 * r])
                .caption(format!("{label} PSD ({unit})"), (FONT, 15))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d((f0..f1).log_scale(), (p0..p1).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("f (Hz)")
                .x_label_formatter(&|x| sig(*x))
                .y_label_formatter(&|y| sig(*y))
                .draw()
                .map_err(err)?;
            for (k, c) in curves.iter().enumerate() {
                let col = PALETTE[k % 4];
                let level = report.psd.get(&c.name).copied().unwrap_or(f64::NAN);
                let pts: Vec<(f64, f64)> = inner(&c.psd.freq_hz)
                    .into_iter()
                    .zip(inner(&c.psd.one_sided))
                    .map(|(f, p)| (f, (p / 2.0).max(p0)))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, col))
                    .map_err(err)?
                    .label(format!("{} N = {}", c.name, sig(level)))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
                if level.is_finite() && level > 0.0 {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(f0, level), (f1, level)],
                            6,
                            4,
                            col.stroke_width(2),
                        ))
                        .map_err(err)?;
                }
            }
            legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
            // Allan deviation
            let aunit = report.units.get(&curves[0].name).map_or("", |u| u.bias_instability);
            let (t0, t1) = log_span(curves.iter().flat_map(|c| c.allan.tau_s.iter().copied()));
            let (a0, a1) = log_span(curves.iter().flat_map(|c| c.allan.adev.iter().copied()));
            let mut chart = ChartBuilder::on(&cells[2 * r + 1])
                .caption(format!("{label} Allan deviation ({aunit})"), (FONT, 15))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d((t0..t1).log_scale(), (a0..a1).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("tau (s)")
                .x_label_formatter(&|x| sig(*x))
                .y_label_formatter(&|y| sig(*y))
                .draw()
                .map_err(err)?;
            for (k, c) in curves.iter().enumerate() {
                let col = PALETTE[k % 4];
                let pts: Vec<(f64, f64)> = c
                    .allan
                    .tau_s
                    .iter()
                    .copied()
                    .zip(c.allan.adev.iter().copied())
                    .filter(|p| p.1 > 0.0)
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                    .map_err(err)?
                    .label(c.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
                if let Some(nw) = report.allan.get(&c.name).and_then(|a| a.white_noise) {
                    // the -1/2 line through N_w at τ = 1 s
                    let line = [(t0, nw / t0.sqrt()), (t1, nw / t1.sqrt())].map(|(t, s)| (t, s.clamp(a0, a1)));
                    chart
                        .draw_series(DashedLineSeries::new(line, 6, 4, col.mix(0.6).into()))
                        .map_err(err)?;
                }
            }
            legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}
