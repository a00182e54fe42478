//! The reports: `hoverlab paper`'s ([`paper`]: `report.md`, `report.html`, one SVG per figure,
//! `summary.json`, the CSV of every series) and the replay reports of `estimate --report` and
//! `evaluate --report` ([`recording`]). Every HTML report is self-contained: its figures are
//! interactive ([`chart`], uPlot inlined), its Markdown rendered by pulldown-cmark ([`doc`]).
//! Every file is written atomically.

pub mod analysis_plots;
pub mod chart;
pub mod doc;
pub mod format;
pub mod paper;
pub mod plot;
pub mod recording;

pub use paper::write_report;

use crate::common::write_atomic;
use anyhow::Result;
use chart::Chart;
use doc::{Block, Doc, Figure};
use plot::{Line, Plot};
use std::path::Path;

/// The document being written and the directory its SVG files go to.
pub struct Figures<'a> {
    /// directory of the report
    pub dir: &'a Path,
    /// the document
    pub doc: &'a mut Doc,
}

impl Figures<'_> {
    /// A figure: its SVG written beside the report (for the Markdown report) and its
    /// interactive chart in the document.
    pub fn add(&mut self, file: &str, p: Plot, caption: &str) -> Result<()> {
        let svg = plot::render_svg(&p)?;
        write_atomic(&self.dir.join(file), svg.as_bytes())?;
        self.doc.push(Block::Figure(Figure {
            file: Some(file.to_string()),
            chart: Chart::from_plot(&p),
            caption: caption.to_string(),
        }));
        Ok(())
    }

    /// Append a block.
    pub fn push(&mut self, b: Block) {
        self.doc.push(b);
    }
}

/// A plot over time (s).
pub fn time_plot<'a>(title: &str, y_label: &str, lines: Vec<Line<'a>>) -> Plot<'a> {
    Plot {
        title: title.to_string(),
        x_label: "time (s)".to_string(),
        y_label: y_label.to_string(),
        lines,
        points: Vec::new(),
    }
}

/// Header cells from string literals.
pub fn header(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|s| s.to_string()).collect()
}
