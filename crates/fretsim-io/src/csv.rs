//! A small reader for the numeric CSV tables a case may refer to (tabulated
//! PSD, force history).
//!
//! Format: one header line naming the columns, then one row of numbers per
//! line. Cells are separated by commas (then surrounding blanks are ignored
//! and an empty cell is an error) or, on a line without a comma, by blanks.
//! `#` starts a comment running to the end of the line; blank lines are
//! skipped. Every value must be a finite number; every row must have one
//! value per column; at least two data rows are required (every table is
//! interpolated). Errors name the file, the 1-based line and the column.
//!
//! Non-goals: quoting, text cells, locale-specific decimal commas.

use std::path::Path;

use crate::CaseError;

/// A table read from a CSV file: the columns in the order asked for and the
/// 1-based file line of each row (for error messages about row contents).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Table {
    /// `columns[j][i]`: value of column `j` in data row `i`.
    pub columns: Vec<Vec<f64>>,
    /// File line of each data row.
    pub lines: Vec<usize>,
}

/// Read the numeric table at `path`, whose header must name exactly the
/// columns `expected`, in that order. Returns the columns (one `Vec` per
/// expected column, in that order).
///
/// Errors: [`CaseError::Io`] when the file cannot be read, and
/// [`CaseError::Csv`] (file, line and column in the message) for a wrong
/// header, a row with too few or too many values, a cell that is not a
/// number, NaN or infinity, or fewer than two data rows.
pub fn read_columns(path: &Path, expected: &[&str]) -> Result<Vec<Vec<f64>>, CaseError> {
    read_table(path, expected).map(|t| t.columns)
}

/// [`read_columns`] keeping the line numbers.
pub(crate) fn read_table(path: &Path, expected: &[&str]) -> Result<Table, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_table(&text, path, expected)
}

/// Split one comment-free, trimmed line into cells (see the module docs).
fn cells(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Parse the text of a table; `path` is only used in messages.
pub(crate) fn parse_table(text: &str, path: &Path, expected: &[&str]) -> Result<Table, CaseError> {
    let err = |line: usize, message: String| CaseError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    };
    let names = expected.join(", ");
    let mut header_seen = false;
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); expected.len()];
    let mut lines = Vec::new();
    let mut last_line = 1;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        last_line = line_no;
        let raw = if i == 0 {
            raw.trim_start_matches('\u{feff}')
        } else {
            raw
        };
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let row = cells(content);
        if !header_seen {
            if row != expected {
                return Err(err(
                    line_no,
                    format!("the header must name the columns `{names}`, found `{}`", row.join(", ")),
                ));
            }
            header_seen = true;
            continue;
        }
        if row.len() != expected.len() {
            return Err(err(
                line_no,
                format!("row has {} values, expected {} ({names})", row.len(), expected.len()),
            ));
        }
        for (j, cell) in row.iter().enumerate() {
            let column = format!("column {} ({})", j + 1, expected[j]);
            if cell.is_empty() {
                return Err(err(line_no, format!("{column}: empty cell")));
            }
            let v: f64 = cell
                .parse()
                .map_err(|_| err(line_no, format!("{column}: `{cell}` is not a number")))?;
            if !v.is_finite() {
                return Err(err(line_no, format!("{column}: `{cell}` is not a finite number")));
            }
            columns[j].push(v);
        }
        lines.push(line_no);
    }
    if !header_seen {
        return Err(err(
            last_line,
            format!("no header line: expected the columns `{names}`"),
        ));
    }
    if lines.len() < 2 {
        return Err(err(
            last_line,
            format!("needs at least 2 data rows, found {}", lines.len()),
        ));
    }
    Ok(Table { columns, lines })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Table, CaseError> {
        parse_table(text, Path::new("t.csv"), &["a", "b"])
    }

    #[test]
    fn reads_commas_blanks_comments() {
        let t = parse("# comment\na, b\n1, 2 # x\n\n3 4\n5e-1,\t-6\n").unwrap();
        assert_eq!(t.columns, vec![vec![1.0, 3.0, 0.5], vec![2.0, 4.0, -6.0]]);
        assert_eq!(t.lines, vec![3, 5, 6]);
    }

    #[test]
    fn rejects_bad_tables() {
        let cases = [
            (
                "x,b\n1,2\n3,4\n",
                "t.csv:1: the header must name the columns `a, b`, found `x, b`",
            ),
            ("a,b\n1,2\n3\n", "t.csv:3: row has 1 values, expected 2 (a, b)"),
            ("a,b\n1,2\n3,,\n", "t.csv:3: row has 3 values, expected 2 (a, b)"),
            ("a,b\n1,\n3,4\n", "t.csv:2: column 2 (b): empty cell"),
            ("a,b\n1,2\n3,x\n", "t.csv:3: column 2 (b): `x` is not a number"),
            (
                "a,b\n1,2\nNaN,4\n",
                "t.csv:3: column 1 (a): `NaN` is not a finite number",
            ),
            (
                "a,b\n1,inf\n3,4\n",
                "t.csv:2: column 2 (b): `inf` is not a finite number",
            ),
            ("a,b\n1,2\n", "t.csv:2: needs at least 2 data rows, found 1"),
            ("# only\n\n", "t.csv:2: no header line: expected the columns `a, b`"),
        ];
        for (text, msg) in cases {
            assert_eq!(parse(text).unwrap_err().to_string(), msg, "{text:?}");
        }
    }
}
