//! The replay reports: `estimate --report DIR` (one page, `DIR/report.html`) and `evaluate
//! --report DIR` (`DIR/index.html` with a per-trial bar chart of every filter's RMSE and
//! sortable tables, linking to one page per recording in `DIR/recordings/`). A recording's page
//! shows the attitude of every filter against the reference, the error over time (BROAD's
//! total / inclination / heading, [`hoverlab_replay::metrics::attitude_error`]), the sensor
//! inputs and the flags each filter reports per sample (accelerometer or magnetometer not fused,
//! at rest). For a BROAD trial VQF's published-here figure stands beside ours
//! ([`VqfReference`], `crates/cli/assets/broad/`).

use super::chart::Chart;
use super::doc::{Block, Doc, Figure};
use super::format::sig;
use super::header;
use super::plot::{Line, Plot};
use crate::common::write_atomic;
use anyhow::{Context, Result};
use hoverlab_replay::evaluate::{EvaluateReport, Evaluation, FilterRun, RecordingReport};
use hoverlab_replay::io::Recording;
use hoverlab_replay::metrics;
use std::collections::BTreeMap;
use std::path::Path;

/// VQF 2.1.2's scores on the BROAD trials of the development set (see the README beside it).
const VQF_JSON: &str = include_str!("../../assets/broad/vqf_reference.json");

/// One VQF score (deg).
#[derive(Clone, Copy, Debug, serde::Deserialize)]
pub struct VqfScore {
    /// total RMSE (deg)
    pub total: f64,
    /// inclination RMSE (deg)
    pub inclination: f64,
    /// heading RMSE (deg)
    pub heading: f64,
}

#[derive(serde::Deserialize)]
struct VqfTrial {
    vqf_online: VqfScore,
}

#[derive(serde::Deserialize)]
struct VqfFile {
    source: String,
    trials: BTreeMap<String, VqfTrial>,
}

/// VQF online's BROAD scores, by trial name (`07_undisturbed_fast_rotation_B`).
pub struct VqfReference {
    /// how the figures were made
    pub source: String,
    trials: BTreeMap<String, VqfScore>,
}

impl VqfReference {
    /// The table shipped with hoverlab.
    pub fn shipped() -> Result<VqfReference> {
        let f: VqfFile = serde_json::from_str(VQF_JSON).context("crates/cli/assets/broad/vqf_reference.json")?;
        Ok(VqfReference {
            source: f.source,
            trials: f.trials.into_iter().map(|(k, v)| (k, v.vqf_online)).collect(),
        })
    }

    /// VQF's score on the BROAD trial this recording is, if it is one of the table's (by file
    /// name: `NAME_std.csv`, `NAME.hdf5` or `NAME.h5`).
    pub fn for_recording(&self, input: &str) -> Option<(&str, VqfScore)> {
        let stem = Path::new(input).file_stem()?.to_str()?;
        let name = stem.strip_suffix("_std").unwrap_or(stem);
        self.trials.get_key_value(name).map(|(k, v)| (k.as_str(), *v))
    }
}

/// A file name for a recording's page: the input's stem made safe as one file name
/// ([`crate::common::safe_file_stem`]).
pub fn page_name(input: &str) -> String {
    let stem = Path::new(input)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("recording");
    format!("{}.html", crate::common::safe_file_stem(stem))
}

/// Distinct page names for recordings in input order (a repeated stem gets `-2`, `-3`, …).
pub fn page_names(inputs: &[String]) -> Vec<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    inputs
        .iter()
        .map(|i| {
            let name = page_name(i);
            let n = seen.entry(name.clone()).or_insert(0);
            *n += 1;
            if *n == 1 {
                name
            } else {
                format!("{}-{n}.html", name.trim_end_matches(".html"))
            }
        })
        .collect()
}

/// A filter whose total RMSE on a recording (or mean over recordings) passes this (deg) is
/// hidden at first in the figures, so the others' scale stays readable; its legend entry shows it.
pub const HIDDEN_ABOVE_DEG: f64 = 10.0;

fn figure(doc: &mut Doc, p: &Plot, caption: &str, hidden: &[String]) {
    doc.push(Block::Figure(Figure {
        file: None,
        chart: Chart::from_plot(p).hide_where(|l| hidden.iter().any(|h| h == l)),
        caption: caption.to_string(),
    }));
}

fn plot<'a>(title: &str, y_label: &str, lines: Vec<Line<'a>>) -> Plot<'a> {
    super::time_plot(title, y_label, lines)
}

