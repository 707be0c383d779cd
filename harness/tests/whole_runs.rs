//! Property tests of whole runs: a generated platform, a small scene and frame, any policy at
//! accepted parameter values, optional noise, pages, progressive passes, scale knobs and a
//! fault schedule ([`generate`]). Each run must finish with the reference image (that of
//! `harness render --blocks B`) and its ray ledger balanced, or be refused before it starts
//! with a named reason (exit code 2), or fail with a named "cannot finish" error that the
//! schedule makes true (every device lost, a node lost with the only copy of a block). A
//! failure is shrunk and printed as the one-line `harness run` command that repeats it, its
//! platform file written beside.
//!
//! `PROPTEST_CASES=N` sets the cases (500 by default).

#[path = "whole_runs/case.rs"]
mod case;
#[path = "whole_runs/generate.rs"]
mod generate;
#[path = "../../schedulers/tests/support/mutate.rs"]
mod mutate;

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use harness::render::{RenderRequest, render_scene};
use harness::run::run_with_blocks;
use mutate::config;
use proptest::prelude::*;
use scenes::catalog::{SceneOptions, load_scene};
use scenes::{BlockSet, Scene, Subdivision};

use case::Case;

/// The atrium's triangles: the least a procedural scene has.
pub const ATRIUM_TRIANGLES: usize = 10_000;

const CASES: u32 = 500;

/// A scene, its blocks and its reference images, each made once.
#[derive(Default)]
struct Made {
    scenes: HashMap<&'static str, Arc<Scene>>,
    blocks: HashMap<(&'static str, usize), Arc<BlockSet>>,
    references: HashMap<String, String>,
}

fn made() -> &'static Mutex<Made> {
    static MADE: OnceLock<Mutex<Made>> = OnceLock::new();
    MADE.get_or_init(Mutex::default)
}

/// Returns the case's scene and blocks, and the hash of its reference image.
fn prepared(case: &Case) -> (Arc<Scene>, Arc<BlockSet>, String) {
    let mut made = made().lock().unwrap();
    let scene = made
        .scenes
        .entry(case.scene)
        .or_insert_with(|| {
            let options = SceneOptions {
                triangles: Some(ATRIUM_TRIANGLES),
                scene_seed: 1,
                kitchen: None,
            };
            Arc::new(load_scene(case.scene, &options).unwrap())
        })
        .clone();
    let blocks = made
        .blocks
        .entry((case.scene, case.blocks))
        .or_insert_with(|| {
            Arc::new(BlockSet::build(&scene, case.blocks, Subdivision::KdTree).unwrap())
        })
        .clone();
    let key = format!("{} {} {:?}", case.scene, case.blocks, case.settings);
    let reference = made
        .references
        .entry(key)
        .or_insert_with(|| {
            let request = RenderRequest {
                settings: case.settings,
                blocks: Some(case.blocks),
                subdivision: Subdivision::KdTree,
                threads: None,
                kernel: Default::default(),
            };
            render_scene(&scene, &request, 0.0)
                .unwrap()
                .summary
                .image_hash
        })
        .clone();
    (scene, blocks, reference)
}

/// Returns the devices of the case's platform that its schedule loses, by name; `None` when
/// it loses the fastest GPU (known only once resolved).
fn lost_devices(case: &Case) -> Option<Vec<String>> {
    let mut lost = Vec::new();
    for fault in case.faults.iter().flat_map(|f| f.split(';')) {
        let words: Vec<&str> = fault.split_whitespace().collect();
        match words[..] {
            ["device", "fastest-gpu", ..] => return None,
            ["device", name, ..] => lost.push(name.to_owned()),
            ["node", name, ..] => {
                let i: usize = name[1..].parse().unwrap();
                lost.extend(case.nodes[i].devices(name));
            }
            _ => {}
        }
    }
    Some(lost)
}

/// Checks that a "cannot finish" error is what the schedule makes true.
fn cannot_finish_is_true(case: &Case, message: &str) -> bool {
    let loses_node = case.faults.iter().any(|f| f.contains("node "));
    if message.contains("no device is left") {
        let all: Vec<String> = case
            .nodes
            .iter()
            .enumerate()
            .flat_map(|(i, n)| n.devices(&format!("n{i}")))
            .collect();
        return lost_devices(case).is_none_or(|lost| all.iter().all(|d| lost.contains(d)));
    }
    (message.contains("no copy of block")
        || message.contains("can no longer reach")
        || message.contains("the memories left cannot finish the frame"))
        && loses_node
}

/// Runs the case and checks its outcome; a failure names the command that repeats it.
fn check(case: &Case) -> Result<(), TestCaseError> {
    let dir = std::env::temp_dir().join("whole-runs");
    std::fs::create_dir_all(&dir).unwrap();
    let text = case.platform();
    let path = dir.join(format!("p{:016x}.toml", fxhash(&text)));
    std::fs::write(&path, &text).unwrap();
    let path = path.to_string_lossy().into_owned();
    let command = case.command(&path);
    let outcome = std::panic::catch_unwind(|| {
        case.request(&path).and_then(|request| {
            let (scene, blocks, reference) = prepared(case);
            run_with_blocks(&scene, &blocks, &request, 0.0).map(|run| (run, reference))
        })
    });
    let Ok(outcome) = outcome else {
        return Err(TestCaseError::fail(format!(
            "the run panicked; repeat: {command}"
        )));
    };
    match outcome {
        Ok((run, reference)) => {
            let s = &run.summary;
            prop_assert_eq!(
                &s.image_hash,
                &reference,
                "not the reference image: {}",
                command
            );
            let given_up = s.faults.as_ref().map(|f| f.recovery.given_up());
            let (radiance, shadow) = given_up.map_or((0, 0), |g| (g.radiance, g.shadow));
            prop_assert_eq!(
                s.rays_created,
                s.rays_finished + radiance + shadow,
                "the ray ledger does not balance: {}",
                command
            );
        }
        Err(e) if e.exit_code() == 2 => {
            prop_assert!(e.to_string().len() > 10, "an unnamed refusal: {}", command);
        }
        Err(e) => {
            let message = e.to_string();
            prop_assert!(
                cannot_finish_is_true(case, &message),
                "{}\n  repeat: {}",
                message,
                command
            );
        }
    }
    Ok(())
}

/// A hash of text, for the platform file's name.
fn fxhash(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn a_whole_run_finishes_with_the_reference_image_or_is_refused_by_name(
        case in generate::case()
    ) {
        check(&case)?;
    }
}
