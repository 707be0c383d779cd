//! An experiment's `[report]`: the paper's claims it checks, each with the comparison that
//! computes our figures from the rows (its kind, columns, filters and policies) and the prose
//! that states them, a template. What a claim says on its own is checked when the experiment
//! file is read; the columns it names, against its table's, with the runs (`sweep::check`).

use std::collections::BTreeMap;

use serde::Deserialize;

use super::prose;

/// What `REPORT.md` says of an experiment after its plots.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(try_from = "RawReport")]
pub struct ReportSpec {
    /// The claims, written in order.
    pub claims: Vec<Claim>,
}

/// The comparisons a claim can make; each names the figures its prose can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comparison {
    /// Each column's mean over a group's rows and over each series' rows; series ranked by
    /// the first column.
    Mean,
    /// Like `mean`, each column's value in the last row that has one.
    Last,
    /// Like `mean`, each column's largest value.
    Max,
    /// Like `mean`, each column's least value.
    Min,
    /// Each series' mean of the first column at each value of `along`, over its mean at the
    /// first value; ranked by the last value's.
    Growth,
    /// The least-squares line of the second column against the first.
    Fit,
    /// Each series' means under the two values of `between` in `pair`, and the relative error
    /// of the first column's, with each value's order of the series.
    Versus,
    /// Whether every row's first column is within its second, and the largest share.
    Within,
    /// Whether the first column has one value in each group.
    Constant,
    /// The first column's largest value at each value of `along`, and the last value up to
    /// which every one, from the first on, is within `tolerance`.
    Reach,
}

impl Comparison {
    /// Every comparison, with its name in experiment files.
    pub const ALL: [(Comparison, &'static str); 10] = [
        (Comparison::Mean, "mean"),
        (Comparison::Last, "last"),
        (Comparison::Max, "max"),
        (Comparison::Min, "min"),
        (Comparison::Growth, "growth"),
        (Comparison::Fit, "fit"),
        (Comparison::Versus, "versus"),
        (Comparison::Within, "within"),
        (Comparison::Constant, "constant"),
        (Comparison::Reach, "reach"),
    ];

    fn parse(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(c, _)| *c)
    }

    /// Returns how many columns it takes (least, most).
    fn columns(self) -> (usize, usize) {
        match self {
            Comparison::Mean | Comparison::Last | Comparison::Max | Comparison::Min => {
                (0, usize::MAX)
            }
            Comparison::Growth | Comparison::Versus => (1, usize::MAX),
            Comparison::Fit | Comparison::Within => (2, 2),
            Comparison::Constant | Comparison::Reach => (1, 1),
        }
    }
}

/// One claim: the rows it reads, the comparison it makes of them, and its prose.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// The name later claims' prose knows its figures by (empty: none).
    pub name: String,
    /// The paper's statement the claim checks (`paper` in its prose).
    pub paper: String,
    /// The comparison.
    pub kind: Comparison,
    /// The rows: `runs`, a detail table, or `points` (the experiment's map).
    pub table: String,
    /// Only rows whose columns have these values.
    pub equal: BTreeMap<String, String>,
    /// Only rows whose columns do not have these values.
    pub unless: BTreeMap<String, String>,
    /// Only rows whose columns contain these texts.
    pub containing: BTreeMap<String, String>,
    /// Columns whose values make the groups (one group per combination present).
    pub by: Vec<String>,
    /// Groups in sorted order of their values, rather than in the rows' order.
    pub sort: bool,
    /// The column whose values make the series within a group.
    pub series: String,
    /// The columns compared.
    pub columns: Vec<String>,
    /// `mean`, `last`, `max`: a series' first column over the mean of other series'.
    pub ratio: Option<Ratio>,
    /// `growth`, `reach`: the column along which the series grow, or the values reach.
    pub along: Option<String>,
    /// `versus`: the column whose two values are set against each other.
    pub between: Option<String>,
    /// `versus`: those two values.
    pub pair: Vec<String>,
    /// `versus`: the relative error counted as agreement; `reach`: the largest value within.
    pub tolerance: f64,
    /// The prose: a template of the figures (see `prose`).
    pub text: String,
    /// One line of the same figures for the report's table of claims, rendered twice: over
    /// the rows at our size and over the rows of a paper-regime preset (empty: no row).
    pub cell: String,
}

