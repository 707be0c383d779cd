//! Property tests: experiment files give an experiment or a named error on any input, never a
//! panic, both as `Experiment::parse` reads them and as a sweep then checks them against their
//! expanded grid (`check::check`). Inputs are arbitrary text, and the shipped experiments with
//! lines deleted, repeated, cut or given bad values: numbers out of range, unknown scenes,
//! platforms, schedulers, plots, columns and claims, templates that are not templates.
//!
//! `PROPTEST_CASES=N` sets the cases of each property (500 by default).

#[path = "../../schedulers/tests/support/mutate.rs"]
mod mutate;

use harness::HarnessError;
use harness::schema::experiment::{Experiment, SHIPPED};
use harness::sweep::check;
use mutate::config;
use proptest::prelude::*;

const CASES: u32 = 500;

/// Every key and table header of experiment files.
const EXPERIMENT_KEYS: &[&str] = &[
    "description",
    "tables",
    "calibrated",
    "width",
    "height",
    "spp",
    "blocks",
    "subdivision",
    "triangles",
    "scene_seed",
    "reference_spp",
    "seeds",
    "scenes",
    "platforms",
    "compositions",
    "schedulers",
    "depths",
    "gpu_memory_blocks",
    "main_memory_blocks",
    "lan_mb_s",
    "noise",
    "pages",
    "progressive",
    "modes",
    "spp_scale",
    "block_scale",
    "setup_scale",
    "ray_weight",
    "main_memory_gb",
    "gpu_memory_gb",
    "memory_scene_gb",
    "disks",
    "placements",
    "regimes",
    "file",
    "title",
    "table",
    "kind",
    "fit",
    "x",
    "y",
    "scale",
    "x_label",
    "y_label",
    "log_x",
    "series",
    "where",
    "name",
    "paper",
    "unless",
    "containing",
    "by",
    "sort",
    "columns",
    "ratio",
    "along",
    "between",
    "pair",
    "tolerance",
    "text",
    "cell",
    "x_reached",
    "y_reached",
    "panel",
    "panel_reached",
    "panel_label",
    "render.width",
    "[render]",
    "[[grid]]",
    "[[plot]]",
    "[full]",
    "[map]",
    "[report]",
    "[[report.claim]]",
    "[[report]]",
];

/// Values of experiment fields: names the harness knows and does not, and templates that are
/// not templates.
const EXPERIMENT_VALUES: &[&str] = &[
    "[\"kitchen\"]",
    "[\"cornell\", \"nope\"]",
    "[\"/\"]",
    "[\"missing.toml\"]",
    "[\"workstation\", \"cluster4a\"]",
    "[\"local\"]",
    "[\"nope\"]",
    "[\"missing.toml\"]",
    "[\"all\"]",
    "[\"2cpu\", \"nope\"]",
    "[\"gmb\", \"budge2009(launch_share=2)\"]",
    "[\"gmb(horizon_ms=nan)\"]",
    "[\"gmb(\"]",
    "[\"simulate\", \"live\"]",
    "[\"live\"]",
    "[\"walk\"]",
    "[\"hdd-2009\", \"floppy\"]",
    "[\"spread\", \"every-disk\", \"nowhere\"]",
    "[\"none\", \"paper\", \"nope\"]",
    "[\"jobs\", \"passes\", \"bounces\", \"nope\"]",
    "[0.0, 0.5, 11.0]",
    "[0, 1]",
    "[0]",
    "[true, false]",
    "\"kdtree\"",
    "\"grid\"",
    "\"octree\"",
    "\"runs\"",
    "\"jobs\"",
    "\"points\"",
    "\"line\"",
    "\"bars\"",
    "\"curve\"",
    "\"pie\"",
    "\"mean\"",
    "\"versus\"",
    "\"fit\"",
    "\"median\"",
    "\"frame_time_s\"",
    "\"scheduler\"",
    "\"nope\"",
    "[\"frame_time_s\", \"nope\"]",
    "[\"rays\", \"seconds\"]",
    "[\"gmb\", \"budge2009\"]",
    "[\"gmb\"]",
    "{ of = \"gmb\", against = [\"dmda\"] }",
    "{ platform = \"workstation\" }",
    "{ nope = \"x\" }",
    "\"{{ paper }}\"",
    "\"{{\"",
    "\"{% for g in groups %}\"",
    "\"{{ x | nope }}\"",
    "\"{% if %}{% endif %}\"",
    "\"{{ ((((((((((((((((((((((((((((((((((((((((1)))))))))))))))))))))))))))))))))))))))) }}\"",
];

/// Checks an experiment error: it is the experiment's, names it and says what is wrong.
fn named(error: &HarnessError, source: &str) {
    let shown = error.to_string();
    match error {
        HarnessError::Experiment {
            experiment,
            message,
        } => {
            assert_eq!(experiment, source, "{shown}");
            assert!(!message.trim().is_empty(), "empty message: {error:?}");
        }
        other => panic!("an experiment error of another kind: {other:?}"),
    }
}

/// Parses `text`; a parsed experiment is then checked against its grid as a sweep does, its
/// full size and its runs on a measured machine alike.
fn parse_and_check(text: &str) {
    match Experiment::parse("e.toml", text) {
        Ok(experiment) => {
            for e in [
                experiment.clone(),
                experiment.at_full_size(),
                experiment.on_measured_machine("missing.toml"),
            ] {
                if let Err(error) = check::check(&e, "e.toml") {
                    let shown = error.to_string();
                    assert!(!shown.trim().is_empty(), "empty message: {error:?}");
                }
            }
        }
        Err(error) => named(&error, "e.toml"),
    }
}