fn rmse_cells(r: Option<(f64, f64, f64)>) -> [String; 3] {
    match r {
        Some((t, i, h)) => [t, i, h].map(|v| format!("{v:.2}")),
        None => ["no data".into(), "—".into(), "—".into()],
    }
}

/// The table of a recording's filters: RMSE, what the filter did, its consistency.
fn filters_table(report: &RecordingReport, vqf: Option<(&str, VqfScore)>) -> Block {
    let mut rows: Vec<Vec<String>> = report
        .filters
        .iter()
        .map(|f| {
            let [t, i, h] = rmse_cells(f.rmse_deg.as_ref().map(|r| (r.total, r.inclination, r.heading)));
            let d = &f.diagnostics;
            vec![
                format!("`{}`", f.name),
                t,
                i,
                h,
                format!("{:.1}", 100.0 * d.acc_rejected_fraction),
                format!("{:.1}", 100.0 * d.mag_rejected_fraction),
                format!("{:.1}", d.at_rest_s),
                f.consistency.as_ref().map_or("—".into(), |c| sig(c.mean_nees, 3)),
                format!("{:.0}", f.ns_per_sample),
            ]
        })
        .collect();
    if let Some((_, v)) = vqf {
        let [t, i, h] = rmse_cells(Some((v.total, v.inclination, v.heading)));
        rows.push(vec![
            "VQF 2.1.2 online (reference)".into(),
            t,
            i,
            h,
            "—".into(),
            "—".into(),
            "—".into(),
            "—".into(),
            "—".into(),
        ]);
    }
    Block::Table(
        header(&[
            "filter",
            "total RMSE (deg)",
            "inclination (deg)",
            "heading (deg)",
            "acc not fused (%)",
            "mag not fused (%)",
            "at rest (s)",
            "mean NEES (3 = consistent)",
            "ns / sample",
        ]),
        rows,
    )
}

fn euler_deg(run: &FilterRun, axis: usize) -> Vec<f64> {
    run.estimates
        .iter()
        .map(|q| {
            let (r, p, y) = q.euler_angles();
            [r, p, y][axis].to_degrees()
        })
        .collect()
}

fn reference_deg(rec: &Recording, axis: usize) -> Vec<f64> {
    rec.reference
        .iter()
        .map(|q| {
            q.map_or(f64::NAN, |q| {
                let (r, p, y) = q.euler_angles();
                [r, p, y][axis].to_degrees()
            })
        })
        .collect()
}

/// BROAD's error of one filter over time (deg): 0 total, 1 inclination, 2 heading; NaN without
/// a reference.
fn error_deg(rec: &Recording, run: &FilterRun, kind: usize) -> Vec<f64> {
    run.estimates
        .iter()
        .zip(&rec.reference)
        .map(|(q, r)| {
            r.map_or(f64::NAN, |r| {
                let e = metrics::attitude_error(q, &r);
                [e.total, e.inclination, e.heading][kind].to_degrees()
            })
        })
        .collect()
}