/// A series' mean of the first column over the mean of some others' means.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Ratio {
    /// The series on top.
    pub of: String,
    /// The series whose means are averaged below.
    pub against: Vec<String>,
}

/// `[report]` as written, before its claims are checked.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReport {
    #[serde(default, rename = "claim")]
    claims: Vec<RawClaim>,
}

/// `[[report.claim]]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClaim {
    #[serde(default)]
    name: String,
    #[serde(default)]
    paper: String,
    kind: String,
    #[serde(default = "runs")]
    table: String,
    #[serde(default, rename = "where")]
    equal: BTreeMap<String, String>,
    #[serde(default)]
    unless: BTreeMap<String, String>,
    #[serde(default)]
    containing: BTreeMap<String, String>,
    #[serde(default)]
    by: Vec<String>,
    #[serde(default)]
    sort: bool,
    #[serde(default = "scheduler")]
    series: String,
    #[serde(default)]
    columns: Vec<String>,
    ratio: Option<Ratio>,
    along: Option<String>,
    between: Option<String>,
    #[serde(default)]
    pair: Vec<String>,
    tolerance: Option<f64>,
    #[serde(default)]
    text: String,
    #[serde(default)]
    cell: String,
}

fn runs() -> String {
    "runs".into()
}

fn scheduler() -> String {
    "scheduler".into()
}

impl TryFrom<RawReport> for ReportSpec {
    type Error = String;

    fn try_from(raw: RawReport) -> Result<Self, String> {
        let claims = raw
            .claims
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                c.check()
                    .map_err(|(f, message)| format!("field `report.claim[{i}].{f}`: {message}"))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { claims })
    }
}

impl RawClaim {
    /// Returns the claim checked, or the field at fault and what is wrong with it.
    fn check(self) -> Result<Claim, (&'static str, String)> {
        let names: Vec<&str> = Comparison::ALL.iter().map(|(_, n)| *n).collect();
        let kind = Comparison::parse(&self.kind).ok_or_else(|| {
            let names = names.join(", ");
            (
                "kind",
                format!("unknown comparison `{}`; comparisons: {names}", self.kind),
            )
        })?;
        let (least, most) = kind.columns();
        if !(least..=most).contains(&self.columns.len()) {
            let many = if least == most {
                format!("{least}")
            } else {
                format!("at least {least}")
            };
            return Err((
                "columns",
                format!("`{}` compares {many} columns", self.kind),
            ));
        }
        let takes = |field: &'static str, given: bool, kinds: &[Comparison]| match (
            given,
            kinds.contains(&kind),
        ) {
            (true, false) => Err((field, format!("`{}` takes no `{field}`", self.kind))),
            (false, true) => Err((field, format!("`{}` needs `{field}`", self.kind))),
            _ => Ok(()),
        };
        let along = [Comparison::Growth, Comparison::Reach];
        takes("along", self.along.is_some(), &along)?;
        takes("between", self.between.is_some(), &[Comparison::Versus])?;
        takes("pair", !self.pair.is_empty(), &[Comparison::Versus])?;
        if kind == Comparison::Versus && self.pair.len() != 2 {
            return Err(("pair", "needs two values".into()));
        }
        let aggregates = [
            Comparison::Mean,
            Comparison::Last,
            Comparison::Max,
            Comparison::Min,
        ];
        if self.ratio.is_some() && !aggregates.contains(&kind) {
            return Err(("ratio", format!("`{}` takes no `ratio`", self.kind)));
        }
        if self.ratio.is_some() && self.columns.is_empty() {
            return Err(("ratio", "needs a column to divide".into()));
        }
        if self.tolerance.is_some() && ![Comparison::Versus, Comparison::Reach].contains(&kind) {
            return Err(("tolerance", format!("`{}` takes no `tolerance`", self.kind)));
        }
        if let Some(t) = self.tolerance.filter(|t| !(t.is_finite() && *t >= 0.0)) {
            return Err((
                "tolerance",
                format!("{t} is not a finite share of 0 or more"),
            ));
        }
        prose::check(&self.text).map_err(|e| ("text", e))?;
        prose::check(&self.cell).map_err(|e| ("cell", e))?;
        let claim = Claim {
            name: self.name,
            paper: self.paper,
            kind,
            table: self.table,
            equal: self.equal,
            unless: self.unless,
            containing: self.containing,
            by: self.by,
            sort: self.sort,
            series: self.series,
            columns: self.columns,
            ratio: self.ratio,
            along: self.along,
            between: self.between,
            pair: self.pair,
            tolerance: self.tolerance.unwrap_or(0.1),
            text: self.text,
            cell: self.cell,
        };
        Ok(claim)
    }
}

