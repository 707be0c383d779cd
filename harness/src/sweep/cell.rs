//! One cell of a CSV row: a value as the CSV writes it (shortest round-trip decimals for
//! reals, as the `csv` crate writes them), and as a number where it is one.

use crate::mode::Mode;

/// A column's value in one row.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// No value: the run failed, or it has none of this.
    Empty,
    /// Text.
    Text(String),
    /// A count.
    Count(u64),
    /// A real number.
    Real(f64),
    /// A switch: `true` or `false`.
    Switch(bool),
}

impl Cell {
    /// Returns the text the CSV holds (empty for [`Cell::Empty`]).
    pub fn text(&self) -> String {
        match self {
            Cell::Empty => String::new(),
            Cell::Text(text) => text.clone(),
            Cell::Count(n) => n.to_string(),
            Cell::Real(x) => ryu::Buffer::new().format(*x).to_owned(),
            Cell::Switch(on) => on.to_string(),
        }
    }

    /// Returns the value as a number: counts and reals only.
    pub fn number(&self) -> Option<f64> {
        match self {
            Cell::Count(n) => Some(*n as f64),
            Cell::Real(x) => Some(*x),
            Cell::Empty | Cell::Text(_) | Cell::Switch(_) => None,
        }
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Self {
        Cell::Text(text.to_owned())
    }
}

impl From<Mode> for Cell {
    fn from(mode: Mode) -> Self {
        Cell::Text(mode.label().to_owned())
    }
}

impl From<u64> for Cell {
    fn from(n: u64) -> Self {
        Cell::Count(n)
    }
}

impl From<u32> for Cell {
    fn from(n: u32) -> Self {
        Cell::Count(n.into())
    }
}

impl From<usize> for Cell {
    fn from(n: usize) -> Self {
        Cell::Count(n as u64)
    }
}

impl From<f64> for Cell {
    fn from(x: f64) -> Self {
        Cell::Real(x)
    }
}

impl From<bool> for Cell {
    fn from(on: bool) -> Self {
        Cell::Switch(on)
    }
}

impl<T: Into<Cell>> From<Option<T>> for Cell {
    fn from(value: Option<T>) -> Self {
        value.map_or(Cell::Empty, Into::into)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_read_as_the_csv_crate_writes_them() {
        let values = [0.0, 2.0, 0.1, 1e-7, 3.25e-5, 1.5e16, 123_456.789, f64::NAN];
        let mut writer = csv::Writer::from_writer(Vec::new());
        writer.serialize(values).unwrap();
        let written = String::from_utf8(writer.into_inner().unwrap()).unwrap();
        let ours: Vec<String> = values.iter().map(|&x| Cell::from(x).text()).collect();
        assert_eq!(written.trim_end(), ours.join(","));
        assert_eq!(Cell::from(Some(7u64)).number(), Some(7.0));
        assert_eq!(Cell::from(None::<f64>).text(), "");
        assert_eq!(Cell::from(true).number(), None);
        assert_eq!(Cell::from(Mode::Live).text(), "live");
    }
}