/// The page of one recording (`back`: a link to the index page, for `evaluate`).
pub fn recording_doc(rec: &Recording, ev: &Evaluation, vqf: &VqfReference, back: Option<&str>) -> Doc {
    let report = &ev.report;
    let t = || -> std::borrow::Cow<'_, [f64]> { rec.t_s.as_slice().into() };
    let broad = vqf.for_recording(&report.input);
    let hidden: Vec<String> = report
        .filters
        .iter()
        .filter(|f| f.rmse_deg.as_ref().is_some_and(|r| r.total > HIDDEN_ABOVE_DEG))
        .map(|f| f.name.clone())
        .collect();
    let mut doc = Doc::default();
    doc.push(Block::Heading(1, format!("hoverlab replay — {}", report.input)));
    if let Some(back) = back {
        doc.push(Block::Paragraph(format!("[← all recordings]({back})")));
    }
    doc.push(Block::Paragraph(format!(
        "{} recording, {} samples over {} s; reference: {} ({} samples without one); scored over {}. Errors are BROAD's metric (total, inclination, heading of `q_est ⊗ q_ref⁻¹`), the RMSE over the scored samples.{}",
        report.format,
        report.samples,
        sig(report.duration_s, 4),
        report.reference,
        report.reference_nan_samples,
        report.scored_over,
        broad.map_or(String::new(), |(name, _)| format!(
            " BROAD trial `{name}`: VQF online's score ({}) is in the last row.",
            vqf.source
        ))
    )));
    let mut notes = report.notes.clone();
    notes.extend(report.reference_timing.map(|t| t.describe()));
    if !notes.is_empty() {
        doc.push(Block::List(notes));
    }
    doc.push(filters_table(report, broad));
    doc.push(Block::Paragraph(
        format!(
            "Every figure: drag to zoom the time axis, the mouse wheel to zoom, shift-drag to pan, double-click to reset; click a filter in the legend to hide or show it; the values at the cursor are in the legend. Filters whose total RMSE passes {HIDDEN_ABOVE_DEG}° start hidden{}. Long series are decimated for display (per bucket the minimum and maximum of every line); `estimate --out DIR` writes every sample.",
            if hidden.is_empty() {
                String::new()
            } else {
                format!(" (here {})", hidden.iter().map(|h| format!("`{h}`")).collect::<Vec<_>>().join(", "))
            }
        ),
    ));
    doc.push(Block::Heading(2, "Error over time".into()));
    for (k, what) in ["total", "inclination", "heading"].iter().enumerate() {
        let lines = ev
            .runs
            .iter()
            .map(|r| Line {
                label: r.kind.name().to_string(),
                x: t(),
                y: error_deg(rec, r, k),
            })
            .collect();
        figure(
            &mut doc,
            &plot(&format!("{what} error"), "error (deg)", lines),
            &format!("The {what} error of every filter against the reference (deg)."),
            &hidden,
        );
    }
    doc.push(Block::Heading(2, "Attitude: estimates and reference".into()));
    for (axis, name) in ["roll φ", "pitch θ", "yaw ψ"].iter().enumerate() {
        let mut lines = vec![Line {
            label: "reference".into(),
            x: t(),
            y: reference_deg(rec, axis),
        }];
        lines.extend(ev.runs.iter().map(|r| Line {
            label: r.kind.name().to_string(),
            x: t(),
            y: euler_deg(r, axis),
        }));
        figure(
            &mut doc,
            &plot(name, &format!("{name} (deg)"), lines),
            &format!("{name} (ZYX Euler, body FRD to NED) of every filter and of the reference (deg)."),
            &hidden,
        );
    }
    doc.push(Block::Heading(2, "Sensor inputs".into()));
    let axes = |label: &str, v: Vec<Option<[f64; 3]>>| -> Vec<Line<'static>> {
        ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(k, a)| Line {
                label: format!("{label} {a}"),
                x: rec.t_s.clone().into(),
                y: v.iter().map(|s| s.map_or(f64::NAN, |s| s[k])).collect(),
            })
            .collect()
    };
    let gyr = rec
        .gyr()
        .iter()
        .map(|g| Some([g.x, g.y, g.z].map(f64::to_degrees)))
        .collect();
    figure(
        &mut doc,
        &plot("gyroscope", "rate (deg/s)", axes("gyr", gyr)),
        "The gyroscope, body FRD (deg/s).",
        &[],
    );
    let acc = rec.acc().iter().map(|a| Some([a.x, a.y, a.z])).collect();
    figure(
        &mut doc,
        &plot("accelerometer", "specific force (m/s²)", axes("acc", acc)),
        "The accelerometer's specific force, body FRD (m/s²; level at rest (0, 0, −g)).",
        &[],
    );
    if rec.has_mag {
        let mag = rec.mag().iter().map(|m| m.map(|m| [m.x, m.y, m.z])).collect();
        figure(
            &mut doc,
            &plot("magnetometer", "field (the file's unit)", axes("mag", mag)),
            "The magnetometer, body FRD, in the recording's unit (BROAD: µT).",
            &[],
        );
    }
    flags_section(&mut doc, rec, ev);
    doc
}

/// One of a sample's flags.
type FlagOf = fn(&hoverlab_flight::EstimateFlags) -> bool;