impl Claim {
    /// Checks that every column the claim names is one of its table's `known` columns;
    /// returns the field that names one that is not, and the message.
    pub fn unknown_column(&self, known: &[String]) -> Result<(), (&'static str, String)> {
        let one = |c: &Option<String>| c.iter().cloned().collect::<Vec<_>>();
        let named: [(&'static str, Vec<String>); 8] = [
            ("columns", self.columns.clone()),
            ("by", self.by.clone()),
            ("series", vec![self.series.clone()]),
            ("where", self.equal.keys().cloned().collect()),
            ("unless", self.unless.keys().cloned().collect()),
            ("containing", self.containing.keys().cloned().collect()),
            ("along", one(&self.along)),
            ("between", one(&self.between)),
        ];
        for (field, columns) in &named {
            if let Some(c) = columns.iter().find(|c| !known.contains(c)) {
                let message = format!(
                    "unknown column `{c}` of table `{}`; its columns: {}",
                    self.table,
                    known.join(", ")
                );
                return Err((field, message));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use crate::schema::Experiment;

    /// Returns the shipped calibration experiment's text with `claim` as its one claim.
    pub(crate) fn calibration_with_claim(claim: &str) -> String {
        let shipped = include_str!("../../experiments/calibration.toml");
        let text = &shipped[..shipped.find("[[report.claim]]").unwrap()];
        format!("{text}[[report.claim]]\n{claim}")
    }

    /// Returns the error of the calibration experiment with `claim` as its one claim.
    fn refused(claim: &str) -> String {
        Experiment::parse("bad.toml", &calibration_with_claim(claim))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_bad_claim_is_refused_naming_the_file_and_field() {
        let error = refused("kind = \"median\"\ncolumns = [\"rays\"]\n");
        assert!(error.starts_with("bad.toml: "), "{error}");
        assert!(error.contains("field `report.claim[0].kind`"), "{error}");
        assert!(error.contains("comparisons: mean, last"), "{error}");

        let error = refused("kind = \"fit\"\ncolumns = [\"rays\"]\ntable = \"jobs\"\n");
        assert!(error.contains("`fit` compares 2 columns"), "{error}");

        let error = refused("kind = \"mean\"\nalong = \"depth\"\n");
        assert!(error.contains("field `report.claim[0].along`"), "{error}");

        let error = refused("kind = \"mean\"\ntext = \"{% for g in groups %}\"\n");
        assert!(error.contains("field `report.claim[0].text`"), "{error}");

        let error = refused("kind = \"mean\"\ncolour = \"red\"\n");
        assert!(error.contains("colour"), "{error}");

        let versus = "kind = \"versus\"\ncolumns = [\"frame_time_s\"]\nbetween = \"mode\"\n\
                      pair = [\"simulate\", \"live\"]\ntolerance = -0.5\n";
        let error = refused(versus);
        assert!(
            error.contains("field `report.claim[0].tolerance`"),
            "{error}"
        );
    }
}
