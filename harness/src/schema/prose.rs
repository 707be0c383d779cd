//! The template language of the claims' prose (minijinja, block tags trimmed to their line),
//! with the filters that write figures:
//!
//! - `fixed(d, scale)`: the number times `scale` (1 when not given) with `d` decimals;
//! - `percent(d)`: a share as a percentage with `d` decimals (`0.25` is `25%`);
//! - `change(d)`: a ratio as a signed change (`0.9` is `-10.0%` with `d` = 1);
//! - `ranked(d, scale)`: ranked series as `a 1.000 > b 0.500`, each value times `scale`.
//!
//! A figure that is missing (no row had it) is written `-`.

use minijinja::syntax::SyntaxConfig;
use minijinja::value::Value;
use minijinja::{Environment, Error, ErrorKind, UndefinedBehavior};

/// Returns the environment every claim's prose is checked and rendered in.
fn environment() -> Environment<'static> {
    let mut env = Environment::new();
    let syntax = SyntaxConfig::builder()
        .trim_blocks(true)
        .lstrip_blocks(true)
        .build()
        .expect("the default delimiters");
    env.set_syntax(syntax);
    // A series or group that no row has reads as missing, not as an error.
    env.set_undefined_behavior(UndefinedBehavior::Chainable);
    env.add_filter("fixed", |v: Value, digits: usize, scale: Option<f64>| {
        written(&v, |x| format!("{:.digits$}", x * scale.unwrap_or(1.0)))
    });
    env.add_filter("percent", |v: Value, digits: usize| {
        written(&v, |x| format!("{:.digits$}%", x * 100.0))
    });
    env.add_filter("change", |v: Value, digits: usize| {
        written(&v, |x| format!("{:+.digits$}%", (x - 1.0) * 100.0))
    });
    env.add_filter("ranked", ranked);
    env.add_filter("pm", plus_minus);
    env
}

/// Writes a series' value with its 95% interval (`1.23 ± 0.04`; the value alone without one),
/// times `scale`.
fn plus_minus(item: Value, digits: usize, scale: Option<f64>) -> Result<String, Error> {
    let scale = scale.unwrap_or(1.0);
    let value = written(&item.get_attr("value")?, |x| {
        format!("{:.digits$}", x * scale)
    })?;
    let half = item.get_attr("interval")?;
    if half.is_undefined() || half.is_none() {
        return Ok(value);
    }
    Ok(format!(
        "{value} ± {}",
        written(&half, |x| format!("{:.digits$}", x * scale))?
    ))
}

/// Returns a figure written by `write`, `-` when it is missing.
fn written(v: &Value, write: impl Fn(f64) -> String) -> Result<String, Error> {
    if v.is_undefined() || v.is_none() {
        return Ok("-".into());
    }
    let x = f64::try_from(v.clone())
        .map_err(|_| Error::new(ErrorKind::InvalidOperation, format!("{v} is not a number")))?;
    Ok(write(x))
}

/// Writes ranked series (items with a `name` and a `value`) as `a 1.000 > b 0.500`.
fn ranked(items: Value, digits: usize, scale: f64) -> Result<String, Error> {
    let mut parts = Vec::new();
    for item in items.try_iter()? {
        let value = written(&item.get_attr("value")?, |x| {
            format!("{:.digits$}", x * scale)
        })?;
        parts.push(format!("{} {value}", item.get_attr("name")?));
    }
    Ok(parts.join(" > "))
}

/// Checks that a claim's prose is a template, saying where it is not.
pub fn check(text: &str) -> Result<(), String> {
    on_stack_for(text, || {
        environment()
            .template_from_str(text)
            .map(|_| ())
            .map_err(|e| e.to_string())
    })
}

/// Renders a claim's prose with its figures.
pub fn render(text: &str, figures: Value) -> Result<String, String> {
    on_stack_for(text, || {
        environment()
            .render_str(text, figures)
            .map_err(|e| match e.detail() {
                Some(detail) => format!("{e}: {detail}"),
                None => e.to_string(),
            })
    })
}

/// The longest prose a claim may have, in bytes (the shipped claims' longest is under 3 KiB).
const MAX_PROSE_BYTES: usize = 64 * 1024;

/// Stack that reading a template may take per byte of its text, with a wide margin.
const STACK_PER_BYTE: usize = 1024;

/// Runs `read` (minijinja's reading of `text`) on a thread whose stack grows with the text,
/// after refusing a text over [`MAX_PROSE_BYTES`].
///
/// minijinja bounds the nesting of brackets and blocks, but not chains of operators
/// (`{{ - - - 1 }}`, `not not x`, `a + a + ...`, `f()()()`): it compiles them recursively,
/// once per operator, and some seven thousand `-` overflow a 2 MiB stack and abort the
/// process. Each operator takes at least a byte of text and a few hundred bytes of stack, so
/// 1 MiB plus [`STACK_PER_BYTE`] per byte always suffices.
fn on_stack_for<T: Send>(
    text: &str,
    read: impl FnOnce() -> Result<T, String> + Send,
) -> Result<T, String> {
    if text.len() > MAX_PROSE_BYTES {
        return Err(format!(
            "the text is {} bytes; a claim's prose is at most {MAX_PROSE_BYTES}",
            text.len()
        ));
    }
    let stack = (1 << 20) + STACK_PER_BYTE * text.len();
    std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("prose".into())
            .stack_size(stack)
            .spawn_scoped(scope, read)
            .map_err(|e| format!("no thread to read the text on: {e}"))?
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Chains of operators that minijinja compiles one recursion per operator: each some
    /// seven thousand long overflowed the test thread's 2 MiB stack and aborted the process.
    #[test]
    fn long_chains_of_operators_are_read_without_overflowing_the_stack() {
        let n = 30_000;
        for text in [
            format!("{{{{ {}1 }}}}", "-".repeat(n)),
            format!("{{{{ {}x }}}}", "not ".repeat(n / 4)),
            format!("{{{{ 1{} }}}}", "+1".repeat(n / 2)),
            format!("{{{{ f{} }}}}", "()".repeat(n / 2)),
            format!("{{{{ 1{} }}}}", "|abs".repeat(n / 4)),
        ] {
            assert!(text.len() <= MAX_PROSE_BYTES);
            let _ = check(&text);
            let _ = render(&text, Value::from(()));
        }
    }

    #[test]
    fn prose_over_the_longest_is_refused() {
        let error = check(&"a".repeat(MAX_PROSE_BYTES + 1)).unwrap_err();
        assert!(
            error.contains("a claim's prose is at most 65536"),
            "{error}"
        );
        assert_eq!(check("{{ 1 }}"), Ok(()));
        assert_eq!(render("{{ 1 + 1 }}", Value::from(())), Ok("2".into()));
    }
}
