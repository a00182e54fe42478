//! One report, two renderings: Markdown (`report.md`) and HTML (`report.html`,
//! the same content with the SVG plots inline, so it opens in any browser).

/// A block of the report.
pub enum Block {
    /// a heading of level 1–3
    Heading(u8, String),
    /// a paragraph of plain text (Markdown inline marks are kept as they are)
    Paragraph(String),
    /// a bulleted list
    List(Vec<String>),
    /// a table: header and rows
    Table(Vec<String>, Vec<Vec<String>>),
    /// a figure: the SVG file name (beside the report), its SVG text and a caption
    Figure { file: String, svg: String, caption: String },
}

/// The report's blocks, in order.
#[derive(Default)]
pub struct Doc {
    /// the blocks
    pub blocks: Vec<Block>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Inline Markdown marks used in the report: `code` and **bold**.
fn inline_html(s: &str) -> String {
    let e = escape(s);
    let mut out = String::new();
    let mut code = false;
    for (i, part) in e.split('`').enumerate() {
        if i > 0 {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        }
        if code {
            out.push_str(part);
        } else {
            let mut bold = false;
            for (j, p) in part.split("**").enumerate() {
                if j > 0 {
                    out.push_str(if bold { "</b>" } else { "<b>" });
                    bold = !bold;
                }
                out.push_str(p);
            }
            if bold {
                out.push_str("</b>");
            }
        }
    }
    if code {
        out.push_str("</code>");
    }
    out
}

impl Doc {
    /// Append a block.
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }

    /// The Markdown rendering; figures refer to their SVG files.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        for b in &self.blocks {
            match b {
                Block::Heading(l, t) => out.push_str(&format!("{} {t}\n\n", "#".repeat(*l as usize))),
                Block::Paragraph(t) => out.push_str(&format!("{t}\n\n")),
                Block::List(items) => {
                    for i in items {
                        out.push_str(&format!("- {i}\n"));
                    }
                    out.push('\n');
                }
                Block::Table(h, rows) => {
                    out.push_str(&format!("| {} |\n", h.join(" | ")));
                    out.push_str(&format!("|{}\n", " --- |".repeat(h.len())));
                    for r in rows {
                        out.push_str(&format!("| {} |\n", r.join(" | ")));
                    }
                    out.push('\n');
                }
                Block::Figure { file, caption, .. } => {
                    out.push_str(&format!("![{caption}]({file})\n\n*{caption}*\n\n"))
                }
            }
        }
        out
    }

    /// The HTML rendering, self-contained (plots inline).
    pub fn to_html(&self, title: &str) -> String {
        let mut out = format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
             body{{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.45;color:#222}}\
             table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:3px 8px;text-align:right}}\
             th{{background:#f0f0f0}}td:first-child,th:first-child{{text-align:left}}figure{{margin:1.5em 0}}\
             figcaption{{font-style:italic;color:#555}}code{{background:#f4f4f4;padding:0 3px}}</style></head><body>\n",
            escape(title)
        );
        for b in &self.blocks {
            match b {
                Block::Heading(l, t) => out.push_str(&format!("<h{l}>{}</h{l}>\n", inline_html(t))),
                Block::Paragraph(t) => out.push_str(&format!("<p>{}</p>\n", inline_html(t))),
                Block::List(items) => {
                    out.push_str("<ul>\n");
                    for i in items {
                        out.push_str(&format!("<li>{}</li>\n", inline_html(i)));
                    }
                    out.push_str("</ul>\n");
                }
                Block::Table(h, rows) => {
                    out.push_str("<table><tr>");
                    for c in h {
                        out.push_str(&format!("<th>{}</th>", inline_html(c)));
                    }
                    out.push_str("</tr>\n");
                    for r in rows {
                        out.push_str("<tr>");
                        for c in r {
                            out.push_str(&format!("<td>{}</td>", inline_html(c)));
                        }
                        out.push_str("</tr>\n");
                    }
                    out.push_str("</table>\n");
                }
                Block::Figure { svg, caption, .. } => {
                    let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
                    out.push_str(&format!(
                        "<figure>{body}<figcaption>{}</figcaption></figure>\n",
                        inline_html(caption)
                    ));
                }
            }
        }
        out.push_str("</body></html>\n");
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_and_html_carry_the_same_table() {
        let mut d = Doc::default();
        d.push(Block::Heading(2, "Table III".into()));
        d.push(Block::Table(
            vec!["filter".into(), "std".into()],
            vec![vec!["`ekf`".into(), "2.02".into()]],
        ));
        let md = d.to_markdown();
        assert!(md.contains("## Table III") && md.contains("| `ekf` | 2.02 |"), "{md}");
        let html = d.to_html("r");
        assert!(html.contains("<td><code>ekf</code></td><td>2.02</td>"), "{html}");
    }
}
