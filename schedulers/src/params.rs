//! A policy's parameters: each declared once with its name, what it accepts, its default and
//! one line of documentation, and set by text, `name(key=value, ...)`, on the command line
//! and in experiment grids. A value that is not given takes its default.

use std::fmt;

/// What a parameter accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Accepts {
    /// A number in `[min, max]`.
    Number {
        /// The least value accepted.
        min: f64,
        /// The largest value accepted.
        max: f64,
    },
    /// A time in milliseconds in `[min, max]`: a similar frame (a frame L times smaller that
    /// stands for a large one) divides it by L, as it does every fixed time.
    Millis {
        /// The least value accepted.
        min: f64,
        /// The largest value accepted.
        max: f64,
    },
    /// A whole number in `[min, max]`.
    Count {
        /// The least value accepted.
        min: u64,
        /// The largest value accepted.
        max: u64,
    },
    /// `on` or `off`.
    Switch,
    /// One of these words.
    Choice(&'static [&'static str]),
}

impl fmt::Display for Accepts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Accepts::Number { min, max } => write!(f, "a number from {min} to {max}"),
            Accepts::Millis { min, max } => write!(f, "milliseconds from {min} to {max}"),
            Accepts::Count { min, max } => write!(f, "a whole number from {min} to {max}"),
            Accepts::Switch => write!(f, "on or off"),
            Accepts::Choice(words) => write!(f, "one of {}", words.join(", ")),
        }
    }
}

/// A declared parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Its name in `name(key=value)`.
    pub name: &'static str,
    /// What it accepts.
    pub accepts: Accepts,
    /// Its value when none is given, as text.
    pub default: &'static str,
    /// One line saying what it does.
    pub doc: &'static str,
}

/// A figure a policy reports of itself ([`crate::Scheduler::figures`]): its name (the
/// summary's `figures.<name>`, the CSV's `figure.<name>`) and one line saying what it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figure {
    /// Its name.
    pub name: &'static str,
    /// One line saying what it measures.
    pub doc: &'static str,
}

/// A parameter's value as a table shows it: a number, or a word (`on`, a choice).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shown {
    /// A number (a real, or milliseconds).
    Number(f64),
    /// A whole number.
    Count(u64),
    /// A switch's `on`/`off`, or a choice's word.
    Word(&'static str),
}

/// A parameter's value.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Number(f64),
    Millis(f64),
    Count(u64),
    Switch(bool),
    Choice(&'static str),
}

/// The values of every declared parameter of a policy: those given, the defaults for the rest.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    values: Vec<(&'static str, Value)>,
}

impl Values {
    /// Returns the values of `declared` set by `given` (key, value) pairs, or the error naming
    /// the first key that is not declared or the first value not accepted.
    pub fn new(declared: &[Param], given: &[(&str, &str)]) -> Result<Self, String> {
        if let Some((key, _)) = given
            .iter()
            .find(|(k, _)| !declared.iter().any(|p| p.name == *k))
        {
            return Err(if declared.is_empty() {
                format!("parameter `{key}`: this scheduler has no parameters")
            } else {
                format!(
                    "parameter `{key}` is not one of {}",
                    declared
                        .iter()
                        .map(|p| p.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            });
        }
        let mut values = Vec::with_capacity(declared.len());
        for param in declared {
            let given: Vec<&str> = given
                .iter()
                .filter(|(k, _)| *k == param.name)
                .map(|&(_, v)| v)
                .collect();
            if given.len() > 1 {
                return Err(format!("parameter `{}` is given twice", param.name));
            }
            let text = given.first().copied().unwrap_or(param.default);
            let value = parse_value(param.accepts, text).ok_or_else(|| {
                format!(
                    "parameter `{}` = `{text}`: it accepts {}",
                    param.name, param.accepts
                )
            })?;
            values.push((param.name, value));
        }
        Ok(Self { values })
    }

    fn get(&self, name: &str) -> Value {
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .unwrap_or_else(|| panic!("parameter `{name}` is declared"))
            .1
    }

    /// Returns the value of a declared parameter as a table shows it; `None` for a name the
    /// policy does not declare.
    pub fn shown(&self, name: &str) -> Option<Shown> {
        let (_, value) = self.values.iter().find(|(n, _)| *n == name)?;
        Some(match *value {
            Value::Number(x) | Value::Millis(x) => Shown::Number(x),
            Value::Count(n) => Shown::Count(n),
            Value::Switch(on) => Shown::Word(if on { "on" } else { "off" }),
            Value::Choice(word) => Shown::Word(word),
        })
    }

    /// Returns a number parameter's value (milliseconds for a time).
    pub fn number(&self, name: &str) -> f64 {
        match self.get(name) {
            Value::Number(x) | Value::Millis(x) => x,
            other => panic!("parameter `{name}` is {other:?}, not a number"),
        }
    }

    /// Returns a whole-number parameter's value.
    pub fn count(&self, name: &str) -> u64 {
        match self.get(name) {
            Value::Count(n) => n,
            other => panic!("parameter `{name}` is {other:?}, not a count"),
        }
    }

    /// Returns a switch's value.
    pub fn switch(&self, name: &str) -> bool {
        match self.get(name) {
            Value::Switch(on) => on,
            other => panic!("parameter `{name}` is {other:?}, not a switch"),
        }
    }

    /// Returns the values with every time ([`Accepts::Millis`]) multiplied by `factor`: a
    /// similar frame's policy, whose clock runs `1 / factor` times the large frame's.
    pub fn times_scaled(mut self, factor: f64) -> Self {
        for (_, value) in &mut self.values {
            if let Value::Millis(ms) = value {
                *ms *= factor;
            }
        }
        self
    }

    /// Returns a choice's word.
    pub fn choice(&self, name: &str) -> &'static str {
        match self.get(name) {
            Value::Choice(word) => word,
            other => panic!("parameter `{name}` is {other:?}, not a choice"),
        }
    }
}

/// Returns `text` read as `accepts` says, if it is accepted.
fn parse_value(accepts: Accepts, text: &str) -> Option<Value> {
    match accepts {
        Accepts::Number { min, max } => text
            .parse::<f64>()
            .ok()
            .filter(|x| (min..=max).contains(x))
            .map(Value::Number),
        Accepts::Millis { min, max } => text
            .parse::<f64>()
            .ok()
            .filter(|x| (min..=max).contains(x))
            .map(Value::Millis),
        Accepts::Count { min, max } => text
            .parse::<u64>()
            .ok()
            .filter(|n| (min..=max).contains(n))
            .map(Value::Count),
        Accepts::Switch => match text {
            "on" => Some(Value::Switch(true)),
            "off" => Some(Value::Switch(false)),
            _ => None,
        },
        Accepts::Choice(words) => words.iter().find(|w| **w == text).map(|w| Value::Choice(w)),
    }
}

/// A scheduler's text split: its name and its (key, value) pairs.
pub type Setting<'a> = (&'a str, Vec<(&'a str, &'a str)>);

