//! The plots of the control analysis on the plant as flown (`hoverlab design
//! --plots DIR` and the paper report): Bode magnitude and phase of each loop
//! broken at a PWM input with the margins marked, Nyquist, pole maps and the
//! linear closed loop's step responses.

use super::plot::{Line, Plot, render_svg};
use crate::common::write_atomic;
use anyhow::Result;
use hoverlab_design::analysis::{LoopSystem, Margins};
use hoverlab_sim::analysis::{ControllerAnalysis, PlantAnalysis};
use nalgebra::DMatrix;
use std::path::Path;

/// Frequency points of a Bode or Nyquist curve.
const CURVE_POINTS: usize = 1500;
const INPUTS: [&str; 4] = ["PWM1", "PWM2", "PWM3", "PWM4"];

fn empty_plot(title: String, x_label: &str, y_label: &str) -> Plot<'static> {
    Plot {
        title,
        x_label: x_label.into(),
        y_label: y_label.into(),
        lines: Vec::new(),
        points: Vec::new(),
    }
}

fn curve_omegas(l: &LoopSystem) -> Vec<f64> {
    let (lo, hi) = (-2.0f64, l.omega_max().min(1e4).log10());
    (0..CURVE_POINTS)
        .map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / (CURVE_POINTS - 1) as f64))
        .collect()
}

/// Unwrapped phase (deg) of a sequence of complex values.
fn unwrapped_phase_deg(v: &[nalgebra::Complex<f64>]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(v.len());
    for z in v {
        let mut p = z.arg().to_degrees();
        if let Some(prev) = out.last() {
            while p - prev > 180.0 {
                p -= 360.0;
            }
            while p - prev < -180.0 {
                p += 360.0;
            }
        }
        out.push(p);
    }
    out
}

/// Bode magnitude and phase of each input's loop; the crossovers marked.
fn bode(name: &str, c: &ControllerAnalysis) -> (Plot<'static>, Plot<'static>) {
    let l = &c.margin_loop;
    let mut mag = empty_plot(
        format!("{name}: Bode magnitude of L at each PWM input"),
        "log10 ω (rad/s)",
        "|L| (dB)",
    );
    let mut ph = empty_plot(
        format!("{name}: Bode phase of L at each PWM input"),
        "log10 ω (rad/s)",
        "∠L (deg)",
    );
    let mut gm_x = Vec::new();
    let mut gm_y = Vec::new();
    let mut pm_x = Vec::new();
    let mut pm_y = Vec::new();
    for (j, m) in c.margins.per_input.iter().enumerate() {
        let siso = l.siso(j);
        let ws = curve_omegas(&siso);
        let resp: Vec<_> = ws.iter().map(|&w| siso.response_siso(w)).collect();
        let x: Vec<f64> = ws.iter().map(|w| w.log10()).collect();
        mag.lines.push(Line {
            label: INPUTS[j].into(),
            x: x.clone().into(),
            y: resp.iter().map(|z| 20.0 * z.norm().log10()).collect(),
        });
        ph.lines.push(Line {
            label: INPUTS[j].into(),
            x: x.into(),
            y: unwrapped_phase_deg(&resp),
        });
        for p in &m.gain_crossovers {
            pm_x.push(p[0].log10());
            pm_y.push(0.0);
        }
        for p in &m.phase_crossovers {
            gm_x.push(p[0].log10());
            gm_y.push(-20.0 * p[1].log10());
        }
    }
    mag.points.push(Line {
        label: "gain crossover (phase margin)".into(),
        x: pm_x.into(),
        y: pm_y,
    });
    mag.points.push(Line {
        label: "phase crossover (gain margin)".into(),
        x: gm_x.into(),
        y: gm_y,
    });
    (mag, ph)
}