/// The per-sample flags of every filter that reports any: accelerometer / magnetometer not
/// fused, at rest (drawn 0/1, offset by 1.5 per flag so they do not overlap).
fn flags_section(doc: &mut Doc, rec: &Recording, ev: &Evaluation) {
    doc.push(Block::Heading(2, "What each filter did".into()));
    let mut any = false;
    for r in &ev.runs {
        let f = &r.trace.flags;
        let kinds: [(&str, FlagOf); 3] = [
            ("accelerometer not fused", |x| x.acc_rejected),
            ("magnetometer not fused", |x| x.mag_rejected),
            ("at rest", |x| x.at_rest),
        ];
        if !f.iter().any(|x| kinds.iter().any(|(_, g)| g(x))) {
            continue;
        }
        any = true;
        let lines = kinds
            .iter()
            .enumerate()
            .map(|(k, (label, g))| Line {
                label: format!("{label} (0/1 + {})", 1.5 * k as f64),
                x: rec.t_s.as_slice().into(),
                y: f.iter().map(|x| 1.5 * k as f64 + f64::from(u8::from(g(x)))).collect(),
            })
            .collect();
        let name = r.kind.name();
        figure(
            doc,
            &plot(&format!("{name}: flags"), "flag (0/1, offset 1.5 per flag)", lines),
            &format!(
                "`{name}`: samples whose accelerometer or magnetometer the filter did not fuse (invalid, absent or gated out) and where its rest detector said still; each flag is 0 or 1, shifted by 1.5 per row."
            ),
            &[],
        );
    }
    if !any {
        doc.push(Block::Paragraph("No filter set a flag on this recording.".into()));
    }
}

/// `estimate --report DIR`: `DIR/report.html`.
pub fn write_estimate_report(dir: &Path, rec: &Recording, ev: &Evaluation) -> Result<()> {
    let vqf = VqfReference::shipped()?;
    let doc = recording_doc(rec, ev, &vqf, None);
    write_atomic(
        &dir.join("report.html"),
        doc.to_html(&format!("hoverlab estimate — {}", ev.report.input))
            .as_bytes(),
    )
}

/// `evaluate --report DIR`, one recording: `DIR/recordings/PAGE`.
pub fn write_recording_page(dir: &Path, page: &str, rec: &Recording, ev: &Evaluation) -> Result<()> {
    let vqf = VqfReference::shipped()?;
    let doc = recording_doc(rec, ev, &vqf, Some("../index.html"));
    write_atomic(
        &dir.join("recordings").join(page),
        doc.to_html(&format!("hoverlab evaluate — {}", ev.report.input))
            .as_bytes(),
    )
}

