//! One report, two renderings: Markdown (`report.md`, figures as their SVG files) and HTML
//! (`report.html`): the same Markdown rendered by pulldown-cmark, each figure an interactive
//! chart ([`super::chart`]), uPlot and the page script inlined so the file opens offline.

use super::chart::Chart;

/// uPlot 1.6.32 (MIT, npm `uplot`), minified; see `crates/cli/assets/uplot/README.md`.
const UPLOT_JS: &str = include_str!("../../assets/uplot/uPlot.iife.min.js");
/// uPlot's stylesheet.
const UPLOT_CSS: &str = include_str!("../../assets/uplot/uPlot.min.css");
/// The page script: charts from their JSON, sortable tables.
const REPORT_JS: &str = include_str!("../../assets/report.js");

const STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.45;color:#222}\
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}\
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}figure{margin:1.5em 0}\
figcaption{font-style:italic;color:#555}code{background:#f4f4f4;padding:0 3px}\
.chart{min-height:380px}.readout{font:12px monospace;color:#333;min-height:1.2em}\
th[data-dir=asc]::after{content:' ▲'}th[data-dir=desc]::after{content:' ▼'}";

/// A figure: its interactive chart, its caption and (for the Markdown report) its SVG file.
pub struct Figure {
    /// the SVG file beside the report, if one is written
    pub file: Option<String>,
    /// the interactive chart of the HTML report
    pub chart: Chart,
    /// the caption (inline Markdown)
    pub caption: String,
}

/// A block of the report.
pub enum Block {
    /// a heading of level 1–3
    Heading(u8, String),
    /// a paragraph (inline Markdown: `code`, **bold**, *italic*, `[links](url)`)
    Paragraph(String),
    /// a bulleted list
    List(Vec<String>),
    /// a table: header and rows
    Table(Vec<String>, Vec<Vec<String>>),
    /// a figure
    Figure(Figure),
}

/// The report's blocks, in order.
#[derive(Default)]
pub struct Doc {
    /// the blocks
    pub blocks: Vec<Block>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A table cell's text with the `|` that would end the cell escaped.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The Markdown of one block (figures: the SVG if written, then the caption).
fn block_markdown(b: &Block) -> String {
    match b {
        Block::Heading(l, t) => format!("{} {t}\n\n", "#".repeat(*l as usize)),
        Block::Paragraph(t) => format!("{t}\n\n"),
        Block::List(items) => {
            let mut out: String = items.iter().map(|i| format!("- {i}\n")).collect();
            out.push('\n');
            out
        }
        Block::Table(h, rows) => {
            let row = |r: &[String]| format!("| {} |\n", r.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | "));
            let mut out = row(h);
            out.push_str(&format!("|{}\n", " --- |".repeat(h.len())));
            for r in rows {
                out.push_str(&row(r));
            }
            out.push('\n');
            out
        }
        Block::Figure(f) => match &f.file {
            Some(file) => format!("![{}]({file})\n\n*{}*\n\n", f.chart.title, f.caption),
            None => format!("*{}*\n\n", f.caption),
        },
    }
}

/// Markdown rendered to HTML (tables on).
pub fn markdown_to_html(md: &str) -> String {
    let parser = pulldown_cmark::Parser::new_ext(md, pulldown_cmark::Options::ENABLE_TABLES);
    let mut out = String::new();
    pulldown_cmark::html::push_html(&mut out, parser);
    out
}

/// One line of inline Markdown as HTML, without the paragraph around it.
fn inline_html(md: &str) -> String {
    let html = markdown_to_html(md);
    let t = html.trim();
    t.strip_prefix("<p>")
        .and_then(|t| t.strip_suffix("</p>"))
        .unwrap_or(t)
        .to_string()
}

impl Doc {
    /// Append a block.
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }

    /// The Markdown rendering; figures refer to their SVG files.
    pub fn to_markdown(&self) -> String {
        self.blocks.iter().map(block_markdown).collect()
    }

    /// The HTML rendering: the same Markdown through pulldown-cmark, figures interactive, every
    /// script and style inlined (no request leaves the file).
    pub fn to_html(&self, title: &str) -> String {
        let mut body = String::new();
        let mut pending = String::new();
        let mut n = 0;
        for b in &self.blocks {
            let Block::Figure(f) = b else {
                pending.push_str(&block_markdown(b));
                continue;
            };
            body.push_str(&markdown_to_html(&std::mem::take(&mut pending)));
            n += 1;
            let svg = f.file.as_ref().map_or(String::new(), |file| {
                format!(" (<a href=\"{0}\">{0}</a>)", escape(file))
            });
            body.push_str(&format!(
                "<figure><div class=\"chart\" id=\"chart-{n}\"></div>\
                 <script type=\"application/json\" class=\"chart-data\" data-for=\"chart-{n}\">{}</script>\
                 <figcaption>{}{svg}</figcaption></figure>\n",
                f.chart.to_json(),
                inline_html(&f.caption)
            ));
        }
        body.push_str(&markdown_to_html(&pending));
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title>\n\
             <style>{UPLOT_CSS}\n{STYLE}</style>\n<script>{UPLOT_JS}</script></head><body>\n{body}\
             <script>{REPORT_JS}</script>\n</body></html>\n",
            escape(title)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_and_html_carry_the_same_table_and_marks() {
        let mut d = Doc::default();
        d.push(Block::Heading(2, "Table III".into()));
        d.push(Block::Paragraph(
            "B. S. M. Henriques, *Estimation and Control of a Quadrotor Attitude*".into(),
        ));
        d.push(Block::Table(
            vec!["filter".into(), "std".into()],
            vec![vec!["`ekf`".into(), "2.02".into()]],
        ));
        let md = d.to_markdown();
        assert!(md.contains("## Table III") && md.contains("| `ekf` | 2.02 |"), "{md}");
        let html = d.to_html("r");
        assert!(html.contains("<td><code>ekf</code></td>"), "{html}");
        assert!(
            html.contains("<em>Estimation and Control of a Quadrotor Attitude</em>"),
            "italic kept"
        );
        assert!(!html.contains("*Estimation"), "no literal asterisks");
    }

    #[test]
    fn the_page_requests_nothing_outside_the_file() {
        let html = Doc::default().to_html("r");
        for needle in ["src=\"http", "href=\"http", "<link ", "src=\"//"] {
            assert!(!html.contains(needle), "{needle}");
        }
        assert!(html.contains("uPlot") && html.contains("chart-data"));
    }
}