fn nyquist(name: &str, c: &ControllerAnalysis) -> Plot<'static> {
    let l = &c.margin_loop;
    let mut p = empty_plot(
        format!("{name}: Nyquist of L at each PWM input (clipped to |L| ≤ 4)"),
        "Re L",
        "Im L",
    );
    for (j, input) in INPUTS.iter().enumerate() {
        let siso = l.siso(j);
        // beyond |L| = 4 the curve is broken (NaN), not joined across
        let resp: Vec<_> = curve_omegas(&siso)
            .iter()
            .map(|&w| siso.response_siso(w))
            .map(|z| {
                if z.norm() <= 4.0 {
                    z
                } else {
                    nalgebra::Complex::new(f64::NAN, f64::NAN)
                }
            })
            .collect();
        p.lines.push(Line {
            label: (*input).into(),
            x: resp.iter().map(|z| z.re).collect::<Vec<_>>().into(),
            y: resp.iter().map(|z| z.im).collect(),
        });
    }
    let circle: Vec<f64> = (0..=180).map(|i| i as f64 * std::f64::consts::PI / 90.0).collect();
    p.lines.push(Line {
        label: "unit circle".into(),
        x: circle.iter().map(|t| t.cos()).collect::<Vec<_>>().into(),
        y: circle.iter().map(|t| t.sin()).collect(),
    });
    p.points.push(Line {
        label: "−1".into(),
        x: vec![-1.0].into(),
        y: vec![0.0],
    });
    p
}

fn pole_map(name: &str, c: &ControllerAnalysis) -> Plot<'static> {
    let mut p = empty_plot(
        format!("{name}: closed-loop poles on the plant as flown (sampled: s = ln z / Ts)"),
        "Re s (1/s)",
        "Im s (rad/s)",
    );
    if let Some(cl) = &c.continuous {
        p.points.push(Line {
            label: "continuous".into(),
            x: cl.eigenvalues.iter().map(|e| e[0]).collect::<Vec<_>>().into(),
            y: cl.eigenvalues.iter().map(|e| e[1]).collect(),
        });
    }
    for r in &c.sampled {
        let ts = 1.0 / r.rate_hz;
        let s: Vec<nalgebra::Complex<f64>> = r
            .closed_loop
            .eigenvalues
            .iter()
            .map(|e| nalgebra::Complex::new(e[0], e[1]))
            .filter(|z| z.norm() > 1e-9)
            .map(|z| z.ln() / ts)
            .filter(|s| s.re > -400.0)
            .collect();
        p.points.push(Line {
            label: format!("{} Hz (ρ = {:.4})", r.rate_hz, r.closed_loop.stability_measure),
            x: s.iter().map(|z| z.re).collect::<Vec<_>>().into(),
            y: s.iter().map(|z| z.im).collect(),
        });
    }
    p
}

/// The linear closed loop's response to a unit step of the reference of plant
/// state `r_index` (u_c = −K (x − r)): `z' = (A − B C) z + B C_x r`.
fn step(
    l: &LoopSystem,
    n_plant: usize,
    r_index: usize,
    outputs: &[(usize, &str, f64)],
    seconds: f64,
    title: &str,
) -> Result<Plot<'static>> {
    let a_cl = l.closed_loop_matrix(1.0);
    let nz = a_cl.nrows();
    let mut r = DMatrix::zeros(nz, 1);
    r[(r_index, 0)] = 1.0;
    let mut cx = l.c.clone();
    for j in n_plant..nz {
        cx.column_mut(j).fill(0.0);
    }
    let b_r = &l.b * cx * r.rows(0, nz);
    let dt = l.ts_s.unwrap_or(1e-3);
    let (phi, gamma) = match l.ts_s {
        None => hoverlab_design::zoh(&a_cl, &b_r, dt)?,
        Some(_) => (a_cl, b_r),
    };
    let n = (seconds / dt).round() as usize;
    // plot at most about CURVE_POINTS points per line
    let every = (n / CURVE_POINTS).max(1);
    let mut z = DMatrix::zeros(nz, 1);
    let mut t = Vec::new();
    let mut ys: Vec<Vec<f64>> = vec![Vec::new(); outputs.len()];
    for k in 0..n {
        if k % every == 0 {
            t.push(k as f64 * dt);
            for (y, (i, _, scale)) in ys.iter_mut().zip(outputs) {
                y.push(z[(*i, 0)] * scale);
            }
        }
        z = &phi * &z + &gamma;
    }
    let mut p = empty_plot(title.into(), "time (s)", "response");
    for (y, (_, label, _)) in ys.into_iter().zip(outputs) {
        p.lines.push(Line {
            label: (*label).into(),
            x: t.clone().into(),
            y,
        });
    }
    Ok(p)
}

