//! A small reader for the bench CSV files of paper section II: a header line
//! naming the columns, then numbers. Columns are found by name, so any extra
//! column (a note, a timestamp string) is ignored unless a step asks for it.
//!
//! Blank lines and lines starting with `#` are skipped; line numbers in errors
//! are those of the file (the header is line 1 when it is the first line).

use crate::error::{IdentifyError, Result};

/// A CSV table read by column name (paper section II's measurement files).
#[derive(Clone, Debug)]
pub struct Table {
    header: Vec<String>,
    /// `(line number, fields)` of each data line.
    rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    /// Parse CSV text; `expected` lists the columns the caller reads, for the
    /// message of an empty file.
    ///
    /// # Example
    /// ```
    /// let t = hoverlab_identify::Table::parse("distance_cm,adc\n20,600\n", "distance_cm,adc").unwrap();
    /// assert_eq!(t.column("adc").unwrap(), vec![600.0]);
    /// ```
    pub fn parse(text: &str, expected: &str) -> Result<Table> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((_, header_line)) = lines.next() else {
            return Err(IdentifyError::Empty {
                expected: expected.to_string(),
            });
        };
        let header: Vec<String> = header_line.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (line, text) in lines {
            let fields: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
            if fields.len() != header.len() {
                return Err(IdentifyError::FieldCount {
                    line,
                    found: fields.len(),
                    expected: header.len(),
                });
            }
            rows.push((line, fields));
        }
        Ok(Table { header, rows })
    }

    /// Number of data lines (paper section II bench files).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when the file has a header and no data line (paper section II bench files).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The file line number of data row `row` (0-based), if there is such a row (paper section II bench files).
    pub fn line(&self, row: usize) -> Option<usize> {
        self.rows.get(row).map(|r| r.0)
    }

    /// File line numbers of every data row (paper section II bench files).
    pub fn lines(&self) -> Vec<usize> {
        self.rows.iter().map(|(l, _)| *l).collect()
    }

    /// True when the header names `name` (paper section II bench files).
    pub fn has_column(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// The column names, in file order (paper section II bench files).
    pub fn header(&self) -> &[String] {
        &self.header
    }

    fn index(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| IdentifyError::MissingColumn {
                column: name.to_string(),
                header: self.header.join(","),
            })
    }

    /// Column `name` as finite numbers; a field that is not a number, NaN or (paper section II bench files)
    /// infinite is an error naming its line.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let i = self.index(name)?;
        self.rows
            .iter()
            .map(|(line, fields)| {
                let text = &fields[i];
                let value: f64 = text.parse().map_err(|_| IdentifyError::NotANumber {
                    line: *line,
                    column: name.to_string(),
                    text: text.clone(),
                })?;
                if !value.is_finite() {
                    return Err(IdentifyError::NonFinite {
                        line: *line,
                        column: name.to_string(),
                        value,
                    });
                }
                Ok(value)
            })
            .collect()
    }

    /// Column `name` as the raw text of each field (for labels such as `M1`) (paper section II bench files).
    pub fn text_column(&self, name: &str) -> Result<Vec<String>> {
        let i = self.index(name)?;
        Ok(self.rows.iter().map(|(_, f)| f[i].clone()).collect())
    }

    /// Several columns at once, checked in the order given (paper section II bench files).
    pub fn columns<const N: usize>(&self, names: [&str; N]) -> Result<[Vec<f64>; N]> {
        for n in names {
            self.index(n)?;
        }
        let mut out: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
        for (k, n) in names.iter().enumerate() {
            out[k] = self.column(n)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_found_by_name_and_comments_skipped() {
        let t = Table::parse("# bench 3\nadc, note ,distance_cm\n\n600,a,20\n# x\n300,b,40\n", "").unwrap();
        assert_eq!(t.column("distance_cm").unwrap(), vec![20.0, 40.0]);
        assert_eq!(t.lines(), vec![4, 6]);
    }

    #[test]
    fn bad_fields_name_line_and_column() {
        let t = Table::parse("a,b\n1,2\n3,nan\n", "").unwrap();
        let e = t.column("b").unwrap_err();
        assert!(matches!(e, IdentifyError::NonFinite { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("line 3") && e.to_string().contains("`b`"), "{e}");
        let t = Table::parse("a,b\n1,x\n", "").unwrap();
        assert!(t.column("b").unwrap_err().to_string().contains("`x` is not a number"));
        assert!(t.column("c").unwrap_err().to_string().contains("missing column `c`"));
        let e = Table::parse("a,b\n1,2,3\n", "").unwrap_err();
        assert_eq!(
            e,
            IdentifyError::FieldCount {
                line: 2,
                found: 3,
                expected: 2
            }
        );
        assert!(matches!(
            Table::parse("\n# only a comment\n", "a,b"),
            Err(IdentifyError::Empty { .. })
        ));
    }
}