/// `evaluate --report DIR`, the index: per-trial bar charts of every filter's RMSE (VQF's
/// beside for BROAD trials), the mean over recordings and a per-recording table, sortable, each
/// recording linked to its page.
pub fn write_evaluate_index(dir: &Path, out: &EvaluateReport, pages: &[String]) -> Result<()> {
    let vqf = VqfReference::shipped()?;
    let mut doc = Doc::default();
    let recs = &out.recordings;
    let filters: Vec<&String> = out.mean.keys().collect();
    let broad: Vec<Option<VqfScore>> = recs.iter().map(|r| vqf.for_recording(&r.input).map(|x| x.1)).collect();
    let n_broad = broad.iter().flatten().count();
    doc.push(Block::Heading(1, "hoverlab evaluate".into()));
    doc.push(Block::Paragraph(format!(
        "{} recording(s), {} filter(s); BROAD's metric over each recording's scored samples (deg). {}Click a column's header to sort; a recording's name opens its page (attitude, errors over time, sensor inputs, flags).",
        recs.len(),
        filters.len(),
        if n_broad > 0 {
            format!(
                "{n_broad} of them are BROAD trials with a VQF figure ({}), shown beside ours. ",
                vqf.source
            )
        } else {
            String::new()
        }
    )));
    let categories: Vec<String> = recs
        .iter()
        .map(|r| {
            Path::new(&r.input)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or(&r.input)
                .trim_end_matches("_std")
                .replace("_undisturbed_", " ")
                .replace("_disturbed_", " ")
                .replace('_', " ")
        })
        .collect();
    for (k, what) in ["total", "inclination", "heading"].iter().enumerate() {
        let pick = |r: &hoverlab_replay::metrics::Rmse| [r.total, r.inclination, r.heading][k];
        let mut series: Vec<(String, Vec<Option<f64>>)> = filters
            .iter()
            .map(|name| {
                let values = recs
                    .iter()
                    .map(|r| {
                        r.filters
                            .iter()
                            .find(|f| &f.name == *name)
                            .and_then(|f| f.rmse_deg.as_ref())
                            .map(pick)
                    })
                    .collect();
                (name.to_string(), values)
            })
            .collect();
        if n_broad > 0 {
            series.push((
                "VQF online (reference)".into(),
                broad
                    .iter()
                    .map(|v| v.map(|v| [v.total, v.inclination, v.heading][k]))
                    .collect(),
            ));
        }
        let hidden = |label: &str| out.mean.get(label).is_some_and(|m| m.total > HIDDEN_ABOVE_DEG);
        doc.push(Block::Figure(Figure {
            file: None,
            chart: Chart::bars(
                &format!("{what} RMSE per recording"),
                &format!("{what} RMSE (deg)"),
                categories.clone(),
                series,
            )
            .hide_where(hidden),
            caption: format!(
                "The {what} RMSE of every filter on every recording (deg){}; click a filter in the legend to hide or show it (those whose mean total RMSE passes {HIDDEN_ABOVE_DEG}° start hidden).",
                if n_broad > 0 { ", VQF online's beside on BROAD trials" } else { "" }
            ),
        }));
    }
    doc.push(Block::Heading(2, "Mean over recordings".into()));
    let mut rows: Vec<Vec<String>> = out
        .mean
        .iter()
        .map(|(name, m)| {
            vec![
                format!("`{name}`"),
                format!("{:.2}", m.total),
                format!("{:.2}", m.inclination),
                format!("{:.2}", m.heading),
                m.recordings.to_string(),
            ]
        })
        .collect();
    if n_broad > 0 {
        let v: Vec<VqfScore> = broad.iter().flatten().copied().collect();
        let mean = |f: fn(&VqfScore) -> f64| v.iter().map(f).sum::<f64>() / v.len() as f64;
        rows.push(vec![
            "VQF 2.1.2 online (reference, BROAD trials)".into(),
            format!("{:.2}", mean(|s| s.total)),
            format!("{:.2}", mean(|s| s.inclination)),
            format!("{:.2}", mean(|s| s.heading)),
            v.len().to_string(),
        ]);
    }
    doc.push(Block::Table(
        header(&[
            "filter",
            "total (deg)",
            "inclination (deg)",
            "heading (deg)",
            "recordings",
        ]),
        rows,
    ));
    doc.push(Block::Heading(2, "Total RMSE per recording".into()));
    let mut head = vec!["recording".to_string()];
    head.extend(filters.iter().map(|f| format!("`{f}`")));
    if n_broad > 0 {
        head.push("VQF online".into());
    }
    let rows = recs
        .iter()
        .zip(pages)
        .zip(&broad)
        .map(|((r, page), v)| {
            let mut row = vec![format!("[{}](recordings/{page})", r.input)];
            row.extend(filters.iter().map(|name| {
                r.filters.iter().find(|f| &f.name == *name).map_or("—".into(), |f| {
                    f.rmse_deg
                        .as_ref()
                        .map_or("no data".into(), |x| format!("{:.2}", x.total))
                })
            }));
            if n_broad > 0 {
                row.push(v.map_or("—".into(), |v| format!("{:.2}", v.total)));
            }
            row
        })
        .collect();
    doc.push(Block::Table(head, rows));
    if !out.skipped_files.is_empty() {
        doc.push(Block::Heading(2, "Files not read".into()));
        doc.push(Block::List(
            out.skipped_files
                .iter()
                .map(|f| format!("`{}`: {}", f.file, f.reason))
                .collect(),
        ));
    }
    write_atomic(&dir.join("index.html"), doc.to_html("hoverlab evaluate").as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vqf_figures_are_found_for_broad_file_names_only() {
        let v = VqfReference::shipped().unwrap();
        // the BROAD README's table: trial 07 online 1.75 / 1.02 / 1.43
        let (name, s) = v
            .for_recording("/data/broad/07_undisturbed_fast_rotation_B_std.csv")
            .unwrap();
        assert_eq!(name, "07_undisturbed_fast_rotation_B");
        assert!((s.total - 1.75).abs() < 0.005 && (s.inclination - 1.02).abs() < 0.005);
        assert!(v.for_recording("x/16_undisturbed_fast_translation_B.hdf5").is_some());
        assert!(
            v.for_recording("07_undisturbed_fast_rotation_B_excerpt_std.csv")
                .is_none()
        );
        assert!(v.for_recording("sample.ulg").is_none());
    }

    #[test]
    fn page_names_are_distinct_and_stay_in_the_directory() {
        let names = page_names(&["a/x.csv".into(), "b/x.csv".into(), "../../.evil name.ulg".into()]);
        assert_eq!(names, ["x.html", "x-2.html", "_evil_name.html"]);
    }
}
