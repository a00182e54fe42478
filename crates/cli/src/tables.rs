//! The readable tables `estimate` and `evaluate` print.

use hoverlab_replay::evaluate::RecordingReport;
use hoverlab_replay::metrics;
use std::fmt::Write as _;

fn fmt_opt(x: Option<f64>, width: usize, prec: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:>width$.prec$}"),
        _ => format!("{:>width$}", "—"),
    }
}

/// The readable table of one recording.
pub fn table(report: &RecordingReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({}, {} samples, {:.1} s)\n  reference: {}\n  scored over: {}; {} samples have no reference",
        report.input,
        report.format,
        report.samples,
        report.duration_s,
        report.reference,
        report.scored_over,
        report.reference_nan_samples
    );
    for n in &report.notes {
        let _ = writeln!(s, "  note: {n}");
    }
    if let Some(t) = report.reference_timing {
        let _ = writeln!(s, "  {}", t.describe());
    }
    let _ = writeln!(
        s,
        "  {:<27} {:>7} {:>7} {:>7} | {:>13} {:>13} {:>13} | {:>9} {:>7}",
        "RMSE (deg)", "total", "incl.", "head.", "roll mean/sd", "pitch mean/sd", "yaw mean/sd", "ns/sample", "skipped"
    );
    for f in &report.filters {
        let r = f.rmse_deg;
        let e = f.euler_error_deg;
        let ms = |m: Option<metrics::MeanStd>| match m {
            Some(m) => format!("{:>6.2}/{:<6.2}", m.mean, m.std),
            None => format!("{:>13}", "—"),
        };
        let _ = writeln!(
            s,
            "  {:<27} {} {} {} | {} {} {} | {:>9.0} {:>7}",
            f.name,
            fmt_opt(r.map(|r| r.total), 7, 2),
            fmt_opt(r.map(|r| r.inclination), 7, 2),
            fmt_opt(r.map(|r| r.heading), 7, 2),
            ms(e.map(|e| e.roll)),
            ms(e.map(|e| e.pitch)),
            ms(e.map(|e| e.yaw)),
            f.ns_per_sample,
            f.skipped_samples
        );
    }
    let _ = writeln!(
        s,
        "  {:<27} {:>7} {:>7} {:>7} {:>6} {:>22} | {:>7} {:>6} {:>6} {:>6}",
        "diagnostics", "acc rej", "mag rej", "rest s", "re-ad", "final bias (°/s) x y z", "NEES", "≤1σ", "≤2σ", "≤3σ"
    );
    for f in &report.filters {
        let d = &f.diagnostics;
        let bias = match d.final_gyro_bias_dps {
            Some(b) => format!("{:>7.3}{:>8.3}{:>7.3}", b[0], b[1], b[2]),
            None => format!("{:>22}", "—"),
        };
        let c = match &f.consistency {
            Some(c) => format!(
                "{:>7.2} {:>6.3} {:>6.3} {:>6.3}",
                c.mean_nees, c.within_1sigma, c.within_2sigma, c.within_3sigma
            ),
            None => format!("{:>7} {:>6} {:>6} {:>6}", "—", "—", "—", "—"),
        };
        let _ = writeln!(
            s,
            "  {:<27} {:>6.1}% {:>6.1}% {:>7.1} {:>6} {} | {}",
            f.name,
            100.0 * d.acc_rejected_fraction,
            100.0 * d.mag_rejected_fraction,
            d.at_rest_s,
            d.mag_readoptions,
            bias,
            c
        );
    }
    for f in &report.filters {
        let clipped = f.diagnostics.gyr_clipped_fraction;
        if clipped > 0.0 {
            let _ = writeln!(
                s,
                "  {}: gyro at the end of its range (clipped) in the fusion interval of {:.1} % of the samples; the attitude's variance holds the rate it did not read",
                f.name,
                100.0 * clipped
            );
        }
        if let Some(d) = f.mag_delay {
            let _ = writeln!(
                s,
                "  {}: magnetometer {:.1} ± {:.1} ms behind the gyro (estimated, compensated)",
                f.name, d.ms, d.std_ms
            );
        }
        if let Some(h) = f.hard_iron {
            let [x, y, z] = h.offset;
            let _ = writeln!(
                s,
                "  {}: hard-iron offset ({x:.2}, {y:.2}, {z:.2}) in the magnetometer's unit, {} at the end; taken off the reading for {:.1} s; residual std {:.2}",
                f.name,
                if h.corrected_at_end {
                    "corrected"
                } else {
                    "not corrected"
                },
                h.corrected_s,
                h.residual_std
            );
        }
    }
    s
}
