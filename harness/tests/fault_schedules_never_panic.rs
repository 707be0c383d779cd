//! Property tests: a fault schedule, parsed and resolved against the workstation and cluster8h,
//! gives a plan or a named error with exit code 2 on any input, never a panic. Inputs are
//! arbitrary text, and schedules made of the syntax's own words with names, factors and times
//! good and bad.
//!
//! `PROPTEST_CASES=N` sets the cases of each property (500 by default).

#[path = "../../schedulers/tests/support/mutate.rs"]
mod mutate;

use harness::faults::FaultSchedule;
use mutate::config;
use proptest::prelude::*;
use schedulers::platform::{Overrides, Platform, PlatformInstance, SceneSize};

const CASES: u32 = 500;

fn platforms() -> Vec<PlatformInstance> {
    let size = SceneSize {
        total_bytes: 1 << 24,
        largest_block: 1 << 18,
    };
    ["workstation", "cluster8h"]
        .iter()
        .map(|p| {
            Platform::load(p)
                .unwrap()
                .instantiate(None, size, &Overrides::default())
                .unwrap()
        })
        .collect()
}

/// Parses and resolves `text` on every platform; an error must be a named one with exit code 2.
fn check(text: &str, platforms: &[PlatformInstance]) -> Result<(), TestCaseError> {
    let schedule = match FaultSchedule::parse(text) {
        Ok(schedule) => schedule,
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2);
            prop_assert!(e.to_string().contains("faults"), "{}", e);
            return Ok(());
        }
    };
    for platform in platforms {
        if let Err(e) = schedule.resolve(platform, Some(0.5), 1.0) {
            prop_assert_eq!(e.exit_code(), 2);
            prop_assert!(!e.to_string().is_empty());
        }
    }
    Ok(())
}

/// Names the platforms have, and some they do not.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("ws/gtx580".to_owned()),
        Just("fastest-gpu".to_owned()),
        Just("a3".to_owned()),
        Just("ws".to_owned()),
        Just("a0/main->a1/main".to_owned()),
        Just("ws/disk->ws/main".to_owned()),
        Just("->".to_owned()),
        "[a-z0-9/>-]{0,14}",
    ]
}

/// Times good and bad.
fn time() -> impl Strategy<Value = String> {
    prop_oneof![
        (0.0..2.0f64).prop_map(|t| format!("{t}s")),
        (0u32..200).prop_map(|t| format!("{t}%")),
        (0u32..100).prop_map(|t| format!("{t}ms")),
        any::<f64>().prop_map(|t| format!("{t}s")),
        "[-0-9.e%ms]{0,8}",
    ]
}

/// One fault made of the syntax's words.
fn fault() -> impl Strategy<Value = String> {
    (
        prop_oneof![
            Just("device"),
            Just("node"),
            Just("slow"),
            Just(""),
            Just("gpu")
        ],
        name(),
        prop_oneof![
            Just(String::new()),
            any::<f64>().prop_map(|f| format!("x{f}")),
            (0.0..10.0f64).prop_map(|f| format!("x{f}"))
        ],
        time(),
        prop_oneof![Just(String::new()), time().prop_map(|t| format!("..{t}"))],
        prop_oneof![Just(" @ "), Just("@"), Just(" "), Just(" @@ ")],
    )
        .prop_map(|(kind, name, factor, at, until, sep)| {
            format!("{kind} {name} {factor}{sep}{at}{until}")
        })
}

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn arbitrary_text_parses_or_is_named(text in "\\PC{0,80}") {
        check(&text, &platforms())?;
    }

    #[test]
    fn schedules_of_the_syntax_resolve_or_are_named(
        faults in proptest::collection::vec(fault(), 0..4),
    ) {
        check(&faults.join("; "), &platforms())?;
    }
}
