//! Near-valid text for the parsers' property tests: a valid document with a few of its lines
//! deleted, duplicated, swapped, truncated, replaced by garbage, given a bad value, or joined
//! by a line setting a known key to a bad value. The parser tests of `scenes`, `schedulers` and
//! `harness` share it (the other two include this file by path), and the harness's whole-run
//! and fault-schedule property tests its configuration.

#![allow(dead_code)]

use proptest::prelude::*;
use proptest::sample::Index;

/// Returns the property tests' configuration: `PROPTEST_CASES` cases when the variable is
/// set, else `default_cases`; no failure files written into the tree.
pub fn config(default_cases: u32) -> ProptestConfig {
    let mut config = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        config.cases = default_cases;
    }
    config.failure_persistence = None;
    config
}

/// Values that break a TOML field: other types, non-finite, negative, zero, huge and tiny
/// numbers, empty, odd and deeply nested arrays and tables, any float or integer at all, and
/// now and then text that is not a TOML value.
pub fn bad_value() -> BoxedStrategy<String> {
    const FIXED: &[&str] = &[
        "nan",
        "+nan",
        "-nan",
        "inf",
        "+inf",
        "-inf",
        "-1",
        "-1.0",
        "0",
        "0.0",
        "-0.0",
        "1",
        "2",
        "1e-320",
        "1e308",
        "1e309",
        "3.5e38",
        "1.7976931348623157e308",
        "4294967295",
        "4294967296",
        "9223372036854775807",
        "-9223372036854775808",
        "18446744073709551615",
        "0x7fffffff",
        "1_000_000_000",
        "\"\"",
        "\"x\"",
        "\"nan\"",
        "\"-1\"",
        "\"all\"",
        "'lit'",
        "\"\"\"multi\nline\"\"\"",
        "[]",
        "[[]]",
        "[1]",
        "[1, 2]",
        "[1, 2, 3, 4]",
        "[nan, inf, -inf]",
        "[\"a\", 1]",
        "[\"\"]",
        "{}",
        "{ gb = -1.0 }",
        "{ gb = 1.0, blocks = 2.0 }",
        "{ x = 1 }",
        "true",
        "false",
        "1979-05-27T07:32:00Z",
        "07:32:00",
    ];
    /// Values that are not TOML at all.
    const BROKEN: &[&str] = &[
        "",
        "=",
        "\"unterminated",
        "[1, 2",
        "{ gb = }",
        "1.",
        "nan()",
    ];
    prop_oneof![
        8 => prop::sample::select(FIXED).prop_map(str::to_owned),
        1 => prop::sample::select(BROKEN).prop_map(str::to_owned),
        1 => any::<f64>().prop_map(toml_float),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => (0u64..300).prop_map(|i| i.to_string()),
        1 => "[a-z0-9_./ -]{0,12}".prop_map(|s| format!("{s:?}")),
        1 => prop::collection::vec(any::<f64>().prop_map(toml_float), 0..5)
            .prop_map(|v| format!("[{}]", v.join(", "))),
        1 => (1usize..3000, any::<bool>()).prop_map(|(depth, array)| if array {
            format!("{}1{}", "[".repeat(depth), "]".repeat(depth))
        } else {
            format!("{}1{}", "{ a = ".repeat(depth), " }".repeat(depth))
        }),
    ]
    .boxed()
}

/// Writes a float as TOML does (`nan`, `inf`, `-inf`, or a decimal with a point or exponent).
pub fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:e}")
    }
}

/// One change to a document's lines; indices are taken modulo the line count.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// Removes a line.
    Delete(Index),
    /// Repeats a line after itself (a key given twice, a table header twice).
    Duplicate(Index),
    /// Exchanges two lines.
    Swap(Index, Index),
    /// Cuts a line short, at a character.
    Truncate(Index, Index),
    /// Gives the key on a line (`key = value`; the index counts such lines) another value; a
    /// document without one gets it as a line.
    Value(Index, String),
    /// Inserts `key = value` before a line (a key that is a table header, alone).
    Insert(Index, String, String),
    /// Replaces a line by arbitrary text.
    Garbage(Index, String),
}

/// Returns one to `most` mutations, inserting `keys` (and any word) with bad values, or with
/// `values` (a document's own kinds of value: names it knows and names it does not).
pub fn mutations(
    keys: &'static [&'static str],
    values: &'static [&'static str],
    most: usize,
) -> BoxedStrategy<Vec<Mutation>> {
    let value = if values.is_empty() {
        bad_value()
    } else {
        prop_oneof![
            3 => bad_value(),
            2 => prop::sample::select(values).prop_map(str::to_owned),
        ]
        .boxed()
    };
    let key = prop_oneof![
        4 => prop::sample::select(keys).prop_map(str::to_owned),
        1 => "[a-z_]{1,10}",
        1 => "[a-z_]{1,6}\\.[a-z_]{1,6}",
    ];
    let mutation = prop_oneof![
        3 => any::<Index>().prop_map(Mutation::Delete),
        1 => any::<Index>().prop_map(Mutation::Duplicate),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Truncate(a, b)),
        8 => (any::<Index>(), value.clone()).prop_map(|(a, v)| Mutation::Value(a, v)),
        4 => (any::<Index>(), key, value).prop_map(|(a, k, v)| Mutation::Insert(a, k, v)),
        1 => (any::<Index>(), any::<String>()).prop_map(|(a, s)| Mutation::Garbage(a, s)),
    ];
    prop::collection::vec(mutation, 1..=most).boxed()
}

/// Returns `text` with the mutations applied in turn.
pub fn apply(text: &str, mutations: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for m in mutations {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let n = lines.len();
        match m {
            Mutation::Delete(i) => {
                lines.remove(i.index(n));
            }
            Mutation::Duplicate(i) => {
                let i = i.index(n);
                lines.insert(i, lines[i].clone());
            }
            Mutation::Swap(a, b) => lines.swap(a.index(n), b.index(n)),
            Mutation::Truncate(i, at) => {
                let line = &mut lines[i.index(n)];
                let chars = line.chars().count();
                *line = line.chars().take(at.index(chars + 1)).collect();
            }
            Mutation::Value(i, value) => {
                let keyed: Vec<usize> = (0..n)
                    .filter(|&l| lines[l].contains('=') && !lines[l].trim_start().starts_with('#'))
                    .collect();
                match keyed.get(i.index(keyed.len().max(1))) {
                    Some(&l) => {
                        let key = lines[l].split_once('=').map_or("", |(k, _)| k).to_owned();
                        lines[l] = format!("{key}= {value}");
                    }
                    None => lines[i.index(n)] = value.clone(),
                }
            }
            Mutation::Insert(i, key, value) => {
                // A table header (`[[node]]`) goes in alone.
                let line = if key.starts_with('[') {
                    key.clone()
                } else {
                    format!("{key} = {value}")
                };
                lines.insert(i.index(n + 1), line);
            }
            Mutation::Garbage(i, s) => lines[i.index(n)] = s.clone(),
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}

/// Returns one of `documents`, mutated with up to `most` mutations over `keys` and `values`.
pub fn mutated(
    documents: Vec<String>,
    keys: &'static [&'static str],
    values: &'static [&'static str],
    most: usize,
) -> BoxedStrategy<String> {
    (
        prop::sample::select(documents),
        mutations(keys, values, most),
    )
        .prop_map(|(text, m)| apply(&text, &m))
        .boxed()
}
