//! The conformance suite: every policy in the registry, at its defaults and at each setting of
//! its parameters it declares worth testing, on cornell and a procedural scene, on every
//! composition of `workstation`, on `cluster4a` and `cluster8h`, on a node of GPUs with no
//! CPU, and under memory pressure (GPU memories of one or two blocks), terminates, loses no
//! ray, renders the image of `harness render --blocks B`, stays within a bound on events, and
//! reports only the figures its registry entry declares. A policy is tested here the moment it
//! is registered; nothing in this file names one. Each test prints the policies and settings
//! it ran (`cargo nextest run -p integration-tests conformance --no-capture` shows them).

use harness::render::{RenderRequest, render_scene};
use harness::run::{RunRequest, run_with_blocks};
use harness::tracer::shading::RenderSettings;
use scenes::{BlockSet, Scene, Subdivision};
use schedulers::platform::{Capacity, Overrides, Platform};
use schedulers::registry::POLICIES;

use crate::common::scene;

const SETTINGS: RenderSettings = RenderSettings {
    width: 16,
    height: 16,
    spp: 2,
    max_depth: 4,
    seed: 21,
};
const BLOCKS: usize = 10;
/// Far more events than any of these frames needs (a few thousand): a policy that keeps the
/// engine busy without finishing fails here rather than running on.
const MAX_EVENTS: u64 = 1_000_000;

/// A platform of GPUs and no CPU device.
const GPU_ONLY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/integration/platforms/gpu-only.toml"
);

/// Every scheduler the suite runs: each policy at its defaults and at each tested setting.
fn schedulers() -> Vec<String> {
    POLICIES
        .iter()
        .flat_map(|p| {
            std::iter::once(p.name.to_owned())
                .chain(p.tested.iter().map(|t| format!("{}({t})", p.name)))
        })
        .collect()
}

/// Every platform configuration the suite runs: (platform, composition, overrides, label).
fn configurations() -> Vec<(&'static str, String, Overrides, String)> {
    let mut list: Vec<_> = Platform::load("workstation")
        .unwrap()
        .compositions()
        .into_iter()
        .map(|c| {
            (
                "workstation",
                c.clone(),
                Overrides::default(),
                format!("workstation/{c}"),
            )
        })
        .collect();
    list.push((
        "cluster4a",
        "4node".into(),
        Overrides::default(),
        "cluster4a/4node".into(),
    ));
    list.push((
        "cluster8h",
        "8node".into(),
        Overrides::default(),
        "cluster8h/8node".into(),
    ));
    list.push((
        GPU_ONLY,
        "all".into(),
        Overrides::default(),
        "a node of GPUs alone".into(),
    ));
    for gpu_blocks in [1.0, 2.0] {
        let overrides = Overrides {
            gpu_memory: Some(Capacity::blocks(gpu_blocks)),
            main_memory: Some(Capacity::blocks(3.0)),
            ..Overrides::default()
        };
        list.push((
            "workstation",
            "2cpu+4gpu".into(),
            overrides,
            format!("workstation/2cpu+4gpu, GPU memory of {gpu_blocks} blocks"),
        ));
    }
    list
}

fn check_policies_on(scene: &Scene) {
    let blocked = RenderRequest {
        settings: SETTINGS,
        blocks: Some(BLOCKS),
        subdivision: Subdivision::KdTree,
        threads: Some(2),
        kernel: Default::default(),
    };
    let expected = render_scene(scene, &blocked, 0.0)
        .unwrap()
        .summary
        .image_hash;
    let blocks = BlockSet::build(scene, BLOCKS, Subdivision::KdTree).unwrap();
    let mut failures = Vec::new();
    let configurations = configurations();
    let policies = schedulers();
    println!(
        "conformance on {}: {} policies and settings ({}) on {} configurations",
        scene.name,
        policies.len(),
        policies.join(", "),
        configurations.len()
    );
    for policy in policies {
        let (entry, _) = schedulers::registry::resolve(&policy).unwrap();
        for (platform, composition, overrides, label) in configurations.clone() {
            let request = RunRequest {
                composition: (composition != "all").then_some(composition),
                overrides,
                threads: Some(2),
                ..RunRequest::new(SETTINGS, BLOCKS, platform, &policy)
            };
            let what = format!("{policy} on {} with {label}", scene.name);
            match harness::pool::in_pool(Some(2), || run_with_blocks(scene, &blocks, &request, 0.0))
                .unwrap()
            {
                Err(e) => failures.push(format!("{what}: {e}")),
                Ok(run) => {
                    let s = &run.summary;
                    if s.rays_created != s.rays_finished {
                        failures.push(format!("{what}: rays lost"));
                    }
                    if s.image_hash != expected {
                        failures.push(format!(
                            "{what}: not the image of harness render --blocks {BLOCKS}"
                        ));
                    }
                    if s.events > MAX_EVENTS {
                        failures.push(format!("{what}: {} events", s.events));
                    }
                    let declared = |name: &str| entry.figures.iter().any(|f| f.name == name);
                    if let Some(name) = s.figures.keys().find(|n| !declared(n)) {
                        failures.push(format!(
                            "{what}: reports figure `{name}`, which its registry entry does not declare"
                        ));
                    }
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_policy_conforms_on_cornell() {
    check_policies_on(&scene("cornell", 0));
}

#[test]
fn every_policy_conforms_on_a_procedural_scene() {
    check_policies_on(&scene("aircraft", 10_000));
}
