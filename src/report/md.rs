//! Markdown building blocks of the report: one table helper (GitHub-flavoured tables) and the
//! figure list.

use super::Figure;
use std::fmt::Write as _;

/// A GitHub-flavoured Markdown table: a header row, the `|---|` rule, then rows. Every cell
/// has its `|` escaped (an unescaped one would end the cell and shift the row).
#[derive(Debug, Clone)]
pub struct Table {
    out: String,
    columns: usize,
}

fn cell(t: &str) -> String {
    t.replace('|', "\\|")
}

impl Table {
    pub fn new(header: &[&str]) -> Table {
        let mut t = Table {
            out: String::new(),
            columns: header.len(),
        };
        t.line(header.iter().map(|h| cell(h)));
        let _ = writeln!(t.out, "|{}", "---|".repeat(header.len()));
        t
    }

    fn line(&mut self, cells: impl Iterator<Item = String>) {
        self.out.push('|');
        for c in cells {
            let _ = write!(self.out, " {c} |");
        }
        self.out.push('\n');
    }

    /// Appends a row; it must have as many cells as the header.
    pub fn row<S: AsRef<str>>(&mut self, cells: impl IntoIterator<Item = S>) {
        let cells: Vec<String> = cells.into_iter().map(|c| cell(c.as_ref())).collect();
        debug_assert_eq!(cells.len(), self.columns, "table row width");
        self.line(cells.into_iter());
    }

    /// The table text (ends with a newline).
    pub fn finish(self) -> String {
        self.out
    }
}

/// The figures as image links with their captions in italics.
pub fn figure_list(figs: &[Figure]) -> String {
    let mut m = String::new();
    for f in figs {
        let _ = writeln!(m, "![{}]({})\n\n*{}*\n", f.file, f.file, f.caption);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::Table;

    #[test]
    fn table_escapes_pipes_in_every_cell() {
        let mut t = Table::new(&["a", "b"]);
        t.row(["|x|", "y"]);
        t.row([String::from("1"), String::from("2")]);
        assert_eq!(
            t.finish(),
            "| a | b |\n|---|---|\n| \\|x\\| | y |\n| 1 | 2 |\n"
        );
    }
}