/// A shipped experiment with a few lines mutated.
fn near_valid_experiment() -> BoxedStrategy<String> {
    let shipped: Vec<String> = SHIPPED.iter().map(|(_, t)| t.to_string()).collect();
    mutate::mutated(shipped, EXPERIMENT_KEYS, EXPERIMENT_VALUES, 3)
}

/// A claim's prose: template tokens in any order, or a long chain of one operator or bracket.
fn prose() -> BoxedStrategy<String> {
    const TOKENS: &[&str] = &[
        "{{",
        "}}",
        "{%",
        "%}",
        "{#",
        "#}",
        "{%-",
        "-%}",
        " ",
        "-",
        "not ",
        "(",
        ")",
        "[",
        "]",
        "+",
        "|abs",
        "|fixed(2)",
        "|percent(1)",
        "|ranked(2, 1.0)",
        ".x",
        "()",
        "x",
        "1",
        "'s'",
        "\"",
        "if ",
        "else ",
        "for g in groups ",
        "endfor",
        "endif",
        "raw",
        "endraw",
        "set y = 1",
        "~",
        "and ",
        "or ",
        ",",
        ":",
        "{",
        "}",
        "\n",
        "paper",
        "groups",
        "é",
    ];
    const CHAINS: &[&str] = &[
        "-",
        "not ",
        "+1",
        "()",
        "|abs",
        "(",
        "[",
        "{",
        ".a",
        " if 1 else 1",
        "~'a'",
        "[0]",
    ];
    prop_oneof![
        3 => prop::collection::vec(prop::sample::select(TOKENS), 0..60).prop_map(|t| t.concat()),
        1 => (prop::sample::select(CHAINS), 1usize..12_000).prop_map(|(op, n)| match op {
            "-" | "not " => format!("{{{{ {}1 }}}}", op.repeat(n)),
            "(" => format!("{{{{ {}1{} }}}}", "(".repeat(n), ")".repeat(n)),
            "[" => format!("{{{{ {}1{} }}}}", "[".repeat(n), "]".repeat(n)),
            "{" => format!("{{{{ {}1{} }}}}", "{'a': ".repeat(n), "}".repeat(n)),
            // minijinja folds a chain of `~` in time quadratic in its length (2.8 s for
            // 12,000 in a test build): kept short, for the suite's time.
            "~'a'" => format!("{{{{ 1{} }}}}", op.repeat(n % 1500)),
            _ => format!("{{{{ 1{} }}}}", op.repeat(n)),
        }),
    ]
    .boxed()
}

/// The calibration experiment with one claim whose text and cell are `text` and `cell`.
fn with_claim(text: &str, cell: &str) -> String {
    let shipped = SHIPPED.iter().find(|(n, _)| *n == "calibration").unwrap().1;
    let head = &shipped[..shipped.find("[[report.claim]]").unwrap()];
    format!("{head}[[report.claim]]\nkind = \"mean\"\ntext = '''{text}'''\ncell = '''{cell}'''\n")
}

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn claim_prose_of_any_template_returns(text in prose(), cell in prose()) {
        if let Err(error) = Experiment::parse("e.toml", &with_claim(&text, &cell)) {
            named(&error, "e.toml");
        }
    }

    #[test]
    fn experiment_parse_of_any_text_returns(text in any::<String>()) {
        parse_and_check(&text);
    }

    #[test]
    fn experiment_parse_of_toml_like_text_returns(
        text in "((description|width|height|spp|blocks|scenes|platforms|compositions|schedulers|depths|seeds|noise|modes|file|title|x|y|x_label|y_label|kind|columns|text|[a-z_]{1,12}) = (\"[a-z0-9 ]{0,8}\"|-?[0-9]{1,4}(\\.[0-9]{1,3})?|true|\\[([0-9]{1,3}(, [0-9]{1,3}){0,3})?\\]|\\[(\"[a-z]{1,8}\"(, \"[a-z]{1,8}\"){0,2})?\\])\n|\\[(render|full|map)\\]\n|\\[\\[(grid|plot|report\\.claim)\\]\\]\n){0,20}"
    ) {
        parse_and_check(&text);
    }

    #[test]
    fn experiment_parse_of_near_valid_text_returns(text in near_valid_experiment()) {
        parse_and_check(&text);
    }
}

/// Every shipped experiment parses and checks: the near-valid inputs start from valid files.
#[test]
fn the_shipped_experiments_parse_and_check() {
    for (name, text) in SHIPPED {
        let experiment = Experiment::parse(name, text).unwrap();
        check::check(&experiment, name).unwrap();
    }
}

/// Prose the property tests found that once aborted the process, each now read or refused
/// naming its field.
#[test]
fn prose_the_property_tests_found_is_read_or_refused() {
    // minijinja compiled a chain of 7,249 `-` recursively and overflowed the stack.
    let chain = format!("{{{{ {}1 }}}}", "-".repeat(10_000));
    parse_and_check(&with_claim(&chain, ""));
    let error = Experiment::parse("e.toml", &with_claim(&"x".repeat(70_000), "")).unwrap_err();
    assert!(
        error
            .to_string()
            .contains("field `report.claim[0].text`: the text is 70000 bytes"),
        "{error}"
    );
}