/// Splits a scheduler's text, `name` or `name(key=value, ...)`, into its name and its
/// (key, value) pairs, or says what is malformed.
pub fn split(text: &str) -> Result<Setting<'_>, String> {
    let text = text.trim();
    let Some(open) = text.find('(') else {
        return Ok((text, Vec::new()));
    };
    let name = text[..open].trim();
    let Some(inner) = text[open + 1..].strip_suffix(')') else {
        return Err(format!(
            "`{text}`: parameters are written name(key=value, ...), closed by `)`"
        ));
    };
    let mut pairs = Vec::new();
    for pair in inner.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((key, value)) = pair.split_once('=') else {
            return Err(format!("`{text}`: `{pair}` is not key=value"));
        };
        pairs.push((key.trim(), value.trim()));
    }
    Ok((name, pairs))
}

#[cfg(test)]
mod tests {
    use super::*;

    const DECLARED: &[Param] = &[
        Param {
            name: "share",
            accepts: Accepts::Number { min: 0.0, max: 1.0 },
            default: "0.5",
            doc: "a share",
        },
        Param {
            name: "depth",
            accepts: Accepts::Count { min: 1, max: 8 },
            default: "2",
            doc: "a depth",
        },
        Param {
            name: "prefetch",
            accepts: Accepts::Switch,
            default: "on",
            doc: "a switch",
        },
        Param {
            name: "paths",
            accepts: Accepts::Choice(&["timeline", "static"]),
            default: "timeline",
            doc: "a choice",
        },
    ];

    #[test]
    fn given_values_replace_defaults() {
        let (name, pairs) = split(" p( share = 0.25, prefetch=off ) ").unwrap();
        assert_eq!(name, "p");
        let values = Values::new(DECLARED, &pairs).unwrap();
        assert_eq!(values.number("share"), 0.25);
        assert_eq!(values.count("depth"), 2);
        assert!(!values.switch("prefetch"));
        assert_eq!(values.choice("paths"), "timeline");
        assert_eq!(split("p").unwrap(), ("p", vec![]));
        assert_eq!(split("p()").unwrap(), ("p", vec![]));
    }

    #[test]
    fn a_bad_name_or_value_is_named_with_what_it_accepts() {
        let error = |text: &str| {
            let (_, pairs) = split(text).unwrap();
            Values::new(DECLARED, &pairs).unwrap_err()
        };
        assert!(error("p(shar=1)").contains("`shar` is not one of share, depth"));
        assert!(error("p(share=2)").contains("`share` = `2`: it accepts a number from 0 to 1"));
        assert!(error("p(depth=0.5)").contains("a whole number from 1 to 8"));
        assert!(error("p(prefetch=yes)").contains("on or off"));
        assert!(error("p(paths=fast)").contains("one of timeline, static"));
        assert!(error("p(depth=1, depth=2)").contains("given twice"));
        assert!(split("p(share=1").unwrap_err().contains("closed by"));
        assert!(split("p(share)").unwrap_err().contains("not key=value"));
        assert!(
            Values::new(&[], &[("x", "1")])
                .unwrap_err()
                .contains("no parameters")
        );
    }
}
