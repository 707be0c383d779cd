//! One row of a detail table: the run's parameters, then the table's own columns, as text.

use serde::{Deserialize, Serialize};

use super::record::{PARAMETERS, RunRecord};
use crate::schema::TableKind;

impl TableKind {
    /// Every column: the run's parameters, then its own.
    pub fn columns(self) -> Vec<&'static str> {
        let mut columns: Vec<&str> = PARAMETERS.iter().map(|c| c.name).collect();
        columns.extend(self.own_columns());
        columns
    }
}

/// One row of a detail table, as the text of each of its kind's columns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetailRow {
    kind: TableKind,
    cells: Vec<String>,
}

impl DetailRow {
    /// Returns the row of `record`'s parameters and `own`, the kind's own columns.
    pub(crate) fn new(kind: TableKind, record: &RunRecord, own: Vec<String>) -> Self {
        debug_assert_eq!(own.len(), kind.own_columns().len());
        let mut cells: Vec<String> = PARAMETERS.iter().map(|c| c.cell(record).text()).collect();
        cells.extend(own);
        Self { kind, cells }
    }

    /// The text of each column, in the kind's order.
    pub fn cells(&self) -> &[String] {
        &self.cells
    }

    /// Returns a column's value as text, or `None` for a column the table lacks.
    pub fn text(&self, column: &str) -> Option<String> {
        let i = match PARAMETERS.iter().position(|c| c.name == column) {
            Some(i) => i,
            None => PARAMETERS.len() + self.kind.own_columns().iter().position(|c| *c == column)?,
        };
        Some(self.cells[i].clone())
    }

    /// Returns a column's value as a number, if it is one.
    pub fn number(&self, column: &str) -> Option<f64> {
        self.text(column)?.parse().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_columns_start_with_the_parameters() {
        for kind in TableKind::ALL {
            assert_eq!(TableKind::parse(kind.name()), Some(kind));
            let columns = kind.columns();
            assert_eq!(columns[0], "experiment");
            assert_eq!(columns.len(), PARAMETERS.len() + kind.own_columns().len());
        }
        assert_eq!(TableKind::parse("runs"), None);
    }
}