/// One written plot.
pub struct Written {
    /// file name inside the directory
    pub file: String,
    /// the interactive version of the plot (HTML reports)
    pub chart: super::chart::Chart,
    /// caption
    pub caption: String,
}

/// Every analysis plot, written as SVG into `dir`, each file name starting with `prefix`.
pub fn write_all(dir: &Path, a: &PlantAnalysis, prefix: &str) -> Result<Vec<Written>> {
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    let mut put = |file: &str, p: Plot, caption: String| -> Result<()> {
        let file = format!("{prefix}{file}");
        let svg = render_svg(&p)?;
        write_atomic(&dir.join(&file), svg.as_bytes())?;
        let chart = super::chart::Chart::from_plot(&p);
        out.push(Written { file, chart, caption });
        Ok(())
    };
    let deg = 1f64.to_degrees();
    for (key, name, c) in [
        ("lqr12", "12-state LQR (continuous)", &a.lqr12),
        ("dlqr8", "8-state DLQR (sampled)", &a.dlqr8),
    ] {
        let (mag, ph) = bode(name, c);
        put(
            &format!("{key}_bode_magnitude.svg"),
            mag,
            format!(
                "{name}: |L| at each PWM input, crossovers marked ({}).",
                margin_words(&c.margins.all_inputs)
            ),
        )?;
        put(
            &format!("{key}_bode_phase.svg"),
            ph,
            format!("{name}: phase of L at each PWM input."),
        )?;
        put(
            &format!("{key}_nyquist.svg"),
            nyquist(name, c),
            format!("{name}: Nyquist of L at each PWM input against −1."),
        )?;
        put(
            &format!("{key}_poles.svg"),
            pole_map(name, c),
            format!("{name}: closed-loop poles on the plant as flown, continuous and sampled at each rate."),
        )?;
    }
    // steps: lqr12, 1 m in X (states of the 16-state plant: X = 6, θ = 10, Q = 4)
    put(
        "lqr12_step_x.svg",
        step(
            &a.lqr12.margin_loop,
            16,
            6,
            &[
                (6, "X (m)", 1.0),
                (10, "θ (deg)", deg),
                (4, "Q (deg/s / 10)", deg / 10.0),
            ],
            10.0,
            "12-state LQR on the plant as flown: 1 m step in X",
        )?,
        "12-state LQR, linear loop on the plant as flown: response to a 1 m step of X_ref.".into(),
    )?;
    // dlqr8: 1 m in Z (state 4 of the 12-state lagged plant), and 10° in ψ (state 7)
    put(
        "dlqr8_step_z.svg",
        step(
            &a.dlqr8.margin_loop,
            12,
            4,
            &[(4, "Z (m)", 1.0), (0, "W (m/s)", 1.0)],
            10.0,
            "8-state DLQR on the plant as flown: 1 m step in Z",
        )?,
        "8-state DLQR, sampled linear loop on the plant as flown: response to a 1 m step of Z_ref.".into(),
    )?;
    Ok(out)
}

/// "GM ×a / ×b, PM c°, DM d ms" of a margin set.
pub fn margin_words(m: &Margins) -> String {
    let f = |x: Option<f64>, k: f64, d: usize| x.map_or("none".into(), |v| format!("{:.d$}", v * k));
    format!(
        "all four inputs: GM ×{} / ×{}, PM {}°, delay margin {} ms, disk α {:.3}",
        f(m.gain_margin_upper, 1.0, 2),
        f(m.gain_margin_lower, 1.0, 2),
        f(m.phase_margin_deg, 1.0, 1),
        f(m.delay_margin_s, 1e3, 1),
        m.disk_margin
    )
}
